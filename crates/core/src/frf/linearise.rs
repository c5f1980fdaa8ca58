//! The inputs of the prediction ([`super::predict`]) from a run: the arm's
//! linearisation at the tick the excitation starts (ground truth from MuJoCo, for
//! analysis only), and the controller, filter and sensor of the scenario.
//!
//! [`Capture`] keeps the simulator's model and state of that tick (one clone of an
//! `Arc` and of `qpos`: nothing per tick after it); [`Capture::loop_model`] builds the
//! [`LoopModel`] after the run, on a scratch copy of the state:
//! - `M(q)`: `mj_fullM` of a forward pass at the pose, the robot's dofs (armature
//!   included);
//! - `G = ∂g/∂q`: central differences (step [`FD_STEP_RAD`]) of `qfrc_bias` at rest;
//! - `J_p`: `mj_jacSite` of the tool point;
//! - `Λ_tool`: the bodies of the subtree beyond the sensor (mass, centre of mass and
//!   inertia of each, [`super::predict::spatial_inertia_about`]) about the tool point;
//! - the joint damping (`dof_damping`), the timestep and the physics steps per period;
//! - the controller's task Jacobian and, for TDC, `H = (∂Jᵀ/∂q) F₀` with
//!   `F₀ = J⁻ᵀ g(q)` from its own chain (central differences); for the joint loops
//!   the gravity stiffness of their nominal gravity compensation.

use std::sync::Arc;

use implab_control::{Chain, FintFeedforward, ImpedanceFilter, ImpedanceParams, TaskRows};
use implab_mujoco::{BodyId, Data, Model, SiteId};
use implab_scenario::plan::excitation::Excitation;
use implab_scenario::{InnerLoopSpec, OuterLoopSpec, Scenario, SensorMode};
use implab_sim::Plant;
use nalgebra::{
    DMatrix, DVector, Matrix3, Matrix6, Quaternion, SMatrix, SVector, UnitQuaternion, Vector3,
};

use super::predict::{
    spatial_inertia_about, ArmModel, ControllerModel, InnerModel, LoopModel, OuterModel,
    SensorModel,
};

/// Step of the central differences of the gravity torque and the Jacobian, rad.
pub const FD_STEP_RAD: f64 = 1e-6;

/// The simulator's state at the tick the excitation starts, for the prediction.
#[derive(Debug, Clone)]
pub struct Capture {
    start_s: f64,
    taken: Option<Taken>,
    /// Why no prediction will be made, known before the run.
    refused: Option<String>,
}

#[derive(Debug, Clone)]
struct Taken {
    model: Arc<Model>,
    qpos: Vec<f64>,
    qpos_adr: Vec<usize>,
    dof_adr: Vec<usize>,
    tcp: SiteId,
    tool: BodyId,
    substeps: usize,
    /// Per joint: `None` true velocity, `Some(α)` backward difference low-passed with α.
    velocity: Vec<Option<f64>>,
    elastic: bool,
}

impl Capture {
    /// A capture for the excitation `ex` (none: nothing to capture); `builtin` is
    /// whether the run's loops are the scenario's own (a user's loop has no model).
    #[must_use]
    pub fn new(ex: Option<&Excitation>, builtin: bool) -> Self {
        Self {
            start_s: ex.map_or(f64::INFINITY, |e| e.start_s),
            taken: None,
            refused: (!builtin).then(|| {
                "a user's inner or outer loop: the prediction knows only the built-in loops"
                    .to_owned()
            }),
        }
    }

    /// Takes the plant's state if this is the first tick at or after the start of the
    /// excitation (call once per tick, after `observe`); `period_s` is the control period.
    pub fn sample<const N: usize>(&mut self, plant: &Plant<N>, t_s: f64, period_s: f64) {
        if self.taken.is_some() || t_s + 0.5 * period_s < self.start_s {
            return;
        }
        let d = plant.data();
        let sc = plant.scene();
        let velocity = match plant.encoders() {
            None => vec![None; N],
            Some(e) => e
                .configs()
                .iter()
                .map(|c| {
                    (!c.passes_true_velocity()).then(|| {
                        c.lowpass_cutoff_hz().map_or(1.0, |fc| {
                            -(-2.0 * std::f64::consts::PI * fc * period_s).exp_m1()
                        })
                    })
                })
                .collect(),
        };
        self.taken = Some(Taken {
            model: d.model().clone(),
            qpos: d.qpos().to_vec(),
            qpos_adr: sc.qpos_adr.clone(),
            dof_adr: sc.dof_adr.clone(),
            tcp: sc.tcp,
            tool: sc.tool,
            substeps: plant.substeps(),
            velocity,
            elastic: plant.motor_state().is_some(),
        });
    }

    /// The linear loop of the run at the captured pose.
    ///
    /// # Errors
    /// The reason the prediction cannot be made (a loop it does not model, a sensor
    /// slower than the loop, elastic joints, no tick captured, the simulator's state).
    pub fn loop_model<const N: usize>(
        &self,
        sc: &Scenario,
        chain: &Chain<N>,
        rows: TaskRows<N>,
        ex: &Excitation,
    ) -> Result<LoopModel, String> {
        if let Some(r) = &self.refused {
            return Err(r.clone());
        }
        let t = self
            .taken
            .as_ref()
            .ok_or("the run ended before the excitation started")?;
        if t.elastic {
            return Err("elastic joints: the prediction models rigid joints".into());
        }
        let period = sc.raw.sim.control_period_s;
        let (arm, g_true) = arm_model(t, period)?;
        let q = SVector::<f64, N>::from_fn(|i, _| t.qpos[t.qpos_adr[i]]);
        let controller = controller_model(sc, chain, rows, &q, &g_true, t.velocity.clone())?;
        Ok(LoopModel {
            arm,
            controller,
            outer: outer_model(sc, period, ex)?,
            sensor: sensor_model(sc, period)?,
            direction: ex.direction,
        })
    }
}

/// The arm at the captured pose, and its gravity torque there (N·m).
fn arm_model(t: &Taken, period_s: f64) -> Result<(ArmModel, DVector<f64>), String> {
    let model = &t.model;
    let n = t.dof_adr.len();
    let nv = model.nv();
    let mut d = Data::new(model.clone()).map_err(|e| e.to_string())?;
    let at = |d: &mut Data, dq: Option<(usize, f64)>| {
        d.qpos_mut().copy_from_slice(&t.qpos);
        if let Some((i, h)) = dq {
            d.qpos_mut()[t.qpos_adr[i]] += h;
        }
        d.qvel_mut().fill(0.0);
        d.forward();
        DVector::from_fn(n, |i, _| d.qfrc_bias()[t.dof_adr[i]])
    };
    let mut gravity_stiffness = DMatrix::zeros(n, n);
    for i in 0..n {
        let up = at(&mut d, Some((i, FD_STEP_RAD)));
        let down = at(&mut d, Some((i, -FD_STEP_RAD)));
        gravity_stiffness.set_column(i, &((up - down) / (2.0 * FD_STEP_RAD)));
    }
    let g = at(&mut d, None);
    let mut full = Vec::new();
    d.full_inertia_into(&mut full);
    let inertia = DMatrix::from_fn(n, n, |i, j| full[t.dof_adr[i] * nv + t.dof_adr[j]]);
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    d.jac_site(t.tcp, &mut jacp, &mut jacr);
    let jacobian = DMatrix::from_fn(6, n, |r, c| {
        let src = if r < 3 { &jacp } else { &jacr };
        src[(r % 3) * nv + t.dof_adr[c]]
    });
    let p = Vector3::from(d.site_xpos(t.tcp));
    let mut tool_inertia = Matrix6::zeros();
    for b in model.bodies() {
        if !model.body_in_subtree(b, t.tool) {
            continue;
        }
        let (_, iquat, principal) = model.body_inertial(b);
        let r_body = Matrix3::from_row_slice(&d.xmat(b));
        let r_i = r_body
            * UnitQuaternion::from_quaternion(Quaternion::new(
                iquat[0], iquat[1], iquat[2], iquat[3],
            ))
            .to_rotation_matrix()
            .into_inner();
        let i_c = r_i * Matrix3::from_diagonal(&Vector3::from(principal)) * r_i.transpose();
        tool_inertia +=
            spatial_inertia_about(model.body_mass(b), &Vector3::from(d.xipos(b)), &i_c, &p);
    }
    let damping = DVector::from_fn(n, |i, _| model.dof_damping()[t.dof_adr[i]]);
    let timestep_s = model.timestep();
    if ((timestep_s * t.substeps as f64) - period_s).abs() > 1e-9 * period_s {
        return Err(format!(
            "{} physics steps of {timestep_s} s do not make the control period {period_s} s",
            t.substeps
        ));
    }
    Ok((
        ArmModel {
            inertia,
            damping,
            gravity_stiffness,
            jacobian,
            tool_inertia,
            timestep_s,
            substeps: t.substeps,
        },
        g,
    ))
}

/// Central differences of a vector function of the joints.
fn jacobian_of<const N: usize, const M: usize>(
    q: &SVector<f64, N>,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(M, N);
    for i in 0..N {
        let (mut up, mut down) = (*q, *q);
        up[i] += FD_STEP_RAD;
        down[i] -= FD_STEP_RAD;
        let col = (f(&up) - f(&down)) / (2.0 * FD_STEP_RAD);
        out.set_column(i, &DVector::from_column_slice(col.as_slice()));
    }
    out
}

fn dvec<const N: usize>(v: &SVector<f64, N>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

fn dmat<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

/// The controller's side: the law of the scenario's inner loop at the pose `q`, with
/// the true gravity torque `g_true` there (the force TDC holds).
fn controller_model<const N: usize>(
    sc: &Scenario,
    chain: &Chain<N>,
    rows: TaskRows<N>,
    q: &SVector<f64, N>,
    g_true: &DVector<f64>,
    velocity: Vec<Option<f64>>,
) -> Result<ControllerModel, String> {
    let spec = sc.raw.inner_loop().map_err(|(k, m)| format!("{k}: {m}"))?;
    let task_j = |q: &SVector<f64, N>| rows.jacobian(&chain.jacobian(q));
    let j = task_j(q);
    let j_inv = j
        .try_inverse()
        .ok_or("the task Jacobian is singular at the excitation pose")?;
    let select = DMatrix::from_fn(N, 6, |r, c| rows.select(&nalgebra::Vector6::ith(c, 1.0))[r]);
    let tdc_gains = |t: &implab_scenario::TdcSection| {
        (
            DVector::from_column_slice(&t.m_bar),
            dvec(&rows.pick(&t.k1, t.posture_k1)),
            dvec(&rows.pick(&t.k2, t.posture_k2)),
        )
    };
    // H = (∂Jᵀ/∂q) F₀, F₀ = J⁻ᵀ g: the torque of the held force as the Jacobian turns
    let jacobian_stiffness = || {
        let f0 = j_inv.transpose() * SVector::<f64, N>::from_fn(|i, _| g_true[i]);
        jacobian_of(q, |qq| task_j(qq).transpose() * f0)
    };
    let joint = |j: &implab_scenario::JointSection, integral: bool| -> Result<InnerModel, String> {
        let nominal =
            crate::run::controllers::nominal_model(sc, chain).map_err(|e| e.to_string())?;
        let per = |v: &[f64]| {
            if v.is_empty() {
                DVector::zeros(N)
            } else {
                DVector::from_column_slice(v)
            }
        };
        Ok(InnerModel::Joint {
            kp: per(&j.kp_nm_rad),
            ki: integral.then(|| per(&j.ki_nm_rad_s)),
            kd: per(&j.kd_nm_s_rad),
            gravity_comp_stiffness: jacobian_of(q, |qq| nominal.gravity(qq)),
        })
    };
    let (inner, h) = match spec {
        InnerLoopSpec::Tdc(t) => {
            let (m_bar, k1, k2) = tdc_gains(t);
            (InnerModel::Tdc { m_bar, k1, k2 }, jacobian_stiffness())
        }
        InnerLoopSpec::TdcPid(t) => {
            let (m_bar, k1, k2) = tdc_gains(t);
            (
                InnerModel::TdcPid {
                    m_bar,
                    k1,
                    k2,
                    feedforward: FintFeedforward::default(),
                },
                jacobian_stiffness(),
            )
        }
        InnerLoopSpec::JointPid(j) => (joint(j, true)?, DMatrix::zeros(N, N)),
        InnerLoopSpec::JointPd(j) => (joint(j, false)?, DMatrix::zeros(N, N)),
        InnerLoopSpec::FuzzyPd(_) => {
            return Err("fuzzy_pd: its gains change with the error (not a linear loop)".into())
        }
        InnerLoopSpec::Dbic(..) => {
            return Err("dbic: the prediction models the position-based loops".into())
        }
        InnerLoopSpec::User(name) => {
            return Err(format!(
                "{name}: a user's loop has no linear model (the prediction models the \
                 built-in position-based loops)"
            ))
        }
    };
    Ok(ControllerModel {
        inner,
        task_jacobian: dmat(&j),
        select,
        jacobian_stiffness: h,
        period_s: sc.raw.sim.control_period_s,
        velocity,
    })
}

/// The outer impedance filter as the run builds it.
fn outer_model(sc: &Scenario, period_s: f64, ex: &Excitation) -> Result<OuterModel, String> {
    let spec = sc.raw.outer_loop().map_err(|(k, m)| format!("{k}: {m}"))?;
    if spec.fuzzy() {
        return Err("the fuzzy impedance regulator changes B_d and K_d (not a linear loop)".into());
    }
    if let OuterLoopSpec::User { name, .. } = &spec {
        return Err(format!("{name}: a user's outer loop has no linear model"));
    }
    let imp = &sc.raw.impedance;
    let stack =
        |a: [f64; 3], b: [f64; 3]| nalgebra::Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2]);
    let mut params = ImpedanceParams::new(
        stack(imp.mass_kg, imp.rot_inertia_kg_m2),
        stack(imp.damping(), imp.rot_damping_nm_s_rad),
        stack(imp.stiffness_n_m, imp.rot_stiffness_nm_rad),
    );
    let (a, ra) = (imp.active, imp.rot_active);
    params.active = [a[0], a[1], a[2], ra[0], ra[1], ra[2]];
    let mut filter = ImpedanceFilter::new(params, period_s).map_err(|e| e.to_string())?;
    if let OuterLoopSpec::ForceTracking { .. } = spec {
        let mut modes = [implab_control::AxisMode::Impedance; 6];
        modes[2] = implab_control::AxisMode::ForceTracking;
        filter.set_axis_modes(modes);
    }
    // the task frame the excitation was built in (the run's, at the start)
    Ok(OuterModel {
        filter,
        task_rot: ex.task_rot,
    })
}

/// The sensor between the tool and the controller.
fn sensor_model(sc: &Scenario, period_s: f64) -> Result<SensorModel, String> {
    let s = &sc.raw.sensor;
    let cfg = s
        .config(sc.raw.seed)
        .map_err(|(k, m)| format!("{k}: {m}"))?;
    if (cfg.rate_hz * period_s - 1.0).abs() > 1e-9 {
        return Err(format!(
            "the sensor's rate {} Hz is not the control rate {} Hz",
            cfg.rate_hz,
            1.0 / period_s
        ));
    }
    Ok(SensorModel {
        physical: s.mode == SensorMode::Physical,
        latency_samples: cfg.latency_samples,
        lowpass_alpha: cfg
            .lowpass_cutoff_hz
            .map(|fc| -(-2.0 * std::f64::consts::PI * fc * period_s).exp_m1()),
    })
}
