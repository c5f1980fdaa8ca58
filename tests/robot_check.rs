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
        std::fs::copy(&f, dir.join(f.file_name().unwrap())).unwrap();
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
        assert!(out.contains("all 19 checks passed"), "{robot}:\n{out}");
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
        names: &["`tool_pad`", "`table_plane`", "contype=\"2\" conaffinity=\"0\"", "exclude"],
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
        names: &["`robot.joints[2]` = `joint_3`", "no joint of that name", "elbow"],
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
        edits: &[("scara.xml", r#"mass="8""#, r#"mass="8.8""#)],
        check: "inertials",
        names: &["`joint_2`", "`link_2`", "+10.00 %"],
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
            assert!(err.contains("robot fails its checks"), "{tag} {command}: {err}");
            assert!(!out.exists(), "{tag} {command}: {} was written", out.display());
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
