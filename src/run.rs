//! One run of a scenario: build the world, close the 1 kHz loop, record.
//!
//! The controller (impedance outer loop + TDC inner loop, from
//! `implab-control`) sees only the encoder positions and velocities, its own
//! past commands and the sensor reading; the ground truth of the plant goes
//! to the trace for metrics and logs.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use implab_control::{
    CartesianState, Chain, ImpedanceFilter, ImpedanceParams, JointMeasurement, TaskTarget, Tdc,
    TdcParams,
};
use implab_mujoco::Model;
use implab_sim::{
    f_int_at_point, Aft200Config, Plant, SceneSpec, SimError, SurfaceParams, TablePose, TableScene,
    NJ,
};
use nalgebra::{Isometry3, SVector, Vector3, Vector6};

use crate::metrics::{self, Metrics, MetricsConfig};
use crate::scenario::Scenario;
use crate::trace::Trace;
use crate::trajectory::{PressAndWipe, Trajectory};

/// Task rows of the inner loop: full 6-D pose (x, y, z, rx, ry, rz).
const TASK_ROWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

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
}

/// The world of a scenario: the scene model edited with the true table.
pub struct World {
    /// The scene model with the scenario's table pose, stiffness and timestep.
    pub model: Arc<Model>,
    /// Resolved scene ids.
    pub scene: TableScene,
    /// The true table.
    pub spec: SceneSpec,
}

impl World {
    /// Loads the scene of a scenario and applies its table.
    ///
    /// # Errors
    /// MuJoCo load errors (naming the file) and scene errors.
    pub fn build(sc: &Scenario) -> anyhow::Result<Self> {
        let base = Model::from_xml(&sc.scene_path)?;
        let scene = TableScene::resolve(&base)?;
        let t = &sc.raw.table;
        let spec = SceneSpec {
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
        };
        let mut model = base;
        model.set_timestep(sc.raw.sim.timestep_s);
        scene.apply(&mut model, &spec)?;
        Ok(World {
            model: Arc::new(model),
            scene,
            spec,
        })
    }
}

/// The table pose the controller plans on.
fn planned_table(sc: &Scenario) -> TablePose {
    let (t, p) = (&sc.raw.table, &sc.raw.plan);
    TablePose {
        position_m: Vector3::from(p.table_position_m.unwrap_or(t.position_m)),
        rpy_rad: Vector3::from(p.table_rpy_rad.unwrap_or(t.rpy_rad)),
    }
}

fn diag6(lin: [f64; 3], rot: f64) -> Vector6<f64> {
    Vector6::new(lin[0], lin[1], lin[2], rot, rot, rot)
}

/// Runs a scenario to its end (or its divergence).
///
/// # Errors
/// Bad models or parameters (before the loop starts).
pub fn run(sc: &Scenario) -> anyhow::Result<RunResult> {
    let world = World::build(sc)?;
    let r = &sc.raw;
    let period = r.sim.control_period_s;
    let chain = Chain::<NJ>::from_urdf_file(&sc.urdf_path, "base_link", "tcp")
        .with_context(|| format!("reading {}", sc.urdf_path.display()))?;
    let sensor_chain = Chain::<NJ>::from_urdf_file(&sc.urdf_path, "base_link", "ft_sensor")
        .with_context(|| format!("reading {}", sc.urdf_path.display()))?;
    let sensor = Aft200Config {
        rate_hz: r.sensor.rate_hz,
        latency_samples: r.sensor.latency_samples,
    };
    let mut plant = Plant::new(world.model.clone(), world.scene, world.spec, period, sensor)?;
    if let Some(q) = r.robot.start_q_rad {
        plant.set_robot_state(&q, &[0.0; NJ]);
    }

    // the plan: from where the encoders say the tool is, onto the believed table
    let plan = planned_table(sc);
    let first = plant.observe();
    let start = chain.fk(&SVector::from(first.q_rad));
    let tr = &r.trajectory;
    let traj = Trajectory::press_and_wipe(
        start,
        &PressAndWipe {
            surface: plan.isometry(),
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
    );

    let imp = &r.impedance;
    let mut imp_params = ImpedanceParams::new(
        diag6(imp.mass_kg, 1.0),
        diag6(imp.damping_n_s_m, 0.0),
        diag6(imp.stiffness_n_m, 0.0),
    );
    imp_params.active = [
        imp.active[0],
        imp.active[1],
        imp.active[2],
        false,
        false,
        false,
    ];
    let mut filter = ImpedanceFilter::new(imp_params, period)?;
    filter.set_task_frame(plan.rotation());
    let mut tdc = Tdc::new(
        TdcParams::new(
            SVector::from(r.tdc.m_bar),
            SVector::from(r.tdc.k1),
            SVector::from(r.tdc.k2),
            period,
        ),
        TASK_ROWS,
    )?;

    let n_ticks = (traj.duration_s() / period).round() as usize + 1;
    let mut trace = Trace::default();
    reserve(&mut trace, n_ticks);
    let mut tick_times_us = Vec::with_capacity(n_ticks);
    let mut divergence = None;
    let mut dev = filter.step_base(&Vector6::zeros());
    filter.reset();
    dev.e.fill(0.0);
    dev.e_dot.fill(0.0);
    dev.e_ddot.fill(0.0);

    let wall = Instant::now();
    let mut obs = first;
    for _ in 0..n_ticks {
        let t = obs.t_s;
        // ---- controller: encoders, sensor, own history only
        let tick = Instant::now();
        let q = SVector::<f64, NJ>::from(obs.q_rad);
        let meas = JointMeasurement {
            q_rad: q,
            qd_rad_s: SVector::from(obs.qd_rad_s),
        };
        let tcp = chain.fk(&q);
        let ft = sensor_chain.fk(&q);
        let f_int = f_int_at_point(
            &obs.ft.wrench,
            &ft.rotation.to_rotation_matrix().into_inner(),
            &ft.translation.vector,
            &tcp.translation.vector,
        );
        let d = traj.at(t);
        let desired = CartesianState {
            pose: Isometry3::from_parts(
                d.p_m.into(),
                nalgebra::UnitQuaternion::from_rotation_matrix(&d.rot),
            ),
            twist: stack(&d.v_m_s, &d.omega_rad_s),
            accel: stack(&d.a_m_s2, &d.alpha_rad_s2),
        };
        let reference = filter.reference(&desired, &dev);
        let target = TaskTarget::from_cartesian(&reference, &TASK_ROWS);
        let out = tdc.update(&chain, &meas, &target, &f_int);
        dev = filter.step_base(&f_int);
        tick_times_us.push(tick.elapsed().as_secs_f64() * 1e6);

        // ---- ground truth, for the record only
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
        trace.f_des_n.push(f64::NAN);
        trace.dish_force_n.push(c.dish_force_n);
        trace.dish_disp_m.push(truth.dish_disp_m);
        trace.q_rad.push(obs.q_rad.to_vec());
        trace.planned_contact.push(d.planned_contact);

        let tau: [f64; NJ] = out.tau_nm.into();
        match plant.actuate(&tau) {
            Ok(applied) => trace.tau_nm.push(applied.to_vec()),
            Err(SimError::Diverged { time_s, reason }) => {
                trace.tau_nm.push(tau.to_vec());
                divergence = Some((time_s, reason));
                break;
            }
            Err(e) => return Err(e.into()),
        }
        obs = plant.observe();
    }
    let wall_s = wall.elapsed().as_secs_f64();
    trace.a_m_s2 = central_difference(&trace.v_m_s, period);

    let mut cfg = MetricsConfig::new(
        Vector3::from(imp.mass_kg),
        Vector3::from(imp.damping_n_s_m),
        Vector3::from(imp.stiffness_n_m),
    );
    cfg.active = imp.active;
    cfg.task_rot = plan.rotation();
    let metrics = metrics::compute(&trace, &cfg, &tick_times_us, divergence.clone());
    Ok(RunResult {
        trace,
        metrics,
        tick_times_us,
        divergence,
        wall_s,
    })
}

/// Writes a run's outputs into `dir`: `trace.csv`, `metrics.csv`,
/// `metrics.json`, `position.png`, `force.png`, `wrench.png` and a copy of the
/// scenario.
///
/// # Errors
/// I/O errors naming the file.
pub fn write_outputs(sc: &Scenario, result: &RunResult, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let p = dir.join("trace.csv");
    crate::record::write_csv_file(&result.trace, &p)
        .with_context(|| format!("writing {}", p.display()))?;
    let p = dir.join("metrics.csv");
    result
        .metrics
        .write_csv(&p)
        .with_context(|| format!("writing {}", p.display()))?;
    let p = dir.join("metrics.json");
    result
        .metrics
        .write_json(&p)
        .with_context(|| format!("writing {}", p.display()))?;
    let title = &sc.raw.name;
    crate::plot::plot_position(&result.trace, &dir.join("position.png"), title)?;
    crate::plot::plot_force(&result.trace, &dir.join("force.png"), title)?;
    crate::plot::plot_wrench_true_vs_measured(&result.trace, &dir.join("wrench.png"), title)?;
    let p = dir.join("scenario.toml");
    std::fs::copy(&sc.path, &p).with_context(|| format!("writing {}", p.display()))?;
    Ok(())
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

fn reserve(t: &mut Trace, n: usize) {
    t.t_s.reserve(n);
    t.p_d_m.reserve(n);
    t.v_d_m_s.reserve(n);
    t.a_d_m_s2.reserve(n);
    t.p_r_m.reserve(n);
    t.p_m.reserve(n);
    t.v_m_s.reserve(n);
    t.rot_err_rad.reserve(n);
    t.f_int_true.reserve(n);
    t.f_int_meas.reserve(n);
    t.ft_true.reserve(n);
    t.ft_meas.reserve(n);
    t.contact_normal_n.reserve(n);
    t.f_des_n.reserve(n);
    t.dish_force_n.reserve(n);
    t.dish_disp_m.reserve(n);
    t.q_rad.reserve(n);
    t.tau_nm.reserve(n);
    t.planned_contact.reserve(n);
}
