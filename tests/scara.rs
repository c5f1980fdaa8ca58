//! Paper 001's SCARA experiment: the assets, the scenario, and both controllers.
//!
//! - the URDF chain (controller) and the MJCF (simulator) agree on the tool
//!   point's pose, Jacobian and mass matrix at random configurations;
//! - the SCARA models compile and step without a MuJoCo warning;
//! - the scenario parses, strict errors name file, line and key;
//! - both controllers run the scenario without divergence, and under plain PD
//!   the steady force over the last 2 s is within 10 % of 4 N.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use implab::scara::{self, ScaraComparison, ScaraScenario};
use implab_control::{Chain, NominalModel};
use implab_mujoco::{handlers, total_warnings, Data, Model};
use nalgebra::{Matrix3, SVector, Vector3};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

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
        let m_mj = data.full_inertia();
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
    let sc = ScaraScenario::load(&scenario_path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sc.raw.kind, implab::kinds::ScenarioKind::Scara);
    assert_eq!(sc.raw.force.desired_n, 4.0);
    assert_eq!(sc.raw.force.step_time_s, 1.5);
    let text = std::fs::read_to_string(scenario_path()).unwrap();

    // an unknown key
    let bad = text.replace("[surface]\n", "[surface]\nstifness = 3\n");
    let err = ScaraScenario::parse(&scenario_path(), &bad).unwrap_err();
    let line = bad.lines().position(|l| l.starts_with("stifness")).unwrap() + 1;
    assert_eq!(err.line, Some(line), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("scara_fuzzy_vs_pd.toml") && msg.contains("stifness"),
        "{msg}"
    );

    // a bad value
    let bad = text.replace("stiffness_n_m = 5000.0", "stiffness_n_m = -5.0");
    let err = ScaraScenario::parse(&scenario_path(), &bad).unwrap_err();
    let line = bad
        .lines()
        .position(|l| l.starts_with("stiffness_n_m"))
        .unwrap()
        + 1;
    assert_eq!(err.line, Some(line), "{err}");
    assert!(err.to_string().contains("surface.stiffness_n_m"), "{err}");

    // the kind must be scara
    let bad = text.replace("kind = \"scara\"", "kind = \"m1013\"");
    let err = ScaraScenario::parse(&scenario_path(), &bad).unwrap_err();
    assert!(err.to_string().contains("`kind`"), "{err}");
    let bad = text.replace("kind = \"scara\"\n", "");
    let err = ScaraScenario::parse(&scenario_path(), &bad).unwrap_err();
    assert!(err.to_string().contains("kind"), "{err}");
}

/// Both runs of the shipped scenario, computed once for the tests below.
fn comparison() -> &'static ScaraComparison {
    static CMP: OnceLock<ScaraComparison> = OnceLock::new();
    CMP.get_or_init(|| {
        let sc = ScaraScenario::load(&scenario_path()).unwrap();
        let cmp = scara::run(&sc).unwrap();
        for line in cmp.summary_lines() {
            println!("{line}");
        }
        cmp
    })
}

#[test]
fn both_controllers_run_without_divergence() {
    let cmp = comparison();
    for run in [&cmp.pd, &cmp.fuzzy] {
        assert!(
            run.divergence.is_none(),
            "{}: {:?}",
            run.controller.name(),
            run.divergence
        );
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
        assert!(late_max < 0.01, "{}: {late_max} m", run.controller.name());
    }
}

#[test]
fn pd_holds_4_n_within_10_percent_over_the_last_2_s() {
    let cmp = comparison();
    for run in [&cmp.pd, &cmp.fuzzy] {
        let t = &run.trace;
        let t_end = *t.t_s.last().unwrap();
        let late: Vec<f64> = (0..t.len())
            .filter(|&i| t.t_s[i] >= t_end - 2.0)
            .map(|i| t.contact_normal_n[i])
            .collect();
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        let worst = late.iter().map(|f| (f - 4.0).abs()).fold(0.0, f64::max);
        println!(
            "{}: mean force over the last 2 s {mean:.4} N, worst deviation {worst:.4} N",
            run.controller.name()
        );
        if run.controller == scara::ScaraController::Pd {
            assert!((mean - 4.0).abs() < 0.4, "PD mean force {mean} N");
            assert!(worst < 0.4, "PD force leaves 4 N ± 10 %: {worst} N");
        }
    }
}

#[test]
fn outputs_are_written() {
    let cmp = comparison();
    let sc = ScaraScenario::load(&scenario_path()).unwrap();
    let dir = std::env::temp_dir().join(format!("implab-scara-{}", std::process::id()));
    scara::write_outputs(&sc, cmp, &dir).unwrap();
    for f in [
        "comparison.csv",
        "xy_t.png",
        "force.png",
        "path_pd.png",
        "path_fuzzy.png",
        "errors.png",
        "gains.png",
        "scenario.toml",
        "pd/trace.csv",
        "pd/scara.csv",
        "pd/metrics.csv",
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
    assert!(table.starts_with("metric,pd,fuzzy\n"), "{table}");
    assert!(table.contains("\npos_converge_s,") && table.contains("\nforce_converge_s,"));
    if std::env::var_os("IMPLAB_KEEP_SCARA_OUT").is_none() {
        std::fs::remove_dir_all(&dir).ok();
    } else {
        println!("outputs kept in {}", dir.display());
    }
}

#[test]
fn runs_are_deterministic_and_kind_is_recognised() {
    let sc = ScaraScenario::load(&scenario_path()).unwrap();
    assert!(scara::is_scara_scenario(&sc.text));
    let m1013 = std::fs::read_to_string(root().join("scenarios/press_and_wipe.toml")).unwrap();
    assert!(!scara::is_scara_scenario(&m1013));
    let model = scara::load_model(&sc).unwrap();
    let again = scara::run_controller(&sc, model, scara::ScaraController::Fuzzy).unwrap();
    let first = &comparison().fuzzy;
    assert_eq!(again.trace.len(), first.trace.len());
    assert!(
        again.trace.p_m == first.trace.p_m,
        "positions differ between runs"
    );
    assert!(again.trace.contact_normal_n == first.trace.contact_normal_n);
    assert!(again.trace.tau_nm == first.trace.tau_nm);
}

/// The sensitivity of the comparison to the bands, the sensor, the start, the
/// gains and the wall position (prints a table; `cargo test --release --test
/// scara -- --ignored --nocapture`).
#[test]
#[ignore]
fn sensitivity_of_the_comparison() {
    let base = std::fs::read_to_string(scenario_path()).unwrap();
    let variants: Vec<(&str, Vec<(&str, &str)>)> = vec![
        ("shipped", vec![]),
        (
            "force band 0.2 N",
            vec![("force_band_n = 0.5", "force_band_n = 0.2")],
        ),
        (
            "pos band 1 mm",
            vec![("pos_band_m = 0.002", "pos_band_m = 0.001")],
        ),
        (
            "bands 5 mm / 1 N",
            vec![
                ("pos_band_m = 0.002", "pos_band_m = 0.005"),
                ("force_band_n = 0.5", "force_band_n = 1.0"),
            ],
        ),
        (
            "ideal sensor",
            vec![("preset = \"measured\"", "preset = \"ideal\"")],
        ),
        (
            "ideal sensor, force band 0.2 N",
            vec![
                ("preset = \"measured\"", "preset = \"ideal\""),
                ("force_band_n = 0.5", "force_band_n = 0.2"),
            ],
        ),
        (
            "start on the circle",
            vec![(
                "start_offset_m = [0.0, -0.02]",
                "start_offset_m = [0.0, 0.0]",
            )],
        ),
        (
            "start at the centre",
            vec![(
                "start_offset_m = [0.0, -0.02]",
                "start_offset_m = [0.0, -0.3]",
            )],
        ),
        (
            "PD at the fuzzy's steady gains",
            vec![
                ("kp_nm_rad = [4000.0, 600.0]", "kp_nm_rad = [5200.0, 780.0]"),
                ("kd_nm_s_rad = [200.0, 30.0]", "kd_nm_s_rad = [266.7, 40.0]"),
                (
                    "damping_n_s_m = [150.0, 120.0]",
                    "damping_n_s_m = [136.5, 108.0]",
                ),
                (
                    "stiffness_tangential_n_m = 3000.0",
                    "stiffness_tangential_n_m = 2250.0",
                ),
            ],
        ),
        (
            "soft joint PD (Kp/10, Kd/sqrt 10)",
            vec![
                ("kp_nm_rad = [4000.0, 600.0]", "kp_nm_rad = [400.0, 60.0]"),
                ("kd_nm_s_rad = [200.0, 30.0]", "kd_nm_s_rad = [63.2, 9.5]"),
            ],
        ),
        (
            "normal B x5",
            vec![(
                "damping_n_s_m = [150.0, 120.0]",
                "damping_n_s_m = [750.0, 120.0]",
            )],
        ),
        (
            "normal B x30",
            vec![(
                "damping_n_s_m = [150.0, 120.0]",
                "damping_n_s_m = [4500.0, 120.0]",
            )],
        ),
        (
            "wall 3 mm beyond the plan",
            vec![(
                "half_height_m = 0.03",
                "half_height_m = 0.03\nradius_m = 0.303",
            )],
        ),
    ];
    let figs = [
        "pos_converge_s",
        "force_converge_s",
        "force_settle_s",
        "force_overshoot_pct",
        "impact_peak_n",
        "force_err_rms_n",
        "pos_err_rms_late_m",
    ];
    for (name, subs) in variants {
        let mut text = base.clone();
        for (a, b) in &subs {
            assert!(text.contains(a), "{a}");
            text = text.replace(a, b);
        }
        let sc = ScaraScenario::parse(&scenario_path(), &text).unwrap();
        let cmp = scara::run(&sc).unwrap();
        let get = |run: &scara::ScaraRun, f: &str| {
            run.rows()
                .into_iter()
                .find(|r| r.0 == f)
                .map_or(f64::NAN, |r| r.1)
        };
        let mut line = format!("{name:<36}");
        for f in figs {
            line += &format!(" {f}: {:.4e}/{:.4e}", get(&cmp.pd, f), get(&cmp.fuzzy, f));
        }
        if cmp.diverged() {
            line += " DIVERGED";
        }
        println!("{line}");
    }
}

#[test]
fn a_start_out_of_reach_is_a_typed_error_at_its_key() {
    let text = std::fs::read_to_string(scenario_path()).unwrap();
    let bad = text.replace(
        "start_offset_m = [0.0, -0.02]",
        "start_offset_m = [3.0, 0.0]",
    );
    assert_ne!(bad, text);
    let sc = ScaraScenario::parse(&scenario_path(), &bad).unwrap();
    let model = scara::load_model(&sc).unwrap();
    let err = scara::run_controller(&sc, model, scara::ScaraController::Pd).unwrap_err();
    let scara::ScaraError::Scenario(e) = &err else {
        panic!("not a scenario error: {err}")
    };
    let line = bad
        .lines()
        .position(|l| l.starts_with("start_offset_m"))
        .unwrap()
        + 1;
    assert_eq!(e.line, Some(line), "{err}");
    assert!(
        e.message.contains("path.start_offset_m") && e.message.contains("reach"),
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
    // the joint gains are the scenario's PD gains; the MJCF has no armature
    let sc = ScaraScenario::load(&scenario_path()).unwrap();
    assert_eq!(joint.kp_nm_rad, sc.raw.pd.kp_nm_rad.to_vec());
    assert_eq!(joint.kd_nm_s_rad, sc.raw.pd.kd_nm_s_rad.to_vec());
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
