//! Paper 001's full controller stack composed on an analytic 2-DOF SCARA
//! (horizontal 2R arm, the URDF's nominal dynamics as the plant, no gravity
//! in the plane): force-tracking impedance along the wall normal x with the
//! fuzzy impedance regulator, and a joint inner loop through the IK — plain
//! PD and fuzzy self-tuning PD. The wall's true position (x = 0.705 m) differs
//! from the planned one (0.70 m). Both stacks must hold the desired 4 N on
//! the wall while tracking a y sweep; the convergence times are printed.

use implab_control::{
    AxisMode, CartesianState, Chain, FuzzyImpedanceParams, FuzzyImpedanceRegulator, FuzzyPd,
    FuzzyPdParams, IkParams, ImpedanceFilter, ImpedanceParams, InnerLoop, JointMeasurement,
    JointPd, NominalModel, TaskTarget,
};
use nalgebra::{Isometry3, Vector2, Vector3, Vector6};

const L: f64 = 1e-3;
const WALL_TRUE: f64 = 0.705;
const WALL_PLANNED: f64 = 0.70;
const K_E: f64 = 5000.0;
const F_DES: f64 = 4.0;

fn scara() -> Chain<2> {
    let xml = r#"<robot name="scara"><link name="base"/>
  <link name="l1"><inertial><origin xyz="0.25 0 0"/><mass value="4"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.08"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="200" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="0.05" upper="3" effort="100" velocity="3"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.4 0 0"/></joint>
</robot>"#;
    Chain::from_urdf_str(xml, "base", "tool").unwrap()
}

/// Force the tool exerts on the wall (N, base x): positive when pressing into it.
fn wall_force(x: f64) -> f64 {
    if x > WALL_TRUE {
        K_E * (x - WALL_TRUE)
    } else {
        0.0
    }
}

/// Returns (force convergence time, mean |F − F_des| over the last second, RMS y error there).
fn run(inner: &mut dyn InnerLoop<2>) -> (f64, f64, f64) {
    let chain = scara();
    let truth = NominalModel::from_chain(&chain)
        .with_gravity(Vector3::zeros())
        .with_viscous_friction(Vector2::new(2.0, 1.0))
        .unwrap();
    let rows = [0, 1];
    let base = ImpedanceParams {
        active: [true, true, false, false, false, false],
        ..ImpedanceParams::new(
            Vector6::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0),
            Vector6::new(150.0, 80.0, 1.0, 1.0, 1.0, 1.0),
            Vector6::new(1000.0, 1600.0, 1.0, 1.0, 1.0, 1.0),
        )
    };
    let mut modes = [AxisMode::Impedance; 6];
    modes[0] = AxisMode::ForceTracking;
    let mut filt = ImpedanceFilter::new(base, L)
        .unwrap()
        .with_axis_modes(modes);
    let mut reg = FuzzyImpedanceRegulator::new(
        FuzzyImpedanceParams::new(
            base,
            Vector6::new(0.01, 0.01, 1.0, 1.0, 1.0, 1.0),
            Vector6::new(0.1, 0.1, 1.0, 1.0, 1.0, 1.0),
        ),
        L,
    )
    .unwrap();
    // Start 1 cm off the planned wall, at rest, on the IK solution.
    let start = Isometry3::translation(WALL_PLANNED - 0.01, 0.2, 0.0);
    let ik = implab_control::DlsIk::new(
        IkParams {
            max_iters: 100,
            ..IkParams::default()
        },
        rows,
    )
    .unwrap();
    let (mut q, _, _) = ik.solve(&chain, &start, &Vector2::new(0.0, 1.5));
    let mut qd = Vector2::zeros();
    let (mut f_meas, mut converge, mut err_sum, mut ey2) = (0.0, 0.0, 0.0, 0.0);
    let n_end = 6000;
    for k in 0..n_end {
        let t = f64::from(k) * L;
        // Approach the planned wall in 0.5 s, then sweep y sinusoidally.
        let s = (t / 0.5).min(1.0);
        let x_d = WALL_PLANNED - 0.01 + 0.01 * s * s * (3.0 - 2.0 * s);
        let w = 1.0;
        let y_d = 0.2 * (w * t).cos();
        let mut desired = CartesianState::at_rest(Isometry3::translation(x_d, y_d, 0.0));
        desired.twist[1] = -0.2 * w * (w * t).sin();
        desired.accel[1] = -0.2 * w * w * (w * t).cos();
        let x = chain.fk(&q).translation.vector;
        let e = Vector6::new(x_d - x.x, y_d - x.y, 0.0, 0.0, 0.0, 0.0);
        reg.apply(&mut filt, &e).unwrap();
        let f_base = Vector6::new(f_meas, 0.0, 0.0, 0.0, 0.0, 0.0);
        let f_des = Vector6::new(if t >= 0.5 { F_DES } else { 0.0 }, 0.0, 0.0, 0.0, 0.0, 0.0);
        let dev = filt.step_base_with_desired(&f_base, &f_des);
        let x_r = filt.reference(&desired, &dev);
        let target = TaskTarget::from_cartesian(&x_r, &rows.into());
        let meas = JointMeasurement {
            q_rad: q,
            qd_rad_s: qd,
        };
        let tau = inner.update(&chain, &meas, &target, &f_base).tau_nm;
        let dt = L / 10.0;
        for _ in 0..10 {
            let j = chain.jacobian(&q);
            let fx = wall_force(chain.fk(&q).translation.x);
            let tau_ext = -(j.transpose() * Vector6::new(fx, 0.0, 0.0, 0.0, 0.0, 0.0));
            let qdd = truth.forward_dynamics(&q, &qd, &(tau + tau_ext)).unwrap();
            qd += qdd * dt;
            q += qd * dt;
        }
        let x = chain.fk(&q).translation.vector;
        f_meas = wall_force(x.x);
        if t >= 0.5 && (f_meas - F_DES).abs() > 0.05 * F_DES {
            converge = t - 0.5;
        }
        if k >= n_end - 1000 {
            err_sum += (f_meas - F_DES).abs();
            ey2 += (y_d - x.y).powi(2);
        }
    }
    (converge, err_sum / 1000.0, (ey2 / 1000.0).sqrt())
}

#[test]
fn force_tracking_with_fuzzy_regulator_holds_4n_with_pd_and_fuzzy_pd() {
    let kp = Vector2::new(3000.0, 1500.0);
    let kd = Vector2::new(120.0, 60.0);
    let mut pd = JointPd::new(kp, kd, [0, 1], IkParams::default()).unwrap();
    let mut fpd = FuzzyPd::new(
        FuzzyPdParams::new(kp, kd, Vector2::repeat(0.02), Vector2::repeat(0.2)),
        [0, 1],
        IkParams::default(),
    )
    .unwrap();
    for (name, ctrl) in [
        ("PD", &mut pd as &mut dyn InnerLoop<2>),
        ("fuzzy PD", &mut fpd),
    ] {
        let (conv, f_err, ey) = run(ctrl);
        println!(
            "{name}: force within 5 % after {conv:.3} s, mean |F − 4 N| {f_err:.4} N, y RMS error {:.2} mm (last 1 s)",
            ey * 1e3
        );
        assert!(f_err < 0.1, "{name}: {f_err}");
        assert!(conv < 5.0, "{name}: {conv}");
    }
}
