//! Serial-chain kinematics read from a URDF.
//!
//! A [`Chain<N>`] is the path of joints from a base link down to a tip link of a
//! URDF tree, with exactly `N` movable (revolute, continuous or prismatic) joints.
//! Fixed joints on the path are folded into the origin of the next movable joint;
//! fixed joints after the last movable joint become the constant tip offset.
//!
//! # Frames
//! - *base frame*: the frame of the base link;
//! - *body `i` frame*: the frame of the child link of movable joint `i`
//!   (= the joint frame after the joint motion);
//! - *tip frame*: the frame of the tip link; the "tool point" is its origin.
//!
//! URDF semantics: a joint origin `xyz rpy` is the pose of the joint frame in
//! the parent link frame with `R = Rz(yaw)·Ry(pitch)·Rx(roll)`; the joint axis is
//! expressed in the joint frame; a revolute joint rotates by `q` (rad) about the
//! axis, a prismatic joint translates by `q` (m) along it.
//!
//! Per-tick methods ([`Chain::fk`], [`Chain::jacobian`], [`Chain::fk_jacobian`])
//! work on fixed-size arrays and do not allocate.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::ControlError;

/// The motion type of a movable joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation by `q` (rad) about the axis (URDF `revolute` or `continuous`).
    Revolute,
    /// Translation by `q` (m) along the axis (URDF `prismatic`).
    Prismatic,
}

/// Limits of a movable joint, as written in the URDF `<limit>` element.
///
/// Units are those of the joint coordinate: rad, N·m, rad/s for revolute
/// joints; m, N, m/s for prismatic joints. A `continuous` joint has
/// `lower = −∞`, `upper = +∞`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Effort limit (N·m or N).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
}

/// One movable joint of a [`Chain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainJoint {
    /// Motion type.
    pub kind: JointKind,
    /// Pose of the joint frame (at `q = 0`) in the frame of the previous body
    /// (body `i − 1`, or the base frame for `i = 0`), with all fixed joints in
    /// between folded in. Translation in m.
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint frame (dimensionless).
    pub axis: Unit<Vector3<f64>>,
    /// Limits from the URDF.
    pub limits: JointLimits,
}

impl ChainJoint {
    /// Pose of the body frame in the joint frame for joint position `q` (rad or m).
    #[must_use]
    #[inline]
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }

    /// `t · motion(q)`: for a revolute joint only the rotations are
    /// multiplied (the product would add `t`'s rotation of a zero
    /// translation, an exact zero), so the figure is the product's.
    #[must_use]
    #[inline]
    pub fn apply_motion(&self, t: &Isometry3<f64>, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                t.translation,
                t.rotation * UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => t * self.motion(q),
        }
    }
}

/// Mass properties of one moving body, in the body frame.
///
/// The body is the child link of a movable joint plus every link rigidly
/// attached to it through fixed joints (their inertials are merged with the
/// parallel-axis theorem). Links behind a movable joint that is not on the
/// chain's path are not included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertial {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the body frame (m).
    pub com_m: Vector3<f64>,
    /// Inertia tensor about the centre of mass, axes of the body frame (kg·m²).
    pub inertia_kg_m2: Matrix3<f64>,
}

impl LinkInertial {
    /// A massless body.
    #[must_use]
    pub fn zero() -> Self {
        Self {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
            inertia_kg_m2: Matrix3::zeros(),
        }
    }

    /// Combine rigidly attached bodies, all expressed in one common frame.
    ///
    /// Total mass, mass-weighted centre of mass, and the inertia about the new
    /// centre of mass by the parallel-axis theorem. Massless parts only add their
    /// (rotational) inertia; if the total mass is 0 the centre of mass is 0.
    #[must_use]
    pub fn merge(parts: &[LinkInertial]) -> Self {
        let mass: f64 = parts.iter().map(|p| p.mass_kg).sum();
        let com = if mass > 0.0 {
            parts
                .iter()
                .fold(Vector3::zeros(), |acc, p| acc + p.com_m * p.mass_kg)
                / mass
        } else {
            Vector3::zeros()
        };
        let inertia = parts.iter().fold(Matrix3::zeros(), |acc, p| {
            let d = p.com_m - com;
            acc + p.inertia_kg_m2
                + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass_kg
        });
        Self {
            mass_kg: mass,
            com_m: com,
            inertia_kg_m2: inertia,
        }
    }

    /// Express these mass properties in another frame: `t` is the pose of this
    /// body's current frame in the new frame.
    #[must_use]
    pub fn transformed(&self, t: &Isometry3<f64>) -> Self {
        let r = t.rotation.to_rotation_matrix();
        Self {
            mass_kg: self.mass_kg,
            com_m: t.transform_point(&self.com_m.into()).coords,
            inertia_kg_m2: r.matrix() * self.inertia_kg_m2 * r.matrix().transpose(),
        }
    }
}

/// A serial kinematic chain with `N` movable joints, read from a URDF.
///
/// See the [module docs](self) for frames and URDF semantics.
#[derive(Debug, Clone)]
pub struct Chain<const N: usize> {
    base_link: String,
    tip_link: String,
    joint_names: [String; N],
    body_links: [String; N],
    joints: [ChainJoint; N],
    tip_offset: Isometry3<f64>,
    inertials: [LinkInertial; N],
}

/// Pose from a URDF `<origin>`: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
fn urdf_pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [roll, pitch, yaw] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

/// Convert a vector whose length is `N` by construction into an array.
fn into_array<T, const N: usize>(v: Vec<T>) -> [T; N] {
    match v.try_into() {
        Ok(a) => a,
        Err(v) => unreachable!("length {} != {N}", v.len()),
    }
}

fn urdf_inertial(i: &urdf_rs::Inertial) -> LinkInertial {
    let t = &i.inertia;
    let local = LinkInertial {
        mass_kg: i.mass.value,
        com_m: Vector3::zeros(),
        inertia_kg_m2: Matrix3::new(
            t.ixx, t.ixy, t.ixz, //
            t.ixy, t.iyy, t.iyz, //
            t.ixz, t.iyz, t.izz,
        ),
    };
    local.transformed(&urdf_pose(&i.origin))
}

/// A URDF file, parsed.
///
/// # Errors
/// [`ControlError::Urdf`] naming the file if it cannot be read or parsed.
pub fn read_urdf(path: &Path) -> Result<urdf_rs::Robot, ControlError> {
    urdf_rs::read_file(path).map_err(|e| ControlError::Urdf {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The mass properties a URDF gives a rigid tool: the links from `tool_link`
/// on (every link attached below it through fixed joints), expressed in the
/// frame of `frame_link` (e.g. the force/torque sensor's), which must be
/// joined to `tool_link` by fixed joints only.
///
/// # Errors
/// [`ControlError::Urdf`] if the file cannot be read; [`ControlError::UnknownLink`]
/// for a missing link; [`ControlError::NoPath`] if `tool_link` is not rigidly
/// below `frame_link`.
pub fn urdf_tool_inertial(
    path: &Path,
    frame_link: &str,
    tool_link: &str,
) -> Result<LinkInertial, ControlError> {
    let robot = read_urdf(path)?;
    for name in [frame_link, tool_link] {
        if !robot.links.iter().any(|l| l.name == name) {
            return Err(ControlError::UnknownLink { name: name.into() });
        }
    }
    let fixed = |j: &&urdf_rs::Joint| matches!(j.joint_type, urdf_rs::JointType::Fixed);
    // the tool frame in the sensor frame: fixed joints up from the tool
    let mut t = Isometry3::identity();
    let mut link = tool_link.to_string();
    while link != frame_link {
        let j = robot
            .joints
            .iter()
            .filter(fixed)
            .find(|j| j.child.link == link)
            .ok_or_else(|| ControlError::NoPath {
                base: frame_link.into(),
                tip: tool_link.into(),
            })?;
        t = urdf_pose(&j.origin) * t;
        link.clone_from(&j.parent.link);
    }
    // every link rigidly below the tool, in the tool frame
    let mut parts = Vec::new();
    let mut stack = vec![(tool_link.to_string(), Isometry3::identity())];
    while let Some((name, pose)) = stack.pop() {
        if let Some(l) = robot.links.iter().find(|l| l.name == name) {
            parts.push(urdf_inertial(&l.inertial).transformed(&pose));
        }
        for j in robot
            .joints
            .iter()
            .filter(fixed)
            .filter(|j| j.parent.link == name)
        {
            stack.push((j.child.link.clone(), pose * urdf_pose(&j.origin)));
        }
    }
    Ok(LinkInertial::merge(&parts).transformed(&t))
}

/// The tool point's pose and geometric Jacobian at one joint position,
/// from one pass of the chain ([`Chain::tip_kinematics_and_frame`]): what a
/// run loop computes once per tick and hands to its inner loop
/// ([`crate::InnerLoop::update_with_tip`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipKinematics<const N: usize> {
    /// Tool point pose in the base frame ([`Chain::fk`]); translation in m.
    pub pose: Isometry3<f64>,
    /// Geometric Jacobian of the tool point, base frame ([`Chain::jacobian`]):
    /// rows 0–2 linear velocity (m/s), rows 3–5 angular velocity (rad/s),
    /// per unit joint velocity (rad/s; m/s).
    pub jacobian: SMatrix<f64, 6, N>,
}

impl<const N: usize> Chain<N> {
    /// Read the chain from `base_link` to `tip_link` of the URDF file at `path`.
    ///
    /// # Errors
    /// [`ControlError::Urdf`] if the file cannot be read or parsed, otherwise as
    /// [`Chain::from_urdf_str`].
    pub fn from_urdf_file(
        path: &Path,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Self, ControlError> {
        Self::from_robot(&read_urdf(path)?, base_link, tip_link)
    }

    /// Read the chain from `base_link` to `tip_link` of a URDF document.
    ///
    /// # Errors
    /// - [`ControlError::Urdf`] (with path `<string>`) if the XML does not parse;
    /// - [`ControlError::UnknownLink`] if a link name is not in the URDF;
    /// - [`ControlError::NoPath`] if `tip_link` is not below `base_link`;
    /// - [`ControlError::UnsupportedJoint`] for floating/planar/spherical joints on the path;
    /// - [`ControlError::JointCount`] if the path has not exactly `N` movable joints;
    /// - [`ControlError::InvalidParam`] for a zero joint axis.
    pub fn from_urdf_str(xml: &str, base_link: &str, tip_link: &str) -> Result<Self, ControlError> {
        let robot = urdf_rs::read_from_string(xml).map_err(|e| ControlError::Urdf {
            path: "<string>".to_owned(),
            message: e.to_string(),
        })?;
        Self::from_robot(&robot, base_link, tip_link)
    }

    /// Build the chain from an already parsed URDF.
    ///
    /// # Errors
    /// As [`Chain::from_urdf_str`], except [`ControlError::Urdf`].
    pub fn from_robot(
        robot: &urdf_rs::Robot,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Self, ControlError> {
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        for name in [base_link, tip_link] {
            if !links.contains_key(name) {
                return Err(ControlError::UnknownLink {
                    name: name.to_owned(),
                });
            }
        }
        let parent_joint: HashMap<&str, &urdf_rs::Joint> = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();

        // Walk up from the tip to the base.
        let mut path = Vec::new();
        let mut cur = tip_link;
        while cur != base_link {
            let no_path = || ControlError::NoPath {
                base: base_link.to_owned(),
                tip: tip_link.to_owned(),
            };
            let j = parent_joint.get(cur).ok_or_else(no_path)?;
            if path.len() > robot.joints.len() {
                return Err(no_path()); // cycle
            }
            path.push(*j);
            cur = j.parent.link.as_str();
        }
        path.reverse();

        let movable = |j: &urdf_rs::Joint| -> Result<Option<JointKind>, ControlError> {
            use urdf_rs::JointType as T;
            match j.joint_type {
                T::Fixed => Ok(None),
                T::Revolute | T::Continuous => Ok(Some(JointKind::Revolute)),
                T::Prismatic => Ok(Some(JointKind::Prismatic)),
                T::Floating | T::Planar | T::Spherical => Err(ControlError::UnsupportedJoint {
                    name: j.name.clone(),
                    kind: format!("{:?}", j.joint_type).to_lowercase(),
                }),
            }
        };
        let mut found = 0;
        for j in &path {
            if movable(j)?.is_some() {
                found += 1;
            }
        }
        if found != N {
            return Err(ControlError::JointCount { expected: N, found });
        }

        // Fold fixed joints.
        let mut joints = Vec::with_capacity(N);
        let mut names = Vec::with_capacity(N);
        let mut bodies = Vec::with_capacity(N);
        let mut acc = Isometry3::identity();
        for j in &path {
            let origin = acc * urdf_pose(&j.origin);
            match movable(j)? {
                None => acc = origin,
                Some(kind) => {
                    let axis_v = Vector3::from(j.axis.xyz.0);
                    let axis = Unit::try_new(axis_v, 1e-12).ok_or_else(|| {
                        ControlError::invalid(
                            format!("joint `{}` axis norm", j.name),
                            axis_v.norm(),
                            "joint axis must be non-zero",
                        )
                    })?;
                    let limits = if j.joint_type == urdf_rs::JointType::Continuous {
                        JointLimits {
                            lower: f64::NEG_INFINITY,
                            upper: f64::INFINITY,
                            effort: j.limit.effort,
                            velocity: j.limit.velocity,
                        }
                    } else {
                        JointLimits {
                            lower: j.limit.lower,
                            upper: j.limit.upper,
                            effort: j.limit.effort,
                            velocity: j.limit.velocity,
                        }
                    };
                    joints.push(ChainJoint {
                        kind,
                        origin,
                        axis,
                        limits,
                    });
                    names.push(j.name.clone());
                    bodies.push(j.child.link.clone());
                    acc = Isometry3::identity();
                }
            }
        }
        let tip_offset = acc;

        // Mass properties: each body's link plus its fixed-joint subtree.
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for j in &robot.joints {
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let inertials: Vec<LinkInertial> = bodies
            .iter()
            .map(|body| {
                let mut parts = Vec::new();
                let mut stack = vec![(body.as_str(), Isometry3::identity())];
                while let Some((name, t)) = stack.pop() {
                    if let Some(l) = links.get(name) {
                        parts.push(urdf_inertial(&l.inertial).transformed(&t));
                    }
                    for c in children.get(name).into_iter().flatten() {
                        if c.joint_type == urdf_rs::JointType::Fixed {
                            stack.push((c.child.link.as_str(), t * urdf_pose(&c.origin)));
                        }
                    }
                }
                LinkInertial::merge(&parts)
            })
            .collect();

        Ok(Self {
            base_link: base_link.to_owned(),
            tip_link: tip_link.to_owned(),
            joint_names: into_array(names),
            body_links: into_array(bodies),
            joints: into_array(joints),
            tip_offset,
            inertials: into_array(inertials),
        })
    }

    /// Tip pose in the base frame for joint positions `q` (rad or m); translation in m.
    #[must_use]
    pub fn fk(&self, q: &SVector<f64, N>) -> Isometry3<f64> {
        self.last_body(q) * self.tip_offset
    }

    /// [`Chain::fk`] and the pose of a second frame fixed to the last body,
    /// `other_tip` in that body's frame (e.g. the [`tip_offset`](Self::tip_offset)
    /// of another chain with the same joints), from one pass: the same
    /// figures as two calls of `fk`.
    #[must_use]
    pub fn fk_and_frame(
        &self,
        q: &SVector<f64, N>,
        other_tip: &Isometry3<f64>,
    ) -> (Isometry3<f64>, Isometry3<f64>) {
        let t = self.last_body(q);
        (t * self.tip_offset, t * other_tip)
    }

    /// Pose of the last body (the base frame if `N = 0`) at `q`.
    fn last_body(&self, q: &SVector<f64, N>) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (j, &qi) in self.joints.iter().zip(q.iter()) {
            t = j.apply_motion(&(t * j.origin), qi);
        }
        t
    }

    /// Geometric Jacobian of the tool point (tip-link origin), base frame.
    ///
    /// Rows 0–2 map `q̇` to the linear velocity of the tool point (m/s), rows 3–5
    /// to the angular velocity of the tip frame (rad/s). A revolute column is
    /// `[z × (p_tip − p_joint) (m/rad); z (1)]`, a prismatic column `[z (1); 0]`,
    /// with `z` the joint axis in the base frame.
    #[must_use]
    pub fn jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        self.fk_jacobian(q).1
    }

    /// [`Chain::fk`] and [`Chain::jacobian`] in one pass.
    #[must_use]
    pub fn fk_jacobian(&self, q: &SVector<f64, N>) -> (Isometry3<f64>, SMatrix<f64, 6, N>) {
        let (tip, jac, _) = self.fk_jacobian_and_frame(q, None);
        (tip, jac)
    }

    /// The tool point's [`TipKinematics`] at `q` ([`Chain::fk_jacobian`]).
    #[must_use]
    pub fn tip_kinematics(&self, q: &SVector<f64, N>) -> TipKinematics<N> {
        let (pose, jacobian) = self.fk_jacobian(q);
        TipKinematics { pose, jacobian }
    }

    /// The tool point's [`TipKinematics`] at `q` and the pose of a second
    /// frame fixed to the last body (as [`Chain::fk_and_frame`]), from one
    /// pass: the same figures bit for bit as [`Chain::fk_jacobian`] and
    /// [`Chain::fk_and_frame`].
    #[must_use]
    pub fn tip_kinematics_and_frame(
        &self,
        q: &SVector<f64, N>,
        other_tip: &Isometry3<f64>,
    ) -> (TipKinematics<N>, Isometry3<f64>) {
        let (pose, jacobian, other) = self.fk_jacobian_and_frame(q, Some(other_tip));
        (TipKinematics { pose, jacobian }, other.unwrap_or(pose))
    }

    /// The tool point's pose and Jacobian, and the pose of `other_tip` on
    /// the last body, from one pass (the products in [`Chain::fk`]'s order).
    fn fk_jacobian_and_frame(
        &self,
        q: &SVector<f64, N>,
        other_tip: Option<&Isometry3<f64>>,
    ) -> (Isometry3<f64>, SMatrix<f64, 6, N>, Option<Isometry3<f64>>) {
        let mut axes = [Vector3::zeros(); N];
        let mut points = [Vector3::zeros(); N];
        let mut t = Isometry3::identity();
        for (i, (j, &qi)) in self.joints.iter().zip(q.iter()).enumerate() {
            let at_joint = t * j.origin;
            axes[i] = at_joint.rotation * j.axis.into_inner();
            points[i] = at_joint.translation.vector;
            t = j.apply_motion(&at_joint, qi);
        }
        let other = other_tip.map(|o| t * o);
        let tip = t * self.tip_offset;
        let p_tip = tip.translation.vector;
        let mut jac = SMatrix::<f64, 6, N>::zeros();
        for (i, j) in self.joints.iter().enumerate() {
            let z = axes[i];
            let (lin, ang) = match j.kind {
                JointKind::Revolute => (z.cross(&(p_tip - points[i])), z),
                JointKind::Prismatic => (z, Vector3::zeros()),
            };
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
        (tip, jac, other)
    }

    /// Names of the movable joints, base to tip.
    #[must_use]
    pub fn joint_names(&self) -> &[String; N] {
        &self.joint_names
    }

    /// Joint limits from the URDF, base to tip.
    #[must_use]
    pub fn joint_limits(&self) -> [JointLimits; N] {
        core::array::from_fn(|i| self.joints[i].limits)
    }

    /// The movable joints with their folded origins and axes, base to tip.
    #[must_use]
    pub fn joints(&self) -> &[ChainJoint; N] {
        &self.joints
    }

    /// Constant pose of the tip frame in the frame of the last body (the base
    /// frame if `N = 0`), translation in m: the fixed joints after the last
    /// movable joint, folded.
    #[must_use]
    pub fn tip_offset(&self) -> &Isometry3<f64> {
        &self.tip_offset
    }

    /// Mass properties of each moving body in its body frame, base to tip
    /// (fixed-joint children merged in). For a later nominal-dynamics model.
    #[must_use]
    pub fn inertials(&self) -> &[LinkInertial; N] {
        &self.inertials
    }

    /// URDF names of the moving bodies (the child link of each movable joint).
    #[must_use]
    pub fn body_links(&self) -> &[String; N] {
        &self.body_links
    }

    /// Name of the base link.
    #[must_use]
    pub fn base_link(&self) -> &str {
        &self.base_link
    }

    /// Name of the tip link.
    #[must_use]
    pub fn tip_link(&self) -> &str {
        &self.tip_link
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::rot_err;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix2x6, Rotation3, SMatrix, Vector2, Vector6};

    const L1: f64 = 0.7;
    const L2: f64 = 0.4;

    /// Planar 2R arm in the xy plane of `base`, mounted 0.1 m up through a fixed
    /// joint, with the tool 0.4 m beyond joint 2 through two fixed joints.
    fn planar_urdf() -> String {
        format!(
            r#"<robot name="planar">
  <link name="world"/>
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.35 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="flange">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="tool"/>
  <link name="side_sensor">
    <inertial><origin xyz="0 0 0"/><mass value="0.25"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 0.1"/></joint>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/>
    <limit effort="50" velocity="3"/></joint>
  <joint name="to_flange" type="fixed"><parent link="l2"/><child link="flange"/><origin xyz="{half} 0 0"/></joint>
  <joint name="to_tool" type="fixed"><parent link="flange"/><child link="tool"/><origin xyz="{half} 0 0"/></joint>
  <joint name="to_side" type="fixed"><parent link="l2"/><child link="side_sensor"/><origin xyz="0 0.1 0" rpy="0 0 1.0"/></joint>
</robot>"#,
            half = L2 / 2.0
        )
    }

    #[test]
    fn planar_fk_and_jacobian_are_analytic() {
        let chain = Chain::<2>::from_urdf_str(&planar_urdf(), "world", "tool").unwrap();
        assert_eq!(chain.joint_names(), &["j1".to_owned(), "j2".to_owned()]);
        assert_eq!(chain.body_links(), &["l1".to_owned(), "l2".to_owned()]);
        for (q1, q2) in [(0.0f64, 0.0f64), (0.3, -1.2), (2.5, 0.7), (-1.0, 3.0)] {
            let q = Vector2::new(q1, q2);
            let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
            let (x, jac) = chain.fk_jacobian(&q);
            assert_relative_eq!(chain.fk(&q), x, epsilon = 1e-14);
            assert_relative_eq!(chain.jacobian(&q), jac, epsilon = 1e-14);
            let p = Vector3::new(L1 * c1 + L2 * c12, L1 * s1 + L2 * s12, 0.1);
            assert_relative_eq!(x.translation.vector, p, epsilon = 1e-14);
            let r = Rotation3::from_axis_angle(&Vector3::z_axis(), q1 + q2);
            assert_relative_eq!(x.rotation.to_rotation_matrix(), r, epsilon = 1e-14);
            #[rustfmt::skip]
            let expected = Matrix2x6::new(
                -L1 * s1 - L2 * s12, L1 * c1 + L2 * c12, 0.0, 0.0, 0.0, 1.0,
                -L2 * s12,           L2 * c12,           0.0, 0.0, 0.0, 1.0,
            )
            .transpose();
            assert_relative_eq!(jac, expected, epsilon = 1e-14);
        }
    }

    #[test]
    fn fixed_joints_are_folded() {
        let chain = Chain::<2>::from_urdf_str(&planar_urdf(), "world", "tool").unwrap();
        let j = chain.joints();
        assert_relative_eq!(j[0].origin.translation.vector, Vector3::new(0.0, 0.0, 0.1));
        assert_relative_eq!(j[1].origin.translation.vector, Vector3::new(L1, 0.0, 0.0));
        assert_relative_eq!(
            chain.tip_offset().translation.vector,
            Vector3::new(L2, 0.0, 0.0),
            epsilon = 1e-15
        );
        // Limits; continuous joints are unbounded.
        let lim = chain.joint_limits();
        assert_eq!(
            (lim[0].lower, lim[0].upper, lim[0].effort, lim[0].velocity),
            (-3.0, 3.0, 100.0, 2.0)
        );
        assert_eq!(
            (lim[1].lower, lim[1].upper),
            (f64::NEG_INFINITY, f64::INFINITY)
        );
        assert_eq!(j[1].kind, JointKind::Revolute);
        // A tip in the middle of the fixed subtree: same bodies, different offset.
        let mid = Chain::<2>::from_urdf_str(&planar_urdf(), "base", "flange").unwrap();
        assert_relative_eq!(mid.joints()[0].origin, Isometry3::identity());
        assert_relative_eq!(mid.tip_offset().translation.x, L2 / 2.0);
    }

    #[test]
    fn inertials_merge_fixed_children() {
        let chain = Chain::<2>::from_urdf_str(&planar_urdf(), "world", "tool").unwrap();
        let [b1, b2] = chain.inertials();
        assert_relative_eq!(b1.mass_kg, 2.0);
        assert_relative_eq!(b1.com_m, Vector3::new(0.35, 0.0, 0.0));
        assert_relative_eq!(
            b1.inertia_kg_m2,
            Matrix3::from_diagonal(&Vector3::new(0.01, 0.1, 0.1))
        );
        // l2 (1 kg at x=0.2) + flange (0.5 kg at x=0.2) + side sensor (0.25 kg at y=0.1).
        let m = 1.75;
        let com = Vector3::new((0.2 + 0.5 * 0.2) / m, 0.25 * 0.1 / m, 0.0);
        assert_relative_eq!(b2.mass_kg, m);
        assert_relative_eq!(b2.com_m, com, epsilon = 1e-15);
        let pa = |mass: f64, c: Vector3<f64>| {
            let d = c - com;
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
        };
        let expected = Matrix3::from_diagonal(&Vector3::new(0.011, 0.021, 0.021))
            + pa(1.0, Vector3::new(0.2, 0.0, 0.0))
            + pa(0.5, Vector3::new(0.2, 0.0, 0.0))
            + pa(0.25, Vector3::new(0.0, 0.1, 0.0));
        assert_relative_eq!(b2.inertia_kg_m2, expected, epsilon = 1e-15);
    }

    #[test]
    fn rpy_is_rz_ry_rx() {
        let (r, p, y) = (0.3, -0.8, 1.9);
        let xml = format!(
            r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="f" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1 2 3" rpy="{r} {p} {y}"/></joint>
  <joint name="j" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 0 2"/><limit lower="0" upper="1" effort="10" velocity="1"/></joint>
</robot>"#
        );
        let chain = Chain::<1>::from_urdf_str(&xml, "a", "c").unwrap();
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), y)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), p)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), r);
        let q = SVector::<f64, 1>::new(0.25);
        let x = chain.fk(&q);
        assert_relative_eq!(x.rotation.to_rotation_matrix(), rot, epsilon = 1e-14);
        // Axis normalised, expressed in the joint frame.
        let expected = Vector3::new(1.0, 2.0, 3.0) + rot * Vector3::new(0.0, 0.0, 0.25);
        assert_relative_eq!(x.translation.vector, expected, epsilon = 1e-14);
        let jac = chain.jacobian(&q);
        assert_relative_eq!(
            jac.fixed_view::<3, 1>(0, 0).into_owned(),
            rot * Vector3::z(),
            epsilon = 1e-14
        );
        assert_relative_eq!(jac.fixed_view::<3, 1>(3, 0).into_owned(), Vector3::zeros());
    }

    /// A 6-DOF chain with arbitrary origins, axes, a prismatic joint and fixed joints in between.
    fn odd_urdf() -> String {
        let joints = [
            ("revolute", "0 0 0.15", "0 0 0.2", "0 0 1"),
            ("revolute", "0.05 0.03 0", "0 -1.571 -1.571", "0 0.6 0.8"),
            ("prismatic", "0.4 0 0", "0.3 0 0.1", "1 0 0"),
            ("revolute", "0 -0.3 0.02", "1.571 0 0", "0 0 1"),
            ("revolute", "0 0 0", "-1.2 0.4 0", "1 1 0"),
            ("continuous", "0 -0.12 0", "1.571 0 0.3", "0 0 -1"),
        ];
        let mut s = String::from(r#"<robot name="odd"><link name="base"/>"#);
        let mut parent = "base".to_owned();
        for (i, (kind, xyz, rpy, axis)) in joints.iter().enumerate() {
            // A fixed joint before every second movable joint.
            if i % 2 == 1 {
                let mid = format!("mid{i}");
                s += &format!(
                    r#"<link name="{mid}"/><joint name="fix{i}" type="fixed"><parent link="{parent}"/><child link="{mid}"/><origin xyz="0.01 0.02 -0.03" rpy="0.1 0.2 0.3"/></joint>"#
                );
                parent = mid;
            }
            let child = format!("link{i}");
            s += &format!(
                r#"<link name="{child}"/><joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>"#
            );
            parent = child;
        }
        s += &format!(
            r#"<link name="tcp"/><joint name="tcp_fix" type="fixed"><parent link="{parent}"/><child link="tcp"/><origin xyz="0.02 -0.01 0.2" rpy="0.5 -0.2 0.1"/></joint></robot>"#
        );
        s
    }

    /// Columns of the Jacobian by central differences of `fk`: linear part from
    /// the position, angular part from the rotation log.
    fn fd_jacobian<const N: usize>(chain: &Chain<N>, q: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        let h = 1e-6;
        let mut jac = SMatrix::<f64, 6, N>::zeros();
        for i in 0..N {
            let mut dq = SVector::<f64, N>::zeros();
            dq[i] = h;
            let xp = chain.fk(&(q + dq));
            let xm = chain.fk(&(q - dq));
            let v = (xp.translation.vector - xm.translation.vector) / (2.0 * h);
            let w = rot_err(
                &xp.rotation.to_rotation_matrix(),
                &xm.rotation.to_rotation_matrix(),
            ) / (2.0 * h);
            jac.set_column(i, &Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z));
        }
        jac
    }

    /// Deterministic pseudo-random numbers in [-1, 1) (no extra dependency).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let chain = Chain::<6>::from_urdf_str(&odd_urdf(), "base", "tcp").unwrap();
        assert_eq!(chain.joints()[2].kind, JointKind::Prismatic);
        let mut seed = 42;
        for _ in 0..50 {
            let q = SVector::<f64, 6>::from_fn(|_, _| 3.0 * lcg(&mut seed));
            let (x, jac) = chain.fk_jacobian(&q);
            assert_relative_eq!(chain.fk(&q), x, epsilon = 1e-12);
            let fd = fd_jacobian(&chain, &q);
            assert!((jac - fd).abs().max() < 1e-6, "q = {q}: {jac} vs {fd}");
        }
        let planar = Chain::<2>::from_urdf_str(&planar_urdf(), "world", "tool").unwrap();
        for _ in 0..20 {
            let q = Vector2::new(3.0 * lcg(&mut seed), 3.0 * lcg(&mut seed));
            assert!((planar.jacobian(&q) - fd_jacobian(&planar, &q)).abs().max() < 1e-6);
        }
    }

    #[test]
    fn one_pass_frames_are_the_products_figure_for_figure() {
        let chain = Chain::<6>::from_urdf_str(&odd_urdf(), "base", "tcp").unwrap();
        let other = Isometry3::from_parts(
            Translation3::new(0.03, -0.02, 0.05),
            UnitQuaternion::from_euler_angles(0.2, -0.4, 0.7),
        );
        let mut seed = 5;
        for _ in 0..50 {
            let q = SVector::<f64, 6>::from_fn(|_, _| 3.0 * lcg(&mut seed));
            let mut t = Isometry3::identity();
            for (j, &qi) in chain.joints().iter().zip(q.iter()) {
                assert_eq!(j.apply_motion(&t, qi), t * j.motion(qi));
                t = t * j.origin * j.motion(qi);
            }
            assert_eq!(chain.fk(&q), t * chain.tip_offset());
            assert_eq!(
                chain.fk_and_frame(&q, &other),
                (t * chain.tip_offset(), t * other)
            );
            // the run loop's one pass: the pose and frame of fk_and_frame
            // and the Jacobian of fk_jacobian, bit for bit
            let (tip, frame) = chain.tip_kinematics_and_frame(&q, &other);
            assert_eq!((tip.pose, frame), chain.fk_and_frame(&q, &other));
            assert_eq!((tip.pose, tip.jacobian), chain.fk_jacobian(&q));
        }
    }

    #[test]
    fn errors_carry_context() {
        let xml = planar_urdf();
        assert_eq!(
            Chain::<3>::from_urdf_str(&xml, "world", "tool").unwrap_err(),
            ControlError::JointCount {
                expected: 3,
                found: 2
            }
        );
        assert_eq!(
            Chain::<2>::from_urdf_str(&xml, "world", "nope").unwrap_err(),
            ControlError::UnknownLink {
                name: "nope".into()
            }
        );
        assert!(matches!(
            Chain::<2>::from_urdf_str(&xml, "tool", "world").unwrap_err(),
            ControlError::NoPath { .. }
        ));
        assert!(matches!(
            Chain::<2>::from_urdf_str("<robot", "a", "b").unwrap_err(),
            ControlError::Urdf { ref path, .. } if path == "<string>"
        ));
        let missing = Path::new("/nonexistent/robot.urdf");
        assert!(matches!(
            Chain::<2>::from_urdf_file(missing, "a", "b").unwrap_err(),
            ControlError::Urdf { ref path, .. } if path == "/nonexistent/robot.urdf"
        ));
        let floating = r#"<robot name="r"><link name="a"/><link name="b"/>
  <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#;
        assert!(matches!(
            Chain::<1>::from_urdf_str(floating, "a", "b").unwrap_err(),
            ControlError::UnsupportedJoint { ref name, .. } if name == "free"
        ));
        let zero_axis = r#"<robot name="r"><link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit effort="1" velocity="1"/></joint></robot>"#;
        assert!(matches!(
            Chain::<1>::from_urdf_str(zero_axis, "a", "b").unwrap_err(),
            ControlError::InvalidParam { .. }
        ));
    }

    #[test]
    fn reads_from_file() {
        let path =
            std::env::temp_dir().join(format!("implab_control_planar_{}.urdf", std::process::id()));
        std::fs::write(&path, planar_urdf()).unwrap();
        let chain = Chain::<2>::from_urdf_file(&path, "world", "tool");
        std::fs::remove_file(&path).unwrap();
        let chain = chain.unwrap();
        assert_eq!(chain.base_link(), "world");
        assert_eq!(chain.tip_link(), "tool");
    }

    #[test]
    fn the_tool_inertial_is_the_urdf_links_below_the_tool_in_the_sensor_frame() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/m1013.urdf");
        // the wiper link (0.435 kg, centre 15.9 mm along the sensor's z) and the
        // massless tool point below it
        let t = urdf_tool_inertial(&path, "ft_sensor", "wiper").unwrap();
        assert_eq!(t.mass_kg, 0.435_362_805_928_927_95);
        assert!((t.com_m - Vector3::new(0.0, 0.0, 0.015_894_228_961_093_642)).norm() < 1e-15);
        // seen from the flange, the sensor's 21.5 mm offset adds to the centre
        let f = urdf_tool_inertial(&path, "link_6", "wiper").unwrap();
        assert!((f.com_m.z - (0.0215 + 0.015_894_228_961_093_642)).abs() < 1e-12);
        assert!(matches!(
            urdf_tool_inertial(&path, "wiper", "link_6"),
            Err(ControlError::NoPath { .. })
        ));
    }
}
