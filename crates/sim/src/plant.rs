//! [`Plant`]: the simulated arm of `N` joints in its environment ([`EnvSpec`]: a
//! table, a ring, free space), stepped at the control period with a zero-order
//! hold on the joint torques.
//!
//! # The environment's force
//! Before every physics step the environment's compliant surface acts on the
//! tool through `xfrc_applied` (where MuJoCo's own force/torque sensors see it):
//! - table: the surface pressure over the pad's contact face
//!   ([`crate::surface::Surface::patch_force`]), on the pad's body;
//! - ring: the wall's force on the tool point ([`RingSurface::point_force`]),
//!   on the tool point's body, with its moment about that body's centre of mass;
//! - free space: none.
//!
//! MuJoCo's own contacts (the tool against dinnerware, or anything else the
//! model lets collide) and the virtual hand ([`Plant::set_hand_force`]) act in
//! every environment.
//!
//! # One control tick
//! 1. [`Plant::observe`] runs `mj_step1` (state at time t: kinematics,
//!    collision), evaluates the environment's force on the tool and returns
//!    what the real robot offers: joint positions and velocities (the
//!    encoders, [`crate::encoder`]; ideal unless [`Plant::set_encoders`]) and
//!    the AFT200 reading. The reading holds the environment's force at
//!    time t and the MuJoCo contact forces of the last physics step.
//! 2. The controller computes torques from that observation alone.
//! 3. [`Plant::actuate`] writes the torques (clamped to the actuator limits),
//!    finishes the step with `mj_step2`, and runs the remaining physics steps
//!    of the period with the same torques (the environment's force is
//!    re-evaluated before every physics step).
//!
//! [`Plant::truth`] gives the ground truth of the current tick (tool pose and
//! velocity, true wrench, contact and dinnerware figures) for metrics and
//! logs only.

use std::sync::Arc;

use std::time::Instant;

use implab_mujoco::profile::Timer;
use implab_mujoco::{
    handlers, total_warnings, ActuatorId, Data, GeomId, Model, WarningCounts, WARNING_NAMES,
};
use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::elastic::{JointElasticity, Rotors};
use crate::encoder::{EncoderConfig, Encoders};
use crate::ft::{Aft200, Aft200Config, FtReading, Wrench};
use crate::ring::RingSurface;
use crate::scene::{EnvSpec, GeomRole, Scene};
use crate::sleep::{
    dish_sphere, robot_capsules, Capsule, SleepParams, SleepStats, Sleeper, Sphere,
};
use crate::surface::Surface;
use crate::SimError;

/// What the sensor's true wrench contains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WrenchSource {
    /// Only the contact forces on the tool beyond the sensor (an ideal,
    /// gravity-free tool; `F_int` needs no compensation).
    #[default]
    Contacts,
    /// What a real AFT200 measures: the internal wrench between the sensor's
    /// two halves, so the reading also holds the gravity and inertial load of
    /// the tool beyond the sensor (from MuJoCo's `force`/`torque` sensors on
    /// the sensing site, negated into implab's convention).
    Physical,
}

/// A known force on the tool beyond the sensor (a "virtual hand"): world-frame
/// force (N) at the tool point as a function of the simulation time (s).
pub type HandForce = Box<dyn Fn(f64) -> Vector3<f64> + Send>;

/// What the controller of an `N`-joint arm may see at one tick.
#[derive(Debug, Clone, Copy)]
pub struct Observation<const N: usize> {
    /// Time, s.
    pub t_s: f64,
    /// Encoder joint positions, rad (on the motor side of elastic joints,
    /// reflected through the gear): the true ones with ideal encoders, the
    /// readings otherwise ([`Plant::set_encoders`]).
    pub q_rad: [f64; N],
    /// Joint velocities, rad/s: the true ones with ideal encoders, otherwise
    /// the drive's estimate from the readings alone (their backward
    /// difference, [`crate::encoder`]).
    pub qd_rad_s: [f64; N],
    /// The force/torque sensor reading (sensor frame, see [`crate::ft`]).
    pub ft: FtReading,
}

/// Contact figures of one physics state.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactState {
    /// True wrench on the tool by everything beyond the sensor, about the
    /// sensing origin, sensor frame, N and N·m (contact forces and the
    /// virtual hand, if any; no gravity).
    pub wrench_sensor: Wrench,
    /// What a real sensor sees: `wrench_sensor` plus the tool's own gravity
    /// and inertial load, sensor frame, N and N·m (from the last physics step).
    pub wrench_physical: Wrench,
    /// Total normal force of the environment's compliant surface on the tool,
    /// N (≥ 0): the table top's on the pad, or the ring wall's on the tool
    /// point; zero in free space.
    pub surface_normal_n: f64,
    /// Largest magnitude of the summed contact force between the robot/tool and
    /// one dinnerware body, N.
    pub dish_force_n: f64,
    /// Sensor frame rotation in the world frame at that state.
    pub r_sensor: Matrix3<f64>,
    /// Sensing origin in the world frame, m.
    pub sensor_origin_m: Vector3<f64>,
}

/// Ground truth at the current tick, for metrics and logs only.
#[derive(Debug, Clone, Copy)]
pub struct Truth {
    /// Tool point position, world frame, m.
    pub tcp_pos_m: Vector3<f64>,
    /// Tool point orientation, world frame.
    pub tcp_rot: Rotation3<f64>,
    /// Tool point linear velocity, world frame, m/s.
    pub tcp_vel_m_s: Vector3<f64>,
    /// Tool point angular velocity, world frame, rad/s.
    pub tcp_omega_rad_s: Vector3<f64>,
    /// Contact figures of the current state.
    pub contact: ContactState,
    /// Largest displacement of a dinnerware body from its initial position, m.
    pub dish_disp_m: f64,
}

/// The simulated robot of `N` joints, its environment and its sensor, in one run.
pub struct Plant<const N: usize> {
    /// The full scene's state (robot and dinnerware).
    full: Data,
    scene: Scene,
    spec: EnvSpec,
    substeps: usize,
    sensor: Aft200,
    source: WrenchSource,
    law: EnvLaw,
    mj_contacts: ToolContacts,
    contact: ContactState,
    dish_start: Vec<Vector3<f64>>,
    /// `qpos` addresses of the robot joints.
    qpos_adr: [usize; N],
    /// `qvel` addresses of the robot joints.
    dof_adr: [usize; N],
    /// Torque actuators, one per joint.
    actuators: [ActuatorId; N],
    ctrl_range: [(f64, f64); N],
    joint_range: [Option<(f64, f64)>; N],
    /// Distance of the tool point from the base beyond which the run counts
    /// as diverged, m.
    workspace_radius_m: f64,
    warnings: WarningCounts,
    /// Sleeping dinnerware, when enabled.
    sleeper: Option<Sleeper>,
    /// Scratch: the robot's geoms as capsules with their speed bounds.
    capsules: Vec<(Capsule, f64)>,
    /// Step profile, when enabled.
    profile: Option<StepProfile>,
    /// Simulation time at the end of the last control period (or the reset), s:
    /// where the clock must be, whatever MuJoCo did to `mjData` since.
    t_end_s: f64,
    hand: Option<HandForce>,
    /// Motor sides of elastic joints (`None`: rigid joints).
    rotors: Option<Rotors<N>>,
    /// The joint encoders (`None`: ideal, the true state is observed).
    encoders: Option<Encoders<N>>,
    /// The full scene as observers see it while the robot-only model is
    /// stepped (made on first use; never stepped, never read by the run).
    view: Option<Data>,
}

/// Where the time of the plant's steps went, accumulated since
/// [`Plant::enable_profile`] (MuJoCo's own phases from its timers).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepProfile {
    /// Physics steps taken.
    pub physics_steps: u64,
    /// Wall time inside `mj_step1`/`mj_step2`, µs.
    pub mujoco_us: f64,
    /// Of which collision detection, µs.
    pub collision_us: f64,
    /// Of which building, projecting and solving the constraints, µs.
    pub constraint_us: f64,
    /// The plant's own work outside MuJoCo: surface law, sensor emulation,
    /// contact sorting, the sleep test and state copies, µs.
    pub plant_us: f64,
}

impl<const N: usize> Plant<N> {
    /// A plant on `model` (already edited with [`Scene::apply`] for `spec`)
    /// in the environment `spec`, with the given control period and sensor
    /// settings, reset to the start keyframe.
    ///
    /// # Errors
    /// [`SimError::Timing`] if the control period is not a positive whole
    /// multiple of the physics timestep; [`SimError::Scene`] if the scene's
    /// robot does not have `N` joints, `spec` is not of the scene's kind or
    /// not valid ([`Scene::check_spec`]), or a sensor setting is invalid;
    /// [`SimError::Model`] if MuJoCo cannot allocate.
    pub fn new(
        model: Arc<Model>,
        scene: Scene,
        spec: EnvSpec,
        control_period_s: f64,
        sensor: Aft200Config,
    ) -> Result<Self, SimError> {
        let substeps = substeps(control_period_s, model.timestep())?;
        let n = scene.joints.len();
        let arity = || SimError::Scene {
            message: format!("the scene's robot has {n} joints, the plant drives {N}"),
        };
        let qpos_adr: [usize; N] = scene.qpos_adr.as_slice().try_into().map_err(|_| arity())?;
        let dof_adr: [usize; N] = scene.dof_adr.as_slice().try_into().map_err(|_| arity())?;
        let actuators: [ActuatorId; N] =
            scene.actuators.as_slice().try_into().map_err(|_| arity())?;
        let joints: [implab_mujoco::JointId; N] =
            scene.joints.as_slice().try_into().map_err(|_| arity())?;
        let ctrl_range = actuators.map(|a| model.actuator_ctrlrange(a));
        let joint_range = joints.map(|j| model.jnt_range(j));
        // well beyond any pose the arm can take: its reach from the base
        let workspace_radius_m = WORKSPACE_MARGIN * scene.reach_m;
        scene.check_spec(&spec)?;
        let law = EnvLaw::new(&scene, &spec);
        let sensor = Aft200::try_new(sensor).map_err(|e| SimError::Scene {
            message: format!("sensor: {e}"),
        })?;
        // a model of its own: the sensors are switched off on it for the
        // physics steps whose readings nobody reads (`Data::step2_unsensed`)
        let model = Arc::try_unwrap(model).unwrap_or_else(|shared| Model::clone(&shared));
        let data = Data::new(Arc::new(model))?;
        let mut plant = Plant {
            full: data,
            scene,
            spec,
            substeps,
            sensor,
            source: WrenchSource::default(),
            law,
            mj_contacts: ToolContacts::default(),
            contact: ContactState::default(),
            dish_start: Vec::new(),
            qpos_adr,
            dof_adr,
            actuators,
            ctrl_range,
            joint_range,
            workspace_radius_m,
            warnings: [0; WARNING_NAMES.len()],
            sleeper: None,
            capsules: Vec::new(),
            profile: None,
            t_end_s: 0.0,
            hand: None,
            rotors: None,
            encoders: None,
            view: None,
        };
        plant.reset();
        Ok(plant)
    }

    /// Lets resting dinnerware sleep (see [`crate::sleep`]); `robot_only` is
    /// the scene compiled without its dishes ([`crate::sleep::robot_only_model`])
    /// with the same edits as this plant's model, stepped while every dish
    /// sleeps (None: sleeping dishes only drop out of the collision pass). The
    /// plant takes a private copy of its model if the model is shared, and is
    /// reset.
    ///
    /// A scene without dinnerware (a ring, free space, or a table without
    /// dishes) has nothing to sleep: the call changes nothing and
    /// [`Plant::sleep_stats`] stays `None`.
    ///
    /// # Errors
    /// [`SimError::Scene`] if the robot-only model does not match the scene;
    /// [`SimError::Model`] if MuJoCo cannot allocate.
    pub fn enable_sleep(
        &mut self,
        params: SleepParams,
        robot_only: Option<Model>,
    ) -> Result<(), SimError> {
        if self.scene.dishes().is_empty() {
            return Ok(());
        }
        if self.full.model_mut().is_none() {
            let own = Model::clone(self.full.model());
            self.full = Data::new(Arc::new(own))?;
        }
        self.sleeper = Some(Sleeper::new(
            self.full.model(),
            &self.scene,
            params,
            robot_only,
        )?);
        self.reset();
        Ok(())
    }

    /// How much of the dinnerware sleeps (None: sleeping is off).
    #[must_use]
    pub fn sleep_stats(&self) -> Option<SleepStats> {
        self.sleeper.as_ref().map(|s| SleepStats {
            asleep: s.dishes.iter().filter(|d| d.asleep).count(),
            robot_only: s.in_lite,
            ..s.stats
        })
    }

    /// Starts accumulating a [`StepProfile`] (call [`implab_mujoco::profile::enable`]
    /// too for MuJoCo's own phases).
    pub fn enable_profile(&mut self) {
        self.profile = Some(StepProfile::default());
        self.full.reset_timers();
        if let Some(l) = self.sleeper.as_mut().and_then(|s| s.lite.as_mut()) {
            l.reset_timers();
        }
    }

    /// The profile accumulated so far (None unless enabled).
    #[must_use]
    pub fn profile(&self) -> Option<StepProfile> {
        let mut p = self.profile?;
        let lite = self.sleeper.as_ref().and_then(|s| s.lite.as_ref());
        for d in std::iter::once(&self.full).chain(lite) {
            p.collision_us += d.timer(Timer::PosCollision).0;
            p.constraint_us += d.timer(Timer::PosMake).0
                + d.timer(Timer::PosProject).0
                + d.timer(Timer::Constraint).0;
        }
        Some(p)
    }

    /// Makes every joint elastic ([`crate::elastic`]): from now on the actuators drive
    /// the motor sides and [`Plant::observe`] reads the motor-side encoders. The model
    /// must have been prepared with [`Scene::make_joints_elastic`] (armature moved
    /// to the rotors). The motors start where the springs hold the current state.
    ///
    /// # Errors
    /// [`SimError::Scene`] for a bad parameter.
    pub fn set_joint_elasticity(&mut self, params: JointElasticity) -> Result<(), SimError> {
        params.validate()?;
        self.rotors = Some(Rotors::new(&params)?);
        self.equilibrate_rotors();
        self.resync_encoders();
        Ok(())
    }

    /// Gives every joint a real encoder ([`crate::encoder`]), one setting per
    /// joint, differenced over this plant's control period, the noise streams
    /// seeded from `seed` (give each run its own). From the next
    /// [`Plant::observe`] on, the observation holds the readings and the
    /// velocity estimated from them; the true state stays available
    /// ([`Plant::joint_state`], [`Plant::motor_state`]). The encoders start
    /// afresh at every [`Plant::reset`] (the same readings again) and forget
    /// their last reading when a state is set ([`Plant::set_robot_state`],
    /// [`Plant::set_motor_state`]). Encoders that are all
    /// [`EncoderConfig::ideal`] observe exactly what a plant without this call
    /// does.
    ///
    /// # Errors
    /// [`SimError::Encoder`] for an invalid setting or not `N` of them.
    pub fn set_encoders(&mut self, configs: &[EncoderConfig], seed: u64) -> Result<(), SimError> {
        let period_s = self.substeps as f64 * self.full.model().timestep();
        self.encoders = Some(Encoders::new(configs, period_s, seed)?);
        Ok(())
    }

    /// The encoders set by [`Plant::set_encoders`] (`None`: ideal), with their
    /// settings and last reading.
    #[must_use]
    pub fn encoders(&self) -> Option<&Encoders<N>> {
        self.encoders.as_ref()
    }

    /// The true link-side joint positions (rad) and velocities (rad/s) of the
    /// current state, for metrics and tests only (the controller sees
    /// [`Observation`]).
    #[must_use]
    pub fn joint_state(&self) -> ([f64; N], [f64; N]) {
        let d = self.d();
        let (qpos, qvel) = (d.qpos(), d.qvel());
        (
            self.qpos_adr.map(|a| qpos[a]),
            self.dof_adr.map(|a| qvel[a]),
        )
    }

    /// The encoders' next reading starts a new velocity estimate (a state was set).
    fn resync_encoders(&mut self) {
        if let Some(e) = self.encoders.as_mut() {
            e.resync();
        }
    }

    /// Holds the motors of elastic joints still (a locked motor), or releases them.
    pub fn set_motors_locked(&mut self, locked: bool) {
        if let Some(r) = self.rotors.as_mut() {
            r.locked = locked;
        }
    }

    /// Motor angles (rad) and speeds (rad/s) of elastic joints; `None` for rigid joints.
    #[must_use]
    pub fn motor_state(&self) -> Option<([f64; N], [f64; N])> {
        self.rotors.as_ref().map(|r| (r.theta, r.omega))
    }

    /// Sets the motor angles (rad) and speeds (rad/s) of elastic joints (no effect on
    /// rigid joints); e.g. θ = q unloads every spring.
    pub fn set_motor_state(&mut self, theta_rad: &[f64; N], omega_rad_s: &[f64; N]) {
        if let Some(r) = self.rotors.as_mut() {
            r.theta = *theta_rad;
            r.omega = *omega_rad_s;
        }
        self.resync_encoders();
    }

    /// Motors where the springs hold the current state at rest (gravity torque from
    /// the last forward pass).
    fn equilibrate_rotors(&mut self) {
        if let Some(r) = self.rotors.as_mut() {
            let d = active(&self.full, &self.sleeper);
            let (qpos, qvel, bias) = (d.qpos(), d.qvel(), d.qfrc_bias());
            let q = self.qpos_adr.map(|a| qpos[a]);
            let qd = self.dof_adr.map(|a| qvel[a]);
            let g = self.dof_adr.map(|a| bias[a]);
            r.equilibrate(&q, &qd, &g);
        }
    }

    /// Elastic joints, before a physics step: the coupling torque of the current state
    /// on the link joints, and the motors advanced by one timestep under `tau`.
    fn couple_rotors(&mut self, tau: &[f64; N]) {
        let Some(r) = self.rotors.as_mut() else {
            return;
        };
        let d = active_mut(&mut self.full, &mut self.sleeper);
        let dt = d.model().timestep();
        let q = self.qpos_adr.map(|a| d.qpos()[a]);
        let qd = self.dof_adr.map(|a| d.qvel()[a]);
        let t = r.link_torque(&q);
        let qfrc = d.qfrc_applied_mut();
        for (i, &a) in self.dof_adr.iter().enumerate() {
            qfrc[a] = t[i];
        }
        r.advance(tau, &q, &qd, dt);
    }

    /// Sends the sensor its bias command: the current load reads zero from now on.
    pub fn rezero_sensor(&mut self) {
        self.sensor.rezero(self.d().time());
    }

    /// Applies a known force at the tool point from now on (`None`: no hand).
    ///
    /// The force acts on the tool body beyond the sensor, so the controller
    /// feels it only through the sensor, in both [`WrenchSource`] modes: in
    /// `Contacts` mode it is added to the contact wrench the sensor measures,
    /// in `Physical` mode MuJoCo's force/torque sensors see it as they see the
    /// surface force. Over each physics step of length h starting at t the
    /// force `f(t + h/2)` is held (the midpoint rule of the continuous
    /// signal); the truth and the sensor at a tick t see `f(t)`.
    pub fn set_hand_force(&mut self, hand: Option<HandForce>) {
        self.hand = hand;
        self.refresh_contacts();
    }

    /// Chooses what the sensor measures (default: contacts only).
    pub fn set_wrench_source(&mut self, source: WrenchSource) {
        self.source = source;
    }

    /// Physics steps per control period.
    #[must_use]
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The scene ids.
    #[must_use]
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The MuJoCo state of the robot as it is stepped now, read-only (tests
    /// and diagnostics): the full scene's, or the robot-only model's while
    /// every dish sleeps.
    #[must_use]
    pub fn data(&self) -> &Data {
        self.d()
    }

    /// The full scene's state with the robot where it is now, for rendering
    /// and other observers. While every dish sleeps the full scene is not
    /// stepped: a separate view then takes the full scene's state, the
    /// robot's state from the robot-only model, and its own kinematics, so
    /// observing a run changes no bit of it.
    ///
    /// # Errors
    /// [`SimError::Model`] if the view's state cannot be allocated.
    pub fn full_state(&mut self) -> Result<&Data, SimError> {
        let Some(l) = self.sleeper.as_ref().and_then(Sleeper::stepped_lite) else {
            return Ok(&self.full);
        };
        let view = match &mut self.view {
            Some(v) => v,
            slot => slot.insert(Data::new(Arc::new(self.full.model().as_ref().clone()))?),
        };
        copy_state(&self.full, view);
        copy_state(l, view);
        view.kinematics();
        Ok(view)
    }

    /// The state stepped now.
    fn d(&self) -> &Data {
        active(&self.full, &self.sleeper)
    }

    /// The state stepped now, mutable.
    fn d_mut(&mut self) -> &mut Data {
        active_mut(&mut self.full, &mut self.sleeper)
    }

    /// Back to the start keyframe with the dinnerware (if any) on the table
    /// (every dish awake).
    pub fn reset(&mut self) {
        self.wake_all();
        self.scene.reset(&mut self.full, &self.spec);
        self.sensor.reset();
        self.hold_still();
        self.refresh_contacts();
        self.dish_start = self
            .scene
            .dishes()
            .iter()
            .map(|&b| Vector3::from(self.full.xpos(b)))
            .collect();
        self.warnings = self.full.warning_counts();
        handlers::take_warnings();
        self.equilibrate_rotors();
        if let Some(e) = self.encoders.as_mut() {
            e.restart();
        }
        self.t_end_s = self.d().time();
    }

    /// Wakes every dish and goes back to the full scene (its state is kept).
    pub fn wake_all(&mut self) {
        self.leave_robot_only();
        let Some(s) = self.sleeper.as_mut() else {
            return;
        };
        let model = self.full.model_mut().expect("the plant owns its model");
        for d in &mut s.dishes {
            if d.asleep {
                for &(g, ct, ca) in &d.geoms {
                    model.set_geom_contact_bits(g, ct, ca);
                }
                d.asleep = false;
                s.stats.wakes += 1;
            }
            d.rest_s = 0.0;
        }
    }

    /// Sets the robot joints (rad) and velocities (rad/s), leaving the rest of
    /// the state, and recomputes the forward pass (every dish awake).
    pub fn set_robot_state(&mut self, q_rad: &[f64; N], qd_rad_s: &[f64; N]) {
        self.wake_all();
        for i in 0..N {
            self.full.qpos_mut()[self.qpos_adr[i]] = q_rad[i];
            self.full.qvel_mut()[self.dof_adr[i]] = qd_rad_s[i];
        }
        self.full.forward();
        self.hold_still();
        self.refresh_contacts();
        self.equilibrate_rotors();
        self.resync_encoders();
    }

    /// The state before the first tick, as on a real robot that was holding
    /// itself: the actuators carry the true bias torque (gravity and the
    /// velocity terms) of the current state, clamped to their limits, and the
    /// forward pass is redone, so the sensors' acceleration stage (the physical
    /// AFT200 wrench) sees the arm at rest instead of falling under zero
    /// torque. The first control command replaces these torques.
    fn hold_still(&mut self) {
        let bias = self.dof_adr.map(|a| self.full.qfrc_bias()[a]);
        let ctrl = self.full.ctrl_mut();
        for (i, a) in self.actuators.iter().enumerate() {
            let (lo, hi) = self.ctrl_range[i];
            ctrl[a.index()] = bias[i].clamp(lo, hi);
        }
        self.full.forward();
    }

    /// Contact figures of a state fresh from a forward pass.
    fn refresh_contacts(&mut self) {
        self.mj_contacts = self.mujoco_contacts();
        let surface = self.apply_env();
        self.contact = self.contact_state(&surface);
    }

    /// Starts a control tick: state at the current time, and the observation
    /// the controller may use.
    pub fn observe(&mut self) -> Observation<N> {
        let t0 = self.profile.is_some().then(Instant::now);
        self.update_sleep();
        let t1 = self.profile.is_some().then(Instant::now);
        self.d_mut().step1();
        if let (Some(p), Some(t0), Some(t1)) = (self.profile.as_mut(), t0, t1) {
            let now = Instant::now();
            p.plant_us += (t1 - t0).as_secs_f64() * 1e6;
            p.mujoco_us += (now - t1).as_secs_f64() * 1e6;
        }
        let t2 = self.profile.is_some().then(Instant::now);
        let surface = self.apply_env();
        self.contact = self.contact_state(&surface);
        // encoders: on the motor side of elastic joints, as on the real robot
        let (mut q_rad, mut qd_rad_s) = match &self.rotors {
            Some(r) => (r.theta, r.omega),
            None => self.joint_state(),
        };
        let t_s = self.d().time();
        if let Some(e) = self.encoders.as_mut() {
            let r = e.read(t_s, &q_rad, &qd_rad_s);
            (q_rad, qd_rad_s) = (r.q_rad, r.qd_rad_s);
        }
        let true_wrench = match self.source {
            WrenchSource::Contacts => self.contact.wrench_sensor,
            WrenchSource::Physical => self.contact.wrench_physical,
        };
        let ft = self.sensor.measure(t_s, &true_wrench);
        if let (Some(p), Some(t2)) = (self.profile.as_mut(), t2) {
            p.plant_us += t2.elapsed().as_secs_f64() * 1e6;
        }
        Observation {
            t_s,
            q_rad,
            qd_rad_s,
            ft,
        }
    }

    /// Ground truth of the current tick (call after [`Plant::observe`]).
    #[must_use]
    pub fn truth(&self) -> Truth {
        let s = self.scene.tcp;
        let d = self.d();
        let v = d.site_velocity(s);
        // the dishes live in the full state (pinned there while they sleep)
        let dish_disp_m = self
            .scene
            .dishes()
            .iter()
            .zip(&self.dish_start)
            .map(|(&b, p0)| (Vector3::from(self.full.xpos(b)) - p0).norm())
            .fold(0.0, f64::max);
        Truth {
            tcp_pos_m: Vector3::from(d.site_xpos(s)),
            tcp_rot: rot(d.site_xmat(s)),
            tcp_omega_rad_s: Vector3::new(v[0], v[1], v[2]),
            tcp_vel_m_s: Vector3::new(v[3], v[4], v[5]),
            contact: self.contact,
            dish_disp_m,
        }
    }

    /// Applies joint torques (N·m, clamped to the actuator limits) for one
    /// control period and returns the torques applied.
    ///
    /// # Errors
    /// [`SimError::Diverged`] if the state became non-finite or MuJoCo warned.
    pub fn actuate(&mut self, tau_nm: &[f64; N]) -> Result<[f64; N], SimError> {
        let mut applied = [0.0; N];
        for i in 0..N {
            let (lo, hi) = self.ctrl_range[i];
            applied[i] = tau_nm[i].clamp(lo, hi);
            if !tau_nm[i].is_finite() {
                return Err(SimError::Diverged {
                    time_s: self.d().time(),
                    reason: format!(
                        "controller commanded a non-finite torque on joint {}",
                        i + 1
                    ),
                });
            }
        }
        // elastic joints: the motor torque drives the rotor, not the link joint
        let on_link = if self.rotors.is_some() {
            [0.0; N]
        } else {
            applied
        };
        let actuators = self.actuators;
        let ctrl = self.d_mut().ctrl_mut();
        for (i, a) in actuators.iter().enumerate() {
            ctrl[a.index()] = on_link[i];
        }
        let profiling = self.profile.is_some();
        let mut mujoco_us = 0.0;
        let mut timed = |d: &mut Data, f: fn(&mut Data)| {
            if profiling {
                let t = Instant::now();
                f(d);
                mujoco_us += t.elapsed().as_secs_f64() * 1e6;
            } else {
                f(d);
            }
        };
        let t0 = profiling.then(Instant::now);
        // a reset in the observation's half step shows here too
        let t_start = self.t_end_s;
        self.couple_rotors(&applied);
        // the sensors' acceleration stage only on the period's last physics
        // step: the next observation reads that one, and each step's
        // overwrites the one before
        let last = self.substeps - 1;
        let step2 = |k: usize| -> fn(&mut Data) {
            if k == last {
                Data::step2
            } else {
                step2_unsensed
            }
        };
        timed(self.d_mut(), step2(0));
        self.pin_sleeping();
        self.check_step(t_start, 1)?;
        for k in 1..self.substeps {
            timed(self.d_mut(), Data::step1);
            self.apply_env();
            self.couple_rotors(&applied);
            timed(self.d_mut(), step2(k));
            self.pin_sleeping();
            self.check_step(t_start, k + 1)?;
        }
        let result = self.check();
        self.t_end_s = self.d().time();
        self.mj_contacts = self.mujoco_contacts();
        if let (Some(p), Some(t0)) = (self.profile.as_mut(), t0) {
            p.physics_steps += self.substeps as u64;
            p.mujoco_us += mujoco_us;
            p.plant_us += t0.elapsed().as_secs_f64() * 1e6 - mujoco_us;
        }
        result?;
        Ok(applied)
    }

    /// Restores the pose of every sleeping dish after a physics step of the
    /// full scene (nothing to do on the robot-only model).
    fn pin_sleeping(&mut self) {
        let Some(s) = self.sleeper.as_ref() else {
            return;
        };
        if s.in_lite {
            return;
        }
        for d in s.dishes.iter().filter(|d| d.asleep) {
            self.full.qpos_mut()[d.qpos_adr..d.qpos_adr + 7].copy_from_slice(&d.pinned);
            self.full.qvel_mut()[d.dof_adr..d.dof_adr + 6].fill(0.0);
        }
    }

    /// The sleep test of one control tick: wakes every dish that something
    /// could reach within the next period, puts resting unreachable ones to
    /// sleep, and switches between the full and the robot-only model.
    fn update_sleep(&mut self) {
        let Some(mut s) = self.sleeper.take() else {
            return;
        };
        let horizon_s = 2.0 * self.substeps as f64 * self.full.model().timestep();
        if s.skip_test(horizon_s) {
            self.sleeper = Some(s);
            return;
        }
        let period_s = 0.5 * horizon_s;
        let margin = s.params.margin_m;
        let active = s.stepped_lite().unwrap_or(&self.full);
        robot_capsules(active, &s.robot_geoms, &s.joints, &mut self.capsules);
        let full = &self.full;
        // dish spheres and speed bounds, from the full state
        let dish_info: Vec<(Sphere, f64, f64, f64)> = s
            .dishes
            .iter()
            .map(|d| {
                let sp = dish_sphere(full, d);
                let qv = &full.qvel()[d.dof_adr..d.dof_adr + 6];
                let v = Vector3::new(qv[0], qv[1], qv[2]).norm();
                let w = Vector3::new(qv[3], qv[4], qv[5]).norm();
                (sp, v, w, (v + w * sp.r) * horizon_s + margin)
            })
            .collect();
        let gap = |a: &Sphere, b: &Sphere| (a.c - b.c).norm() - a.r - b.r;
        // how far each robot geom is beyond `factor` times its reach from the
        // dish (negative: it might touch the dish within the horizon)
        let robot_slack = |d: &crate::sleep::DishSleep, factor: f64| {
            let mut slack = f64::INFINITY;
            for solid in &d.shapes {
                for (cr, v) in &self.capsules {
                    let reach = factor * (v * horizon_s + margin);
                    slack = slack.min(solid.gap(full, cr, reach) - reach);
                }
            }
            slack
        };
        let mut wake = vec![false; s.dishes.len()];
        let mut sleep = vec![false; s.dishes.len()];
        for (k, d) in s.dishes.iter_mut().enumerate() {
            let (_, v, w, _) = &dish_info[k];
            if d.asleep {
                wake[k] = robot_slack(d, 1.0) < 0.0;
            } else {
                let at_rest = *v < s.params.lin_speed_m_s && *w < s.params.ang_speed_rad_s;
                d.rest_s = if at_rest { d.rest_s + period_s } else { 0.0 };
                sleep[k] = d.rest_s >= s.params.rest_time_s && robot_slack(d, 2.0) > 0.0;
            }
        }
        // dishes near an awake dish neither sleep nor stay asleep (one pass
        // per dish propagates a wake along a row of touching dishes)
        for _ in 0..s.dishes.len() {
            let mut changed = false;
            for k in 0..s.dishes.len() {
                for j in 0..s.dishes.len() {
                    let awake_j = (!s.dishes[j].asleep && !sleep[j]) || wake[j];
                    if j == k || !awake_j {
                        continue;
                    }
                    let (o, _, _, reach) = &dish_info[j];
                    let g = gap(o, &dish_info[k].0);
                    if s.dishes[k].asleep && !wake[k] && g < *reach {
                        wake[k] = true;
                        changed = true;
                    }
                    if sleep[k] && g < 2.0 * reach + margin {
                        sleep[k] = false;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        s.stats.ticks += 1;
        if wake.iter().any(|&w| w) && s.in_lite {
            self.sleeper = Some(s);
            self.leave_robot_only();
            s = self.sleeper.take().expect("just put back");
        }
        for (k, d) in s.dishes.iter_mut().enumerate() {
            if wake[k] {
                let model = self.full.model_mut().expect("the plant owns its model");
                for &(g, ct, ca) in &d.geoms {
                    model.set_geom_contact_bits(g, ct, ca);
                }
                d.asleep = false;
                d.rest_s = 0.0;
                s.stats.wakes += 1;
            } else if sleep[k] {
                let model = self.full.model_mut().expect("the plant owns its model");
                for &(g, _, _) in &d.geoms {
                    model.set_geom_contact_bits(g, 0, 0);
                }
                d.asleep = true;
                d.pinned
                    .copy_from_slice(&self.full.qpos()[d.qpos_adr..d.qpos_adr + 7]);
                self.full.qvel_mut()[d.dof_adr..d.dof_adr + 6].fill(0.0);
            }
        }
        let enter = s.all_asleep() && s.lite.is_some() && !s.in_lite;
        self.sleeper = Some(s);
        if enter {
            self.enter_robot_only();
        }
        if let Some(s) = self.sleeper.as_mut() {
            if s.in_lite {
                s.stats.robot_only_ticks += 1;
            }
            s.arm_budget(&self.full, &self.capsules, horizon_s);
        }
    }

    /// Copies the robot state into the robot-only model and steps that from now on.
    fn enter_robot_only(&mut self) {
        let Some(s) = self.sleeper.as_mut() else {
            return;
        };
        let Some(lite) = s.lite.as_mut() else {
            return;
        };
        copy_state(&self.full, lite);
        s.in_lite = true;
        self.warnings = lite.warning_counts();
    }

    /// Copies the robot state back into the full scene and steps that from now on.
    fn leave_robot_only(&mut self) {
        let Some(s) = self.sleeper.as_mut() else {
            return;
        };
        if !s.in_lite {
            return;
        }
        let Some(lite) = s.lite.as_ref() else {
            return;
        };
        copy_state(lite, &mut self.full);
        s.in_lite = false;
        self.warnings = self.full.warning_counts();
    }

    /// After physics step `k` of a control period that started at `t0`: MuJoCo
    /// warned, or reset the state (MuJoCo 2.2 resets `mjData`, time included,
    /// on a bad `qacc` and warns), during that very step. The divergence time
    /// is the end of that step, never the reset clock.
    fn check_step(&mut self, t0: f64, k: usize) -> Result<(), SimError> {
        let dt = self.d().model().timestep();
        let expected = t0 + k as f64 * dt;
        let reset = self.d().time() < expected - 0.5 * dt;
        // warnings without a reset are found at the end of the period
        // ([`Plant::check`]); a reset must be caught at its step, before the
        // clock it rewound is mistaken for the time
        if !reset {
            return Ok(());
        }
        let mut reason = match new_warnings(active(&self.full, &self.sleeper), &mut self.warnings) {
            Err(SimError::Diverged { reason, .. }) => reason,
            _ => "MuJoCo warning".to_string(),
        };
        if reset {
            reason.push_str(" (MuJoCo reset the state)");
        }
        Err(SimError::Diverged {
            time_s: expected,
            reason,
        })
    }

    fn check(&mut self) -> Result<(), SimError> {
        let time_s = self.d().time();
        finite(self.d())?;
        let qpos = self.d().qpos();
        for (i, range) in self.joint_range.iter().enumerate() {
            let q = qpos[self.qpos_adr[i]];
            if let Some((lo, hi)) = range {
                if q < lo - JOINT_LIMIT_SLACK_RAD || q > hi + JOINT_LIMIT_SLACK_RAD {
                    return Err(SimError::Diverged {
                        time_s,
                        reason: format!(
                            "joint {} left its limits: {q:.4} rad outside [{lo:.4}, {hi:.4}]",
                            i + 1
                        ),
                    });
                }
            }
        }
        let d = self.d();
        let r = (Vector3::from(d.site_xpos(self.scene.tcp))
            - Vector3::from(d.xpos(self.scene.base)))
        .norm();
        if r > self.workspace_radius_m {
            return Err(SimError::Diverged {
                time_s,
                reason: format!(
                    "the tool left the workspace: {r:.3} m from the base, beyond {:.3} m",
                    self.workspace_radius_m
                ),
            });
        }
        new_warnings(active(&self.full, &self.sleeper), &mut self.warnings)
    }

    /// Evaluates the environment's force on the tool (the table surface's
    /// pressure over the pad's contact face, its +z face away from the flange,
    /// [`Surface::patch_force`]; or the ring wall's force on the tool point,
    /// [`RingSurface::point_force`]; nothing in free space) and the virtual
    /// hand's force (if any) for the current state (after kinematics and
    /// velocities), and applies them to the body they act on (the pad's at a
    /// table, the tool point's otherwise) through `xfrc_applied` (force and
    /// moment about the body's centre of mass), where MuJoCo's own
    /// force/torque sensors see them too. Returns what the tool feels at the
    /// current time (the environment, plus the hand's `f(t)`).
    fn apply_env(&mut self) -> ToolContacts {
        let d = self.d();
        let tcp = self.scene.tcp;
        let (body, mut out) = match &self.law {
            EnvLaw::Table { surface, pad } => {
                (d.model().geom_body(*pad), pad_force(d, surface, *pad))
            }
            EnvLaw::Ring(ring) => {
                let p = Vector3::from(d.site_xpos(tcp));
                let v6 = d.site_velocity(tcp);
                let v = Vector3::new(v6[3], v6[4], v6[5]);
                let (force, normal) = ring
                    .point_force(&p, &v)
                    .map_or((Vector3::zeros(), 0.0), |f| (f.force_n, f.normal_n));
                let out = ToolContacts {
                    force,
                    moment_about_world_origin: p.cross(&force),
                    surface_normal_n: normal,
                    dish_force_n: 0.0,
                    point: Some(p),
                };
                (d.model().site_body(tcp), out)
            }
            EnvLaw::FreeSpace => {
                let out = ToolContacts {
                    point: Some(Vector3::from(d.site_xpos(tcp))),
                    ..ToolContacts::default()
                };
                (d.model().site_body(tcp), out)
            }
        };
        let (mut force, mut moment) = (out.force, out.moment_about_world_origin);
        if let Some(hand) = &self.hand {
            let t = d.time();
            let h = d.model().timestep();
            let p = Vector3::from(d.site_xpos(tcp));
            let (now, held) = (hand(t), hand(t + 0.5 * h));
            out.force += now;
            out.moment_about_world_origin += p.cross(&now);
            force += held;
            moment += p.cross(&held);
        }
        let com = Vector3::from(d.xipos(body));
        // a force at one point (the tool point, where the hand acts too) keeps
        // its lever arm exact; a distributed one goes through the world origin
        let moment_about_com = match out.point {
            Some(p) => (p - com).cross(&force),
            None => moment - com.cross(&force),
        };
        let b = body.index();
        let xfrc = &mut self.d_mut().xfrc_applied_mut()[6 * b..6 * b + 6];
        xfrc[..3].copy_from_slice(force.as_slice());
        xfrc[3..].copy_from_slice(moment_about_com.as_slice());
        out
    }

    /// Forces of MuJoCo's own contacts on the tool and on the dinnerware, from
    /// the last physics step (contact list and solver forces agree then).
    fn mujoco_contacts(&self) -> ToolContacts {
        let d = self.d();
        let mut out = ToolContacts::default();
        let mut dish = [Vector3::zeros(); MAX_DISHES];
        let role = &self.scene.geom_role;
        for c in d.contacts() {
            let (r1, r2) = (role[c.geom1.index()], role[c.geom2.index()]);
            let involves_tool = r1 == GeomRole::Tool || r2 == GeomRole::Tool;
            let robotish = |r: GeomRole| r == GeomRole::Tool || r == GeomRole::Robot;
            let involves_dish =
                (r1 == GeomRole::Dish && robotish(r2)) || (r2 == GeomRole::Dish && robotish(r1));
            if !involves_tool && !involves_dish {
                continue;
            }
            let f = d.contact_force(c.index);
            let fr = &c.frame;
            // force on geom2 in the world frame; geom1 gets the opposite
            let f_on_2 = Vector3::new(
                f[0] * fr[0] + f[1] * fr[3] + f[2] * fr[6],
                f[0] * fr[1] + f[1] * fr[4] + f[2] * fr[7],
                f[0] * fr[2] + f[1] * fr[5] + f[2] * fr[8],
            );
            if involves_tool {
                let f_on_tool = if r2 == GeomRole::Tool {
                    f_on_2
                } else {
                    -f_on_2
                };
                out.force += f_on_tool;
                out.moment_about_world_origin += Vector3::from(c.pos).cross(&f_on_tool);
            }
            if involves_dish {
                let (dish_geom, f_on_dish) = if r2 == GeomRole::Dish {
                    (c.geom2, f_on_2)
                } else {
                    (c.geom1, -f_on_2)
                };
                let b = d.model().geom_body(dish_geom);
                if let Some(k) = self
                    .scene
                    .dishes()
                    .iter()
                    .position(|&db| d.model().body_in_subtree(b, db))
                {
                    dish[k.min(MAX_DISHES - 1)] += f_on_dish;
                }
            }
        }
        out.dish_force_n = dish.iter().map(|f| f.norm()).fold(0.0, f64::max);
        out
    }

    /// The sensor-frame wrench and contact figures from the surface part (now)
    /// and the MuJoCo part (last physics step).
    fn contact_state(&self, surface: &ToolContacts) -> ContactState {
        let d = self.d();
        let r_sensor = rot(d.site_xmat(self.scene.ft_site)).into_inner();
        let origin = Vector3::from(d.site_xpos(self.scene.ft_site));
        let f = surface.force + self.mj_contacts.force;
        let m_origin = match surface.point {
            None => {
                let m_world =
                    surface.moment_about_world_origin + self.mj_contacts.moment_about_world_origin;
                m_world - origin.cross(&f)
            }
            Some(_) => surface.moment_about(&origin) + self.mj_contacts.moment_about(&origin),
        };
        let rt = r_sensor.transpose();
        let mut wrench_sensor = Wrench::zeros();
        wrench_sensor.fixed_rows_mut::<3>(0).copy_from(&(rt * f));
        wrench_sensor
            .fixed_rows_mut::<3>(3)
            .copy_from(&(rt * m_origin));
        let mut wrench_physical = Wrench::zeros();
        for (k, v) in d.sensor(self.scene.ft_force).iter().enumerate() {
            wrench_physical[k] = -v;
        }
        for (k, v) in d.sensor(self.scene.ft_torque).iter().enumerate() {
            wrench_physical[3 + k] = -v;
        }
        ContactState {
            wrench_sensor,
            wrench_physical,
            surface_normal_n: surface.surface_normal_n,
            dish_force_n: self.mj_contacts.dish_force_n,
            r_sensor,
            sensor_origin_m: origin,
        }
    }
}

/// The table surface's pressure over the contact face of the pad (its +z
/// face, away from the flange) in the state `d`.
fn pad_force(d: &Data, surface: &Surface, pad: GeomId) -> ToolContacts {
    let size = d.model().geom_size(pad);
    let centre = Vector3::from(d.geom_xpos(pad));
    let r = rot(d.geom_xmat(pad));
    let vel = d.geom_velocity(pad);
    let omega = Vector3::new(vel[0], vel[1], vel[2]);
    let v_centre = Vector3::new(vel[3], vel[4], vel[5]);
    let arm = r * Vector3::new(0.0, 0.0, size[2]);
    let face = centre + arm;
    let v_face = v_centre + omega.cross(&arm);
    let patch = surface.patch_force(
        &face,
        &(r * Vector3::x()),
        &(r * Vector3::y()),
        [size[0], size[1]],
        &v_face,
        &omega,
    );
    ToolContacts {
        force: patch.force_n,
        moment_about_world_origin: patch.moment_nm + face.cross(&patch.force_n),
        surface_normal_n: patch.normal_n,
        dish_force_n: 0.0,
        point: None,
    }
}

/// How far past a joint limit the state may go before the run counts as
/// diverged, rad (the soft limit constraint lets it pass a little).
const JOINT_LIMIT_SLACK_RAD: f64 = 0.05;

/// The workspace radius beyond which a run counts as diverged, as a multiple
/// of the arm's reach bound ([`Scene::reach_m`]).
const WORKSPACE_MARGIN: f64 = 1.5;

/// Most dinnerware bodies a scene may hold (a fixed bound keeps the per-step
/// contact pass allocation-free).
const MAX_DISHES: usize = 16;

/// Forces on the tool from one source, world frame.
#[derive(Debug, Clone, Copy, Default)]
struct ToolContacts {
    /// Total force on the tool, N.
    force: Vector3<f64>,
    /// Total moment on the tool about the world origin, N·m.
    moment_about_world_origin: Vector3<f64>,
    /// Normal force of the environment's compliant surface, N.
    surface_normal_n: f64,
    /// Largest summed force between the robot/tool and one dish, N.
    dish_force_n: f64,
    /// The point where all of `force` acts, when it is a pure force at one
    /// point (the ring's and the hand's, at the tool point), world frame, m:
    /// moments are then taken as `(point − o) × force`.
    point: Option<Vector3<f64>>,
}

impl ToolContacts {
    /// The moment of these forces about `o` (world frame, m), N·m.
    fn moment_about(&self, o: &Vector3<f64>) -> Vector3<f64> {
        match self.point {
            Some(p) => (p - o).cross(&self.force),
            None => self.moment_about_world_origin - o.cross(&self.force),
        }
    }
}

/// The environment's force law, as the plant evaluates it.
enum EnvLaw {
    /// The table's compliant top, pressed by the pad.
    Table {
        /// The table's surface in this run.
        surface: Surface,
        /// The tool's contact pad.
        pad: GeomId,
    },
    /// The ring's wall, pressed by the tool point.
    Ring(RingSurface),
    /// No environment force.
    FreeSpace,
}

impl EnvLaw {
    /// The law of `spec` (already checked against the scene's kind).
    fn new(scene: &Scene, spec: &EnvSpec) -> Self {
        match (spec, scene.table(), scene.pad) {
            (EnvSpec::Table(t), Some(ids), Some(pad)) => EnvLaw::Table {
                surface: t.surface(ids.half_extent_m),
                pad,
            },
            (EnvSpec::Ring(r), _, _) => EnvLaw::Ring(*r),
            _ => EnvLaw::FreeSpace,
        }
    }
}

/// A diverged state: `qpos`, `qvel` or `qacc` not finite.
pub(crate) fn finite(data: &Data) -> Result<(), SimError> {
    data.check_finite().map_err(|what| SimError::Diverged {
        time_s: data.time(),
        reason: format!("non-finite {what}"),
    })
}

/// `mj_step2` without the acceleration-stage sensors, on a state that owns
/// its model (both of the plant's do).
fn step2_unsensed(d: &mut Data) {
    let skipped = d.step2_unsensed();
    debug_assert!(skipped, "the plant's states own their models");
}

/// The data being stepped: the robot-only model's while every dish sleeps,
/// the full scene's otherwise.
fn active<'a>(full: &'a Data, sleeper: &'a Option<Sleeper>) -> &'a Data {
    sleeper
        .as_ref()
        .and_then(Sleeper::stepped_lite)
        .unwrap_or(full)
}

/// [`active`], mutable.
fn active_mut<'a>(full: &'a mut Data, sleeper: &'a mut Option<Sleeper>) -> &'a mut Data {
    sleeper
        .as_mut()
        .and_then(Sleeper::stepped_lite_mut)
        .unwrap_or(full)
}

/// A diverged state: MuJoCo raised a warning since `seen` (which is updated).
pub(crate) fn new_warnings(data: &Data, seen: &mut WarningCounts) -> Result<(), SimError> {
    let now = data.warning_counts();
    if total_warnings(&now) <= total_warnings(seen) {
        return Ok(());
    }
    let kinds: Vec<&str> = now
        .iter()
        .zip(seen.iter())
        .zip(WARNING_NAMES)
        .filter(|((n, o), _)| n > o)
        .map(|(_, name)| name)
        .collect();
    let text = handlers::take_warnings().join("; ");
    *seen = now;
    Err(SimError::Diverged {
        time_s: data.time(),
        reason: format!("MuJoCo warning: {} {text}", kinds.join(", ")),
    })
}

/// Physics steps per control period.
///
/// # Errors
/// [`SimError::Timing`] unless the period is a positive whole multiple of the timestep.
pub fn substeps(control_period_s: f64, timestep_s: f64) -> Result<usize, SimError> {
    let ratio = control_period_s / timestep_s;
    let n = ratio.round();
    if !(control_period_s > 0.0 && timestep_s > 0.0)
        || n < 1.0
        || (ratio - n).abs() > 1e-9 * ratio.max(1.0)
    {
        return Err(SimError::Timing {
            control_period_s,
            timestep_s,
        });
    }
    Ok(n as usize)
}

/// Copies the robot part of a state (the common prefix of every array) and
/// the time from one model's state to the other's.
fn copy_state(src: &Data, dst: &mut Data) {
    fn prefix(from: &[f64], to: &mut [f64]) {
        let n = from.len().min(to.len());
        to[..n].copy_from_slice(&from[..n]);
    }
    dst.set_time(src.time());
    prefix(src.qpos(), dst.qpos_mut());
    prefix(src.qvel(), dst.qvel_mut());
    prefix(src.qacc(), dst.qacc_mut());
    prefix(src.qacc_warmstart(), dst.qacc_warmstart_mut());
    prefix(src.act(), dst.act_mut());
    prefix(src.ctrl(), dst.ctrl_mut());
    prefix(src.qfrc_applied(), dst.qfrc_applied_mut());
    prefix(src.xfrc_applied(), dst.xfrc_applied_mut());
    prefix(src.sensordata(), dst.sensordata_mut());
}

fn rot(m: [f64; 9]) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::from_row_slice(&m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_period_must_be_a_whole_multiple() {
        assert_eq!(substeps(0.001, 0.0005).unwrap(), 2);
        assert_eq!(substeps(0.001, 0.001).unwrap(), 1);
        assert!(substeps(0.001, 0.0003).is_err());
        assert!(substeps(0.0001, 0.0005).is_err());
        assert!(substeps(0.0, 0.0005).is_err());
    }
}
