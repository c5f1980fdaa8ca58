//! The estimator and its validity figures on simulated single-axis systems: each
//! figure on a case where it must fire and on one where it must not.

use super::*;
use implab_scenario::ExcitationSection;
use nalgebra::{Rotation3, Vector6};

/// A single-axis system along z driven by the hand: `m ẍ + b ẋ + k x + F_c tanh(ẋ/v_s)
/// = h(t) + f_env + n(t)`, with an environment `f_env = −k_e x − b_e ẋ` (in contact),
/// a process-noise force `n` (white, σ per 1 ms sample, held: what sensor noise does
/// to a loop) and the displacement recorded `delay` samples late (a lag the robot
/// adds to its response). RK4 at 10 sub-steps per 1 ms sample.
#[derive(Debug, Clone, Copy)]
struct Axis {
    m: f64,
    b: f64,
    k: f64,
    coulomb_n: f64,
    k_env: f64,
    b_env: f64,
    noise_n: f64,
    delay: usize,
}

impl Axis {
    fn msd(m: f64, b: f64, k: f64) -> Self {
        Self {
            m,
            b,
            k,
            coulomb_n: 0.0,
            k_env: 0.0,
            b_env: 0.0,
            noise_n: 0.0,
            delay: 0,
        }
    }

    fn trace(&self, ex: &Excitation, t_end: f64) -> Trace {
        let dt = 1e-3;
        let sub = 10;
        let h = dt / sub as f64;
        let n = (t_end / dt).round() as usize + 1;
        let mut tr = Trace::default();
        let (mut x, mut v) = (0.0, 0.0);
        let p_d = Vector3::new(0.5, 0.0, 0.3);
        let mut xs = Vec::with_capacity(n);
        let mut state = 12345u64;
        let mut gauss = move || {
            // the sum of 12 uniforms − 6: unit variance, deterministic
            (0..12)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 11) as f64 / (1u64 << 53) as f64
                })
                .sum::<f64>()
                - 6.0
        };
        let s = *self;
        for i in 0..n {
            let t = i as f64 * dt;
            let noise = s.noise_n * gauss();
            let acc = |t: f64, x: f64, v: f64| {
                (ex.force_n(t) + noise
                    - s.k_env * x
                    - s.b_env * v
                    - s.b * v
                    - s.k * x
                    - s.coulomb_n * (v / 2e-4).tanh())
                    / s.m
            };
            tr.t_s.push(t);
            tr.p_d_m.push(p_d);
            xs.push(x);
            let mut w = Vector6::zeros();
            w[2] = -(ex.force_n(t) - s.k_env * x - s.b_env * v);
            tr.f_int_true.push(w);
            for j in 0..sub {
                let t0 = t + j as f64 * h;
                let k1 = (v, acc(t0, x, v));
                let k2 = (
                    v + 0.5 * h * k1.1,
                    acc(t0 + 0.5 * h, x + 0.5 * h * k1.0, v + 0.5 * h * k1.1),
                );
                let k3 = (
                    v + 0.5 * h * k2.1,
                    acc(t0 + 0.5 * h, x + 0.5 * h * k2.0, v + 0.5 * h * k2.1),
                );
                let k4 = (v + h * k3.1, acc(t0 + h, x + h * k3.0, v + h * k3.1));
                x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            }
        }
        for i in 0..n {
            let xd = if i >= s.delay { xs[i - s.delay] } else { 0.0 };
            tr.p_m.push(p_d + Vector3::new(0.0, 0.0, xd));
        }
        tr
    }
}

fn target(m_kg: f64, b_n_s_m: f64, k_n_m: f64) -> Target {
    Target {
        m_kg,
        b_n_s_m,
        k_n_m,
    }
}

fn section(signal: &str, duration_s: f64, settle: usize) -> ExcitationSection {
    ExcitationSection {
        signal: signal.parse().unwrap(),
        band_hz: [1.0, 40.0],
        amplitude_n: 5.0,
        axis: implab_scenario::TranslationAxis::Z,
        start_s: 0.5,
        duration_s,
        settle_periods: settle,
        lines: 20,
        design: Some(implab_scenario::Design::Log),
        linearity_amplitude_n: None,
        resolution_hz: None,
        segment_s: None,
    }
}

fn odd(duration_s: f64, settle: usize) -> ExcitationSection {
    let mut s = section("multisine", duration_s, settle);
    s.design = None;
    s.band_hz = [1.0, 30.0];
    s
}

fn build(s: &ExcitationSection) -> Excitation {
    s.build(1e-3, Rotation3::identity()).unwrap()
}

#[test]
fn multisine_recovers_a_known_mass_spring_damper() {
    // the contact mode of the default target: M 2 kg, B 600 N·s/m, K 1000 N/m has a
    // slow pole at ≈ 1.7 /s, so six periods settle it
    let ex = build(&section("multisine", 9.0, 6));
    let (m, b, k) = (2.0, 600.0, 1000.0);
    let tr = Axis::msd(m, b, k).trace(&ex, 9.6);
    let t = target(m, b, k);
    let frf = estimate(&tr, &ex, &t, 1e-3).unwrap();
    let fm = &frf.metrics;
    assert!(fm.z_mag_err_db_max.value < 0.1, "{:?}", fm.z_mag_err_db_max);
    assert!(
        fm.z_phase_err_deg_max.value < 1.0,
        "{:?}",
        fm.z_phase_err_deg_max
    );
    for e in [&fm.k_id_rel_err, &fm.b_id_rel_err, &fm.m_id_rel_err] {
        assert!(e.value.abs() < 0.01, "{e:?}");
    }
    assert!(fm.z_coherence_min.value > 0.99, "{:?}", fm.z_coherence_min);
    assert_eq!(fm.z_band_hz.value, 40.0);
    // a wrong plant is seen: 20 % more stiffness, half the damping
    let tr = Axis::msd(m, 0.5 * b, 1.2 * k).trace(&ex, 9.6);
    let frf = estimate(&tr, &ex, &t, 1e-3).unwrap();
    let fm = &frf.metrics;
    assert!(
        (fm.k_id_rel_err.value - 0.2).abs() < 0.01,
        "{:?}",
        fm.k_id_rel_err
    );
    assert!(
        (fm.b_id_rel_err.value + 0.5).abs() < 0.01,
        "{:?}",
        fm.b_id_rel_err
    );
    assert!(fm.m_id_rel_err.value.abs() < 0.01, "{:?}", fm.m_id_rel_err);
    assert!(fm.z_mag_err_db_max.value > 1.0);
    assert!(fm.z_band_hz.value < 40.0 || fm.z_band_hz.value.is_nan());
}

#[test]
fn chirp_recovers_a_known_mass_spring_damper() {
    let mut s = section("chirp", 16.0, 1);
    s.segment_s = Some(4.0);
    s.start_s = 2.0;
    let ex = build(&s);
    let (m, b, k) = (2.0, 100.0, 1000.0);
    let tr = Axis::msd(m, b, k).trace(&ex, 20.1);
    let t = target(m, b, k);
    let frf = estimate(&tr, &ex, &t, 1e-3).unwrap();
    // Welch's method on a log chirp is biased where the sweep is fast against the
    // segment (low frequencies): measured 1.1 % on K, 0.54 dB at 1 Hz and up to
    // 0.2 dB from 5 Hz up; the exact-bin multisine is the accurate estimator
    let fm = &frf.metrics;
    for e in [&fm.k_id_rel_err, &fm.b_id_rel_err, &fm.m_id_rel_err] {
        assert!(e.value.abs() < 0.02, "{e:?}");
    }
    assert!(fm.z_mag_err_db_max.value < 0.6, "{:?}", fm.z_mag_err_db_max);
    for b in frf.bins.iter().filter(|b| (5.0..38.0).contains(&b.f_hz)) {
        assert!(b.mag_err_db().abs() < 0.25, "{b:?}");
    }
    // a chirp has no detection lines
    assert!(fm.z_distortion_db.value.is_nan());
}

#[test]
fn noise_lowers_the_coherence_and_a_short_trace_is_an_error() {
    let ex = build(&section("multisine", 4.0, 1));
    let mut tr = Axis::msd(2.0, 600.0, 1000.0).trace(&ex, 4.6);
    // deterministic pseudo-noise on the position, far above the response at 40 Hz
    let mut state = 12345u64;
    for p in &mut tr.p_m {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        p.z += ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-3;
    }
    let t = target(2.0, 600.0, 1000.0);
    let frf = estimate(&tr, &ex, &t, 1e-3).unwrap();
    assert!(
        frf.metrics.z_coherence_min.value < 0.9,
        "{:?}",
        frf.metrics.z_coherence_min
    );
    tr.t_s.truncate(3000);
    assert!(matches!(
        estimate(&tr, &ex, &t, 1e-3),
        Err(FrfError::TooShort { .. }) | Err(FrfError::Field(_))
    ));
}

#[test]
fn csv_round_trip() {
    let ex = build(&section("multisine", 4.0, 1));
    let tr = Axis::msd(2.0, 600.0, 1000.0).trace(&ex, 4.6);
    let t = target(2.0, 600.0, 1000.0);
    let mut frf = estimate(&tr, &ex, &t, 1e-3).unwrap();
    let n = frf.bins.len();
    frf.set_prediction(Ok(frf.bins.iter().map(|b| b.z_d).collect()));
    let dir = std::env::temp_dir().join(format!("implab-frf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("frf.csv");
    frf.write_csv(&p).unwrap();
    let rows = read_csv(&p).unwrap();
    assert_eq!(rows.len(), n);
    assert_eq!(format!("{rows:?}"), format!("{:?}", frf.rows()));
    assert_eq!(rows[0].f_hz, frf.bins[0].f_hz);
    assert!((rows[3].z_pred_mag - frf.bins[3].z_d.norm()).abs() < 1e-9);
    assert!(rows[0].z_lin_mag.is_nan());
    // an frf.csv of the earlier ten columns still reads, without the new ones
    let old: String = std::fs::read_to_string(&p)
        .unwrap()
        .lines()
        .map(|l| l.split(',').take(10).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(&p, old).unwrap();
    let rows = read_csv(&p).unwrap();
    assert_eq!(rows.len(), n);
    assert!(rows[0].z_pred_mag.is_nan());
    std::fs::write(&p, "f_hz,z\n1,2\n").unwrap();
    assert!(read_csv(&p).unwrap_err().contains("no column"));
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---- the validity figures: each where it must fire and where it must not

/// The default target and a linear plant that renders it, on the odd multisine.
fn linear_case() -> (Excitation, Trace, Target) {
    let ex = build(&odd(9.0, 5));
    let tr = Axis::msd(2.0, 600.0, 1000.0).trace(&ex, 9.6);
    (ex, tr, target(2.0, 600.0, 1000.0))
}

#[test]
fn a_linear_second_order_plant_passes_every_validity_figure() {
    let (ex, tr, t) = linear_case();
    let fm = estimate(&tr, &ex, &t, 1e-3).unwrap().metrics;
    // measured −72 dB: the settling transient of the slow pole, not distortion
    assert!(fm.z_distortion_db.value < -60.0, "{:?}", fm.z_distortion_db);
    assert!(fm.z_band_hz.is_finite(), "{:?}", fm.z_band_hz);
    assert!(
        fm.id_fit_residual_rel.value < 1e-3,
        "{:?}",
        fm.id_fit_residual_rel
    );
    assert_eq!(
        (fm.id_band_lo_hz.value, fm.id_band_hi_hz.value),
        (1.0, 29.0)
    );
    assert!(fm.k_id_rel_err.value.abs() < 0.01, "{:?}", fm.k_id_rel_err);
    // passive: the equivalent damping is B_d at every bin
    assert!(fm.z_active_band_hz.value.is_nan());
    assert!(fm
        .z_active_band_hz
        .reason
        .as_deref()
        .unwrap()
        .contains("passive"));
    assert!(
        (fm.z_re_min_n_s_m.value - 600.0).abs() < 6.0,
        "{:?}",
        fm.z_re_min_n_s_m
    );
    // free space: the hand feels the robot alone; noise-free: exact to rounding
    assert!((fm.z_condition_max.value - 1.0).abs() < 1e-9);
    assert!(fm.z_rel_err_max.value < 1e-3, "{:?}", fm.z_rel_err_max);
    assert!(fm.z_linearity_err_db.value.is_nan());
}

#[test]
fn coulomb_friction_at_a_small_amplitude_is_distortion() {
    // 1 N of dry friction against 5 N of excitation: coherence cannot see it (the
    // response is the same every period), the unexcited lines do
    let ex = build(&odd(9.0, 5));
    let mut axis = Axis::msd(2.0, 600.0, 1000.0);
    axis.coulomb_n = 1.0;
    let tr = axis.trace(&ex, 9.6);
    let fm = estimate(&tr, &ex, &target(2.0, 600.0, 1000.0), 1e-3)
        .unwrap()
        .metrics;
    assert!(fm.z_coherence_min.value > 0.99, "{:?}", fm.z_coherence_min);
    assert!(
        fm.z_distortion_db.value > MAX_DISTORTION_DB,
        "{:?}",
        fm.z_distortion_db
    );
    for m in [
        &fm.z_band_hz,
        &fm.k_id_rel_err,
        &fm.b_id_rel_err,
        &fm.m_id_rel_err,
    ] {
        assert!(m.value.is_nan(), "{m:?}");
        assert!(m.reason.as_deref().unwrap().contains("distortion"), "{m:?}");
    }
}

#[test]
fn the_linearity_check_sees_an_amplitude_dependent_response() {
    let mut s = odd(9.0, 5);
    s.linearity_amplitude_n = Some(1.0);
    let ex = build(&s);
    let t = target(2.0, 600.0, 1000.0);
    // linear: the same Z at 5 N and 1 N
    let tr = Axis::msd(2.0, 600.0, 1000.0).trace(&ex, 18.6);
    let fm = estimate(&tr, &ex, &t, 1e-3).unwrap().metrics;
    assert!(
        fm.z_linearity_err_db.value < 0.01,
        "{:?}",
        fm.z_linearity_err_db
    );
    assert!(
        fm.z_linearity_err_deg.value < 0.1,
        "{:?}",
        fm.z_linearity_err_deg
    );
    assert!(fm.z_band_hz.is_finite());
    // friction: Z changes with the amplitude
    let mut axis = Axis::msd(2.0, 600.0, 1000.0);
    axis.coulomb_n = 0.5;
    let frf = estimate(&axis.trace(&ex, 18.6), &ex, &t, 1e-3).unwrap();
    let fm = &frf.metrics;
    assert!(
        fm.z_linearity_err_db.value > MAX_LINEARITY_DB,
        "{:?}",
        fm.z_linearity_err_db
    );
    assert!(fm.z_band_hz.value.is_nan());
    assert!(frf.bins.iter().all(|b| b.z_lin.is_some()));
}

#[test]
fn a_lagging_rendering_is_active_and_not_second_order() {
    // the target's response seen 10 ms late: Z = Z_d·e^{jωτ}, whose equivalent damping
    // Im Z/ω turns negative where the phase passes 180° (from ≈ 19 Hz)
    let (ex, _, t) = linear_case();
    let mut axis = Axis::msd(2.0, 600.0, 1000.0);
    axis.delay = 10;
    let frf = estimate(&axis.trace(&ex, 9.6), &ex, &t, 1e-3).unwrap();
    let fm = &frf.metrics;
    let first = frf
        .bins
        .iter()
        .find(|b| {
            (b.z_d * Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * b.f_hz * 0.01)).im < 0.0
        })
        .unwrap()
        .f_hz;
    assert_eq!(fm.z_active_band_hz.value, first);
    assert!(fm.z_re_min_n_s_m.value < 0.0, "{:?}", fm.z_re_min_n_s_m);
    // not a second-order response: K̂, B̂, M̂ are NaN with the residual as the reason
    assert!(
        fm.id_fit_residual_rel.value > MAX_ID_RESIDUAL,
        "{:?}",
        fm.id_fit_residual_rel
    );
    for m in [&fm.k_id_rel_err, &fm.b_id_rel_err, &fm.m_id_rel_err] {
        assert!(m.value.is_nan(), "{m:?}");
        assert!(
            m.reason.as_deref().unwrap().contains("second-order"),
            "{m:?}"
        );
    }
    // the distortion figure does not mistake a lag for a nonlinearity
    assert!(fm.z_distortion_db.value < -60.0, "{:?}", fm.z_distortion_db);
}

#[test]
fn a_stiff_contact_makes_the_estimate_ill_conditioned() {
    // the same loop noise (a 0.2 N process-noise force) in free space and against a
    // 1e5 N/m table: in contact the robot is ~3 % of what the hand feels, and its Z
    // inherits the displacement's noise scaled by that ratio
    let ex = build(&odd(9.0, 5));
    let t = target(2.0, 600.0, 1000.0);
    let mut axis = Axis::msd(2.0, 600.0, 1000.0);
    axis.noise_n = 0.2;
    let free = estimate(&axis.trace(&ex, 9.6), &ex, &t, 1e-3)
        .unwrap()
        .metrics;
    assert!(
        free.z_rel_err_max.value < MAX_REL_ERR,
        "{:?}",
        free.z_rel_err_max
    );
    assert!(free.z_band_hz.is_finite(), "{:?}", free.z_band_hz);
    assert!(free.z_mag_err_db_max.is_finite());
    axis.k_env = 1e5;
    axis.b_env = 200.0;
    let frf = estimate(&axis.trace(&ex, 9.6), &ex, &t, 1e-3).unwrap();
    let fm = &frf.metrics;
    assert!(frf.in_contact);
    assert!(fm.z_condition_max.value > 10.0, "{:?}", fm.z_condition_max);
    assert!(
        fm.z_rel_err_max.value > MAX_REL_ERR,
        "{:?}",
        fm.z_rel_err_max
    );
    assert!(fm.z_periods_needed.value > 4.0, "{:?}", fm.z_periods_needed);
    // the band cannot be stated across the inaccurate low bins; the bins that remain
    // judged are the high ones, where the robot's inertia is most of what the hand feels
    assert!(fm.z_band_hz.value.is_nan(), "{:?}", fm.z_band_hz);
    assert!(
        fm.z_band_hz
            .reason
            .as_deref()
            .unwrap()
            .contains("not accurate enough"),
        "{:?}",
        fm.z_band_hz
    );
    let judged: Vec<&Bin> = frf.bins.iter().filter(|b| b.judged()).collect();
    assert!(judged.len() < frf.bins.len());
    assert!(judged.iter().all(|b| b.condition() < 5.0), "{judged:?}");
    // a stiffer table: no bin is accurate, every judging figure is NaN with the reason
    axis.k_env = 1e6;
    let frf = estimate(&axis.trace(&ex, 9.6), &ex, &t, 1e-3).unwrap();
    let fm = &frf.metrics;
    for m in [
        &fm.z_band_hz,
        &fm.z_mag_err_db_max,
        &fm.z_phase_err_deg_max,
        &fm.k_id_rel_err,
        &fm.z_re_min_n_s_m,
    ] {
        assert!(m.value.is_nan(), "{m:?}");
        assert!(
            m.reason.as_deref().unwrap().contains("not accurate enough"),
            "{m:?}"
        );
    }
    // and the prediction (of free space) is not held against a contact
    let mut frf = frf;
    frf.set_prediction(Ok(vec![Complex::new(1.0, 0.0); frf.bins.len()]));
    assert!(frf.metrics.z_pred_err_db_max.value.is_nan());
}

#[test]
fn too_few_periods_cannot_state_an_accuracy() {
    let ex = build(&odd(4.0, 2));
    let tr = Axis::msd(2.0, 600.0, 1000.0).trace(&ex, 4.6);
    let fm = estimate(&tr, &ex, &target(2.0, 600.0, 1000.0), 1e-3)
        .unwrap()
        .metrics;
    assert!(fm.z_rel_err_max.value.is_nan());
    assert!(fm.z_band_hz.reason.as_deref().unwrap().contains("too few"));
}
