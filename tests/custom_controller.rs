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
    fn name(&self) -> &str {
        cartesian_pd::Factory.name()
    }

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
    let law = normal_admittance::Factory;
    let gains = normal_admittance::Gains::default();
    let out = dir.join("out");
    let sc = Scenario::load(&file).unwrap();
    let result = implab::run::run_with_outer_loop(&sc, &mut law.clone()).unwrap();
    implab::run::write_outputs(&sc, &result, &out, None).unwrap();
    assert!(out.join("trace.csv").is_file() && out.join("metrics.csv").is_file());
    let tr = &result.trace;
    // the law's spring in series with the table's: |F| = K·k_e/(K + k_e)·depth
    // (19.61 N; the scenario's own impedance, K_d = 1000 N/m, holds 9.90 N);
    // measured 19.63 N over the last second of the hold
    let (k, k_e, depth) = (gains.k_n_m, 1.0e5, 0.01);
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

/// The example's loops by name: a scenario that names a loop gets it, its
/// own section is read into its settings type with file, line and key, and
/// a scenario read without the loop registered refuses both.
#[test]
fn a_user_loop_is_named_and_has_its_own_section() {
    let dir = common::temp_dir("user-named");
    let file = dir.join("named.toml");
    let registry = implab::run::registry(&cartesian_pd::Factory, &Builtin).unwrap();
    let text = format!(
        "{}\n[cartesian_pd]\nkp = [1000.0, 1000.0, 2000.0, 100.0, 100.0, 100.0]\n",
        common::short_scenario_text()
    );
    std::fs::write(&file, &text).unwrap();
    // registered: the loop is the default of a file that names none, and its gains are read
    let sc = Scenario::load_with(&file, &registry).unwrap();
    assert_eq!(sc.raw.controller.inner.key(), "cartesian_pd");
    assert_eq!(sc.doc["controller"]["inner"].as_str(), Some("cartesian_pd"));
    assert_eq!(sc.raw.user["cartesian_pd"].keys.len(), 4);
    // without it: the section is an unknown key, named with its line
    let err = Scenario::load(&file).unwrap_err();
    assert!(err.message.contains("cartesian_pd"), "{err}");
    assert_eq!(
        err.line,
        Some(text.lines().position(|l| l == "[cartesian_pd]").unwrap() + 1)
    );
    // a bad gain: the settings type's own rule, at its key and line
    let bad = text.replace("kp = [1000.0", "kp = [-1.0");
    std::fs::write(&file, &bad).unwrap();
    let err = Scenario::load_with(&file, &registry).unwrap_err();
    assert!(err.message.starts_with("`cartesian_pd.kp[0]`"), "{err}");
    assert_eq!(
        err.line,
        Some(
            bad.lines()
                .position(|l| l.starts_with("kp = [-1.0"))
                .unwrap()
                + 1
        )
    );
    // a name no program registered
    let other = format!(
        "{}\n[controller]\ninner = \"clik\"\n",
        common::short_scenario_text()
    );
    std::fs::write(&file, &other).unwrap();
    let err = Scenario::load_with(&file, &registry).unwrap_err();
    assert!(
        err.message.contains("`controller.inner`") && err.message.contains("cartesian_pd"),
        "{err}"
    );
    // a sweep of a key no section has is refused by name
    let typo = format!(
        "{text}\n[sweep]\n[[sweep.grid]]\nkey = \"cartesian_pd.kpp\"\nvalues = [1.0, 2.0]\n"
    );
    std::fs::write(&file, &typo).unwrap();
    let err = Scenario::load_with(&file, &registry).unwrap_err();
    assert!(
        err.message
            .contains("`cartesian_pd.kpp` cannot be swept: not a scenario key"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// One sweep compares the user's loop with a built-in one; every output
/// names the loop that ran, and a folder of one controller is never resumed
/// as a sweep of another.
#[test]
fn a_sweep_compares_a_user_loop_with_a_builtin_one() {
    let dir = common::temp_dir("user-vs-tdc");
    let file = dir.join("vs.toml");
    // an ideal sensor: every run of a sweep has its own seed, and the
    // measured sensor's noise would make two TDC runs differ by their seeds
    // alone (the check below is that TDC ignores the PD's gain)
    let base = common::short_scenario_text().replace("preset = \"measured\"", "preset = \"ideal\"");
    assert!(base.contains("preset = \"ideal\""));
    let text = format!(
        "{base}\n[cartesian_pd]\nkp = [3000.0, 3000.0, 3000.0, 300.0, 300.0, 300.0]\n\n\
         [sweep]\n[[sweep.grid]]\nkey = \"controller.inner\"\n\
         values = [\"cartesian_pd\", \"tdc\"]\n[[sweep.grid]]\nkey = \"cartesian_pd.kp[2]\"\n\
         values = [1500.0, 6000.0]\n"
    );
    std::fs::write(&file, &text).unwrap();
    let pd = cartesian_pd::Factory;
    let registry = implab::run::registry(&pd, &Builtin).unwrap();
    let sc = Scenario::load_with(&file, &registry).unwrap();
    let sweep = implab::sweep::Sweep::new(&sc).unwrap();
    let out = dir.join("out");
    let mut opts = implab::sweep::SweepOptions::new(2, out.clone());
    opts.trace = true;
    let outcome = implab::sweep::run_sweep_with(&sweep, &opts, &pd, &Builtin).unwrap();
    assert_eq!(outcome.count(implab::sweep::Status::Ok), 4);
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &header[..7],
        [
            "run_id",
            "seed",
            "status",
            "inner_loop",
            "outer_loop",
            "controller.inner",
            "cartesian_pd.kp[2]"
        ]
    );
    let col = |name: &str| {
        let k = header.iter().position(|h| *h == name).unwrap();
        lines[1..]
            .iter()
            .map(|l| l.split(',').nth(k).unwrap().to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        col("inner_loop"),
        ["cartesian_pd", "cartesian_pd", "tdc", "tdc"]
    );
    let track: Vec<f64> = col("imp_track_rms_m")
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    // measured: the stiffer PD tracks x_r closer; TDC, far closer than either, ignores the gain
    assert!(track[1] < track[0] && track[2] < track[1], "{track:?}");
    assert_eq!(track[2], track[3]);
    // each run's folder names its loop
    let copy = std::fs::read_to_string(out.join("run_00000/scenario.toml")).unwrap();
    assert!(copy.contains("inner = \"cartesian_pd\""), "{copy}");
    let metrics = std::fs::read_to_string(out.join("run_00002/metrics.csv")).unwrap();
    assert!(metrics.contains("inner_loop,,tdc"), "{metrics}");
    // the legend of a sweep over the loops names them
    let s = implab::plot::sweep::read_summary(&out.join("summary.csv")).unwrap();
    let labels: Vec<String> = s
        .levels("controller.inner")
        .iter()
        .map(|v| implab::plot::sweep::value_label("controller.inner", v))
        .collect();
    assert_eq!(labels, ["cartesian_pd", "TDC"]);

    // a folder of one controller is never resumed as a sweep of another
    let plain = dir.join("plain.toml");
    std::fs::write(
        &plain,
        format!(
            "{}\n[sweep]\n[[sweep.grid]]\nkey = \"table.stiffness_n_m\"\nvalues = [5.0e4, 1.0e5]\n",
            common::short_scenario_text()
        ),
    )
    .unwrap();
    let sweep_of = |sc: &Scenario| implab::sweep::Sweep::new(sc).unwrap();
    let builtin = Scenario::load(&plain).unwrap();
    let mine = Scenario::load_with(&plain, &registry).unwrap();
    let resume = |dir: &std::path::Path| {
        let mut o = implab::sweep::SweepOptions::new(2, dir.to_path_buf());
        o.resume = true;
        o
    };
    // a TDC folder, resumed with the user's loop through the library (the
    // scenario read without the loop registered: the file alone is the same)
    let tdc_dir = dir.join("tdc");
    implab::sweep::run_sweep(&sweep_of(&builtin), &resume(&tdc_dir)).unwrap();
    let err = implab::sweep::run_sweep_with(&sweep_of(&builtin), &resume(&tdc_dir), &pd, &Builtin)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("loops: the built-in ones in the folder, inner cartesian_pd now"),
        "{err}"
    );
    // the user's folder, resumed by plain implab: refused too; by the user's program: kept
    let user_dir = dir.join("user");
    implab::sweep::run_sweep_with(&sweep_of(&mine), &resume(&user_dir), &pd, &Builtin).unwrap();
    let err = implab::sweep::run_sweep(&sweep_of(&builtin), &resume(&user_dir))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("different") && err.contains("cartesian_pd"),
        "{err}"
    );
    let again =
        implab::sweep::run_sweep_with(&sweep_of(&mine), &resume(&user_dir), &pd, &Builtin).unwrap();
    assert_eq!(again.resumed, 2);
    std::fs::remove_dir_all(&dir).ok();
}

/// The examples' `update` allocates nothing per tick (the helper users call
/// in their own tests).
#[test]
fn the_examples_loops_do_not_allocate_per_tick() {
    let sc = Scenario::parse(
        &common::root().join("scenarios/short.toml"),
        &common::short_scenario_text(),
    )
    .unwrap();
    let r =
        implab::testing::assert_no_alloc_per_tick(&sc, &mut cartesian_pd::Factory, &mut Builtin);
    assert!(r.inner.ticks > 2000 && r.outer.ticks == 0, "{r:?}");
    let r = implab::testing::assert_no_alloc_per_tick(
        &sc,
        &mut Builtin,
        &mut normal_admittance::Factory,
    );
    assert!(r.outer.ticks > 2000, "{r:?}");
    // and it catches a loop that does
    struct Leaky;
    struct LeakyLoop;
    impl implab::OuterLoop for LeakyLoop {
        fn update(&mut self, input: &implab::OuterInput) -> implab::CartesianState {
            std::hint::black_box(vec![1.0_f64; 4]);
            input.desired
        }
        fn reset(&mut self) {}
        fn name(&self) -> &'static str {
            "leaky"
        }
    }
    impl implab::run::OuterLoopFactory for Leaky {
        fn name(&self) -> &str {
            "leaky"
        }
        fn build<const N: usize>(
            &mut self,
            _: &ControllerContext<'_, N>,
        ) -> Result<Box<dyn implab::OuterLoop>, implab::run::RunError> {
            Ok(Box::new(LeakyLoop))
        }
    }
    let r = implab::testing::count_allocations_per_tick(&sc, &mut Builtin, &mut Leaky).unwrap();
    assert_eq!(r.outer.allocating_ticks, r.outer.ticks, "{r:?}");
}
