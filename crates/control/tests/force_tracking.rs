//! Force-tracking impedance (paper 001) against the pure impedance of eq. (1):
//! a 1-DOF vertical slider (TDC inner loop, eq. 6) presses onto a spring
//! "table" whose true height is unknown to the planner.
//!
//! - Pure impedance, `x_d` planned 2 cm below the *assumed* surface: the steady
//!   force follows the oracle `|F_ss| = K_d k_e/(K_d + k_e)·(s − z_d)` with the
//!   *true* surface height `s` (the metrics contract), so a surface
//!   error moves the force.
//! - Force tracking on z with `F_des,z = −4 N`: the steady force is −4 N
//!   wherever the surface is.

use implab_control::{
    AxisMode, CartesianState, Chain, ImpedanceFilter, ImpedanceParams, JointMeasurement,
    TaskTarget, Tdc, TdcParams,
};
use nalgebra::{Isometry3, Translation3, Vector1, Vector6};

const LIFT_URDF: &str = r#"<robot name="lift">
  <link name="base"/><link name="tool"/>
  <joint name="z" type="prismatic"><parent link="base"/><child link="tool"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1000" velocity="2"/></joint>
</robot>"#;

const M: f64 = 3.0;
const G: f64 = 9.81;
const K_E: f64 = 2e4;
const K_D: f64 = 1000.0;
const M_D: f64 = 2.0;
const DEPTH: f64 = 0.02;

/// Force the robot exerts on the table (N, base z) for a table at height `s`.
fn f_int(z: f64, s: f64) -> f64 {
    if z < s {
        -K_E * (s - z)
    } else {
        0.0
    }
}

enum Mode {
    Impedance,
    Force(f64),
}

/// Returns the mean force over the last 0.5 s.
fn run(mode: &Mode, surface: f64) -> f64 {
    let l = 1e-3;
    let chain = Chain::<1>::from_urdf_str(LIFT_URDF, "base", "tool").unwrap();
    let wn = 40.0;
    let params = TdcParams::new(
        Vector1::new(1.0),
        Vector1::new(2.0 * wn),
        Vector1::new(wn * wn),
        l,
    );
    let mut tdc = Tdc::new(params, [2]).unwrap();
    let (b_d, f_des) = match mode {
        // Force axis: M ë + B ė + k_e e = …, B near critical for the series k_e.
        Mode::Force(f) => (2.0 * (M_D * K_E).sqrt(), *f),
        Mode::Impedance => (2.0 * (K_D * M_D).sqrt(), 0.0),
    };
    let mut imp = ImpedanceParams::new(
        Vector6::repeat(M_D),
        Vector6::repeat(b_d),
        Vector6::repeat(K_D),
    );
    imp.active = [false, false, true, false, false, false];
    let mut filt = ImpedanceFilter::new(imp, l).unwrap();
    if matches!(mode, Mode::Force(_)) {
        let mut modes = [AxisMode::Impedance; 6];
        modes[2] = AxisMode::ForceTracking;
        filt.set_axis_modes(modes);
    }
    let (mut z, mut vz) = (0.05, 0.0);
    let mut f_meas = 0.0;
    let mut f_sum = 0.0;
    let n_end = 5000;
    for k in 0..n_end {
        let t = f64::from(k) * l;
        // Planned: descend from 5 cm above to 2 cm below the assumed surface (0) in 1 s.
        let s = (t / 1.0).min(1.0);
        let z_d = 0.05 - (0.05 + DEPTH) * s * s * (3.0 - 2.0 * s);
        let desired = CartesianState::at_rest(Isometry3::from_parts(
            Translation3::new(0.0, 0.0, z_d),
            Default::default(),
        ));
        let f_base = Vector6::new(0.0, 0.0, f_meas, 0.0, 0.0, 0.0);
        // The desired force is switched on once in contact (a real task would ramp it).
        let f_des_now = if f_meas < -0.5 { f_des } else { 0.0 };
        let f_des_base = Vector6::new(0.0, 0.0, f_des_now, 0.0, 0.0, 0.0);
        let dev = filt.step_base_with_desired(&f_base, &f_des_base);
        let reference = filt.reference(&desired, &dev);
        let target: TaskTarget<1> = TaskTarget::from_cartesian(&reference, &[2].into());
        let meas = JointMeasurement {
            q_rad: Vector1::new(z),
            qd_rad_s: Vector1::new(vz),
        };
        let tau = tdc.update(&chain, &meas, &target, &f_base).tau_nm[0];
        let dt = l / 100.0;
        for _ in 0..100 {
            let a = (tau - M * G - f_int(z, surface) - 5.0 * vz) / M;
            vz += a * dt;
            z += vz * dt;
        }
        f_meas = f_int(z, surface);
        if k >= n_end - 500 {
            f_sum += f_meas;
        }
    }
    f_sum / 500.0
}

#[test]
fn pure_impedance_force_depends_on_the_surface_and_follows_the_oracle() {
    for surface in [-0.008, 0.0, 0.005] {
        let f = run(&Mode::Impedance, surface);
        let depth = surface - (-DEPTH);
        let oracle = -K_D * K_E / (K_D + K_E) * depth;
        println!("impedance, surface {surface:+.3} m: F = {f:.4} N, oracle {oracle:.4} N");
        assert!((f - oracle).abs() < 0.01 * oracle.abs(), "{f} vs {oracle}");
    }
}

#[test]
fn force_tracking_holds_the_desired_force_wherever_the_surface_is() {
    let f_des = -4.0;
    for surface in [-0.008, 0.0, 0.005] {
        let f = run(&Mode::Force(f_des), surface);
        println!("force tracking, surface {surface:+.3} m: F = {f:.5} N (desired {f_des} N)");
        assert!((f - f_des).abs() < 1e-3, "{f} vs {f_des}");
    }
}

#[test]
fn step_with_zero_desired_equals_step_and_modes_round_trip() {
    let p = ImpedanceParams::new(
        Vector6::repeat(2.0),
        Vector6::repeat(50.0),
        Vector6::repeat(800.0),
    );
    let mut a = ImpedanceFilter::new(p, 1e-3).unwrap();
    let mut b = a.clone();
    let f = Vector6::new(1.0, -2.0, 3.0, 0.1, -0.2, 0.3);
    for _ in 0..100 {
        let oa = a.step(&f);
        let ob = b.step_with_desired(&f, &Vector6::zeros());
        assert_eq!(oa, ob);
    }
    // Force tracking on x: K ignored there, so under a constant force error the
    // deviation ramps (no spring) while the other axes settle at F/K.
    let mut modes = [AxisMode::Impedance; 6];
    modes[0] = AxisMode::ForceTracking;
    let mut c = ImpedanceFilter::new(p, 1e-3)
        .unwrap()
        .with_axis_modes(modes);
    assert_eq!(c.axis_modes()[0], AxisMode::ForceTracking);
    let mut out = c.step_with_desired(&f, &Vector6::zeros());
    for _ in 0..20000 {
        out = c.step_with_desired(&f, &Vector6::zeros());
    }
    assert!(
        (out.e_dot[0] - f[0] / 50.0).abs() < 1e-9,
        "ė = F/B: {}",
        out.e_dot[0]
    );
    assert!((out.e[1] - f[1] / 800.0).abs() < 1e-9);
}
