//! Paper 001's SCARA experiment through the common loop: the assets, the
//! scenario (a ring, a circle with a force step, two cases), and both
//! controllers.
//!
//! - the URDF chain (controller) and the MJCF (simulator) agree on the tool
//!   point's pose, Jacobian and mass matrix at random configurations;
//! - the SCARA models compile and step without a MuJoCo warning;
//! - the scenario parses, strict errors name file, line and key;
//! - both cases run the scenario without divergence, and under plain PD the
//!   steady force over the last 2 s is within 10 % of 4 N;
//! - `implab run` writes each case's outputs and the comparison.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use implab::run::RunResult;
use implab::scenario::Scenario;
use implab_control::{Chain, NominalModel};
use implab_mujoco::{handlers, total_warnings, Data, Model};
use nalgebra::{Matrix3, SVector, Vector3};

mod common;
use common::{implab_on, root, temp_dir};

fn assets() -> PathBuf {
    root().join("assets/scara")
}

fn scenario_path() -> PathBuf {
    root().join("scenarios/scara_fuzzy_vs_pd.toml")
}

/// A small deterministic generator (SplitMix64).
struct SplitMix(u64);
impl SplitMix {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn urdf_fk_jacobian_and_mass_matrix_match_mujoco_at_random_configurations() {
    let chain =
        Chain::<2>::from_urdf_file(&assets().join("scara.urdf"), "base_link", "tcp").unwrap();
    let sensor =
        Chain::<2>::from_urdf_file(&assets().join("scara.urdf"), "base_link", "ft_sensor").unwrap();
    let nominal = NominalModel::from_chain(&chain);
    let model = Arc::new(Model::from_xml(assets().join("scene_wall.xml")).unwrap());
    let tcp = model.site("tcp").unwrap();
    let ft = model.site("ft_sensor").unwrap();
    let joints = [
        model.joint("joint_1").unwrap(),
        model.joint("joint_2").unwrap(),
    ];
    let qadr = joints.map(|j| model.jnt_qposadr(j));
    let dadr = joints.map(|j| model.jnt_dofadr(j));
    let nv = model.nv();
    assert_eq!(nv, 2, "the scene has exactly the two SCARA joints");
    let mut data = Data::new(model.clone()).unwrap();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let limits = chain.joint_limits();
    let mut rng = SplitMix(2022);
    let (mut w_pos, mut w_rot, mut w_jac, mut w_mass) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = SVector::<f64, 2>::from_fn(|i, _| rng.uniform(limits[i].lower, limits[i].upper));
        for i in 0..2 {
            data.qpos_mut()[qadr[i]] = q[i];
        }
        data.forward();
        for (c, site) in [(&chain, tcp), (&sensor, ft)] {
            let (pose, jac) = c.fk_jacobian(&q);
            let p_mj = Vector3::from(data.site_xpos(site));
            let r_mj = Matrix3::from_row_slice(&data.site_xmat(site));
            w_pos = w_pos.max((pose.translation.vector - p_mj).amax());
            w_rot = w_rot.max((pose.rotation.to_rotation_matrix().into_inner() - r_mj).amax());
            data.jac_site(site, &mut jacp, &mut jacr);
            for (col, &d) in dadr.iter().enumerate() {
                for r in 0..3 {
                    w_jac = w_jac
                        .max((jac[(r, col)] - jacp[r * nv + d]).abs())
                        .max((jac[(r + 3, col)] - jacr[r * nv + d]).abs());
                }
            }
        }
        let m = nominal.mass_matrix(&q);
        let mut m_mj = Vec::new();
        data.full_inertia_into(&mut m_mj);
        for r in 0..2 {
            for c in 0..2 {
                w_mass = w_mass.max((m[(r, c)] - m_mj[dadr[r] * nv + dadr[c]]).abs());
            }
        }
    }
    assert!(w_pos < 1e-9, "tool/sensor position differs by {w_pos:e} m");
    assert!(w_rot < 1e-9, "tool/sensor orientation differs by {w_rot:e}");
    assert!(w_jac < 1e-9, "Jacobian differs by {w_jac:e}");
    assert!(w_mass < 1e-9, "mass matrix differs by {w_mass:e} kg·m²");
}

#[test]
fn scara_models_compile_and_step_without_warning() {
    for file in ["scara.xml", "scene_wall.xml"] {
        let path = assets().join(file);
        let model =
            Arc::new(Model::from_xml(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
        handlers::take_warnings();
        let mut data = Data::new(model.clone()).unwrap();
        if let Ok(home) = model.key("home") {
            data.reset_keyframe(home);
        }
        for k in 0..2000 {
            data.step1();
            // a torque sweep within the motor limits
            let t = k as f64 * model.timestep();
            data.ctrl_mut()[0] = 50.0 * (3.0 * t).sin();
            data.ctrl_mut()[1] = 20.0 * (5.0 * t).cos();
            data.step2();
        }
        let counts = data.warning_counts();
        assert_eq!(
            total_warnings(&counts),
            0,
            "{file}: warnings {counts:?} {:?}",
            handlers::take_warnings()
        );
        assert!(data.check_finite().is_ok(), "{file}");
    }
}

#[test]
fn scenario_parses_and_errors_name_file_line_and_key() {
    let sc = Scenario::load(&scenario_path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sc.raw.environment, implab::scenario::EnvironmentKind::Ring);
    assert_eq!(sc.raw.task, implab::scenario::TaskKind::Circle);
    assert_eq!(sc.raw.controller.f_des_n, 4.0);
    assert_eq!(sc.raw.circle.as_ref().unwrap().contact_from_s, 1.5);
    let labels: Vec<String> = sc.cases().unwrap().into_iter().map(|c| c.0).collect();
    assert_eq!(labels, ["fuzzy", "pd"]);
    let text = std::fs::read_to_string(scenario_path()).unwrap();
    let parse = |t: &str| Scenario::parse(&scenario_path(), t).unwrap_err();
    let line_of = |t: &str, start: &str| t.lines().position(|l| l.starts_with(start)).unwrap() + 1;

    // an unknown key
    let bad = text.replace("[ring]\n", "[ring]\nstifness = 3\n");
    let err = parse(&bad);
    assert_eq!(err.line, Some(line_of(&bad, "stifness")), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("scara_fuzzy_vs_pd.toml") && msg.contains("stifness"),
        "{msg}"
    );

    // a bad value
    let bad = text.replace("stiffness_n_m = 5000.0", "stiffness_n_m = -5.0");
    let err = parse(&bad);
    assert_eq!(
        err.line,
        Some(line_of(&bad, "stiffness_n_m = -5.0")),
        "{err}"
    );
    assert!(err.to_string().contains("ring.stiffness_n_m"), "{err}");

    // the environment needs its section, and another's is refused
    let bad = text.replace("environment = \"ring\"", "environment = \"free_space\"");
    assert!(
        parse(&bad).to_string().contains("`ring`"),
        "{}",
        parse(&bad)
    );
    let bad = text.replace("task = \"circle\"", "task = \"press_and_wipe\"");
    assert!(
        parse(&bad).to_string().contains("`circle`"),
        "{}",
        parse(&bad)
    );

    // a case that sets a key no scenario has, and a bound on no case
    let bad = text.replace(
        "\"controller.inner\" = \"fuzzy_pd\"",
        "\"controller.inner\" = \"fuzzy_pd\"\n\"controller.gain\" = 3",
    );
    let err = parse(&bad);
    assert!(err.to_string().contains("cases.fuzzy"), "{err}");
    assert_eq!(err.line, Some(line_of(&bad, "[cases.fuzzy]")), "{err}");
    let bad = text.replace("[expect.fuzzy]", "[expect.tdc]");
    assert!(
        parse(&bad).to_string().contains("expect.tdc"),
        "{}",
        parse(&bad)
    );
}

/// Both cases of the shipped scenario, run once for the tests below.
fn comparison() -> &'static Vec<(String, RunResult)> {
    static CMP: OnceLock<Vec<(String, RunResult)>> = OnceLock::new();
    CMP.get_or_init(|| {
        let sc = Scenario::load(&scenario_path()).unwrap();
        sc.cases()
            .unwrap()
            .into_iter()
            .map(|(label, case)| {
                let result = implab::run::run(&case).unwrap();
                (label, result)
            })
            .collect()
    })
}

#[test]
fn both_controllers_run_without_divergence() {
    for (label, run) in comparison() {
        assert!(run.divergence.is_none(), "{label}: {:?}", run.divergence);
        assert!(!run.metrics.diverged);
        let n = run.trace.len();
        assert_eq!(n, 10_001, "10 s at 1 kHz");
        assert!(run
            .trace
            .p_m
            .iter()
            .all(|p| p.iter().all(|v| v.is_finite())));
        // the tool stays near the circle after the start transient
        let late_max = (0..n)
            .filter(|&i| run.trace.t_s[i] > 3.0)
            .map(|i| (run.trace.p_m[i] - run.trace.p_d_m[i]).norm())
            .fold(0.0, f64::max);
        assert!(late_max < 0.01, "{label}: {late_max} m");
        // the figures that need a fixed task frame say why they are not given
        assert!(run.metrics.imp_resid_rms_n.value.is_nan());
        assert!(run
            .metrics
            .imp_resid_rms_n
            .reason
            .as_deref()
            .unwrap()
            .contains("turns"));
    }
}

#[test]
fn pd_holds_4_n_within_10_percent_over_the_last_2_s() {
    for (label, run) in comparison() {
        let t = &run.trace;
        let t_end = *t.t_s.last().unwrap();
        let late: Vec<f64> = (0..t.len())
            .filter(|&i| t.t_s[i] >= t_end - 2.0 - 1e-9)
            .map(|i| t.contact_normal_n[i])
            .collect();
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        let worst = late.iter().map(|f| (f - 4.0).abs()).fold(0.0, f64::max);
        println!("{label}: mean force over the last 2 s {mean:.4} N, worst deviation {worst:.4} N");
        // the final window's figure is this same mean
        let fig = run.metrics.late.as_ref().unwrap().force_mean_late_n.value;
        assert!((fig - mean).abs() < 1e-9, "{fig} vs {mean}");
        if label == "pd" {
            assert!((mean - 4.0).abs() < 0.4, "PD mean force {mean} N");
            assert!(worst < 0.4, "PD force leaves 4 N ± 10 %: {worst} N");
        }
    }
}

#[test]
fn outputs_are_written() {
    let dir = temp_dir("scara");
    let out = implab_on("run", &scenario_path(), &dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "comparison.csv",
        "comparison.png",
        "pd/trace.csv",
        "pd/metrics.csv",
        "pd/force.png",
        "fuzzy/trace.csv",
        "fuzzy/metrics.json",
    ] {
        let p: &Path = &dir.join(f);
        assert!(
            p.is_file() && p.metadata().unwrap().len() > 0,
            "{}",
            p.display()
        );
    }
    let table = std::fs::read_to_string(dir.join("comparison.csv")).unwrap();
    assert!(table.starts_with("figure,fuzzy,pd\n"), "{table}");
    for f in [
        "pos_converge_s",
        "force_converge_s",
        "pos_err_rms_late_m",
        "tau_max_nm",
    ] {
        assert!(table.contains(&format!("\n{f},")), "{f}: {table}");
    }
    // the comparison holds what the in-memory runs measured
    let (_, pd) = comparison().iter().find(|c| c.0 == "pd").unwrap();
    let row = table
        .lines()
        .find(|l| l.starts_with("force_mean_late_n,"))
        .unwrap();
    let written: f64 = row.split(',').nth(2).unwrap().parse().unwrap();
    assert_eq!(
        written,
        pd.metrics.late.as_ref().unwrap().force_mean_late_n.value
    );
    if std::env::var_os("IMPLAB_KEEP_SCARA_OUT").is_none() {
        std::fs::remove_dir_all(&dir).ok();
    } else {
        println!("outputs kept in {}", dir.display());
    }
}

#[test]
fn runs_are_deterministic() {
    let sc = Scenario::load(&scenario_path()).unwrap();
    let (_, fuzzy) = sc
        .cases()
        .unwrap()
        .into_iter()
        .find(|c| c.0 == "fuzzy")
        .unwrap();
    let again = implab::run::run(&fuzzy).unwrap();
    let (_, first) = comparison().iter().find(|c| c.0 == "fuzzy").unwrap();
    assert_eq!(again.trace.len(), first.trace.len());
    assert!(
        again.trace.p_m == first.trace.p_m,
        "positions differ between runs"
    );
    assert!(again.trace.contact_normal_n == first.trace.contact_normal_n);
    assert!(again.trace.tau_nm == first.trace.tau_nm);
}

#[test]
fn a_start_out_of_reach_is_an_error_at_its_key() {
    let text = std::fs::read_to_string(scenario_path()).unwrap();
    let bad = text.replace(
        "start_offset_m = [0.0, -0.02, 0.0]",
        "start_offset_m = [3.0, 0.0, 0.0]",
    );
    assert_ne!(bad, text);
    let sc = Scenario::parse(&scenario_path(), &bad).unwrap();
    let err = implab::run::run(&sc).unwrap_err().to_string();
    assert!(
        err.contains("circle.start_offset_m") && err.contains("reach"),
        "{err}"
    );
}

#[test]
fn the_robot_description_fits_the_generic_path() {
    let file = assets().join("robot.toml");
    let doc: toml::Table = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let robot: implab::scenario::RobotSection = doc["robot"].clone().try_into().unwrap();
    let joint: implab::scenario::JointSection = doc["joint"].clone().try_into().unwrap();
    let nominal: implab::scenario::NominalSection = doc["nominal"].clone().try_into().unwrap();
    // the scenario's joint gains are the description's; the MJCF has no armature
    let sc = Scenario::load(&scenario_path()).unwrap();
    assert_eq!(joint.kp_nm_rad, sc.raw.joint.kp_nm_rad);
    assert_eq!(joint.kd_nm_s_rad, sc.raw.joint.kd_nm_s_rad);
    let model = Model::from_xml(assets().join(&robot.mjcf)).unwrap();
    let armature: Vec<f64> = (0..model.nv()).map(|i| model.dof_armature()[i]).collect();
    assert_eq!(nominal.armature_kg_m2, armature);
    // the MJCF resolves in the ring environment (no pad needed) ...
    let names = robot.names();
    assert_eq!(names.tool_pad, None);
    let scene = implab_sim::Scene::resolve(&model, &names, implab_sim::EnvKind::Ring).unwrap();
    assert_eq!(model.nkey(), 1, "the start keyframe `{}`", names.keyframe);
    // ... and the URDF's base, sensor and tool-point links are the MJCF's frames
    let urdf = assets().join(&robot.urdf);
    let tool = Chain::<2>::from_urdf_file(&urdf, &robot.base, &robot.tool_point).unwrap();
    let sensor = Chain::<2>::from_urdf_file(&urdf, &robot.base, &robot.sensor_site).unwrap();
    let mut d = Data::new(Arc::new(model)).unwrap();
    d.reset_keyframe(scene.home);
    d.forward();
    let q = SVector::<f64, 2>::from_fn(|i, _| d.qpos()[scene.qpos_adr[i]]);
    for (chain, site) in [(&tool, scene.tcp), (&sensor, scene.ft_site)] {
        let x = chain.fk(&q);
        let p = Vector3::from(d.site_xpos(site));
        let r = Matrix3::from_row_slice(&d.site_xmat(site));
        assert!((x.translation.vector - p).norm() < 1e-9);
        assert!((x.rotation.to_rotation_matrix().into_inner() - r).norm() < 1e-9);
    }
}

#[test]
fn a_case_is_swept_and_the_sweep_asks_which() {
    let text = std::fs::read_to_string(scenario_path())
        .unwrap()
        .replace("../assets/", &format!("{}/assets/", root().display()))
        .replace("duration_s = 10.0", "duration_s = 2.5");
    let dir = temp_dir("scara-sweep");
    let file = dir.join("scara.toml");
    std::fs::write(&file, text).unwrap();
    // (the shared helper adds `--no-plots` to a sweep)
    let sweep = |extra: &[&str]| implab_on("sweep", &file, &dir.join("out"), extra);
    let out = sweep(&[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("--case"),
        "{stderr}"
    );
    let out = sweep(&["--case", "tdc"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("fuzzy, pd"),
        "{stderr}"
    );
    let out = sweep(&["--case", "fuzzy"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = std::fs::read_to_string(dir.join("out/summary.csv")).unwrap();
    let rows: Vec<&str> = summary.lines().collect();
    assert_eq!(rows.len(), 4, "{summary}");
    assert!(rows[0].contains("ring.radius_m"), "{}", rows[0]);
    assert!(rows[1..].iter().all(|r| r.contains(",ok,")), "{summary}");
    // the scenario's final-window figures are columns of the summary, with values
    let header: Vec<&str> = rows[0].split(',').collect();
    for name in implab::metrics::late::LATE_NAMES {
        let col = header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"));
        for r in &rows[1..] {
            let v: f64 = r.split(',').nth(col).unwrap().parse().unwrap();
            assert!(v.is_finite(), "{name} = {v} in {r}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_start_offset_is_from_the_circle_whatever_lead_in_follows() {
    // the start beside the circle's first point (0.80, 0.30) m, then a lead-in
    // onto it: the robot starts at (0.80, 0.28) m, not beside its own pose
    let text = std::fs::read_to_string(scenario_path())
        .unwrap()
        .replace("duration_s = 10.0", "duration_s = 0.5\nlead_in_s = 0.5")
        // the final window within the shortened run
        .replace("late_window_s = 2.0", "late_window_s = 0.5")
        .replace("contact_from_s = 1.5", "contact_from_s = 0.5");
    let sc = Scenario::parse(&scenario_path(), &text).unwrap();
    let (_, pd) = sc
        .cases()
        .unwrap()
        .into_iter()
        .find(|c| c.0 == "pd")
        .unwrap();
    let r = implab::run::run(&pd).unwrap();
    let p0 = r.trace.p_m[0];
    assert!(
        (p0.x - 0.80).abs() < 1e-9 && (p0.y - 0.28).abs() < 1e-9,
        "start {p0:?}"
    );
    // the lead-in starts there and ends on the circle
    assert!((r.trace.p_d_m[0] - p0).xy().norm() < 1e-9);
    let end = r.trace.t_s.iter().position(|&t| t >= 0.5 - 1e-9).unwrap();
    assert!((r.trace.p_d_m[end] - Vector3::new(0.80, 0.30, 0.09)).norm() < 1e-9);
}
