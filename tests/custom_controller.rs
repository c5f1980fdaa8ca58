//! implab as a library: the examples' own inner loop (`examples/cartesian_pd.rs`)
//! and outer loop (`examples/normal_admittance.rs`) run scenarios, sweeps and
//! checks through what their command lines call.

mod common;

#[path = "../examples/cartesian_pd.rs"]
mod cartesian_pd;
#[path = "../examples/normal_admittance.rs"]
mod normal_admittance;

use implab::run::{Builtin, ControllerContext, InnerLoopFactory};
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
    let dir = common::temp_dir("user-sweep");
    let (head, _) = text.split_once("[expect]").unwrap_or((&text, ""));
    let text = format!(
        "{head}\n[expect]\nimp_track_rms_m = \"> 1e-3 and < 5e-3\"\ncontact_loss_frac = \"== 0\"\n\n\
         [sweep]\n\n[[sweep.grid]]\nkey = \"table.stiffness_n_m\"\nvalues = [5.0e4, 1.0e5]\n"
    );
    let file = dir.join("user.toml");
    std::fs::write(&file, &text).unwrap();
    let pd = cartesian_pd::Factory;
    let check = |f: &std::path::Path| {
        implab::check::check_with_loops(&Scenario::load(f).unwrap(), &mut pd.clone(), &mut Builtin)
            .unwrap()
    };

    // check: the user's PD meets bounds that TDC (imp_track_rms_m ≈ 4e-5 m) would miss
    let missed = check(&file);
    assert!(missed.is_empty(), "{missed:?}");
    // and a bound it misses is reported as missed
    let strict = dir.join("strict.toml");
    std::fs::write(&strict, text.replace("\"> 1e-3 and < 5e-3\"", "\"< 1e-4\"")).unwrap();
    let missed = check(&strict);
    assert_eq!(missed.len(), 1, "{missed:?}");
    assert_eq!(missed[0].bound.metric, "imp_track_rms_m");

    // sweep: every run builds the user's loop
    let out = dir.join("out");
    let sweep = implab::sweep::Sweep::new(&Scenario::load(&file).unwrap()).unwrap();
    let outcome = implab::sweep::run_sweep_with(
        &sweep,
        &implab::sweep::SweepOptions::new(2, out.clone()),
        &pd,
        &Builtin,
    )
    .unwrap();
    assert_eq!(outcome.count(implab::sweep::Status::Ok), 2);
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|&h| h == "imp_track_rms_m").unwrap();
    assert_eq!(summary.lines().count(), 3);
    for row in summary.lines().skip(1) {
        let track: f64 = row.split(',').nth(col).unwrap().parse().unwrap();
        assert!((1e-3..5e-3).contains(&track), "{row}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_user_outer_loop_holds_the_force_its_law_predicts() {
    // press-and-hold, 4.8 s: x_d 10 mm below the surface from 1.5 s to 4.5 s; an
    // ideal sensor (a biased one shifts the force held by its bias, not the law's)
    let dir = common::temp_dir("user-outer");
    let file = dir.join("hold.toml");
    let text = common::short_scenario_text()
        .replace("press_s = 0.5", "press_s = 2.0")
        .replace("preset = \"measured\"", "preset = \"ideal\"");
    assert!(text.contains("press_s = 2.0") && text.contains("preset = \"ideal\""));
    std::fs::write(&file, &text).unwrap();
    let law = normal_admittance::Factory::default();
    let out = dir.join("out");
    let sc = Scenario::load(&file).unwrap();
    let result = implab::run::run_with_outer_loop(&sc, &mut law.clone()).unwrap();
    implab::run::write_outputs(&sc, &result, &out, None).unwrap();
    assert!(out.join("trace.csv").is_file() && out.join("metrics.csv").is_file());
    let tr = &result.trace;
    // the law's spring in series with the table's: |F| = K·k_e/(K + k_e)·depth
    // (19.61 N; the scenario's own impedance, K_d = 1000 N/m, holds 9.90 N);
    // measured 19.63 N over the last second of the hold
    let (k, k_e, depth) = (law.k_n_m, 1.0e5, 0.01);
    let expected = k * k_e / (k + k_e) * depth;
    let held: Vec<f64> = (0..tr.len())
        .filter(|&i| (3.5..4.5).contains(&tr.t_s[i]))
        .map(|i| tr.contact_normal_n[i])
        .collect();
    let mean = held.iter().sum::<f64>() / held.len() as f64;
    assert!(
        (mean - expected).abs() < 0.01 * expected,
        "held {mean} N, the law predicts {expected} N"
    );
    // the recorded x_r is the law's: above x_d by its offset |F|/K (0.98 mm, not
    // the scenario impedance's 9.9 mm)
    let i = tr.t_s.iter().position(|&t| t >= 4.49).unwrap();
    let lift = tr.p_r_m[i].z - tr.p_d_m[i].z;
    assert!(
        (lift - mean / k).abs() < 0.02 * mean / k,
        "x_r − x_d = {lift} m, |F|/K = {} m",
        mean / k
    );

    // dbic takes x_d, no outer loop: a user's is refused
    let dbic = dir.join("dbic.toml");
    std::fs::write(&dbic, format!("{text}\n[controller]\ninner = \"dbic\"\n")).unwrap();
    let sc = implab::scenario::Scenario::load(&dbic).unwrap();
    let err = implab::run::run_with_outer_loop(&sc, &mut law.clone()).unwrap_err();
    assert!(err.to_string().contains("dbic"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
