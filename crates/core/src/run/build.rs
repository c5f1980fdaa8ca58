//! Building a run before its first tick: the plant with its sensor, encoders
//! and start state, the controller's models, the plan, and the loops.

use implab_control::{Chain, InnerLoop, OuterLoop, TaskRows, ToolCompensation};
use implab_scenario::plan::excitation::Excitation;
use implab_scenario::plan::Plan;
use implab_scenario::{InnerLoopKind, Scenario, SensorMode};
use implab_sim::{Observation, Plant, WrenchSource};
use nalgebra::{Rotation3, SVector, Vector3};

use super::controllers::{ControllerContext, InnerLoopFactory, OuterLoopFactory};
use super::error::{invalid, invalid_key, RunError};
use super::plan::{check_reach, circle_start, plan_of};
use super::result::RunOptions;
use super::world::World;
use crate::metrics::tdc_margin::Tracker;

/// Stream of the encoders' noise, apart from the sensor's (which takes the
/// run's seed itself): the same seed never gives the two the same draws.
const ENCODER_STREAM: u64 = 0x656e_636f_6465_7273;

/// The controller's own models of the arm: what it computes its frames and
/// the measured interaction wrench from.
pub(super) struct Models<const N: usize> {
    /// Base link to tool point (URDF).
    pub(super) chain: Chain<N>,
    /// Base link to the sensing frame (URDF).
    pub(super) sensor_chain: Chain<N>,
    /// Whether both chains share their joints (the sensor on the last body):
    /// both frames come from one forward-kinematics pass.
    pub(super) same_joints: bool,
    /// The tool the controller believes, for a physical reading (none: a
    /// contacts reading carries no tool load).
    pub(super) tool: Option<ToolCompensation>,
    /// Gravity, base frame, m/s².
    pub(super) gravity: Vector3<f64>,
}

/// A run ready for its first tick.
pub(super) struct Rig<const N: usize> {
    /// The simulated arm in its environment.
    pub(super) plant: Plant<N>,
    /// The controller's models.
    pub(super) models: Models<N>,
    /// The task rows the inner loop regulates.
    pub(super) rows: TaskRows<N>,
    /// The task's plan from the start pose.
    pub(super) plan: Plan,
    /// The task frame at the start, base frame.
    pub(super) frame0: Rotation3<f64>,
    /// Whether the task frame turns with the path (a radial circle).
    pub(super) turning: bool,
    /// The virtual hand's force, with `[excitation]`.
    pub(super) excitation: Option<Excitation>,
    /// TDC's stability margin along the path (ground truth, metrics only).
    pub(super) tdc_margin: Tracker<N>,
    /// The simulator's state where the excitation starts, for the frequency
    /// response's linear prediction (ground truth, metrics only).
    pub(super) capture: crate::frf::Capture,
    /// The desired normal force where contact is planned, N (none: the outer
    /// loop tracks no force).
    pub(super) f_des_n: Option<f64>,
    /// DB-IC realises the impedance itself: its target is x_d, not x_r.
    pub(super) dbic: bool,
    /// The outer loop.
    pub(super) outer: Box<dyn OuterLoop>,
    /// The inner loop.
    pub(super) inner: Box<dyn InnerLoop<N>>,
    /// The first observation (at the start pose).
    pub(super) first: Observation<N>,
    /// Control ticks of the plan.
    pub(super) n_ticks: usize,
    /// The sensor's re-zero times, s, sorted.
    pub(super) rezero_at_s: Vec<f64>,
}

/// Builds the run of `sc` in `world`: the plant, the controller's models, the
/// start state and plan (checked for reach), the excitation and the loops.
///
/// # Errors
/// A bad model file or value (naming the key), a start outside the limits or
/// out of reach, a factory's error.
pub(super) fn build<const N: usize>(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
    make_inner: &mut impl InnerLoopFactory,
    make_outer: &mut impl OuterLoopFactory,
) -> Result<Rig<N>, RunError> {
    let r = &sc.raw;
    let period = r.sim.control_period_s;
    let models = models::<N>(sc, &world)?;
    let mut plant = plant(sc, world, opts)?;

    // the plan: from where the encoders say the tool is, onto the believed table
    let mut first = plant.observe();
    let rows = r.robot.task_rows::<N>(&first.q_rad);
    if let Some(q) = circle_start(sc, &models.chain, rows, &SVector::from(first.q_rad))? {
        plant.set_robot_state(&q, &[0.0; N]);
        first = plant.observe();
    }
    let start = models.chain.fk(&SVector::from(first.q_rad));
    let plan = plan_of(sc, start)?;
    // the task frame at the start (the table's, or the path's first)
    let frame0 = plan.at(0.0).task_frame;
    check_reach(sc, &models.chain, rows, &SVector::from(first.q_rad), &plan)?;
    let excitation = match &r.excitation {
        Some(e) => Some(e.build(period, frame0).map_err(invalid_key(sc))?),
        None => None,
    };
    let pulses = match &r.perturbation {
        Some(p) => Some(
            p.build(period, plan.duration_s(), frame0)
                .map_err(invalid_key(sc))?,
        ),
        None => None,
    };
    // the virtual hand: the excitation's force and the perturbation's pulses
    match (excitation.clone(), pulses) {
        (None, None) => {}
        (Some(ex), None) => plant.set_hand_force(Some(Box::new(move |t| ex.force_vec_n(t)))),
        (None, Some(p)) => plant.set_hand_force(Some(Box::new(move |t| p.force_vec_n(t)))),
        (Some(ex), Some(p)) => plant.set_hand_force(Some(Box::new(move |t| {
            ex.force_vec_n(t) + p.force_vec_n(t)
        }))),
    }
    let mut tdc_margin = Tracker::new(sc, &plant)?;

    // the desired force of a force-tracking scenario (for a user's outer loop too)
    let f_des_n = r.outer_loop().map_err(invalid_key(sc))?.f_des_n();
    let dbic = make_inner.is_builtin() && r.controller.inner == InnerLoopKind::Dbic;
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
    let builtin = make_inner.is_builtin() && make_outer.is_builtin();
    let capture = crate::frf::Capture::new(excitation.as_ref(), builtin);
    let ctx = ControllerContext {
        scenario: sc,
        chain: &models.chain,
        task_rows: rows,
        period_s: period,
        q0_rad: SVector::from(first.q_rad),
    };
    // for DB-IC the outer loop still runs, as the ideal impedance response to
    // the measured force (the x_r its accuracy is judged against)
    let outer = make_outer.build(&ctx)?;
    let inner = make_inner.build(&ctx)?;

    // checked: 1e308 s must not wrap to 0 ticks
    let n_ticks = implab_scenario::limits::ticks(plan.duration_s(), period)
        .map_err(|m| invalid(sc, format!("`{}`: {m}", r.task.section())))?;
    let mut rezero_at_s = r.sensor.rezero_at_s.clone();
    rezero_at_s.sort_by(f64::total_cmp);
    Ok(Rig {
        plant,
        models,
        rows,
        turning: plan.frame_turns(),
        plan,
        frame0,
        excitation,
        tdc_margin,
        capture,
        f_des_n,
        dbic,
        outer,
        inner,
        first,
        n_ticks,
        rezero_at_s,
    })
}

/// The controller's models from the scenario's URDF.
fn models<const N: usize>(sc: &Scenario, world: &World) -> Result<Models<N>, RunError> {
    let r = &sc.raw;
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
    // the tool the controller believes, for a physical reading only (a
    // contacts reading carries no tool load): the scenario's, else its URDF's
    let tool = if r.sensor.mode == SensorMode::Physical {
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
    Ok(Models {
        same_joints: sensor_chain.joints() == chain.joints(),
        chain,
        sensor_chain,
        tool,
        gravity: Vector3::from(world.model.gravity()),
    })
}

/// The plant of `world` with the scenario's sensor, sleep, elastic joints,
/// encoders and start state.
fn plant<const N: usize>(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
) -> Result<Plant<N>, RunError> {
    let r = &sc.raw;
    let sensor = r.sensor.config(r.seed).map_err(invalid_key(sc))?;
    let joints = world.scene.joints.clone();
    let model = world.model.clone();
    let mut plant = Plant::new(
        model.clone(),
        world.scene,
        world.spec,
        r.sim.control_period_s,
        sensor,
    )?;
    if r.sim.sleep {
        plant.enable_sleep(opts.sleep, world.robot_only)?;
    }
    if let Some(e) = world.elastic {
        plant.set_joint_elasticity(e)?;
    }
    if r.sensor.mode == SensorMode::Physical {
        plant.set_wrench_source(WrenchSource::Physical);
    }
    if let Some(q) = &r.robot.start_q_rad {
        let q: [f64; N] = q.as_slice().try_into().expect("validated: one per joint");
        // a start outside the joint limits is bad input, not a divergence
        for (i, (&j, &qi)) in joints.iter().zip(&q).enumerate() {
            if let Some((lo, hi)) = model.jnt_range(j) {
                if !(lo..=hi).contains(&qi) {
                    return Err(invalid(
                        sc,
                        format!(
                            "`robot.start_q_rad[{i}]`: {} rad is outside joint {}'s limits \
                             [{lo:.4}, {hi:.4}] rad",
                            implab_scenario::num(qi),
                            i + 1
                        ),
                    )
                    .into());
                }
            }
        }
        plant.set_robot_state(&q, &[0.0; N]);
    }
    // ideal encoders read the true joint state (the plant's default)
    if let Some(configs) = r.robot.encoders() {
        let seed = implab_sim::rng::SplitMix64(r.seed ^ ENCODER_STREAM).next_u64();
        plant.set_encoders(&configs, seed)?;
    }
    Ok(plant)
}
