//! The scene of any arm in one of its environments: the robot's names
//! ([`RobotNames`]) resolved once into ids, and the environment's
//! ([`EnvScene`]): the table with its compliant top and dinnerware, the
//! compliant ring of paper 001's SCARA, or free space. [`Scene::apply`] writes
//! the true environment of a run ([`EnvSpec`]) into a model copy.
//!
//! # Table
//! The table body's frame is the table surface frame: origin at the centre of
//! the top face, z along the surface normal. The tool pad presses that face
//! through the compliant surface law of [`crate::surface`] (N/m, N·s/m); the
//! dinnerware rests on the rigid top through MuJoCo's own contacts.
//!
//! # Ring
//! The inner wall of a vertical cylinder ([`RingSurface`]) acts on the tool
//! point; the model's optional `ring` body only draws it.
//!
//! # Free space
//! No environment force: the arm meets only MuJoCo's own contacts (if the
//! model has any) and the virtual hand of [`crate::Plant::set_hand_force`].

use implab_mujoco::{ActuatorId, BodyId, Data, GeomId, JointId, KeyId, Model, SensorId, SiteId};
use nalgebra::{Isometry3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::ring::RingSurface;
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
    /// The tool's contact pad (a box geom) on which the table surface acts;
    /// required at a table, unused elsewhere (the ring acts on the tool point).
    pub tool_pad: Option<String>,
    /// The tool point site (and the URDF link of the tool point).
    pub tool_point: String,
    /// The keyframe the robot starts from (joint positions and, at a table,
    /// the dinnerware's poses).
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

/// The table as it is in one run: table pose and surface mechanics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableSpec {
    /// True pose of the table surface.
    pub table: TablePose,
    /// Mechanics of the surface the tool presses.
    pub surface: SurfaceParams,
}

impl TableSpec {
    /// The compliant surface of this table, of half extents `half_extent_m`
    /// (m, along the surface x and y axes).
    #[must_use]
    pub fn surface(&self, half_extent_m: [f64; 2]) -> Surface {
        Surface {
            frame: self.table.isometry(),
            half_extent_m,
            params: self.surface,
        }
    }
}

/// The true environment of one run, matching the scene's [`EnvKind`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnvSpec {
    /// The table's pose and its surface's mechanics.
    Table(TableSpec),
    /// The ring's wall: centre, radius, band and mechanics.
    Ring(RingSurface),
    /// Nothing to specify.
    FreeSpace,
}

impl EnvSpec {
    /// The kind of environment this spec describes.
    #[must_use]
    pub fn kind(&self) -> EnvKind {
        match self {
            EnvSpec::Table(_) => EnvKind::Table,
            EnvSpec::Ring(_) => EnvKind::Ring,
            EnvSpec::FreeSpace => EnvKind::FreeSpace,
        }
    }
}

/// Which environment a scene holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvKind {
    /// A table (body `table`, box geom `table_top`) with a compliant top the
    /// tool pad presses, and dinnerware bodies `dish_*`.
    Table,
    /// The compliant inner wall of a ring, acting on the tool point.
    Ring,
    /// No environment.
    FreeSpace,
}

impl std::fmt::Display for EnvKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            EnvKind::Table => "table",
            EnvKind::Ring => "ring",
            EnvKind::FreeSpace => "free space",
        })
    }
}

/// Ids of the table environment, and the dinnerware layout relative to the table.
#[derive(Debug, Clone)]
pub struct TableIds {
    /// The table body (its frame is the surface frame).
    pub body: BodyId,
    /// Half extents of the table top along the surface x and y axes, m.
    pub half_extent_m: [f64; 2],
    /// Dinnerware bodies (names starting with `dish_`).
    pub dishes: Vec<BodyId>,
    /// Free-joint `qpos` address of each dish.
    pub dish_qpos_adr: Vec<usize>,
    /// Pose of each dish in the table surface frame, from the start keyframe.
    pub dish_in_table: Vec<Isometry3<f64>>,
}

/// The environment part of a [`Scene`].
#[derive(Debug, Clone)]
pub enum EnvScene {
    /// A table with its compliant top and dinnerware.
    Table(TableIds),
    /// A compliant ring; `body` is the model's `ring` body, if any, which
    /// only draws the ring (the force law is [`RingSurface`]'s).
    Ring {
        /// The drawn ring body.
        body: Option<BodyId>,
    },
    /// No environment.
    FreeSpace,
}

impl EnvScene {
    /// The kind of this environment.
    #[must_use]
    pub fn kind(&self) -> EnvKind {
        match self {
            EnvScene::Table(_) => EnvKind::Table,
            EnvScene::Ring { .. } => EnvKind::Ring,
            EnvScene::FreeSpace => EnvKind::FreeSpace,
        }
    }
}

/// Ids of the scene's named objects: the robot's and the environment's.
#[derive(Debug, Clone)]
pub struct Scene {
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
    /// The tool's contact pad (a box), on which the table surface acts
    /// (always `Some` at a table).
    pub pad: Option<GeomId>,
    /// The start keyframe.
    pub home: KeyId,
    /// Per geom: what it is, for sorting contacts.
    pub geom_role: Vec<GeomRole>,
    /// The environment.
    pub env: EnvScene,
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

impl Scene {
    /// Resolves every name the simulation needs on a freshly loaded scene
    /// (before the environment is moved): the robot's from `names`, the
    /// environment's by its convention. A table needs a `table` body, a
    /// `table_top` box geom and the tool pad `names.tool_pad`, and takes every
    /// body named `dish_*` (each with a free joint) as dinnerware; a ring uses
    /// an optional `ring` body to draw it; free space needs nothing.
    ///
    /// # Errors
    /// [`SimError::Model`] naming a missing object, [`SimError::Scene`] for a
    /// joint count outside 2–7, a joint without its actuator or an actuator
    /// on another joint, or a table without a tool pad.
    pub fn resolve(model: &Model, names: &RobotNames, kind: EnvKind) -> Result<Self, SimError> {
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
        let pad = match (&names.tool_pad, kind) {
            (Some(p), _) => Some(model.geom(p)?),
            (None, EnvKind::Table) => {
                return Err(SimError::Scene {
                    message: "a table scene needs the tool's contact pad (`tool_pad`)".into(),
                })
            }
            (None, _) => None,
        };
        let tcp = model.site(&names.tool_point)?;
        let home = model.key(&names.keyframe)?;
        let env = match kind {
            EnvKind::Table => EnvScene::Table(resolve_table(model, home)?),
            EnvKind::Ring => EnvScene::Ring {
                body: model.body("ring").ok(),
            },
            EnvKind::FreeSpace => EnvScene::FreeSpace,
        };
        let no_dishes: &[BodyId] = &[];
        let dishes = match &env {
            EnvScene::Table(t) => t.dishes.as_slice(),
            _ => no_dishes,
        };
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
        Ok(Scene {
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
            pad,
            home,
            geom_role,
            env,
        })
    }

    /// The kind of the scene's environment.
    #[must_use]
    pub fn kind(&self) -> EnvKind {
        self.env.kind()
    }

    /// The table's ids, if the scene is at a table.
    #[must_use]
    pub fn table(&self) -> Option<&TableIds> {
        match &self.env {
            EnvScene::Table(t) => Some(t),
            _ => None,
        }
    }

    /// The dinnerware bodies (empty without a table).
    #[must_use]
    pub fn dishes(&self) -> &[BodyId] {
        self.table().map_or(&[], |t| t.dishes.as_slice())
    }

    /// Checks that `spec` is of the scene's kind and its mechanics are
    /// valid, then writes the environment's pose into a model copy: the table
    /// body to the table pose, the drawn `ring` body (if any) to the ring's
    /// centre (the force law uses [`RingSurface`] alone, so the drawn radius
    /// is the file's); free space changes nothing.
    ///
    /// # Errors
    /// [`SimError::Scene`] for a spec of another kind than the scene (naming
    /// both), a non-positive stiffness, a negative damping or friction, a
    /// non-positive slip speed, or a ring of non-positive radius or height.
    pub fn apply(&self, model: &mut Model, spec: &EnvSpec) -> Result<(), SimError> {
        self.check_spec(spec)?;
        match (&self.env, spec) {
            (EnvScene::Table(t), EnvSpec::Table(spec)) => {
                let q = spec.table.isometry().rotation;
                model.set_body_pose(t.body, spec.table.position_m.into(), [q.w, q.i, q.j, q.k]);
            }
            (EnvScene::Ring { body: Some(b) }, EnvSpec::Ring(ring)) => {
                model.set_body_pose(*b, ring.centre_m.into(), [1.0, 0.0, 0.0, 0.0]);
            }
            _ => {}
        }
        Ok(())
    }

    /// Checks that `spec` is of the scene's kind and its mechanics are valid.
    ///
    /// # Errors
    /// As [`Scene::apply`].
    pub fn check_spec(&self, spec: &EnvSpec) -> Result<(), SimError> {
        if spec.kind() != self.kind() {
            return Err(SimError::Scene {
                message: format!(
                    "the scene was resolved for the {} environment, the spec describes the {}",
                    self.kind(),
                    spec.kind()
                ),
            });
        }
        match spec {
            EnvSpec::Table(t) => t.surface.validate("table surface"),
            EnvSpec::Ring(r) => r.validate(),
            EnvSpec::FreeSpace => Ok(()),
        }
    }

    /// Moves a dinnerware body to table-frame (x, y), m, keeping its height
    /// and orientation on the table.
    ///
    /// # Errors
    /// [`SimError::Scene`] if the scene has no dinnerware body of that name.
    pub fn set_dish_xy(&mut self, model: &Model, name: &str, xy: [f64; 2]) -> Result<(), SimError> {
        let missing = || SimError::Scene {
            message: format!("no dinnerware body named `{name}`"),
        };
        let EnvScene::Table(t) = &mut self.env else {
            return Err(missing());
        };
        let k = t
            .dishes
            .iter()
            .position(|&b| model.body_name(b).as_deref() == Some(name))
            .ok_or_else(missing)?;
        let tr = &mut t.dish_in_table[k].translation;
        tr.x = xy[0];
        tr.y = xy[1];
        Ok(())
    }

    /// Resets a state to the start keyframe, with the dinnerware (at a table)
    /// placed on the table at its pose in `spec`, and runs the forward pass.
    pub fn reset(&self, data: &mut Data, spec: &EnvSpec) {
        data.reset_keyframe(self.home);
        if let (EnvScene::Table(t), EnvSpec::Table(spec)) = (&self.env, spec) {
            let table = spec.table.isometry();
            for (&a, local) in t.dish_qpos_adr.iter().zip(&t.dish_in_table) {
                let world = table * local;
                let q = world.rotation;
                let qpos = data.qpos_mut();
                qpos[a..a + 3].copy_from_slice(world.translation.vector.as_slice());
                qpos[a + 3..a + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
            }
        }
        data.forward();
    }
}

/// The table's ids and the dinnerware's poses on it, from the start keyframe
/// `home` of a freshly loaded model.
fn resolve_table(model: &Model, home: KeyId) -> Result<TableIds, SimError> {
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
    Ok(TableIds {
        body: table,
        half_extent_m: [top_size[0], top_size[1]],
        dishes,
        dish_qpos_adr,
        dish_in_table,
    })
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}
