//! The task's plan `x_d(t)` with its task frame and planned contact: the
//! one abstraction every task of a scenario becomes ([`Plan`]).
//!
//! - Press-and-wipe (approach, descend, press, wipe a line, hold, retract),
//!   press-and-hold and a list of waypoints are piecewise minimum-jerk moves
//!   ([`Trajectory`]: zero velocity and acceleration at both ends of each
//!   segment; orientation along the geodesic with the same time scaling).
//! - A circle ([`Circle`]) is tracked at a constant rate after an optional
//!   minimum-jerk lead-in, with contact planned from a given time on (the force
//!   step of paper 001's experiment).
//!
//! Every sample carries its **task frame**, whose z axis is the planned
//! contact's outward surface normal (the impedance's and the desired force's
//! frame), and that frame's angular velocity: zero for a table, turning with
//! the path for a circle pressed against a ring's wall.

pub mod excitation;
pub mod perturbation;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

/// Desired tool-point state at one instant, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired {
    /// Position, m.
    pub p_m: Vector3<f64>,
    /// Velocity, m/s.
    pub v_m_s: Vector3<f64>,
    /// Acceleration, m/s².
    pub a_m_s2: Vector3<f64>,
    /// Orientation.
    pub rot: Rotation3<f64>,
    /// Angular velocity, rad/s.
    pub omega_rad_s: Vector3<f64>,
    /// Angular acceleration, rad/s².
    pub alpha_rad_s2: Vector3<f64>,
    /// Whether this instant is in a planned contact phase: the press, wipe and
    /// hold segments, where the desired point is at its depth below the planned
    /// surface (not the descent and retract that cross it).
    pub planned_contact: bool,
    /// The task frame (columns: its axes in the base frame); z is the planned
    /// contact's outward surface normal.
    pub task_frame: Rotation3<f64>,
    /// The task frame's angular velocity, base frame, rad/s.
    pub task_frame_omega_rad_s: Vector3<f64>,
}

/// One minimum-jerk segment between two poses.
#[derive(Debug, Clone, Copy)]
struct Segment {
    t0_s: f64,
    duration_s: f64,
    from: Isometry3<f64>,
    to: Isometry3<f64>,
}

/// Minimum-jerk scaling s(τ) and its first two time derivatives for a segment of length T.
fn min_jerk(tau: f64, duration_s: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let s = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t);
    let ds = 30.0 * t * t * (1.0 - t) * (1.0 - t) / duration_s;
    let dds = 60.0 * t * (1.0 - 3.0 * t + 2.0 * t * t) / (duration_s * duration_s);
    (s, ds, dds)
}

/// A piecewise minimum-jerk trajectory in a fixed task frame.
#[derive(Debug, Clone)]
pub struct Trajectory {
    segments: Vec<Segment>,
    /// Per segment: contact is planned during it.
    contact: Vec<bool>,
    /// The task frame (z: the planned surface's outward normal).
    frame: Rotation3<f64>,
}

/// The geometry and timing of a press-and-wipe task, in the planned table frame.
#[derive(Debug, Clone, Copy)]
pub struct PressAndWipe {
    /// The planned table surface frame in the base frame.
    pub surface: Isometry3<f64>,
    /// Approach/retract height above the surface, m.
    pub approach_height_m: f64,
    /// Desired depth below the surface while pressing, m.
    pub press_depth_m: f64,
    /// Line start, table frame (x, y), m.
    pub wipe_start_m: [f64; 2],
    /// Line end, table frame (x, y), m.
    pub wipe_end_m: [f64; 2],
    /// Segment durations, s: approach, descend, press, wipe, hold, retract.
    pub durations_s: [f64; 6],
    /// The tool's turn about the surface normal while it presses: `false`,
    /// its x along the planned table's x (an arm that regulates the rotation
    /// about the normal turns its tool there on the approach); `true`, the
    /// start pose's, the tool only swung until its z points along −normal
    /// (an arm that does not regulate that rotation: the plan then asks
    /// nothing of it, whichever way the tool frame is turned about it).
    pub twist_from_start: bool,
}

/// The tool's orientation while it presses: z along −normal of the planned
/// surface, x along the surface's x or (`twist_from_start`) the start
/// orientation swung by the least rotation that turns its z there.
fn pressing_orientation(start: &UnitQuaternion<f64>, task: &PressAndWipe) -> UnitQuaternion<f64> {
    let s = &task.surface.rotation;
    let table_x = s * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
    if !task.twist_from_start {
        return table_x;
    }
    let down = -(s * Vector3::z());
    match UnitQuaternion::rotation_between(&(start * Vector3::z()), &down) {
        Some(swing) => swing * start,
        // the tool points straight up: half a turn about the surface's x
        None => {
            UnitQuaternion::from_axis_angle(&(s * Vector3::x_axis()), std::f64::consts::PI) * start
        }
    }
}

impl Trajectory {
    /// The press-and-wipe trajectory from a start pose. The tool points along
    /// −normal of the planned surface from the approach point on, turned about
    /// the normal as [`PressAndWipe::twist_from_start`] says.
    #[must_use]
    pub fn press_and_wipe(start: Isometry3<f64>, task: &PressAndWipe) -> Self {
        let tool_down = pressing_orientation(&start.rotation, task);
        let at = |xy: [f64; 2], h: f64| {
            let p = task.surface * Point3::new(xy[0], xy[1], h);
            Isometry3::from_parts(p.coords.into(), tool_down)
        };
        let poses = [
            start,
            at(task.wipe_start_m, task.approach_height_m),
            at(task.wipe_start_m, -task.press_depth_m),
            at(task.wipe_start_m, -task.press_depth_m),
            at(task.wipe_end_m, -task.press_depth_m),
            at(task.wipe_end_m, -task.press_depth_m),
            at(task.wipe_end_m, task.approach_height_m),
        ];
        let moves: Vec<(Isometry3<f64>, f64, bool)> = poses[1..]
            .iter()
            .zip(task.durations_s)
            .enumerate()
            // press, wipe, hold
            .map(|(i, (&pose, d))| (pose, d, (2..5).contains(&i)))
            .collect();
        Self::through(start, task.surface.rotation.to_rotation_matrix(), &moves)
    }

    /// Minimum-jerk moves from `start` through `moves` (pose, duration in s,
    /// contact planned during the move), in the task frame `frame`.
    #[must_use]
    pub fn through(
        start: Isometry3<f64>,
        frame: Rotation3<f64>,
        moves: &[(Isometry3<f64>, f64, bool)],
    ) -> Self {
        let mut t0_s = 0.0;
        let mut from = start;
        let segments = moves
            .iter()
            .map(|&(to, d, _)| {
                let s = Segment {
                    t0_s,
                    duration_s: d,
                    from,
                    to,
                };
                t0_s += d;
                from = to;
                s
            })
            .collect();
        Trajectory {
            segments,
            contact: moves.iter().map(|m| m.2).collect(),
            frame,
        }
    }

    /// The poses the segments run between, start first.
    #[must_use]
    pub fn waypoints(&self) -> Vec<Isometry3<f64>> {
        let mut w: Vec<Isometry3<f64>> = self.segments.iter().map(|s| s.from).collect();
        w.extend(self.segments.last().map(|s| s.to));
        w
    }

    /// Total duration, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t0_s + s.duration_s)
    }

    /// The desired state at time `t_s` (held at the end after the last segment).
    #[must_use]
    pub fn at(&self, t_s: f64) -> Desired {
        let index = self
            .segments
            .iter()
            .position(|s| t_s < s.t0_s + s.duration_s)
            .unwrap_or(self.segments.len() - 1);
        let seg = &self.segments[index];
        let (s, ds, dds) = if seg.duration_s > 0.0 {
            min_jerk((t_s - seg.t0_s) / seg.duration_s, seg.duration_s)
        } else {
            (1.0, 0.0, 0.0)
        };
        let dp = seg.to.translation.vector - seg.from.translation.vector;
        let p_m = seg.from.translation.vector + dp * s;
        let rel = seg.to.rotation * seg.from.rotation.inverse();
        let axis_angle = rel.scaled_axis(); // base frame rotation vector
        let rot = (UnitQuaternion::from_scaled_axis(axis_angle * s) * seg.from.rotation)
            .to_rotation_matrix();
        Desired {
            p_m,
            v_m_s: dp * ds,
            a_m_s2: dp * dds,
            rot,
            omega_rad_s: axis_angle * ds,
            alpha_rad_s2: axis_angle * dds,
            planned_contact: self.contact[index],
            task_frame: self.frame,
            task_frame_omega_rad_s: Vector3::zeros(),
        }
    }
}

/// A horizontal circle `x = c_x + r·sin ωτ`, `y = c_y + r·cos ωτ` at the
/// centre's height, τ the time on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre, base frame, m (its z is the height of the circle).
    pub centre_m: Vector3<f64>,
    /// Radius, m.
    pub radius_m: f64,
    /// Angular rate ω, rad/s.
    pub omega_rad_s: f64,
    /// Time on the circle, s.
    pub duration_s: f64,
    /// The tool's orientation on the circle.
    pub rot: Rotation3<f64>,
    /// `true`: the contact normal is radial (a wall around the circle, the
    /// tool pressing outward); `false`: axial (a horizontal surface below).
    pub radial: bool,
    /// Run time from which contact is planned, s.
    pub contact_from_s: f64,
}

impl Circle {
    /// The outward radial unit vector at time τ on the circle.
    fn radial_at(&self, tau_s: f64) -> Vector3<f64> {
        let (s, c) = (self.omega_rad_s * tau_s).sin_cos();
        Vector3::new(s, c, 0.0)
    }

    /// The circle's first point, base frame, m.
    #[must_use]
    pub fn start_m(&self) -> Vector3<f64> {
        self.centre_m + self.radial_at(0.0) * self.radius_m
    }

    /// The desired state at time τ on the circle, run time `t_s` (for the
    /// planned contact).
    fn at(&self, tau_s: f64, t_s: f64) -> Desired {
        let (r, w) = (self.radius_m, self.omega_rad_s);
        let u = self.radial_at(tau_s);
        let (s, c) = (u.x, u.y);
        // the wall's outward normal points to the axis: z = −u, x = ẑ × u
        // (the direction of travel for ω > 0 is −x), y = z × x = −ẑ
        let task_frame = if self.radial {
            let x = Vector3::z().cross(&u);
            Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, -Vector3::z(), -u]))
        } else {
            Rotation3::identity()
        };
        Desired {
            p_m: self.centre_m + u * r,
            v_m_s: Vector3::new(r * w * c, -r * w * s, 0.0),
            a_m_s2: Vector3::new(-r * w * w * s, -r * w * w * c, 0.0),
            rot: self.rot,
            omega_rad_s: Vector3::zeros(),
            alpha_rad_s2: Vector3::zeros(),
            // a tick at the step time belongs to the step
            planned_contact: t_s + 1e-9 >= self.contact_from_s,
            task_frame,
            task_frame_omega_rad_s: if self.radial {
                Vector3::new(0.0, 0.0, -w)
            } else {
                Vector3::zeros()
            },
        }
    }
}

/// A task's plan: what the run loop asks of the tool at every instant.
#[derive(Debug, Clone)]
pub enum Plan {
    /// Minimum-jerk moves (press-and-wipe, press-and-hold, waypoints).
    Moves(Trajectory),
    /// A minimum-jerk lead-in (possibly of no segment), then a circle.
    Circle {
        /// The move onto the circle's first point.
        lead_in: Trajectory,
        /// The circle.
        circle: Circle,
    },
}

impl Plan {
    /// A circle after a lead-in of `lead_in_s` (s, 0: none) from `start`.
    #[must_use]
    pub fn circle(start: Isometry3<f64>, circle: Circle, lead_in_s: f64) -> Self {
        let first = Isometry3::from_parts(
            circle.start_m().into(),
            UnitQuaternion::from_rotation_matrix(&circle.rot),
        );
        // the lead-in's planned contact is the circle's, by time ([`Plan::at`])
        let moves = if lead_in_s > 0.0 {
            vec![(first, lead_in_s, false)]
        } else {
            Vec::new()
        };
        let frame = circle.at(0.0, 0.0).task_frame;
        Plan::Circle {
            lead_in: Trajectory::through(start, frame, &moves),
            circle,
        }
    }

    /// Total duration, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        match self {
            Plan::Moves(t) => t.duration_s(),
            Plan::Circle { lead_in, circle } => lead_in.duration_s() + circle.duration_s,
        }
    }

    /// The desired state at run time `t_s` (held at the end).
    #[must_use]
    pub fn at(&self, t_s: f64) -> Desired {
        match self {
            Plan::Moves(t) => t.at(t_s),
            Plan::Circle { lead_in, circle } => {
                let t_in = lead_in.duration_s();
                if t_s < t_in {
                    let mut d = lead_in.at(t_s);
                    d.planned_contact = t_s + 1e-9 >= circle.contact_from_s;
                    d
                } else {
                    let mut d = circle.at((t_s - t_in).min(circle.duration_s), t_s);
                    if t_s - t_in > circle.duration_s {
                        // held at the end, at rest
                        d.v_m_s = Vector3::zeros();
                        d.a_m_s2 = Vector3::zeros();
                        d.task_frame_omega_rad_s = Vector3::zeros();
                    }
                    d
                }
            }
        }
    }

    /// The poses the arm must be able to reach, with a name for each: the
    /// moves' ends, or sixteen points around the circle.
    #[must_use]
    pub fn checkpoints(&self) -> Vec<(Isometry3<f64>, String)> {
        match self {
            Plan::Moves(t) => t
                .waypoints()
                .into_iter()
                .enumerate()
                .map(|(i, p)| (p, format!("waypoint {i}")))
                .collect(),
            Plan::Circle { circle, .. } => (0..16)
                .map(|k| {
                    let a = f64::from(k) * std::f64::consts::TAU / 16.0;
                    let p = circle.centre_m + Vector3::new(a.sin(), a.cos(), 0.0) * circle.radius_m;
                    let pose = Isometry3::from_parts(
                        p.into(),
                        UnitQuaternion::from_rotation_matrix(&circle.rot),
                    );
                    (pose, format!("circle point at {:.1}°", a.to_degrees()))
                })
                .collect(),
        }
    }

    /// Whether the task frame ever turns.
    #[must_use]
    pub fn frame_turns(&self) -> bool {
        matches!(self, Plan::Circle { circle, .. } if circle.radial && circle.omega_rad_s != 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn task() -> PressAndWipe {
        PressAndWipe {
            surface: Isometry3::translation(0.75, 0.0, 0.1),
            approach_height_m: 0.05,
            press_depth_m: 0.01,
            wipe_start_m: [-0.2, 0.0],
            wipe_end_m: [0.2, 0.0],
            durations_s: [2.0, 1.0, 1.0, 3.0, 1.0, 1.0],
            twist_from_start: false,
        }
    }

    #[test]
    fn a_free_twist_keeps_the_start_turn_about_the_normal() {
        // the tool tilted by 0.1 rad and turned half a turn about the normal
        let start = Isometry3::from_parts(
            Vector3::new(0.7, 0.0, 0.4).into(),
            UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0)
                * UnitQuaternion::from_euler_angles(
                    std::f64::consts::PI,
                    0.0,
                    std::f64::consts::PI,
                ),
        );
        let fixed = Trajectory::press_and_wipe(start, &task()).at(3.5).rot;
        let free = Trajectory::press_and_wipe(
            start,
            &PressAndWipe {
                twist_from_start: true,
                ..task()
            },
        )
        .at(3.5)
        .rot;
        for r in [fixed, free] {
            assert_relative_eq!(r * Vector3::z(), -Vector3::z(), epsilon = 1e-12);
        }
        // fixed: x along the table's x; free: the start's x, only swung
        assert_relative_eq!(fixed * Vector3::x(), Vector3::x(), epsilon = 1e-12);
        assert!(
            (free * Vector3::x() + Vector3::x()).norm() < 1e-12,
            "{}",
            free * Vector3::x()
        );
        let swing = UnitQuaternion::from_rotation_matrix(&free) * start.rotation.inverse();
        assert_relative_eq!(swing.angle(), 0.1, epsilon = 1e-12);
    }

    #[test]
    fn segments_join_and_velocity_is_the_derivative() {
        let start = Isometry3::translation(0.7, 0.0, 0.4);
        let tr = Trajectory::press_and_wipe(start, &task());
        assert_relative_eq!(tr.duration_s(), 9.0);
        assert_relative_eq!(tr.at(0.0).p_m, start.translation.vector, epsilon = 1e-12);
        // pressing: 1 cm below the surface, tool pointing down
        let d = tr.at(3.5);
        assert_relative_eq!(d.p_m, Vector3::new(0.55, 0.0, 0.09), epsilon = 1e-12);
        assert!(d.planned_contact);
        assert!(
            !tr.at(2.9).planned_contact,
            "the descent is not planned contact"
        );
        assert_relative_eq!(d.rot * Vector3::z(), -Vector3::z(), epsilon = 1e-12);
        assert!(!tr.at(1.0).planned_contact);
        let h = 1e-6;
        for t in [0.3, 1.7, 2.5, 5.2, 8.4] {
            let fd_v = (tr.at(t + h).p_m - tr.at(t - h).p_m) / (2.0 * h);
            assert_relative_eq!(fd_v, tr.at(t).v_m_s, epsilon = 1e-6);
            let fd_a = (tr.at(t + h).v_m_s - tr.at(t - h).v_m_s) / (2.0 * h);
            assert_relative_eq!(fd_a, tr.at(t).a_m_s2, epsilon = 1e-5);
            let r1 = UnitQuaternion::from_rotation_matrix(&tr.at(t + h).rot);
            let r0 = UnitQuaternion::from_rotation_matrix(&tr.at(t - h).rot);
            let fd_w = (r1 * r0.inverse()).scaled_axis() / (2.0 * h);
            assert_relative_eq!(fd_w, tr.at(t).omega_rad_s, epsilon = 1e-6);
        }
        // held after the end
        assert_relative_eq!(tr.at(20.0).v_m_s.norm(), 0.0);
    }

    #[test]
    fn a_radial_circle_turns_its_frame_with_the_path() {
        let circle = Circle {
            centre_m: Vector3::new(0.8, 0.0, 0.09),
            radius_m: 0.3,
            omega_rad_s: 1.0,
            duration_s: 10.0,
            rot: Rotation3::identity(),
            radial: true,
            contact_from_s: 1.5,
        };
        let start = Isometry3::translation(0.8, 0.28, 0.09);
        let plan = Plan::circle(start, circle, 0.0);
        assert_relative_eq!(plan.duration_s(), 10.0);
        assert!(plan.frame_turns());
        let h = 1e-6;
        for t in [0.3, 1.7, 4.0, 8.2] {
            let d = plan.at(t);
            // on the circle; the frame's z is the wall's outward normal (inward radial)
            let u = (d.p_m - circle.centre_m) / circle.radius_m;
            assert_relative_eq!(u.norm(), 1.0, epsilon = 1e-12);
            assert_relative_eq!(d.task_frame * Vector3::z(), -u, epsilon = 1e-12);
            assert_relative_eq!(d.task_frame.matrix().determinant(), 1.0, epsilon = 1e-12);
            // the velocity is tangent, along −x of the frame for ω > 0
            assert_relative_eq!(d.v_m_s.dot(&u), 0.0, epsilon = 1e-12);
            assert!((d.task_frame.inverse() * d.v_m_s).x < 0.0);
            let fd_v = (plan.at(t + h).p_m - plan.at(t - h).p_m) / (2.0 * h);
            assert_relative_eq!(fd_v, d.v_m_s, epsilon = 1e-6);
            let fd_a = (plan.at(t + h).v_m_s - plan.at(t - h).v_m_s) / (2.0 * h);
            assert_relative_eq!(fd_a, d.a_m_s2, epsilon = 1e-5);
            // the frame's angular velocity is the derivative of its rotation
            let r1 = UnitQuaternion::from_rotation_matrix(&plan.at(t + h).task_frame);
            let r0 = UnitQuaternion::from_rotation_matrix(&plan.at(t - h).task_frame);
            let fd_w = (r1 * r0.inverse()).scaled_axis() / (2.0 * h);
            assert_relative_eq!(fd_w, d.task_frame_omega_rad_s, epsilon = 1e-6);
            assert_eq!(d.planned_contact, t >= 1.5);
        }
        // the tick at the step time belongs to the step
        assert!(plan.at(1.5 - 1e-12).planned_contact);
    }

    #[test]
    fn a_lead_in_ends_on_the_circle_at_rest() {
        let circle = Circle {
            centre_m: Vector3::new(0.6, 0.0, 0.2),
            radius_m: 0.1,
            omega_rad_s: 2.0,
            duration_s: 3.0,
            rot: Rotation3::identity(),
            radial: false,
            contact_from_s: 0.0,
        };
        let start = Isometry3::translation(0.5, 0.0, 0.4);
        let plan = Plan::circle(start, circle, 2.0);
        assert_relative_eq!(plan.duration_s(), 5.0);
        assert!(!plan.frame_turns());
        assert_relative_eq!(plan.at(0.0).p_m, start.translation.vector, epsilon = 1e-12);
        assert_relative_eq!(plan.at(2.0).p_m, circle.start_m(), epsilon = 1e-12);
        assert!(plan.at(0.5).planned_contact);
        // held at the end
        assert_relative_eq!(plan.at(6.0).v_m_s.norm(), 0.0);
        assert_eq!(plan.checkpoints().len(), 16);
    }
}
