//! Nominal dynamics of the real M1013 URDF (assets/doosan_m1013/m1013.urdf):
//! mass matrix symmetric positive definite, gravity as the gradient of the
//! potential energy, RNEA = M q̈ + bias, CRBA = columns of RNEA, power balance
//! d/dt(½q̇ᵀMq̇ + V) = q̇ᵀτ on a simulated motion (RK4), and J̇q̇.

use std::path::PathBuf;

use implab_control::{urdf_joint_friction, Chain, NominalModel, Payload};
use nalgebra::{SMatrix, SVector, Vector3, Vector6};

mod common;

type V6 = SVector<f64, 6>;

fn urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/m1013.urdf")
}

fn chain() -> Chain<6> {
    Chain::<6>::from_urdf_file(&urdf_path(), "base_link", "tcp").unwrap()
}

fn model() -> NominalModel<6> {
    NominalModel::from_chain(&chain())
        .with_armature(V6::from(common::m1013_armature()))
        .unwrap()
        .with_payload(Payload::point(1.5, Vector3::new(0.01, -0.02, 0.03)))
        .unwrap()
}

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn rand_v6(seed: &mut u64, scale: f64) -> V6 {
    V6::from_fn(|_, _| scale * lcg(seed))
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea_columns() {
    for m in [
        model(),
        NominalModel::from_chain(&chain()), // no armature
    ] {
        let mut seed = 7;
        for _ in 0..50 {
            let q = rand_v6(&mut seed, 3.0);
            let mm = m.mass_matrix(&q);
            assert!((mm - mm.transpose()).abs().max() < 1e-12);
            let eig = mm.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "eigenvalues {eig}");
            // Column j = rigid RNEA with q̈ = e_j, no velocity, no gravity, + armature.
            let m0 = m.clone().with_gravity(Vector3::zeros());
            for j in 0..6 {
                let mut e = V6::zeros();
                e[j] = 1.0;
                let col = m0.inverse_dynamics(&q, &V6::zeros(), &e);
                let diff = (col - mm.column(j)).abs().max();
                assert!(diff < 1e-10, "column {j}: {diff}");
            }
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential_energy() {
    let m = model();
    let mut seed = 11;
    for _ in 0..30 {
        let q = rand_v6(&mut seed, 3.0);
        let h = 1e-6;
        let fd = V6::from_fn(|i, _| {
            let mut dq = V6::zeros();
            dq[i] = h;
            (m.potential_energy(&(q + dq)) - m.potential_energy(&(q - dq))) / (2.0 * h)
        });
        let g = m.gravity(&q);
        assert!((g - fd).abs().max() < 1e-6, "{g} vs {fd}");
    }
    // Sanity: the M1013 with tool + 1.5 kg weighs ~32 kg, so the shoulder
    // torque is of order 100 N·m at a stretched pose.
    let g = m.gravity(&V6::new(
        0.0,
        std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
        0.0,
        0.0,
    ));
    assert!(g.abs().max() > 50.0 && g.abs().max() < 400.0, "{g}");
}

#[test]
fn inverse_dynamics_equals_mass_matrix_times_acceleration_plus_bias() {
    let (d, c) = urdf_joint_friction(&chain(), &urdf_rs::read_file(urdf_path()).unwrap());
    assert_eq!(d, V6::new(5.0, 5.0, 3.0, 1.0, 1.0, 1.0));
    assert_eq!(c, V6::new(2.0, 2.0, 1.0, 0.5, 0.5, 0.5));
    let m = model()
        .with_viscous_friction(d)
        .unwrap()
        .with_coulomb_friction(c, 0.01)
        .unwrap();
    let mut seed = 3;
    for _ in 0..30 {
        let q = rand_v6(&mut seed, 3.0);
        let qd = rand_v6(&mut seed, 2.0);
        let qdd = rand_v6(&mut seed, 5.0);
        let tau = m.inverse_dynamics(&q, &qd, &qdd);
        let expect = m.mass_matrix(&q) * qdd + m.bias(&q, &qd);
        assert!((tau - expect).abs().max() < 1e-9 * (1.0 + tau.abs().max()));
        let split = m.coriolis(&q, &qd) + m.gravity(&q) + m.friction(&qd);
        assert!((m.bias(&q, &qd) - split).abs().max() < 1e-9);
        // Forward dynamics inverts it.
        let qdd2 = m.forward_dynamics(&q, &qd, &tau).unwrap();
        assert!((qdd2 - qdd).abs().max() < 1e-8);
    }
}

/// State derivative of `[q, q̇, W]` with `W' = q̇ᵀτ` (work done by τ).
fn deriv(m: &NominalModel<6>, q: &V6, qd: &V6, tau: &V6) -> (V6, V6, f64) {
    (*qd, m.forward_dynamics(q, qd, tau).unwrap(), qd.dot(tau))
}

#[test]
fn power_balance_on_a_simulated_motion() {
    // No friction: d/dt(T + V) = q̇ᵀτ exactly; integrate with RK4 and compare.
    let m = model();
    let torque = |t: f64| {
        V6::new(
            20.0 * (3.0 * t).sin(),
            -10.0 * (2.0 * t).cos(),
            5.0 * t,
            1.0,
            -2.0 * (5.0 * t).sin(),
            0.5,
        )
    };
    for forced in [false, true] {
        let mut q = V6::new(0.2, 0.3, 1.4, 0.1, 1.0, -0.3);
        let mut qd = V6::new(0.5, -0.3, 0.2, 1.0, -0.5, 0.8);
        let mut work = 0.0;
        let e0 = m.kinetic_energy(&q, &qd) + m.potential_energy(&q);
        let dt = 1e-4;
        let mut max_drift: f64 = 0.0;
        for k in 0..5000 {
            let t = f64::from(k) * dt;
            let tau = |s: f64| if forced { torque(s) } else { V6::zeros() };
            let k1 = deriv(&m, &q, &qd, &tau(t));
            let k2 = deriv(
                &m,
                &(q + k1.0 * (dt / 2.0)),
                &(qd + k1.1 * (dt / 2.0)),
                &tau(t + dt / 2.0),
            );
            let k3 = deriv(
                &m,
                &(q + k2.0 * (dt / 2.0)),
                &(qd + k2.1 * (dt / 2.0)),
                &tau(t + dt / 2.0),
            );
            let k4 = deriv(&m, &(q + k3.0 * dt), &(qd + k3.1 * dt), &tau(t + dt));
            q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (dt / 6.0);
            qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (dt / 6.0);
            work += (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2) * (dt / 6.0);
            let e = m.kinetic_energy(&q, &qd) + m.potential_energy(&q);
            max_drift = max_drift.max((e - e0 - work).abs());
        }
        let e = m.kinetic_energy(&q, &qd) + m.potential_energy(&q);
        println!(
            "forced={forced}: ΔE = {:.6} J, work = {work:.6} J, max drift {max_drift:.2e} J",
            e - e0
        );
        assert!(max_drift < 1e-7, "energy balance violated: {max_drift}");
        if forced {
            assert!(work.abs() > 1.0, "the test must do real work");
        }
    }
}

#[test]
fn tip_bias_acceleration_is_jdot_qdot() {
    let c = chain();
    let m = model();
    let mut seed = 5;
    for _ in 0..20 {
        let q = rand_v6(&mut seed, 3.0);
        let qd = rand_v6(&mut seed, 2.0);
        let h = 1e-6;
        let jdot: SMatrix<f64, 6, 6> =
            (c.jacobian(&(q + qd * h)) - c.jacobian(&(q - qd * h))) / (2.0 * h);
        let expect: Vector6<f64> = jdot * qd;
        let got = m.tip_bias_acceleration(&q, &qd);
        assert!((got - expect).abs().max() < 1e-6, "{got} vs {expect}");
    }
}
