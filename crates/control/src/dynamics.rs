//! Nominal rigid-body dynamics of a [`Chain<N>`] from its URDF inertials.
//!
//! ```text
//! τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + D q̇ + F_c tanh(q̇ / v_s)        (joint space)
//! M(q) = M_rb(q) + diag(armature)
//! ```
//!
//! [`NominalModel`] is what a controller *believes* about the robot: the
//! URDF's link inertials (fixed children merged, see [`LinkInertial`]),
//! optionally scaled by a mass factor and extended by a tip payload, plus
//! per-joint parameters that a URDF cannot (armature) or need not carry:
//! - `armature_kg_m2`: reflected rotor inertia `J_rotor·gr²` added to the
//!   diagonal of `M` (kg·m²; kg for prismatic joints). A robot's description
//!   gives it (`[nominal] armature_kg_m2` of its `robot.toml`).
//! - `viscous`: joint viscous friction `D` (N·m·s/rad; N·s/m).
//! - `coulomb`: joint Coulomb friction `F_c` (N·m; N), smoothed as
//!   `F_c tanh(q̇/v_s)` with the slip speed `v_s` (rad/s; m/s).
//!
//! Model error is then a settable difference from the truth (e.g. MuJoCo):
//! [`NominalModel::with_mass_scale`], [`NominalModel::with_payload`], wrong or
//! missing armature/friction.
//!
//! # Algorithms (all per-call functions allocation-free, fixed-size arrays)
//! - Inverse dynamics by the recursive Newton–Euler algorithm (RNEA), with
//!   all vectors in the base frame: forward pass of body angular velocity,
//!   angular acceleration and origin acceleration, gravity entering as a
//!   base acceleration `−g`; backward pass of forces and moments about each
//!   body origin; `τ_i = z_i·n_i` (revolute) or `z_i·f_i` (prismatic).
//! - Mass matrix by the composite-rigid-body algorithm (CRBA) with 6×6
//!   spatial inertias `[[I_O, [h]×], [−[h]×, m 1]]` about the base origin
//!   (spatial vectors ordered `[ω; v_O]`, `h = m c`), joint motion vectors
//!   `S_i = [z_i; o_i × z_i]` (revolute) or `[0; z_i]` (prismatic), and
//!   `M_ij = S_iᵀ I^c_{max(i,j)} S_j` with `I^c_k` the composite inertia of
//!   bodies `k … N−1`.
//! - `g(q)`, `C(q,q̇)q̇` as RNEA calls with `q̇ = q̈ = 0` / without gravity.
//! - Forward dynamics `q̈ = M⁻¹(τ − bias)` by Cholesky (for test plants).
//! - The tool-point bias acceleration `J̇ q̇` from the RNEA forward pass.
//!
//! # Frames and units
//! Base frame, SI. Gravity is a base-frame acceleration vector, default
//! `(0, 0, −9.81)` m/s² (MuJoCo's default). Joint torques in N·m (N for
//! prismatic joints).

use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, Vector3, Vector6};

use crate::error::{check_non_negative, check_positive, ControlError};
use crate::kinematics::{Chain, ChainJoint, JointKind, LinkInertial};

/// Default gravity, base frame (m/s²): `(0, 0, −9.81)`, as in MuJoCo.
pub const DEFAULT_GRAVITY_M_S2: [f64; 3] = [0.0, 0.0, -9.81];

/// Default slip speed `v_s` of the smoothed Coulomb friction (rad/s; m/s).
pub const DEFAULT_COULOMB_SLIP: f64 = 1e-2;

/// A rigid payload attached to the tip frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass (kg), ≥ 0.
    pub mass_kg: f64,
    /// Centre of mass in the tip frame (m).
    pub com_tip_m: Vector3<f64>,
    /// Inertia about the centre of mass, tip-frame axes (kg·m²); zero for a point mass.
    pub inertia_kg_m2: Matrix3<f64>,
}

impl Payload {
    /// A point mass `mass_kg` (kg) at `com_tip_m` (m, tip frame).
    #[must_use]
    pub fn point(mass_kg: f64, com_tip_m: Vector3<f64>) -> Self {
        Self {
            mass_kg,
            com_tip_m,
            inertia_kg_m2: Matrix3::zeros(),
        }
    }

    /// No payload.
    #[must_use]
    pub fn none() -> Self {
        Self::point(0.0, Vector3::zeros())
    }
}

/// Base-frame kinematic quantities of every body from one forward pass.
#[derive(Debug, Clone, Copy)]
struct Pass<const N: usize> {
    /// Body origin (m).
    o: [Vector3<f64>; N],
    /// Joint axis (unit).
    z: [Vector3<f64>; N],
    /// Body rotation.
    rot: [Matrix3<f64>; N],
    /// Body angular velocity (rad/s).
    w: [Vector3<f64>; N],
    /// Body angular acceleration (rad/s²).
    wd: [Vector3<f64>; N],
    /// Acceleration of the body origin (m/s²), including the base acceleration.
    a: [Vector3<f64>; N],
    /// Tool point (m).
    tip: Vector3<f64>,
    /// Tool frame, the same figure as [`Chain::fk`] (the same operations in
    /// the same order).
    tip_pose: Isometry3<f64>,
}

/// Each body's centre-of-mass offset `R c` (m) and inertia about its centre
/// `R I Rᵀ` (kg·m²), base-frame axes: what the RNEA and the CRBA both need.
#[derive(Debug, Clone, Copy)]
struct BodiesInBase<const N: usize> {
    rc: [Vector3<f64>; N],
    iw: [Matrix3<f64>; N],
}

/// [`NominalModel::dynamics_terms`] with the kinematics of the same pass.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DynamicsTerms<const N: usize> {
    /// `M(q)` (kg·m²; kg), armature included.
    pub mass: SMatrix<f64, N, N>,
    /// `C(q,q̇)q̇ + g(q) + D q̇ + F_c tanh(q̇/v_s)` (N·m; N).
    pub bias: SVector<f64, N>,
    /// `J̇ q̇` of the tool point, `[linear (m/s²); angular (rad/s²)]`, base frame.
    pub tip_bias: Vector6<f64>,
    /// Tool pose, base frame (m).
    pub tip_pose: Isometry3<f64>,
    /// Geometric Jacobian of the tool point, base frame (as [`Chain::jacobian`]).
    pub jacobian: SMatrix<f64, 6, N>,
}

/// Nominal joint-space dynamics of a serial chain. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct NominalModel<const N: usize> {
    joints: [ChainJoint; N],
    tip_offset: Isometry3<f64>,
    urdf_bodies: [LinkInertial; N],
    bodies: [LinkInertial; N],
    mass_scale: f64,
    payload: Payload,
    armature: SVector<f64, N>,
    viscous: SVector<f64, N>,
    coulomb: SVector<f64, N>,
    coulomb_slip: f64,
    gravity: Vector3<f64>,
}

fn check_vec<const N: usize>(name: &str, v: &SVector<f64, N>) -> Result<(), ControlError> {
    for i in 0..N {
        check_non_negative(format!("{name}[{i}]"), v[i])?;
    }
    Ok(())
}

impl<const N: usize> NominalModel<N> {
    /// The model of `chain` exactly as its URDF inertials say: mass scale 1,
    /// no payload, no armature, no friction, default gravity.
    #[must_use]
    pub fn from_chain(chain: &Chain<N>) -> Self {
        let bodies = *chain.inertials();
        Self {
            joints: *chain.joints(),
            tip_offset: *chain.tip_offset(),
            urdf_bodies: bodies,
            bodies,
            mass_scale: 1.0,
            payload: Payload::none(),
            armature: SVector::zeros(),
            viscous: SVector::zeros(),
            coulomb: SVector::zeros(),
            coulomb_slip: DEFAULT_COULOMB_SLIP,
            gravity: Vector3::from(DEFAULT_GRAVITY_M_S2),
        }
    }

    fn rebuild_bodies(&mut self) {
        let s = self.mass_scale;
        for (b, u) in self.bodies.iter_mut().zip(self.urdf_bodies.iter()) {
            *b = LinkInertial {
                mass_kg: u.mass_kg * s,
                com_m: u.com_m,
                inertia_kg_m2: u.inertia_kg_m2 * s,
            };
        }
        if N > 0 && (self.payload.mass_kg > 0.0 || self.payload.inertia_kg_m2 != Matrix3::zeros()) {
            let p = LinkInertial {
                mass_kg: self.payload.mass_kg,
                com_m: self.payload.com_tip_m,
                inertia_kg_m2: self.payload.inertia_kg_m2,
            }
            .transformed(&self.tip_offset);
            self.bodies[N - 1] = LinkInertial::merge(&[self.bodies[N - 1], p]);
        }
    }

    /// Scale every link's mass and inertia tensor by `scale` (> 0; centres of
    /// mass unchanged). The payload is not scaled.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] unless `scale` is finite and > 0.
    pub fn with_mass_scale(mut self, scale: f64) -> Result<Self, ControlError> {
        check_positive("mass_scale", scale)?;
        self.mass_scale = scale;
        self.rebuild_bodies();
        Ok(self)
    }

    /// Attach a rigid payload to the tip frame (replaces any previous payload),
    /// merged into the last body.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for a negative or non-finite mass.
    pub fn with_payload(mut self, payload: Payload) -> Result<Self, ControlError> {
        check_non_negative("payload.mass_kg", payload.mass_kg)?;
        self.payload = payload;
        self.rebuild_bodies();
        Ok(self)
    }

    /// Per-joint armature (reflected rotor inertia) added to the diagonal of
    /// `M` (kg·m²; kg), each ≥ 0.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first negative entry.
    pub fn with_armature(mut self, armature_kg_m2: SVector<f64, N>) -> Result<Self, ControlError> {
        check_vec("armature", &armature_kg_m2)?;
        self.armature = armature_kg_m2;
        Ok(self)
    }

    /// Per-joint viscous friction `D` (N·m·s/rad; N·s/m), each ≥ 0.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first negative entry.
    pub fn with_viscous_friction(mut self, d: SVector<f64, N>) -> Result<Self, ControlError> {
        check_vec("viscous", &d)?;
        self.viscous = d;
        Ok(self)
    }

    /// Per-joint Coulomb friction `F_c` (N·m; N, each ≥ 0), smoothed as
    /// `F_c tanh(q̇/v_s)` with slip speed `slip` (rad/s; m/s, > 0).
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for a negative `F_c` or a non-positive `slip`.
    pub fn with_coulomb_friction(
        mut self,
        f_c: SVector<f64, N>,
        slip: f64,
    ) -> Result<Self, ControlError> {
        check_vec("coulomb", &f_c)?;
        check_positive("coulomb_slip", slip)?;
        self.coulomb = f_c;
        self.coulomb_slip = slip;
        Ok(self)
    }

    /// Gravity acceleration in the base frame (m/s²), e.g. `(0, 0, −9.81)`.
    #[must_use]
    pub fn with_gravity(mut self, gravity_m_s2: Vector3<f64>) -> Self {
        self.gravity = gravity_m_s2;
        self
    }

    /// Mass scale applied to the URDF links.
    #[must_use]
    pub fn mass_scale(&self) -> f64 {
        self.mass_scale
    }

    /// The tip payload.
    #[must_use]
    pub fn payload(&self) -> &Payload {
        &self.payload
    }

    /// Payload mass (kg).
    #[must_use]
    pub fn payload_kg(&self) -> f64 {
        self.payload.mass_kg
    }

    /// Armature per joint (kg·m²; kg).
    #[must_use]
    pub fn armature(&self) -> &SVector<f64, N> {
        &self.armature
    }

    /// Viscous friction per joint (N·m·s/rad; N·s/m).
    #[must_use]
    pub fn viscous_friction(&self) -> &SVector<f64, N> {
        &self.viscous
    }

    /// Coulomb friction per joint (N·m; N).
    #[must_use]
    pub fn coulomb_friction(&self) -> &SVector<f64, N> {
        &self.coulomb
    }

    /// Gravity, base frame (m/s²).
    #[must_use]
    pub fn gravity_vector(&self) -> &Vector3<f64> {
        &self.gravity
    }

    /// The effective body inertials (scaled, payload merged into the last body), body frames.
    #[must_use]
    pub fn bodies(&self) -> &[LinkInertial; N] {
        &self.bodies
    }

    /// Total moving mass (kg), payload included.
    #[must_use]
    pub fn total_mass_kg(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass_kg).sum()
    }

    /// Forward pass: poses, velocities, accelerations; `a0` is the base acceleration.
    fn pass(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        a0: &Vector3<f64>,
    ) -> Pass<N> {
        let mut p = Pass {
            o: [Vector3::zeros(); N],
            z: [Vector3::zeros(); N],
            rot: [Matrix3::identity(); N],
            w: [Vector3::zeros(); N],
            wd: [Vector3::zeros(); N],
            a: [Vector3::zeros(); N],
            tip: Vector3::zeros(),
            tip_pose: Isometry3::identity(),
        };
        let mut t = Isometry3::identity();
        let (mut w, mut wd, mut a, mut o_prev) =
            (Vector3::zeros(), Vector3::zeros(), *a0, Vector3::zeros());
        for (i, j) in self.joints.iter().enumerate() {
            let tj = t * j.origin;
            let z = tj.rotation * j.axis.into_inner();
            t = j.apply_motion(&tj, q[i]);
            let o = t.translation.vector;
            let r = o - o_prev;
            // Acceleration of the point o as a point of the previous body.
            let a_o = a + wd.cross(&r) + w.cross(&w.cross(&r));
            let (zq, zqq) = (z * qd[i], z * qdd[i]);
            match j.kind {
                JointKind::Revolute => {
                    wd = wd + zqq + w.cross(&zq);
                    w += zq;
                    a = a_o;
                }
                JointKind::Prismatic => {
                    a = a_o + zqq + w.cross(&zq) * 2.0;
                }
            }
            p.o[i] = o;
            p.z[i] = z;
            p.rot[i] = *t.rotation.to_rotation_matrix().matrix();
            p.w[i] = w;
            p.wd[i] = wd;
            p.a[i] = a;
            o_prev = o;
        }
        p.tip_pose = t * self.tip_offset;
        p.tip = p.tip_pose.translation.vector;
        p
    }

    /// The bodies' inertial data in base-frame axes at the pass's pose.
    fn bodies_in_base(&self, p: &Pass<N>) -> BodiesInBase<N> {
        let mut out = BodiesInBase {
            rc: [Vector3::zeros(); N],
            iw: [Matrix3::zeros(); N],
        };
        for (i, b) in self.bodies.iter().enumerate() {
            out.rc[i] = p.rot[i] * b.com_m;
            out.iw[i] = p.rot[i] * b.inertia_kg_m2 * p.rot[i].transpose();
        }
        out
    }

    /// Rigid-body RNEA with base acceleration `a0` (= −g for gravity).
    fn rnea_rigid(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        a0: &Vector3<f64>,
    ) -> SVector<f64, N> {
        let p = self.pass(q, qd, qdd, a0);
        self.backward(&p, &self.bodies_in_base(&p))
    }

    /// The backward (force) half of the RNEA on a forward pass.
    fn backward(&self, p: &Pass<N>, w: &BodiesInBase<N>) -> SVector<f64, N> {
        let mut tau = SVector::<f64, N>::zeros();
        // Force / moment (about o_{i+1}) that body i exerts on body i+1.
        let mut f_next = Vector3::zeros();
        let mut n_next = Vector3::zeros();
        let mut o_next = Vector3::zeros();
        for i in (0..N).rev() {
            let b = &self.bodies[i];
            let (rc, i_w) = (w.rc[i], w.iw[i]);
            let a_c = p.a[i] + p.wd[i].cross(&rc) + p.w[i].cross(&p.w[i].cross(&rc));
            let f = a_c * b.mass_kg;
            let n = i_w * p.wd[i] + p.w[i].cross(&(i_w * p.w[i]));
            let f_i = f + f_next;
            let n_i = n + rc.cross(&f) + n_next + (o_next - p.o[i]).cross(&f_next);
            tau[i] = match self.joints[i].kind {
                JointKind::Revolute => p.z[i].dot(&n_i),
                JointKind::Prismatic => p.z[i].dot(&f_i),
            };
            f_next = f_i;
            n_next = n_i;
            o_next = p.o[i];
        }
        tau
    }

    /// Joint friction torque `D q̇ + F_c tanh(q̇/v_s)` (N·m; N).
    #[must_use]
    pub fn friction(&self, qd: &SVector<f64, N>) -> SVector<f64, N> {
        let s = self.coulomb_slip;
        SVector::<f64, N>::from_fn(|i, _| {
            let d = self.viscous[i] * qd[i];
            // no tanh to evaluate for a joint without Coulomb friction
            if self.coulomb[i] == 0.0 {
                d
            } else {
                d + self.coulomb[i] * (qd[i] / s).tanh()
            }
        })
    }

    /// Full inverse dynamics (N·m; N):
    /// `τ = M(q) q̈ + C(q,q̇) q̇ + g(q) + D q̇ + F_c tanh(q̇/v_s)`, armature included in `M`.
    #[must_use]
    pub fn inverse_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.rnea_rigid(q, qd, qdd, &-self.gravity)
            + self.armature.component_mul(qdd)
            + self.friction(qd)
    }

    /// Rigid-body part only, `M_rb(q) q̈ + C(q,q̇) q̇ + g(q)` (no armature, no friction), N·m; N.
    #[must_use]
    pub fn rnea(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.rnea_rigid(q, qd, qdd, &-self.gravity)
    }

    /// Gravity torque `g(q)` (N·m; N): the torque that holds the robot still at `q`.
    #[must_use]
    pub fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        let z = SVector::<f64, N>::zeros();
        self.rnea_rigid(q, &z, &z, &-self.gravity)
    }

    /// Centrifugal and Coriolis torque `C(q,q̇) q̇` (N·m; N).
    #[must_use]
    pub fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        self.rnea_rigid(q, qd, &SVector::zeros(), &Vector3::zeros())
    }

    /// Bias torque `C(q,q̇) q̇ + g(q) + D q̇ + F_c tanh(q̇/v_s)` (N·m; N), i.e.
    /// [`inverse_dynamics`](Self::inverse_dynamics) at `q̈ = 0`.
    #[must_use]
    pub fn bias(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        self.rnea_rigid(q, qd, &SVector::zeros(), &-self.gravity) + self.friction(qd)
    }

    /// Joint-space mass matrix `M(q)` by CRBA, armature on the diagonal
    /// (kg·m²; kg; mixed for mixed joints). Symmetric positive semi-definite,
    /// positive definite if every joint moves some mass or has armature.
    #[must_use]
    pub fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let p = self.pass(q, &SVector::zeros(), &SVector::zeros(), &Vector3::zeros());
        self.crba(&p, &self.bodies_in_base(&p))
    }

    /// `M(q)`, [`bias`](Self::bias)`(q, q̇)` and
    /// [`tip_bias_acceleration`](Self::tip_bias_acceleration)`(q, q̇)` from one
    /// forward pass instead of three (the same figures up to rounding: the
    /// pass's accelerations carry the base's `−g`, subtracted for the tip).
    #[must_use]
    pub fn dynamics_terms(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SVector<f64, N>, Vector6<f64>) {
        let a0 = -self.gravity;
        let p = self.pass(q, qd, &SVector::zeros(), &a0);
        let w = self.bodies_in_base(&p);
        let bias = self.backward(&p, &w) + self.friction(qd);
        (self.crba(&p, &w), bias, tip_acceleration(&p, &a0))
    }

    /// [`dynamics_terms`](Self::dynamics_terms) with the kinematics of the
    /// same pass: the tool pose and the geometric Jacobian, the same figures
    /// as [`Chain::fk_jacobian`] of the chain the model was built from.
    pub(crate) fn dynamics_terms_with_kinematics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> DynamicsTerms<N> {
        let a0 = -self.gravity;
        let p = self.pass(q, qd, &SVector::zeros(), &a0);
        let w = self.bodies_in_base(&p);
        let mut jacobian = SMatrix::<f64, 6, N>::zeros();
        for i in 0..N {
            let z = p.z[i];
            // a revolute joint's body origin is its joint point (no translation)
            let (lin, ang) = match self.joints[i].kind {
                JointKind::Revolute => (z.cross(&(p.tip - p.o[i])), z),
                JointKind::Prismatic => (z, Vector3::zeros()),
            };
            jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
        DynamicsTerms {
            mass: self.crba(&p, &w),
            bias: self.backward(&p, &w) + self.friction(qd),
            tip_bias: tip_acceleration(&p, &a0),
            tip_pose: p.tip_pose,
            jacobian,
        }
    }

    /// Whether this model's kinematics are `chain`'s (the same joints and
    /// tool offset, as [`from_chain`](Self::from_chain) copies them): then its
    /// poses are the chain's, figure for figure.
    pub(crate) fn has_kinematics_of(&self, chain: &Chain<N>) -> bool {
        self.joints == *chain.joints() && self.tip_offset == *chain.tip_offset()
    }

    /// Gravity torque [`gravity`](Self::gravity) and the tool pose at `q`
    /// from one kinematic pass (the pose the same figure as [`Chain::fk`] of
    /// the chain the model was built from).
    ///
    /// The RNEA at `q̇ = q̈ = 0` reduced to what survives: every body carries
    /// its weight only, so with `m_i` the mass and `h_i` the first moment
    /// (`Σ m_k c_k`, base frame) of bodies `i … N−1`,
    /// `τ_i = z_i · ((h_i − m_i o_i) × (−g))` (revolute) or `z_i · (−m_i g)`
    /// (prismatic): the same torque as [`gravity`](Self::gravity) up to
    /// rounding, without its inertia tensors and velocity terms.
    pub(crate) fn gravity_and_tip_pose(
        &self,
        q: &SVector<f64, N>,
    ) -> (SVector<f64, N>, Isometry3<f64>) {
        let mut o = [Vector3::zeros(); N];
        let mut z = [Vector3::zeros(); N];
        let mut c = [Vector3::zeros(); N];
        let mut t = Isometry3::identity();
        for (i, j) in self.joints.iter().enumerate() {
            let tj = t * j.origin;
            z[i] = tj.rotation * j.axis.into_inner();
            t = j.apply_motion(&tj, q[i]);
            o[i] = t.translation.vector;
            c[i] = (t * nalgebra::Point3::from(self.bodies[i].com_m)).coords;
        }
        let up = -self.gravity;
        let mut tau = SVector::<f64, N>::zeros();
        let (mut m, mut h) = (0.0, Vector3::zeros());
        for i in (0..N).rev() {
            let b = &self.bodies[i];
            m += b.mass_kg;
            h += c[i] * b.mass_kg;
            tau[i] = match self.joints[i].kind {
                JointKind::Revolute => z[i].dot(&(h - o[i] * m).cross(&up)),
                JointKind::Prismatic => z[i].dot(&up) * m,
            };
        }
        (tau, t * self.tip_offset)
    }

    /// The composite-rigid-body half of [`mass_matrix`](Self::mass_matrix):
    /// only the pass's poses and axes are used. The composite inertia of
    /// bodies `i … N−1` about the base origin is kept as its mass `m`, first
    /// moment `h` and rotational inertia `I_O` (the blocks of the spatial
    /// inertia `[[I_O, [h]×], [−[h]×, m 1]]`), and applied to a motion vector
    /// `[ω; v]` as `[I_O ω + h × v; m v − h × ω]`.
    fn crba(&self, p: &Pass<N>, w: &BodiesInBase<N>) -> SMatrix<f64, N, N> {
        let mut comp = [(0.0, Vector3::zeros(), Matrix3::zeros()); N];
        let (mut m, mut h, mut i_o) = (0.0, Vector3::<f64>::zeros(), Matrix3::<f64>::zeros());
        for i in (0..N).rev() {
            let b = &self.bodies[i];
            let c = p.o[i] + w.rc[i];
            m += b.mass_kg;
            h += c * b.mass_kg;
            i_o +=
                w.iw[i] + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * b.mass_kg;
            comp[i] = (m, h, i_o);
        }
        // joint motion vectors S = [ω; v_O]
        let motion: [(Vector3<f64>, Vector3<f64>); N] = core::array::from_fn(|i| {
            let z = p.z[i];
            match self.joints[i].kind {
                JointKind::Revolute => (z, p.o[i].cross(&z)),
                JointKind::Prismatic => (Vector3::zeros(), z),
            }
        });
        let mut mm = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            let (mi, hi, ii) = &comp[i];
            let (om, v) = &motion[i];
            let f_ang = ii * om + hi.cross(v);
            let f_lin = v * *mi - hi.cross(om);
            for j in 0..=i {
                let (oj, vj) = &motion[j];
                let x = oj.dot(&f_ang) + vj.dot(&f_lin);
                mm[(i, j)] = x;
                mm[(j, i)] = x;
            }
            mm[(i, i)] += self.armature[i];
        }
        mm
    }

    /// Forward dynamics `q̈ = M(q)⁻¹ (τ − bias(q, q̇))` (rad/s²; m/s²) by
    /// Cholesky; `None` if `M` is not positive definite.
    #[must_use]
    pub fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        let m = self.mass_matrix(q);
        let rhs = tau - self.bias(q, qd);
        m.cholesky().map(|c| c.solve(&rhs))
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇` (J), armature included.
    #[must_use]
    pub fn kinetic_energy(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Potential energy `−Σ m_i g·c_i(q)` (J), zero with all centres of mass at the base origin.
    #[must_use]
    pub fn potential_energy(&self, q: &SVector<f64, N>) -> f64 {
        let z = SVector::<f64, N>::zeros();
        let p = self.pass(q, &z, &z, &Vector3::zeros());
        (0..N)
            .map(|i| {
                let b = &self.bodies[i];
                -b.mass_kg * self.gravity.dot(&(p.o[i] + p.rot[i] * b.com_m))
            })
            .sum()
    }

    /// Tool-point bias acceleration `J̇(q, q̇) q̇`, `[linear (m/s²); angular
    /// (rad/s²)]`, base frame: the tool point's acceleration at `q̈ = 0`
    /// without gravity. With it, `ẍ = J q̈ + J̇ q̇` for the geometric Jacobian
    /// of [`Chain::jacobian`].
    #[must_use]
    pub fn tip_bias_acceleration(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> Vector6<f64> {
        if N == 0 {
            return Vector6::zeros();
        }
        let p = self.pass(q, qd, &SVector::zeros(), &Vector3::zeros());
        tip_acceleration(&p, &Vector3::zeros())
    }
}

/// The tip's acceleration from a forward pass whose base accelerates at `a0`,
/// less `a0` (a base acceleration moves every point alike).
fn tip_acceleration<const N: usize>(p: &Pass<N>, a0: &Vector3<f64>) -> Vector6<f64> {
    if N == 0 {
        return Vector6::zeros();
    }
    let (w, wd) = (p.w[N - 1], p.wd[N - 1]);
    let r = p.tip - p.o[N - 1];
    let a = p.a[N - 1] - a0 + wd.cross(&r) + w.cross(&w.cross(&r));
    Vector6::new(a.x, a.y, a.z, wd.x, wd.y, wd.z)
}

/// The `<dynamics damping friction>` of the chain's joints in a URDF:
/// `(viscous (N·m·s/rad; N·s/m), Coulomb (N·m; N))`, 0 where a joint has none.
/// Feed them to [`NominalModel::with_viscous_friction`] and
/// [`NominalModel::with_coulomb_friction`] for a model that knows the friction.
#[must_use]
pub fn urdf_joint_friction<const N: usize>(
    chain: &Chain<N>,
    robot: &urdf_rs::Robot,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let mut d = SVector::<f64, N>::zeros();
    let mut c = SVector::<f64, N>::zeros();
    for (i, name) in chain.joint_names().iter().enumerate() {
        if let Some(dy) = robot
            .joints
            .iter()
            .find(|j| &j.name == name)
            .and_then(|j| j.dynamics.as_ref())
        {
            d[i] = dy.damping;
            c[i] = dy.friction;
        }
    }
    (d, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    const L1: f64 = 0.7;
    const LC1: f64 = 0.3;
    const LC2: f64 = 0.25;
    const M1: f64 = 2.0;
    const M2: f64 = 1.5;
    const I1: f64 = 0.08;
    const I2: f64 = 0.03;
    const G: f64 = 9.81;

    /// Planar 2R arm in the xy plane; gravity along −y in the tests.
    fn planar() -> Chain<2> {
        let xml = format!(
            r#"<robot name="p"><link name="base"/>
  <link name="l1"><inertial><origin xyz="{LC1} 0 0"/><mass value="{M1}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="{I1}"/></inertial></link>
  <link name="l2"><inertial><origin xyz="{LC2} 0 0"/><mass value="{M2}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="{I2}"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.5 0 0"/></joint>
</robot>"#
        );
        Chain::from_urdf_str(&xml, "base", "tool").unwrap()
    }

    #[test]
    fn planar_two_link_matches_hand_formulas() {
        let model = NominalModel::from_chain(&planar()).with_gravity(Vector3::new(0.0, -G, 0.0));
        for (q1, q2, qd1, qd2, qdd1, qdd2) in [
            (0.3, -0.8, 1.2, -0.5, 2.0, -1.0),
            (-1.1, 2.2, -0.3, 1.7, 0.0, 0.5),
            (0.0, 0.0, 0.0, 0.0, 1.0, 1.0),
        ] {
            let q = Vector2::new(q1, q2);
            let qd = Vector2::new(qd1, qd2);
            let qdd = Vector2::new(qdd1, qdd2);
            let (c1, c2, s2, c12) = (f64::cos(q1), f64::cos(q2), f64::sin(q2), f64::cos(q1 + q2));
            let m11 = M1 * LC1 * LC1 + I1 + M2 * (L1 * L1 + LC2 * LC2 + 2.0 * L1 * LC2 * c2) + I2;
            let m12 = M2 * (LC2 * LC2 + L1 * LC2 * c2) + I2;
            let m22 = M2 * LC2 * LC2 + I2;
            let mm = nalgebra::Matrix2::new(m11, m12, m12, m22);
            assert_relative_eq!(model.mass_matrix(&q), mm, epsilon = 1e-12);
            let h = -M2 * L1 * LC2 * s2;
            let cq = Vector2::new(h * (2.0 * qd1 * qd2 + qd2 * qd2), -h * qd1 * qd1);
            assert_relative_eq!(model.coriolis(&q, &qd), cq, epsilon = 1e-12);
            let g = Vector2::new(
                (M1 * LC1 + M2 * L1) * G * c1 + M2 * LC2 * G * c12,
                M2 * LC2 * G * c12,
            );
            assert_relative_eq!(model.gravity(&q), g, epsilon = 1e-12);
            assert_relative_eq!(
                model.inverse_dynamics(&q, &qd, &qdd),
                mm * qdd + cq + g,
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn armature_friction_payload_and_scale() {
        let base = NominalModel::from_chain(&planar()).with_gravity(Vector3::new(0.0, -G, 0.0));
        let q = Vector2::new(0.4, 0.9);
        let qd = Vector2::new(0.5, -2.0);
        let m0 = base.mass_matrix(&q);
        let m = base
            .clone()
            .with_armature(Vector2::new(4.0, 1.0))
            .unwrap()
            .with_viscous_friction(Vector2::new(5.0, 3.0))
            .unwrap()
            .with_coulomb_friction(Vector2::new(2.0, 1.0), 1e-3)
            .unwrap();
        assert_relative_eq!(
            m.mass_matrix(&q),
            m0 + nalgebra::Matrix2::from_diagonal(&Vector2::new(4.0, 1.0)),
            epsilon = 1e-14
        );
        let fr = Vector2::new(5.0 * 0.5 + 2.0, -3.0 * 2.0 - 1.0);
        assert_relative_eq!(m.bias(&q, &qd), base.bias(&q, &qd) + fr, epsilon = 1e-9);
        // Mass scale 2 doubles M and g.
        let s = base.clone().with_mass_scale(2.0).unwrap();
        assert_relative_eq!(s.mass_matrix(&q), m0 * 2.0, epsilon = 1e-12);
        assert_relative_eq!(s.gravity(&q), base.gravity(&q) * 2.0, epsilon = 1e-12);
        // A point payload at the tool (0.5 m beyond joint 2) adds m_p g l to joint 2.
        let mp = 0.7;
        let pl = base
            .clone()
            .with_payload(Payload::point(mp, Vector3::zeros()))
            .unwrap();
        let c12 = (q[0] + q[1]).cos();
        let c1 = q[0].cos();
        let dg = Vector2::new(mp * G * (L1 * c1 + 0.5 * c12), mp * G * 0.5 * c12);
        assert_relative_eq!(pl.gravity(&q), base.gravity(&q) + dg, epsilon = 1e-12);
        assert_relative_eq!(pl.total_mass_kg(), M1 + M2 + mp, epsilon = 1e-14);
        assert!(base.clone().with_mass_scale(0.0).is_err());
        assert!(base.with_armature(Vector2::new(-1.0, 0.0)).is_err());
    }

    fn m1013() -> Chain<6> {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/doosan_m1013/m1013.urdf");
        Chain::from_urdf_file(&path, "base_link", "tcp").unwrap()
    }

    #[test]
    fn one_pass_kinematics_are_the_chains_and_gravity_the_rnea() {
        let chain = m1013();
        let model = NominalModel::from_chain(&chain)
            .with_payload(Payload::point(1.2, Vector3::new(0.0, 0.02, 0.05)))
            .unwrap()
            .with_viscous_friction(SVector::repeat(2.0))
            .unwrap();
        let mut seed = 3u64;
        let mut r = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        for _ in 0..20 {
            let q = SVector::<f64, 6>::from_fn(|_, _| 3.0 * r());
            let qd = SVector::<f64, 6>::from_fn(|_, _| 2.0 * r());
            let (g, x) = model.gravity_and_tip_pose(&q);
            assert_eq!(x, chain.fk(&q));
            let g_rnea = model.gravity(&q);
            assert_relative_eq!(g, g_rnea, epsilon = 1e-12 * g_rnea.amax());
            let d = model.dynamics_terms_with_kinematics(&q, &qd);
            assert_eq!((d.tip_pose, d.jacobian), chain.fk_jacobian(&q));
            assert_eq!((d.mass, d.bias, d.tip_bias), model.dynamics_terms(&q, &qd));
        }
        assert!(model.has_kinematics_of(&chain));
        let flange = Chain::<6>::from_urdf_file(
            &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../assets/doosan_m1013/m1013.urdf"),
            "base_link",
            "link_6",
        )
        .unwrap();
        assert!(!model.has_kinematics_of(&flange));
    }

    #[test]
    fn one_pass_terms_are_the_three_separate_ones() {
        let model = NominalModel::from_chain(&planar())
            .with_gravity(Vector3::new(0.0, -G, 0.0))
            .with_viscous_friction(Vector2::new(5.0, 3.0))
            .unwrap();
        let (q, qd) = (Vector2::new(0.4, -1.3), Vector2::new(0.7, -2.1));
        let (m, bias, tip) = model.dynamics_terms(&q, &qd);
        assert_relative_eq!(m, model.mass_matrix(&q), epsilon = 1e-12);
        assert_relative_eq!(bias, model.bias(&q, &qd), epsilon = 1e-12);
        assert_relative_eq!(tip, model.tip_bias_acceleration(&q, &qd), epsilon = 1e-12);
        assert!(tip.norm() > 0.1, "a moving arm has a bias acceleration");
    }
}
