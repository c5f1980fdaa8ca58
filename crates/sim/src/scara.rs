//! The planar SCARA of paper 001's simulation (`assets/scara/`): its scene, the
//! compliant ring its tool presses, and the plant stepped at the control period.
//!
//! # The surface
//! The paper has the end effector track a circle while a desired contact force
//! steps to 4 N. A 2-DOF planar arm can do both at once only against a surface
//! that follows the circle, so the surface is the inner wall of a ring (a
//! cylindrical bore with a vertical axis), [`RingSurface`]. Its force law is
//! implab's compliant surface, [`Surface::point_force`] (N/m, N·s/m, regularised
//! Coulomb friction), evaluated on the plane tangent to the wall at the tool's
//! angle: for a tool point `p` at radius `ρ` from the axis that plane gives the
//! exact penetration of the cylinder, `δ = ρ − R`. The force acts on the single
//! tool point (the tip, site `tcp`) and is applied to the quill body through
//! `xfrc_applied`, as [`crate::Plant`] does for the M1013's pad.
//!
//! # One control tick (the pattern of [`crate::plant`])
//! 1. [`ScaraPlant::observe`]: `mj_step1`, the ring force at the current state,
//!    and what the real robot offers: encoder positions and velocities and the
//!    wrist sensor's reading ([`Aft200`], sensor convention of [`crate::ft`]).
//! 2. The controller computes torques from that observation alone.
//! 3. [`ScaraPlant::actuate`]: torques clamped to the motor limits and held
//!    (zero-order hold) over the remaining physics steps of the period, the ring
//!    force re-evaluated before each.
//!
//! [`ScaraPlant::truth`] is the ground truth of the current tick, for metrics
//! and logs only. The sensor sees the contact force only (an ideal,
//! gravity-free tool: the tool's weight acts along z, out of the arm's plane).

use std::sync::Arc;

use implab_mujoco::{
    handlers, ActuatorId, BodyId, Data, JointId, KeyId, Model, SiteId, WarningCounts, WARNING_NAMES,
};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::ft::{Aft200, Aft200Config, FtReading, Wrench};
use crate::plant::substeps;
use crate::surface::{PointForce, Surface, SurfaceParams};
use crate::SimError;

/// Number of SCARA joints.
pub const SCARA_NJ: usize = 2;

/// Joint names of the SCARA, base to tip (actuators `act_1`, `act_2`).
pub const SCARA_JOINT_NAMES: [&str; SCARA_NJ] = ["joint_1", "joint_2"];

/// The compliant inner wall of a ring: a vertical cylinder of radius `radius_m`
/// around the axis through `centre_m`, pressed from inside (the tool pushes
/// radially outward), acting over `|z − centre_z| ≤ half_height_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingSurface {
    /// A point of the ring's vertical axis at the middle of the wall's active band, world frame, m.
    pub centre_m: Vector3<f64>,
    /// Radius of the undeformed wall, m (> 0).
    pub radius_m: f64,
    /// Half height of the band of the wall the law acts on, m (> 0).
    pub half_height_m: f64,
    /// Mechanics of the wall: stiffness N/m, damping N·s/m, friction, slip speed m/s.
    pub params: SurfaceParams,
}

impl RingSurface {
    /// Unit outward radial direction (world frame, z = 0) of the point `p` (m);
    /// `None` on the axis.
    #[must_use]
    pub fn radial(&self, p: &Vector3<f64>) -> Option<Vector3<f64>> {
        let d = Vector3::new(p.x - self.centre_m.x, p.y - self.centre_m.y, 0.0);
        let n = d.norm();
        (n > 1e-12).then(|| d / n)
    }

    /// The plane tangent to the wall at the angle of `p` (m), as an implab
    /// [`Surface`]: origin on the undeformed wall at the centre's height, `z`
    /// the surface's outward normal (towards the axis, into free space),
    /// `x` tangential, `y` = world −z. `None` on the axis.
    #[must_use]
    pub fn tangent_plane(&self, p: &Vector3<f64>) -> Option<Surface> {
        let u = self.radial(p)?;
        let z_f = -u;
        let x_f = Vector3::z().cross(&u);
        let y_f = z_f.cross(&x_f);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x_f, y_f, z_f]));
        let origin = self.centre_m + u * self.radius_m;
        Some(Surface {
            frame: Isometry3::from_parts(
                Translation3::from(origin),
                UnitQuaternion::from_rotation_matrix(&r),
            ),
            half_extent_m: [self.radius_m, self.half_height_m],
            params: self.params,
        })
    }

    /// The wall's force on a tool point at `p` (m) moving at `v` (m/s), world
    /// frame; `None` when it does not touch (inside the bore, outside the band,
    /// or on the axis). The normal force is `k_e·δ + b_e·δ̇ ≥ 0` with
    /// `δ = ρ − R`, pointing towards the axis; friction opposes the
    /// tangential (and vertical) sliding.
    #[must_use]
    pub fn point_force(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Option<PointForce> {
        self.tangent_plane(p)?.point_force(p, v, 1.0)
    }
}

/// Ids of the SCARA scene's named objects.
#[derive(Debug, Clone)]
pub struct ScaraScene {
    /// Robot joints, base to tip.
    pub joints: [JointId; SCARA_NJ],
    /// `qpos` addresses of the joints.
    pub qpos_adr: [usize; SCARA_NJ],
    /// `qvel` addresses of the joints.
    pub dof_adr: [usize; SCARA_NJ],
    /// Torque motors `act_1`, `act_2`.
    pub actuators: [ActuatorId; SCARA_NJ],
    /// The quill (tool) body, on which the ring force is applied.
    pub tool: BodyId,
    /// The tool point site (`tcp`).
    pub tcp: SiteId,
    /// The wrist sensor's sensing site (`ft_sensor`).
    pub ft_site: SiteId,
    /// The ring body (`ring`), if the scene has one (its frame only draws the ring).
    pub ring: Option<BodyId>,
    /// The `home` keyframe, if any.
    pub home: Option<KeyId>,
}

impl ScaraScene {
    /// Resolves the names of `scara.xml` (and the optional `ring` body and
    /// `home` keyframe of `scene_wall.xml`).
    ///
    /// # Errors
    /// [`SimError::Model`] naming a missing object.
    pub fn resolve(model: &Model) -> Result<Self, SimError> {
        let joints = [
            model.joint(SCARA_JOINT_NAMES[0])?,
            model.joint(SCARA_JOINT_NAMES[1])?,
        ];
        let actuators = [model.actuator("act_1")?, model.actuator("act_2")?];
        Ok(ScaraScene {
            qpos_adr: joints.map(|j| model.jnt_qposadr(j)),
            dof_adr: joints.map(|j| model.jnt_dofadr(j)),
            joints,
            actuators,
            tool: model.body("quill")?,
            tcp: model.site("tcp")?,
            ft_site: model.site("ft_sensor")?,
            ring: model.body("ring").ok(),
            home: model.key("home").ok(),
        })
    }
}

/// Moves the scene's `ring` body (drawing only) to the ring's centre; a scene
/// without a ring body is left as it is. The force law uses [`RingSurface`]
/// alone, so the drawn radius is that of the file (0.30 m in `scene_wall.xml`).
pub fn place_ring(model: &mut Model, ring: &RingSurface) {
    if let Ok(b) = model.body("ring") {
        model.set_body_pose(b, ring.centre_m.into(), [1.0, 0.0, 0.0, 0.0]);
    }
}

/// What the SCARA's controller may see at one tick.
#[derive(Debug, Clone, Copy)]
pub struct ScaraObservation {
    /// Time, s.
    pub t_s: f64,
    /// Encoder joint positions, rad.
    pub q_rad: [f64; SCARA_NJ],
    /// Joint velocities, rad/s.
    pub qd_rad_s: [f64; SCARA_NJ],
    /// The wrist sensor's reading (sensor frame, see [`crate::ft`]).
    pub ft: FtReading,
}

/// The ring's force on the tool at one physics state.
#[derive(Debug, Clone, Copy)]
pub struct RingContact {
    /// Force of the wall on the tool point, world frame, N (zero without contact).
    pub force_on_tool_n: Vector3<f64>,
    /// Normal component of that force, N (≥ 0).
    pub normal_n: f64,
    /// True wrench on the tool by the wall, about the sensing origin, sensor frame, N and N·m.
    pub wrench_sensor: Wrench,
    /// Sensor frame rotation in the world frame.
    pub r_sensor: Matrix3<f64>,
    /// Sensing origin, world frame, m.
    pub sensor_origin_m: Vector3<f64>,
}

impl Default for RingContact {
    fn default() -> Self {
        RingContact {
            force_on_tool_n: Vector3::zeros(),
            normal_n: 0.0,
            wrench_sensor: Wrench::zeros(),
            r_sensor: Matrix3::identity(),
            sensor_origin_m: Vector3::zeros(),
        }
    }
}

/// Ground truth at the current tick, for metrics and logs only.
#[derive(Debug, Clone, Copy)]
pub struct ScaraTruth {
    /// Tool point position, world frame, m.
    pub tcp_pos_m: Vector3<f64>,
    /// Tool point linear velocity, world frame, m/s.
    pub tcp_vel_m_s: Vector3<f64>,
    /// The ring's force on the tool at the current state.
    pub contact: RingContact,
}

/// The simulated SCARA, its ring and its wrist sensor for one run.
pub struct ScaraPlant {
    data: Data,
    scene: ScaraScene,
    ring: RingSurface,
    substeps: usize,
    sensor: Aft200,
    contact: RingContact,
    ctrl_range: [(f64, f64); SCARA_NJ],
    warnings: WarningCounts,
}

impl ScaraPlant {
    /// A plant on `model` (a SCARA scene, see `assets/scara/`) with the true
    /// ring `ring`, the control period `control_period_s` (s) and the sensor
    /// settings `sensor`; reset to the `home` keyframe (or the model's
    /// reference pose).
    ///
    /// # Errors
    /// [`SimError::Model`] for a missing name or a failed allocation;
    /// [`SimError::Timing`] unless the control period is a positive whole
    /// multiple of the physics timestep; [`SimError::Scene`] for an invalid
    /// ring or sensor setting.
    pub fn new(
        model: Arc<Model>,
        ring: RingSurface,
        control_period_s: f64,
        sensor: Aft200Config,
    ) -> Result<Self, SimError> {
        let scene = ScaraScene::resolve(&model)?;
        let substeps = substeps(control_period_s, model.timestep())?;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(ring.radius_m)
            || !positive(ring.half_height_m)
            || !ring.centre_m.iter().all(|v| v.is_finite())
        {
            return Err(SimError::Scene {
                message: format!(
                    "ring: radius {} m and half height {} m must be positive, centre finite",
                    ring.radius_m, ring.half_height_m
                ),
            });
        }
        let sensor = Aft200::try_new(sensor).map_err(|e| SimError::Scene {
            message: format!("sensor: {e}"),
        })?;
        let ctrl_range = scene.actuators.map(|a| model.actuator_ctrlrange(a));
        let data = Data::new(model)?;
        let mut plant = ScaraPlant {
            data,
            scene,
            ring,
            substeps,
            sensor,
            contact: RingContact::default(),
            ctrl_range,
            warnings: [0; WARNING_NAMES.len()],
        };
        plant.reset();
        Ok(plant)
    }

    /// The scene ids.
    #[must_use]
    pub fn scene(&self) -> &ScaraScene {
        &self.scene
    }

    /// The true ring.
    #[must_use]
    pub fn ring(&self) -> &RingSurface {
        &self.ring
    }

    /// Physics steps per control period.
    #[must_use]
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The MuJoCo state, read-only (tests and diagnostics).
    #[must_use]
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Back to the `home` keyframe (or the reference pose) at rest, sensor powered on anew.
    pub fn reset(&mut self) {
        match self.scene.home {
            Some(k) => self.data.reset_keyframe(k),
            None => self.data.reset(),
        }
        self.data.forward();
        self.sensor.reset();
        self.contact = self.apply_ring();
        self.warnings = self.data.warning_counts();
        handlers::take_warnings();
    }

    /// Sets the joints (rad) and joint velocities (rad/s) and recomputes the forward pass.
    pub fn set_robot_state(&mut self, q_rad: &[f64; SCARA_NJ], qd_rad_s: &[f64; SCARA_NJ]) {
        for i in 0..SCARA_NJ {
            self.data.qpos_mut()[self.scene.qpos_adr[i]] = q_rad[i];
            self.data.qvel_mut()[self.scene.dof_adr[i]] = qd_rad_s[i];
        }
        self.data.forward();
        self.contact = self.apply_ring();
    }

    /// Starts a control tick: the state at the current time and what the
    /// controller may use (encoders and the sensor reading).
    pub fn observe(&mut self) -> ScaraObservation {
        self.data.step1();
        self.contact = self.apply_ring();
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        let q_rad = self.scene.qpos_adr.map(|a| qpos[a]);
        let qd_rad_s = self.scene.dof_adr.map(|a| qvel[a]);
        let t_s = self.data.time();
        let ft = self.sensor.measure(t_s, &self.contact.wrench_sensor);
        ScaraObservation {
            t_s,
            q_rad,
            qd_rad_s,
            ft,
        }
    }

    /// Ground truth of the current tick (call after [`ScaraPlant::observe`]).
    #[must_use]
    pub fn truth(&self) -> ScaraTruth {
        let s = self.scene.tcp;
        let v = self.data.site_velocity(s);
        ScaraTruth {
            tcp_pos_m: Vector3::from(self.data.site_xpos(s)),
            tcp_vel_m_s: Vector3::new(v[3], v[4], v[5]),
            contact: self.contact,
        }
    }

    /// Applies joint torques (N·m, clamped to the motor limits) for one control
    /// period and returns the torques applied.
    ///
    /// # Errors
    /// [`SimError::Diverged`] for a non-finite command, a non-finite state or a MuJoCo warning.
    pub fn actuate(&mut self, tau_nm: &[f64; SCARA_NJ]) -> Result<[f64; SCARA_NJ], SimError> {
        let mut applied = [0.0; SCARA_NJ];
        for i in 0..SCARA_NJ {
            if !tau_nm[i].is_finite() {
                return Err(SimError::Diverged {
                    time_s: self.data.time(),
                    reason: format!(
                        "controller commanded a non-finite torque on joint {}",
                        i + 1
                    ),
                });
            }
            let (lo, hi) = self.ctrl_range[i];
            applied[i] = tau_nm[i].clamp(lo, hi);
        }
        let ctrl = self.data.ctrl_mut();
        for (i, a) in self.scene.actuators.iter().enumerate() {
            ctrl[a.index()] = applied[i];
        }
        self.data.step2();
        for _ in 1..self.substeps {
            self.data.step1();
            self.apply_ring();
            self.data.step2();
        }
        self.check()?;
        Ok(applied)
    }

    fn check(&mut self) -> Result<(), SimError> {
        crate::plant::finite(&self.data)?;
        crate::plant::new_warnings(&self.data, &mut self.warnings)
    }

    /// Evaluates the ring force on the tool point for the current state (after
    /// kinematics and velocities), writes it to the quill body's
    /// `xfrc_applied` (force, and its moment about the body's centre of mass)
    /// and returns it with the sensor-frame wrench.
    fn apply_ring(&mut self) -> RingContact {
        let d = &self.data;
        let s = self.scene.tcp;
        let p = Vector3::from(d.site_xpos(s));
        let v6 = d.site_velocity(s);
        let v = Vector3::new(v6[3], v6[4], v6[5]);
        let f = self.ring.point_force(&p, &v).unwrap_or(PointForce {
            force_n: Vector3::zeros(),
            normal_n: 0.0,
        });
        let r_sensor = Matrix3::from_row_slice(&d.site_xmat(self.scene.ft_site));
        let origin = Vector3::from(d.site_xpos(self.scene.ft_site));
        let m_origin = (p - origin).cross(&f.force_n);
        let rt = r_sensor.transpose();
        let mut wrench_sensor = Wrench::zeros();
        wrench_sensor
            .fixed_rows_mut::<3>(0)
            .copy_from(&(rt * f.force_n));
        wrench_sensor
            .fixed_rows_mut::<3>(3)
            .copy_from(&(rt * m_origin));
        let com = Vector3::from(d.xipos(self.scene.tool));
        let moment_about_com = (p - com).cross(&f.force_n);
        let b = self.scene.tool.index();
        let xfrc = &mut self.data.xfrc_applied_mut()[6 * b..6 * b + 6];
        xfrc[..3].copy_from_slice(f.force_n.as_slice());
        xfrc[3..].copy_from_slice(moment_about_com.as_slice());
        RingContact {
            force_on_tool_n: f.force_n,
            normal_n: f.normal_n,
            wrench_sensor,
            r_sensor,
            sensor_origin_m: origin,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn ring() -> RingSurface {
        RingSurface {
            centre_m: Vector3::new(0.8, 0.0, 0.09),
            radius_m: 0.3,
            half_height_m: 0.03,
            params: SurfaceParams {
                stiffness_n_m: 5e3,
                damping_n_s_m: 0.0,
                friction: 0.0,
                slip_speed_m_s: 1e-3,
            },
        }
    }

    #[test]
    fn ring_force_is_stiffness_times_radial_penetration_towards_the_axis() {
        let r = ring();
        for angle in [0.0f64, 0.7, 2.0, -2.9] {
            let u = Vector3::new(angle.cos(), angle.sin(), 0.0);
            let p = r.centre_m + u * (0.3 + 8e-4);
            let f = r.point_force(&p, &Vector3::zeros()).unwrap();
            assert_relative_eq!(f.normal_n, 4.0, epsilon = 1e-9);
            assert_relative_eq!(f.force_n, -u * 4.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn no_force_inside_the_bore_or_outside_the_band() {
        let r = ring();
        let inside = r.centre_m + Vector3::new(0.0, 0.299, 0.0);
        assert!(r.point_force(&inside, &Vector3::zeros()).is_none());
        let above = r.centre_m + Vector3::new(0.0, 0.301, 0.031);
        assert!(r.point_force(&above, &Vector3::zeros()).is_none());
        assert!(r.point_force(&r.centre_m, &Vector3::zeros()).is_none());
    }

    #[test]
    fn friction_opposes_tangential_sliding() {
        let mut r = ring();
        r.params.friction = 0.25;
        let p = r.centre_m + Vector3::new(0.301, 0.0, 0.0);
        let f = r.point_force(&p, &Vector3::new(0.0, 0.3, 0.0)).unwrap();
        assert_relative_eq!(f.normal_n, 5.0, epsilon = 1e-9);
        assert!(f.force_n.y < -0.25 * 5.0 * 0.99);
    }
}
