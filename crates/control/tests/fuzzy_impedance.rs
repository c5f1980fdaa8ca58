//! The fuzzy impedance regulator in the loop: it re-discretises the filter
//! every tick (cost measured here), keeps the filter state across changes,
//! and raises B and K while the position error is large.

use std::time::Instant;

use implab_control::{
    FuzzyImpedanceParams, FuzzyImpedanceRegulator, ImpedanceFilter, ImpedanceParams,
};
use nalgebra::Vector6;

fn base() -> ImpedanceParams {
    ImpedanceParams::new(
        Vector6::new(2.0, 2.0, 2.0, 0.2, 0.2, 0.2),
        Vector6::new(120.0, 120.0, 120.0, 6.0, 6.0, 6.0),
        Vector6::new(1000.0, 1000.0, 1000.0, 50.0, 50.0, 50.0),
    )
}

#[test]
fn set_params_every_tick_is_cheap_and_keeps_the_state() {
    let params = FuzzyImpedanceParams::new(base(), Vector6::repeat(0.01), Vector6::repeat(0.1));
    let mut reg = FuzzyImpedanceRegulator::new(params, 1e-3).unwrap();
    let mut filt = ImpedanceFilter::new(base(), 1e-3).unwrap();
    let f = Vector6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.5);
    let mut out = filt.step(&f);
    for _ in 0..3000 {
        out = filt.step(&f);
    }
    // Changing the parameters keeps (e, ė): the next step starts from there.
    let before = out.e;
    let n = 100_000;
    let t0 = Instant::now();
    for k in 0..n {
        let e = Vector6::repeat(0.02 * ((k % 100) as f64 / 100.0 - 0.5));
        let p = reg.apply(&mut filt, &e).unwrap();
        std::hint::black_box(p);
    }
    let per = t0.elapsed().as_secs_f64() / f64::from(n) * 1e6;
    println!("regulator adjust + set_params (6 axes): {per:.3} µs per tick");
    assert!(per < 50.0, "too slow for 1 kHz: {per} µs");
    let mut probe = filt.clone();
    probe.set_params(base()).unwrap();
    let next = probe.step(&Vector6::zeros());
    // One 1 ms step from the kept state moves e only slightly.
    assert!((next.e - before).abs().max() < 1e-3);
}

#[test]
fn large_error_stiffens_the_filter() {
    let params = FuzzyImpedanceParams::new(base(), Vector6::repeat(0.01), Vector6::repeat(0.1));
    let mut reg = FuzzyImpedanceRegulator::new(params, 1e-3).unwrap();
    let mut filt = ImpedanceFilter::new(base(), 1e-3).unwrap();
    // Constant large error: after the first tick the rate is 0 → (PB, ZO).
    let e = Vector6::repeat(0.05);
    reg.apply(&mut filt, &e).unwrap();
    let p = reg.apply(&mut filt, &e).unwrap();
    assert_eq!(filt.params(), &p);
    for i in 0..6 {
        assert!((p.k_d[i] - 1.5 * base().k_d[i]).abs() < 1e-9);
        assert!(p.b_d[i] > base().b_d[i]);
    }
    // The steady deviation under a constant force follows the regulated K.
    let f = Vector6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.0);
    let mut out = filt.step(&f);
    for _ in 0..5000 {
        out = filt.step(&f);
    }
    assert!((out.e[2] - (-10.0 / 1500.0)).abs() < 1e-9);
    reg.reset();
}
