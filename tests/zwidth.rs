//! The Z-width classification on real runs of `scenarios/zwidth.toml` (TDC, rigid
//! joints): the stiff table with the default B_d = 600 N·s/m bounces (contact lost most
//! of the planned time) and is unstable; a soft table with a heavily damped target is a
//! quiet contact and stable.

use std::path::Path;

use implab::run;
use implab::scenario::Scenario;
use implab::zwidth::Class;

fn run_point(k_e: f64, k_d: f64, b_d: f64) -> (Class, implab::metrics::Metrics) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/zwidth.toml");
    let mut sc = Scenario::load(&path).unwrap();
    sc.raw.table.as_mut().unwrap().stiffness_n_m = k_e;
    sc.raw.impedance.stiffness_n_m[2] = k_d;
    sc.raw
        .impedance
        .damping_n_s_m
        .as_mut()
        .expect("the Z-width scenario sets damping_n_s_m")[2] = b_d;
    let r = run::run(&sc).unwrap();
    (Class::of(&r.metrics), r.metrics)
}

#[test]
fn a_bouncing_point_is_unstable_and_a_quiet_one_stable() {
    let (bounce, m) = run_point(1.0e6, 1000.0, 600.0);
    assert!(!bounce.stable, "{m:?}");
    assert!(m.contact_loss_frac.value > 0.1, "{:?}", m.contact_loss_frac);
    let (quiet, m) = run_point(1.0e3, 3000.0, 5000.0);
    assert!(quiet.stable, "{m:?}");
    assert!(m.contact_chatter.value < 0.05, "{:?}", m.contact_chatter);
}
