//! The task trajectory `x_d(t)`: approach, descend, press, wipe a line, hold,
//! retract. Each segment is a minimum-jerk move (zero velocity and
//! acceleration at both ends); orientation turns along the geodesic
//! (slerp) with the same time scaling.

use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};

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

/// A piecewise minimum-jerk trajectory with a planned surface.
#[derive(Debug, Clone)]
pub struct Trajectory {
    segments: Vec<Segment>,
    contact_segments: std::ops::Range<usize>,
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
}

impl Trajectory {
    /// The press-and-wipe trajectory from a start pose. The tool points along
    /// −normal of the planned surface from the approach point on.
    #[must_use]
    pub fn press_and_wipe(start: Isometry3<f64>, task: &PressAndWipe) -> Self {
        let tool_down = task.surface.rotation
            * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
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
        let mut t0_s = 0.0;
        let segments = task
            .durations_s
            .iter()
            .enumerate()
            .map(|(i, &d)| {
                let s = Segment {
                    t0_s,
                    duration_s: d,
                    from: poses[i],
                    to: poses[i + 1],
                };
                t0_s += d;
                s
            })
            .collect();
        Trajectory {
            segments,
            // press, wipe, hold
            contact_segments: 2..5,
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
            planned_contact: self.contact_segments.contains(&index),
        }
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
        }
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
}
