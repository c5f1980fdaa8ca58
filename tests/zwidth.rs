//! The Z-width map of `scenarios/zwidth.toml` on cases with a known answer, kept small
//! (a few points, the scenario's own 1.75 s runs):
//!
//! - every admittance (position-based) loop is unstable against the stiff table below
//!   the sampled virtual wall's limit `B_d > k_e·L/2` (Colgate and Schenkel, the table
//!   a sampled spring behind the impedance filter; an inner loop's lag only raises the
//!   limit) and stable with a soft table and a damped target far inside it;
//! - DB-IC (the torque-based loop) is stable inside and unstable beyond the sampled
//!   rendering's band `B_d < 2M_d/L − K_d·L/(2n)`, and `implab zwidth` traces that limit
//!   of the free-space pulse within 10 %, with shards merged and a resume that runs
//!   nothing.

mod common;

use std::path::Path;

use implab::mujoco::Model;
use implab::run::Builtin;
use implab::scenario::Scenario;
use implab::sweep::zwidth::eval::{evaluate, Point};
use implab::sweep::zwidth::Map;
use implab::zwidth::closed_form::{AdmittanceWall, SampledRendering};

fn scenario() -> Scenario {
    Scenario::load(&common::root().join("scenarios/zwidth.toml")).unwrap()
}

/// One point of a one-panel map of `inner` at L = `period_s`, table `k_e`.
fn point(inner: &str, period_s: f64, k_e: f64, k_d: f64, b_d: f64) -> Point {
    let mut sc = scenario();
    let z = sc.raw.zwidth.as_mut().unwrap();
    z.inner = vec![inner.into()];
    z.joint_elastic = vec![false];
    z.control_period_s = vec![period_s];
    z.table_stiffness_n_m = vec![k_e];
    z.k_d_n_m = [k_d, 2.0 * k_d];
    z.k_d_steps = 2;
    let map = Map::new(&sc, None).unwrap();
    let model = Model::from_xml(&map.base().scene_path).unwrap();
    evaluate(&map, 0, b_d, &model, (&Builtin, &Builtin)).unwrap()
}

#[test]
fn admittance_loops_need_the_damping_of_the_sampled_wall() {
    let (k_e, l) = (1.0e6, 1e-3);
    let cs = AdmittanceWall::lower_damping_n_s_m(k_e, l);
    assert_eq!(cs, 500.0);
    for inner in ["tdc", "tdc_pid", "joint_pid", "joint_pd", "fuzzy_pd"] {
        // a stiff target presses 100 N: a soft one (1 N) leaves the surface instead,
        // which the contact layer shows and the verdict does not judge
        let below = point(inner, l, k_e, 10_000.0, 0.3 * cs);
        assert!(!below.stable, "{inner} below k_e·L/2: {below:?}");
        // the contact's verdict is the unstable one (free space is stable)
        assert!(below.pulses[0].verdict.stable(), "{inner}: {below:?}");
        let inside = point(inner, l, 1.0e3, 300.0, 1000.0);
        assert!(
            inside.stable,
            "{inner} soft table, damped target: {inside:?}"
        );
    }
}

#[test]
fn dbic_is_stable_inside_the_sampled_rendering_and_not_beyond() {
    let sc = scenario();
    let m_d = sc.raw.impedance.mass_kg[2];
    let l = 2e-3;
    let n = (l / sc.raw.sim.timestep_s).round() as usize;
    let hi = SampledRendering::upper_damping_n_s_m(m_d, 300.0, l, Some(n));
    let inside = point("dbic", l, 1.0e3, 300.0, 0.5 * hi);
    assert!(inside.stable, "{inside:?}");
    let beyond = point("dbic", l, 1.0e3, 300.0, 1.3 * hi);
    assert!(!beyond.stable, "{beyond:?}");
    // the free-space pulse already grows (the sampled damper overshoots)
    assert!(!beyond.pulses[0].verdict.stable(), "{beyond:?}");
}

/// The rows of a CSV as fields by name.
fn rows(path: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let head: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    rd.records()
        .map(|r| {
            let r = r.unwrap();
            head.iter()
                .cloned()
                .zip(r.iter().map(String::from))
                .collect()
        })
        .collect()
}

#[test]
fn the_traced_dbic_limit_on_a_soft_table_is_the_closed_form() {
    let out = common::temp_dir("zwidth-map");
    let file = common::root().join("scenarios/zwidth.toml");
    let set = [
        "--set",
        "zwidth.inner=[\"dbic\"]",
        "--set",
        "zwidth.joint_elastic=[false]",
        "--set",
        "zwidth.control_period_s=[0.002]",
        "--set",
        "zwidth.table_stiffness_n_m=[1.0e3]",
        "--set",
        "zwidth.k_d_n_m=[300.0, 3000.0]",
        "--set",
        "zwidth.k_d_steps=2",
        "--set",
        "zwidth.b_d_n_s_m=[1000.0, 4000.0]",
        // the free-space pulse alone: the closed form is the free loop's
        "--set",
        "perturbation.at_s=[0.3]",
    ];
    // two shards of one line each, then the merge
    for shard in ["0/2", "1/2"] {
        let mut args = vec!["--no-plots", "--jobs", "1", "--shard", shard];
        args.extend(set);
        let o = common::implab_on("zwidth", &file, &out, &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let mut args = vec!["--merge"];
    args.extend(set);
    let o = common::implab_on("zwidth", &file, &out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let boundary = rows(&out.join("boundary.csv"));
    assert_eq!(boundary.len(), 2);
    for r in &boundary {
        let f = |k: &str| r[k].parse::<f64>().unwrap();
        let (traced, closed) = (f("stable_to_n_s_m"), f("closed_form_upper_n_s_m"));
        assert!(
            (traced / closed - 1.0).abs() < 0.10,
            "K_d = {}: traced {traced}, closed form {closed}: {r:?}",
            r["k_d_n_m"]
        );
        assert_eq!(r["stable_one_interval"], "true", "{r:?}");
        // the bracket of the limit is the stated resolution
        let pts = r["stable_limits"].clone();
        assert!(pts.starts_with("to "), "{pts}");
    }
    let areas = rows(&out.join("areas.csv"));
    assert_eq!(areas.len(), 1);
    assert_eq!(areas[0]["loop"], "DB-IC");
    // every folder names the code that wrote it; shards of another build do not
    // merge and a folder of another build is not resumed, each said by name
    let stamped = |path: &Path, code: &str| {
        let text = std::fs::read_to_string(path).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let mine = v["code_version"].as_str().unwrap().to_owned();
        assert!(
            mine.starts_with("0.") && !mine.contains("unknown"),
            "{mine}"
        );
        std::fs::write(
            path,
            text.replace(&format!("\"{mine}\""), &format!("\"{code}\"")),
        )
        .unwrap();
        (text, mine)
    };
    let other = "0.0.0+000000000000";
    for (name, mut args) in [
        ("shard_1_of_2/zwidth.json", vec!["--merge"]),
        ("zwidth.json", vec!["--no-plots", "--resume"]),
    ] {
        let path = out.join(name);
        let (text, mine) = stamped(&path, other);
        args.extend(set);
        let o = common::implab_on("zwidth", &file, &out, &args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: {err}");
        assert!(err.contains(other) && err.contains(&mine), "{name}: {err}");
        std::fs::write(&path, text).unwrap();
    }
    // the whole map again with --resume: every point is on disk, none runs
    let mut args = vec!["--no-plots", "--resume"];
    args.extend(set);
    let o = common::implab_on("zwidth", &file, &out, &args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let points = rows(&out.join("points.csv")).len();
    assert!(
        err.contains(&format!("{points} points ({points} kept")),
        "{err}"
    );
    let again = rows(&out.join("boundary.csv"));
    assert_eq!(again, boundary);
}
