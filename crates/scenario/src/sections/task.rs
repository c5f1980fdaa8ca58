//! The task sections: `[trajectory]`, `[press_and_hold]`, `[circle]`, `[waypoints]`.

use serde::{Deserialize, Serialize};

use crate::kinds::{CircleContact, WaypointFrame};

/// `[trajectory]`: approach, press, wipe a line, retract; table-frame geometry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySection {
    /// Height of the approach and retract points above the planned surface, m.
    pub approach_height_m: f64,
    /// Depth of the desired tool point below the planned surface while pressing, m.
    pub press_depth_m: f64,
    /// Start of the wiped line, table-frame (x, y), m.
    pub wipe_start_m: [f64; 2],
    /// End of the wiped line, table-frame (x, y), m.
    pub wipe_end_m: [f64; 2],
    /// Move from the start pose to the approach point, s.
    pub approach_s: f64,
    /// Descend to the press depth, s.
    pub descend_s: f64,
    /// Hold the press before wiping, s.
    pub press_s: f64,
    /// Wipe the line, s.
    pub wipe_s: f64,
    /// Hold at the end of the line, s.
    pub hold_s: f64,
    /// Retract to the approach height, s.
    pub retract_s: f64,
}

/// `[press_and_hold]`: approach, press one point of the planned table, hold,
/// retract; table-frame geometry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PressAndHoldSection {
    /// Height of the approach and retract points above the planned surface, m.
    pub approach_height_m: f64,
    /// Depth of the desired tool point below the planned surface while pressing, m.
    pub press_depth_m: f64,
    /// The pressed point, table-frame (x, y), m.
    pub point_m: [f64; 2],
    /// Move from the start pose to the approach point, s.
    pub approach_s: f64,
    /// Descend to the press depth, s.
    pub descend_s: f64,
    /// Hold the press, s.
    pub press_s: f64,
    /// Retract to the approach height, s.
    pub retract_s: f64,
}

/// `[circle]`: a horizontal circle `x = c_x + r·sin ωτ`, `y = c_y + r·cos ωτ`
/// at the height of its centre (τ the time on the circle), with the planned
/// contact (and `controller.f_des_n`) from `contact_from_s` on.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CircleSection {
    /// Centre, base frame, m (its z is the tool point's height on the circle).
    pub centre_m: [f64; 3],
    /// Radius, m.
    pub radius_m: f64,
    /// Angular rate ω, rad/s (positive: clockwise seen from above).
    pub omega_rad_s: f64,
    /// Time on the circle, s.
    pub duration_s: f64,
    /// Where the planned contact normal points: `radial` (default; a wall
    /// around the circle, the task frame turns with the path) or `axial` (a
    /// horizontal surface below the circle).
    #[serde(default = "default_circle_contact")]
    pub contact: CircleContact,
    /// Run time from which contact is planned and the desired force acts, s
    /// (the force step).
    #[serde(default)]
    pub contact_from_s: f64,
    /// Start the robot at rest at the circle's first point plus this offset,
    /// base frame, m (joint positions by inverse kinematics from the start
    /// configuration); without it the robot starts where its start
    /// configuration puts it and `lead_in_s` brings it onto the circle.
    pub start_offset_m: Option<[f64; 3]>,
    /// Minimum-jerk move from the start pose onto the circle's first point, s
    /// (0: the circle starts at once).
    #[serde(default)]
    pub lead_in_s: f64,
    /// Tool orientation on the circle, roll, pitch, yaw in the base frame, rad
    /// (default: the start's).
    pub rpy_rad: Option<[f64; 3]>,
}

fn default_circle_contact() -> CircleContact {
    CircleContact::Radial
}

/// `[waypoints]`: minimum-jerk moves from the start pose through a list of
/// poses, each reached after its duration.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsSection {
    /// The frame the poses are written in: `base` (default) or `table` (the
    /// planned table's surface frame, which is then the task frame).
    #[serde(default = "default_waypoint_frame")]
    pub frame: WaypointFrame,
    /// The poses, in order (`[[waypoints.point]]`).
    pub point: Vec<WaypointSection>,
}

fn default_waypoint_frame() -> WaypointFrame {
    WaypointFrame::Base
}

/// One waypoint.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSection {
    /// Tool-point position, m, in the waypoints' frame.
    pub p_m: [f64; 3],
    /// Tool orientation, roll, pitch, yaw in the waypoints' frame, rad
    /// (default: that of the previous pose).
    pub rpy_rad: Option<[f64; 3]>,
    /// Time of the move from the previous pose to this one, s.
    pub duration_s: f64,
    /// Whether contact is planned during the move to this pose (the desired
    /// force acts there).
    #[serde(default)]
    pub contact: bool,
}
