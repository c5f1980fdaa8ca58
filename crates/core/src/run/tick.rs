//! The run loop of an N-joint robot: build, tick, finish.

use std::time::Instant;

use implab_control::{
    CartesianState, Chain, JointMeasurement, OuterInput, TaskTarget, ToolCompensation,
};
use implab_sim::{f_int_at_point, Plant, SimError, WrenchSource};
use nalgebra::{Isometry3, Rotation3, SVector, Vector3, Vector6};

use super::controllers::{stack, ControllerContext, InnerLoopFactory, OuterLoopFactory};
use super::error::{invalid, invalid_key, RunError};
use super::observer::TickObserver;
use super::plan::{check_reach, circle_start, plan_of};
use super::result::{LoopProfile, RunOptions, RunResult};
use super::world::World;
use crate::metrics::{self, Metric, MetricsConfig};
use crate::output::OutputError;
use crate::record::Trace;
use implab_scenario::{InnerLoopKind, Scenario, SensorMode};

/// The run loop for a robot of `N` joints.
pub(crate) fn run_joints<const N: usize>(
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
    let n_ticks = implab_scenario::limits::ticks(plan.duration_s(), period)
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
    let frf_window = excitation.as_ref().map(crate::frf::window_s);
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
    let mut sinks = start_sinks(sc, opts)?;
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
        for (s, path) in &mut sinks {
            s.push(&trace, trace.len() - 1)
                .map_err(|source| RunError::Sink {
                    path: path.clone(),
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
    let mut streamed = Vec::new();
    for (s, path) in sinks {
        s.finish().map_err(|source| RunError::Sink {
            path: path.clone(),
            source,
        })?;
        streamed.push(path);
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
    let frf = excitation.map(|ex| crate::frf::apply(analysed, &ex, &cfg, period, &mut metrics));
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
        streamed,
    })
}

/// The sinks of [`RunOptions::sinks`], started (their folders created), each
/// with the file it writes.
fn start_sinks(
    sc: &Scenario,
    opts: &RunOptions,
) -> Result<Vec<(Box<dyn crate::record::TraceSink>, std::path::PathBuf)>, RunError> {
    opts.sinks
        .iter()
        .map(|s| {
            if let Some(dir) = s.path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
            }
            let sink = s
                .maker
                .start(sc, &s.path)
                .map_err(|source| RunError::Sink {
                    path: s.path.clone(),
                    source,
                })?;
            Ok((sink, s.path.clone()))
        })
        .collect()
}

/// The target impedance and task frame the metrics judge a run against.
fn metrics_config(r: &implab_scenario::RawScenario, task_rot: Rotation3<f64>) -> MetricsConfig {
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
