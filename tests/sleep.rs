//! Sleeping dinnerware changes no physics that matters: the robot and contact
//! figures of a run whose dishes sleep match the always-awake run.

use std::path::Path;

use implab::run::{self, RunResult, World};
use implab::scenario::Scenario;

fn run_both(file: &str) -> (RunResult, RunResult) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let sc = Scenario::load(&path).unwrap();
    let go = |sleep: bool| {
        let mut s = sc.clone();
        s.raw.sim.sleep = sleep;
        run::run_in(&s, World::load(&s).unwrap()).unwrap()
    };
    (go(true), go(false))
}

fn value(r: &RunResult, name: &str) -> f64 {
    r.metrics
        .to_rows()
        .into_iter()
        .find(|row| row.0 == name)
        .map(|row| row.1)
        .unwrap_or_else(|| panic!("no metric {name}"))
}

/// Every figure but the wall-clock ones and the dinnerware displacement.
fn assert_same_robot_and_contact_metrics(a: &RunResult, b: &RunResult, skip: &[&str]) {
    for (name, x, _) in a.metrics.to_rows() {
        if name.starts_with("ctrl_tick") || name == "dish_disp_max_m" || skip.contains(&name) {
            continue;
        }
        let y = value(b, name);
        let same = (x.is_nan() && y.is_nan()) || (x - y).abs() <= (0.01 * y.abs()).max(1e-6);
        assert!(same, "{name}: sleeping {x} against awake {y}");
    }
}

#[test]
fn dishes_never_approached_sleep_without_changing_the_run() {
    let (sleep, awake) = run_both("press_and_wipe.toml");
    let stats = sleep.sleep.expect("sleep is on by default");
    // the dishes fall asleep once settled and never wake: nothing comes near
    assert!(
        stats.robot_only_ticks as f64 > 0.95 * stats.ticks as f64,
        "{stats:?}"
    );
    assert_eq!(stats.wakes, 0, "{stats:?}");
    assert!(awake.sleep.is_none());
    assert_eq!(sleep.trace.len(), awake.trace.len());
    assert_same_robot_and_contact_metrics(&sleep, &awake, &[]);
    assert_eq!(value(&sleep, "dish_peak_force_n"), 0.0);
    // a sleeping dish does not drift: its displacement stays at the value it
    // fell asleep with
    let last = sleep.trace.dish_disp_m.len() - 1;
    let asleep_from = sleep.trace.len() / 10;
    assert_eq!(
        sleep.trace.dish_disp_m[asleep_from],
        sleep.trace.dish_disp_m[last]
    );
    eprintln!(
        "dish_disp_max_m: sleeping {:e}, awake {:e}",
        value(&sleep, "dish_disp_max_m"),
        value(&awake, "dish_disp_max_m")
    );
}

#[test]
fn a_dish_the_tool_hits_wakes_in_time_and_moves_as_when_awake() {
    let (sleep, awake) = run_both("wipe_past_plate_rim.toml");
    let stats = sleep.sleep.unwrap();
    assert!(stats.wakes >= 1, "the plate must wake: {stats:?}");
    assert!(stats.robot_only_ticks > 0, "{stats:?}");
    for name in ["dish_peak_force_n", "dish_disp_max_m"] {
        let (x, y) = (value(&sleep, name), value(&awake, name));
        assert!(y > 0.0, "{name}: the awake run must hit the plate");
        assert!(
            (x - y).abs() <= 0.05 * y,
            "{name}: sleeping {x} against awake {y}"
        );
        eprintln!("{name}: sleeping {x:e}, awake {y:e}");
    }
}

#[test]
fn sleeping_runs_are_deterministic() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/wipe_past_plate_rim.toml");
    let mut sc = Scenario::load(&path).unwrap();
    // a short run through the wake-up is enough
    sc.raw.trajectory.as_mut().unwrap().hold_s = 0.0;
    sc.raw.trajectory.as_mut().unwrap().retract_s = 0.1;
    let go = || run::run_in(&sc, World::load(&sc).unwrap()).unwrap();
    let (a, b) = (go(), go());
    assert_eq!(a.trace.p_m, b.trace.p_m);
    assert_eq!(a.trace.dish_disp_m, b.trace.dish_disp_m);
    assert_eq!(a.sleep, b.sleep);
}

/// Skipping the distance test while the last one's distance lasts changes no
/// decision: with the test run on every tick, the run through the plate's
/// wake-up is the same bit for bit, and the dish wakes on the same tick.
#[test]
fn skipping_the_sleep_test_wakes_a_dish_on_the_same_tick() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/wipe_past_plate_rim.toml");
    let mut sc = Scenario::load(&path).unwrap();
    sc.raw.trajectory.as_mut().unwrap().hold_s = 0.0;
    sc.raw.trajectory.as_mut().unwrap().retract_s = 0.1;
    let go = |every: bool| {
        let opts = run::RunOptions {
            sleep: implab_sim::SleepParams {
                test_every_tick: every,
                ..Default::default()
            },
            ..Default::default()
        };
        run::run_in_with(&sc, World::load(&sc).unwrap(), &opts, None).unwrap()
    };
    let (skipping, every) = (go(false), go(true));
    let (a, b) = (skipping.sleep.unwrap(), every.sleep.unwrap());
    eprintln!("skipping: {a:?}\nevery tick: {b:?}");
    assert_eq!(b.skipped_tests, 0);
    // most ticks asleep skip the test; and the plate must wake in this run
    assert!(a.wakes >= 1 && b.wakes >= 1, "{a:?}");
    assert!(
        a.skipped_tests as f64 > 0.5 * a.robot_only_ticks as f64,
        "{a:?}"
    );
    assert_eq!(
        implab_sim::SleepStats {
            skipped_tests: 0,
            ..a
        },
        b
    );
    assert_eq!(skipping.trace.p_m, every.trace.p_m);
    assert_eq!(skipping.trace.tau_nm, every.trace.tau_nm);
    assert_eq!(skipping.trace.dish_disp_m, every.trace.dish_disp_m);
}
