//! Small SE(3) helpers and the crate's 6-vector convention.
//!
//! # 6-vector convention
//! Every 6-vector in this crate (twists, wrenches, pose errors, impedance
//! parameters, rows of the geometric Jacobian) is ordered
//! `[force / position (3); moment / orientation (3)]`:
//!
//! | index | twist / error          | wrench         | units          |
//! |-------|------------------------|----------------|----------------|
//! | 0..3  | linear (x, y, z)       | force          | m, m/s, N      |
//! | 3..6  | angular (x, y, z)      | moment         | rad, rad/s, N·m|
//!
//! Unless a name says otherwise (`_task`), vectors are expressed in the robot
//! base frame, angular velocities are *spatial* (base-frame) angular
//! velocities of the tool frame, and moments are taken about the tool point
//! (the origin of the chain's tip link).

use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3, Vector6};

/// Orientation error as a rotation vector, `log(R_target · Rᵀ)`, in the base frame (rad).
///
/// With this convention the angular velocity `ω = K·rot_err(R_target, R)` (base
/// frame, `K > 0`) rotates `R` towards `R_target`, and `exp([rot_err]×)·R = R_target`.
/// The result has norm in `[0, π]`. The computation goes through a unit
/// quaternion (Shepperd's method inside nalgebra) and `atan2`, so it is accurate
/// both for tiny angles and near `π` (where the axis sign is arbitrary).
#[must_use]
pub fn rot_err(r_target: &Rotation3<f64>, r: &Rotation3<f64>) -> Vector3<f64> {
    let rel = r_target * r.transpose();
    quat_log(&UnitQuaternion::from_rotation_matrix(&rel))
}

/// Same as [`rot_err`] for unit quaternions: `log(q_target · q⁻¹)` (rad, base frame).
#[must_use]
pub fn rot_err_quat(q_target: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) -> Vector3<f64> {
    quat_log(&(q_target * q.inverse()))
}

/// Rotation vector (axis·angle, rad) of a unit quaternion, angle in `[0, π]`.
#[must_use]
pub fn quat_log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let w = q.w;
    let v = q.imag();
    let s = v.norm();
    // Pick the hemisphere w >= 0 so that the angle is in [0, π].
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    if s == 0.0 {
        return Vector3::zeros();
    }
    // angle = 2·atan2(|v|, |w|); atan2 keeps full relative accuracy for small s
    // and is well conditioned at w ≈ 0 (angle ≈ π).
    let angle = 2.0 * s.atan2(w.abs());
    v * (sign * angle / s)
}

/// Rotation matrix of a rotation vector (rad): `exp([v]×)`.
#[must_use]
pub fn rot_exp(v: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::new(*v)
}

/// Coefficients `a = (1 − cos θ)/θ²`, `b = (θ − sin θ)/θ³` and their
/// derivatives divided by `θ`, `a'/θ`, `b'/θ`; Taylor series for small `θ`.
fn so3_coeffs(theta: f64) -> (f64, f64, f64, f64) {
    let t2 = theta * theta;
    if theta < 0.05 {
        let t4 = t2 * t2;
        (
            0.5 - t2 / 24.0 + t4 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0,
            -1.0 / 12.0 + t2 / 180.0 - t4 / 6720.0,
            -1.0 / 60.0 + t2 / 1260.0 - t4 / 60480.0,
        )
    } else {
        let (s, c) = theta.sin_cos();
        let t3 = t2 * theta;
        let a = (1.0 - c) / t2;
        let b = (theta - s) / t3;
        let da = s / t2 - 2.0 * (1.0 - c) / t3;
        let db = (1.0 - c) / t3 - 3.0 * (theta - s) / (t3 * theta);
        (a, b, da / theta, db / theta)
    }
}

/// Left Jacobian of SO(3), `J_l(φ) = I + a[φ]× + b[φ]×²` with
/// `a = (1 − cos θ)/θ²`, `b = (θ − sin θ)/θ³`, `θ = |φ|` (dimensionless).
///
/// For `R(t) = exp([φ(t)]×)` the spatial (base-frame) angular velocity is
/// `ω = J_l(φ) φ̇`.
#[must_use]
pub fn so3_left_jacobian(phi: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    let (a, b, _, _) = so3_coeffs(phi.norm());
    let k = phi.cross_matrix();
    nalgebra::Matrix3::identity() + k * a + k * k * b
}

/// `J̇_l(φ) φ̇`, the velocity-product part of the angular acceleration of
/// `exp([φ(t)]×)`: `α = J_l(φ) φ̈ + J̇_l(φ) φ̇` (rad/s² for φ̇ in rad/s).
#[must_use]
pub fn so3_left_jacobian_dot_times(phi: &Vector3<f64>, phi_dot: &Vector3<f64>) -> Vector3<f64> {
    let (_, b, da_t, db_t) = so3_coeffs(phi.norm());
    // θ̇·a'(θ) = (φ·φ̇)·a'(θ)/θ, likewise for b; [φ̇]×φ̇ = 0, [φ]×[φ̇]×φ̇ = 0.
    let pd = phi.dot(phi_dot);
    let c1 = phi.cross(phi_dot);
    c1 * (da_t * pd) + phi.cross(&c1) * (db_t * pd) + phi_dot.cross(&c1) * b
}

/// Pose error `[p_target − p; rot_err(R_target, R)]` (m; rad), base frame.
///
/// The linear part is the position difference of the two frame origins, the
/// angular part is [`rot_err`]. This is `x_r − x` in the notation of eq. (2).
#[must_use]
pub fn pose_err(target: &Isometry3<f64>, x: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - x.translation.vector;
    let dr = rot_err_quat(&target.rotation, &x.rotation);
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Rotate a base-frame 6-vector (twist or wrench about the same point) into a
/// frame with rotation `r` (rotation of that frame in the base frame): both
/// 3-vectors are multiplied by `rᵀ`.
#[must_use]
pub fn rotate_to_frame(r: &Rotation3<f64>, v_base: &Vector6<f64>) -> Vector6<f64> {
    let lin = r.inverse_transform_vector(&v_base.fixed_rows::<3>(0).into_owned());
    let ang = r.inverse_transform_vector(&v_base.fixed_rows::<3>(3).into_owned());
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// Inverse of [`rotate_to_frame`]: both 3-vectors are multiplied by `r`.
#[must_use]
pub fn rotate_from_frame(r: &Rotation3<f64>, v_frame: &Vector6<f64>) -> Vector6<f64> {
    let lin = r * v_frame.fixed_rows::<3>(0).into_owned();
    let ang = r * v_frame.fixed_rows::<3>(3).into_owned();
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// A Cartesian trajectory sample of the tool frame: pose, twist and its derivative.
///
/// Used for the desired trajectory `x_d` and for the impedance reference `x_r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianState {
    /// Tool pose in the base frame (translation in m).
    pub pose: Isometry3<f64>,
    /// Twist `[v (m/s); ω (rad/s)]`, base frame: velocity of the tool point and
    /// spatial angular velocity of the tool frame.
    pub twist: Vector6<f64>,
    /// Time derivative of `twist`, `[a (m/s²); α (rad/s²)]`, base frame.
    pub accel: Vector6<f64>,
}

impl CartesianState {
    /// A state at rest at `pose` (zero twist and acceleration).
    #[must_use]
    pub fn at_rest(pose: Isometry3<f64>) -> Self {
        Self {
            pose,
            twist: Vector6::zeros(),
            accel: Vector6::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn rot_err_recovers_rotation_vector() {
        let r = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        for v in [
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(1e-9, 2e-9, -3e-9),
            Vector3::new(0.0, 0.0, PI - 1e-7),
            Vector3::new(1.0, 1.0, 1.0).normalize() * (PI - 1e-5),
        ] {
            let target = rot_exp(&v) * r;
            let e = rot_err(&target, &r);
            assert_relative_eq!(e, v, epsilon = 1e-12, max_relative = 1e-9);
            let eq = rot_err_quat(
                &UnitQuaternion::from_rotation_matrix(&target),
                &UnitQuaternion::from_rotation_matrix(&r),
            );
            assert_relative_eq!(eq, v, epsilon = 1e-12, max_relative = 1e-9);
        }
    }

    #[test]
    fn rot_err_at_pi_has_norm_pi() {
        let r = Rotation3::identity();
        let target = Rotation3::from_axis_angle(&Vector3::x_axis(), PI);
        let e = rot_err(&target, &r);
        assert_relative_eq!(e.norm(), PI, epsilon = 1e-12);
        assert_relative_eq!(rot_exp(&e), target, epsilon = 1e-12);
    }

    #[test]
    fn omega_along_error_reduces_it() {
        let r = Rotation3::from_euler_angles(0.2, 0.1, -0.4);
        let target = Rotation3::from_euler_angles(-0.5, 0.3, 0.9);
        let e0 = rot_err(&target, &r);
        // Spatial angular velocity ω applied for dt: R ← exp(ω dt)·R.
        let r1 = rot_exp(&(e0 * 0.01)) * r;
        let e1 = rot_err(&target, &r1);
        assert!(e1.norm() < e0.norm());
        assert_relative_eq!(e1, e0 * 0.99, epsilon = 1e-12);
    }

    #[test]
    fn left_jacobian_gives_the_angular_velocity_and_acceleration() {
        // φ(t) = φ0 + v t + ½ w t²; compare with central differences of exp(φ(t)).
        for (phi0, v, w) in [
            (
                Vector3::new(0.3, -0.5, 0.9),
                Vector3::new(1.0, 0.2, -0.7),
                Vector3::new(-2.0, 1.0, 0.5),
            ),
            (
                Vector3::new(1e-3, 2e-3, -1e-3),
                Vector3::new(0.4, -0.3, 0.1),
                Vector3::new(0.3, 0.0, -1.0),
            ),
            (
                Vector3::new(0.02, 0.01, -0.03),
                Vector3::new(-0.5, 0.8, 0.2),
                Vector3::zeros(),
            ),
        ] {
            let phi = |t: f64| phi0 + v * t + w * (0.5 * t * t);
            let omega_fd =
                |t: f64, h: f64| rot_err(&rot_exp(&phi(t + h)), &rot_exp(&phi(t - h))) / (2.0 * h);
            let h = 1e-5;
            let omega = so3_left_jacobian(&phi0) * v;
            assert_relative_eq!(omega, omega_fd(0.0, h), epsilon = 1e-8);
            let alpha = so3_left_jacobian(&phi0) * w + so3_left_jacobian_dot_times(&phi0, &v);
            let h2 = 1e-4;
            let alpha_fd = (omega_fd(h2, 1e-6) - omega_fd(-h2, 1e-6)) / (2.0 * h2);
            assert_relative_eq!(alpha, alpha_fd, epsilon = 1e-5);
        }
        // Series and closed form agree at the switch.
        let a = so3_coeffs(0.05 - 1e-12);
        let b = so3_coeffs(0.05 + 1e-12);
        assert_relative_eq!(a.0, b.0, epsilon = 1e-12);
        assert_relative_eq!(a.1, b.1, epsilon = 1e-12);
        assert_relative_eq!(a.2, b.2, epsilon = 1e-10);
        assert_relative_eq!(a.3, b.3, epsilon = 1e-10);
    }

    #[test]
    fn frame_rotation_round_trip() {
        let r = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let v = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        let t = rotate_to_frame(&r, &v);
        assert_relative_eq!(rotate_from_frame(&r, &t), v, epsilon = 1e-12);
    }
}
