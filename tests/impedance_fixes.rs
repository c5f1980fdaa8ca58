//! The fixes that make the impedance figures honest, against physics:
//! the first physical-mode sensor sample is a real one (the arm at rest
//! holding itself, not falling under zero torque), and the fuzzy impedance
//! regulator, fed an error that is zero at the designed steady state, leaves
//! the steady press at the force of the impedance it designs for zero error
//! (K_ss = K_0 + ΔK_max·FIS_K(0, 0): its rules soften the contact near the
//! path), not pinned at a large-error rule.

use std::path::Path;

use implab::scenario::Scenario;
use implab_control::{FuzzyImpedanceParams, FuzzyImpedanceRegulator, ImpedanceParams};
use nalgebra::Vector6;

fn press_and_hold() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/press_and_hold.toml"))
        .unwrap()
}

#[test]
fn first_physical_sample_is_the_static_load() {
    let mut sc = press_and_hold();
    sc.raw.sensor.preset = implab::scenario::SensorPreset::Ideal;
    sc.raw.trajectory.as_mut().unwrap().approach_s = 0.5;
    sc.raw.trajectory.as_mut().unwrap().descend_s = 0.5;
    sc.raw.trajectory.as_mut().unwrap().press_s = 0.0;
    sc.raw.trajectory.as_mut().unwrap().wipe_s = 0.1;
    sc.raw.trajectory.as_mut().unwrap().hold_s = 0.0;
    sc.raw.trajectory.as_mut().unwrap().retract_s = 0.1;
    let r = implab::run::run(&sc).unwrap();
    let fz = |k: usize| r.trace.ft_meas[k][2];
    // the tool's weight along the sensor axis, m·g = 0.4354 kg · 9.81 m/s² = 4.27 N
    // (the wiper link, pointing down at the home pose); the next ticks hold the arm
    // with the controller's own torque, so they read the same load
    let next = (1..6).map(fz).sum::<f64>() / 5.0;
    eprintln!("Fz(0) = {:.4} N, mean of ticks 1–5 = {next:.4} N", fz(0));
    assert!(
        (fz(0) - next).abs() < 0.1,
        "Fz(0) = {} N, then {next} N",
        fz(0)
    );
    assert!((fz(0) - 4.27).abs() < 0.2, "Fz(0) = {} N", fz(0));
}

#[test]
fn fuzzy_impedance_keeps_the_target_steady_force() {
    let mut sc = press_and_hold();
    sc.raw.controller.fuzzy_impedance = true;
    let r = implab::run::run(&sc).unwrap();
    assert!(r.divergence.is_none(), "{:?}", r.divergence);
    let t = sc.raw.trajectory.as_ref().unwrap();
    let end = t.approach_s + t.descend_s + t.press_s;
    let f: Vec<f64> = r
        .trace
        .t_s
        .iter()
        .zip(&r.trace.contact_normal_n)
        .filter(|(t, _)| ((end - 1.0)..end).contains(*t))
        .map(|(_, f)| *f)
        .collect();
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    // the regulated stiffness at zero error, from the regulator itself (the same
    // universes as the run: 5 mm, 0.05 m/s)
    let imp = &sc.raw.impedance;
    let base = ImpedanceParams::new(
        Vector6::new(
            imp.mass_kg[0],
            imp.mass_kg[1],
            imp.mass_kg[2],
            0.05,
            0.05,
            0.05,
        ),
        Vector6::new(600.0, 600.0, 600.0, 10.0, 10.0, 10.0),
        Vector6::new(
            imp.stiffness_n_m[0],
            imp.stiffness_n_m[1],
            imp.stiffness_n_m[2],
            50.0,
            50.0,
            50.0,
        ),
    );
    let mut reg = FuzzyImpedanceRegulator::new(
        FuzzyImpedanceParams::new(base, Vector6::repeat(0.005), Vector6::repeat(0.05)),
        sc.raw.sim.control_period_s,
    )
    .unwrap();
    let k_d = reg.adjust(&Vector6::zeros()).k_d[2];
    let k_e = sc.raw.table.as_ref().unwrap().stiffness_n_m;
    let oracle = k_d * k_e / (k_d + k_e) * t.press_depth_m;
    eprintln!("K_ss = {k_d:.1} N/m (K_0 = {} N/m)", imp.stiffness_n_m[2]);
    eprintln!("fuzzy impedance: steady force {mean:.3} N, oracle {oracle:.3} N");
    assert!(
        (mean - oracle).abs() < 0.05 * oracle,
        "steady force {mean:.3} N against the oracle {oracle:.3} N"
    );
}
