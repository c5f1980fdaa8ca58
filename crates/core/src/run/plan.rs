//! The plan a run follows: the task from the start pose on the believed
//! table, the circle's start, and the reach of every waypoint.

use implab_control::joint::{DlsIk, IkParams};
use implab_control::{Chain, TaskRows};
use implab_sim::TablePose;
use nalgebra::{Isometry3, SVector, UnitQuaternion, Vector3};

use super::error::{invalid, invalid_key, RunError};
use implab_scenario::plan::{Circle, Plan, PressAndWipe, Trajectory};
use implab_scenario::{CircleContact, Scenario, TaskSpec, WaypointFrame};

/// The names of the Cartesian task rows.
pub const AXIS_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The table pose the controller plans on (none without a table).
fn planned_table(sc: &Scenario) -> Option<TablePose> {
    let (t, p) = (sc.raw.table()?, &sc.raw.plan);
    Some(TablePose {
        position_m: Vector3::from(p.table_position_m.unwrap_or(t.position_m)),
        rpy_rad: Vector3::from(p.table_rpy_rad.unwrap_or(t.rpy_rad)),
    })
}

/// The plan of a scenario's task from the start pose `start` (what the
/// encoders say), on the planned table where the task needs one.
pub(crate) fn plan_of(sc: &Scenario, start: Isometry3<f64>) -> Result<Plan, RunError> {
    let table = planned_table(sc);
    let on_table =
        || table.ok_or_else(|| invalid(sc, "`task`: the task is planned on a table".into()));
    let rpy = |a: [f64; 3]| UnitQuaternion::from_euler_angles(a[0], a[1], a[2]);
    let twist_free = |surface: &Isometry3<f64>| twist_is_free(sc, surface);
    Ok(match sc.raw.task_spec().map_err(invalid_key(sc))? {
        TaskSpec::PressAndWipe(tr) => Plan::Moves(Trajectory::press_and_wipe(
            start,
            &PressAndWipe {
                surface: on_table()?.isometry(),
                twist_from_start: twist_free(&on_table()?.isometry()),
                approach_height_m: tr.approach_height_m,
                press_depth_m: tr.press_depth_m,
                wipe_start_m: tr.wipe_start_m,
                wipe_end_m: tr.wipe_end_m,
                durations_s: [
                    tr.approach_s,
                    tr.descend_s,
                    tr.press_s,
                    tr.wipe_s,
                    tr.hold_s,
                    tr.retract_s,
                ],
            },
        )),
        TaskSpec::PressAndHold(h) => Plan::Moves(Trajectory::press_and_wipe(
            start,
            &PressAndWipe {
                surface: on_table()?.isometry(),
                twist_from_start: twist_free(&on_table()?.isometry()),
                approach_height_m: h.approach_height_m,
                press_depth_m: h.press_depth_m,
                wipe_start_m: h.point_m,
                wipe_end_m: h.point_m,
                durations_s: [h.approach_s, h.descend_s, h.press_s, 0.0, 0.0, h.retract_s],
            },
        )),
        TaskSpec::Circle(c) => Plan::circle(start, circle_of(c, &start), c.lead_in_s),
        TaskSpec::Waypoints(w) => {
            let frame = match w.frame {
                WaypointFrame::Base => Isometry3::identity(),
                WaypointFrame::Table => on_table()?.isometry(),
            };
            let mut rot = frame.rotation.inverse() * start.rotation;
            let moves: Vec<_> = w
                .point
                .iter()
                .map(|p| {
                    if let Some(a) = p.rpy_rad {
                        rot = rpy(a);
                    }
                    let local = Isometry3::from_parts(Vector3::from(p.p_m).into(), rot);
                    (frame * local, p.duration_s, p.contact)
                })
                .collect();
            Plan::Moves(Trajectory::through(
                start,
                frame.rotation.to_rotation_matrix(),
                &moves,
            ))
        }
    })
}

/// Whether the arm leaves the rotation about the planned surface's normal
/// free: the normal has a component on a rotation axis `robot.task_axes`
/// does not regulate. The press tasks then keep the start pose's turn about
/// the normal instead of turning the tool's x to the table's x: a rotation
/// the arm does not regulate is not the plan's to set (asked for, half a turn
/// away, it would leave the regulated rotation error undefined).
fn twist_is_free(sc: &Scenario, surface: &Isometry3<f64>) -> bool {
    use implab_scenario::TaskAxis;
    let n = surface.rotation * Vector3::z();
    [TaskAxis::Rx, TaskAxis::Ry, TaskAxis::Rz]
        .iter()
        .zip(n.iter())
        .any(|(a, c)| !sc.raw.robot.task_axes.contains(a) && c.abs() > 1e-9)
}

/// The circle of a `[circle]` section, the tool held at the start pose's
/// orientation unless `rpy_rad` says otherwise.
fn circle_of(c: &implab_scenario::CircleSection, start: &Isometry3<f64>) -> Circle {
    let rot = c.rpy_rad.map_or(start.rotation, |a| {
        UnitQuaternion::from_euler_angles(a[0], a[1], a[2])
    });
    Circle {
        centre_m: Vector3::from(c.centre_m),
        radius_m: c.radius_m,
        omega_rad_s: c.omega_rad_s,
        duration_s: c.duration_s,
        rot: rot.to_rotation_matrix(),
        radial: c.contact == CircleContact::Radial,
        contact_from_s: c.contact_from_s,
    }
}

/// For a circle that starts beside its first point: the joint positions
/// that put the tool there, by inverse kinematics on the controller's chain
/// from `q_seed` (none for the other tasks).
///
/// # Errors
/// A start out of the arm's reach, naming the key.
pub(crate) fn circle_start<const N: usize>(
    sc: &Scenario,
    chain: &Chain<N>,
    rows: TaskRows<N>,
    q_seed: &SVector<f64, N>,
) -> Result<Option<[f64; N]>, RunError> {
    let Ok(TaskSpec::Circle(c)) = sc.raw.task_spec() else {
        return Ok(None);
    };
    let Some(offset) = c.start_offset_m else {
        return Ok(None);
    };
    // beside the circle's first point, whatever lead-in follows
    let circle = circle_of(c, &chain.fk(q_seed));
    let goal = circle.start_m() + Vector3::from(offset);
    let target = Isometry3::from_parts(
        goal.into(),
        UnitQuaternion::from_rotation_matrix(&circle.rot),
    );
    let ik = DlsIk::new(
        IkParams {
            max_iters: 200,
            tol: 1e-12,
            ..IkParams::default()
        },
        rows,
    )?;
    let (q, _, residual) = ik.solve(chain, &target, q_seed);
    if residual > 1e-9 {
        return Err(invalid(
            sc,
            format!(
                "`circle.start_offset_m`: the start point ({:.4}, {:.4}, {:.4}) m is out of the \
                 arm's reach from its start configuration (IK residual {residual:.3e})",
                goal.x, goal.y, goal.z
            ),
        )
        .into());
    }
    Ok(Some(q.into()))
}

/// Checks that every waypoint of the plan is a pose the arm can reach (inverse
/// kinematics from the start configuration, within joint limits, to 0.1 mm
/// and 1 mrad).
///
/// # Errors
/// The first unreachable waypoint, naming the scenario.
pub(crate) fn check_reach<const N: usize>(
    sc: &Scenario,
    chain: &Chain<N>,
    rows: TaskRows<N>,
    q_start: &SVector<f64, N>,
    plan: &Plan,
) -> Result<(), RunError> {
    // press-and-wipe: the segments' ends by name, with the keys that place them
    const NAMES: [&str; 7] = [
        "start",
        "approach",
        "press",
        "wipe start",
        "wipe end",
        "hold",
        "retract",
    ];
    const KEYS: [&str; 7] = [
        "robot.start_q_rad",
        "trajectory.wipe_start_m, trajectory.approach_height_m",
        "trajectory.wipe_start_m, trajectory.press_depth_m",
        "trajectory.wipe_start_m",
        "trajectory.wipe_end_m",
        "trajectory.wipe_end_m",
        "trajectory.wipe_end_m, trajectory.approach_height_m",
    ];
    let named = sc.raw.task == implab_scenario::TaskKind::PressAndWipe;
    let ik = DlsIk::new(
        IkParams {
            max_iters: 500,
            tol: 1e-5,
            ..IkParams::default()
        },
        rows,
    )?;
    let mut q = *q_start;
    for (i, (pose, name)) in plan.checkpoints().iter().enumerate() {
        let (sol, _, residual) = ik.solve(chain, pose, &q);
        // only the task axes are the arm's to reach
        let mut e = implab_control::pose_err(pose, &chain.fk(&sol));
        for (k, v) in e.iter_mut().enumerate() {
            if !rows.regulates(k) {
                *v = 0.0;
            }
        }
        let (dp, dr) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if dp > 1e-4 || dr > 1e-3 {
            // the task axes the arm falls short on, and by how much
            let short: Vec<String> = e
                .iter()
                .enumerate()
                .filter(|&(k, v)| v.abs() > if k < 3 { 1e-4 } else { 1e-3 })
                .map(|(k, v)| {
                    let axis = AXIS_NAMES[k];
                    if k < 3 {
                        format!("{axis} by {:.1} mm", v.abs() * 1e3)
                    } else {
                        format!("{axis} by {:.1} mrad", v.abs() * 1e3)
                    }
                })
                .collect();
            let p = pose.translation.vector;
            let (what, keys) = if named {
                (
                    NAMES.get(i).copied().unwrap_or("trajectory").to_string(),
                    format!(
                        "`{}` and the planned table (`plan.table_*`, else `table.position_m`, \
                         `table.rpy_rad`)",
                        KEYS.get(i).unwrap_or(&"trajectory")
                    ),
                )
            } else {
                (name.clone(), format!("`[{}]`", sc.raw.task.section()))
            };
            return Err(invalid(
                sc,
                format!(
                    "the {what} pose ({:.3}, {:.3}, {:.3}) m, set by {keys}, \
                     is out of the arm's reach on {} (closest: {:.1} mm and {:.1} mrad \
                     away; IK residual {residual:.2e}; the robot's own models passed \
                     `implab robot check`)",
                    p.x,
                    p.y,
                    p.z,
                    short.join(", "),
                    dp * 1e3,
                    dr * 1e3
                ),
            )
            .into());
        }
        q = sol;
    }
    Ok(())
}

/// Duration of a scenario's trajectory, s.
#[must_use]
pub fn duration_s(sc: &Scenario) -> f64 {
    implab_scenario::limits::segments(&sc.raw)
        .iter()
        .map(|s| s.1)
        .sum()
}
