//! TDC and its PID form on an analytic 1-DOF plant.
//!
//! The plant is a prismatic joint along x: a 3 kg mass with viscous and
//! (smoothed) Coulomb friction and a constant gravity-like force, integrated
//! with RK4 at 100 substeps per control period under a zero-order-held force.
//! The controller believes `M̄ = 1 kg` (deliberately wrong).

use implab_control::{
    Chain, FintFeedforward, InnerLoop, JointMeasurement, TaskTarget, Tdc, TdcOutput, TdcParams,
    TdcPid,
};
use nalgebra::{Isometry3, SVector, Translation3, Vector1, Vector6};

const SLIDER_URDF: &str = r#"<robot name="slider">
  <link name="base"/>
  <link name="carriage">
    <inertial><mass value="3"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="x" type="prismatic">
    <parent link="base"/><child link="carriage"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1000" velocity="2"/>
  </joint>
</robot>"#;

/// True plant: `m ẍ = τ − b ẋ − F_c tanh(ẋ/v_s) − m g − F_int(t)`.
struct Plant {
    m: f64,
    b: f64,
    f_c: f64,
    v_s: f64,
    g: f64,
    x: f64,
    v: f64,
}

impl Plant {
    fn new(x0: f64) -> Self {
        Self {
            m: 3.0,
            b: 5.0,
            f_c: 4.0,
            v_s: 1e-3,
            g: 9.81,
            x: x0,
            v: 0.0,
        }
    }

    fn acc(&self, v: f64, tau: f64, f_int: f64) -> f64 {
        (tau - self.b * v - self.f_c * (v / self.v_s).tanh() - self.m * self.g - f_int) / self.m
    }

    /// Advance by `l` with `tau` held; `f_int(t)` evaluated at the substeps.
    fn step(&mut self, tau: f64, t0: f64, l: f64, f_int: &dyn Fn(f64) -> f64) {
        let n = 100;
        let dt = l / f64::from(n);
        for i in 0..n {
            let t = t0 + f64::from(i) * dt;
            let (x, v) = (self.x, self.v);
            let k1 = (v, self.acc(v, tau, f_int(t)));
            let v2 = v + 0.5 * dt * k1.1;
            let k2 = (v2, self.acc(v2, tau, f_int(t + 0.5 * dt)));
            let v3 = v + 0.5 * dt * k2.1;
            let k3 = (v3, self.acc(v3, tau, f_int(t + 0.5 * dt)));
            let v4 = v + dt * k3.1;
            let k4 = (v4, self.acc(v4, tau, f_int(t + dt)));
            self.x = x + dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            self.v = v + dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
    }
}

const AMP: f64 = 0.05;
const W: f64 = 2.0 * std::f64::consts::PI;
const WN: f64 = 20.0;
const X0: f64 = 0.01;
const T_END: f64 = 2.0;

fn reference(t: f64) -> (f64, f64, f64) {
    (
        AMP * (W * t).sin(),
        AMP * W * (W * t).cos(),
        -AMP * W * W * (W * t).sin(),
    )
}

fn params(l: f64) -> TdcParams<1> {
    TdcParams::new(
        Vector1::new(1.0),
        Vector1::new(2.0 * WN),
        Vector1::new(WN * WN),
        l,
    )
}

fn chain() -> Chain<1> {
    Chain::<1>::from_urdf_str(SLIDER_URDF, "base", "carriage").unwrap()
}

fn target(x: f64, v: f64, a: f64) -> TaskTarget<1> {
    TaskTarget {
        x_r: Isometry3::from_parts(Translation3::new(x, 0.0, 0.0), Default::default()),
        v_r: Vector1::new(v),
        a_r: Vector1::new(a),
    }
}

fn meas(x: f64, v: f64) -> JointMeasurement<1> {
    JointMeasurement {
        q_rad: Vector1::new(x),
        qd_rad_s: Vector1::new(v),
    }
}

fn wrench_x(f: f64) -> Vector6<f64> {
    Vector6::new(f, 0.0, 0.0, 0.0, 0.0, 0.0)
}

/// Critically damped solution of `ë + K1 ė + K2 e = 0`, `K1 = 2ωn`, `K2 = ωn²`.
fn ideal_error(e0: f64, ed0: f64, t: f64) -> f64 {
    (e0 + (ed0 + WN * e0) * t) * (-WN * t).exp()
}

/// Run an inner loop in closed loop with true velocities and the analytic
/// reference; return max |e − e_ideal| and the final |e|.
fn closed_loop(ctrl: &mut dyn InnerLoop<1>, l: f64) -> (f64, f64) {
    let chain = chain();
    let mut plant = Plant::new(X0);
    let (xr0, vr0, _) = reference(0.0);
    let (e0, ed0) = (xr0 - X0, vr0);
    let steps = (T_END / l).round() as u32;
    let mut dev: f64 = 0.0;
    let mut last = 0.0;
    for k in 0..steps {
        let t = f64::from(k) * l;
        let (xr, vr, ar) = reference(t);
        let out = ctrl.update(
            &chain,
            &meas(plant.x, plant.v),
            &target(xr, vr, ar),
            &wrench_x(0.0),
        );
        assert!((out.e[0] - (xr - plant.x)).abs() < 1e-15);
        dev = dev.max((out.e[0] - ideal_error(e0, ed0, t)).abs());
        last = out.e[0].abs();
        plant.step(out.tau_nm[0], t, l, &|_| 0.0);
    }
    (dev, last)
}

#[test]
fn tdc_follows_error_dynamics_with_deviation_of_order_l() {
    let mut devs = Vec::new();
    for l in [1e-3, 0.5e-3, 0.25e-3] {
        let mut tdc = Tdc::new(params(l), [0]).unwrap();
        let (dev, last) = closed_loop(&mut tdc, l);
        println!(
            "TDC   L = {:.2} ms: max|e − e_ideal| = {dev:.3e} m, final |e| = {last:.3e} m",
            l * 1e3
        );
        // Much smaller than the initial error (1 cm) and the error without TDE.
        assert!(dev < 2e-3 * (l / 1e-3), "L = {l}: deviation {dev}");
        devs.push(dev);
    }
    for w in devs.windows(2) {
        let ratio = w[1] / w[0];
        println!("TDC   deviation ratio for L/2: {ratio:.3}");
        assert!(
            (0.3..0.7).contains(&ratio),
            "deviation does not scale with L: ratio {ratio}"
        );
    }
}

#[test]
fn tdc_pid_closed_loop_also_follows_error_dynamics() {
    let mut devs = Vec::new();
    for l in [1e-3, 0.5e-3] {
        let mut pid = TdcPid::new(params(l), [0]).unwrap();
        let (dev, _) = closed_loop(&mut pid, l);
        println!(
            "TDC-PID L = {:.2} ms: max|e − e_ideal| = {dev:.3e} m",
            l * 1e3
        );
        assert!(dev < 2e-3 * (l / 1e-3));
        devs.push(dev);
    }
    let ratio = devs[1] / devs[0];
    println!("TDC-PID deviation ratio for L/2: {ratio:.3}");
    assert!((0.3..0.7).contains(&ratio));
}

/// One tick of [`parallel_run`].
struct Row {
    tdc: TdcOutput<1>,
    since: TdcOutput<1>,
    incr: TdcOutput<1>,
    /// `F_int(t−L) − F_int(t_i)` (0 on the first tick).
    df_int: f64,
    /// Reference velocity and acceleration given to the controllers.
    v_r: f64,
    a_r: f64,
}

/// Drive the plant with TDC using *differenced* velocities and a differenced
/// reference (conditions 1–3 of the `tdc` module docs), and feed the same
/// measurements to the PID forms in parallel. Returns, per tick, the TDC
/// output, the PID outputs (SinceStart, Increment) and `F_int(t−L) − F_int(t_i)`.
fn parallel_run(f_int: &dyn Fn(f64) -> f64, differenced: bool) -> Vec<Row> {
    let l = 1e-3;
    let chain = chain();
    let mut tdc = Tdc::new(params(l), [0]).unwrap();
    let mut since = TdcPid::new(params(l), [0])
        .unwrap()
        .with_feedforward(FintFeedforward::SinceStart);
    let mut incr = TdcPid::new(params(l), [0]).unwrap();
    assert_eq!(InnerLoop::name(&incr), "tdc_pid");
    let mut plant = Plant::new(X0);
    let (mut x_prev, mut xr_prev, mut vr_prev) = (plant.x, 0.0, 0.0);
    let mut f_prev = f_int(0.0);
    let f_first = f_int(0.0);
    let mut rows = Vec::new();
    for k in 0..2000 {
        let t = f64::from(k) * l;
        let (xr, vr_true, ar_true) = reference(t);
        let (vr, ar, xd) = if differenced && k > 0 {
            let vr = (xr - xr_prev) / l;
            (vr, (vr - vr_prev) / l, (plant.x - x_prev) / l)
        } else if differenced {
            (vr_true, ar_true, 0.0)
        } else {
            (vr_true, ar_true, plant.v)
        };
        let m = meas(plant.x, xd);
        let tg = target(xr, vr, ar);
        let fi = f_int(t);
        let out = tdc.update(&chain, &m, &tg, &wrench_x(fi));
        let o_since = since.update(&chain, &m, &tg, &wrench_x(fi));
        let o_incr = incr.update(&chain, &m, &tg, &wrench_x(fi));
        rows.push(Row {
            tdc: out,
            since: o_since,
            incr: o_incr,
            df_int: if k == 0 { 0.0 } else { f_prev - f_first },
            v_r: vr,
            a_r: ar,
        });
        x_prev = plant.x;
        xr_prev = xr;
        vr_prev = vr;
        f_prev = fi;
        plant.step(out.tau_nm[0], t, l, f_int);
    }
    rows
}

#[test]
fn tdc_and_pid_form_are_identical_under_the_derived_conditions() {
    // Constant contact force: both PID variants equal TDC.
    let rows = parallel_run(&|_| -7.0, true);
    let scale = rows
        .iter()
        .map(|r| r.tdc.f_task[0].abs())
        .fold(0.0, f64::max);
    let gap_since = rows
        .iter()
        .map(|r| (r.tdc.f_task[0] - r.since.f_task[0]).abs())
        .fold(0.0, f64::max);
    let gap_incr = rows
        .iter()
        .map(|r| (r.tdc.f_task[0] - r.incr.f_task[0]).abs())
        .fold(0.0, f64::max);
    println!("constant F_int: max|F| = {scale:.3} N, gap SinceStart = {gap_since:.3e} N, Increment = {gap_incr:.3e} N");
    assert!(gap_since < 1e-9 * scale && gap_incr < 1e-9 * scale);
    for r in &rows {
        assert!((r.tdc.tau_nm[0] - r.since.tau_nm[0]).abs() < 1e-9 * scale);
        assert!((r.tdc.tde_estimate[0] - r.since.tde_estimate[0]).abs() < 1e-9 * scale);
    }

    // Varying contact force: SinceStart still equals TDC; the paper's Increment
    // form differs by exactly F_int(t−L) − F_int(t_i).
    let rows = parallel_run(
        &|t| -7.0 - 3.0 * (5.0 * t).sin() - if t > 0.8 { 4.0 } else { 0.0 },
        true,
    );
    let scale = rows
        .iter()
        .map(|r| r.tdc.f_task[0].abs())
        .fold(0.0, f64::max);
    let gap_since = rows
        .iter()
        .map(|r| (r.tdc.f_task[0] - r.since.f_task[0]).abs())
        .fold(0.0, f64::max);
    let mut gap_incr: f64 = 0.0;
    for r in &rows {
        let gap = r.tdc.f_task[0] - r.incr.f_task[0];
        gap_incr = gap_incr.max(gap.abs());
        assert!((gap - r.df_int).abs() < 1e-9 * scale);
    }
    println!("varying F_int: gap SinceStart = {gap_since:.3e} N, Increment = {gap_incr:.3} N (= max|F_int(t−L) − F_int(t_i)|)");
    assert!(gap_since < 1e-9 * scale);
    assert!(gap_incr > 1.0);
}

#[test]
fn pid_form_gap_with_true_velocities_matches_the_derived_formula() {
    // Conditions 2–3 violated (analytic reference derivatives, true velocities),
    // condition 1 holds (J = 1). The derivation predicts
    // F_TDC − F_PID = M̄ Σ_{j>i} [(a_r,j − (v_r,j − v_r,j−1)/L) + K1 (ė_j − (e_j − e_{j−1})/L)].
    let l = 1e-3;
    let (m_bar, k1) = (1.0, 2.0 * WN);
    let rows = parallel_run(&|_| 0.0, false);
    let scale = rows
        .iter()
        .map(|r| r.tdc.f_task[0].abs())
        .fold(0.0, f64::max);
    let mut predicted = 0.0;
    let mut gap_max: f64 = 0.0;
    for (k, r) in rows.iter().enumerate().skip(1) {
        let p = &rows[k - 1];
        predicted += m_bar
            * ((r.a_r - (r.v_r - p.v_r) / l)
                + k1 * (r.tdc.e_dot[0] - (r.tdc.e[0] - p.tdc.e[0]) / l));
        let gap = r.tdc.f_task[0] - r.since.f_task[0];
        assert!(
            (gap - predicted).abs() < 1e-8 * scale,
            "tick {k}: gap {gap} vs predicted {predicted}"
        );
        gap_max = gap_max.max(gap.abs());
    }
    // To first order in L the sum is M̄ [K1 (ė_k − ė_i) + (a_r,k − a_r,i)]/2: an O(1)
    // bias (the PID form has a derivative gain smaller by M̄K1/2) that the loop absorbs.
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    let approx =
        m_bar * (k1 * (last.tdc.e_dot[0] - first.tdc.e_dot[0]) + (last.a_r - first.a_r)) / 2.0;
    println!(
        "true velocities: max|F| = {scale:.3} N, max|F_TDC − F_PID| = {gap_max:.3} N, final gap {predicted:.4} N (first-order estimate {approx:.4} N)"
    );
    assert!((predicted - approx).abs() < 0.05 * approx.abs().max(1.0));
    assert!(gap_max > 1e-6 * scale, "unexpectedly identical");
}

/// Both controllers in their own closed loop with true velocities: the
/// trajectories differ only slightly.
#[test]
fn tdc_and_pid_closed_loops_stay_close() {
    let l = 1e-3;
    let chain = chain();
    let mut tdc = Tdc::new(params(l), [0]).unwrap();
    let mut pid = TdcPid::new(params(l), [0]).unwrap();
    let (mut pa, mut pb) = (Plant::new(X0), Plant::new(X0));
    let mut dx: f64 = 0.0;
    for k in 0..2000 {
        let t = f64::from(k) * l;
        let (xr, vr, ar) = reference(t);
        let tg = target(xr, vr, ar);
        let a = tdc.update(&chain, &meas(pa.x, pa.v), &tg, &wrench_x(0.0));
        let b = pid.update(&chain, &meas(pb.x, pb.v), &tg, &wrench_x(0.0));
        pa.step(a.tau_nm[0], t, l, &|_| 0.0);
        pb.step(b.tau_nm[0], t, l, &|_| 0.0);
        dx = dx.max((pa.x - pb.x).abs());
    }
    println!("closed loops, true velocities: max|x_TDC − x_PID| = {dx:.3e} m");
    assert!(dx < 5e-4);
}

#[test]
fn first_tick_uses_initial_torque_and_reset_forgets() {
    let chain = chain();
    let l = 1e-3;
    let gravity = SVector::<f64, 1>::new(3.0 * 9.81);
    let mut tdc = Tdc::new(params(l), [0])
        .unwrap()
        .with_initial_torque(gravity);
    let mut pid = TdcPid::new(params(l), [0])
        .unwrap()
        .with_initial_torque(gravity);
    let tg = target(0.01, 0.0, 0.0);
    let m = meas(0.0, 0.0);
    // F = M̄ (K2 e) + τ₀ with e = 0.01.
    let expected = 1.0 * WN * WN * 0.01 + gravity[0];
    let a = tdc.update(&chain, &m, &tg, &wrench_x(-2.0));
    let b = pid.update(&chain, &m, &tg, &wrench_x(-2.0));
    assert!((a.tau_nm[0] - expected).abs() < 1e-12);
    assert!((b.tau_nm[0] - expected).abs() < 1e-12);
    assert!((a.tde_estimate[0] - (gravity[0] + 2.0)).abs() < 1e-12);
    let _ = tdc.update(&chain, &meas(0.0, 0.5), &tg, &wrench_x(-2.0));
    tdc.reset();
    let again = tdc.update(&chain, &m, &tg, &wrench_x(-2.0));
    assert_eq!(again, a);
}
