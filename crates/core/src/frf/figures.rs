//! The contract's figures from the bins, and the validity rules that turn a figure
//! NaN where it cannot be trusted (metrics contract, "Validity of frequency-response
//! figures").
//!
//! - **Accuracy.** Each bin's relative standard error `ε` from the spread of its
//!   periods ([`Bin::rel_err`]); `z_rel_err_max` is the largest over the band's bins,
//!   `z_condition_max` the largest `|Z_hand|/|Z|` (in contact the robot is a small
//!   part of what the hand feels, and the noise of the displacement enters `Z` scaled
//!   by that ratio), `z_periods_needed = ⌈P·(ε_max/`[`MAX_REL_ERR`]`)²⌉` the periods
//!   that would bring the worst bin to the stated accuracy (`ε ∝ 1/√P`). A bin with
//!   `ε >` [`MAX_REL_ERR`] is not judged ([`Bin::judged`]), as an incoherent one is
//!   not; where no bin is left, or fewer than [`MIN_SPREAD_PERIODS`] periods state the
//!   accuracy, every judging figure (`z_mag_err_db_max`, `z_phase_err_deg_max`,
//!   `z_band_hz`, `z_active_band_hz`, `z_re_min_n_s_m`, the fit, the linearity and the
//!   prediction's errors) is NaN with the reason.
//! - **Distortion** (`z_distortion_db`, see the estimate): where it exceeds
//!   [`MAX_DISTORTION_DB`] by more than two standard errors of the noise at the
//!   unexcited lines, `z_band_hz` and K̂/B̂/M̂ are NaN.
//! - **Linearity** (`z_linearity_err_db`, `z_linearity_err_deg`): the largest change of
//!   `Z` from the first window to the second (another amplitude) over the bins coherent
//!   in both; beyond [`MAX_LINEARITY_DB`] or [`MAX_LINEARITY_DEG`] `z_band_hz` and
//!   K̂/B̂/M̂ are NaN.
//! - **Activity**, on the mechanical impedance `F/V = Z/(jω)` (force over velocity),
//!   whose real part `Im Z/ω` is the rendering's equivalent damping (`B_d` for the
//!   target; a mass or a spring adds none): `z_re_min_n_s_m = min Im Z/ω` over the
//!   coherent bins, N·s/m (negative where the rendering returns energy to the hand:
//!   not passive), and `z_active_band_hz` the lowest coherent frequency where it is
//!   negative (NaN, "passive over the band", when there is none). The robot's `Z`
//!   already excludes the environment (`Z = Z_hand − Z_env`).
//! - **Second order**: see [`super::identify`]; above [`MAX_ID_RESIDUAL`] K̂/B̂/M̂ are NaN.

use nalgebra::Complex;

use super::estimate::WindowEstimate;
use super::identify::{fit, Fit};
use super::{
    has_detection_lines, Bin, FrfMetrics, Target, BAND_MAG_DB, BAND_PHASE_DEG, MAX_DISTORTION_DB,
    MAX_ID_RESIDUAL, MAX_LINEARITY_DB, MAX_LINEARITY_DEG, MAX_REL_ERR, MIN_COHERENCE,
    MIN_SPREAD_PERIODS,
};
use crate::metrics::Metric;
use implab_scenario::plan::excitation::Signal;

/// `z_condition_max`, `z_rel_err_max` and `z_periods_needed` over the bins of the band
/// (`all`), and why no coherent bin is accurate enough to be judged, if none is.
fn accuracy(
    all: &[Bin],
    coherent: &[&Bin],
    periods: usize,
) -> (Metric, Metric, Metric, Option<String>) {
    let condition = all.iter().map(|b| b.condition()).fold(0.0_f64, f64::max);
    let z_condition_max = Metric::new(condition);
    if periods < MIN_SPREAD_PERIODS {
        let why = format!(
            "too few analysed periods ({periods} < {MIN_SPREAD_PERIODS}) to state the \
             estimate's accuracy"
        );
        return (
            z_condition_max,
            Metric::nan(why.clone()),
            Metric::nan(why.clone()),
            Some(why),
        );
    }
    let worst = all
        .iter()
        .filter(|b| b.rel_err.is_finite())
        .max_by(|a, b| a.rel_err.total_cmp(&b.rel_err));
    let Some(worst) = worst else {
        let why = "no finite accuracy estimate".to_owned();
        return (
            z_condition_max,
            Metric::nan(why.clone()),
            Metric::nan(why.clone()),
            Some(why),
        );
    };
    let e = worst.rel_err;
    let needed = (periods as f64 * (e / MAX_REL_ERR).powi(2)).ceil().max(1.0);
    let none_left = coherent.iter().all(|b| !b.judged());
    let worst_coherent = coherent
        .iter()
        .max_by(|a, b| a.rel_err.total_cmp(&b.rel_err))
        .copied()
        .unwrap_or(worst);
    let why = none_left.then(|| {
        let (e, worst) = (worst_coherent.rel_err, worst_coherent);
        let needed = (periods as f64 * (e / MAX_REL_ERR).powi(2)).ceil();
        format!(
            "not accurate enough at any coherent bin: the relative standard error reaches \
             {:.1} % at {} Hz (above {:.0} %), where the robot's impedance is {:.1} % of what \
             the hand feels; {needed:.0} periods would be needed, {periods} were analysed",
            100.0 * e,
            worst.f_hz,
            100.0 * MAX_REL_ERR,
            100.0 / worst.condition()
        )
    });
    (z_condition_max, Metric::new(e), Metric::new(needed), why)
}

/// `z_linearity_err_db` and `_deg`: `Z` of the first window against the second.
fn linearity(main: &[Bin], lin: Option<&WindowEstimate>) -> (Metric, Metric, Option<String>) {
    let Some(lin) = lin else {
        let why = "no linearity window ([excitation] linearity_amplitude_n)";
        return (Metric::nan(why), Metric::nan(why), None);
    };
    let pairs: Vec<(&Bin, &Bin)> = main
        .iter()
        .zip(&lin.bins)
        .filter(|(a, b)| a.judged() && b.judged())
        .collect();
    if pairs.is_empty() {
        let why = format!(
            "no bin is judged (coherent, γ² ≥ {MIN_COHERENCE}, and accurate) at both amplitudes"
        );
        return (Metric::nan(why.clone()), Metric::nan(why), None);
    }
    let (mut db, mut deg, mut at_db, mut at_deg) = (0.0_f64, 0.0_f64, 0.0, 0.0);
    for (a, b) in &pairs {
        let r = a.z / b.z;
        let d = (20.0 * r.norm().log10()).abs();
        let p = r.arg().to_degrees().abs();
        if d > db {
            (db, at_db) = (d, a.f_hz);
        }
        if p > deg {
            (deg, at_deg) = (p, a.f_hz);
        }
    }
    let why = (db > MAX_LINEARITY_DB || deg > MAX_LINEARITY_DEG).then(|| {
        format!(
            "the response depends on the amplitude: Z changes by {db:.2} dB (at {at_db} Hz) \
             and {deg:.1}° (at {at_deg} Hz) between the two windows (above \
             {MAX_LINEARITY_DB} dB or {MAX_LINEARITY_DEG}°)"
        )
    });
    (Metric::new(db), Metric::new(deg), why)
}

/// `z_active_band_hz` and `z_re_min_n_s_m` over the judged bins.
fn activity(judged: &[&Bin]) -> (Metric, Metric) {
    let re_min = judged
        .iter()
        .map(|b| b.damping_n_s_m())
        .fold(f64::INFINITY, f64::min);
    let active = judged.iter().find(|b| b.damping_n_s_m() < 0.0).map_or_else(
        || Metric::nan("passive over the band: Re(F/V) ≥ 0 at every judged bin"),
        |b| Metric::new(b.f_hz),
    );
    (active, Metric::new(re_min))
}

/// The figure, or NaN with the first of `reasons` that holds (a validity reason
/// comes before the figure's own).
fn gated(value: Metric, reasons: &[&Option<String>]) -> Metric {
    match reasons.iter().find_map(|r| r.as_ref()) {
        Some(why) => Metric::nan(why.clone()),
        None => value,
    }
}

/// The contract's figures of the first window `main` (with the linearity window `lin`).
pub(super) fn figures(
    main: &WindowEstimate,
    lin: Option<&WindowEstimate>,
    target: &Target,
    signal: Signal,
) -> (FrfMetrics, Option<Fit>) {
    let bins = &main.bins;
    let coherent: Vec<&Bin> = bins.iter().filter(|b| b.coherent()).collect();
    let judged: Vec<&Bin> = coherent.iter().copied().filter(|b| b.judged()).collect();
    let mut m = FrfMetrics::nan("no frequency bin in the band");
    m.z_distortion_db = match &main.distortion_db {
        Ok(d) => Metric::new(d.db),
        Err(why) => Metric::nan(why.clone()),
    };
    // distortion is judged at two standard errors of the noise below its estimate:
    // noise at the unexcited lines does not pass for a nonlinearity
    let distorted = main.distortion_db.as_ref().ok().and_then(|d| {
        (has_detection_lines(signal) && d.lower_db > MAX_DISTORTION_DB).then(|| {
            format!(
                "nonlinear distortion: the unexcited lines carry {:.1} dB of the excited \
                 lines' power ({:.1} dB less two standard errors of the noise; above \
                 {MAX_DISTORTION_DB} dB)",
                d.db, d.lower_db
            )
        })
    });
    let (lin_db, lin_deg, nonlinear) = linearity(bins, lin);
    m.z_linearity_err_db = lin_db;
    m.z_linearity_err_deg = lin_deg;
    if bins.is_empty() {
        return (m, None);
    }
    m.z_coherence_min = Metric::new(
        bins.iter()
            .map(|b| b.coherence)
            .fold(f64::INFINITY, f64::min),
    );
    if coherent.is_empty() {
        let why = format!("no bin of the band reaches coherence {MIN_COHERENCE}");
        let keep = m.clone();
        m = FrfMetrics::nan(&why);
        m.z_coherence_min = keep.z_coherence_min;
        m.z_distortion_db = keep.z_distortion_db;
        m.z_linearity_err_db = keep.z_linearity_err_db;
        m.z_linearity_err_deg = keep.z_linearity_err_deg;
        return (m, None);
    }
    let (condition, rel_err, needed, inaccurate) = accuracy(bins, &coherent, main.periods);
    m.z_condition_max = condition;
    m.z_rel_err_max = rel_err;
    m.z_periods_needed = needed;
    if let Some(why) = &inaccurate {
        for f in [
            &mut m.z_mag_err_db_max,
            &mut m.z_phase_err_deg_max,
            &mut m.z_band_hz,
            &mut m.z_active_band_hz,
            &mut m.z_re_min_n_s_m,
            &mut m.k_id_rel_err,
            &mut m.b_id_rel_err,
            &mut m.m_id_rel_err,
            &mut m.id_fit_residual_rel,
            &mut m.id_band_lo_hz,
            &mut m.id_band_hi_hz,
        ] {
            *f = Metric::nan(why.clone());
        }
        return (m, None);
    }
    (m.z_active_band_hz, m.z_re_min_n_s_m) = activity(&judged);
    let max_of = |g: &dyn Fn(&Bin) -> f64| judged.iter().map(|b| g(b).abs()).fold(0.0, f64::max);
    m.z_mag_err_db_max = Metric::new(max_of(&|b| b.mag_err_db()));
    m.z_phase_err_deg_max = Metric::new(max_of(&|b| b.phase_err_deg()));
    m.z_band_hz = gated(band(&coherent, main.periods), &[&distorted, &nonlinear]);
    let fitted = fit(&judged);
    let (k_id, b_id, m_id) = match &fitted {
        Ok(f) => {
            let rel = |est: f64, want: f64, what: &str| {
                if want == 0.0 {
                    Metric::nan(format!("{what} is zero on the excited axis"))
                } else {
                    Metric::new((est - want) / want)
                }
            };
            let not_second_order = (f.residual_rel > MAX_ID_RESIDUAL).then(|| {
                format!(
                    "not a second-order response: the fit of K − Mω² + jBω over \
                     {}–{} Hz leaves {:.0} % of the response unexplained (above {:.0} %)",
                    f.band_hz[0],
                    f.band_hz[1],
                    100.0 * f.residual_rel,
                    100.0 * MAX_ID_RESIDUAL
                )
            });
            let reasons = [&distorted, &nonlinear, &not_second_order];
            m.id_fit_residual_rel = Metric::new(f.residual_rel);
            m.id_band_lo_hz = Metric::new(f.band_hz[0]);
            m.id_band_hi_hz = Metric::new(f.band_hz[1]);
            (
                gated(rel(f.k, target.k_n_m, "K_d"), &reasons),
                gated(rel(f.b, target.b_n_s_m, "B_d"), &reasons),
                gated(rel(f.m, target.m_kg, "M_d"), &reasons),
            )
        }
        Err(e) => {
            m.id_fit_residual_rel = Metric::nan(e.clone());
            m.id_band_lo_hz = Metric::nan(e.clone());
            m.id_band_hi_hz = Metric::nan(e.clone());
            (
                Metric::nan(e.clone()),
                Metric::nan(e.clone()),
                Metric::nan(e.clone()),
            )
        }
    };
    m.k_id_rel_err = k_id;
    m.b_id_rel_err = b_id;
    m.m_id_rel_err = m_id;
    m.z_pred_err_db_max = Metric::nan("no prediction");
    m.z_pred_err_deg_max = Metric::nan("no prediction");
    (m, fitted.ok())
}

/// `z_band_hz`: the walk up the coherent bins while each is accurate and within the
/// bounds; an inaccurate bin ends it (the band cannot be stated across it).
fn band(coherent: &[&Bin], periods: usize) -> Metric {
    let mut band = None;
    for b in coherent {
        if !b.judged() {
            if band.is_none() {
                return Metric::nan(format!(
                    "not accurate enough at the lowest coherent frequency {} Hz: relative \
                     standard error {:.1} % (above {:.0} %; the robot's impedance is {:.1} % of \
                     what the hand feels; {:.0} periods would be needed, {periods} were \
                     analysed)",
                    b.f_hz,
                    100.0 * b.rel_err,
                    100.0 * MAX_REL_ERR,
                    100.0 / b.condition(),
                    (periods as f64 * (b.rel_err / MAX_REL_ERR).powi(2)).ceil()
                ));
            }
            break;
        }
        if b.mag_err_db().abs() <= BAND_MAG_DB && b.phase_err_deg().abs() <= BAND_PHASE_DEG {
            band = Some(b.f_hz);
        } else {
            break;
        }
    }
    band.map_or_else(
        || {
            Metric::nan(format!(
                "the error exceeds {BAND_MAG_DB} dB or {BAND_PHASE_DEG}° already at the lowest \
                 coherent frequency {:.3} Hz",
                coherent[0].f_hz
            ))
        },
        Metric::new,
    )
}

/// `z_pred_err_db_max` and `z_pred_err_deg_max`: the measurement against the
/// prediction over the judged bins that have one.
pub(super) fn prediction_errors(bins: &[Bin]) -> (Metric, Metric) {
    let pairs: Vec<(f64, f64)> = bins
        .iter()
        .filter(|b| b.judged())
        .filter_map(|b| b.z_pred.map(|p| b.z / p))
        .map(|r: Complex<f64>| ((20.0 * r.norm().log10()).abs(), r.arg().to_degrees().abs()))
        .collect();
    if pairs.is_empty() {
        let why = "no judged bin with a prediction";
        return (Metric::nan(why), Metric::nan(why));
    }
    let (db, deg) = pairs
        .iter()
        .fold((0.0_f64, 0.0_f64), |(a, b), p| (a.max(p.0), b.max(p.1)));
    (Metric::new(db), Metric::new(deg))
}
