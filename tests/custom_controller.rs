//! implab as a library: the example's own inner loop (`examples/cartesian_pd.rs`)
//! runs the default scenario through [`implab::run::run_with_inner_loop`].

mod common;

#[path = "../examples/cartesian_pd.rs"]
mod cartesian_pd;

use implab::run::{ControllerContext, InnerLoopFactory};
use implab::scenario::Scenario;
use implab::InnerLoop;

/// The example's factory, counting its calls and checking what it is given.
struct Counting<'a> {
    scenario: &'a Scenario,
    built: usize,
}

impl InnerLoopFactory for Counting<'_> {
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, implab::run::RunError> {
        self.built += 1;
        assert_eq!(ctx.period_s, self.scenario.raw.sim.control_period_s);
        assert_eq!(
            ctx.task_rows.rows().len(),
            self.scenario.raw.robot.n_joints()
        );
        cartesian_pd::Factory.build(ctx)
    }
}

#[test]
fn a_user_inner_loop_runs_the_default_scenario() {
    let sc = Scenario::load(&common::root().join("scenarios/press_and_wipe.toml")).unwrap();
    let mut factory = Counting {
        scenario: &sc,
        built: 0,
    };
    let result = implab::run::run_with_inner_loop(&sc, &mut factory).unwrap();
    assert_eq!(factory.built, 1);
    assert!(result.divergence.is_none(), "{:?}", result.divergence);
    let m = &result.metrics;
    // measured 2.66e-3 m: a plain PD tracks x_r far worse than TDC (4e-5 m), which
    // also shows that the user's loop, not the scenario's TDC, ran
    let track = m.imp_track_rms_m.value;
    assert!((1e-3..5e-3).contains(&track), "imp_track_rms_m = {track}");
    // measured 0: the tool stays on the table through press and wipe
    assert_eq!(m.contact_loss_frac.value, 0.0);
    // the TDC margin belongs to TDC
    assert!(m.tdc_stability_margin_min.value.is_nan());
}

#[test]
fn a_user_inner_loop_runs_a_sweep_and_a_check() {
    // the default scenario shortened to its press, over two table heights
    let text = std::fs::read_to_string(common::root().join("scenarios/press_and_wipe.toml"))
        .unwrap()
        .replace(
            "../assets/",
            &format!("{}/assets/", common::root().display()),
        );
    let dir = std::env::temp_dir().join(format!("implab-user-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (head, _) = text.split_once("[expect]").unwrap_or((&text, ""));
    let text = format!(
        "{head}\n[expect]\nimp_track_rms_m = \"> 1e-3 and < 5e-3\"\ncontact_loss_frac = \"== 0\"\n\n\
         [sweep]\n\n[[sweep.grid]]\nkey = \"table.stiffness_n_m\"\nvalues = [5.0e4, 1.0e5]\n"
    );
    let file = dir.join("user.toml");
    std::fs::write(&file, &text).unwrap();
    let sc = Scenario::load(&file).unwrap();

    // check: the user's PD meets bounds that TDC (imp_track_rms_m ≈ 4e-5 m) would miss
    let missed = implab::check::check_with_inner_loop(&sc, &mut cartesian_pd::Factory).unwrap();
    assert!(missed.is_empty(), "{missed:?}");

    // sweep: every run builds the user's loop
    let sweep = implab::sweep::Sweep::new(&sc).unwrap();
    let opts = implab::sweep::SweepOptions::new(2, dir.join("out"));
    let outcome =
        implab::sweep::run_sweep_with(&sweep, &opts, Some(&cartesian_pd::Factory)).unwrap();
    assert_eq!(outcome.count(implab::sweep::Status::Ok), 2);
    let summary = std::fs::read_to_string(dir.join("out/summary.csv")).unwrap();
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|&h| h == "imp_track_rms_m").unwrap();
    for row in summary.lines().skip(1) {
        let track: f64 = row.split(',').nth(col).unwrap().parse().unwrap();
        assert!((1e-3..5e-3).contains(&track), "{row}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
