//! The tool frame turned about the rotation the arm does not regulate: the
//! template's four-joint arm does not regulate the rotation about the
//! table's normal, so the press tasks keep the tool's start turn about it
//! (they do not turn the tool's x to the table's x). A tool frame turned
//! half a turn about its z (the MJCF's tool point and the URDF's alike)
//! then gives the same press for every inner loop.

mod common;

use std::path::Path;

use implab::scenario::Scenario;

/// The template robot in `dir`, its tool point turned by `turn` rad about
/// its z in both models.
fn arm(dir: &Path, turn: f64) {
    let src = common::root().join("assets/template");
    let read = |f: &str| std::fs::read_to_string(src.join(f)).unwrap();
    let (s, c) = ((turn / 2.0).sin(), (turn / 2.0).cos());
    let xml = read("arm.xml").replace(
        r#"<site name="tcp" pos="0 0 0.05""#,
        &format!(r#"<site name="tcp" pos="0 0 0.05" quat="{c} 0 0 {s}""#),
    );
    let urdf = read("arm.urdf").replace(
        "<child link=\"tcp\"/>\n    <origin xyz=\"0 0 0.05\" rpy=\"0 0 0\"/>",
        &format!("<child link=\"tcp\"/>\n    <origin xyz=\"0 0 0.05\" rpy=\"0 0 {turn}\"/>"),
    );
    assert!(xml.contains("quat=") && urdf.contains(&format!("rpy=\"0 0 {turn}\"")));
    std::fs::write(dir.join("arm.xml"), xml).unwrap();
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    for f in ["scene_table.xml", "robot.toml"] {
        std::fs::write(dir.join(f), read(f)).unwrap();
    }
}

/// The template's press (and, with `wipe`, a 0.2 m wipe) under `inner`.
fn scenario(dir: &Path, inner: &str, wipe: bool) -> Scenario {
    let mut text =
        std::fs::read_to_string(common::root().join("assets/template/press_and_hold.toml"))
            .unwrap()
            .replace(
                "[tdc]",
                &format!("[controller]\ninner = \"{inner}\"\n\n[tdc]"),
            );
    if wipe {
        text = text
            .replace("wipe_start_m = [0.0, 0.0]", "wipe_start_m = [-0.1, 0.0]")
            .replace("wipe_end_m = [0.0, 0.0]", "wipe_end_m = [0.1, 0.0]")
            .replace("wipe_s = 0.5", "wipe_s = 2.0");
    }
    let path = dir.join(format!("{inner}.toml"));
    std::fs::write(&path, &text).unwrap();
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The mean normal force over the press, wipe and hold, N, and the largest
/// tilt of the tool from the table's normal there, rad.
fn press(sc: &Scenario) -> (f64, f64) {
    let result = implab::run::run(sc).unwrap_or_else(|e| panic!("{e}"));
    assert!(result.divergence.is_none(), "{:?}", result.divergence);
    let tr = &result.trace;
    let t = sc.raw.trajectory.as_ref().unwrap();
    let a = t.approach_s + t.descend_s + t.press_s;
    let end = a + t.wipe_s + t.hold_s;
    let w: Vec<usize> = (0..tr.len())
        .filter(|&k| (a - 0.5..end).contains(&tr.t_s[k]))
        .collect();
    let f = w.iter().map(|&k| tr.contact_normal_n[k]).sum::<f64>() / w.len() as f64;
    let tilt = w
        .iter()
        .map(|&k| {
            let r = implab::na::Rotation3::new(implab::na::Vector3::from(tr.rot_err_rad[k]));
            (r * implab::na::Vector3::z()).angle(&implab::na::Vector3::z())
        })
        .fold(0.0, f64::max);
    (f, tilt)
}

#[test]
fn a_tool_frame_turned_about_the_free_axis_presses_alike_under_every_inner_loop() {
    for wipe in [false, true] {
        let runs: Vec<Vec<(f64, f64)>> = [0.0, std::f64::consts::PI]
            .iter()
            .map(|&turn| {
                let dir = common::temp_dir(&format!("tool-frame-{}-{wipe}", turn as i32));
                arm(&dir, turn);
                ["tdc", "tdc_pid", "dbic", "joint_pid"]
                    .iter()
                    .map(|inner| press(&scenario(&dir, inner, wipe)))
                    .collect()
            })
            .collect();
        for (k, inner) in ["tdc", "tdc_pid", "dbic", "joint_pid"].iter().enumerate() {
            let ((f0, t0), (f1, t1)) = (runs[0][k], runs[1][k]);
            eprintln!(
                "wipe {wipe} {inner:10} force {f0:.4} / {f1:.4} N, tilt {t0:.2e} / {t1:.2e} rad"
            );
            assert!(f0 > 5.0, "{inner}: {f0} N");
            assert!(
                (f1 - f0).abs() < 1e-3 * f0,
                "{inner} wipe {wipe}: {f0} N, turned {f1} N"
            );
            assert!(
                (t1 - t0).abs() < 1e-3,
                "{inner} wipe {wipe}: tilt {t0}, turned {t1} rad"
            );
        }
    }
}
