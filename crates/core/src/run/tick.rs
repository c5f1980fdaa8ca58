//! The run loop of an N-joint robot: [`build`](super::build) the rig, tick
//! it to the plan's end (the controller on what the real robot offers, then
//! the ground truth into the [`Recording`]), [`Recording::finish`] the figures.

use std::time::Instant;

use implab_control::{CartesianState, JointMeasurement, OuterInput, TaskTarget, TipKinematics};
use implab_scenario::plan::Desired;
use implab_scenario::Scenario;
use implab_sim::{f_int_at_point, Observation, SimError};
use nalgebra::{Isometry3, SVector, UnitQuaternion, Vector6};

use super::build::{build, Rig};
use super::controllers::{stack, InnerLoopFactory, OuterLoopFactory};
use super::error::RunError;
use super::observer::TickObserver;
use super::recording::{Finish, Recording, TickEnd};
use super::result::{RunOptions, RunResult};
use super::world::World;
use crate::metrics::late::LateSample;

/// The run loop for a robot of `N` joints.
pub(crate) fn run_joints<const N: usize>(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
    mut observer: Option<&mut dyn TickObserver>,
    make_inner: &mut impl InnerLoopFactory,
    make_outer: &mut impl OuterLoopFactory,
) -> Result<RunResult, RunError> {
    let mut rig = build::<N>(sc, world, opts, make_inner, make_outer)?;
    let mut rec = Recording::new(sc, opts, rig.n_ticks, rig.frame0, rig.excitation.as_ref())?;
    if rec.profile.is_some() {
        rig.plant.enable_profile();
    }
    let period = sc.raw.sim.control_period_s;
    let mut rezero = rig.rezero_at_s.clone().into_iter().peekable();
    let wall = Instant::now();
    let mut obs = rig.first;
    for _ in 0..rig.n_ticks {
        let t = obs.t_s;
        let step = control(&mut rig, &obs, &mut rec);
        let late = record_truth(&mut rig, &obs, &step, &mut rec);
        if let Some(o) = observer.as_deref_mut() {
            o.tick(t, rig.plant.full_state()?, late.f_n)
                .map_err(RunError::User)?;
            rec.cold = o.disturbs_next_tick();
        }
        let tau: [f64; N] = step.tau_nm.into();
        let (stop, tau_nm) = match rig.plant.actuate(&tau) {
            Ok(applied) => (false, applied),
            Err(SimError::Diverged { time_s, reason }) => {
                rec.divergence = Some((time_s, reason));
                (true, tau)
            }
            Err(e) => return Err(e.into()),
        };
        rec.end_tick(TickEnd {
            t_s: t,
            tau_nm,
            late,
        })?;
        if stop {
            break;
        }
        if rezero.peek().is_some_and(|&t_z| t + 0.5 * period >= t_z) {
            rezero.next();
            rig.plant.rezero_sensor();
        }
        obs = rig.plant.observe();
    }
    let wall_s = wall.elapsed().as_secs_f64();
    if let Some(p) = rec.profile.as_mut() {
        p.wall_us = wall_s * 1e6;
        p.plant = rig.plant.profile().unwrap_or_default();
    }
    let prediction = rig
        .excitation
        .as_ref()
        .map(|ex| rig.capture.loop_model(sc, &rig.models.chain, rig.rows, ex));
    rec.finish(
        opts,
        Finish {
            tdc_margin: rig.tdc_margin.metric(),
            prediction,
            turning: rig.turning,
            excitation: rig.excitation,
            sleep: rig.plant.sleep_stats(),
            wall_s,
        },
    )
}

/// One controller update and what the record needs of it.
struct Step<const N: usize> {
    /// The plan at this tick.
    desired: Desired,
    /// The outer loop's reference x_r.
    reference: CartesianState,
    /// The interaction wrench as the controller measured it, base frame, at the tool point.
    f_int_meas: Vector6<f64>,
    /// The desired normal force of this tick, N (none: not tracked here).
    f_des_n: Option<f64>,
    /// The torques the inner loop commands, N·m.
    tau_nm: SVector<f64, N>,
}

/// The controller's tick from what the real robot offers: the encoders, the
/// sensor reading and its own history; its wall time goes to the record.
fn control<const N: usize>(rig: &mut Rig<N>, obs: &Observation<N>, rec: &mut Recording) -> Step<N> {
    let tick = Instant::now();
    let m = &rig.models;
    let q = SVector::<f64, N>::from(obs.q_rad);
    let meas = JointMeasurement {
        q_rad: q,
        qd_rad_s: SVector::from(obs.qd_rad_s),
    };
    // one pass of the chain for the tool point (pose and Jacobian, which
    // the inner loop reads too) and, on the same joints, the sensor frame
    let (tip, ft) = if m.same_joints {
        m.chain
            .tip_kinematics_and_frame(&q, m.sensor_chain.tip_offset())
    } else {
        let (pose, jacobian) = m.chain.fk_jacobian(&q);
        (TipKinematics { pose, jacobian }, m.sensor_chain.fk(&q))
    };
    let tcp = tip.pose;
    let r_sensor = ft.rotation.to_rotation_matrix().into_inner();
    // a physical reading carries the tool's weight: remove the believed one
    let reading = match &m.tool {
        Some(tool) => tool.compensate(&obs.ft.wrench, &r_sensor, &m.gravity, None),
        None => obs.ft.wrench,
    };
    let f_int = f_int_at_point(
        &reading,
        &r_sensor,
        &ft.translation.vector,
        &tcp.translation.vector,
    );
    let d = rig.plan.at(obs.t_s);
    let desired = CartesianState {
        pose: Isometry3::from_parts(d.p_m.into(), UnitQuaternion::from_rotation_matrix(&d.rot)),
        twist: stack(&d.v_m_s, &d.omega_rad_s),
        accel: stack(&d.a_m_s2, &d.alpha_rad_s2),
    };
    // the desired normal force acts only where the plan expects contact
    let f_des_n = rig.f_des_n.filter(|_| d.planned_contact);
    let reference = rig.outer.update(&OuterInput {
        desired,
        task_frame: d.task_frame,
        task_frame_omega_rad_s: rig.turning.then_some(d.task_frame_omega_rad_s),
        pose: tcp,
        f_int_base: f_int,
        f_des_n: f_des_n.unwrap_or(0.0),
    });
    // an arm that does not regulate every rotation: those rotations are
    // the measured ones, not an error to correct
    let mut regulated = if rig.dbic { desired } else { reference };
    regulated.pose.rotation =
        implab_control::align_free_rotations(&regulated.pose.rotation, &tcp.rotation, &rig.rows);
    let target = TaskTarget::from_cartesian(&regulated, &rig.rows);
    let out = rig
        .inner
        .update_with_tip(&m.chain, &meas, &tip, &target, &f_int);
    rec.tick_time(tick.elapsed());
    Step {
        desired: d,
        reference,
        f_int_meas: f_int,
        f_des_n,
        tau_nm: out.tau_nm,
    }
}

/// The tick's ground truth, for the record only: into the trace, and the
/// final window's sample (its torque is filled when the plant has stepped).
fn record_truth<const N: usize>(
    rig: &mut Rig<N>,
    obs: &Observation<N>,
    step: &Step<N>,
    rec: &mut Recording,
) -> LateSample {
    let since = rec.clock();
    rig.tdc_margin.sample(&rig.plant);
    rig.capture.sample(&rig.plant, obs.t_s, rec.period_s());
    let truth = rig.plant.truth();
    let c = &truth.contact;
    let d = &step.desired;
    let f_true = f_int_at_point(
        &c.wrench_sensor,
        &c.r_sensor,
        &c.sensor_origin_m,
        &truth.tcp_pos_m,
    );
    let f_des_n = step.f_des_n.unwrap_or(f64::NAN);
    let trace = &mut rec.trace;
    trace.t_s.push(obs.t_s);
    trace.p_d_m.push(d.p_m);
    trace.v_d_m_s.push(d.v_m_s);
    trace.a_d_m_s2.push(d.a_m_s2);
    trace.p_r_m.push(step.reference.pose.translation.vector);
    trace.p_m.push(truth.tcp_pos_m);
    trace.v_m_s.push(truth.tcp_vel_m_s);
    trace
        .rot_err_rad
        .push(implab_control::rot_err(&d.rot, &truth.tcp_rot));
    trace.f_int_true.push(f_true);
    trace.f_int_meas.push(step.f_int_meas);
    trace.ft_true.push(c.wrench_sensor);
    trace.ft_meas.push(obs.ft.wrench);
    trace.contact_normal_n.push(c.surface_normal_n);
    trace.f_des_n.push(f_des_n);
    trace.dish_force_n.push(c.dish_force_n);
    trace.dish_disp_m.push(truth.dish_disp_m);
    trace.q_rad.push(&obs.q_rad);
    trace.planned_contact.push(d.planned_contact);
    rec.recorded(since);
    LateSample {
        t_s: obs.t_s,
        p_m: truth.tcp_pos_m,
        p_d_m: d.p_m,
        task_frame: d.task_frame,
        f_n: c.surface_normal_n,
        f_des_n,
        planned_contact: d.planned_contact,
        tau_abs_max_nm: 0.0,
    }
}
