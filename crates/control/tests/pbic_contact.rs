//! Position-based impedance control end to end: impedance filter (eq. 1) +
//! TDC (eq. 6) pressing a 1-DOF vertical slider onto a spring "table".
//!
//! Checks the physics oracle of the metrics contract: with `x_d` held at
//! depth `s − z_d` below the surface of stiffness `k_e`, the steady force is
//! `|F_ss| = K_d k_e/(K_d + k_e) (s − z_d)`, and `F_int,z < 0` (pressing down).

use implab_control::{
    CartesianState, Chain, ImpedanceFilter, ImpedanceParams, JointMeasurement, TaskTarget, Tdc,
    TdcParams, TdcPid,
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
const SURFACE: f64 = 0.0;
const K_D: f64 = 1000.0;

/// Force the robot exerts on the table (N, base z): negative when pressing down.
fn f_int(z: f64) -> f64 {
    if z < SURFACE {
        -K_E * (SURFACE - z)
    } else {
        0.0
    }
}

fn run(use_pid: bool) -> (f64, f64) {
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
    let mut pid = TdcPid::new(params, [2]).unwrap();
    let mut imp = ImpedanceParams::new(
        Vector6::repeat(2.0),
        Vector6::repeat(2.0 * (K_D * 2.0f64).sqrt()),
        Vector6::repeat(K_D),
    );
    imp.active = [false, false, true, false, false, false];
    let mut filt = ImpedanceFilter::new(imp, l).unwrap();

    let depth = 0.02;
    let (mut z, mut vz) = (0.05, 0.0);
    let mut f_meas = 0.0;
    let mut z_r = 0.0;
    for k in 0..4000 {
        let t = f64::from(k) * l;
        // Desired: descend from 5 cm above to 2 cm below the surface in 1 s, then hold.
        let s = (t / 1.0).min(1.0);
        let z_d = 0.05 - (0.05 + depth) * s * s * (3.0 - 2.0 * s);
        let desired = CartesianState::at_rest(Isometry3::from_parts(
            Translation3::new(0.0, 0.0, z_d),
            Default::default(),
        ));
        let f_base = Vector6::new(0.0, 0.0, f_meas, 0.0, 0.0, 0.0);
        let dev = filt.step_base(&f_base);
        let reference = filt.reference(&desired, &dev);
        z_r = reference.pose.translation.z;
        let target: TaskTarget<1> = TaskTarget::from_cartesian(&reference, &[2].into());
        let meas = JointMeasurement {
            q_rad: Vector1::new(z),
            qd_rad_s: Vector1::new(vz),
        };
        let tau = if use_pid {
            pid.update(&chain, &meas, &target, &f_base).tau_nm[0]
        } else {
            tdc.update(&chain, &meas, &target, &f_base).tau_nm[0]
        };
        // Plant, semi-implicit Euler at 100 substeps: m z̈ = τ − m g − F_int.
        let dt = l / 100.0;
        for _ in 0..100 {
            let a = (tau - M * G - f_int(z) - 5.0 * vz) / M;
            vz += a * dt;
            z += vz * dt;
        }
        f_meas = f_int(z);
    }
    (f_meas, z_r)
}

#[test]
fn steady_contact_force_matches_the_series_spring_oracle() {
    let depth = 0.02;
    let expected = -K_D * K_E / (K_D + K_E) * depth;
    for use_pid in [false, true] {
        let (f, z_r) = run(use_pid);
        println!(
            "{}: F_int,z = {f:.4} N (oracle {expected:.4} N), z_r = {z_r:.5} m",
            if use_pid { "TDC-PID" } else { "TDC" }
        );
        assert!(f < 0.0, "pressing down must give F_int,z < 0");
        assert!(
            (f - expected).abs() < 0.01 * expected.abs(),
            "{f} vs {expected}"
        );
        // The reference yields upwards: z_r = z_d − e = z_d − F/K_d > z_d.
        assert!((z_r - (-depth - f / K_D)).abs() < 1e-4);
    }
}
