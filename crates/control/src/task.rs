//! The task coordinates an inner loop regulates: Cartesian rows of the tool
//! point's pose and, on an arm with more joints than Cartesian rows, posture
//! rows that hold chosen joints at a posture.
//!
//! # Redundancy: the posture task
//! Every inner loop of this crate works on a *square* task of `N` coordinates
//! for `N` joints (TDC's `M̄_x = J⁻ᵀ M̄ J⁻¹`, the IK's Newton step, DB-IC's
//! `J⁻¹`). An arm with more joints than regulated Cartesian axes (a 7-joint
//! arm regulating all six) completes its task with [`TaskRow::Posture`] rows:
//! the coordinate is the joint position `q_k` itself, its Jacobian row the unit
//! row `e_kᵀ`, its error `q_posture − q_k`, its reference velocity and
//! acceleration zero and its interaction force zero. This is task
//! augmentation with joint coordinates (the augmented, or extended, Jacobian
//! `[J_x; E]`): wherever the augmented Jacobian is regular, `(x, q_posture
//! joints)` is a coordinate system of the arm, so
//! - the Cartesian rows behave exactly as on a non-redundant arm: the same
//!   error dynamics, the same impedance, the same response to the
//!   interaction force, and
//! - the self-motion (the null space of `J_x`) is not left to drift: it is
//!   fixed by the posture rows, which follow their own error dynamics
//!   (`ë + K1 ė + K2 e = 0` in TDC and DB-IC; the joint gains behind the IK in
//!   the joint loops).
//!
//! The posture rows carry no force: `F_int` enters only the Cartesian rows,
//! and the torque `Jᵀ F` of a posture row acts on its own joint. Where the
//! augmented Jacobian is singular (an *algorithmic* singularity: the joints
//! not held cannot move the tool along a regulated axis) the loops use the
//! same damped inverse as at any other singularity. Choosing the held joint
//! is the user's: on an S-R-S arm (Panda, iiwa) a joint whose motion the
//! remaining six can always compensate, such as the upper-arm roll or the
//! last wrist joint.

use nalgebra::{Isometry3, SMatrix, SVector, UnitQuaternion, Vector3, Vector6};

use crate::error::ControlError;
use crate::spatial::{pose_err, rot_err_quat};

/// One coordinate of a task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskRow {
    /// A row of the tool point's pose error and twist `[v; ω]`, base frame:
    /// 0–2 translation along x, y, z (m), 3–5 rotation about x, y, z (rad).
    Cartesian(usize),
    /// The joint `joint` (0-based, base to tip) held at `q_rad` (rad; m for a
    /// prismatic joint): a posture row of a redundant arm (module docs).
    Posture {
        /// The joint's index.
        joint: usize,
        /// Its posture, rad (m).
        q_rad: f64,
    },
}

/// The `N` task coordinates of an arm of `N` joints (see the module docs).
///
/// Built from `[usize; N]` (every row Cartesian) or from a list of
/// [`TaskRow`]s; controllers check it ([`TaskRows::validate`]) when they are
/// constructed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskRows<const N: usize> {
    rows: [TaskRow; N],
}

impl<const N: usize> From<[usize; N]> for TaskRows<N> {
    fn from(rows: [usize; N]) -> Self {
        Self {
            rows: rows.map(TaskRow::Cartesian),
        }
    }
}

impl<const N: usize> From<[TaskRow; N]> for TaskRows<N> {
    fn from(rows: [TaskRow; N]) -> Self {
        Self { rows }
    }
}

impl<const N: usize> TaskRows<N> {
    /// The rows, in task order.
    #[must_use]
    pub fn rows(&self) -> &[TaskRow; N] {
        &self.rows
    }

    /// Check: Cartesian rows `< 6` and distinct, posture joints `< N` and
    /// distinct, postures finite.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first offending row.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (i, r) in self.rows.iter().enumerate() {
            let name = format!("task_rows[{i}]");
            // a posture row is the same coordinate as another on the same joint
            let dup = self.rows[..i].iter().any(|p| match (p, r) {
                (TaskRow::Cartesian(a), TaskRow::Cartesian(b)) => a == b,
                (TaskRow::Posture { joint: a, .. }, TaskRow::Posture { joint: b, .. }) => a == b,
                _ => false,
            });
            match *r {
                TaskRow::Cartesian(c) if c >= 6 => {
                    return Err(ControlError::invalid(name, c as f64, "must be < 6"));
                }
                TaskRow::Posture { joint, .. } if joint >= N => {
                    return Err(ControlError::invalid(
                        name,
                        joint as f64,
                        "posture joint must be < the joint count",
                    ));
                }
                TaskRow::Posture { q_rad, .. } if !q_rad.is_finite() => {
                    return Err(ControlError::invalid(name, q_rad, "posture must be finite"));
                }
                _ if dup => {
                    return Err(ControlError::invalid(name, i as f64, "duplicate row"));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Whether the Cartesian row `row` (0–5) is regulated.
    #[must_use]
    pub fn regulates(&self, row: usize) -> bool {
        self.rows.contains(&TaskRow::Cartesian(row))
    }

    /// The task Jacobian from the 6×N geometric Jacobian `j6` (base frame, at
    /// the tool point): its rows on the Cartesian rows, `e_kᵀ` on the posture rows.
    #[must_use]
    pub fn jacobian(&self, j6: &SMatrix<f64, 6, N>) -> SMatrix<f64, N, N> {
        SMatrix::<f64, N, N>::from_fn(|r, c| match self.rows[r] {
            TaskRow::Cartesian(k) => j6[(k, c)],
            TaskRow::Posture { joint, .. } => f64::from(u8::from(joint == c)),
        })
    }

    /// The task error `x_r − x` at the tool pose `x` and joints `q`: the
    /// [`pose_err`] rows on the Cartesian rows (m; rad), `q_posture − q_k` on
    /// the posture rows (rad; m).
    #[must_use]
    pub fn error(
        &self,
        x_r: &Isometry3<f64>,
        x: &Isometry3<f64>,
        q: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.error_of(&pose_err(x_r, x), q)
    }

    /// [`TaskRows::error`] from the pose error `e6 = pose_err(x_r, x)`
    /// already computed.
    #[must_use]
    pub fn error_of(&self, e6: &Vector6<f64>, q: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|r, _| match self.rows[r] {
            TaskRow::Cartesian(k) => e6[k],
            TaskRow::Posture { joint, q_rad } => q_rad - q[joint],
        })
    }

    /// A base-frame 6-vector (twist, wrench, bias acceleration) on the task
    /// rows; 0 on the posture rows (a posture is not moved by the reference
    /// and carries no force).
    #[must_use]
    pub fn select(&self, v: &Vector6<f64>) -> SVector<f64, N> {
        self.pick(&(*v).into(), 0.0)
    }

    /// A per-row parameter: `per_axis[k]` on the Cartesian row `k`,
    /// `posture` on the posture rows (e.g. the gains of a law).
    #[must_use]
    pub fn pick(&self, per_axis: &[f64; 6], posture: f64) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|r, _| match self.rows[r] {
            TaskRow::Cartesian(k) => per_axis[k],
            TaskRow::Posture { .. } => posture,
        })
    }
}

/// The target orientation turned about the base-frame rotation axes that are
/// not task rows until it agrees with `q` about them: `log(q_target · q⁻¹)`
/// then has no component on those axes.
///
/// An arm with fewer than six joints regulates only some rows of the pose
/// error; the rotation about an axis it does not regulate is whatever its
/// kinematics make it, and may wander far (up to half a turn). Left in the
/// target, that error would couple into the regulated rows of the log map and
/// flip sign at π. With every rotation row regulated the target is returned
/// as it is. Each iteration removes the free components of the error and
/// leaves a second-order remainder; it stops below 1e-12 rad (at most 20).
#[must_use]
pub fn align_free_rotations<const N: usize>(
    q_target: &UnitQuaternion<f64>,
    q: &UnitQuaternion<f64>,
    rows: &TaskRows<N>,
) -> UnitQuaternion<f64> {
    let free: [bool; 3] = std::array::from_fn(|k| !rows.regulates(k + 3));
    if !free.iter().any(|&f| f) {
        return *q_target;
    }
    let mut t = *q_target;
    for _ in 0..20 {
        let e = rot_err_quat(&t, q);
        let c = Vector3::from_fn(|k, _| if free[k] { -e[k] } else { 0.0 });
        if c.amax() < 1e-12 {
            break;
        }
        t = UnitQuaternion::from_scaled_axis(c) * t;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn redundant() -> TaskRows<3> {
        TaskRows::from([
            TaskRow::Cartesian(0),
            TaskRow::Posture {
                joint: 1,
                q_rad: 0.5,
            },
            TaskRow::Cartesian(5),
        ])
    }

    #[test]
    fn cartesian_rows_pick_the_pose_rows_and_posture_rows_the_joint() {
        let rows = redundant();
        rows.validate().unwrap();
        let j6 = SMatrix::<f64, 6, 3>::from_fn(|r, c| (10 * r + c) as f64);
        let j = rows.jacobian(&j6);
        assert_eq!(j.row(0), j6.row(0));
        assert_eq!(
            j.row(1).clone_owned(),
            nalgebra::RowVector3::new(0.0, 1.0, 0.0)
        );
        assert_eq!(j.row(2), j6.row(5));
        let x_r = Isometry3::from_parts(
            Translation3::new(0.1, 0.2, 0.3),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.01)),
        );
        let e = rows.error(
            &x_r,
            &Isometry3::identity(),
            &SVector::from([0.0, 0.2, 0.0]),
        );
        let e6 = pose_err(&x_r, &Isometry3::identity());
        assert_relative_eq!(e[0], e6[0]);
        assert_relative_eq!(e[1], 0.3);
        assert_relative_eq!(e[2], e6[5]);
        let v = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(rows.select(&v), SVector::from([1.0, 0.0, 6.0]));
        assert_eq!(rows.pick(&[7.0; 6], 9.0), SVector::from([7.0, 9.0, 7.0]));
        assert!(rows.regulates(0) && rows.regulates(5) && !rows.regulates(1));
    }

    #[test]
    fn all_cartesian_rows_are_the_pose_rows() {
        let rows = TaskRows::from([2, 0]);
        let v = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(rows.select(&v), SVector::from([3.0, 1.0]));
    }

    #[test]
    fn bad_rows_are_refused() {
        assert!(TaskRows::from([0, 6]).validate().is_err());
        assert!(TaskRows::from([1, 1]).validate().is_err());
        let twice = TaskRows::from([
            TaskRow::Posture {
                joint: 0,
                q_rad: 0.0,
            },
            TaskRow::Posture {
                joint: 0,
                q_rad: 1.0,
            },
        ]);
        assert!(twice.validate().is_err());
        let out = TaskRows::from([
            TaskRow::Cartesian(0),
            TaskRow::Posture {
                joint: 2,
                q_rad: 0.0,
            },
        ]);
        assert!(out.validate().is_err());
        let nan = TaskRows::from([
            TaskRow::Cartesian(0),
            TaskRow::Posture {
                joint: 1,
                q_rad: f64::NAN,
            },
        ]);
        assert!(nan.validate().is_err());
    }

    #[test]
    fn free_rotations_follow_the_actual_and_regulated_ones_stay() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 2.9);
        let target = UnitQuaternion::from_euler_angles(0.1, 0.25, -0.4);
        // rz free: no error about z is left, and the target only turned about z
        let t = align_free_rotations(&target, &q, &TaskRows::from([0, 1, 2, 3, 4]));
        let e = rot_err_quat(&t, &q);
        assert!(e.z.abs() < 1e-12, "{e}");
        let turn = rot_err_quat(&t, &target);
        assert!(turn.xy().norm() < 1e-12 && turn.z.abs() > 0.1, "{turn}");
        // every rotation free: the target is the actual orientation
        let t = align_free_rotations(&target, &q, &TaskRows::from([0, 1, 2]));
        assert!(t.angle_to(&q) < 1e-12);
        // every rotation regulated: unchanged
        let t = align_free_rotations(&target, &q, &TaskRows::from([0, 1, 2, 3, 4, 5]));
        assert_eq!(t, target);
    }
}
