//! Sweeps expand deterministically and give bit-identical summaries whatever
//! the thread count.

mod common;

use std::path::PathBuf;

use implab::scenario::Scenario;
use implab::sweep::{self, Status, SweepOptions};

/// A short sweep over two controllers and two stiffnesses with two seeds.
fn small_sweep() -> Scenario {
    let text = common::short_scenario_text()
        + r#"
[sweep]
seeds = 2

[[sweep.grid]]
key = "controller.inner"
values = ["tdc", "tdc_pid"]

[[sweep.grid]]
key = "table.stiffness_n_m"
from = 1.0e4
to = 1.0e5
steps = 2
spacing = "log"
"#;
    Scenario::parse(&common::root().join("scenarios/small_sweep.toml"), &text).unwrap()
}

#[test]
fn random_axes_draw_from_the_one_seeded_family() {
    let text = common::short_scenario_text()
        + r#"
[sweep]
samples = 200

[[sweep.random]]
key = "table.friction"
distribution = "normal"
mean = 0.3
std = 0.01

[[sweep.random]]
key = "table.damping_n_s_m"
distribution = "uniform"
low = 10.0
high = 20.0
"#;
    let sc = Scenario::parse(&common::root().join("scenarios/random.toml"), &text).unwrap();
    let runs = sweep::expand(&sc).unwrap();
    assert_eq!(runs.len(), 200);
    let (mut sum, mut sum2) = (0.0, 0.0);
    for (i, run) in runs.iter().enumerate() {
        // the draws of run i: the sensor's generator, seeded from the base seed and i
        let mut rng = implab_sim::rng::Rng::new(sweep::run_seed(sc.raw.seed ^ 0x5EED, i));
        let (z, u) = (rng.normal(), rng.unit());
        let raw = run.scenario().unwrap().raw;
        assert_eq!(
            raw.table.as_ref().unwrap().friction,
            0.3 + 0.01 * z,
            "run {i}"
        );
        assert_eq!(
            raw.table.as_ref().unwrap().damping_n_s_m,
            10.0 + 10.0 * u,
            "run {i}"
        );
        assert!((10.0..20.0).contains(&raw.table.as_ref().unwrap().damping_n_s_m));
        sum += z;
        sum2 += z * z;
    }
    // 200 standard normals: mean within 5/√200, variance within 5·√(2/200)
    assert!((sum / 200.0).abs() < 5.0 / 200f64.sqrt());
    assert!((sum2 / 200.0 - 1.0).abs() < 5.0 * (2.0f64 / 200.0).sqrt());
}

fn out_dir(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("implab-sweep-{tag}-{}", std::process::id()))
}

#[test]
fn expansion_is_a_stable_product_with_derived_seeds() {
    let sc = small_sweep();
    let runs = sweep::expand(&sc).unwrap();
    assert_eq!(runs.len(), 8);
    assert_eq!(runs[0].id, "run_00000");
    // first axis slowest, seeds fastest
    let keys: Vec<String> = runs
        .iter()
        .map(|r| format!("{}:{}", r.params[0].1, r.params[1].1))
        .collect();
    assert_eq!(keys[0], keys[1]);
    assert_ne!(keys[1], keys[2]);
    let raw = |i: usize| runs[i].scenario().unwrap().raw;
    assert_eq!(
        raw(0).controller.inner,
        implab::scenario::InnerLoopKind::Tdc
    );
    assert_eq!(
        raw(7).controller.inner,
        implab::scenario::InnerLoopKind::TdcPid
    );
    assert!((raw(2).table.as_ref().unwrap().stiffness_n_m - 1e5).abs() < 1e-6);
    assert_eq!(raw(1).seed, runs[1].seed);
    assert_ne!(runs[0].seed, runs[1].seed);
    // generated lazily, in any order, run i is the same run
    let lazy = sweep::Sweep::new(&sc).unwrap();
    assert_eq!(lazy.len(), runs.len());
    for i in (0..runs.len()).rev() {
        let r = lazy.spec(i).unwrap();
        assert_eq!((r.id.as_str(), r.seed), (runs[i].id.as_str(), runs[i].seed));
        assert_eq!(r.params, runs[i].params);
        assert_eq!(r.scenario().unwrap().doc, runs[i].scenario().unwrap().doc);
    }
    let again = sweep::expand(&sc).unwrap();
    assert!(runs
        .iter()
        .zip(&again)
        .all(|(a, b)| a.seed == b.seed && a.id == b.id));
}

#[test]
fn summary_is_bit_identical_with_one_and_two_threads() {
    let runs = sweep::Sweep::new(&small_sweep()).unwrap();
    let mut texts = Vec::new();
    for jobs in [1, 2] {
        let dir = out_dir(&format!("j{jobs}"));
        let outcome = sweep::run_sweep(&runs, &SweepOptions::new(jobs, dir.clone())).unwrap();
        assert_eq!(
            outcome.count(Status::Ok),
            runs.len(),
            "{:?}",
            outcome.status
        );
        texts.push(std::fs::read(&outcome.summary).unwrap());
        assert!(!dir.join("summary.partial.csv").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
    assert_eq!(
        texts[0], texts[1],
        "summaries differ between --jobs 1 and --jobs 2"
    );
    let text = String::from_utf8(texts.remove(0)).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with(
        "run_id,seed,status,inner_loop,outer_loop,controller.inner,table.stiffness_n_m,\
         free_track_rms_m"
    ));
    assert_eq!(text.lines().count(), 9);
}
