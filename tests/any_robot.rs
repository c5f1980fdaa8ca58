//! Robots the code has never seen run through the same path as the M1013:
//! only model files and a robot description change, no Rust. Each is written
//! to a temporary folder with its own `robot.toml`, as a user adding an arm
//! would:
//! - the M1013's models with every name changed (joints, actuators, base,
//!   sensor site and sensors, tool body, pad, tool point, keyframe);
//! - a five-joint arm: the M1013 with its last wrist joint welded (removed
//!   from the MJCF, `fixed` in the URDF), regulating five task axes (x, y, z,
//!   rx, ry; the welded joint was the rotation about the tool axis);
//! - a seven-joint arm: the M1013 with a roll joint added to its upper arm
//!   (an S-R-S-like shoulder of yaw, pitch and roll), regulating all six
//!   Cartesian axes and holding the roll at a posture (`robot.posture_joints`)
//!   other than its start, so the arm must move through its self-motion while
//!   it holds the tool.

mod common;

use std::path::Path;

use implab::scenario::Scenario;

/// Every name of the M1013's models, and the name the renamed arm gives it.
const RENAMES: [(&str, &str); 10] = [
    ("joint_", "axis_"),
    ("act_", "drive_"),
    ("ft_sensor", "wrench_frame"),
    ("ft_force", "load_force"),
    ("ft_torque", "load_torque"),
    ("tcp", "brush_tip"),
    ("wiper", "brush"),
    ("tool_pad", "bristles"),
    ("\"home\"", "\"ready\""),
    ("base_link", "pedestal"),
];

/// The renamed arm's folder: the M1013's models with every name changed.
fn renamed_arm(dir: &Path) {
    let src = common::root().join("assets/doosan_m1013");
    for f in ["m1013.xml", "scene_table.xml", "m1013.urdf"] {
        let mut text = std::fs::read_to_string(src.join(f)).unwrap();
        for (from, to) in RENAMES {
            text = text.replace(from, to);
        }
        std::fs::write(dir.join(f), text).unwrap();
    }
    std::fs::write(
        dir.join("robot.toml"),
        r#"[robot]
mjcf = "scene_table.xml"
urdf = "m1013.urdf"
joints = ["axis_1", "axis_2", "axis_3", "axis_4", "axis_5", "axis_6"]
actuators = ["drive_1", "drive_2", "drive_3", "drive_4", "drive_5", "drive_6"]
base = "pedestal"
flange = "link_6"
sensor_site = "wrench_frame"
force_sensor = "load_force"
torque_sensor = "load_torque"
tool_body = "brush"
tool_pad = "bristles"
tool_point = "brush_tip"
keyframe = "ready"
task_axes = ["x", "y", "z", "rx", "ry", "rz"]

[nominal]
armature_kg_m2 = [4.956, 4.956, 1.839, 0.633664, 0.633664, 0.63424]
"#,
    )
    .unwrap();
}

/// The M1013's names of everything but its joints and actuators, in a
/// robot description's `[robot]` section.
const M1013_NAMES: &str = r#"base = "base_link"
flange = "link_6"
sensor_site = "ft_sensor"
force_sensor = "ft_force"
torque_sensor = "ft_torque"
tool_body = "wiper"
tool_pad = "tool_pad"
tool_point = "tcp"
keyframe = "home"
"#;

/// The five-joint arm's folder: MJCF scene, URDF and robot description.
fn five_joint_arm(dir: &Path) {
    let src = common::root().join("assets/doosan_m1013");
    let read = |f: &str| std::fs::read_to_string(src.join(f)).unwrap();
    // the MJCF: no joint_6, no act_6; link_6 moves with link_5
    let mjcf: String = read("m1013.xml")
        .lines()
        .filter(|l| !l.contains("name=\"joint_6\"") && !l.contains("name=\"act_6\""))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(mjcf, read("m1013.xml"));
    std::fs::write(dir.join("m1013.xml"), mjcf).unwrap();
    // the keyframe loses the sixth joint's position
    let scene = read("scene_table.xml");
    let (head, rest) = scene.split_once("qpos=\"").unwrap();
    let (qpos, tail) = rest.split_once('"').unwrap();
    let mut q: Vec<&str> = qpos.split_whitespace().collect();
    q.remove(5);
    std::fs::write(
        dir.join("scene_table.xml"),
        format!("{head}qpos=\"{}\"{tail}", q.join(" ")),
    )
    .unwrap();
    let urdf = read("m1013.urdf").replace(
        "<joint name=\"joint_6\" type=\"revolute\">",
        "<joint name=\"joint_6\" type=\"fixed\">",
    );
    std::fs::write(dir.join("arm5.urdf"), urdf).unwrap();
    std::fs::write(
        dir.join("robot.toml"),
        format!(
            r#"[robot]
mjcf = "scene_table.xml"
urdf = "arm5.urdf"
joints = ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5"]
actuators = ["act_1", "act_2", "act_3", "act_4", "act_5"]
{M1013_NAMES}task_axes = ["x", "y", "z", "rx", "ry"]

[nominal]
armature_kg_m2 = [4.956, 4.956, 1.839, 0.633664, 0.633664]
"#
        ),
    )
    .unwrap();
}

/// The seven-joint arm's folder: the M1013 with `joint_2r`, a roll about the
/// upper arm's long axis (link_2's x axis through joint_2's centre), added
/// after joint_2. MuJoCo applies a body's joints in order, so link_2's frame
/// is R_z(q_2)·R_x(q_2r); the URDF splits link_2 with a massless link between
/// the two joints to say the same.
fn seven_joint_arm(dir: &Path, posture: &str) {
    let src = common::root().join("assets/doosan_m1013");
    let read = |f: &str| std::fs::read_to_string(src.join(f)).unwrap();
    let joint_2 = "<joint name=\"joint_2\" type=\"hinge\" axis=\"0 0 1\" range=\"-6.2832 6.2832\" armature=\"4.956\" damping=\"5\" frictionloss=\"2\"/>";
    let act_2 = "<motor name=\"act_2\" joint=\"joint_2\" gear=\"1\" ctrllimited=\"true\" ctrlrange=\"-346 346\"/>";
    let mjcf = read("m1013.xml");
    assert!(mjcf.contains(joint_2) && mjcf.contains(act_2));
    let mjcf = mjcf
        .replace(
            joint_2,
            &format!(
                "{joint_2}\n<joint name=\"joint_2r\" type=\"hinge\" axis=\"1 0 0\" \
                 range=\"-3.1416 3.1416\" armature=\"1.839\" damping=\"3\" frictionloss=\"1\"/>"
            ),
        )
        .replace(
            act_2,
            &format!(
                "{act_2}\n<motor name=\"act_2r\" joint=\"joint_2r\" gear=\"1\" \
                 ctrllimited=\"true\" ctrlrange=\"-163 163\"/>"
            ),
        );
    std::fs::write(dir.join("m1013.xml"), mjcf).unwrap();
    // the keyframe: the roll starts at 0, where the arm is the M1013
    let scene = read("scene_table.xml");
    let (head, rest) = scene.split_once("qpos=\"").unwrap();
    let (qpos, tail) = rest.split_once('"').unwrap();
    let mut q: Vec<&str> = qpos.split_whitespace().collect();
    q.insert(2, "0");
    std::fs::write(
        dir.join("scene_table.xml"),
        format!("{head}qpos=\"{}\"{tail}", q.join(" ")),
    )
    .unwrap();
    let urdf = read("m1013.urdf");
    let child = "<parent link=\"link_1\"/>\n    <child link=\"link_2\"/>";
    assert!(urdf.contains(child));
    let urdf = urdf
        .replace(
            child,
            "<parent link=\"link_1\"/>\n    <child link=\"link_2_pitch\"/>",
        )
        .replace(
            "<joint name=\"joint_3\" type=\"revolute\">",
            r#"<link name="link_2_pitch"/>
  <joint name="joint_2r" type="revolute">
    <parent link="link_2_pitch"/>
    <child link="link_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="163" velocity="3.1416"/>
    <dynamics damping="3" friction="1"/>
  </joint>
  <joint name="joint_3" type="revolute">"#,
        );
    std::fs::write(dir.join("arm7.urdf"), urdf).unwrap();
    std::fs::write(
        dir.join("robot.toml"),
        format!(
            r#"[robot]
mjcf = "scene_table.xml"
urdf = "arm7.urdf"
joints = ["joint_1", "joint_2", "joint_2r", "joint_3", "joint_4", "joint_5", "joint_6"]
actuators = ["act_1", "act_2", "act_2r", "act_3", "act_4", "act_5", "act_6"]
{M1013_NAMES}task_axes = ["x", "y", "z", "rx", "ry", "rz"]
posture_joints = ["joint_2r"]
{posture}

[nominal]
armature_kg_m2 = [4.956, 4.956, 1.839, 1.839, 0.633664, 0.633664, 0.63424]

[joint]
kp_nm_rad = [7200.0, 7200.0, 2700.0, 2700.0, 630.0, 630.0, 630.0]
ki_nm_rad_s = [21600.0, 21600.0, 8100.0, 8100.0, 1890.0, 1890.0, 1890.0]
kd_nm_s_rad = [480.0, 480.0, 180.0, 180.0, 42.0, 42.0, 42.0]
"#
        ),
    )
    .unwrap();
}

/// The press-and-hold scenario (shortened) on the arm described in `dir`,
/// with `m_bar` for its joint count, under the inner loop `inner`.
fn scenario(dir: &Path, m_bar: &str, inner: &str) -> Scenario {
    let text = common::short_scenario_text()
        .replace(
            &format!(
                "{}/assets/doosan_m1013/robot.toml",
                common::root().display()
            ),
            &dir.join("robot.toml").display().to_string(),
        )
        .replace("m_bar = [1.0, 1.0, 0.5, 0.1, 0.1, 0.1]", m_bar)
        .replace(
            "[tdc]",
            &format!("[controller]\ninner = \"{inner}\"\n\n[tdc]"),
        );
    let path = dir.join("press_and_hold.toml");
    std::fs::write(&path, &text).unwrap();
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The mean normal force (N) over the last half of the press hold, and
/// whether contact held through it.
fn press_force(sc: &Scenario, result: &implab::run::RunResult) -> (f64, bool) {
    let tr = sc.raw.trajectory.as_ref().unwrap();
    let hold_end = tr.approach_s + tr.descend_s + tr.press_s;
    let window = (hold_end - 0.5 * tr.press_s)..hold_end;
    let f: Vec<f64> = (0..result.trace.len())
        .filter(|&k| window.contains(&result.trace.t_s[k]))
        .map(|k| result.trace.contact_normal_n[k])
        .collect();
    assert!(f.len() > 100);
    (
        f.iter().sum::<f64>() / f.len() as f64,
        f.iter().all(|&v| v > 0.5),
    )
}

/// Runs the shortened press-and-hold on the arm in `dir` and holds its steady
/// normal force to the oracle K_d·k_e/(K_d + k_e)·depth within 5 %.
fn holds_the_oracle_force(
    dir: &Path,
    m_bar: &str,
    inner: &str,
    joints: usize,
) -> implab::run::RunResult {
    let sc = scenario(dir, m_bar, inner);
    assert_eq!(sc.raw.robot.n_joints(), joints);
    let result = implab::run::run(&sc).unwrap();
    assert!(result.divergence.is_none(), "{:?}", result.divergence);
    assert!(result.trace.q_rad.iter().all(|q| q.len() == joints));
    let r = &sc.raw;
    let (k_d, k_e) = (
        r.impedance.stiffness_n_m[2],
        r.table.as_ref().unwrap().stiffness_n_m,
    );
    let oracle = k_d * k_e / (k_d + k_e) * r.trajectory.as_ref().unwrap().press_depth_m;
    let (mean, held) = press_force(&sc, &result);
    assert!(held, "contact held through the press");
    assert!(
        (mean - oracle).abs() < 0.05 * oracle,
        "steady normal force {mean:.3} N, oracle {oracle:.3} N"
    );
    result
}

#[test]
fn a_renamed_arm_holds_the_oracle_force_through_the_same_loop() {
    let dir = common::temp_dir("renamed-arm");
    renamed_arm(&dir);
    // measured 9.919 N against the oracle's 9.901 N
    holds_the_oracle_force(&dir, "m_bar = [1.0, 1.0, 0.5, 0.1, 0.1, 0.1]", "tdc", 6);
}

#[test]
fn a_five_joint_arm_holds_the_oracle_force_and_leaves_its_free_rotation_free() {
    let dir = common::temp_dir("arm5");
    five_joint_arm(&dir);
    // measured 9.922 N against the oracle's 9.901 N
    let result = holds_the_oracle_force(&dir, "m_bar = [1.0, 1.0, 0.5, 0.1, 0.1]", "tdc", 5);
    // the rotation about the tool axis is the kinematics': the plan keeps the
    // start's turn about the table's normal (the arm does not regulate it),
    // and on the way to the press point the tool turns away from it by about
    // 0.1 rad (measured 0.107 rad), two orders above the regulated tilt, which
    // stays on the plan (measured |rx|, |ry| below 1e-4 rad in the press)
    let tr = &result.trace;
    let last = tr.len() - 1;
    let press = (0..tr.len()).filter(|&k| (1.75..2.0).contains(&tr.t_s[k]));
    let tilt = press
        .map(|k| tr.rot_err_rad[k].xy().norm())
        .fold(0.0, f64::max);
    assert!(tilt < 1e-3, "tilt error {tilt} rad");
    assert!(
        tr.rot_err_rad[last].z.abs() > 2e-2,
        "{}",
        tr.rot_err_rad[last]
    );
}

#[test]
fn a_description_that_does_not_fit_the_model_is_refused_by_name() {
    let dir = common::temp_dir("arm5-bad");
    five_joint_arm(&dir);
    let sc = scenario(&dir, "m_bar = [1.0, 1.0, 0.5, 0.1, 0.1]", "tdc");
    let doc = sc.doc.clone();
    let run = |doc: &toml::Table| -> String {
        let text = toml::to_string(doc).unwrap();
        let path = dir.join("bad.toml");
        std::fs::write(&path, text).unwrap();
        match Scenario::load(&path) {
            Err(e) => e.to_string(),
            Ok(sc) => implab::run::run(&sc).unwrap_err().to_string(),
        }
    };
    // six joint names for a five-joint arm: the joint no model has
    let mut six = doc.clone();
    six["robot"]["joints"]
        .as_array_mut()
        .unwrap()
        .push("joint_6".into());
    let e = run(&six);
    assert!(
        e.contains("robot.actuators") && e.contains("6 joints"),
        "{e}"
    );
    // a per-joint array of the wrong length names its key
    let mut m_bar = doc.clone();
    m_bar["tdc"]["m_bar"] = toml::Value::Array(vec![1.0.into(); 6]);
    let e = run(&m_bar);
    assert!(e.contains("tdc.m_bar") && e.contains("5 joints"), "{e}");
    // a name the MJCF does not hold
    let mut site = doc.clone();
    site["robot"]["tool_point"] = "tool_tip".into();
    let e = run(&site);
    assert!(e.contains("tool_tip"), "{e}");
    // an actuator on another joint than its joint's
    let mut swapped = doc.clone();
    let acts = swapped["robot"]["actuators"].as_array_mut().unwrap();
    acts.swap(0, 1);
    let e = run(&swapped);
    assert!(e.contains("does not act on joint"), "{e}");
}

/// `m_bar` of the seven-joint arm (the roll joint as joint 3).
const M_BAR_7: &str = "m_bar = [1.0, 1.0, 0.5, 0.5, 0.1, 0.1, 0.1]";

#[test]
fn a_seven_joint_arm_holds_the_oracle_force_while_its_posture_moves_through_the_self_motion() {
    let dir = common::temp_dir("arm7");
    // the roll starts at 0 and is held at 0.3 rad: the other joints must
    // compensate its whole motion, with the tool on its plan
    seven_joint_arm(&dir, "posture_q_rad = [0.3]");
    // every loop with an integral action or a model (plain joint PD and fuzzy
    // PD, position loops without one, yield to the contact: 9.10 N); the
    // orientation bound per loop: the joint PID is a position loop that
    // yields to the contact until its integral catches up (the six-joint
    // M1013 under it, same scenario and window: 1.86e-3 rad)
    for (inner, tilt_max) in [
        ("tdc", 1e-4),
        ("tdc_pid", 1e-3),
        ("dbic", 1e-3),
        ("joint_pid", 2.5e-3),
    ] {
        // the press force within 5 % of the oracle's 9.901 N
        let result = holds_the_oracle_force(&dir, M_BAR_7, inner, 7);
        let tr = &result.trace;
        let press = (0..tr.len()).filter(|&k| (1.75..2.0).contains(&tr.t_s[k]));
        let (mut roll, mut tilt) = (0.0_f64, 0.0_f64);
        for k in press {
            roll = roll.max((tr.q_rad[k][2] - 0.3).abs());
            tilt = tilt.max(tr.rot_err_rad[k].norm());
        }
        // measured (TDC, TDC-PID, DB-IC, joint PID): the roll 4.4e-6, 2.8e-5,
        // 6.7e-6, 2.1e-4 rad from its posture; the orientation error 1.9e-5,
        // 2.0e-4, 1.5e-4, 1.79e-3 rad; the force 9.917, 9.839, 9.903, 9.926 N
        assert!(roll < 1e-3, "{inner}: roll {roll} rad from its posture");
        assert!(tilt < tilt_max, "{inner}: orientation error {tilt} rad");
        // the arm did move through its self-motion: the roll started at 0
        assert!(tr.q_rad[0][2].abs() < 1e-9);
    }
}

#[test]
fn a_posture_that_does_not_fit_is_refused_by_name() {
    let dir = common::temp_dir("arm7-bad");
    seven_joint_arm(&dir, "");
    let sc = scenario(&dir, M_BAR_7, "tdc");
    let doc = sc.doc.clone();
    let load = |doc: &toml::Table| -> String {
        let path = dir.join("bad.toml");
        std::fs::write(&path, toml::to_string(doc).unwrap()).unwrap();
        Scenario::load(&path).unwrap_err().to_string()
    };
    let set = |doc: &mut toml::Table, key: &str, v: toml::Value| {
        doc["robot"].as_table_mut().unwrap().insert(key.into(), v);
    };
    let mut none = doc.clone();
    set(&mut none, "posture_joints", toml::Value::Array(vec![]));
    let e = load(&none);
    assert!(
        e.contains("robot.task_axes") && e.contains("7 joints"),
        "{e}"
    );
    let mut unknown = doc.clone();
    set(
        &mut unknown,
        "posture_joints",
        toml::Value::Array(vec!["elbow_roll".into()]),
    );
    let e = load(&unknown);
    assert!(
        e.contains("robot.posture_joints") && e.contains("elbow_roll"),
        "{e}"
    );
    let mut len = doc.clone();
    set(
        &mut len,
        "posture_q_rad",
        toml::Value::Array(vec![0.0.into(), 0.1.into()]),
    );
    let e = load(&len);
    assert!(e.contains("robot.posture_q_rad"), "{e}");
    for (section, key, v) in [
        ("tdc", "posture_k1", -1.0),
        ("dbic", "posture_k2", f64::INFINITY),
    ] {
        let mut gain = doc.clone();
        gain.entry(section)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap()
            .insert(key.into(), v.into());
        let e = load(&gain);
        assert!(e.contains(&format!("{section}.{key}")), "{e}");
    }
}
