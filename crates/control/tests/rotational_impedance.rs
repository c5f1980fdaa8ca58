//! 6-DOF rotational impedance on the proper orientation error.
//!
//! 1. Filter alone: a moment step in a rotated task frame while the desired
//!    orientation rotates. The deviation follows the analytic step response
//!    per task axis, `rot_err(R_d, R_r) = R_task·e_rot` exactly, and the
//!    reference's `ω_r`, `α_r` are the true derivatives of `R_r(t)`.
//! 2. Closed loop: impedance filter + TDC on the M1013 (the URDF's dynamics
//!    with armature as the plant). A constant interaction moment is applied
//!    as a step; the tool orientation settles at
//!    `rot_err(R_d, R) = R_task K⁻¹ R_taskᵀ m` (anisotropic K), position unmoved.

use std::path::PathBuf;

use implab_control::{
    pose_err, rot_err, CartesianState, Chain, ImpedanceFilter, ImpedanceParams, JointMeasurement,
    NominalModel, TaskTarget, Tdc, TdcParams,
};
use nalgebra::{Isometry3, Matrix3, Rotation3, SVector, UnitQuaternion, Vector3, Vector6};

mod common;

const L: f64 = 1e-3;

/// Under-damped zero-state step response of `m ë + b ė + k e = f` at time `t`.
fn step_response(m: f64, b: f64, k: f64, f: f64, t: f64) -> f64 {
    let alpha = 0.5 * b / m;
    let nu = (k / m - alpha * alpha).sqrt();
    let d = (-alpha * t).exp();
    f / k * (1.0 - d * ((nu * t).cos() + alpha / nu * (nu * t).sin()))
}

fn ang(v: &Vector6<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(3).into_owned()
}

#[test]
fn rotational_step_of_the_filter_is_exact_on_so3() {
    let (m, b) = (0.2, 3.0);
    let k = Vector3::new(20.0, 35.0, 50.0);
    let params = ImpedanceParams::new(
        Vector6::new(2.0, 2.0, 2.0, m, m, m),
        Vector6::new(60.0, 60.0, 60.0, b, b, b),
        Vector6::new(900.0, 900.0, 900.0, k.x, k.y, k.z),
    );
    let mut filt = ImpedanceFilter::new(params, L).unwrap();
    let r_task = Rotation3::from_euler_angles(0.4, -0.3, 1.2);
    filt.set_task_frame(r_task);
    // A large moment so that |e_rot| reaches ~0.5 rad (far from small-angle).
    let m_base = Vector3::new(6.0, -9.0, 12.0);
    let f_base = Vector6::new(0.0, 0.0, 0.0, m_base.x, m_base.y, m_base.z);
    let m_task = r_task.inverse() * m_base;
    // Desired orientation rotating at a constant spatial rate.
    let w_d = Vector3::new(0.3, -0.2, 0.5);
    let r0 = UnitQuaternion::from_euler_angles(3.0, 0.1, -0.4);
    let desired = |t: f64| CartesianState {
        pose: Isometry3::from_parts(
            nalgebra::Translation3::new(0.5, 0.0, 0.3),
            UnitQuaternion::from_scaled_axis(w_d * t) * r0,
        ),
        twist: Vector6::new(0.0, 0.0, 0.0, w_d.x, w_d.y, w_d.z),
        accel: Vector6::zeros(),
    };
    let mut refs = Vec::new();
    let mut max_angle: f64 = 0.0;
    for n in 1..=1500 {
        let t = f64::from(n) * L;
        let out = filt.step_base(&f_base);
        for i in 0..3 {
            let e = step_response(m, b, k[i], m_task[i], t);
            assert!(
                (out.e[3 + i] - e).abs() < 1e-9,
                "axis {i} t={t}: {} vs {e}",
                out.e[3 + i]
            );
        }
        let d = desired(t);
        let r = filt.reference(&d, &out);
        let e_base = r_task * ang(&out.e);
        max_angle = max_angle.max(e_base.norm());
        let got = rot_err(
            &d.pose.rotation.to_rotation_matrix(),
            &r.pose.rotation.to_rotation_matrix(),
        );
        assert!((got - e_base).norm() < 1e-12);
        refs.push(r);
    }
    assert!(
        max_angle > 0.35,
        "test must reach large angles: {max_angle}"
    );
    // ω_r and α_r against central differences of the sampled R_r(t), ω_r(t).
    let mut worst_w: f64 = 0.0;
    let mut worst_a: f64 = 0.0;
    for n in 1..refs.len() - 1 {
        let rp = refs[n + 1].pose.rotation.to_rotation_matrix();
        let rm = refs[n - 1].pose.rotation.to_rotation_matrix();
        let w_fd = rot_err(&rp, &rm) / (2.0 * L);
        worst_w = worst_w.max((w_fd - ang(&refs[n].twist)).norm());
        let a_fd = (ang(&refs[n + 1].twist) - ang(&refs[n - 1].twist)) / (2.0 * L);
        worst_a = worst_a.max((a_fd - ang(&refs[n].accel)).norm());
    }
    println!("max |ω_r − FD| = {worst_w:.2e} rad/s, max |α_r − FD| = {worst_a:.2e} rad/s²");
    // Central differences are O(L²): |d³R| ~ 10³ rad/s³ → ~1e-3.
    assert!(worst_w < 1e-3 && worst_a < 1e-2, "{worst_w} {worst_a}");
    // The small-angle shortcut ω_d − Ė would be off by far more here.
    let n = 300;
    let shortcut = w_d - r_task * ang(&filt_rate_at(&params, r_task, &f_base, n));
    let exact = ang(&refs[n - 1].twist);
    assert!((shortcut - exact).norm() > 10.0 * worst_w);
}

/// ė after `n` steps of a fresh filter (task frame).
fn filt_rate_at(
    params: &ImpedanceParams,
    r_task: Rotation3<f64>,
    f: &Vector6<f64>,
    n: usize,
) -> Vector6<f64> {
    let mut filt = ImpedanceFilter::new(*params, L).unwrap();
    filt.set_task_frame(r_task);
    let mut out = filt.step_base(f);
    for _ in 1..n {
        out = filt.step_base(f);
    }
    out.e_dot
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

#[test]
fn closed_loop_rotational_step_on_the_m1013_settles_at_k_inverse_m() {
    let (chain, truth) = m1013();
    let q_home = SVector::from([
        -0.046016238133,
        0.398170644079,
        1.599612205003,
        0.0,
        1.143809804508,
        -0.046016238133,
    ]);
    let (mut q, mut qd) = (q_home, SVector::<f64, 6>::zeros());
    let k_rot = Vector3::new(40.0, 60.0, 25.0);
    let params = ImpedanceParams::new(
        Vector6::new(2.0, 2.0, 2.0, 0.1, 0.1, 0.1),
        Vector6::new(120.0, 120.0, 120.0, 4.0, 5.0, 3.2),
        Vector6::new(1800.0, 1800.0, 1800.0, k_rot.x, k_rot.y, k_rot.z),
    );
    let mut filt = ImpedanceFilter::new(params, L).unwrap();
    let r_task = Rotation3::from_euler_angles(0.0, 0.3, 0.8);
    filt.set_task_frame(r_task);
    let wn = 30.0;
    let mut tdc = Tdc::new(
        TdcParams::new(
            SVector::from([3.0, 3.0, 1.2, 0.4, 0.4, 0.4]),
            SVector::repeat(2.0 * wn),
            SVector::repeat(wn * wn),
            L,
        ),
        [0, 1, 2, 3, 4, 5],
    )
    .unwrap()
    .with_initial_torque(truth.gravity(&q_home));
    let x_d = CartesianState::at_rest(chain.fk(&q_home));
    let m_int = Vector3::new(1.5, -1.0, 0.8);
    for k in 0..4000 {
        let t = f64::from(k) * L;
        let m_now = if t >= 0.2 { m_int } else { Vector3::zeros() };
        let f_base = Vector6::new(0.0, 0.0, 0.0, m_now.x, m_now.y, m_now.z);
        let dev = filt.step_base(&f_base);
        let x_r = filt.reference(&x_d, &dev);
        let target = TaskTarget::from_cartesian(&x_r, &[0, 1, 2, 3, 4, 5].into());
        let meas = JointMeasurement {
            q_rad: q,
            qd_rad_s: qd,
        };
        let tau = tdc.update(&chain, &meas, &target, &f_base).tau_nm;
        // Plant: M q̈ + h = τ − J₆ᵀ F_int, semi-implicit Euler at 10 substeps.
        let j6 = chain.jacobian(&q);
        let tau_ext = -(j6.transpose() * f_base);
        let dt = L / 10.0;
        for _ in 0..10 {
            let qdd = truth.forward_dynamics(&q, &qd, &(tau + tau_ext)).unwrap();
            qd += qdd * dt;
            q += qd * dt;
        }
    }
    let x = chain.fk(&q);
    let e = pose_err(&x_d.pose, &x);
    let r = r_task.matrix();
    let expected = r * Matrix3::from_diagonal(&k_rot.map(|v| 1.0 / v)) * r.transpose() * m_int;
    let got = Vector3::new(e[3], e[4], e[5]);
    println!("rot_err(R_d, R) = {got:.6?}, expected R K⁻¹ Rᵀ m = {expected:.6?}");
    assert!(
        (got - expected).norm() < 1e-3 * expected.norm(),
        "{got} vs {expected}"
    );
    assert!(Vector3::new(e[0], e[1], e[2]).norm() < 1e-5);
}
