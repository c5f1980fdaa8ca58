//! The sampled-data linear prediction of the rendered impedance of a
//! position-based loop, from the arm's linearisation at the excitation pose.
//!
//! # Why
//! The scalar form for TDC, `Z ≈ Z_d·[1 + ρ(1 − e^{−sL})·s²/(s² + K_v s + K_p)]`,
//! `ρ = M/M̄ − 1`, explains the measured response of a TDC loop (the one-sample
//! time-delay estimate acts as a lag `τ ≈ ρL`, an apparent mass `M_d + B_d τ`). This
//! module computes the same thing without the scalar approximations: the closed loop
//! of the arm (all `n` joints), the controller, the outer impedance filter and the
//! sensor, linearised at the pose where the excitation starts, sampled exactly as the
//! simulation runs it. A measured `Z` that the prediction explains is understood; one
//! that it does not explain has a cause the linear loop does not hold (friction,
//! another nonlinearity, a transient).
//!
//! # The loop, one control period `L` from tick `k` (the order of the run)
//! Every quantity is a small deviation from the pose at rest (`δq`, `δv`, …; `δ` left
//! out below). The hand's force is `h(t)` along the unit direction `a` (base frame) at
//! the tool point; the output is the tool point's displacement `x_k = aᵀ J_p q_k`.
//! 1. **Sensor** ([`SensorModel`]). The wrench `F_int` (base frame, about the tool
//!    point) the controller receives: in `contacts` mode `−[a h(t_k); 0]`; in
//!    `physical` mode the reading of the last physics step (state at `t_k − h`, the
//!    hand's force held at `t_k − h/2`, the tool's inertial load from that step's
//!    acceleration `q̈`): `−[a h(t_k − h/2); 0] + Λ_tool J q̈`, with `Λ_tool` the
//!    spatial inertia of the tool beyond the sensor about the tool point (the tool
//!    compensation removes the static weight; its change with the pose is second
//!    order in free space). Then `latency_samples` samples of delay and the optional
//!    first-order low-pass `y_k = y_{k−1} + α(w_k − y_{k−1})`.
//! 2. **Outer loop** ([`OuterModel`]): the reference of tick `k` is the target
//!    impedance's state `(e_k, ė_k, ë_k)` from the previous step (the filter's one-tick
//!    delay, as in [`implab_control::ImpedanceOuterLoop`]), `x_r = −R e`, `ẋ_r = −R ė`,
//!    `ẍ_r = −R ë` (`R` the task frame); then the filter steps with `Rᵀ F_int`
//!    ([`implab_control::ImpedanceFilter::step`], exact zero-order hold).
//! 3. **Inner loop** ([`InnerModel`]), on the task rows (`e = P x_r − J q`,
//!    `ė = P ẋ_r − J q̇_m`, `P` the task rows' selection, `J` the controller's task
//!    Jacobian, `q̇_m` the measured velocity: the true one, or the encoders' backward
//!    difference `(q_k − q_{k−1})/L`, optionally low-passed):
//!    - TDC, eq. (6): `F_k = M̄_x u_k + F_{k−1} − M̄_x (J q̇_m,k − J q̇_m,k−1)/L − P F_int,k−1
//!      + P F_int,k`, `u = P ẍ_r + K1 ė + K2 e`, `M̄_x = J⁻ᵀ M̄ J⁻¹`;
//!    - TDC-PID, eq. (7): `F_k = M̄_x (K1 e + ė)/L + Σ_{j≤k} M̄_x K2 e_j + P F_int,k − F_ref`
//!      (`F_ref = P F_int,k−1`, or the constant of the first tick);
//!    - joint PID/PD through the IK: `q_r = J⁻¹ P x_r`, `q̇_r = J⁻¹ P ẋ_r`,
//!      `τ = G̃ q + K_p (q_r − q) + K_i L Σ (q_r − q) + K_d (q̇_r − q̇_m)` with `G̃` the
//!      gravity stiffness of the controller's own gravity compensation;
//!
//!    then `τ = Jᵀ F + H q` for the TDC loops, where `H = (∂Jᵀ/∂q) F₀` is the change of
//!    the torque the held task force `F₀` (gravity at rest) makes as the Jacobian turns.
//! 4. **Plant** ([`ArmModel`]): `S` physics steps of `h = L/S` with `τ` held
//!    (zero-order hold over the substeps), each MuJoCo's semi-implicit Euler step with
//!    implicit joint damping: `q̈ = (M + hD)⁻¹(τ + J_pᵀ a h(t + h/2) − D q̇ − G q)`,
//!    `q̇ ← q̇ + h q̈`, `q ← q + h q̇` (`M` the true joint-space inertia with armature,
//!    `D` the joint damping, `G = ∂g/∂q` the true gravity stiffness; the hand's force
//!    held at the step's midpoint, as the plant does).
//!
//! The period is linear in the state `s_k` and the hand's samples
//! `u_k = [h(t_k), h(t_k + h/2), …, h(t_k + L − h/2)]`: `s_{k+1} = A s_k + B u_k`
//! (built by applying the period to unit vectors). For `h(t) = e^{jωt}` the periodic
//! steady state is `s_k = S e^{jωkL}` with `(e^{jωL} I − A) S = B ũ(ω)`,
//! `ũ = [1, e^{jωh/2}, …]`, and the prediction is `Z(jω) = 1/(c S)` (free space: the
//! force from outside is the hand's). The loop must be stable (spectral radius of `A`
//! below 1) for that steady state to exist.
//!
//! Left out (each small or outside a linear model): Coriolis and centrifugal terms
//! (second order at rest), friction (nonlinear: the prediction is of a friction-free
//! arm), encoder quantisation and noise, sensor noise and quantisation, the tool
//! compensation's offset with a pose change within one physics step, the damped
//! inverse near a singularity, elastic joints, the environment (free space only).

use nalgebra::{Complex, DMatrix, DVector, Matrix3, Matrix6, Rotation3, Vector3, Vector6};

use implab_control::{FintFeedforward, ImpedanceFilter};

/// Why a prediction cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PredictError {
    /// The matrices do not fit together (a joint count, a row count).
    #[error("the linear model is inconsistent: {0}")]
    Shape(String),
    /// A matrix the loop inverts is singular.
    #[error("singular {0}")]
    Singular(&'static str),
    /// The sampled-data loop is unstable: no periodic steady state.
    #[error("the linearised loop is unstable (spectral radius {0:.6} ≥ 1)")]
    Unstable(f64),
}

/// The arm's linearisation at the pose (ground truth: analysis, not controller input).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    /// Joint-space inertia `M(q)`, armature included, n×n (kg·m²; kg for prismatic joints).
    pub inertia: DMatrix<f64>,
    /// Viscous damping per joint, n (N·m·s/rad).
    pub damping: DVector<f64>,
    /// Gravity stiffness `G = ∂g/∂q` of the bias torque at rest, n×n (N·m/rad).
    pub gravity_stiffness: DMatrix<f64>,
    /// Geometric Jacobian of the tool point, 6×n, base frame, rows `[v; ω]`.
    pub jacobian: DMatrix<f64>,
    /// Spatial inertia of the tool beyond the sensor about the tool point, base frame,
    /// for the acceleration `[a_p; α]` (kg, kg·m, kg·m²).
    pub tool_inertia: Matrix6<f64>,
    /// Physics timestep `h`, s.
    pub timestep_s: f64,
    /// Physics steps per control period.
    pub substeps: usize,
}

/// What the force/torque sensor adds between the tool and the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// `physical`: the reading of the last physics step, with the tool's inertial load;
    /// otherwise (`contacts`) the hand's force at the tick.
    pub physical: bool,
    /// Delay, whole control periods (the sensor samples at the control rate).
    pub latency_samples: usize,
    /// `α` of the first-order low-pass, if any (`1 − e^{−2π f_c L}`).
    pub lowpass_alpha: Option<f64>,
}

/// The outer loop: the target impedance filter and its task frame.
#[derive(Debug, Clone)]
pub struct OuterModel {
    /// The filter as the controller runs it (parameters, period, axis modes).
    pub filter: ImpedanceFilter,
    /// The task frame in the base frame.
    pub task_rot: Rotation3<f64>,
}

/// The inner loop's law.
#[derive(Debug, Clone, PartialEq)]
pub enum InnerModel {
    /// Time-delay control, eq. (6).
    Tdc {
        /// Diagonal of `M̄` per joint (kg·m²).
        m_bar: DVector<f64>,
        /// `K1` per task row, 1/s.
        k1: DVector<f64>,
        /// `K2` per task row, 1/s².
        k2: DVector<f64>,
    },
    /// The PID form of TDC, eq. (7).
    TdcPid {
        /// Diagonal of `M̄` per joint (kg·m²).
        m_bar: DVector<f64>,
        /// `K1` per task row, 1/s.
        k1: DVector<f64>,
        /// `K2` per task row, 1/s².
        k2: DVector<f64>,
        /// How the interaction force is fed forward.
        feedforward: FintFeedforward,
    },
    /// Joint PID (or PD without `ki`) through the inverse kinematics, with gravity
    /// compensation.
    Joint {
        /// Proportional gains, N·m/rad.
        kp: DVector<f64>,
        /// Integral gains, N·m/(rad·s) (`None`: a PD).
        ki: Option<DVector<f64>>,
        /// Derivative gains, N·m·s/rad.
        kd: DVector<f64>,
        /// Gravity stiffness `∂g̃/∂q` of the controller's gravity compensation, n×n (N·m/rad).
        gravity_comp_stiffness: DMatrix<f64>,
    },
}

/// The controller's side of the linear loop.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerModel {
    /// The law.
    pub inner: InnerModel,
    /// The controller's task Jacobian at the pose, n×n (rows of its own chain's
    /// Jacobian, posture rows unit rows).
    pub task_jacobian: DMatrix<f64>,
    /// The task rows of a 6-vector `[x, y, z, rx, ry, rz]`, n×6 (posture rows zero).
    pub select: DMatrix<f64>,
    /// TDC loops: `H = (∂Jᵀ/∂q) F₀`, n×n (N·m/rad); zero for the joint loops.
    pub jacobian_stiffness: DMatrix<f64>,
    /// Control period `L`, s.
    pub period_s: f64,
    /// Per joint: `None` for the true velocity, `Some(α)` for the backward difference
    /// of the readings low-passed with `α` (1: unfiltered).
    pub velocity: Vec<Option<f64>>,
}

/// The whole linear loop.
#[derive(Debug, Clone)]
pub struct LoopModel {
    /// The arm.
    pub arm: ArmModel,
    /// The controller.
    pub controller: ControllerModel,
    /// The outer impedance filter.
    pub outer: OuterModel,
    /// The sensor.
    pub sensor: SensorModel,
    /// Unit direction of the hand's force and of the displacement judged, base frame.
    pub direction: Vector3<f64>,
}

/// Offsets of the parts of the loop's state vector.
#[derive(Debug, Clone, Copy)]
struct Layout {
    n: usize,
    q: usize,
    v: usize,
    /// The physical sensor's raw reading of the last physics step (6).
    raw: usize,
    /// The sensor's delay line, newest first (6 per sample).
    delay: usize,
    latency: usize,
    /// The sensor's low-pass state (6).
    lp: usize,
    /// The filter's `e`, `ė`, `ë` (6 each).
    e: usize,
    /// The previous measured joint positions and the filtered velocity (n each).
    q_prev: usize,
    v_filt: usize,
    /// The inner loop's memories (3 × n).
    mem: usize,
    len: usize,
}

impl Layout {
    fn new(n: usize, latency: usize) -> Self {
        let q = 0;
        let v = n;
        let raw = 2 * n;
        let delay = raw + 6;
        let lp = delay + 6 * latency;
        let e = lp + 6;
        let q_prev = e + 18;
        let v_filt = q_prev + n;
        let mem = v_filt + n;
        Self {
            n,
            q,
            v,
            raw,
            delay,
            latency,
            lp,
            e,
            q_prev,
            v_filt,
            mem,
            len: mem + 3 * n,
        }
    }
}

fn seg(s: &DVector<f64>, at: usize, len: usize) -> DVector<f64> {
    s.rows(at, len).into_owned()
}

fn put(s: &mut DVector<f64>, at: usize, v: &DVector<f64>) {
    s.rows_mut(at, v.len()).copy_from(v);
}

fn v6(s: &DVector<f64>, at: usize) -> Vector6<f64> {
    Vector6::from_fn(|i, _| s[at + i])
}

fn put6(s: &mut DVector<f64>, at: usize, v: &Vector6<f64>) {
    s.rows_mut(at, 6).copy_from(v);
}

/// A 6-vector of the task frame in the base frame (both halves rotated).
fn rotate6(r: &Rotation3<f64>, v: &Vector6<f64>) -> Vector6<f64> {
    let lin = r * v.fixed_rows::<3>(0);
    let ang = r * v.fixed_rows::<3>(3);
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

fn to_dvec(v: &Vector6<f64>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

/// The cross-product matrix `[r]×`.
fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// The spatial inertia about a point `p` of a body of mass `m_kg`, centre of mass `c`
/// and inertia `i_c` about it (all base frame), for the acceleration `[a_p; α]`:
/// `[[m I, −m[r]×], [m[r]×, I_c − m[r]×[r]×]]`, `r = c − p`.
#[must_use]
pub fn spatial_inertia_about(
    m_kg: f64,
    c: &Vector3<f64>,
    i_c: &Matrix3<f64>,
    p: &Vector3<f64>,
) -> Matrix6<f64> {
    let rx = skew(&(c - p));
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * m_kg));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-rx * m_kg));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(rx * m_kg));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(i_c - rx * rx * m_kg));
    out
}

/// Precomputed matrices of one evaluation of the period.
struct Prepared {
    l: Layout,
    m_inv: DMatrix<f64>,
    mh_inv: DMatrix<f64>,
    /// `J_pᵀ a`: the joint torque of a unit hand force.
    hand_torque: DVector<f64>,
    /// `M̄_x` (TDC loops) or `J⁻¹` (joint loops).
    task_mat: DMatrix<f64>,
    j_t: DMatrix<f64>,
}

impl LoopModel {
    /// Checks that the matrices fit together.
    ///
    /// # Errors
    /// [`PredictError::Shape`] naming the first mismatch.
    pub fn validate(&self) -> Result<(), PredictError> {
        let n = self.arm.inertia.nrows();
        let shape = |what: &str, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(PredictError::Shape(format!(
                    "{what} does not fit {n} joints"
                )))
            }
        };
        let a = &self.arm;
        let c = &self.controller;
        shape("the inertia", a.inertia.ncols() == n && n > 0)?;
        shape("the damping", a.damping.len() == n)?;
        shape(
            "the gravity stiffness",
            a.gravity_stiffness.shape() == (n, n),
        )?;
        shape("the Jacobian", a.jacobian.shape() == (6, n))?;
        shape("the task Jacobian", c.task_jacobian.shape() == (n, n))?;
        shape("the task rows", c.select.shape() == (n, 6))?;
        shape(
            "the Jacobian stiffness",
            c.jacobian_stiffness.shape() == (n, n),
        )?;
        shape("the velocity readings", c.velocity.len() == n)?;
        let gains_ok = match &c.inner {
            InnerModel::Tdc { m_bar, k1, k2 } | InnerModel::TdcPid { m_bar, k1, k2, .. } => {
                m_bar.len() == n && k1.len() == n && k2.len() == n
            }
            InnerModel::Joint {
                kp,
                ki,
                kd,
                gravity_comp_stiffness,
            } => {
                kp.len() == n
                    && kd.len() == n
                    && ki.as_ref().map_or(true, |k| k.len() == n)
                    && gravity_comp_stiffness.shape() == (n, n)
            }
        };
        shape("the gains", gains_ok)?;
        if a.substeps == 0
            || a.timestep_s.is_nan()
            || a.timestep_s <= 0.0
            || c.period_s.is_nan()
            || c.period_s <= 0.0
        {
            return Err(PredictError::Shape(
                "the timestep, the substeps and the period must be positive".into(),
            ));
        }
        Ok(())
    }

    fn prepare(&self) -> Result<Prepared, PredictError> {
        self.validate()?;
        let a = &self.arm;
        let n = a.inertia.nrows();
        let l = Layout::new(n, self.sensor.latency_samples);
        let h = a.timestep_s;
        let m_inv = a
            .inertia
            .clone()
            .try_inverse()
            .ok_or(PredictError::Singular("joint-space inertia"))?;
        let mh = &a.inertia + DMatrix::from_diagonal(&(&a.damping * h));
        let mh_inv = mh.try_inverse().ok_or(PredictError::Singular("M + hD"))?;
        let jp = a.jacobian.rows(0, 3);
        let hand_torque = jp.transpose() * DVector::from_column_slice(self.direction.as_slice());
        let c = &self.controller;
        let j_inv = c
            .task_jacobian
            .clone()
            .try_inverse()
            .ok_or(PredictError::Singular("task Jacobian"))?;
        let task_mat = match &c.inner {
            InnerModel::Tdc { m_bar, .. } | InnerModel::TdcPid { m_bar, .. } => {
                j_inv.transpose() * DMatrix::from_diagonal(m_bar) * &j_inv
            }
            InnerModel::Joint { .. } => j_inv,
        };
        Ok(Prepared {
            l,
            m_inv,
            mh_inv,
            hand_torque,
            task_mat,
            j_t: c.task_jacobian.transpose(),
        })
    }

    /// The number of hand samples one period takes: the tick's and one per physics step.
    #[must_use]
    pub fn inputs(&self) -> usize {
        self.arm.substeps + 1
    }

    /// One control period of the linear loop from state `s` with the hand's samples `u`
    /// (see the module docs).
    fn period(&self, p: &Prepared, s: &DVector<f64>, u: &[f64]) -> DVector<f64> {
        let l = &p.l;
        let n = l.n;
        let c = &self.controller;
        let lp_l = c.period_s;
        let mut out = DVector::zeros(l.len);
        let q = seg(s, l.q, n);
        let v = seg(s, l.v, n);
        let dir = Vector6::new(
            self.direction.x,
            self.direction.y,
            self.direction.z,
            0.0,
            0.0,
            0.0,
        );
        // 1. the sensor
        let raw = if self.sensor.physical {
            v6(s, l.raw)
        } else {
            -dir * u[0]
        };
        let delayed = if l.latency == 0 {
            raw
        } else {
            v6(s, l.delay + 6 * (l.latency - 1))
        };
        if l.latency > 0 {
            put6(&mut out, l.delay, &raw);
            for i in 1..l.latency {
                put6(&mut out, l.delay + 6 * i, &v6(s, l.delay + 6 * (i - 1)));
            }
        }
        let f_meas = match self.sensor.lowpass_alpha {
            Some(alpha) => {
                let y = v6(s, l.lp) + (delayed - v6(s, l.lp)) * alpha;
                put6(&mut out, l.lp, &y);
                y
            }
            None => delayed,
        };
        // 2. the outer loop: the reference from the filter's state, then its step
        let r = &self.outer.task_rot;
        let (e, ed, edd) = (v6(s, l.e), v6(s, l.e + 6), v6(s, l.e + 12));
        let x_r = -rotate6(r, &e);
        let v_r = -rotate6(r, &ed);
        let a_r = -rotate6(r, &edd);
        let mut filter = self.outer.filter.clone();
        filter.set_state(&e, &ed);
        let next = filter.step(&rotate6(&r.inverse(), &f_meas));
        put6(&mut out, l.e, &next.e);
        put6(&mut out, l.e + 6, &next.e_dot);
        put6(&mut out, l.e + 12, &next.e_ddot);
        // the measured velocity
        let mut v_meas = v.clone();
        for (i, vel) in c.velocity.iter().enumerate() {
            if let Some(alpha) = vel {
                let d = (q[i] - s[l.q_prev + i]) / lp_l;
                let f = s[l.v_filt + i] + alpha * (d - s[l.v_filt + i]);
                out[l.v_filt + i] = f;
                v_meas[i] = f;
            }
        }
        put(&mut out, l.q_prev, &q);
        // 3. the inner loop
        let sel = |w: &Vector6<f64>| &c.select * to_dvec(w);
        let j = &c.task_jacobian;
        let e_task = sel(&x_r) - j * &q;
        let ed_task = sel(&v_r) - j * &v_meas;
        let fint = sel(&f_meas);
        let mem = |k: usize| seg(s, l.mem + k * n, n);
        let tau = match &c.inner {
            InnerModel::Tdc { k1, k2, .. } => {
                let u_cmd = sel(&a_r) + k1.component_mul(&ed_task) + k2.component_mul(&e_task);
                let xd = j * &v_meas;
                let f = &p.task_mat * u_cmd + mem(0) - &p.task_mat * (&xd - mem(1)) / lp_l - mem(2)
                    + &fint;
                put(&mut out, l.mem, &f);
                put(&mut out, l.mem + n, &xd);
                put(&mut out, l.mem + 2 * n, &fint);
                &p.j_t * f + &c.jacobian_stiffness * &q
            }
            InnerModel::TdcPid {
                k1,
                k2,
                feedforward,
                ..
            } => {
                let integral = mem(0) + &p.task_mat * k2.component_mul(&e_task);
                let pid = &p.task_mat * (k1.component_mul(&e_task) + &ed_task) / lp_l + &integral;
                let f_ref = match feedforward {
                    FintFeedforward::Increment => mem(1),
                    FintFeedforward::SinceStart => DVector::zeros(n),
                };
                let f = pid + &fint - f_ref;
                put(&mut out, l.mem, &integral);
                put(&mut out, l.mem + n, &fint);
                &p.j_t * f + &c.jacobian_stiffness * &q
            }
            InnerModel::Joint {
                kp,
                ki,
                kd,
                gravity_comp_stiffness,
            } => {
                let q_r = &p.task_mat * sel(&x_r);
                let qd_r = &p.task_mat * sel(&v_r);
                let e_q = q_r - &q;
                let mut tau = gravity_comp_stiffness * &q
                    + kp.component_mul(&e_q)
                    + kd.component_mul(&(qd_r - &v_meas));
                if let Some(ki) = ki {
                    let integral = mem(0) + &e_q * lp_l;
                    tau += ki.component_mul(&integral);
                    put(&mut out, l.mem, &integral);
                }
                tau
            }
        };
        // 4. the plant: the substeps with the torque held
        let a = &self.arm;
        let h = a.timestep_s;
        let (mut q, mut v) = (q, v);
        for (k, &hand) in u[1..].iter().enumerate() {
            let num = &tau + &p.hand_torque * hand
                - a.damping.component_mul(&v)
                - &a.gravity_stiffness * &q;
            if self.sensor.physical && k + 1 == a.substeps {
                let qdd = &p.m_inv * &num;
                let acc = &a.jacobian * qdd;
                let acc = Vector6::from_fn(|i, _| acc[i]);
                put6(&mut out, l.raw, &(a.tool_inertia * acc - dir * hand));
            }
            v += &p.mh_inv * num * h;
            q += &v * h;
        }
        put(&mut out, l.q, &q);
        put(&mut out, l.v, &v);
        out
    }

    /// The lifted system of one control period, `s_{k+1} = A s_k + B u_k`.
    ///
    /// # Errors
    /// [`PredictError`] for inconsistent or singular matrices.
    pub fn lifted(&self) -> Result<(DMatrix<f64>, DMatrix<f64>), PredictError> {
        let p = self.prepare()?;
        let ns = p.l.len;
        let nu = self.inputs();
        let zero_u = vec![0.0; nu];
        let mut a = DMatrix::zeros(ns, ns);
        for i in 0..ns {
            let mut s = DVector::zeros(ns);
            s[i] = 1.0;
            a.set_column(i, &self.period(&p, &s, &zero_u));
        }
        let mut b = DMatrix::zeros(ns, nu);
        let zero_s = DVector::zeros(ns);
        for j in 0..nu {
            let mut u = zero_u.clone();
            u[j] = 1.0;
            b.set_column(j, &self.period(&p, &zero_s, &u));
        }
        Ok((a, b))
    }

    /// The output row: the tool point's displacement along the direction.
    fn output(&self, ns: usize) -> DVector<f64> {
        let row = self.arm.jacobian.rows(0, 3).transpose()
            * DVector::from_column_slice(self.direction.as_slice());
        let mut c = DVector::zeros(ns);
        c.rows_mut(0, row.len()).copy_from(&row);
        c
    }

    /// The spectral radius of the lifted loop (below 1: stable), [`spectral_radius`].
    ///
    /// # Errors
    /// [`PredictError`] for inconsistent or singular matrices.
    pub fn spectral_radius(&self) -> Result<f64, PredictError> {
        let (a, _) = self.lifted()?;
        Ok(spectral_radius(&a))
    }

    /// The predicted rendered impedance `Z(jω) = F/X` (N/m) at each frequency `f_hz`.
    ///
    /// # Errors
    /// [`PredictError`] for inconsistent or singular matrices and for an unstable loop.
    pub fn rendered_impedance(&self, f_hz: &[f64]) -> Result<Vec<Complex<f64>>, PredictError> {
        let (a, b) = self.lifted()?;
        let radius = spectral_radius(&a);
        if radius.is_nan() || radius >= 1.0 {
            return Err(PredictError::Unstable(radius));
        }
        let ns = a.nrows();
        let c = self.output(ns);
        let (h, l) = (self.arm.timestep_s, self.controller.period_s);
        let ac = a.map(|x| Complex::new(x, 0.0));
        let bc = b.map(|x| Complex::new(x, 0.0));
        f_hz.iter()
            .map(|&f| {
                let w = 2.0 * std::f64::consts::PI * f;
                let z = Complex::from_polar(1.0, w * l);
                let u = DVector::from_fn(self.inputs(), |j, _| {
                    if j == 0 {
                        Complex::new(1.0, 0.0)
                    } else {
                        Complex::from_polar(1.0, w * h * (j as f64 - 0.5))
                    }
                });
                let lhs = DMatrix::from_diagonal_element(ns, ns, z) - &ac;
                let s = lhs.lu().solve(&(&bc * u)).ok_or(PredictError::Singular(
                    "e^{jωL}I − A (a pole on the unit circle)",
                ))?;
                let x: Complex<f64> = c.iter().zip(s.iter()).map(|(ci, si)| si * *ci).sum();
                Ok(Complex::new(1.0, 0.0) / x)
            })
            .collect()
    }
}

/// Repeated squarings of [`spectral_radius`].
const SQUARINGS: usize = 40;

/// The spectral radius `ρ(A) = lim ‖Aⁿ‖^{1/n}` (Gelfand's formula) from `n = 2^40`
/// by repeated squaring, each power scaled to unit norm (its logarithm kept):
/// `ρ ≈ exp(Σ_i 2^{−i} ln s_i)` with `s_0 = ‖A‖`, `s_{i+1} = ‖B_i²‖`, `B_{i+1} = B_i²/s_{i+1}`.
/// Robust where an eigenvalue iteration may not converge (a defective or badly scaled
/// matrix); a polynomial factor `n^k` of a Jordan block is `2^{40k/2^{40}} ≈ 1`.
#[must_use]
pub fn spectral_radius(a: &DMatrix<f64>) -> f64 {
    let s0 = a.norm();
    if s0 == 0.0 || !s0.is_finite() {
        return if s0 == 0.0 { 0.0 } else { f64::INFINITY };
    }
    let mut b = a / s0;
    let mut log = s0.ln();
    let mut weight = 1.0;
    for _ in 0..SQUARINGS {
        let sq = &b * &b;
        let s = sq.norm();
        weight *= 0.5;
        if s == 0.0 {
            return 0.0;
        }
        log += weight * s.ln();
        b = sq / s;
    }
    log.exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use implab_control::ImpedanceParams;

    /// One prismatic joint along z: the arm is a mass `m` (no damping, gravity or tool),
    /// TDC on the z row, the filter on z, a `contacts` sensor without delay.
    fn one_axis(m: f64, m_bar: f64, substeps: usize, l: f64) -> LoopModel {
        let mut jac = DMatrix::zeros(6, 1);
        jac[(2, 0)] = 1.0;
        let mut select = DMatrix::zeros(1, 6);
        select[(0, 2)] = 1.0;
        let mut params = ImpedanceParams::new(
            Vector6::repeat(2.0),
            Vector6::repeat(600.0),
            Vector6::repeat(1000.0),
        );
        params.active = [false, false, true, false, false, false];
        LoopModel {
            arm: ArmModel {
                inertia: DMatrix::from_element(1, 1, m),
                damping: DVector::zeros(1),
                gravity_stiffness: DMatrix::zeros(1, 1),
                jacobian: jac,
                tool_inertia: Matrix6::zeros(),
                timestep_s: l / substeps as f64,
                substeps,
            },
            controller: ControllerModel {
                inner: InnerModel::Tdc {
                    m_bar: DVector::from_element(1, m_bar),
                    k1: DVector::from_element(1, 40.0),
                    k2: DVector::from_element(1, 400.0),
                },
                task_jacobian: DMatrix::from_element(1, 1, 1.0),
                select,
                jacobian_stiffness: DMatrix::zeros(1, 1),
                period_s: l,
                velocity: vec![None],
            },
            outer: OuterModel {
                filter: ImpedanceFilter::new(params, l).unwrap(),
                task_rot: Rotation3::identity(),
            },
            sensor: SensorModel {
                physical: false,
                latency_samples: 0,
                lowpass_alpha: None,
            },
            direction: Vector3::z(),
        }
    }

    /// The closed loop of [`one_axis`] with one substep, solved by hand in the z domain:
    /// plant `(z−1)V = L(F + μH)/m`, `(z−1)X = LzV` (`μ = e^{jωL/2}`, the midpoint
    /// hold); TDC `(1 − z⁻¹)F = m̄U − m̄(1 − z⁻¹)V/L + (1 − z⁻¹)F_int`, `F_int = −H`;
    /// `U = A_r + K1(V_r − V) + K2(X_r − X)` with the filter's delayed state
    /// `X_r = −E`, `V_r = −Ė`, `A_r = −(z⁻¹F_int − BĖ − KE)/M`, `[E; Ė] = (zI − Φ)⁻¹ΓF_int`.
    fn by_hand(model: &LoopModel, f_hz: f64) -> Complex<f64> {
        let l = model.controller.period_s;
        let m = model.arm.inertia[(0, 0)];
        let (m_bar, k1, k2) = match &model.controller.inner {
            InnerModel::Tdc { m_bar, k1, k2 } => (m_bar[0], k1[0], k2[0]),
            _ => unreachable!(),
        };
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let one = Complex::new(1.0, 0.0);
        let z = Complex::from_polar(1.0, w * l);
        let mu = Complex::from_polar(1.0, w * l / 2.0);
        // the filter's response to F_int = 1, read from the filter itself (its Φ, Γ)
        let mut f = model.outer.filter.clone();
        f.set_state(&Vector6::zeros(), &Vector6::zeros());
        let g = f.step(&Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0));
        let gamma = (g.e[2], g.e_dot[2]);
        let mut phi = [[0.0; 2]; 2];
        for (col, (e0, ed0)) in [(1.0, 0.0), (0.0, 1.0)].into_iter().enumerate() {
            f.set_state(
                &Vector6::new(0.0, 0.0, e0, 0.0, 0.0, 0.0),
                &Vector6::new(0.0, 0.0, ed0, 0.0, 0.0, 0.0),
            );
            let o = f.step(&Vector6::zeros());
            phi[0][col] = o.e[2];
            phi[1][col] = o.e_dot[2];
        }
        // (zI − Φ)⁻¹ Γ
        let a = z - phi[0][0];
        let b = Complex::new(-phi[0][1], 0.0);
        let c = Complex::new(-phi[1][0], 0.0);
        let d = z - phi[1][1];
        let det = a * d - b * c;
        let e_per_f = (d * gamma.0 - b * gamma.1) / det;
        let ed_per_f = (a * gamma.1 - c * gamma.0) / det;
        let (md, bd, kd) = (2.0, 600.0, 1000.0);
        // per unit H: F_int = −1
        let fint = -one;
        let (e, ed) = (e_per_f * fint, ed_per_f * fint);
        let (xr, vr) = (-e, -ed);
        let ar = -(fint / z - ed * bd - e * kd) / md;
        // unknowns X, V, F: V = (z−1)X/(Lz);  m(z−1)V/L = F + μ;
        // F = m̄U/(1 − z⁻¹) − m̄V/L + F_int, U = ar + k1(vr − V) + k2(xr − X)
        // substitute V = αX, F = βX − μ with α = (z−1)/(Lz), β = mα(z−1)/L
        let alpha = (z - 1.0) / (z * l);
        let beta = alpha * (z - 1.0) * m / l;
        let integ = m_bar / (one - one / z);
        // βX − μ = integ(ar + k1 vr + k2 xr) − integ(k1 α + k2)X − m̄αX/L + F_int
        let rhs = integ * (ar + vr * k1 + xr * k2) + fint + mu;
        let coef = beta + integ * (alpha * k1 + k2) + alpha * m_bar / l;
        let x = rhs / coef;
        one / x
    }

    #[test]
    fn the_matrices_agree_with_the_closed_loop_solved_by_hand() {
        let model = one_axis(8.0, 0.8, 1, 1e-3);
        let f: Vec<f64> = [1.0, 3.0, 10.0, 30.0, 100.0].to_vec();
        let z = model.rendered_impedance(&f).unwrap();
        for (zi, &fi) in z.iter().zip(&f) {
            let want = by_hand(&model, fi);
            assert!(
                (zi - want).norm() < 1e-9 * want.norm(),
                "{fi} Hz: {zi} against {want}"
            );
        }
    }

    fn db_deg(r: Complex<f64>) -> (f64, f64) {
        (20.0 * r.norm().log10(), r.arg().to_degrees())
    }

    fn target(f: f64) -> Complex<f64> {
        let w = 2.0 * std::f64::consts::PI * f;
        Complex::new(1000.0 - 2.0 * w * w, 600.0 * w)
    }

    #[test]
    fn an_exact_inertia_estimate_renders_the_target_as_the_period_vanishes() {
        // ρ = 0 (M̄ = M): the continuous loop renders Z_d exactly; the sampled one
        // differs by terms of first order in L (the filter's held force, the reference
        // acceleration of the previous step): measured at L = 1 ms 0.69 dB / 8.0° at
        // 10 Hz, at L = 0.1 ms 0.070 dB / 0.79°
        let f: Vec<f64> = (1..=30).map(f64::from).collect();
        let worst = |l: f64| {
            let model = one_axis(8.0, 8.0, 2, l);
            model
                .rendered_impedance(&f)
                .unwrap()
                .iter()
                .zip(&f)
                .map(|(z, &fi)| db_deg(z / target(fi)))
                .fold((0.0_f64, 0.0_f64), |(a, b), (d, p)| {
                    (a.max(d.abs()), b.max(p.abs()))
                })
        };
        let (coarse, fine) = (worst(1e-3), worst(1e-4));
        assert!(fine.0 < 0.12 && fine.1 < 1.6, "{fine:?}");
        for (c, f) in [(coarse.0, fine.0), (coarse.1, fine.1)] {
            let order = c / f;
            assert!((7.0..14.0).contains(&order), "{c} / {f} = {order}");
        }
    }

    #[test]
    fn an_underestimated_inertia_follows_the_scalar_formula() {
        // ρ = M/M̄ − 1 = 9 against ρ = 0 at the same period: the continuous
        // form Z(ρ)/Z(0) = 1 + ρ(1 − e^{−sL})s²/(s² + K1 s + K2), to second order in L
        // (measured at 1 ms: 0.094 dB / 0.22° at 10 Hz, 0.71 dB / 2.4° at 30 Hz; at
        // 0.1 ms 0.004 dB / 0.012° at 30 Hz)
        for (l, f_max, db_max, deg_max) in [(1e-3, 10.0, 0.12, 0.3), (1e-4, 30.0, 0.006, 0.02)] {
            let (m0, m9) = (one_axis(8.0, 8.0, 2, l), one_axis(8.0, 0.8, 2, l));
            let f: Vec<f64> = [1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 20.0, 30.0]
                .into_iter()
                .filter(|&fi| fi <= f_max)
                .collect();
            let (z0, z9) = (
                m0.rendered_impedance(&f).unwrap(),
                m9.rendered_impedance(&f).unwrap(),
            );
            for ((a, b), &fi) in z0.iter().zip(&z9).zip(&f) {
                let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * fi);
                let scalar =
                    1.0 + (1.0 - (-s * l).exp()) * s * s * 9.0 / (s * s + s * 40.0 + 400.0);
                let (db, deg) = db_deg(b / a / scalar);
                assert!(
                    db.abs() < db_max && deg.abs() < deg_max,
                    "L {l}, {fi} Hz: {db} dB {deg}°"
                );
            }
        }
        // and the lag is there: at 30 Hz the rendered impedance is twice that of ρ = 0
        let (m0, m9) = (one_axis(8.0, 8.0, 2, 1e-3), one_axis(8.0, 0.8, 2, 1e-3));
        let r =
            m9.rendered_impedance(&[30.0]).unwrap()[0] / m0.rendered_impedance(&[30.0]).unwrap()[0];
        assert!(r.norm() > 1.8, "{r}");
    }

    #[test]
    fn an_unstable_loop_is_refused() {
        // M̄ > 2M violates the TDC condition: the loop diverges
        let model = one_axis(1.0, 2.5, 2, 1e-3);
        assert!(matches!(
            model.rendered_impedance(&[1.0]),
            Err(PredictError::Unstable(_))
        ));
        assert!(model.spectral_radius().unwrap() > 1.0);
    }

    #[test]
    fn the_spectral_radius_is_that_of_the_eigenvalues() {
        // a rotation by 0.3 rad scaled by 0.9, a Jordan block at 0.5 and a nilpotent
        let (c, s) = (0.3_f64.cos(), 0.3_f64.sin());
        let a = DMatrix::from_row_slice(2, 2, &[0.9 * c, -0.9 * s, 0.9 * s, 0.9 * c]);
        assert!((spectral_radius(&a) - 0.9).abs() < 1e-9);
        let j = DMatrix::from_row_slice(2, 2, &[0.5, 100.0, 0.0, 0.5]);
        assert!(
            (spectral_radius(&j) - 0.5).abs() < 1e-9,
            "{}",
            spectral_radius(&j)
        );
        let n = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert_eq!(spectral_radius(&n), 0.0);
        let u = DMatrix::from_row_slice(1, 1, &[1.01]);
        assert!((spectral_radius(&u) - 1.01).abs() < 1e-12);
    }

    #[test]
    fn the_spatial_inertia_moves_the_mass_to_the_point() {
        // a point mass 0.1 m above p: a unit angular acceleration about x needs
        // m r² about p and pushes the mass sideways (−y by r)
        let li = spatial_inertia_about(
            2.0,
            &Vector3::new(0.0, 0.0, 0.1),
            &Matrix3::zeros(),
            &Vector3::zeros(),
        );
        let w = li * Vector6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        assert!((w[3] - 2.0 * 0.01).abs() < 1e-12);
        assert!((w[1] + 2.0 * 0.1).abs() < 1e-12, "{w}");
        assert!((li - li.transpose()).norm() < 1e-15);
    }
}
