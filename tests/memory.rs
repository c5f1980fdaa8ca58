//! Memory that does not grow with a run's duration nor with a sweep's number of
//! runs, and bounded runs that give the same figures as runs that keep their
//! whole trace.

mod common;

use std::path::Path;

use implab::metrics::TIMING_NAMES;
use implab::run::{self, RunOptions, RunResult, World};
use implab::scenario::{InnerLoopKind, Scenario, INNER_LOOPS};

fn run_with(sc: &Scenario, bounded: bool) -> RunResult {
    let opts = RunOptions {
        bounded,
        ..RunOptions::default()
    };
    run::run_in_with(sc, World::load(sc).unwrap(), &opts, None).unwrap()
}

/// The bounded run's figures are the in-memory run's, bit for bit (the wall-clock
/// tick times aside), and so is its frequency response.
#[test]
fn bounded_runs_give_the_same_figures_bit_for_bit() {
    for file in [
        "press_and_wipe.toml",
        "press_and_hold_force_tracking.toml",
        "wipe_past_plate_rim.toml",
        "impedance_response.toml",
    ] {
        let sc = Scenario::load(&common::root().join("scenarios").join(file)).unwrap();
        let (full, bounded) = (run_with(&sc, false), run_with(&sc, true));
        assert!(bounded.trace.is_empty() && bounded.tick_times_us.is_empty());
        assert_eq!(bounded.ticks, full.trace.len(), "{file}");
        assert_eq!(bounded.end_s, *full.trace.t_s.last().unwrap(), "{file}");
        let d = implab::metrics::differences(&full.metrics, &bounded.metrics, &TIMING_NAMES);
        assert!(d.is_empty(), "{file}: in memory against bounded: {d:#?}");
        assert!(bounded.metrics.ctrl_tick_p99_us.is_finite(), "{file}");
        match (&full.frf, &bounded.frf) {
            (Some(a), Some(b)) => assert_eq!(a.to_csv_string(), b.to_csv_string(), "{file}"),
            (None, None) => {}
            _ => panic!("{file}: the frequency response differs"),
        }
        if file == "impedance_response.toml" {
            assert!(bounded.frf.is_some(), "the excitation run identifies");
        }
    }
}

/// A cheap scenario (press and hold) whose hold lasts `hold_s`.
fn press_and_hold(hold_s: f64) -> Scenario {
    let text =
        common::short_scenario_text().replace("hold_s = 0.5", &format!("hold_s = {hold_s:?}"));
    Scenario::parse(Path::new("press_and_hold.toml"), &text).unwrap()
}

/// Peak live heap bytes of a run (Rust allocations of this thread).
fn peak_bytes(sc: &Scenario, bounded: bool) -> u64 {
    let world = World::load(sc).unwrap();
    let mut result = None;
    let info = allocation_counter::measure(|| {
        result = Some(run_with_world(sc, world, bounded));
    });
    let r = result.unwrap();
    assert!(r.divergence.is_none());
    info.bytes_max
}

fn run_with_world(sc: &Scenario, world: World, bounded: bool) -> RunResult {
    let opts = RunOptions {
        bounded,
        ..RunOptions::default()
    };
    run::run_in_with(sc, world, &opts, None).unwrap()
}

/// 2.3 s and 20.3 s of simulated time: the bounded run's peak of live heap bytes
/// is the same to within 64 KiB (a trace kept in memory grows by about 0.8 MiB
/// per simulated second: the same comparison on it must see that).
#[test]
fn a_bounded_run_does_not_grow_with_its_duration() {
    let (short, long) = (press_and_hold(0.2), press_and_hold(18.2));
    let (b_short, b_long) = (peak_bytes(&short, true), peak_bytes(&long, true));
    eprintln!("bounded run peak heap: {b_short} B over 2.3 s, {b_long} B over 20.3 s");
    assert!(
        b_long <= b_short + 64 * 1024,
        "bounded: peak {b_short} B over 2.3 s, {b_long} B over 20.3 s"
    );
    // the comparison sees a trace that grows
    let (m_short, m_long) = (peak_bytes(&short, false), peak_bytes(&long, false));
    eprintln!("in-memory run peak heap: {m_short} B over 2.3 s, {m_long} B over 20.3 s");
    assert!(
        m_long > m_short + 8 * 1024 * 1024,
        "in memory: peak {m_short} B over 2.3 s, {m_long} B over 20.3 s"
    );
}

/// Peak memory (MiB) an `implab sweep` of `n` runs of 0.06 s reports (one
/// worker thread, the dishes awake: the sweep's own footprint is what grows).
fn sweep_peak_mib(n: usize) -> f64 {
    let mut text = common::short_scenario_text();
    for (from, to) in [
        ("approach_s = 0.5", "approach_s = 0.01"),
        ("descend_s = 1.0", "descend_s = 0.01"),
        ("press_s = 0.5", "press_s = 0.01"),
        ("wipe_s = 0.5", "wipe_s = 0.01"),
        ("hold_s = 0.5", "hold_s = 0.01"),
        ("retract_s = 0.3", "retract_s = 0.01"),
        (
            "control_period_s = 0.001",
            "control_period_s = 0.001\nsleep = false",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    text.push_str(&format!("\n[sweep]\nseeds = {n}\nmax_runs = {n}\n"));
    let dir = common::temp_dir(&format!("sweep-memory-{n}"));
    let file = dir.join("sweep.toml");
    std::fs::write(&file, text).unwrap();
    let out = common::implab_on("sweep", &file, &dir.join("out"), &["--jobs", "1"]);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
    stderr
        .lines()
        .find_map(|l| l.strip_prefix("implab: peak memory "))
        .and_then(|v| v.trim_end_matches(" MiB").parse().ok())
        .unwrap_or_else(|| panic!("no peak memory in: {stderr}"))
}

/// Ten times the runs, the same peak: 180 more runs may add at most 0.5 MiB
/// (2.8 KiB a run; the sweep that kept its rows and fragmented its heap grew
/// by about 9 KiB a run).
#[test]
fn a_sweep_does_not_grow_with_its_number_of_runs() {
    let (few, many) = (sweep_peak_mib(20), sweep_peak_mib(200));
    eprintln!("sweep peak memory: 20 runs {few:.1} MiB, 200 runs {many:.1} MiB");
    assert!(
        many - few <= 0.5,
        "20 runs: {few:.1} MiB, 200 runs: {many:.1} MiB"
    );
}

/// Allocations of a bounded run, and its sleep statistics.
fn allocations(sc: &Scenario) -> (u64, implab_sim::SleepStats) {
    let world = World::load(sc).unwrap();
    let mut result = None;
    let info = allocation_counter::measure(|| {
        result = Some(run_with_world(sc, world, true));
    });
    let r = result.unwrap();
    assert!(r.divergence.is_none());
    (info.count_total, r.sleep.unwrap_or_default())
}

/// The run loop allocates nothing per tick, awake or with every dish asleep:
/// two more seconds of holding still (2 000 ticks; asleep, the distance test
/// skipped on them) add no allocation to a bounded run (controller, plant,
/// sensor, TDC margin, streaming metrics and trace buffers all reuse theirs).
#[test]
fn ticks_allocate_nothing_asleep_or_awake() {
    let extra = |inner: InnerLoopKind, sleep: bool| {
        let (mut short, mut long) = (press_and_hold(0.2), press_and_hold(2.2));
        for s in [&mut short, &mut long] {
            s.raw.sim.sleep = sleep;
            s.raw.controller.inner = inner.into();
        }
        let ((a, sa), (b, sb)) = (allocations(&short), allocations(&long));
        eprintln!("{inner}, sleep {sleep}: {a} allocations over 2.3 s, {b} over 4.3 s; {sb:?}");
        if sleep {
            assert!(sb.robot_only_ticks >= sa.robot_only_ticks + 2000, "{sb:?}");
            assert!(sb.skipped_tests > sa.skipped_tests + 1000, "{sb:?}");
        }
        b.saturating_sub(a)
    };
    // every inner loop asleep, and the default one awake too
    for (inner, sleep) in INNER_LOOPS
        .iter()
        .map(|&k| (k, true))
        .chain([(InnerLoopKind::Tdc, false)])
    {
        // measured 0 for each; one allocation a tick would be 2 000 (the
        // slack is for a buffer that grows once more in the longer run)
        let more = extra(inner, sleep);
        assert!(
            more <= 10,
            "{inner}, sleep {sleep}: 2 000 more ticks made {more} more allocations"
        );
    }
}
