//! TDC on the 6-DOF M1013 chain with a joint-space plant: all six task rows,
//! orientation rows included, and the singularity fallback.

mod common;

use common::{M1013_URDF, Q_NOMINAL};
use implab_control::{
    pose_err, CartesianState, Chain, JointMeasurement, TaskTarget, Tdc, TdcParams, TdcPid,
};
use nalgebra::{SMatrix, SVector, Vector6};

type V6 = SVector<f64, 6>;

fn chain() -> Chain<6> {
    Chain::<6>::from_urdf_str(M1013_URDF, "base_link", "tcp").unwrap()
}

/// Joint-space plant `M q̈ + B q̇ + g = τ` with constant, coupled `M`.
struct Plant {
    m_inv: SMatrix<f64, 6, 6>,
    b: V6,
    g: V6,
    q: V6,
    qd: V6,
}

impl Plant {
    fn new(q0: V6) -> Self {
        let mut m = SMatrix::<f64, 6, 6>::from_diagonal(&V6::new(4.0, 4.0, 2.0, 0.3, 0.3, 0.1));
        m[(1, 2)] = 0.8;
        m[(2, 1)] = 0.8;
        m[(3, 4)] = 0.05;
        m[(4, 3)] = 0.05;
        Self {
            m_inv: m.try_inverse().unwrap(),
            b: V6::new(3.0, 3.0, 2.0, 0.5, 0.5, 0.3),
            g: V6::new(0.0, 60.0, 25.0, 1.0, 2.0, 0.0),
            q: q0,
            qd: V6::zeros(),
        }
    }

    fn step(&mut self, tau: &V6, l: f64) {
        let n = 50;
        let dt = l / f64::from(n);
        for _ in 0..n {
            let qdd = self.m_inv * (tau - self.b.component_mul(&self.qd) - self.g);
            self.qd += qdd * dt;
            self.q += self.qd * dt;
        }
    }

    fn meas(&self) -> JointMeasurement<6> {
        JointMeasurement {
            q_rad: self.q,
            qd_rad_s: self.qd,
        }
    }
}

const WN: f64 = 20.0;

fn params() -> TdcParams<6> {
    // M̄ ≈ half the true diagonal: inside the TDC stability region 0 < M̄ < 2M.
    TdcParams::new(
        V6::new(2.0, 2.0, 1.0, 0.15, 0.15, 0.05),
        V6::repeat(2.0 * WN),
        V6::repeat(WN * WN),
        1e-3,
    )
}

fn run(
    bound: f64,
    mut update: impl FnMut(&Chain<6>, &JointMeasurement<6>, &TaskTarget<6>) -> (V6, V6, bool),
) {
    let chain = chain();
    let q_target = V6::from_column_slice(&Q_NOMINAL);
    let goal = chain.fk(&q_target);
    let q0 = q_target + V6::new(0.03, -0.02, 0.02, 0.04, -0.03, 0.05);
    let mut plant = Plant::new(q0);
    let target =
        TaskTarget::from_cartesian(&CartesianState::at_rest(goal), &[0, 1, 2, 3, 4, 5].into());
    let e0 = pose_err(&goal, &chain.fk(&q0));
    let l = 1e-3;
    let mut worst: f64 = 0.0;
    let mut e_last = V6::zeros();
    for k in 0..1000 {
        let t = f64::from(k) * l;
        let (tau, e, dls) = update(&chain, &plant.meas(), &target);
        assert!(!dls);
        // Static target, start at rest: e_ideal = e0 (1 + ωn t) e^{−ωn t} per row.
        let ideal = e0 * ((1.0 + WN * t) * (-WN * t).exp());
        worst = worst.max((e - ideal).norm() / e0.norm());
        e_last = e;
        plant.step(&tau, l);
    }
    println!(
        "6-DOF: |e0| = {:.3e}, max |e − e_ideal|/|e0| = {worst:.3e}, final |e| = {:.3e}",
        e0.norm(),
        e_last.norm()
    );
    assert!(
        worst < bound,
        "relative deviation from the error dynamics {worst}"
    );
    assert!(e_last.norm() < 1e-6 * e0.norm().max(1.0) + 1e-7);
}

#[test]
fn tdc_regulates_full_pose() {
    let mut tdc = Tdc::new(params(), [0, 1, 2, 3, 4, 5]).unwrap();
    run(0.05, |c, m, t| {
        let o = tdc.update(c, m, t, &Vector6::zeros());
        (o.tau_nm, o.e, o.dls_active)
    });
}

#[test]
fn tdc_pid_regulates_full_pose() {
    // The PID form equals (6) only for constant M̄_x (module docs of `tdc`); on
    // the M1013, J varies along the way, so it deviates more from (2).
    let mut pid = TdcPid::new(params(), [0, 1, 2, 3, 4, 5]).unwrap();
    run(0.15, |c, m, t| {
        let o = pid.update(c, m, t, &Vector6::zeros());
        (o.tau_nm, o.e, o.dls_active)
    });
}

#[test]
fn singular_configuration_falls_back_to_damped_inverse() {
    let chain = chain();
    // q5 = 0 aligns joints 4 and 6: a wrist singularity.
    let q = V6::new(0.2, 0.3, 1.4, 0.1, 0.0, -0.3);
    let meas = JointMeasurement {
        q_rad: q,
        qd_rad_s: V6::repeat(0.1),
    };
    let goal = chain.fk(&q);
    let target =
        TaskTarget::from_cartesian(&CartesianState::at_rest(goal), &[0, 1, 2, 3, 4, 5].into());
    let mut tdc = Tdc::new(params(), [0, 1, 2, 3, 4, 5]).unwrap();
    for _ in 0..3 {
        let o = tdc.update(&chain, &meas, &target, &Vector6::zeros());
        assert!(o.dls_active);
        assert!(o.tau_nm.iter().all(|v| v.is_finite()));
        assert!(o.tau_nm.norm() < 1e6);
    }
    // Away from it, the exact inverse is used.
    let meas = JointMeasurement {
        q_rad: V6::from_column_slice(&Q_NOMINAL),
        qd_rad_s: V6::zeros(),
    };
    assert!(
        !tdc.update(&chain, &meas, &target, &Vector6::zeros())
            .dls_active
    );
}

#[test]
fn position_only_rows_ignore_orientation() {
    // N = 3 on a 3-joint sub-chain (base to link_3): rows x, y, z.
    let chain = Chain::<3>::from_urdf_str(M1013_URDF, "base_link", "link_3").unwrap();
    let q = SVector::<f64, 3>::new(0.2, 0.3, 1.4);
    let x = chain.fk(&q);
    let mut goal = x;
    goal.translation.vector.z += 0.01;
    goal.rotation = nalgebra::UnitQuaternion::from_euler_angles(1.0, 0.0, 0.0) * goal.rotation;
    let mut tdc = Tdc::new(
        TdcParams::new(
            SVector::repeat(1.0),
            SVector::repeat(40.0),
            SVector::repeat(400.0),
            1e-3,
        ),
        [0, 1, 2],
    )
    .unwrap();
    let target = TaskTarget {
        x_r: goal,
        v_r: SVector::zeros(),
        a_r: SVector::zeros(),
    };
    let meas = JointMeasurement {
        q_rad: q,
        qd_rad_s: SVector::zeros(),
    };
    let o = tdc.update(&chain, &meas, &target, &Vector6::zeros());
    approx::assert_relative_eq!(o.e, SVector::<f64, 3>::new(0.0, 0.0, 0.01), epsilon = 1e-12);
}
