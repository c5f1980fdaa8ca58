//! The table scene of any arm: the robot's names ([`RobotNames`]) and the
//! table's resolved once, the table pose and surface stiffness applied to a
//! model copy, the dinnerware placed on the table.
//!
//! The table body's frame is the table surface frame: origin at the centre of
//! the top face, z along the surface normal. The tool pad presses that face
//! through the compliant surface law of [`crate::surface`] (N/m, N·s/m); the
//! dinnerware rests on the rigid top through MuJoCo's own contacts.

use implab_mujoco::{ActuatorId, BodyId, Data, GeomId, JointId, KeyId, Model, SensorId, SiteId};
use nalgebra::{Isometry3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::surface::{Surface, SurfaceParams};
use crate::SimError;

/// Fewest robot joints a scene may have.
pub const MIN_JOINTS: usize = 2;
/// Most robot joints a scene may have.
pub const MAX_JOINTS: usize = 7;

/// The names under which a robot's MJCF (and, for the controller, its URDF)
/// holds what the simulation needs. They come from the scenario's `[robot]`
/// section; nothing in the code names a robot's parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RobotNames {
    /// Joints the controller drives, base to flange (hinge or slide joints).
    pub joints: Vec<String>,
    /// Torque actuators (`<motor>`), one per joint, in the same order.
    pub actuators: Vec<String>,
    /// The robot's root body (and the URDF's root link).
    pub base: String,
    /// The last arm body, on which the force/torque sensor is mounted.
    pub flange: String,
    /// The sensing site of the force/torque sensor (and the URDF link of the
    /// sensing frame).
    pub sensor_site: String,
    /// MuJoCo's `<force>` sensor at the sensing site.
    pub force_sensor: String,
    /// MuJoCo's `<torque>` sensor at the sensing site.
    pub torque_sensor: String,
    /// The first body beyond the sensor: the tool the sensor weighs.
    pub tool_body: String,
    /// The tool's contact pad (a box geom) on which the table surface acts.
    pub tool_pad: String,
    /// The tool point site (and the URDF link of the tool point).
    pub tool_point: String,
    /// The keyframe the robot starts from (joint positions and the
    /// dinnerware's poses).
    pub keyframe: String,
}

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
    pub joints: Vec<JointId>,
    /// `qpos` addresses of the robot joints.
    pub qpos_adr: Vec<usize>,
    /// `qvel` addresses of the robot joints.
    pub dof_adr: Vec<usize>,
    /// Torque actuators, one per joint.
    pub actuators: Vec<ActuatorId>,
    /// The robot's root body.
    pub base: BodyId,
    /// First body beyond the sensor (the tool side).
    pub tool: BodyId,
    /// The tool point site.
    pub tcp: SiteId,
    /// The sensing site.
    pub ft_site: SiteId,
    /// MuJoCo's force sensor at the sensing site: the force the robot side
    /// exerts on the tool side, site frame.
    pub ft_force: SensorId,
    /// MuJoCo's torque sensor at the sensing site, about the site.
    pub ft_torque: SensorId,
    /// An upper bound of the tool point's distance from the base body's
    /// origin, m: the sum of the body offsets along the chain from the base to
    /// the tool point (the run counts as diverged well beyond it).
    pub reach_m: f64,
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
    /// The start keyframe.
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
    /// (before the table is moved): the robot's from `names`, the table's
    /// (`table` body, `table_top` box geom, dinnerware bodies named `dish_*`
    /// with free joints) by the table environment's convention.
    ///
    /// # Errors
    /// [`SimError::Model`] naming a missing object, [`SimError::Scene`] for a
    /// joint count outside 2–7, a joint without its actuator or an actuator
    /// on another joint.
    pub fn resolve(model: &Model, names: &RobotNames) -> Result<Self, SimError> {
        let n = names.joints.len();
        if !(MIN_JOINTS..=MAX_JOINTS).contains(&n) {
            return Err(SimError::Scene {
                message: format!(
                    "the robot has {n} joints; implab drives {MIN_JOINTS} to {MAX_JOINTS}"
                ),
            });
        }
        if names.actuators.len() != n {
            return Err(SimError::Scene {
                message: format!(
                    "{n} joints but {} actuators: one torque actuator per joint",
                    names.actuators.len()
                ),
            });
        }
        let mut joints = Vec::with_capacity(n);
        let mut actuators = Vec::with_capacity(n);
        for (j, a) in names.joints.iter().zip(&names.actuators) {
            let jid = model.joint(j)?;
            let aid = model.actuator(a)?;
            if model.actuator_joint(aid) != Some(jid) {
                return Err(SimError::Scene {
                    message: format!("actuator `{a}` does not act on joint `{j}`"),
                });
            }
            joints.push(jid);
            actuators.push(aid);
        }
        let base = model.body(&names.base)?;
        let tool = model.body(&names.tool_body)?;
        let flange = model.body(&names.flange)?;
        if !model.body_in_subtree(flange, base) || !model.body_in_subtree(tool, flange) {
            return Err(SimError::Scene {
                message: format!(
                    "the tool body `{}` must hang below the flange `{}`, and the flange below \
                     the base `{}`",
                    names.tool_body, names.flange, names.base
                ),
            });
        }
        let pad = model.geom(&names.tool_pad)?;
        let tcp = model.site(&names.tool_point)?;
        let home = model.key(&names.keyframe)?;
        let table = model.body("table")?;
        let top = model.geom("table_top")?;
        let top_size = model.geom_size(top);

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
        // the chain's offsets from the tool point up to the base bound its reach
        let mut reach_m = Vector3::from(model.site_pos(tcp)).norm();
        let mut b = model.site_body(tcp);
        while b != base {
            if b.index() == 0 {
                return Err(SimError::Scene {
                    message: format!(
                        "the tool point `{}` is not on the robot below `{}`",
                        names.tool_point, names.base
                    ),
                });
            }
            reach_m += Vector3::from(model.body_pos(b)).norm();
            b = model.body_parent(b);
        }
        Ok(TableScene {
            qpos_adr: joints.iter().map(|&j| model.jnt_qposadr(j)).collect(),
            dof_adr: joints.iter().map(|&j| model.jnt_dofadr(j)).collect(),
            joints,
            actuators,
            base,
            tool,
            tcp,
            ft_site: model.site(&names.sensor_site)?,
            ft_force: model.sensor(&names.force_sensor)?,
            ft_torque: model.sensor(&names.torque_sensor)?,
            reach_m,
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
