//! The world of a scenario: its scene model with the true environment and
//! robot truth applied.

use std::sync::Arc;

use implab_mujoco::Model;
use implab_sim::{
    EnvSpec, JointElasticity, RingSurface, RobotTruth, Scene, SurfaceParams, TablePose, TableSpec,
};
use nalgebra::Vector3;

use super::error::{invalid, invalid_key, RunError};
use implab_scenario::{EnvironmentSpec, Scenario};

/// The world of a scenario: the scene model edited with the true table.
pub struct World {
    /// The scene model with the scenario's table pose, stiffness and timestep.
    pub model: Arc<Model>,
    /// Resolved scene ids.
    pub scene: Scene,
    /// The true environment (the table).
    pub spec: EnvSpec,
    /// The scene without its dinnerware and with the same edits, stepped while
    /// every dish sleeps (None: `[sim] sleep = false`).
    pub robot_only: Option<Model>,
    /// Elastic joints (`[world] joint_elastic`), `None` for rigid joints.
    pub elastic: Option<JointElasticity>,
}

impl World {
    /// Loads the scene of a scenario and applies its table and robot truth.
    ///
    /// # Errors
    /// MuJoCo load errors (naming the file) and scene errors.
    pub fn load(sc: &Scenario) -> Result<Self, RunError> {
        Self::build(sc, &Model::from_xml(&sc.scene_path)?)
    }

    /// Applies a scenario's table and robot truth to a copy of an already
    /// loaded scene model (sweeps load each scene once).
    ///
    /// # Errors
    /// A robot whose MJCF and URDF do not describe one arm, or whose names
    /// are not what they claim to be ([`crate::robot::ensure_fit`]); scene
    /// errors.
    pub fn build(sc: &Scenario, base: &Model) -> Result<Self, RunError> {
        // the two models of the robot must describe one arm (checked once per
        // distinct files and names in a process)
        crate::robot::ensure_fit(sc, base)?;
        let env = sc.raw.environment_spec().map_err(invalid_key(sc))?;
        let spec = match env {
            EnvironmentSpec::Table(t) => EnvSpec::Table(TableSpec {
                table: TablePose {
                    position_m: Vector3::from(t.position_m),
                    rpy_rad: Vector3::from(t.rpy_rad),
                },
                surface: SurfaceParams {
                    stiffness_n_m: t.stiffness_n_m,
                    damping_n_s_m: t.damping_n_s_m,
                    friction: t.friction,
                    slip_speed_m_s: t.slip_speed_m_s,
                },
            }),
            EnvironmentSpec::Ring(g) => EnvSpec::Ring(RingSurface {
                centre_m: Vector3::from(g.centre_m),
                radius_m: g.radius_m,
                half_height_m: g.half_height_m,
                params: SurfaceParams {
                    stiffness_n_m: g.stiffness_n_m,
                    damping_n_s_m: g.damping_n_s_m,
                    friction: g.friction,
                    slip_speed_m_s: g.slip_speed_m_s,
                },
            }),
            EnvironmentSpec::FreeSpace => EnvSpec::FreeSpace,
        };
        let mut scene = Scene::resolve(base, &sc.raw.robot.names(), spec.kind())
            .map_err(|e| invalid(sc, format!("`robot.mjcf` {}: {e}", sc.scene_path.display())))?;
        let w = &sc.raw.world;
        for (name, xy) in &w.dish_xy_m {
            let half = scene.table().map_or([0.0; 2], |t| t.half_extent_m);
            if xy[0].abs() > half[0] || xy[1].abs() > half[1] {
                return Err(invalid(
                    sc,
                    format!(
                        "`world.dish_xy_m.{name}`: ({}, {}) m is off the table \
                         (its top spans ±{} m × ±{} m)",
                        implab_scenario::num(xy[0]),
                        implab_scenario::num(xy[1]),
                        implab_scenario::num(half[0]),
                        implab_scenario::num(half[1])
                    ),
                )
                .into());
            }
            scene
                .set_dish_xy(base, name, *xy)
                .map_err(|e| invalid(sc, format!("`world.dish_xy_m`: {e}")))?;
        }
        let mut model = base.clone();
        model.set_timestep(sc.raw.sim.timestep_s);
        scene.apply(&mut model, &spec)?;
        let truth = RobotTruth {
            payload_kg: w.payload_kg,
            link_mass_scale: w.link_mass_scale.unwrap_or(1.0),
            armature_scale: w.armature_scale.unwrap_or(1.0),
            frictionloss_nm: w.joint_frictionloss_nm.clone(),
            damping_nm_s_rad: w.joint_damping_nm_s_rad.clone(),
        };
        scene.apply_robot_truth(&mut model, &truth)?;
        // validation requires the stiffness of elastic joints
        let stiffness = w.joint_stiffness_nm_rad.clone().unwrap_or_default();
        let elastic_damping = w
            .joint_elastic_damping_nm_s_rad
            .clone()
            .unwrap_or_else(|| vec![0.0; scene.joints.len()]);
        let elastic = if w.joint_elastic {
            Some(scene.make_joints_elastic(&mut model, &stiffness, &elastic_damping)?)
        } else {
            None
        };
        let robot_only = if sc.raw.sim.sleep && !scene.dishes().is_empty() {
            // the same edits as the full model (the plant checks they match)
            let mut lite = implab_sim::robot_only_model(&sc.scene_path)?;
            lite.set_timestep(sc.raw.sim.timestep_s);
            scene.apply(&mut lite, &spec)?;
            scene.apply_robot_truth(&mut lite, &truth)?;
            if w.joint_elastic {
                scene.make_joints_elastic(&mut lite, &stiffness, &elastic_damping)?;
            }
            Some(lite)
        } else {
            None
        };
        Ok(World {
            model: Arc::new(model),
            scene,
            spec,
            robot_only,
            elastic,
        })
    }
}
