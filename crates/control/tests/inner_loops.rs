//! Every joint-space / model-based inner loop on analytic plants, against its
//! expected steady state:
//!
//! - a vertical 1-DOF slider (true mass 3 kg, viscous 5 N·s/m, smoothed
//!   Coulomb 4 N, gravity) that the controllers model as 2 kg without friction;
//! - a horizontal double integrator (`m ẍ = u`);
//! - the M1013 (the URDF's nominal dynamics as the truth, with armature and
//!   friction), for the IK and full-pose regulation;
//! - a horizontal planar 3R arm regulating the tool's x and y with its first
//!   joint as a posture row: a redundant arm, whose solution is the 2R arm's
//!   inverse kinematics with that joint at its posture.
//!
//! Expected steady states (`e = q_r − q`, `m̃` the model mass):
//! - PD without gravity compensation: `Kp e = m g`; with it: `Kp e = (m − m̃) g`;
//! - fuzzy PD: `Kp(e, 0)·e = (m − m̃) g` with the tuned `Kp`;
//! - PID with gravity compensation: `e → 0`;
//! - DB-IC pressing a spring at height `s`: `K_d e − F = M_d (m − m̃) g / m̃`
//!   with `e = z_d − z`, `F = −k_e (s − z)`.
//!
//! Plants are integrated by RK4 with 10 substeps per 1 ms control period.

use std::path::PathBuf;

use implab_control::{
    CartesianState, Chain, DbIc, DbIcParams, FuzzyPd, FuzzyPdParams, IkParams, InnerLoop,
    JointMeasurement, JointPd, JointPid, JointPidParams, NominalModel, TaskRow, TaskRows,
    TaskTarget, Tdc, TdcParams,
};
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector1, Vector3, Vector6};

mod common;

const L: f64 = 1e-3;
const G: f64 = 9.81;
const M_TRUE: f64 = 3.0;
const M_MODEL: f64 = 2.0;

fn slider_urdf(axis: &str, mass: f64) -> String {
    format!(
        r#"<robot name="slider"><link name="base"/>
  <link name="carriage"><inertial><mass value="{mass}"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="s" type="prismatic"><parent link="base"/><child link="carriage"/><axis xyz="{axis}"/>
    <limit lower="-1" upper="1" effort="1000" velocity="2"/></joint></robot>"#
    )
}

/// A plant integrated from the "true" nominal dynamics of a chain.
struct Plant<const N: usize> {
    truth: NominalModel<N>,
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
}

impl<const N: usize> Plant<N> {
    /// Advance one control period with `tau` held; `tau_ext(q)` is the torque
    /// the environment adds (−Jᵀ F_int).
    fn step(
        &mut self,
        tau: &SVector<f64, N>,
        tau_ext: &dyn Fn(&SVector<f64, N>) -> SVector<f64, N>,
    ) {
        let sub = 10;
        let dt = L / f64::from(sub);
        let f = |q: &SVector<f64, N>, qd: &SVector<f64, N>| {
            self.truth
                .forward_dynamics(q, qd, &(tau + tau_ext(q)))
                .expect("M positive definite")
        };
        for _ in 0..sub {
            let (q, qd) = (self.q, self.qd);
            let a1 = f(&q, &qd);
            let (q2, v2) = (q + qd * (dt / 2.0), qd + a1 * (dt / 2.0));
            let a2 = f(&q2, &v2);
            let (q3, v3) = (q + v2 * (dt / 2.0), qd + a2 * (dt / 2.0));
            let a3 = f(&q3, &v3);
            let (q4, v4) = (q + v3 * dt, qd + a3 * dt);
            let a4 = f(&q4, &v4);
            self.q = q + (qd + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
            self.qd = qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
        }
    }

    fn meas(&self) -> JointMeasurement<N> {
        JointMeasurement {
            q_rad: self.q,
            qd_rad_s: self.qd,
        }
    }
}

fn vertical_slider() -> (Chain<1>, Plant<1>, NominalModel<1>) {
    let truth_chain =
        Chain::<1>::from_urdf_str(&slider_urdf("0 0 1", M_TRUE), "base", "carriage").unwrap();
    let truth = NominalModel::from_chain(&truth_chain)
        .with_viscous_friction(Vector1::new(5.0))
        .unwrap()
        .with_coulomb_friction(Vector1::new(4.0), 1e-2)
        .unwrap();
    let ctrl_chain =
        Chain::<1>::from_urdf_str(&slider_urdf("0 0 1", M_MODEL), "base", "carriage").unwrap();
    let model = NominalModel::from_chain(&ctrl_chain);
    let plant = Plant {
        truth,
        q: Vector1::new(0.0),
        qd: Vector1::new(0.0),
    };
    (ctrl_chain, plant, model)
}

fn z_target(z: f64) -> TaskTarget<1> {
    TaskTarget::from_cartesian(
        &CartesianState::at_rest(Isometry3::from_parts(
            Translation3::new(0.0, 0.0, z),
            UnitQuaternion::identity(),
        )),
        &[2].into(),
    )
}

/// Run an inner loop on the vertical slider towards z = 0.05 m; final error q_r − q.
fn run_slider(ctrl: &mut dyn InnerLoop<1>, seconds: f64) -> (f64, f64) {
    let (chain, mut plant, _) = vertical_slider();
    let target = z_target(0.05);
    let n = (seconds / L) as usize;
    let mut tau = 0.0;
    for _ in 0..n {
        let out = ctrl.update(&chain, &plant.meas(), &target, &Vector6::zeros());
        tau = out.tau_nm[0];
        plant.step(&out.tau_nm, &|_| Vector1::zeros());
    }
    (0.05 - plant.q[0], tau)
}

const KP: f64 = 4000.0;
const KD: f64 = 150.0;

#[test]
fn joint_pd_steady_error_is_load_over_kp() {
    let (_, _, model) = vertical_slider();
    let mut pd =
        JointPd::new(Vector1::new(KP), Vector1::new(KD), [2], IkParams::default()).unwrap();
    let (e, tau) = run_slider(&mut pd, 3.0);
    println!(
        "PD: e = {e:.6} m (m g/Kp = {:.6}), τ = {tau:.4} N",
        M_TRUE * G / KP
    );
    assert!((e - M_TRUE * G / KP).abs() < 1e-6);
    let mut pdg = pd.clone().with_gravity_compensation(model);
    InnerLoop::reset(&mut pdg);
    let (e, _) = run_slider(&mut pdg, 3.0);
    let expect = (M_TRUE - M_MODEL) * G / KP;
    println!("PD + g̃: e = {e:.6} m (expected {expect:.6})");
    assert!((e - expect).abs() < 1e-6);
}

#[test]
fn joint_pid_with_gravity_compensation_removes_the_error() {
    let (_, _, model) = vertical_slider();
    let params = JointPidParams::new(Vector1::new(KP), Vector1::new(2e4), Vector1::new(KD), L);
    let mut pid = JointPid::new(params, [2], IkParams::default())
        .unwrap()
        .with_gravity_compensation(model);
    let (e, tau) = run_slider(&mut pid, 4.0);
    println!(
        "PID + g̃: e = {e:.3e} m, τ = {tau:.4} N (m g = {:.4})",
        M_TRUE * G
    );
    assert!(e.abs() < 1e-6);
    assert!((tau - M_TRUE * G).abs() < 1e-2);
    // The integral holds exactly the unmodelled load.
    assert!((pid.integral()[0] * 2e4 - (M_TRUE - M_MODEL) * G).abs() < 1e-2);
    // Anti-windup: a clamped integral cannot remove the error, and stays clamped.
    let mut limited = params;
    limited.integral_limit = Vector1::new(5.0);
    let (_, _, model) = vertical_slider();
    let mut pid = JointPid::new(limited, [2], IkParams::default())
        .unwrap()
        .with_gravity_compensation(model);
    let (e, _) = run_slider(&mut pid, 3.0);
    let expect = ((M_TRUE - M_MODEL) * G - 5.0) / KP;
    assert!((e - expect).abs() < 1e-6, "{e} vs {expect}");
}

#[test]
fn fuzzy_pd_settles_where_its_tuned_spring_holds_the_load() {
    let (_, _, model) = vertical_slider();
    let params = FuzzyPdParams::new(
        Vector1::new(KP),
        Vector1::new(KD),
        Vector1::new(0.02),
        Vector1::new(0.2),
    );
    let mut fpd = FuzzyPd::new(params, [2], IkParams::default())
        .unwrap()
        .with_gravity_compensation(model);
    let (e, _) = run_slider(&mut fpd, 3.0);
    // Solve Kp(e, 0)·e = Δm g for e by bisection on the controller's own gains.
    let load = (M_TRUE - M_MODEL) * G;
    let (mut lo, mut hi) = (0.0, 0.02);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        let (kp, _) = fpd.gains(&Vector1::new(mid), &Vector1::new(0.0));
        if kp[0] * mid > load {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // By hand: for 0 ≤ ê = e/E ≤ ⅓ and ė = 0 the rules (ZO,ZO)→PB and
    // (PS,ZO)→PM fire with 1 − 3ê and 3ê, so ΔKp = ΔKp_max (1 − ê) and the
    // equilibrium solves Kp0 (1.3 − 0.3 e/E) e = Δm g (a quadratic).
    let (a, b) = (0.3 * KP / 0.02, 1.3 * KP);
    let hand = (b - (b * b - 4.0 * a * load).sqrt()) / (2.0 * a);
    println!("fuzzy PD + g̃: e = {e:.6e} m, bisection {lo:.6e}, hand {hand:.6e}");
    assert!(hand / 0.02 < 1.0 / 3.0);
    assert!((e - lo).abs() < 1e-8);
    assert!((e - hand).abs() < 1e-8);
}

/// Step response of the double integrator: (final error, overshoot fraction, settle time).
fn double_integrator(ctrl: &mut dyn InnerLoop<1>) -> (f64, f64, f64) {
    let chain = Chain::<1>::from_urdf_str(&slider_urdf("1 0 0", 2.0), "base", "carriage").unwrap();
    let mut plant = Plant {
        truth: NominalModel::from_chain(&chain),
        q: Vector1::new(0.0),
        qd: Vector1::new(0.0),
    };
    let step = 0.1;
    let target = TaskTarget::from_cartesian(
        &CartesianState::at_rest(Isometry3::translation(step, 0.0, 0.0)),
        &[0].into(),
    );
    let (mut peak, mut settle) = (0.0f64, 0.0);
    for k in 0..3000 {
        let out = ctrl.update(&chain, &plant.meas(), &target, &Vector6::zeros());
        plant.step(&out.tau_nm, &|_| Vector1::zeros());
        let x = plant.q[0];
        peak = peak.max(x);
        if (x - step).abs() > 0.02 * step {
            settle = f64::from(k + 1) * L;
        }
    }
    (step - plant.q[0], (peak - step) / step, settle)
}

#[test]
fn pd_pid_fuzzy_pd_and_dbic_reach_the_setpoint_of_a_double_integrator() {
    let kp = Vector1::new(800.0);
    let kd = Vector1::new(40.0);
    let mut pd = JointPd::new(kp, kd, [0], IkParams::default()).unwrap();
    let mut pid = JointPid::new(
        JointPidParams::new(kp, Vector1::new(4000.0), kd, L),
        [0],
        IkParams::default(),
    )
    .unwrap();
    let mut fpd = FuzzyPd::new(
        FuzzyPdParams::new(kp, kd, Vector1::new(0.1), Vector1::new(1.0)),
        [0],
        IkParams::default(),
    )
    .unwrap();
    // DB-IC believing half the true 2 kg mass: the static balance has no
    // load here, so it still settles on x_d.
    let half = Chain::<1>::from_urdf_str(&slider_urdf("1 0 0", 1.0), "base", "carriage").unwrap();
    let mut dbic = DbIc::new(
        DbIcParams::new(Vector1::new(2.0), Vector1::new(56.0), Vector1::new(800.0)),
        [0],
        NominalModel::from_chain(&half),
    )
    .unwrap();
    for (name, ctrl) in [
        ("joint_pd", &mut pd as &mut dyn InnerLoop<1>),
        ("joint_pid", &mut pid),
        ("fuzzy_pd", &mut fpd),
        ("dbic", &mut dbic),
    ] {
        let (e, os, ts) = double_integrator(ctrl);
        println!(
            "{name}: final error {e:.2e} m, overshoot {:.1} %, 2 % settling {ts:.3} s",
            os * 100.0
        );
        assert_eq!(ctrl.name(), name);
        assert!(e.abs() < 1e-5, "{name}: {e}");
        assert!(os < 0.5 && ts < 2.0, "{name}: {os} {ts}");
    }
}

#[test]
fn dbic_realises_the_impedance_and_its_static_error_follows_the_model_error() {
    let k_e = 2e4;
    let surface = 0.0;
    let (m_d, b_d, k_d) = (2.0, 2.0 * (2.0f64 * 1000.0).sqrt(), 1000.0);
    let z_d = -0.02;
    for exact in [true, false] {
        let (chain, mut plant, model) = vertical_slider();
        let model = if exact { plant.truth.clone() } else { model };
        let mut dbic = DbIc::new(
            DbIcParams::new(Vector1::new(m_d), Vector1::new(b_d), Vector1::new(k_d)),
            [2],
            model,
        )
        .unwrap();
        plant.q = Vector1::new(0.03);
        let f_of = |z: f64| {
            if z < surface {
                -k_e * (surface - z)
            } else {
                0.0
            }
        };
        let target = z_target(z_d);
        for _ in 0..4000 {
            let f = f_of(plant.q[0]);
            let out = dbic.update(
                &chain,
                &plant.meas(),
                &target,
                &Vector6::new(0.0, 0.0, f, 0.0, 0.0, 0.0),
            );
            plant.step(&out.tau_nm, &|q| Vector1::new(-f_of(q[0])));
        }
        let z = plant.q[0];
        let f = f_of(z);
        // Static balance K_d (z_d − z) − F = M_d (m − m̃) g / m̃ (0 for the exact model).
        let rhs = if exact {
            0.0
        } else {
            m_d * (M_TRUE - M_MODEL) * G / M_MODEL
        };
        let lhs = k_d * (z_d - z) - f;
        let oracle = -k_d * k_e / (k_d + k_e) * (surface - z_d);
        println!("DB-IC exact={exact}: F = {f:.4} N (oracle {oracle:.4}), K e − F = {lhs:.5} (expected {rhs:.5})");
        assert!((lhs - rhs).abs() < 1e-3, "{lhs} vs {rhs}");
        if exact {
            assert!((f - oracle).abs() < 1e-3 * oracle.abs());
        }
    }
}

fn m1013() -> (Chain<6>, NominalModel<6>) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/m1013.urdf");
    let chain = Chain::<6>::from_urdf_file(&path, "base_link", "tcp").unwrap();
    let truth = NominalModel::from_chain(&chain)
        .with_armature(SVector::from(common::m1013_armature()))
        .unwrap()
        .with_viscous_friction(SVector::from([5.0, 5.0, 3.0, 1.0, 1.0, 1.0]))
        .unwrap();
    (chain, truth)
}

const Q_HOME: [f64; 6] = [
    -0.046016238133,
    0.398170644079,
    1.599612205003,
    0.0,
    1.143809804508,
    -0.046016238133,
];
const ROWS6: [usize; 6] = [0, 1, 2, 3, 4, 5];

#[test]
fn ik_converges_on_the_m1013() {
    let (chain, _) = m1013();
    let ik = implab_control::DlsIk::new(
        IkParams {
            max_iters: 50,
            ..IkParams::default()
        },
        ROWS6,
    )
    .unwrap();
    let q0 = SVector::from(Q_HOME);
    let goal = chain.fk(&(q0 + SVector::from([0.2, -0.15, 0.3, 0.4, -0.3, 0.5])));
    let (q, iters, res) = ik.solve(&chain, &goal, &q0);
    println!("IK: {iters} iterations, residual {res:.2e}");
    assert!(res < 1e-10, "{res}");
    let x = chain.fk(&q);
    assert!((x.translation.vector - goal.translation.vector).norm() < 1e-9);
}

/// Regulate the M1013 from home to a pose 5 cm / 0.1 rad away; returns the final pose error norm.
fn m1013_regulation(ctrl: &mut dyn InnerLoop<6>, seconds: f64) -> f64 {
    let (chain, truth) = m1013();
    let q0 = SVector::from(Q_HOME);
    let mut plant = Plant {
        truth,
        q: q0,
        qd: SVector::zeros(),
    };
    let x0 = chain.fk(&q0);
    let goal = Isometry3::from_parts(
        Translation3::from(x0.translation.vector + Vector3::new(0.05, -0.03, -0.04)),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.0, -0.05)) * x0.rotation,
    );
    let target = TaskTarget::from_cartesian(&CartesianState::at_rest(goal), &ROWS6.into());
    for _ in 0..(seconds / L) as usize {
        let out = ctrl.update(&chain, &plant.meas(), &target, &Vector6::zeros());
        plant.step(&out.tau_nm, &|_| SVector::zeros());
    }
    implab_control::pose_err(&goal, &chain.fk(&plant.q)).norm()
}

#[test]
fn inner_loops_regulate_the_m1013_pose() {
    let (_, truth) = m1013();
    // The controllers believe a 20 % lighter robot without armature or friction.
    let (chain, _) = m1013();
    let believed = NominalModel::from_chain(&chain)
        .with_mass_scale(0.8)
        .unwrap();
    let kp = SVector::from([6000.0, 6000.0, 4000.0, 800.0, 800.0, 500.0]);
    let kd = SVector::from([400.0, 400.0, 250.0, 40.0, 40.0, 25.0]);
    let ki = kp * 5.0;
    let mut pid = JointPid::new(
        JointPidParams::new(kp, ki, kd, L),
        ROWS6,
        IkParams::default(),
    )
    .unwrap()
    .with_gravity_compensation(believed.clone());
    let e = m1013_regulation(&mut pid, 3.0);
    println!("M1013 joint PID + g̃ (0.8 m): |pose error| = {e:.2e}");
    assert!(e < 1e-5);
    let mut fpd = FuzzyPd::new(
        FuzzyPdParams::new(kp, kd, SVector::repeat(0.1), SVector::repeat(1.0)),
        ROWS6,
        IkParams::default(),
    )
    .unwrap()
    .with_gravity_compensation(truth.clone());
    let e = m1013_regulation(&mut fpd, 3.0);
    println!("M1013 fuzzy PD + exact g: |pose error| = {e:.2e}");
    assert!(e < 1e-5);
    let mut dbic = DbIc::new(
        DbIcParams::new(
            SVector::from([2.0, 2.0, 2.0, 0.2, 0.2, 0.2]),
            SVector::from([120.0, 120.0, 120.0, 6.0, 6.0, 6.0]),
            SVector::from([1800.0, 1800.0, 1800.0, 45.0, 45.0, 45.0]),
        ),
        ROWS6,
        truth,
    )
    .unwrap();
    let e = m1013_regulation(&mut dbic, 3.0);
    println!("M1013 DB-IC exact model: |pose error| = {e:.2e}");
    assert!(e < 1e-6);
}

/// A horizontal planar 3R arm (joints about z, links 0.5, 0.4, 0.3 m along x):
/// gravity does no work on it.
fn planar_3r() -> (Chain<3>, NominalModel<3>) {
    let link = |name: &str, m: f64, cx: f64| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="{cx} 0 0"/><mass value="{m}"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#
        )
    };
    let joint = |name: &str, parent: &str, child: &str, x: f64| {
        format!(
            r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="{x} 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="3"/></joint>"#
        )
    };
    let urdf = format!(
        r#"<robot name="planar3"><link name="base"/>{}{}{}<link name="tip"/>{}{}{}<joint name="t" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0.3 0 0"/></joint></robot>"#,
        link("l1", 2.0, 0.25),
        link("l2", 1.5, 0.2),
        link("l3", 1.0, 0.15),
        joint("j1", "base", "l1", 0.0),
        joint("j2", "l1", "l2", 0.5),
        joint("j3", "l2", "l3", 0.4),
    );
    let chain = Chain::<3>::from_urdf_str(&urdf, "base", "tip").unwrap();
    let truth = NominalModel::from_chain(&chain)
        .with_viscous_friction(SVector::repeat(0.5))
        .unwrap();
    (chain, truth)
}

/// The redundant task: the tool's x and y, joint 1 held at `posture` rad.
fn redundant_rows(posture: f64) -> TaskRows<3> {
    TaskRows::from([
        TaskRow::Cartesian(0),
        TaskRow::Cartesian(1),
        TaskRow::Posture {
            joint: 0,
            q_rad: posture,
        },
    ])
}

#[test]
fn redundant_arms_reach_the_goal_with_the_posture_they_are_told() {
    const POSTURE: f64 = 0.4;
    let (chain, truth) = planar_3r();
    let q_start = SVector::from([0.0, 0.8, 0.6]);
    // the solution: joint 1 at its posture, the 2R arm's elbow as it starts
    let q_goal = SVector::from([POSTURE, 0.5, 0.9]);
    let goal = chain.fk(&q_goal);
    let rows = redundant_rows(POSTURE);
    let target = TaskTarget::from_cartesian(&CartesianState::at_rest(goal), &rows);
    assert_eq!(target.v_r, SVector::<f64, 3>::zeros());
    let model = NominalModel::from_chain(&chain)
        .with_mass_scale(0.8)
        .unwrap();
    // M̄ within TDC's stability condition on this strongly coupled arm:
    // spectral radius of I − M⁻¹M̄ 0.96 at the start and at the goal
    let tdc = Tdc::new(
        TdcParams::new(
            SVector::from([0.1, 0.04, 0.008]),
            SVector::repeat(40.0),
            SVector::repeat(400.0),
            L,
        ),
        rows,
    )
    .unwrap();
    let pid = JointPid::new(
        JointPidParams::new(
            SVector::from([400.0, 200.0, 60.0]),
            SVector::from([2000.0, 1000.0, 300.0]),
            SVector::from([40.0, 20.0, 6.0]),
            L,
        ),
        rows,
        IkParams::default(),
    )
    .unwrap()
    .with_gravity_compensation(model.clone());
    let dbic = DbIc::new(
        DbIcParams::new(
            SVector::repeat(1.0),
            SVector::repeat(40.0),
            SVector::repeat(400.0),
        ),
        rows,
        model,
    )
    .unwrap();
    let loops: [(&str, Box<dyn InnerLoop<3>>); 3] = [
        ("tdc", Box::new(tdc)),
        ("joint_pid", Box::new(pid)),
        ("dbic", Box::new(dbic)),
    ];
    for (name, mut ctrl) in loops {
        let mut plant = Plant {
            truth: truth.clone(),
            q: q_start,
            qd: SVector::zeros(),
        };
        for _ in 0..3000 {
            let out = ctrl.update(&chain, &plant.meas(), &target, &Vector6::zeros());
            plant.step(&out.tau_nm, &|_| SVector::zeros());
        }
        let tip = (chain.fk(&plant.q).translation.vector - goal.translation.vector).norm();
        let dq = (plant.q - q_goal).amax();
        println!("{name}: tool {tip:.2e} m from the goal, joints {dq:.2e} rad from the solution");
        // the tool on the goal and the arm in the one configuration the posture
        // allows (measured after 3 s: TDC 4e-14 m / 3e-14 rad, joint PID 4e-7 m /
        // 4e-7 rad, DB-IC 2e-7 m / 2e-6 rad)
        assert!(tip < 1e-5, "{name}: tool {tip} m from the goal");
        assert!(
            dq < 1e-4,
            "{name}: joints {dq} rad from the posture's solution"
        );
    }
}
