//! Every task and environment a scenario can name runs through the one loop:
//! - press-and-hold is press-and-wipe with a line of no length (the same plan,
//!   tick for tick);
//! - waypoints in free space: the tool passes through each pose, and nothing
//!   touches it;
//! - a circle pressed down on the table (axial contact) from a lead-in: the
//!   force step is held at the desired force;
//! - a scenario that names no section of its task, or another task's, is
//!   refused by name.

use std::path::Path;

use implab::scenario::Scenario;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The default scenario's text with `edit` applied, parsed as if it were in
/// `scenarios/`.
fn scenario(edit: impl Fn(String) -> String) -> Result<Scenario, implab::scenario::ScenarioError> {
    let path = root().join("scenarios/press_and_hold.toml");
    let text = edit(std::fs::read_to_string(&path).unwrap());
    Scenario::parse(&path, &text)
}

/// [`scenario`] for another task: its bounds (on the shipped task) dropped.
fn task(edit: impl Fn(String) -> String) -> Scenario {
    scenario(|t| {
        let edited = edit(t);
        edited.split("[expect]").next().unwrap().to_string()
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The run of a scenario, which must not diverge.
fn run_ok(sc: &Scenario) -> implab::run::RunResult {
    let r = implab::run::run(sc).unwrap();
    assert!(r.divergence.is_none(), "{:?}", r.divergence);
    r
}

/// The `[trajectory]` section of the shipped press-and-hold, and the rest.
fn without_trajectory(text: &str) -> (String, String) {
    let start = text.find("[trajectory]\n").unwrap();
    let end = start + text[start..].find("\n\n").unwrap() + 2;
    (
        text[start..end].to_string(),
        format!("{}{}", &text[..start], &text[end..]),
    )
}

#[test]
fn press_and_hold_is_press_and_wipe_on_a_line_of_no_length() {
    let wipe = scenario(|t| t).unwrap();
    let hold = scenario(|t| {
        let (section, rest) = without_trajectory(&t);
        // the shipped file holds at one point: press 3 s, a zero-length wipe of
        // 0.5 s and a hold of 0.5 s are one press of 4 s
        assert!(section.contains("wipe_start_m = [-0.20, -0.05]"));
        assert!(section.contains("wipe_end_m = [-0.20, -0.05]"));
        rest.replacen(
            "[impedance]",
            "[press_and_hold]\napproach_height_m = 0.05\npress_depth_m = 0.01\n\
             point_m = [-0.20, -0.05]\napproach_s = 2.0\ndescend_s = 2.0\npress_s = 4.0\n\
             retract_s = 1.0\n\n[impedance]",
            1,
        )
        .replacen("seed = 1\n", "seed = 1\ntask = \"press_and_hold\"\n", 1)
    })
    .unwrap();
    assert_eq!(
        implab::run::duration_s(&wipe),
        implab::run::duration_s(&hold)
    );
    let (a, b) = (
        implab::run::run(&wipe).unwrap(),
        implab::run::run(&hold).unwrap(),
    );
    assert_eq!(a.trace.len(), b.trace.len());
    assert!(a.trace.p_d_m == b.trace.p_d_m, "the plans differ");
    assert!(a.trace.planned_contact == b.trace.planned_contact);
    assert!(a.trace.p_m == b.trace.p_m, "the runs differ");
    assert_eq!(a.metrics.to_rows().len(), b.metrics.to_rows().len());
}

#[test]
fn waypoints_in_free_space_are_reached_and_nothing_touches_the_tool() {
    let sc = task(|t| {
        let (_, rest) = without_trajectory(&t);
        let table = rest.find("[table]\n").unwrap();
        let table_end = table + rest[table..].find("\n\n").unwrap() + 2;
        let rest = format!("{}{}", &rest[..table], &rest[table_end..]);
        // three poses in the base frame, the tool pointing down; the last move is
        // held 1 s (a move of no distance)
        rest.replacen(
            "[impedance]",
            "[waypoints]\nframe = \"base\"\n\
             [[waypoints.point]]\np_m = [0.60, 0.10, 0.40]\nrpy_rad = [3.14159265358979, 0.0, 0.0]\nduration_s = 1.5\n\
             [[waypoints.point]]\np_m = [0.70, -0.10, 0.30]\nduration_s = 1.0\n\
             [[waypoints.point]]\np_m = [0.70, -0.10, 0.30]\nduration_s = 1.0\n\n[impedance]",
            1,
        )
        .replacen(
            "seed = 1\n",
            "seed = 1\ntask = \"waypoints\"\nenvironment = \"free_space\"\n",
            1,
        )
    });
    let r = run_ok(&sc);
    let at = |t: f64| {
        let k = r.trace.t_s.iter().position(|&s| s >= t - 1e-9).unwrap();
        (r.trace.p_m[k], r.trace.p_d_m[k])
    };
    let (p, d) = at(1.5);
    assert!((d - nalgebra::Vector3::new(0.60, 0.10, 0.40)).norm() < 1e-9);
    assert!(
        (p - d).norm() < 5e-3,
        "first pose: {} m off",
        (p - d).norm()
    );
    let (p, d) = at(3.4);
    assert!((d - nalgebra::Vector3::new(0.70, -0.10, 0.30)).norm() < 1e-9);
    assert!((p - d).norm() < 1e-3, "held pose: {} m off", (p - d).norm());
    // the tool points down
    let down = r.trace.rot_err_rad.last().unwrap().norm();
    assert!(down < 1e-2, "orientation error {down} rad");
    // free space: no force on the tool, no contact ever
    assert!(r.trace.contact_normal_n.iter().all(|&f| f == 0.0));
    assert!(r
        .trace
        .f_int_true
        .iter()
        .all(|w| w.iter().all(|&v| v == 0.0)));
    assert!(r.metrics.free_track_rms_m.is_finite());
    assert!(r.metrics.imp_track_rms_m.value.is_nan());
}

#[test]
fn a_circle_pressed_on_the_table_holds_its_force_step() {
    let sc = task(|t| {
        let (_, rest) = without_trajectory(&t);
        // a 5 cm circle 1 cm below the table top (z = 0.10 m) under force
        // tracking: the tool moves onto it in 2.5 s, presses from 3 s on
        rest.replacen(
            "[impedance]",
            "[circle]\ncentre_m = [0.55, -0.05, 0.09]\nradius_m = 0.05\nomega_rad_s = 1.0\n\
             duration_s = 4.0\ncontact = \"axial\"\ncontact_from_s = 3.0\nlead_in_s = 2.5\n\
             rpy_rad = [3.14159265358979, 0.0, 0.0]\n\n[controller]\nouter = \"force_tracking\"\n\
             f_des_n = 10.0\n\n[metrics]\nlate_window_s = 1.5\n\n[impedance]",
            1,
        )
        .replacen("seed = 1\n", "seed = 1\ntask = \"circle\"\n", 1)
        .replace(
            "stiffness_n_m = [1000.0, 1000.0, 1000.0]",
            "stiffness_n_m = [1000.0, 1000.0, 0.0]",
        )
    });
    let r = run_ok(&sc);
    let late = r.metrics.late.as_ref().unwrap();
    println!(
        "force held {:.3} N, RMS error {:.3} N, tangential error {:.2e} m",
        late.force_mean_late_n.value,
        late.force_err_rms_late_n.value,
        late.tang_err_rms_late_m.value
    );
    assert!(
        (late.force_mean_late_n.value - 10.0).abs() < 0.5,
        "{:?}",
        late.force_mean_late_n
    );
    assert!(
        late.tang_err_rms_late_m.value < 1e-4,
        "{:?}",
        late.tang_err_rms_late_m
    );
    // a fixed task frame: the contract's residual is defined here
    assert!(r.metrics.imp_resid_rms_n.is_finite());
}

#[test]
fn a_task_without_its_section_or_with_another_is_refused_by_name() {
    let err = scenario(|t| t.replacen("seed = 1\n", "seed = 1\ntask = \"circle\"\n", 1))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("[trajectory]") && err.contains("circle"),
        "{err}"
    );
    let err = scenario(|t| {
        let (_, rest) = without_trajectory(&t);
        rest.replacen("seed = 1\n", "seed = 1\ntask = \"circle\"\n", 1)
    })
    .unwrap_err()
    .to_string();
    assert!(err.contains("`task`") && err.contains("[circle]"), "{err}");
    let err = scenario(|t| t.replacen("seed = 1\n", "seed = 1\nenvironment = \"ring\"\n", 1))
        .unwrap_err()
        .to_string();
    assert!(err.contains("[table]") || err.contains("[ring]"), "{err}");
}
