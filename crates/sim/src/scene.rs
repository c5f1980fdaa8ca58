//! The M1013 table scene: names resolved once, the table pose and surface
//! stiffness applied to a model copy, the dinnerware placed on the table.
//!
//! The table body's frame is the table surface frame: origin at the centre of
//! the top face, z along the surface normal. The tool pad presses that face
//! through the compliant surface law of [`crate::surface`] (N/m, N·s/m); the
//! dinnerware rests on the rigid top through MuJoCo's own contacts.

use implab_mujoco::{ActuatorId, BodyId, Data, GeomId, JointId, KeyId, Model, SensorId, SiteId};
use nalgebra::{Isometry3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::surface::{Surface, SurfaceParams};
use crate::SimError;

/// Number of robot joints.
pub const NJ: usize = 6;

/// Joint names of the M1013, base to flange.
pub const JOINT_NAMES: [&str; NJ] = [
    "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6",
];

/// Pose of the table surface frame in the world (= robot base) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TablePose {
    /// Centre of the top surface, m.
    pub position_m: Vector3<f64>,
    /// Roll, pitch, yaw about fixed x, y, z (R = Rz·Ry·Rx), rad.
    pub rpy_rad: Vector3<f64>,
}

impl TablePose {
    /// The rotation of the surface frame.
    #[must_use]
    pub fn rotation(&self) -> Rotation3<f64> {
        Rotation3::from_euler_angles(self.rpy_rad.x, self.rpy_rad.y, self.rpy_rad.z)
    }

    /// The surface frame as an isometry.
    #[must_use]
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.position_m),
            UnitQuaternion::from_rotation_matrix(&self.rotation()),
        )
    }
}

/// The world as it is in one run: table pose and surface mechanics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneSpec {
    /// True pose of the table surface.
    pub table: TablePose,
    /// Mechanics of the surface the tool presses.
    pub surface: SurfaceParams,
}

/// Ids of the scene's named objects, and the dinnerware layout relative to the table.
#[derive(Debug, Clone)]
pub struct TableScene {
    /// Robot joints, base to flange.
    pub joints: [JointId; NJ],
    /// `qpos` addresses of the robot joints.
    pub qpos_adr: [usize; NJ],
    /// `qvel` addresses of the robot joints.
    pub dof_adr: [usize; NJ],
    /// Torque actuators, one per joint.
    pub actuators: [ActuatorId; NJ],
    /// The robot's root body.
    pub base: BodyId,
    /// First body beyond the sensor (the tool side, `wiper`).
    pub tool: BodyId,
    /// The tool point site (`tcp`).
    pub tcp: SiteId,
    /// The sensing site (`ft_sensor`).
    pub ft_site: SiteId,
    /// MuJoCo's force sensor at the sensing site (`ft_force`): the force the
    /// robot side exerts on the tool side, site frame.
    pub ft_force: SensorId,
    /// MuJoCo's torque sensor at the sensing site (`ft_torque`), about the site.
    pub ft_torque: SensorId,
    /// The table body (its frame is the surface frame).
    pub table: BodyId,
    /// Half extents of the table top along the surface x and y axes, m.
    pub table_half_extent_m: [f64; 2],
    /// The tool's contact pad (a box), on which the surface acts.
    pub pad: GeomId,
    /// Dinnerware bodies (names starting with `dish_`).
    pub dishes: Vec<BodyId>,
    /// Free-joint `qpos` address of each dish.
    pub dish_qpos_adr: Vec<usize>,
    /// Pose of each dish in the table surface frame, from the home keyframe.
    pub dish_in_table: Vec<Isometry3<f64>>,
    /// The `home` keyframe.
    pub home: KeyId,
    /// Per geom: 0 other, 1 robot or tool, 2 tool beyond the sensor, 3 dinnerware.
    pub geom_role: Vec<GeomRole>,
}

/// What a geom is, for sorting contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomRole {
    /// The world, the table and everything else.
    Other,
    /// A robot link or the sensor's robot side.
    Robot,
    /// The tool beyond the sensor (what the sensor weighs).
    Tool,
    /// A dinnerware geom.
    Dish,
    /// The compliant table surface.
    Surface,
}

impl TableScene {
    /// Resolves every name the simulation needs on a freshly loaded scene
    /// (before the table is moved).
    ///
    /// # Errors
    /// [`SimError::Model`] naming a missing object.
    pub fn resolve(model: &Model) -> Result<Self, SimError> {
        let mut joints = Vec::with_capacity(NJ);
        let mut actuators = Vec::with_capacity(NJ);
        for (i, name) in JOINT_NAMES.iter().enumerate() {
            joints.push(model.joint(name)?);
            actuators.push(model.actuator(&format!("act_{}", i + 1))?);
        }
        let joints: [JointId; NJ] = joints.try_into().expect("six joints");
        let actuators: [ActuatorId; NJ] = actuators.try_into().expect("six actuators");
        let base = model.body("base_link")?;
        let tool = model.body("wiper")?;
        let table = model.body("table")?;
        let pad = model.geom("tool_pad")?;
        let top = model.geom("table_top")?;
        let top_size = model.geom_size(top);
        let home = model.key("home")?;

        let table0 = Isometry3::from_parts(
            Translation3::from(Vector3::from(model.body_pos(table))),
            quat(model.body_quat(table)),
        );
        let key = model.key_qpos(home).to_vec();
        let mut dishes = Vec::new();
        let mut dish_qpos_adr = Vec::new();
        let mut dish_in_table = Vec::new();
        for b in model.bodies() {
            let Some(name) = model.body_name(b) else {
                continue;
            };
            if !name.starts_with("dish_") {
                continue;
            }
            let j = model.body_joint(b).ok_or_else(|| SimError::Scene {
                message: format!("dinnerware body `{name}` needs a free joint"),
            })?;
            let a = model.jnt_qposadr(j);
            let world = Isometry3::from_parts(
                Translation3::new(key[a], key[a + 1], key[a + 2]),
                quat([key[a + 3], key[a + 4], key[a + 5], key[a + 6]]),
            );
            dishes.push(b);
            dish_qpos_adr.push(a);
            dish_in_table.push(table0.inverse() * world);
        }
        let geom_role = model
            .geoms()
            .map(|g| {
                let b = model.geom_body(g);
                if model.body_in_subtree(b, tool) {
                    GeomRole::Tool
                } else if model.body_in_subtree(b, base) {
                    GeomRole::Robot
                } else if dishes.iter().any(|&d| model.body_in_subtree(b, d)) {
                    GeomRole::Dish
                } else {
                    GeomRole::Other
                }
            })
            .collect();
        Ok(TableScene {
            qpos_adr: joints.map(|j| model.jnt_qposadr(j)),
            dof_adr: joints.map(|j| model.jnt_dofadr(j)),
            joints,
            actuators,
            base,
            tool,
            tcp: model.site("tcp")?,
            ft_site: model.site("ft_sensor")?,
            ft_force: model.sensor("ft_force")?,
            ft_torque: model.sensor("ft_torque")?,
            table,
            table_half_extent_m: [top_size[0], top_size[1]],
            pad,
            dishes,
            dish_qpos_adr,
            dish_in_table,
            home,
            geom_role,
        })
    }

    /// Writes the table pose into a model copy and checks the surface mechanics.
    ///
    /// # Errors
    /// [`SimError::Scene`] for a non-positive stiffness, a negative damping or
    /// friction, or a non-positive slip speed.
    pub fn apply(&self, model: &mut Model, spec: &SceneSpec) -> Result<(), SimError> {
        let p = &spec.surface;
        for (ok, what, v) in [
            (
                p.stiffness_n_m > 0.0,
                "stiffness (N/m) must be positive",
                p.stiffness_n_m,
            ),
            (
                p.damping_n_s_m >= 0.0,
                "damping (N·s/m) must be ≥ 0",
                p.damping_n_s_m,
            ),
            (
                p.friction >= 0.0,
                "friction coefficient must be ≥ 0",
                p.friction,
            ),
            (
                p.slip_speed_m_s > 0.0,
                "slip speed (m/s) must be positive",
                p.slip_speed_m_s,
            ),
        ] {
            if !(ok && v.is_finite()) {
                return Err(SimError::Scene {
                    message: format!("table surface {what}, got {v}"),
                });
            }
        }
        let q = spec.table.isometry().rotation;
        model.set_body_pose(
            self.table,
            spec.table.position_m.into(),
            [q.w, q.i, q.j, q.k],
        );
        Ok(())
    }

    /// Moves a dinnerware body to table-frame (x, y), m, keeping its height
    /// and orientation on the table.
    ///
    /// # Errors
    /// [`SimError::Scene`] if the scene has no dinnerware body of that name.
    pub fn set_dish_xy(&mut self, model: &Model, name: &str, xy: [f64; 2]) -> Result<(), SimError> {
        let k = self
            .dishes
            .iter()
            .position(|&b| model.body_name(b).as_deref() == Some(name))
            .ok_or_else(|| SimError::Scene {
                message: format!("no dinnerware body named `{name}`"),
            })?;
        let t = &mut self.dish_in_table[k].translation;
        t.x = xy[0];
        t.y = xy[1];
        Ok(())
    }

    /// The compliant surface of a scene spec.
    #[must_use]
    pub fn surface(&self, spec: &SceneSpec) -> Surface {
        Surface {
            frame: spec.table.isometry(),
            half_extent_m: self.table_half_extent_m,
            params: spec.surface,
        }
    }

    /// Resets a state to the home keyframe with the dinnerware placed on the
    /// table at its pose in `spec`, and runs the forward pass.
    pub fn reset(&self, data: &mut Data, spec: &SceneSpec) {
        data.reset_keyframe(self.home);
        let table = spec.table.isometry();
        for (&a, local) in self.dish_qpos_adr.iter().zip(&self.dish_in_table) {
            let world = table * local;
            let q = world.rotation;
            let qpos = data.qpos_mut();
            qpos[a..a + 3].copy_from_slice(world.translation.vector.as_slice());
            qpos[a + 3..a + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        }
        data.forward();
    }
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}
