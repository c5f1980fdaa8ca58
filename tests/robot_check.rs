//! `implab robot check`: the shipped robots and the template pass; a robot
//! whose two models disagree, or whose names point at the wrong kind of
//! thing, is refused with exit 2 and a message naming the joint, link, sensor
//! or geom — each case made by editing a temporary copy of a robot's files;
//! and `implab run` refuses such a robot before it writes anything.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

/// A copy of `assets/<robot>` in a fresh temporary folder.
fn copy_robot(robot: &str, tag: &str) -> PathBuf {
    let dir = common::temp_dir(&format!("robot-check-{tag}"));
    for f in std::fs::read_dir(common::root().join("assets").join(robot)).unwrap() {
        let f = f.unwrap().path();
        // the model files (not the folders beside them, e.g. a tuning's report)
        if f.is_file() {
            std::fs::copy(&f, dir.join(f.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// Replaces `from` (which must be there) by `to` in `dir/file`.
fn edit(dir: &Path, file: &str, from: &str, to: &str) {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{file} has no `{from}`");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
}

/// `implab robot check <file>`: exit code, stdout, stderr.
fn robot_check(file: &Path) -> (Option<i32>, String, String) {
    let out: Output = common::implab(&["robot", "check", file.to_str().unwrap()]);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_shipped_robots_and_the_template_pass_every_check() {
    for robot in ["doosan_m1013", "scara", "franka_panda", "template"] {
        let file = common::root().join("assets").join(robot).join("robot.toml");
        let (code, out, err) = robot_check(&file);
        assert_eq!(code, Some(0), "{robot}:\n{out}{err}");
        assert!(out.contains("all 20 checks passed"), "{robot}:\n{out}");
        assert!(!out.contains("FAIL"), "{robot}:\n{out}");
    }
    // a scenario: its robot, then its task's reach
    for scenario in [
        "scenarios/press_and_wipe.toml",
        "scenarios/scara_fuzzy_vs_pd.toml",
        "scenarios/panda_press_and_wipe.toml",
        "assets/template/press_and_hold.toml",
    ] {
        let (code, out, err) = robot_check(&common::root().join(scenario));
        assert_eq!(code, Some(0), "{scenario}:\n{out}{err}");
        assert!(
            out.lines()
                .any(|l| l.starts_with("ok") && l.contains("task reach")),
            "{scenario}:\n{out}"
        );
    }
}

/// One robot whose files do not fit: the robot it starts from, the edits,
/// the check that must fail and what its line must name.
struct Case {
    tag: &'static str,
    robot: &'static str,
    edits: &'static [(&'static str, &'static str, &'static str)],
    check: &'static str,
    names: &'static [&'static str],
}

const CASES: &[Case] = &[
    Case {
        tag: "flipped-axis",
        robot: "doosan_m1013",
        edits: &[(
            "m1013.xml",
            r#"<joint name="joint_3" type="hinge" axis="0 0 1""#,
            r#"<joint name="joint_3" type="hinge" axis="0 0 -1""#,
        )],
        check: "joint axes",
        names: &["`joint_3`", "flipped"],
    },
    Case {
        tag: "link-length",
        robot: "doosan_m1013",
        // the upper arm 10 mm longer in the MJCF only
        edits: &[(
            "m1013.xml",
            r#"<body name="link_3" pos="0.62 0 0""#,
            r#"<body name="link_3" pos="0.63 0 0""#,
        )],
        check: "joint axes",
        names: &["`joint_3`", "10.000 mm", "between `joint_2` and `joint_3`"],
    },
    Case {
        tag: "mass",
        robot: "doosan_m1013",
        edits: &[("m1013.xml", r#"mass="3.68""#, r#"mass="4.048""#)],
        check: "inertials",
        names: &["`joint_3`", "`link_3`", "+10.00 %"],
    },
    Case {
        tag: "sensor-site",
        robot: "doosan_m1013",
        // the site gone, its sensors moved to the tool point so the file loads
        edits: &[
            (
                "m1013.xml",
                r#"<site name="ft_sensor" pos="0 0 0" size="0.006" rgba="1 0 0 1" group="3"/>"#,
                "",
            ),
            (
                "m1013.xml",
                r#"<force name="ft_force" site="ft_sensor"/>"#,
                r#"<force name="ft_force" site="tcp"/>"#,
            ),
            (
                "m1013.xml",
                r#"<torque name="ft_torque" site="ft_sensor"/>"#,
                r#"<torque name="ft_torque" site="tcp"/>"#,
            ),
        ],
        check: "mjcf names",
        names: &["`robot.sensor_site` = `ft_sensor`", "no site"],
    },
    Case {
        tag: "pad-collides",
        robot: "doosan_m1013",
        edits: &[(
            "m1013.xml",
            r#"size="0.03 0.03 0.005" contype="2" conaffinity="0""#,
            r#"size="0.03 0.03 0.005" contype="1" conaffinity="1""#,
        )],
        check: "pad collisions",
        names: &[
            "`tool_pad`",
            "`table_plane`",
            "contype=\"2\" conaffinity=\"0\"",
            "exclude",
        ],
    },
    Case {
        tag: "sensor-type",
        robot: "doosan_m1013",
        edits: &[(
            "robot.toml",
            r#"force_sensor = "ft_force""#,
            r#"force_sensor = "tcp_pos""#,
        )],
        check: "force sensor",
        names: &["`tcp_pos`", "`framepos`", "not a `force` sensor"],
    },
    Case {
        tag: "torque-as-force",
        robot: "doosan_m1013",
        edits: &[(
            "robot.toml",
            r#"torque_sensor = "ft_torque""#,
            r#"torque_sensor = "ft_force""#,
        )],
        check: "torque sensor",
        names: &["`ft_force`", "not a `torque` sensor"],
    },
    Case {
        tag: "sensors-swapped",
        robot: "doosan_m1013",
        edits: &[
            (
                "robot.toml",
                r#"force_sensor = "ft_force""#,
                r#"force_sensor = "ft_torque""#,
            ),
            (
                "robot.toml",
                r#"torque_sensor = "ft_torque""#,
                r#"torque_sensor = "ft_force""#,
            ),
        ],
        check: "force sensor",
        names: &["`ft_torque`", "swapped"],
    },
    Case {
        tag: "torque-site",
        robot: "doosan_m1013",
        edits: &[(
            "m1013.xml",
            r#"<torque name="ft_torque" site="ft_sensor"/>"#,
            r#"<torque name="ft_torque" site="tcp"/>"#,
        )],
        check: "torque sensor",
        names: &["`ft_torque`", "on site `tcp`", "not on the sensing site"],
    },
    Case {
        tag: "urdf-joint-renamed",
        robot: "doosan_m1013",
        edits: &[(
            "m1013.urdf",
            r#"<joint name="joint_3" type="revolute">"#,
            r#"<joint name="elbow" type="revolute">"#,
        )],
        check: "urdf names",
        names: &[
            "`robot.joints[2]` = `joint_3`",
            "no joint of that name",
            "elbow",
        ],
    },
    Case {
        tag: "pad-a-link",
        robot: "doosan_m1013",
        edits: &[(
            "robot.toml",
            r#"tool_pad = "tool_pad""#,
            r#"tool_pad = "link_6_c0""#,
        )],
        check: "tool pad",
        names: &["`link_6_c0`", "`cylinder`", "not a `box`", "`link_6`"],
    },
    Case {
        tag: "task-axis",
        robot: "template",
        // a rotation the four-joint arm has no joint for
        edits: &[(
            "robot.toml",
            r#"task_axes = ["x", "y", "z", "ry"]"#,
            r#"task_axes = ["x", "y", "z", "rx"]"#,
        )],
        check: "start pose",
        names: &["rx", "cannot move"],
    },
    Case {
        tag: "panda-axis",
        robot: "franka_panda",
        edits: &[(
            "panda.urdf",
            r#"<axis xyz="0 0 1"/>"#,
            r#"<axis xyz="0 0 -1"/>"#,
        )],
        check: "joint axes",
        names: &["`joint1`", "flipped"],
    },
    Case {
        tag: "scara-mass",
        robot: "scara",
        // link_2 10 % heavier: the body joint_2 moves is link_2 with the
        // quill welded to it, 10.8 kg against 10 kg
        edits: &[("scara.xml", r#"mass="8""#, r#"mass="8.8""#)],
        check: "inertials",
        names: &["`joint_2`", "`link_2` + `quill`", "+8.00 %"],
    },
];

#[test]
fn a_robot_whose_files_disagree_is_refused_naming_what_differs() {
    for c in CASES {
        let dir = copy_robot(c.robot, c.tag);
        for (file, from, to) in c.edits {
            edit(&dir, file, from, to);
        }
        let (code, out, err) = robot_check(&dir.join("robot.toml"));
        assert_eq!(code, Some(2), "{}: exit {code:?}\n{out}{err}", c.tag);
        let line = out
            .lines()
            .find(|l| l.starts_with("FAIL") && l.contains(c.check))
            .unwrap_or_else(|| panic!("{}: no failed `{}` line:\n{out}", c.tag, c.check));
        for name in c.names {
            assert!(line.contains(name), "{}: `{name}` not in\n{line}", c.tag);
        }
        assert!(err.contains("checks failed"), "{}: {err}", c.tag);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_run_of_such_a_robot_is_refused_before_anything_is_written() {
    for (tag, edit_of) in [
        (
            "run-pad",
            (
                "arm.xml",
                r#"<geom name="tool_pad" type="box""#,
                r#"<geom name="tool_pad" contype="1" conaffinity="1" type="box""#,
            ),
        ),
        (
            "run-axis",
            (
                "arm.urdf",
                "<axis xyz=\"0 1 0\"/>\n    <limit lower=\"-2.6\" upper=\"2.6\" effort=\"80\"",
                "<axis xyz=\"0 -1 0\"/>\n    <limit lower=\"-2.6\" upper=\"2.6\" effort=\"80\"",
            ),
        ),
    ] {
        let dir = copy_robot("template", tag);
        edit(&dir, edit_of.0, edit_of.1, edit_of.2);
        let out = dir.join("out");
        for command in ["run", "snapshot", "check"] {
            let scenario = dir.join("press_and_hold.toml");
            let o = match command {
                "snapshot" => common::implab_on(command, &scenario, &out, &["--at", "0.1"]),
                "check" => {
                    // an [expect] section makes the scenario one `check` runs
                    let mut text = std::fs::read_to_string(&scenario).unwrap();
                    text.push_str("\n[expect]\ndiverged = \"== 0\"\n");
                    let with = dir.join("with_expect.toml");
                    std::fs::write(&with, text).unwrap();
                    common::implab(&["check", with.to_str().unwrap()])
                }
                _ => common::implab_on(command, &scenario, &out, &[]),
            };
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{tag} {command}: {err}");
            assert!(
                err.contains("robot fails its checks"),
                "{tag} {command}: {err}"
            );
            assert!(
                !out.exists(),
                "{tag} {command}: {} was written",
                out.display()
            );
        }
        let err = String::from_utf8_lossy(
            &common::implab_on("run", &dir.join("press_and_hold.toml"), &out, &[]).stderr,
        )
        .into_owned();
        let named = if tag == "run-pad" {
            ["pad collisions", "`tool_pad`"]
        } else {
            ["joint axes", "`joint_3`"]
        };
        for n in named {
            assert!(err.contains(n), "{tag}: `{n}` not in {err}");
        }
        // the real cause, not a reach the arm would have had
        assert!(!err.contains("out of the arm's reach"), "{tag}: {err}");
    }
}

#[test]
fn a_robot_written_by_robot_new_passes_its_check_and_runs() {
    let dir = common::temp_dir("robot-new");
    let o = common::implab(&["robot", "new", "my_arm", "--dir", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let arm = dir.join("my_arm");
    for f in [
        "arm.xml",
        "scene_table.xml",
        "arm.urdf",
        "robot.toml",
        "press_and_hold.toml",
        "README.md",
    ] {
        assert!(arm.join(f).is_file(), "{f}");
    }
    let xml = std::fs::read_to_string(arm.join("arm.xml")).unwrap();
    assert!(xml.contains(r#"<mujoco model="my_arm">"#));
    let (code, out, err) = robot_check(&arm.join("robot.toml"));
    assert_eq!(code, Some(0), "{out}{err}");
    // it runs as written, and holds the oracle's steady force
    let out_dir = dir.join("out");
    let o = common::implab_on("run", &arm.join("press_and_hold.toml"), &out_dir, &[]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    assert!(out_dir.join("metrics.csv").is_file());
    let sc = implab::scenario::Scenario::load(&arm.join("press_and_hold.toml")).unwrap();
    let result = implab::run::run(&sc).unwrap();
    let tr = &result.trace;
    let f: Vec<f64> = (0..tr.len())
        .filter(|&k| (3.5..4.0).contains(&tr.t_s[k]))
        .map(|k| tr.contact_normal_n[k])
        .collect();
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    // K_d·k_e/(K_d + k_e)·depth = 1000·1e5/101000·0.01 N; measured 9.910 N
    let oracle = 1000.0 * 1e5 / 101_000.0 * 0.01;
    assert!((mean - oracle).abs() < 0.01 * oracle, "{mean} N");
    // a second `new` into the same folder is refused, nothing overwritten
    let o = common::implab(&["robot", "new", "my_arm", "--dir", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let o = common::implab(&["robot", "new", "../up", "--dir", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

/// The report of a robot description whose `[robot]` section is edited in
/// memory and whose URDF is given (parsed, perhaps edited).
fn report_of(
    dir: &Path,
    edit_robot: impl FnOnce(&mut implab::scenario::RobotSection),
    edit_urdf: impl FnOnce(&mut implab::robot::urdf_rs::Robot),
) -> implab::robot::Report {
    use implab::robot;
    let (mut section, mjcf, urdf_path) = robot::read_description(&dir.join("robot.toml")).unwrap();
    edit_robot(&mut section);
    let model = std::sync::Arc::new(implab::mujoco::Model::from_xml(&mjcf).unwrap());
    let mut urdf = robot::urdf_rs::read_file(&urdf_path).unwrap();
    edit_urdf(&mut urdf);
    let env = robot::scene_environment(&model);
    robot::check(&robot::Subject {
        robot: &section,
        model,
        mjcf: &mjcf,
        urdf_path: &urdf_path,
        urdf,
        env,
    })
}

/// The failed lines of a report, one string each (`check: detail`).
fn failed(r: &implab::robot::Report) -> Vec<String> {
    r.failures()
        .map(|l| format!("{}: {}", l.check, l.detail))
        .collect()
}

/// Every role of `[robot]` that names a MuJoCo object, given a name of every
/// other kind the M1013's model holds (a joint, an actuator, bodies, sites,
/// sensors of the wrong type, geoms, the keyframe) or of the right kind but
/// the wrong object: refused, a failed line naming the name given.
#[test]
fn every_role_given_a_wrong_kind_of_object_is_refused_naming_it() {
    type Role = (&'static str, fn(&mut implab::scenario::RobotSection, &str));
    let roles: [Role; 11] = [
        ("force_sensor", |r, n| r.force_sensor = n.into()),
        ("torque_sensor", |r, n| r.torque_sensor = n.into()),
        ("sensor_site", |r, n| r.sensor_site = n.into()),
        ("tool_point", |r, n| r.tool_point = n.into()),
        ("tool_pad", |r, n| r.tool_pad = Some(n.into())),
        ("tool_body", |r, n| r.tool_body = n.into()),
        ("flange", |r, n| r.flange = n.into()),
        ("base", |r, n| r.base = n.into()),
        ("keyframe", |r, n| r.keyframe = n.into()),
        ("joints[2]", |r, n| r.joints[2] = n.into()),
        ("actuators[2]", |r, n| r.actuators[2] = n.into()),
    ];
    // joint, actuator, bodies (a link, the robot-side sensor half, the tool),
    // sites (the sensing frame, the tool point), sensors (force, torque, a
    // position), geoms (a link's, the tool's cylinder, the pad, the table),
    // the keyframe
    let names = [
        "joint_4",
        "act_4",
        "link_5",
        "link_6",
        "aft200",
        "wiper",
        "ft_sensor",
        "tcp",
        "ft_force",
        "ft_torque",
        "tcp_pos",
        "link_6_c0",
        "tool_adapter",
        "tool_pad",
        "table_plane",
        "home",
    ];
    let dir = common::root().join("assets/doosan_m1013");
    let right = implab::robot::read_description(&dir.join("robot.toml"))
        .unwrap()
        .0;
    // the name the description gives a role
    let right_of = |key: &str| -> String {
        match key {
            "force_sensor" => right.force_sensor.clone(),
            "torque_sensor" => right.torque_sensor.clone(),
            "sensor_site" => right.sensor_site.clone(),
            "tool_point" => right.tool_point.clone(),
            "tool_pad" => right.tool_pad.clone().unwrap_or_default(),
            "tool_body" => right.tool_body.clone(),
            "flange" => right.flange.clone(),
            "base" => right.base.clone(),
            "keyframe" => right.keyframe.clone(),
            "joints[2]" => right.joints[2].clone(),
            _ => right.actuators[2].clone(),
        }
    };
    assert!(report_of(&dir, |_| {}, |_| {}).passed());
    let mut tried = 0;
    for (key, set) in &roles {
        let right_name = right_of(key);
        for name in names {
            // the one right answer, and the one other that is right too: a
            // body welded between the last joint and the tool is a flange
            // (the robot-side half of the sensor here, a fixed `flange` link
            // in other robots' files)
            if name == right_name || (*key, name) == ("flange", "aft200") {
                continue;
            }
            let r = report_of(&dir, |r| set(r, name), |_| {});
            let fails = failed(&r);
            let quoted = format!("`{name}`");
            assert!(
                fails.iter().any(|l| l.contains(&quoted)),
                "`robot.{key}` = `{name}` not refused naming it:\n{r}"
            );
            tried += 1;
        }
    }
    assert_eq!(tried, 16 * 11 - 9, "{tried}");
}

/// Which joint of a robot a perturbation is at, and what the failed line
/// must say: the joint's name, or (a position past the last joint) a
/// forward-kinematics line.
fn named(fails: &[String], joint: &str, last: bool) -> bool {
    let quoted = format!("`{joint}`");
    fails
        .first()
        .is_some_and(|l| l.contains(&quoted) || (last && l.starts_with("fk ")))
}

/// Every joint property perturbed in the URDF alone (name, type, axis
/// flipped or tilted, origin moved or turned, either limit, its body's mass,
/// centre of mass and inertia), on every joint of every shipped robot and the
/// template: refused, the first failed line naming the joint.
#[test]
fn every_joint_property_perturbed_in_the_urdf_is_caught_and_named() {
    use implab::na::{Rotation3, Vector3};
    use implab::robot::urdf_rs::{JointType, Robot};
    type Perturb = (&'static str, fn(&mut Robot, usize));
    let joint_of = |u: &Robot, name: &str| u.joints.iter().position(|j| j.name == name).unwrap();
    // a unit vector normal to `a`
    fn normal_to(a: &Vector3<f64>) -> Vector3<f64> {
        let p = a.cross(&Vector3::x());
        let p = if p.norm() < 0.1 {
            a.cross(&Vector3::y())
        } else {
            p
        };
        p.normalize()
    }
    // a joint's origin rotation and its axis in its own frame
    fn frame(u: &Robot, k: usize) -> (Rotation3<f64>, Vector3<f64>) {
        let j = &u.joints[k];
        let r = Rotation3::from_euler_angles(j.origin.rpy[0], j.origin.rpy[1], j.origin.rpy[2]);
        (r, Vector3::from(j.axis.xyz.0).normalize())
    }
    fn child_link(u: &mut Robot, k: usize) -> &mut implab::robot::urdf_rs::Link {
        let c = u.joints[k].child.link.clone();
        u.links.iter_mut().find(|l| l.name == c).unwrap()
    }
    let perturbs: [Perturb; 11] = [
        ("renamed", |u, k| u.joints[k].name.push_str("_renamed")),
        ("prismatic", |u, k| {
            u.joints[k].joint_type = JointType::Prismatic
        }),
        ("axis flipped", |u, k| {
            let a = &mut u.joints[k].axis.xyz.0;
            *a = [-a[0], -a[1], -a[2]];
        }),
        ("axis tilted", |u, k| {
            let a = frame(u, k).1;
            let t = Rotation3::new(normal_to(&a) * 0.01) * a;
            u.joints[k].axis.xyz.0 = [t.x, t.y, t.z];
        }),
        ("origin moved", |u, k| {
            // normal to the axis in the parent's frame: the joint's line moves
            let (r, a) = frame(u, k);
            let p = normal_to(&(r * a));
            let o = &mut u.joints[k].origin.xyz.0;
            for (i, v) in o.iter_mut().enumerate() {
                *v += 0.002 * p[i];
            }
        }),
        ("origin turned", |u, k| {
            // about a normal of the axis: the joint's axis turns
            let (r, a) = frame(u, k);
            let (x, y, z) = (r * Rotation3::new(normal_to(&a) * 0.01)).euler_angles();
            u.joints[k].origin.rpy.0 = [x, y, z];
        }),
        ("lower limit", |u, k| u.joints[k].limit.lower -= 0.01),
        ("upper limit", |u, k| u.joints[k].limit.upper += 0.01),
        ("mass", |u, k| child_link(u, k).inertial.mass.value *= 1.1),
        ("centre of mass", |u, k| {
            child_link(u, k).inertial.origin.xyz.0[0] += 0.002
        }),
        ("inertia", |u, k| {
            let i = &mut child_link(u, k).inertial.inertia;
            i.ixx += 0.01 * (i.ixx + i.iyy + i.izz);
        }),
    ];
    let mut tried = 0;
    for robot in ["doosan_m1013", "scara", "franka_panda", "template"] {
        let dir = common::root().join("assets").join(robot);
        let joints = implab::robot::read_description(&dir.join("robot.toml"))
            .unwrap()
            .0
            .joints;
        for (i, name) in joints.iter().enumerate() {
            for (what, perturb) in &perturbs {
                let r = report_of(
                    &dir,
                    |_| {},
                    |u| {
                        let k = joint_of(u, name);
                        perturb(u, k);
                    },
                );
                let fails = failed(&r);
                let last = i + 1 == joints.len();
                assert!(
                    named(&fails, name, last),
                    "{robot}: `{name}` {what} in the URDF not caught naming it:\n{r}"
                );
                tried += 1;
            }
        }
    }
    assert_eq!(tried, 11 * (6 + 2 + 7 + 4));
}

/// The file of a robot folder that defines joint `joint` (the arm's MJCF).
fn mjcf_defining(dir: &Path, joint: &str) -> String {
    let tag = format!("<joint name=\"{joint}\"");
    std::fs::read_dir(dir)
        .unwrap()
        .map(|f| f.unwrap().path())
        .find(|f| {
            f.extension().is_some_and(|e| e == "xml")
                && std::fs::read_to_string(f).unwrap().contains(&tag)
        })
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .unwrap()
}

/// `text` with the value of attribute `attr` of the element that starts at
/// byte `at` replaced by `f(value)`.
fn with_attr(text: &str, at: usize, attr: &str, f: impl Fn(&[f64]) -> String) -> String {
    let end = at + text[at..].find('>').unwrap();
    let key = format!(" {attr}=\"");
    let k = at
        + text[at..end]
            .find(&key)
            .unwrap_or_else(|| panic!("no {attr}: {}", &text[at..end]));
    let v0 = k + key.len();
    let v1 = v0 + text[v0..].find('"').unwrap();
    let v: Vec<f64> = text[v0..v1]
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    format!("{}{}{}", &text[..v0], f(&v), &text[v1..])
}

/// Numbers for an attribute.
fn nums(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Every joint property perturbed in the MJCF alone (name, type, axis
/// flipped, the joint's body moved, either end of its range, its body's
/// mass), on every joint of every shipped robot and the template: refused,
/// the first failed line naming the joint.
#[test]
fn every_joint_property_perturbed_in_the_mjcf_is_caught_and_named() {
    type Perturb = (&'static str, fn(&str, usize, &str) -> String);
    let perturbs: [Perturb; 7] = [
        ("renamed", |t, _, j| {
            t.replace(&format!("name=\"{j}\""), &format!("name=\"{j}_renamed\""))
                .replace(&format!("joint=\"{j}\""), &format!("joint=\"{j}_renamed\""))
        }),
        ("slide", |t, at, _| {
            let end = at + t[at..].find('>').unwrap();
            let tag = t[at..end].replacen("type=\"hinge\"", "type=\"slide\"", 1);
            format!("{}{tag}{}", &t[..at], &t[end..])
        }),
        ("axis flipped", |t, at, _| {
            with_attr(t, at, "axis", |v| nums(&[-v[0], -v[1], -v[2]]))
        }),
        ("lower limit", |t, at, _| {
            with_attr(t, at, "range", |v| nums(&[v[0] - 0.01, v[1]]))
        }),
        ("upper limit", |t, at, _| {
            with_attr(t, at, "range", |v| nums(&[v[0], v[1] + 0.01]))
        }),
        ("body moved", |t, at, _| {
            let b = t[..at].rfind("<body ").unwrap();
            with_attr(t, b, "pos", |v| {
                nums(&[v[0] + 0.002, v[1] + 0.002, v[2] + 0.002])
            })
        }),
        ("mass", |t, at, _| {
            let b = t[..at].rfind("<body ").unwrap();
            let i = b + t[b..].find("<inertial ").unwrap();
            with_attr(t, i, "mass", |v| nums(&[v[0] * 1.1]))
        }),
    ];
    let mut tried = 0;
    for robot in ["doosan_m1013", "scara", "franka_panda", "template"] {
        let src = common::root().join("assets").join(robot);
        let joints = implab::robot::read_description(&src.join("robot.toml"))
            .unwrap()
            .0
            .joints;
        let file = mjcf_defining(&src, &joints[0]);
        for (i, name) in joints.iter().enumerate() {
            for (what, perturb) in &perturbs {
                let dir = copy_robot(robot, &format!("mjcf-{robot}-{i}"));
                let text = std::fs::read_to_string(dir.join(&file)).unwrap();
                let at = text.find(&format!("<joint name=\"{name}\"")).unwrap();
                let edited = perturb(&text, at, name);
                assert_ne!(edited, text, "{robot} {name} {what}");
                std::fs::write(dir.join(&file), edited).unwrap();
                let r = report_of(&dir, |_| {}, |_| {});
                let fails = failed(&r);
                assert!(
                    named(&fails, name, i + 1 == joints.len()),
                    "{robot}: `{name}` {what} in the MJCF not caught naming it:\n{r}"
                );
                let _ = std::fs::remove_dir_all(&dir);
                tried += 1;
            }
        }
    }
    assert_eq!(tried, 7 * (6 + 2 + 7 + 4));
}
