//! The Franka Emika Panda (`assets/franka_panda/`), built from the project's
//! Panda fact sheet, checked as the M1013 is: the controller's URDF against
//! the MJCF MuJoCo simulates (forward kinematics, Jacobian, gravity torques,
//! inertia, masses), both against the fact sheet's own checks (§7: the
//! zero-pose and ready-pose flange, the elbow-flip extension, the arm's
//! gravity torques, the masses), the collision settings that leave the table
//! to implab's surface law, the documented tuning rules, and the steady press
//! force of press-and-wipe against the impedance oracle, run by the `implab`
//! binary through the same code as the M1013 (only files differ).

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use implab_control::{Chain, NominalModel};
use implab_mujoco::{Data, Model};
use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, Vector3};

type Q = SVector<f64, 7>;

/// The folder of the Panda's files.
fn dir() -> PathBuf {
    common::root().join("assets/franka_panda")
}

/// The URDF chain from the base to `tip`.
fn chain(tip: &str) -> Chain<7> {
    Chain::<7>::from_urdf_file(&dir().join("panda.urdf"), "link0", tip).unwrap()
}

/// The URDF without the sensor and the tool: the bare arm of the fact sheet,
/// links 0–8, chain to the flange `link8`.
fn arm_chain() -> Chain<7> {
    let text = std::fs::read_to_string(dir().join("panda.urdf")).unwrap();
    let marker = "  <!-- AIDIN AFT200-D80 robot side";
    let (arm, _) = text.split_once(marker).expect("the tool section's marker");
    Chain::<7>::from_urdf_str(&format!("{arm}</robot>\n"), "link0", "link8").unwrap()
}

/// The scene MuJoCo simulates.
fn scene() -> Arc<Model> {
    Arc::new(Model::from_xml(dir().join("scene_table.xml")).unwrap())
}

/// A state of the scene, with the qpos and dof addresses of `joint1`…`joint7`.
struct Sim {
    model: Arc<Model>,
    data: Data,
    dofs: [usize; 7],
    qpos: [usize; 7],
}

impl Sim {
    fn new() -> Self {
        let model = scene();
        let j: [_; 7] = std::array::from_fn(|i| model.joint(&format!("joint{}", i + 1)).unwrap());
        Self {
            data: Data::new(model.clone()).unwrap(),
            dofs: j.map(|j| model.jnt_dofadr(j)),
            qpos: j.map(|j| model.jnt_qposadr(j)),
            model,
        }
    }

    /// Puts the arm at `q` (rad), everything else where it is.
    fn set(&mut self, q: &Q) {
        for i in 0..7 {
            self.data.qpos_mut()[self.qpos[i]] = q[i];
        }
    }
}

/// The radical inverse of `k` in `base`: the `k`-th point of a Halton
/// sequence's coordinate, in [0, 1).
fn halton(mut k: usize, base: usize) -> f64 {
    let (mut f, mut x) = (1.0, 0.0);
    while k > 0 {
        f /= base as f64;
        x += f * (k % base) as f64;
        k /= base;
    }
    x
}

/// `n` configurations spread evenly inside the URDF's joint limits (a Halton
/// sequence, one prime base per joint, from its `first` point on).
fn spread_poses(n: usize, first: usize) -> Vec<Q> {
    const BASES: [usize; 7] = [2, 3, 5, 7, 11, 13, 17];
    let limits = chain("tcp").joint_limits();
    (first..first + n)
        .map(|k| {
            Q::from_fn(|i, _| {
                limits[i].lower + (limits[i].upper - limits[i].lower) * halton(k, BASES[i])
            })
        })
        .collect()
}

/// The ready pose of the fact sheet (§7 check 2), rad.
fn ready() -> Q {
    use std::f64::consts::PI;
    Q::from([
        0.0,
        -PI / 4.0,
        0.0,
        -3.0 * PI / 4.0,
        0.0,
        PI / 2.0,
        PI / 4.0,
    ])
}

#[test]
fn urdf_fk_and_jacobian_match_mujoco_at_1000_poses_over_the_joint_limits() {
    let mut sim = Sim::new();
    let nv = sim.model.nv();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    // the tool point, the sensing frame and the flange: each URDF link
    // against the MJCF site of the same frame
    let frames = [
        ("tcp", "tcp"),
        ("ft_sensor", "ft_sensor"),
        ("link8", "flange"),
    ];
    let chains: Vec<_> = frames.iter().map(|(link, _)| chain(link)).collect();
    let sites: Vec<_> = frames
        .iter()
        .map(|(_, s)| sim.model.site(s).unwrap())
        .collect();
    let (mut pos, mut rot, mut jac) = (0.0f64, 0.0f64, 0.0f64);
    for q in spread_poses(1000, 1) {
        sim.set(&q);
        let data = &mut sim.data;
        data.kinematics();
        data.com_pos();
        for (c, &site) in chains.iter().zip(&sites) {
            let (pose, j) = c.fk_jacobian(&q);
            let p_mj = Vector3::from(data.site_xpos(site));
            let r_mj = Matrix3::from_row_slice(&data.site_xmat(site));
            pos = pos.max((pose.translation.vector - p_mj).amax());
            rot = rot.max((pose.rotation.to_rotation_matrix().into_inner() - r_mj).amax());
            data.jac_site(site, &mut jacp, &mut jacr);
            for (col, &d) in sim.dofs.iter().enumerate() {
                for r in 0..3 {
                    jac = jac
                        .max((j[(r, col)] - jacp[r * nv + d]).abs())
                        .max((j[(r + 3, col)] - jacr[r * nv + d]).abs());
                }
            }
        }
    }
    // measured 7.8e-16 m, 1.6e-15 and 2.2e-15
    assert!(pos < 1e-9, "frame positions differ by {pos:e} m");
    assert!(rot < 1e-9, "frame orientations differ by {rot:e}");
    assert!(jac < 1e-9, "Jacobians differ by {jac:e}");
}

#[test]
fn urdf_gravity_and_inertia_match_mujoco_at_200_poses_over_the_joint_limits() {
    let mut sim = Sim::new();
    let nv = sim.model.nv();
    // the controller's model: the URDF to the tool point (the sensor and tool
    // ride on link 7) plus the robot description's armature (none)
    let nominal = NominalModel::from_chain(&chain("tcp"));
    let mut full = Vec::new();
    let (mut g_err, mut g_max, mut m_err) = (0.0f64, 0.0f64, 0.0f64);
    for q in spread_poses(200, 1001) {
        sim.data.reset();
        sim.set(&q);
        let (data, dofs) = (&mut sim.data, &sim.dofs);
        data.forward();
        let g = nominal.gravity(&q);
        let m = nominal.mass_matrix(&q);
        data.full_inertia_into(&mut full);
        for i in 0..7 {
            g_err = g_err.max((g[i] - data.qfrc_bias()[dofs[i]]).abs());
            g_max = g_max.max(g[i].abs());
            for j in 0..7 {
                m_err = m_err.max((m[(i, j)] - full[dofs[i] * nv + dofs[j]]).abs());
            }
        }
    }
    // measured 5.0e-14 N·m, of torques up to 54.6 N·m
    assert!(g_max > 10.0, "the poses load the arm: {g_max} N·m");
    assert!(g_err < 1e-9, "gravity torques differ by {g_err:e} N·m");
    // MuJoCo's compiler keeps a `fullinertia` as principal moments and axes
    // from an iterative eigen-solver: the link tensors it rebuilds differ from
    // the written ones by up to 2.5e-8 kg·m² (link 1's Iyy of 0.70661), so
    // the inertia matrices agree to that, not to rounding (measured 2.8e-8)
    assert!(m_err < 1e-7, "inertia matrices differ by {m_err:e} kg·m²");
}

#[test]
fn flange_at_the_fact_sheets_zero_and_ready_poses() {
    let flange = chain("link8");
    // §7 check 1: (0.0880, 0, 0.9260) m, rotation diag(1, −1, −1)
    let f0: Isometry3<f64> = flange.fk(&Q::zeros());
    let p0 = f0.translation.vector;
    assert!(
        (p0 - Vector3::new(0.088, 0.0, 0.926)).amax() < 1e-12,
        "{p0}"
    );
    let r0 = f0.rotation.to_rotation_matrix().into_inner();
    assert!(
        (r0 - Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))).amax() < 1e-12,
        "{r0}"
    );
    // §7 check 2: the ready pose's flange at (0.30689, 0, 0.59028) m (the
    // sheet's five decimals)
    let p = flange.fk(&ready()).translation.vector;
    assert!(
        (p - Vector3::new(0.30689, 0.0, 0.59028)).amax() < 5e-6,
        "{p}"
    );
    // the tool, turned −π/4 about the flange's z as Franka mounts its hand,
    // has its axes along the base's there (x, −y, −z), and its point 0.0715 m
    // below the flange
    let tcp = chain("tcp").fk(&ready());
    let r = tcp.rotation.to_rotation_matrix().into_inner();
    assert!(
        (r - Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))).amax() < 1e-12,
        "{r}"
    );
    assert!((tcp.translation.vector - (p - Vector3::new(0.0, 0.0, 0.0715))).amax() < 1e-12);
}

#[test]
fn the_elbow_flip_joint_angle_extends_the_arm_most() {
    // §7 check 4: the shoulder (frame 2, at z = 0.333 m) to wrist (frame 6)
    // distance is largest at q4 = −0.467002 rad, where it is 0.71935 m
    let wrist = Chain::<6>::from_urdf_file(&dir().join("panda.urdf"), "link0", "link6").unwrap();
    let reach = |q4: f64| {
        let mut q = SVector::<f64, 6>::zeros();
        q[3] = q4;
        (wrist.fk(&q).translation.vector - Vector3::new(0.0, 0.0, 0.333)).norm()
    };
    let q4 = -0.467_002_423_653_011;
    assert!((reach(q4) - 0.71935).abs() < 5e-6, "{}", reach(q4));
    for dq in [-1e-3, 1e-3, -0.1, 0.1] {
        assert!(reach(q4 + dq) < reach(q4), "{dq}");
    }
}

#[test]
fn arm_gravity_torques_match_the_fact_sheet_within_half_a_percent() {
    // §7 check 6: links 1–7 of the Gaz et al. set, no payload, N·m
    let nominal = NominalModel::from_chain(&arm_chain());
    for (q, sheet) in [
        (Q::zeros(), [0.0, -3.434, 0.0, -3.257, 0.0, 1.694, 0.0]),
        (ready(), [0.0, -1.771, -0.644, 18.574, 0.634, 1.694, 0.0]),
    ] {
        let g = nominal.gravity(&q);
        for i in 0..7 {
            if sheet[i] == 0.0 {
                // a vertical joint axis: no gravity torque at all
                assert!(g[i].abs() < 1e-9, "joint {}: {} N·m", i + 1, g[i]);
            } else {
                let rel = (g[i] - sheet[i]) / sheet[i];
                // measured at most 0.024 % (joint 5 at the ready pose: the
                // sheet's three decimals)
                assert!(
                    rel.abs() < 0.005,
                    "joint {}: {} N·m against the sheet's {} N·m",
                    i + 1,
                    g[i],
                    sheet[i]
                );
            }
        }
    }
}

#[test]
fn masses_of_the_arm_the_tool_and_the_whole_model() {
    // §7 check 5: links 1–7 sum to 16.0621 kg
    let arm: f64 = arm_chain().inertials().iter().map(|b| b.mass_kg).sum();
    assert!((arm - 16.0621).abs() < 1e-4, "{arm} kg");
    // the controller's moving bodies: the arm plus the sensor (0.1 kg) and
    // the tool side (0.43536 kg), the same as the M1013's
    let moving: f64 = chain("tcp").inertials().iter().map(|b| b.mass_kg).sum();
    assert!(
        (moving - arm - 0.535_362_805_928_928).abs() < 1e-12,
        "{moving} kg"
    );
    // MuJoCo: the same moving mass below link0, and link0's 0.629769 kg
    // (16.6919 kg for the bare arm with its base, §7 check 5)
    let model = scene();
    let link0 = model.body("link0").unwrap();
    let link1 = model.body("link1").unwrap();
    assert!((model.body_subtreemass(link1) - moving).abs() < 1e-12);
    assert!((model.body_mass(link0) - 0.629_769).abs() < 1e-12);
    let total = model.body_subtreemass(link0);
    assert!(
        (total - 0.535_362_805_928_928 - 16.6919).abs() < 1e-4,
        "{total} kg"
    );
}

#[test]
fn home_keyframe_holds_the_tool_above_the_table_and_the_pad_off_it() {
    let model = scene();
    let mut data = Data::new(model.clone()).unwrap();
    data.reset_keyframe(model.key("home").unwrap());
    data.kinematics();
    // the tool point 0.20 m above the table surface centre (0.55, 0, 0.10),
    // pointing down, its x along the table's x
    let tcp = model.site("tcp").unwrap();
    let p = Vector3::from(data.site_xpos(tcp));
    assert!((p - Vector3::new(0.55, 0.0, 0.30)).amax() < 1e-11, "{p}");
    let r = Matrix3::from_row_slice(&data.site_xmat(tcp));
    assert!(
        (r - Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))).amax() < 1e-11,
        "{r}"
    );
    let table = model.body("table").unwrap();
    assert_eq!(model.body_pos(table), [0.55, 0.0, 0.1]);
    // no robot or tool geom collides with the table or the floor: the table
    // surface acts on the pad through implab's law, not MuJoCo's contact
    let robot = model.body("link0").unwrap();
    let (ct, ca) = (model.geom_contype(), model.geom_conaffinity());
    let names = ["table_top", "table_plane", "floor"];
    let env: Vec<usize> = names
        .iter()
        .map(|n| model.geom(n).unwrap().index())
        .collect();
    let mut robot_geoms = 0;
    for g in model.geoms() {
        if !model.body_in_subtree(model.geom_body(g), robot) {
            continue;
        }
        robot_geoms += 1;
        for &e in &env {
            let i = g.index();
            assert_eq!(
                (ct[i] & ca[e]) | (ct[e] & ca[i]),
                0,
                "{:?} collides with {:?}",
                model.geom_name(g),
                names
            );
        }
    }
    assert!(robot_geoms > 15, "{robot_geoms} robot geoms");
    assert!(model.geom("tool_pad").is_ok());
}

/// `key = [numbers]` of `section` in a TOML file.
fn toml_array(file: &Path, section: &str, key: &str) -> Vec<f64> {
    let doc: toml::Table = std::fs::read_to_string(file).unwrap().parse().unwrap();
    doc[section][key]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect()
}

/// The working pose of the documented tuning rules (README §10): the middle of
/// the wiped strip at press depth, the posture joint at its posture.
fn working_pose() -> Q {
    Q::from([
        -0.090_659_887_201,
        0.479_630_457_208,
        0.0,
        -2.199_168_919_441,
        0.0,
        2.678_799_376_649,
        0.694_738_276_197,
    ])
}

#[test]
fn tdc_m_bar_and_joint_gains_follow_their_documented_rules() {
    let qw = working_pose();
    let tool = chain("tcp").fk(&qw);
    // table (0.55, 0, 0.10), strip at table y −0.05, 10 mm deep, tool down
    let p = tool.translation.vector;
    assert!((p - Vector3::new(0.55, -0.05, 0.09)).amax() < 1e-9, "{p}");
    let r = tool.rotation.to_rotation_matrix().into_inner();
    assert!((r - Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))).amax() < 1e-9);
    // the task there: six Cartesian rows and joint3's posture row, regular
    // (the augmented Jacobian's smallest singular value, measured 0.213)
    let j = chain("tcp").jacobian(&qw);
    let task =
        SMatrix::<f64, 7, 7>::from_fn(|r, c| if r < 6 { j[(r, c)] } else { f64::from(c == 2) });
    let sigma = task.singular_values().min();
    assert!(sigma > 0.1, "{sigma}");
    // the inertia each joint meets when the others move freely, 1/(M⁻¹)_jj,
    // of the controller's model (URDF plus the description's armature)
    let robot = dir().join("robot.toml");
    let armature = Q::from_column_slice(&toml_array(&robot, "nominal", "armature_kg_m2"));
    let nominal = NominalModel::from_chain(&chain("tcp"))
        .with_armature(armature)
        .unwrap();
    let m: SMatrix<f64, 7, 7> = nominal.mass_matrix(&qw);
    let m_inv = m.try_inverse().unwrap();
    let inertia = Q::from_fn(|j, _| 1.0 / m_inv[(j, j)]);
    let close = |what: &str, file: &[f64], rule: Q| {
        for j in 0..7 {
            assert!(
                (file[j] / rule[j] - 1.0).abs() < 0.005,
                "{what}[{j}] = {} against the rule's {}",
                file[j],
                rule[j]
            );
        }
    };
    // M̄ = ½·1/(M⁻¹)_jj in every Panda TDC scenario
    for s in [
        "panda_press_and_wipe",
        "panda_press_and_hold",
        "panda_impedance_response",
    ] {
        let file = common::root().join(format!("scenarios/{s}.toml"));
        close("m_bar", &toml_array(&file, "tdc", "m_bar"), inertia * 0.5);
    }
    // joint loops at ω = 30 rad/s: kp = I·ω², ki = kp·ω/10, kd = 2·I·ω
    let w = 30.0;
    close(
        "kp",
        &toml_array(&robot, "joint", "kp_nm_rad"),
        inertia * w * w,
    );
    close(
        "ki",
        &toml_array(&robot, "joint", "ki_nm_rad_s"),
        inertia * w.powi(3) / 10.0,
    );
    close(
        "kd",
        &toml_array(&robot, "joint", "kd_nm_s_rad"),
        inertia * 2.0 * w,
    );
}

/// Runs a shipped Panda scenario with the `implab` binary and returns the
/// columns `names` of its trace over `window` (s).
fn run_trace(scenario: &str, window: std::ops::Range<f64>, names: &[&str]) -> Vec<Vec<f64>> {
    let out = common::temp_dir(scenario);
    let file = common::root().join(format!("scenarios/{scenario}.toml"));
    let run = common::implab_on("run", &file, &out, &[]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let mut trace = csv::Reader::from_path(out.join("trace.csv")).unwrap();
    let header = trace.headers().unwrap().clone();
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let t = col("t_s");
    let cols: Vec<usize> = names.iter().map(|n| col(n)).collect();
    let mut values = vec![Vec::new(); names.len()];
    for row in trace.records() {
        let row = row.unwrap();
        let at = |c: usize| row[c].parse::<f64>().unwrap();
        if window.contains(&at(t)) {
            for (v, &c) in values.iter_mut().zip(&cols) {
                v.push(at(c));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    values
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// K_d·k_e/(K_d + k_e)·depth of the shipped Panda scenarios (all use
/// K_d = 1000 N/m, k_e = 1e5 N/m, 10 mm): 9.901 N.
fn oracle(scenario: &str) -> f64 {
    let file = common::root().join(format!("scenarios/{scenario}.toml"));
    let k_d = toml_array(&file, "impedance", "stiffness_n_m")[2];
    let doc: toml::Table = std::fs::read_to_string(&file).unwrap().parse().unwrap();
    let k_e = doc["table"]["stiffness_n_m"].as_float().unwrap();
    let depth = doc["trajectory"]["press_depth_m"].as_float().unwrap();
    k_d * k_e / (k_d + k_e) * depth
}

#[test]
fn press_and_wipe_holds_the_oracle_force_within_one_percent() {
    // the last half of the press hold before the wipe (approach 2 s, descend
    // 2 s, press 1 s), as tests/press_and_wipe.rs for the M1013
    let names = ["contact_normal_n", "f_int_meas_fz_n", "f_int_true_fz_n"];
    let v = run_trace("panda_press_and_wipe", 4.5..5.0, &names);
    assert!(v[0].len() > 100);
    assert!(v[0].iter().all(|&f| f > 0.5), "contact held");
    let (force, oracle) = (mean(&v[0]), oracle("panda_press_and_wipe"));
    // measured 9.9113 N against 9.9010 N (+0.10 %)
    assert!(
        (force - oracle).abs() < 0.01 * oracle,
        "steady normal force {force:.4} N, oracle {oracle:.4} N"
    );
    // the controller's F_int (the AFT200 reading, tool-compensated) agrees
    // with the contact on average; the robot pushes the table down
    let (meas, truth) = (mean(&v[1]), mean(&v[2]));
    assert!(
        (meas - truth).abs() < 0.02 * truth.abs(),
        "{meas} N, {truth} N"
    );
    assert!(truth < 0.0, "{truth} N");
}

#[test]
fn press_and_wipe_under_dbic_holds_the_oracle_force_less_the_unmodelled_friction() {
    let v = run_trace("panda_press_and_wipe_dbic", 4.5..5.0, &["contact_normal_n"]);
    assert!(v[0].iter().all(|&f| f > 0.5), "contact held");
    let (force, oracle) = (mean(&v[0]), oracle("panda_press_and_wipe_dbic"));
    // measured 9.7024 N (−2.0 %): DB-IC's model has no joint friction, and
    // at rest the joints' Coulomb friction (MJCF frictionloss) holds part of
    // the press; with frictionloss 0 the same run holds 9.9006 N (README §11)
    assert!(
        force < oracle && (force - oracle).abs() < 0.03 * oracle,
        "steady normal force {force:.4} N, oracle {oracle:.4} N"
    );
}

#[test]
fn every_panda_scenario_names_the_panda_and_has_ci_bounds() {
    for s in [
        "panda_press_and_wipe",
        "panda_press_and_wipe_dbic",
        "panda_press_and_hold",
        "panda_impedance_response",
    ] {
        let file = common::root().join(format!("scenarios/{s}.toml"));
        let doc: toml::Table = std::fs::read_to_string(&file).unwrap().parse().unwrap();
        assert_eq!(
            doc["robot"]["description"].as_str(),
            Some("../assets/franka_panda/robot.toml"),
            "{s}"
        );
        let expect = doc["expect"].as_table().unwrap();
        assert!(expect.len() >= 3 && expect.contains_key("diverged"), "{s}");
    }
}
