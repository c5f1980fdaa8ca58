//! One run of a scenario: build the world, close the 1 kHz loop, record.
//!
//! The controller (impedance outer loop + TDC inner loop, from
//! `implab-control`) sees only the encoder positions and velocities, its own
//! past commands and the sensor reading; the ground truth of the plant goes
//! to the trace for metrics and logs.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use implab_control::joint::{DlsIk, IkParams};
use implab_control::{
    CartesianState, Chain, DbIc, DbIcParams, FuzzyImpedanceParams, FuzzyImpedanceRegulator,
    FuzzyPd, FuzzyPdParams, ImpedanceOuterLoop, ImpedanceParams, InnerLoop, JointMeasurement,
    JointPd, JointPid, JointPidParams, NominalModel, OuterInput, OuterLoop, Payload, TaskRows,
    TaskTarget, Tdc, TdcParams, TdcPid, ToolCompensation,
};
use implab_mujoco::Model;
use implab_sim::{
    f_int_at_point, EnvSpec, JointElasticity, Plant, RingSurface, RobotTruth, Scene, SimError,
    SleepParams, SleepStats, StepProfile, SurfaceParams, TablePose, TableSpec, WrenchSource,
};
use nalgebra::{Isometry3, Rotation3, SVector, UnitQuaternion, Vector3, Vector6};

use crate::metrics::{self, Metric, Metrics, MetricsConfig};
use crate::output::OutputError;
use crate::record::Trace;
use crate::scenario::{
    CircleContact, EnvironmentSpec, InnerLoopKind, InnerLoopSpec, OuterLoopSpec, Scenario,
    ScenarioError, SensorMode, TaskSpec, WaypointFrame,
};
use crate::task::{Circle, Plan, PressAndWipe, Trajectory};

/// Half-width of the fuzzy impedance regulator's position-error universe, m.
const FUZZY_E_RANGE_M: f64 = 0.005;
/// Half-width of its error-rate universe, m/s.
const FUZZY_ED_RANGE_M_S: f64 = 0.05;

/// Calls `$f::<N>($args)` with `N` the robot's joint count, one
/// monomorphised loop per supported count (2 to 7): the hot loop works on
/// fixed-size arrays and never allocates, whatever the robot.
macro_rules! with_joints {
    ($n:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $n {
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            n => Err(RunError::Joints(n)),
        }
    };
}

/// Why a run could not be built, carried out or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A bad scenario value found when the run is built (it names the file and key).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The scene does not load (MuJoCo's error names the file).
    #[error(transparent)]
    Model(#[from] implab_mujoco::MjError),
    /// The plant refused the scene or a setting.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A controller parameter the control crate refuses.
    #[error(transparent)]
    Control(#[from] implab_control::ControlError),
    /// The URDF does not give the chain (or the tool) the controller needs.
    #[error("reading {what}{}", path.display())]
    Urdf {
        /// What was read of it: empty for the chain, `the tool of ` for the tool.
        what: &'static str,
        /// The URDF.
        path: PathBuf,
        /// What is wrong with it.
        source: implab_control::ControlError,
    },
    /// A robot whose joint count has no run loop.
    #[error("a robot of {0} joints: implab drives 2 to 7")]
    Joints(usize),
    /// The metrics' spill file of a bounded run could not be created.
    #[error("creating the metrics' spill file in the temporary folder")]
    Spill(#[source] std::io::Error),
    /// The streamed trace could not be written.
    #[error("writing {}", path.display())]
    Trace {
        /// The trace file (its partial name while the run goes).
        path: PathBuf,
        /// The CSV writer's error.
        source: csv::Error,
    },
    /// The streamed trace could not be read back for the plots.
    #[error("reading {} back for the plots", path.display())]
    ReadBack {
        /// The trace file.
        path: PathBuf,
        /// What is wrong with it.
        source: crate::record::TraceCsvError,
    },
    /// The scenario could not be written as it was run.
    #[error("writing the scenario as run")]
    Rerunnable(#[source] toml::ser::Error),
    /// An output file or folder could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The error of a user's inner loop factory or tick observer.
    #[error(transparent)]
    User(crate::BoxError),
}

impl RunError {
    /// A user's own error (from an [`InnerLoopFactory`] or a [`TickObserver`]).
    pub fn user(e: impl Into<crate::BoxError>) -> Self {
        RunError::User(e.into())
    }
}

/// A bad value of scenario `sc` found when its run is built: `{file}: {message}`.
fn invalid(sc: &Scenario, message: String) -> ScenarioError {
    ScenarioError {
        path: sc.path.clone(),
        line: None,
        message,
    }
}

/// A `(key, message)` validation error of scenario `sc`: ``{file}: `key`: message``.
fn invalid_key(sc: &Scenario) -> impl Fn((String, String)) -> ScenarioError + '_ {
    |(k, m)| invalid(sc, format!("`{k}`: {m}"))
}

/// Everything a run produced.
#[derive(Debug)]
pub struct RunResult {
    /// The recorded time series.
    pub trace: Trace,
    /// The per-run figures.
    pub metrics: Metrics,
    /// Wall time of each controller update, µs.
    pub tick_times_us: Vec<f64>,
    /// Divergence time and reason, if the run diverged.
    pub divergence: Option<(f64, String)>,
    /// Wall time of the whole simulation loop, s.
    pub wall_s: f64,
    /// The target impedance and phases the metrics were computed with.
    pub metrics_config: MetricsConfig,
    /// How much the dinnerware slept (None: `[sim] sleep = false`).
    pub sleep: Option<SleepStats>,
    /// Where the time went (with [`RunOptions::profile`]).
    pub profile: Option<LoopProfile>,
    /// The trace CSV written while the run went (with [`RunOptions::trace_csv`]).
    pub trace_csv: Option<PathBuf>,
    /// The rendered impedance over frequency, for a run with `[excitation]`.
    pub frf: Option<crate::frequency::frf::Frf>,
    /// Control ticks run (also with [`RunOptions::bounded`], whose trace is empty).
    pub ticks: usize,
    /// Simulation time of the last tick, s (0 without a tick).
    pub end_s: f64,
}

/// How a run is carried out, beyond its scenario.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stream the trace CSV to this file as the run goes (through
    /// `<file>.partial`, renamed at the end).
    pub trace_csv: Option<PathBuf>,
    /// Time every part of the loop ([`LoopProfile`]); MuJoCo's own phases
    /// need [`implab_mujoco::profile::enable`] as well.
    pub profile: bool,
    /// Memory that does not grow with the run's duration: no trace and no
    /// tick times kept ([`RunResult::trace`] and [`RunResult::tick_times_us`]
    /// stay empty); the metrics fold tick by tick
    /// ([`crate::metrics::streaming`], the same figures bit for bit), the
    /// frequency response keeps only its excitation window, and the plots of
    /// [`write_outputs`] read the streamed CSV back, decimated.
    pub bounded: bool,
    /// How dishes sleep when `[sim] sleep` is on.
    pub sleep: SleepParams,
}

/// Where the wall time of a run's loop went, µs summed over the run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LoopProfile {
    /// Control ticks.
    pub ticks: u64,
    /// The plant: MuJoCo (with collision and constraint phases) and the
    /// plant's own work (surface law, sensor emulation, contacts, sleep test).
    pub plant: StepProfile,
    /// The controller update.
    pub controller_us: f64,
    /// Ground truth, the trace and the streamed CSV.
    pub recording_us: f64,
    /// The whole loop.
    pub wall_us: f64,
}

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
    /// Scene errors.
    pub fn build(sc: &Scenario, base: &Model) -> Result<Self, RunError> {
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
                        crate::limits::num(xy[0]),
                        crate::limits::num(xy[1]),
                        crate::limits::num(half[0]),
                        crate::limits::num(half[1])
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

/// The table pose the controller plans on (none without a table).
fn planned_table(sc: &Scenario) -> Option<TablePose> {
    let (t, p) = (sc.raw.table()?, &sc.raw.plan);
    Some(TablePose {
        position_m: Vector3::from(p.table_position_m.unwrap_or(t.position_m)),
        rpy_rad: Vector3::from(p.table_rpy_rad.unwrap_or(t.rpy_rad)),
    })
}

/// The plan of a scenario's task from the start pose `start` (what the
/// encoders say), on the planned table where the task needs one.
fn plan_of(sc: &Scenario, start: Isometry3<f64>) -> Result<Plan, RunError> {
    let table = planned_table(sc);
    let on_table =
        || table.ok_or_else(|| invalid(sc, "`task`: the task is planned on a table".into()));
    let rpy = |a: [f64; 3]| UnitQuaternion::from_euler_angles(a[0], a[1], a[2]);
    Ok(match sc.raw.task_spec().map_err(invalid_key(sc))? {
        TaskSpec::PressAndWipe(tr) => Plan::Moves(Trajectory::press_and_wipe(
            start,
            &PressAndWipe {
                surface: on_table()?.isometry(),
                approach_height_m: tr.approach_height_m,
                press_depth_m: tr.press_depth_m,
                wipe_start_m: tr.wipe_start_m,
                wipe_end_m: tr.wipe_end_m,
                durations_s: [
                    tr.approach_s,
                    tr.descend_s,
                    tr.press_s,
                    tr.wipe_s,
                    tr.hold_s,
                    tr.retract_s,
                ],
            },
        )),
        TaskSpec::PressAndHold(h) => Plan::Moves(Trajectory::press_and_wipe(
            start,
            &PressAndWipe {
                surface: on_table()?.isometry(),
                approach_height_m: h.approach_height_m,
                press_depth_m: h.press_depth_m,
                wipe_start_m: h.point_m,
                wipe_end_m: h.point_m,
                durations_s: [h.approach_s, h.descend_s, h.press_s, 0.0, 0.0, h.retract_s],
            },
        )),
        TaskSpec::Circle(c) => Plan::circle(start, circle_of(c, &start), c.lead_in_s),
        TaskSpec::Waypoints(w) => {
            let frame = match w.frame {
                WaypointFrame::Base => Isometry3::identity(),
                WaypointFrame::Table => on_table()?.isometry(),
            };
            let mut rot = frame.rotation.inverse() * start.rotation;
            let moves: Vec<_> = w
                .point
                .iter()
                .map(|p| {
                    if let Some(a) = p.rpy_rad {
                        rot = rpy(a);
                    }
                    let local = Isometry3::from_parts(Vector3::from(p.p_m).into(), rot);
                    (frame * local, p.duration_s, p.contact)
                })
                .collect();
            Plan::Moves(Trajectory::through(
                start,
                frame.rotation.to_rotation_matrix(),
                &moves,
            ))
        }
    })
}

/// The circle of a `[circle]` section, the tool held at the start pose's
/// orientation unless `rpy_rad` says otherwise.
fn circle_of(c: &crate::scenario::CircleSection, start: &Isometry3<f64>) -> Circle {
    let rot = c.rpy_rad.map_or(start.rotation, |a| {
        UnitQuaternion::from_euler_angles(a[0], a[1], a[2])
    });
    Circle {
        centre_m: Vector3::from(c.centre_m),
        radius_m: c.radius_m,
        omega_rad_s: c.omega_rad_s,
        duration_s: c.duration_s,
        rot: rot.to_rotation_matrix(),
        radial: c.contact == CircleContact::Radial,
        contact_from_s: c.contact_from_s,
    }
}

/// For a circle that starts beside its first point: the joint positions
/// that put the tool there, by inverse kinematics on the controller's chain
/// from `q_seed` (none for the other tasks).
///
/// # Errors
/// A start out of the arm's reach, naming the key.
fn circle_start<const N: usize>(
    sc: &Scenario,
    chain: &Chain<N>,
    rows: TaskRows<N>,
    q_seed: &SVector<f64, N>,
) -> Result<Option<[f64; N]>, RunError> {
    let Ok(TaskSpec::Circle(c)) = sc.raw.task_spec() else {
        return Ok(None);
    };
    let Some(offset) = c.start_offset_m else {
        return Ok(None);
    };
    // beside the circle's first point, whatever lead-in follows
    let circle = circle_of(c, &chain.fk(q_seed));
    let goal = circle.start_m() + Vector3::from(offset);
    let target = Isometry3::from_parts(
        goal.into(),
        UnitQuaternion::from_rotation_matrix(&circle.rot),
    );
    let ik = DlsIk::new(
        IkParams {
            max_iters: 200,
            tol: 1e-12,
            ..IkParams::default()
        },
        rows,
    )?;
    let (q, _, residual) = ik.solve(chain, &target, q_seed);
    if residual > 1e-9 {
        return Err(invalid(
            sc,
            format!(
                "`circle.start_offset_m`: the start point ({:.4}, {:.4}, {:.4}) m is out of the \
                 arm's reach from its start configuration (IK residual {residual:.3e})",
                goal.x, goal.y, goal.z
            ),
        )
        .into());
    }
    Ok(Some(q.into()))
}

/// Checks that every waypoint of the plan is a pose the arm can reach (inverse
/// kinematics from the start configuration, within joint limits, to 0.1 mm
/// and 1 mrad).
///
/// # Errors
/// The first unreachable waypoint, naming the scenario.
fn check_reach<const N: usize>(
    sc: &Scenario,
    chain: &Chain<N>,
    rows: TaskRows<N>,
    q_start: &SVector<f64, N>,
    plan: &Plan,
) -> Result<(), RunError> {
    // press-and-wipe: the segments' ends by name, with the keys that place them
    const NAMES: [&str; 7] = [
        "start",
        "approach",
        "press",
        "wipe start",
        "wipe end",
        "hold",
        "retract",
    ];
    const KEYS: [&str; 7] = [
        "robot.start_q_rad",
        "trajectory.wipe_start_m, trajectory.approach_height_m",
        "trajectory.wipe_start_m, trajectory.press_depth_m",
        "trajectory.wipe_start_m",
        "trajectory.wipe_end_m",
        "trajectory.wipe_end_m",
        "trajectory.wipe_end_m, trajectory.approach_height_m",
    ];
    let named = sc.raw.task == crate::scenario::TaskKind::PressAndWipe;
    let ik = DlsIk::new(
        IkParams {
            max_iters: 500,
            tol: 1e-5,
            ..IkParams::default()
        },
        rows,
    )?;
    let mut q = *q_start;
    for (i, (pose, name)) in plan.checkpoints().iter().enumerate() {
        let (sol, _, residual) = ik.solve(chain, pose, &q);
        // only the task axes are the arm's to reach
        let mut e = implab_control::pose_err(pose, &chain.fk(&sol));
        for (k, v) in e.iter_mut().enumerate() {
            if !rows.regulates(k) {
                *v = 0.0;
            }
        }
        let (dp, dr) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if dp > 1e-4 || dr > 1e-3 {
            let p = pose.translation.vector;
            let (what, keys) = if named {
                (
                    NAMES.get(i).copied().unwrap_or("trajectory").to_string(),
                    format!(
                        "`{}` and the planned table (`plan.table_*`, else `table.position_m`, \
                         `table.rpy_rad`)",
                        KEYS.get(i).unwrap_or(&"trajectory")
                    ),
                )
            } else {
                (name.clone(), format!("`[{}]`", sc.raw.task.section()))
            };
            return Err(invalid(
                sc,
                format!(
                    "the {what} pose ({:.3}, {:.3}, {:.3}) m, set by {keys}, \
                     is out of the arm's reach \
                     (closest: {:.1} mm and {:.1} mrad away; IK residual {residual:.2e})",
                    p.x,
                    p.y,
                    p.z,
                    dp * 1e3,
                    dr * 1e3
                ),
            )
            .into());
        }
        q = sol;
    }
    Ok(())
}

/// Duration of a scenario's trajectory, s.
#[must_use]
pub fn duration_s(sc: &Scenario) -> f64 {
    crate::limits::segments(&sc.raw).iter().map(|s| s.1).sum()
}

/// Runs a scenario to its end (or its divergence), loading its scene.
///
/// # Errors
/// Bad models or parameters (before the loop starts).
pub fn run(sc: &Scenario) -> Result<RunResult, RunError> {
    run_in(sc, World::load(sc)?)
}

/// A per-joint array of a validated scenario (one value per joint, or none:
/// zeros, as for an armature or a gain the chosen loop does not use).
fn per_joint<const N: usize>(v: &[f64]) -> SVector<f64, N> {
    if v.is_empty() {
        SVector::zeros()
    } else {
        SVector::from_column_slice(v)
    }
}

/// The controller's nominal dynamic model from the URDF chain.
fn nominal_model<const N: usize>(
    sc: &Scenario,
    chain: &Chain<N>,
) -> Result<NominalModel<N>, RunError> {
    let n = &sc.raw.nominal;
    Ok(NominalModel::from_chain(chain)
        .with_armature(per_joint(&n.armature_kg_m2))?
        .with_mass_scale(n.mass_scale)?
        .with_payload(Payload::point(n.payload_kg, Vector3::zeros()))?)
}

/// The inner loop a scenario names, behind one interface.
///
/// TDC starts from the nominal model's gravity torque at the start pose (its
/// first time-delay estimate has no past command to use; the controller's own
/// model stands in for it).
fn inner_loop<const N: usize>(
    ctx: &ControllerContext<'_, N>,
) -> Result<Box<dyn InnerLoop<N>>, RunError> {
    let ControllerContext {
        scenario: sc,
        chain,
        task_rows: rows,
        period_s: period,
        q0_rad: q0,
    } = *ctx;
    let spec = sc.raw.inner_loop().map_err(invalid_key(sc))?;
    // per Cartesian axis (x … rz), and for the posture rows → per task row
    let tdc_params = |r: &crate::scenario::TdcSection| {
        TdcParams::new(
            SVector::from_column_slice(&r.m_bar),
            rows.pick(&r.k1, r.posture_k1),
            rows.pick(&r.k2, r.posture_k2),
            period,
        )
    };
    let joint_gains = |j: &crate::scenario::JointSection| {
        (
            per_joint(&j.kp_nm_rad),
            per_joint(&j.ki_nm_rad_s),
            per_joint(&j.kd_nm_s_rad),
        )
    };
    let ik = IkParams::default();
    let tau0 = nominal_model(sc, chain)?.gravity(&q0);
    Ok(match spec {
        InnerLoopSpec::Tdc(r) => Box::new(Tdc::new(tdc_params(r), rows)?.with_initial_torque(tau0)),
        InnerLoopSpec::TdcPid(r) => {
            Box::new(TdcPid::new(tdc_params(r), rows)?.with_initial_torque(tau0))
        }
        InnerLoopSpec::JointPid(j) => {
            let (kp, ki, kd) = joint_gains(j);
            Box::new(
                JointPid::new(JointPidParams::new(kp, ki, kd, period), rows, ik)?
                    .with_gravity_compensation(nominal_model(sc, chain)?),
            )
        }
        InnerLoopSpec::JointPd(j) => {
            let (kp, _, kd) = joint_gains(j);
            Box::new(
                JointPd::new(kp, kd, rows, ik)?
                    .with_gravity_compensation(nominal_model(sc, chain)?),
            )
        }
        InnerLoopSpec::FuzzyPd(j) => {
            let (kp, _, kd) = joint_gains(j);
            Box::new(
                FuzzyPd::new(
                    FuzzyPdParams::new(
                        kp,
                        kd,
                        SVector::repeat(j.fuzzy_e_range_rad),
                        SVector::repeat(j.fuzzy_ed_range_rad_s),
                    ),
                    rows,
                    ik,
                )?
                .with_gravity_compensation(nominal_model(sc, chain)?),
            )
        }
        InnerLoopSpec::Dbic(imp, gains) => {
            // the target impedance of the scenario on the compliant axes; elsewhere
            // the error dynamics of `[dbic]` (ë + K1 ė + K2 e = F/M)
            let rot = crate::scenario::DBIC_ROT_INERTIA_KG_M2;
            let m = Vector6::new(
                imp.mass_kg[0],
                imp.mass_kg[1],
                imp.mass_kg[2],
                rot,
                rot,
                rot,
            );
            let (mut b, mut k) = ([0.0; 6], [0.0; 6]);
            for i in 0..6 {
                let compliant = i < 3 && imp.active[i];
                b[i] = if compliant {
                    imp.damping()[i]
                } else {
                    m[i] * gains.k1[i]
                };
                k[i] = if compliant {
                    imp.stiffness_n_m[i]
                } else {
                    m[i] * gains.k2[i]
                };
            }
            // the posture rows: ë + K1 ė + K2 e = 0 at unit mass (no force acts there)
            let m: [f64; 6] = m.into();
            Box::new(DbIc::new(
                DbIcParams::new(
                    rows.pick(&m, 1.0),
                    rows.pick(&b, gains.posture_k1),
                    rows.pick(&k, gains.posture_k2),
                ),
                rows,
                nominal_model(sc, chain)?,
            )?)
        }
    })
}

/// The outer loop `controller.outer` names with `[impedance]` (and
/// `controller.fuzzy_impedance`), at rest.
fn outer_loop<const N: usize>(
    ctx: &ControllerContext<'_, N>,
) -> Result<Box<dyn OuterLoop>, RunError> {
    let sc = ctx.scenario;
    let spec = sc.raw.outer_loop().map_err(invalid_key(sc))?;
    let imp = &sc.raw.impedance;
    let mut params = ImpedanceParams::new(
        stack(&imp.mass_kg.into(), &imp.rot_inertia_kg_m2.into()),
        stack(&imp.damping().into(), &imp.rot_damping_nm_s_rad.into()),
        stack(&imp.stiffness_n_m.into(), &imp.rot_stiffness_nm_rad.into()),
    );
    let (a, ra) = (imp.active, imp.rot_active);
    params.active = [a[0], a[1], a[2], ra[0], ra[1], ra[2]];
    let mut outer = ImpedanceOuterLoop::new(params, ctx.period_s)?;
    if let OuterLoopSpec::ForceTracking { .. } = spec {
        // the desired force acts along the planned normal, the task frame's z
        outer = outer.with_force_tracking();
    }
    if spec.fuzzy() {
        outer = outer.with_regulator(FuzzyImpedanceRegulator::new(
            FuzzyImpedanceParams::new(
                params,
                Vector6::repeat(FUZZY_E_RANGE_M),
                Vector6::repeat(FUZZY_ED_RANGE_M_S),
            ),
            ctx.period_s,
        )?);
    }
    Ok(Box::new(outer))
}

/// Something that watches a run tick by tick without changing it: a video
/// recorder or a still camera ([`crate::video`]).
pub trait TickObserver {
    /// Called once per control tick, after the tick's ground truth is
    /// recorded: time `t_s` (s), the plant's MuJoCo state at that time
    /// (read-only: an observer that needs to compute copies it first) and the
    /// true normal force of the table on the tool, N.
    ///
    /// # Errors
    /// Any error stops the run and is returned by [`run_observed`]
    /// (as [`RunError::User`]).
    fn tick(
        &mut self,
        t_s: f64,
        state: &implab_mujoco::Data,
        normal_force_n: f64,
    ) -> Result<(), crate::BoxError>;
}

/// Runs a scenario in a world already built for it.
///
/// # Errors
/// Bad models or parameters (before the loop starts).
pub fn run_in(sc: &Scenario, world: World) -> Result<RunResult, RunError> {
    run_in_with(sc, world, &RunOptions::default(), None)
}

/// Runs a scenario in a world already built for it, with an optional
/// observer called once per control tick (none: the loop of [`run_in`]; the
/// observer is one `Option` test per tick).
///
/// # Errors
/// Bad models or parameters (before the loop starts), or the observer's error.
pub fn run_observed(
    sc: &Scenario,
    world: World,
    observer: Option<&mut dyn TickObserver>,
) -> Result<RunResult, RunError> {
    run_in_with(sc, world, &RunOptions::default(), observer)
}

/// Runs a scenario in a world already built for it, with options and an
/// optional per-tick observer, which sees the full scene's state at every
/// tick (the robot's current pose, the dinnerware where it is, sleeping or
/// not).
///
/// # Errors
/// Bad models or parameters (before the loop starts); writing the streamed
/// trace (naming the file); the observer's error.
pub fn run_in_with(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
    observer: Option<&mut dyn TickObserver>,
) -> Result<RunResult, RunError> {
    run_in_with_loops(sc, world, opts, observer, &mut Builtin, &mut Builtin)
}

/// What a user's inner or outer loop is built from, once per run, before
/// the first tick, for a robot of `N` joints.
#[derive(Debug, Clone, Copy)]
pub struct ControllerContext<'a, const N: usize> {
    /// The scenario being run (its `[controller]`, `[joint]`, … sections are
    /// the user's to read or ignore).
    pub scenario: &'a Scenario,
    /// The controller's kinematic and inertial model from the scenario's URDF,
    /// base link to tool point; the same chain every `update` receives.
    pub chain: &'a Chain<N>,
    /// The task coordinates the loop regulates, one per joint: rows of a
    /// twist `[v; ω]` (0–5: x, y, z, rx, ry, rz, base frame;
    /// `robot.task_axes`), then the posture rows of a redundant arm
    /// (`robot.posture_joints`); the target's velocities and accelerations
    /// are on these rows.
    pub task_rows: TaskRows<N>,
    /// Control period L, s.
    pub period_s: f64,
    /// Joint positions at the start, from the encoders, rad.
    pub q0_rad: SVector<f64, N>,
}

/// Builds a user's inner loop for one run (see [`run_with_inner_loop`]),
/// for whatever joint count the scenario's robot has.
pub trait InnerLoopFactory {
    /// The inner loop of one run.
    ///
    /// # Errors
    /// Whatever stops the loop from being built; the run reports it. The
    /// control crate's errors convert with `?`; another error goes in
    /// [`RunError::user`].
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError>;

    /// Whether this factory builds the loop `controller.inner` names
    /// (only [`Builtin`] says so; keep the default `false`): only for that
    /// loop does the run sample the TDC stability margin and give DB-IC x_d
    /// as its target.
    fn is_builtin(&self) -> bool {
        false
    }
}

/// Builds a user's outer loop for one run (see [`run_with_outer_loop`]),
/// for whatever joint count the scenario's robot has.
pub trait OuterLoopFactory {
    /// The outer loop of one run.
    ///
    /// # Errors
    /// As [`InnerLoopFactory::build`].
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError>;

    /// Whether this factory builds the loop `controller.outer` names (only
    /// [`Builtin`] says so; keep the default `false`): a user's outer loop
    /// cannot run over `dbic`, which takes x_d and no outer loop.
    fn is_builtin(&self) -> bool {
        false
    }
}

/// The inner loop `controller.inner` and the outer loop `controller.outer`
/// name (what `run`, `sweep` and `check` build when no user loop is given).
#[derive(Debug, Clone, Copy, Default)]
pub struct Builtin;

impl InnerLoopFactory for Builtin {
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError> {
        inner_loop(ctx)
    }

    fn is_builtin(&self) -> bool {
        true
    }
}

impl OuterLoopFactory for Builtin {
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError> {
        outer_loop(ctx)
    }

    fn is_builtin(&self) -> bool {
        true
    }
}

/// Runs a scenario with the user's own inner loop in place of the one
/// `controller.inner` names: the same world, plan, sensor, outer loop
/// (`[impedance]`, `controller.outer`, `fuzzy_impedance`) and metrics. The
/// loop receives the reference x_r of the outer loop on the robot's task rows
/// ([`ControllerContext::task_rows`]), the encoders and the measured
/// interaction wrench, and returns joint torques, N·m. The TDC stability
/// margin is not sampled (it belongs to TDC).
///
/// # Errors
/// Bad models or parameters (before the loop starts), or the factory's error.
pub fn run_with_inner_loop<F: InnerLoopFactory>(
    sc: &Scenario,
    make: &mut F,
) -> Result<RunResult, RunError> {
    run_with_loops(sc, make, &mut Builtin)
}

/// Runs a scenario with the user's own outer loop in place of the one
/// `controller.outer` names: the same world, plan, sensor, inner loop and
/// metrics (which judge the run against `[impedance]`, the target it
/// names). The loop receives, every tick, the desired motion x_d, the task
/// frame (with its angular velocity while it turns), the measured tool pose
/// and interaction wrench, and the desired normal force (`controller.f_des_n`
/// with `outer = "force_tracking"` where the plan expects contact, else 0),
/// and returns the reference x_r the inner loop tracks
/// ([`implab_control::OuterInput`]).
///
/// # Errors
/// Bad models or parameters (before the loop starts), the factory's error,
/// or `controller.inner = "dbic"` (it takes x_d, no outer loop).
pub fn run_with_outer_loop<F: OuterLoopFactory>(
    sc: &Scenario,
    make: &mut F,
) -> Result<RunResult, RunError> {
    run_with_loops(sc, &mut Builtin, make)
}

/// Runs a scenario with the inner loop from `inner` and the outer loop from
/// `outer` ([`Builtin`] for either: the one the scenario names); see
/// [`run_with_inner_loop`] and [`run_with_outer_loop`].
///
/// # Errors
/// As those two.
pub fn run_with_loops<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    inner: &mut I,
    outer: &mut O,
) -> Result<RunResult, RunError> {
    run_in_with_loops(
        sc,
        World::load(sc)?,
        &RunOptions::default(),
        None,
        inner,
        outer,
    )
}

/// [`run_in_with`] with the loops from `inner` and `outer` ([`Builtin`] for
/// either: the one the scenario names; see [`run_with_loops`]): what a sweep
/// runs.
///
/// # Errors
/// As [`run_in_with`], or a factory's error.
pub fn run_in_with_loops<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
    observer: Option<&mut dyn TickObserver>,
    inner: &mut I,
    outer: &mut O,
) -> Result<RunResult, RunError> {
    // the run loop compiled for the robot's joint count
    with_joints!(
        world.scene.joints.len(),
        run_joints(sc, world, opts, observer, inner, outer)
    )
}

/// The run loop for a robot of `N` joints.
fn run_joints<const N: usize>(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
    mut observer: Option<&mut dyn TickObserver>,
    make_inner: &mut impl InnerLoopFactory,
    make_outer: &mut impl OuterLoopFactory,
) -> Result<RunResult, RunError> {
    let r = &sc.raw;
    let period = r.sim.control_period_s;
    let rb = &r.robot;

    let urdf = |what| {
        move |source| RunError::Urdf {
            what,
            path: sc.urdf_path.clone(),
            source,
        }
    };
    let chain =
        Chain::<N>::from_urdf_file(&sc.urdf_path, &rb.base, &rb.tool_point).map_err(urdf(""))?;
    let sensor_chain =
        Chain::<N>::from_urdf_file(&sc.urdf_path, &rb.base, &rb.sensor_site).map_err(urdf(""))?;
    // the sensor sits on the last body (the usual case): both frames from one pass
    let same_joints = sensor_chain.joints() == chain.joints();
    let sensor = r.sensor.config(r.seed).map_err(invalid_key(sc))?;
    let physical = r.sensor.mode == SensorMode::Physical;
    let gravity = Vector3::from(world.model.gravity());
    let joints = world.scene.joints.clone();
    let mut plant = Plant::new(world.model.clone(), world.scene, world.spec, period, sensor)?;
    if r.sim.sleep {
        plant.enable_sleep(opts.sleep, world.robot_only)?;
    }
    if let Some(e) = world.elastic {
        plant.set_joint_elasticity(e)?;
    }
    if physical {
        plant.set_wrench_source(WrenchSource::Physical);
    }
    // the tool the controller believes, for a physical reading only (a
    // contacts reading carries no tool load): the scenario's, else its URDF's
    let tool = if physical {
        let urdf_tool =
            implab_control::urdf_tool_inertial(&sc.urdf_path, &rb.sensor_site, &rb.tool_body)
                .map_err(urdf("the tool of "))?;
        Some(ToolCompensation::new(
            r.controller.tool_mass_kg.unwrap_or(urdf_tool.mass_kg),
            r.controller
                .tool_com_m
                .map_or(urdf_tool.com_m, Vector3::from),
        )?)
    } else {
        None
    };
    let mut rezero = r.sensor.rezero_at_s.clone();
    rezero.sort_by(f64::total_cmp);
    let mut rezero = rezero.into_iter().peekable();
    if let Some(q) = &r.robot.start_q_rad {
        let q: [f64; N] = q.as_slice().try_into().expect("validated: one per joint");
        // a start outside the joint limits is bad input, not a divergence
        for (i, (&j, &qi)) in joints.iter().zip(&q).enumerate() {
            if let Some((lo, hi)) = world.model.jnt_range(j) {
                if !(lo..=hi).contains(&qi) {
                    return Err(invalid(
                        sc,
                        format!(
                            "`robot.start_q_rad[{i}]`: {} rad is outside joint {}'s limits \
                             [{lo:.4}, {hi:.4}] rad",
                            crate::limits::num(qi),
                            i + 1
                        ),
                    )
                    .into());
                }
            }
        }
        plant.set_robot_state(&q, &[0.0; N]);
    }

    // the plan: from where the encoders say the tool is, onto the believed table
    let mut first = plant.observe();
    let rows = rb.task_rows::<N>(&first.q_rad);
    if let Some(q) = circle_start(sc, &chain, rows, &SVector::from(first.q_rad))? {
        plant.set_robot_state(&q, &[0.0; N]);
        first = plant.observe();
    }
    let start = chain.fk(&SVector::from(first.q_rad));
    let plan = plan_of(sc, start)?;
    // the task frame at the start (the table's, or the path's first)
    let frame0 = plan.at(0.0).task_frame;
    let turning = plan.frame_turns();

    check_reach(sc, &chain, rows, &SVector::from(first.q_rad), &plan)?;
    let excitation = match &r.excitation {
        Some(e) => Some(e.build(period, frame0).map_err(invalid_key(sc))?),
        None => None,
    };
    if let Some(ex) = &excitation {
        let ex = ex.clone();
        plant.set_hand_force(Some(Box::new(move |t| ex.force_vec_n(t))));
    }
    let mut tdc_margin = crate::metrics::tdc_margin::Tracker::new(sc, &plant)?;

    let ctl = &r.controller;
    // the desired force of a force-tracking scenario (for a user's outer loop too)
    let force_tracking = sc
        .raw
        .outer_loop()
        .map_err(invalid_key(sc))?
        .f_des_n()
        .is_some();
    // DB-IC realises the impedance itself: its target is x_d, not x_r
    let dbic = make_inner.is_builtin() && ctl.inner == InnerLoopKind::Dbic;
    if dbic && !make_outer.is_builtin() {
        return Err(invalid(
            sc,
            "`controller.inner`: dbic realises the [impedance] itself from x_d: \
             it takes no outer loop of its own"
                .into(),
        )
        .into());
    }
    if !make_inner.is_builtin() {
        tdc_margin.disable();
    }
    let ctx = ControllerContext {
        scenario: sc,
        chain: &chain,
        task_rows: rows,
        period_s: period,
        q0_rad: SVector::from(first.q_rad),
    };
    // for DB-IC the outer loop still runs, as the ideal impedance response to
    // the measured force (the x_r its accuracy is judged against)
    let mut outer = make_outer.build(&ctx)?;
    let mut inner = make_inner.build(&ctx)?;

    // checked: 1e308 s must not wrap to 0 ticks; nothing is reserved up
    // front: a long scenario grows its buffers as it goes
    let n_ticks = crate::limits::ticks(plan.duration_s(), period)
        .map_err(|m| invalid(sc, format!("`{}`: {m}", sc.raw.task.section())))?;
    let mut trace = Trace::default();
    let mut tick_times_us = Vec::new();
    // the final window's figures, over the window before the planned last tick
    let mut late = r
        .metrics
        .late_window_s
        .map(|w| metrics::late::LateWindow::new(w, n_ticks.saturating_sub(1) as f64 * period));
    let metrics_cfg = metrics_config(r, frame0);
    let mut stream = if opts.bounded {
        let st = metrics::streaming::Stream::new(&metrics_cfg).map_err(RunError::Spill)?;
        Some((
            st,
            metrics::streaming::CentralDifference::new(period),
            metrics::streaming::TickStats::default(),
        ))
    } else {
        None
    };
    // the samples the frequency response analyses, and the last one
    let frf_window = excitation.as_ref().map(crate::frequency::frf::window_s);
    let mut window = Trace::default();
    let (mut ticks, mut end_s) = (0usize, 0.0);
    let mut writer = match &opts.trace_csv {
        Some(p) => {
            if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
            }
            Some(
                crate::record::TraceWriter::create(p)
                    .map_err(OutputError::io("creating the trace beside", p))?,
            )
        }
        None => None,
    };
    let mut prof = opts.profile.then(LoopProfile::default);
    if prof.is_some() {
        plant.enable_profile();
    }
    let mut divergence = None;

    let wall = Instant::now();
    let mut obs = first;
    for _ in 0..n_ticks {
        let t = obs.t_s;
        // ---- controller: encoders, sensor, own history only
        let tick = Instant::now();
        let q = SVector::<f64, N>::from(obs.q_rad);
        let meas = JointMeasurement {
            q_rad: q,
            qd_rad_s: SVector::from(obs.qd_rad_s),
        };
        let (tcp, ft) = if same_joints {
            chain.fk_and_frame(&q, sensor_chain.tip_offset())
        } else {
            (chain.fk(&q), sensor_chain.fk(&q))
        };
        let r_sensor = ft.rotation.to_rotation_matrix().into_inner();
        // a physical reading carries the tool's weight: remove the believed one
        let reading = match &tool {
            Some(tool) => tool.compensate(&obs.ft.wrench, &r_sensor, &gravity, None),
            None => obs.ft.wrench,
        };
        let f_int = f_int_at_point(
            &reading,
            &r_sensor,
            &ft.translation.vector,
            &tcp.translation.vector,
        );
        let d = plan.at(t);
        let desired = CartesianState {
            pose: Isometry3::from_parts(
                d.p_m.into(),
                nalgebra::UnitQuaternion::from_rotation_matrix(&d.rot),
            ),
            twist: stack(&d.v_m_s, &d.omega_rad_s),
            accel: stack(&d.a_m_s2, &d.alpha_rad_s2),
        };
        // the desired normal force acts only where the plan expects contact
        let f_des = if force_tracking && d.planned_contact {
            ctl.f_des_n
        } else {
            0.0
        };
        let reference = outer.update(&OuterInput {
            desired,
            task_frame: d.task_frame,
            task_frame_omega_rad_s: turning.then_some(d.task_frame_omega_rad_s),
            pose: tcp,
            f_int_base: f_int,
            f_des_n: f_des,
        });
        // an arm that does not regulate every rotation: those rotations are
        // the measured ones, not an error to correct
        let mut regulated = if dbic { desired } else { reference };
        regulated.pose.rotation =
            implab_control::align_free_rotations(&regulated.pose.rotation, &tcp.rotation, &rows);
        let target = TaskTarget::from_cartesian(&regulated, &rows);
        let out = inner.update(&chain, &meas, &target, &f_int);
        let tick_d = tick.elapsed();
        let tick_us = tick_d.as_secs_f64() * 1e6;
        match stream.as_mut() {
            Some((_, _, stats)) => stats.push(tick_d),
            None => tick_times_us.push(tick_us),
        }

        // ---- ground truth, for the record only
        let record = prof.is_some().then(Instant::now);
        tdc_margin.sample(&plant);
        let truth = plant.truth();
        let c = &truth.contact;
        let f_true = f_int_at_point(
            &c.wrench_sensor,
            &c.r_sensor,
            &c.sensor_origin_m,
            &truth.tcp_pos_m,
        );
        trace.t_s.push(t);
        trace.p_d_m.push(d.p_m);
        trace.v_d_m_s.push(d.v_m_s);
        trace.a_d_m_s2.push(d.a_m_s2);
        trace.p_r_m.push(reference.pose.translation.vector);
        trace.p_m.push(truth.tcp_pos_m);
        trace.v_m_s.push(truth.tcp_vel_m_s);
        trace
            .rot_err_rad
            .push(implab_control::rot_err(&d.rot, &truth.tcp_rot));
        trace.f_int_true.push(f_true);
        trace.f_int_meas.push(f_int);
        trace.ft_true.push(c.wrench_sensor);
        trace.ft_meas.push(obs.ft.wrench);
        trace.contact_normal_n.push(c.surface_normal_n);
        trace.f_des_n.push(if force_tracking && d.planned_contact {
            ctl.f_des_n
        } else {
            f64::NAN
        });
        trace.dish_force_n.push(c.dish_force_n);
        trace.dish_disp_m.push(truth.dish_disp_m);
        trace.q_rad.push(&obs.q_rad);
        trace.planned_contact.push(d.planned_contact);
        if let (Some(p), Some(t0)) = (prof.as_mut(), record) {
            p.controller_us += tick_us;
            p.recording_us += t0.elapsed().as_secs_f64() * 1e6;
        }
        if let Some(o) = observer.as_deref_mut() {
            o.tick(t, plant.full_state()?, c.surface_normal_n)
                .map_err(RunError::User)?;
        }

        let tau: [f64; N] = out.tau_nm.into();
        let stepped = plant.actuate(&tau);
        let record = prof.is_some().then(Instant::now);
        let (stop, tau_rec) = match stepped {
            Ok(applied) => (false, applied),
            Err(SimError::Diverged { time_s, reason }) => {
                divergence = Some((time_s, reason));
                (true, tau)
            }
            Err(e) => return Err(e.into()),
        };
        trace.tau_nm.push(&tau_rec);
        if let Some(lw) = late.as_mut() {
            lw.push(&metrics::late::LateSample {
                t_s: t,
                p_m: truth.tcp_pos_m,
                p_d_m: d.p_m,
                task_frame: d.task_frame,
                f_n: c.surface_normal_n,
                f_des_n: *trace.f_des_n.last().unwrap_or(&f64::NAN),
                planned_contact: d.planned_contact,
                tau_abs_max_nm: tau_rec.iter().fold(0.0, |m, v| m.max(v.abs())),
            });
        }
        if let Some(w) = writer.as_mut() {
            w.push(&trace, trace.len() - 1)
                .map_err(|source| RunError::Trace {
                    path: w.partial_path().to_owned(),
                    source,
                })?;
        }
        ticks += 1;
        end_s = t;
        if let Some((st, cd, _)) = stream.as_mut() {
            // the trace holds this one tick only
            if let Some(s) = cd.push(sample(&trace, 0)) {
                st.push(&s);
            }
            if let Some((lo, hi)) = frf_window {
                if (lo..=hi).contains(&t) {
                    keep_window_sample(&mut window, &trace, 0);
                }
            }
            trace.clear();
        }
        if let (Some(p), Some(t0)) = (prof.as_mut(), record) {
            p.ticks += 1;
            p.recording_us += t0.elapsed().as_secs_f64() * 1e6;
        }
        if stop {
            break;
        }
        if rezero.peek().is_some_and(|&t_z| t + 0.5 * period >= t_z) {
            rezero.next();
            plant.rezero_sensor();
        }
        obs = plant.observe();
    }
    let wall_s = wall.elapsed().as_secs_f64();
    if let Some(w) = writer {
        w.finish().map_err(|source| RunError::Trace {
            path: opts.trace_csv.clone().unwrap_or_default(),
            source,
        })?;
    }
    if let Some(p) = prof.as_mut() {
        p.wall_us = wall_s * 1e6;
        p.plant = plant.profile().unwrap_or_default();
    }
    let cfg = metrics_cfg;
    let mut metrics = match stream {
        Some((mut st, mut cd, stats)) => {
            if let Some(s) = cd.finish() {
                st.push(&s);
            }
            let mut m = st.finish(divergence.clone());
            (m.ctrl_tick_p50_us, m.ctrl_tick_p99_us) = stats.percentiles();
            if window.is_empty() && ticks > 0 {
                // a run that ended before the window: the analysis says where
                window.t_s.push(end_s);
                window.p_m.push(Vector3::zeros());
                window.p_d_m.push(Vector3::zeros());
                window.f_int_true.push(Vector6::zeros());
            }
            m
        }
        None => {
            trace.a_m_s2 = central_difference(&trace.v_m_s, period);
            metrics::compute(&trace, &cfg, &tick_times_us, divergence.clone())
        }
    };
    metrics.tdc_stability_margin_min = tdc_margin.metric();
    metrics.late = late.map(|l| l.finish(&metrics.force_converge_s));
    if turning {
        // these figures need one fixed task frame (the contract's residual,
        // identification and port energy act on its axes)
        let why = "not defined while the task frame turns with the path (a radial circle): \
                   the figure needs one fixed task frame";
        for m in [
            &mut metrics.imp_resid_rms_n,
            &mut metrics.imp_resid_rel,
            &mut metrics.imp_resid_rel_steady,
            &mut metrics.imp_resid_impact_rms_n,
            &mut metrics.k_id_rel_err,
            &mut metrics.b_id_rel_err,
            &mut metrics.m_id_rel_err,
            &mut metrics.port_energy_min_j,
        ] {
            *m = Metric::nan(why);
        }
    }
    let analysed = if opts.bounded { &window } else { &trace };
    let frf = excitation
        .map(|ex| crate::frequency::frf::apply(analysed, &ex, &cfg, period, &mut metrics));
    Ok(RunResult {
        trace,
        metrics,
        tick_times_us,
        divergence,
        wall_s,
        metrics_config: cfg,
        sleep: plant.sleep_stats(),
        profile: prof,
        trace_csv: opts.trace_csv.clone(),
        frf: frf.flatten(),
        ticks,
        end_s,
    })
}

/// The target impedance and task frame the metrics judge a run against.
fn metrics_config(r: &crate::scenario::RawScenario, task_rot: Rotation3<f64>) -> MetricsConfig {
    let imp = &r.impedance;
    let mut cfg = MetricsConfig::new(
        Vector3::from(imp.mass_kg),
        Vector3::from(imp.damping()),
        Vector3::from(imp.stiffness_n_m),
    );
    cfg.active = imp.active;
    cfg.task_rot = task_rot;
    cfg.pos_band_m = r.metrics.pos_band_m;
    cfg.force_band_n = r.metrics.force_band_n;
    cfg
}

/// Sample `k` of a trace as the streaming metrics take it (its acceleration
/// is filled by [`metrics::streaming::CentralDifference`]).
fn sample(tr: &Trace, k: usize) -> metrics::streaming::Sample {
    metrics::streaming::Sample {
        t_s: tr.t_s[k],
        p_d_m: tr.p_d_m[k],
        v_d_m_s: tr.v_d_m_s[k],
        a_d_m_s2: tr.a_d_m_s2[k],
        p_r_m: tr.p_r_m[k],
        p_m: tr.p_m[k],
        v_m_s: tr.v_m_s[k],
        a_m_s2: Vector3::zeros(),
        f_int_true: tr.f_int_true[k],
        contact_normal_n: tr.contact_normal_n[k],
        f_des_n: tr.f_des_n[k],
        dish_force_n: tr.dish_force_n[k],
        dish_disp_m: tr.dish_disp_m[k],
        planned_contact: tr.planned_contact[k],
    }
}

/// Appends what the frequency response reads of sample `k` (time, position,
/// desired position, true wrench) to `window`.
fn keep_window_sample(window: &mut Trace, tr: &Trace, k: usize) {
    window.t_s.push(tr.t_s[k]);
    window.p_m.push(tr.p_m[k]);
    window.p_d_m.push(tr.p_d_m[k]);
    window.f_int_true.push(tr.f_int_true[k]);
}

/// At most this many samples of a bounded run's streamed trace are read back
/// for its plots (every k-th row: a 4 s run at 1 kHz in full, the default
/// 10 s one every third tick, an hour every 901st), whatever its duration.
pub const PLOT_ROWS: usize = 4_000;

/// Every file [`write_outputs`] writes (the streamed trace and its partial name too).
pub const OUTPUT_FILES: [&str; 13] = [
    "trace.csv",
    "trace.csv.partial",
    "metrics.csv",
    "metrics.json",
    "scenario.toml",
    "position.png",
    "force.png",
    "wrench.png",
    "impedance_error.png",
    "position.svg",
    "force.svg",
    "wrench.svg",
    "impedance_error.svg",
];

/// Writes a run's outputs into `dir`: `trace.csv`, `metrics.csv`,
/// `metrics.json`, the plots `position`, `force`, `wrench` and
/// `impedance_error` as PNG and SVG, and `scenario.toml`: the scenario as
/// this run used it (with a sweep's values and seed).
///
/// The outputs appear together or not at all ([`crate::output::Staged`]):
/// each is written under a temporary name and all are renamed at the end.
/// The copied `scenario.toml` names its model files by absolute paths, so
/// `implab run <dir>/scenario.toml` re-runs it from anywhere.
///
/// # Errors
/// I/O errors naming the file.
pub fn write_outputs(sc: &Scenario, result: &RunResult, dir: &Path) -> Result<(), RunError> {
    let mut set = crate::output::Staged::new(dir)?;
    // a streamed trace is in place already (renamed when the run ended)
    if result.trace_csv.as_deref() != Some(dir.join("trace.csv").as_path()) {
        set.write("trace.csv", |p| {
            crate::record::write_csv_file(&result.trace, p)
        })?;
    }
    set.write("metrics.csv", |p| result.metrics.write_csv(p))?;
    set.write("metrics.json", |p| result.metrics.write_json(p))?;
    let title = &sc.raw.name;
    // a bounded run kept no trace: its plots read the streamed one back
    let read_back;
    let tr = match (
        &result.trace_csv,
        result.trace.is_empty() && result.ticks > 0,
    ) {
        (Some(p), true) => {
            read_back = crate::record::read_csv_file_decimated(p, PLOT_ROWS)
                .map_err(|source| RunError::ReadBack {
                    path: p.clone(),
                    source,
                })?
                .0;
            &read_back
        }
        _ => &result.trace,
    };
    for ext in ["png", "svg"] {
        let name = |n: &str| format!("{n}.{ext}");
        set.write(&name("position"), |p| {
            crate::plot::plot_position(tr, p, title)
        })?;
        set.write(&name("force"), |p| crate::plot::plot_force(tr, p, title))?;
        set.write(&name("wrench"), |p| {
            crate::plot::plot_wrench_true_vs_measured(tr, p, title)
        })?;
        set.write(&name("impedance_error"), |p| {
            crate::plot::plot_impedance_error_with(tr, Some(&result.metrics_config), p, title)
        })?;
    }
    if let Some(frf) = &result.frf {
        crate::frequency::frf::write_outputs(frf, dir, title)?;
    }
    let text = toml::to_string(&rerunnable_doc(sc)).map_err(RunError::Rerunnable)?;
    set.write("scenario.toml", |p| std::fs::write(p, text))?;
    Ok(set.commit()?)
}

/// The scenario document with its model files as absolute paths (a run's
/// copy lives in its output folder, not next to the assets).
pub(crate) fn rerunnable_doc(sc: &Scenario) -> toml::Table {
    let mut doc = sc.doc.clone();
    if let Some(robot) = doc.get_mut("robot").and_then(|s| s.as_table_mut()) {
        for (key, path) in [("mjcf", &sc.scene_path), ("urdf", &sc.urdf_path)] {
            let abs = std::path::absolute(path).unwrap_or_else(|_| path.clone());
            robot.insert(key.into(), toml::Value::String(abs.display().to_string()));
        }
    }
    doc
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Central differences (one-sided at the ends) of a sampled vector signal.
fn central_difference(v: &[Vector3<f64>], dt: f64) -> Vec<Vector3<f64>> {
    let n = v.len();
    (0..n)
        .map(|k| match (k, n) {
            (_, 0 | 1) => Vector3::zeros(),
            (0, _) => (v[1] - v[0]) / dt,
            (k, n) if k == n - 1 => (v[k] - v[k - 1]) / dt,
            (k, _) => (v[k + 1] - v[k - 1]) / (2.0 * dt),
        })
        .collect()
}
