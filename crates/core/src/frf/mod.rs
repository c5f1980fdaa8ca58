//! The impedance the robot renders, over frequency, from a run with a known
//! excitation ([`implab_scenario::plan::excitation`]), with the figures that say
//! when it cannot be trusted and the linear prediction beside it.
//!
//! # Definitions
//! Along the excited task axis `a` (unit vector, base frame), from ground truth:
//! - `x(t) = a·(p − p_d)`: the true tool-point displacement from the desired point, m;
//! - `f_ext(t) = −a·F_int`: the total force on the tool from outside the robot (the
//!   virtual hand, plus the surface and any other contact in contact), N;
//! - `h(t)`: the hand's known force along `a`, N.
//!
//! The **rendered impedance** is `Z(jω) = F_ext(jω)/X(jω)`, the robot's own: in free space
//! `f_ext = h`; in contact the hand sees the robot and the surface side by side (they
//! share the displacement), `Z_hand = H/X = Z + Z_env` with `Z_env ≈ k_e + jω b_e`,
//! which is also written (`z_hand_*` in `frf.csv`) but is not what is judged: judging
//! `Z_hand` against `Z_d + Z_env` would hide the robot behind a stiff table. `Z` is
//! compared with the target `Z_d(jω) = K_d − M_d ω² + jω B_d` of the `[impedance]` axis.
//!
//! Both spectra are estimated with the hand's force as the reference (an instrument that
//! the loop cannot correlate with its own noise), in [`estimate`]:
//! - multisine: the DFT of each analysed period at the excited bins (exact, no window);
//!   `Z = Σ_p F_p / Σ_p X_p`, and the magnitude-squared coherence of the periods
//!   `γ² = |Σ H_p* Y_p|² / (Σ|H_p|² Σ|Y_p|²)` for `Y = X` and `Y = F_ext`, the smaller;
//! - chirp: Welch cross-spectra (Hann segments, half overlapping, each segment's mean
//!   removed) `Z = S_hF/S_hx`, `γ² = min(|S_hx|²/(S_hh S_xx), |S_hF|²/(S_hh S_FF))`.
//!
//! # Figures (metrics contract, "Frequency response")
//! Over the *judged* bins of the band: `γ² ≥` [`MIN_COHERENCE`] ("coherent") and a
//! relative standard error of at most [`MAX_REL_ERR`] ("accurate"):
//! `z_mag_err_db_max = max |20 log10 |Z/Z_d||`, `z_phase_err_deg_max = max |∠Z − ∠Z_d|`
//! (wrapped to ±180°); `z_band_hz` the highest judged frequency up to which every
//! judged bin is within [`BAND_MAG_DB`] and [`BAND_PHASE_DEG`] (the top of the band
//! when all are: a lower bound); `z_coherence_min` the lowest `γ²` of all bins in the
//! band. Identification ([`identify`]): `k_id_rel_err = (K̂ − K_d)/K_d` and likewise for
//! B and M.
//!
//! # Validity (metrics contract, "Validity of frequency-response figures")
//! A figure is reported only where it means what its name says ([`figures`]):
//! - **accuracy** (`z_rel_err_max`, `z_condition_max`, `z_periods_needed`): each bin's
//!   relative standard error from the spread of its periods; a bin above
//!   [`MAX_REL_ERR`] (in contact: where the robot's share of what the hand feels is
//!   small) is not judged, and with no bin left every judging figure is NaN with the
//!   reason;
//! - **distortion** (`z_distortion_db`): power at the multisine's unexcited lines; above
//!   [`MAX_DISTORTION_DB`] the band and the identification are NaN;
//! - **linearity** (`z_linearity_err_db`, `_deg`): `Z` of a second window at another
//!   amplitude; beyond [`MAX_LINEARITY_DB`] or [`MAX_LINEARITY_DEG`] the band and the
//!   identification are NaN;
//! - **activity** (`z_active_band_hz`, `z_re_min_n_s_m`): where the real part of the
//!   mechanical impedance `F/V = Z/(jω)`, `Im Z/ω`, is negative;
//! - **second order** (`id_fit_residual_rel`, `id_band_lo_hz`, `id_band_hi_hz`): above
//!   [`MAX_ID_RESIDUAL`] K̂, B̂, M̂ are NaN.
//!
//! # Prediction
//! [`predict`] computes the sampled-data linear prediction of `Z` from the arm's
//! linearisation at the excitation pose ([`linearise`]); `z_pred_err_db_max` and
//! `z_pred_err_deg_max` hold the measurement against it.

use nalgebra::{Complex, Vector3};

use crate::metrics::Metric;
use crate::record::Trace;
use implab_scenario::plan::excitation::{Excitation, Signal};

mod csv;
pub mod estimate;
pub mod figures;
pub mod identify;
pub mod linearise;
pub mod predict;

pub use csv::{read_csv, CsvRow, CSV_COLUMNS, CSV_HEADER};
pub use estimate::DISTORTION_FLOOR_DB;
pub use identify::Fit;
pub use linearise::Capture;

/// Coherence (magnitude squared) a bin needs to be judged.
pub const MIN_COHERENCE: f64 = 0.9;
/// Magnitude error bound of `z_band_hz`, dB.
pub const BAND_MAG_DB: f64 = 1.0;
/// Phase error bound of `z_band_hz`, degrees.
pub const BAND_PHASE_DEG: f64 = 10.0;
/// Largest accepted condition number of the equilibrated K–M normal matrix.
pub const MAX_FIT_CONDITION: f64 = 1e10;
/// Distortion level above which the band and the identification are NaN, dB: the
/// unexcited lines carry more than 0.1 % of the excited lines' power.
pub const MAX_DISTORTION_DB: f64 = -30.0;
/// Largest change of |Z| between the two amplitudes of the linearity check, dB (the
/// band's own magnitude bound: beyond it the band depends on the amplitude).
pub const MAX_LINEARITY_DB: f64 = BAND_MAG_DB;
/// Largest change of ∠Z between the two amplitudes, degrees (the band's phase bound).
pub const MAX_LINEARITY_DEG: f64 = BAND_PHASE_DEG;
/// Largest relative standard error of a judged bin: three standard errors (0.09, i.e.
/// 0.75 dB and 5.2°) stay inside the band's 1 dB / 10°.
pub const MAX_REL_ERR: f64 = 0.03;
/// Fewest analysed periods (multisine) or segments (chirp) whose spread states an
/// accuracy.
pub const MIN_SPREAD_PERIODS: usize = 3;
/// Largest normalised residual of the second-order fit (the share of the weighted
/// response it leaves unexplained) for which K̂, B̂, M̂ are reported.
pub const MAX_ID_RESIDUAL: f64 = 0.1;

/// The target impedance along the excited axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// M_d, kg.
    pub m_kg: f64,
    /// B_d, N·s/m.
    pub b_n_s_m: f64,
    /// K_d, N/m.
    pub k_n_m: f64,
}

impl Target {
    /// `Z_d(jω) = K − Mω² + jBω` at `f_hz`, N/m.
    #[must_use]
    pub fn z(&self, f_hz: f64) -> Complex<f64> {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        Complex::new(self.k_n_m - self.m_kg * w * w, self.b_n_s_m * w)
    }
}

/// One frequency bin of the estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bin {
    /// Frequency, Hz.
    pub f_hz: f64,
    /// Rendered impedance `F_ext/X`, N/m.
    pub z: Complex<f64>,
    /// Target `Z_d`, N/m.
    pub z_d: Complex<f64>,
    /// What the hand feels, `H/X`, N/m.
    pub z_hand: Complex<f64>,
    /// Magnitude-squared coherence, 0…1.
    pub coherence: f64,
    /// Relative standard error of `Z`, dimensionless: for a multisine from the spread
    /// of the periods, for a chirp from the coherence of its segments; NaN with fewer
    /// than [`MIN_SPREAD_PERIODS`] of them.
    pub rel_err: f64,
    /// The linear prediction of `Z` ([`predict`]), N/m, if made.
    pub z_pred: Option<Complex<f64>>,
    /// `Z` of the linearity window at the other amplitude, N/m, if any.
    pub z_lin: Option<Complex<f64>>,
}

impl Bin {
    /// `20 log10 |Z/Z_d|`, dB.
    #[must_use]
    pub fn mag_err_db(&self) -> f64 {
        20.0 * (self.z.norm() / self.z_d.norm()).log10()
    }

    /// `∠Z − ∠Z_d` wrapped to (−180°, 180°], degrees.
    #[must_use]
    pub fn phase_err_deg(&self) -> f64 {
        (self.z / self.z_d).arg().to_degrees()
    }

    /// Whether the bin is coherent enough to be judged (and finite).
    #[must_use]
    pub fn coherent(&self) -> bool {
        self.coherence >= MIN_COHERENCE && self.z.re.is_finite() && self.z.im.is_finite()
    }

    /// The real part of the mechanical impedance `F/V = Z/(jω)`, `Im Z/ω`: the
    /// rendering's equivalent damping at this frequency, N·s/m (negative: active).
    #[must_use]
    pub fn damping_n_s_m(&self) -> f64 {
        self.z.im / (2.0 * std::f64::consts::PI * self.f_hz)
    }

    /// Whether the bin is judged: coherent, and accurate (its relative standard error
    /// stated and at most [`MAX_REL_ERR`]).
    #[must_use]
    pub fn judged(&self) -> bool {
        self.coherent() && self.rel_err <= MAX_REL_ERR
    }

    /// `|Z_hand|/|Z|`: how much more the hand feels than the robot renders (1 in free
    /// space), dimensionless.
    #[must_use]
    pub fn condition(&self) -> f64 {
        self.z_hand.norm() / self.z.norm()
    }
}

/// The frequency-response figures of one run (the metrics contract's names).
#[derive(Debug, Clone, PartialEq)]
pub struct FrfMetrics {
    /// `z_mag_err_db_max`, dB.
    pub z_mag_err_db_max: Metric,
    /// `z_phase_err_deg_max`, degrees.
    pub z_phase_err_deg_max: Metric,
    /// `z_band_hz`, Hz.
    pub z_band_hz: Metric,
    /// `z_coherence_min`, dimensionless.
    pub z_coherence_min: Metric,
    /// `z_distortion_db`: power at the unexcited lines relative to the excited ones, dB.
    pub z_distortion_db: Metric,
    /// `z_linearity_err_db`: max |20 log10 |Z₁/Z₂|| between the two amplitudes, dB.
    pub z_linearity_err_db: Metric,
    /// `z_linearity_err_deg`: max |∠Z₁ − ∠Z₂| between the two amplitudes, degrees.
    pub z_linearity_err_deg: Metric,
    /// `z_active_band_hz`: lowest coherent frequency where Re(F/V) = Im Z/ω < 0, Hz.
    pub z_active_band_hz: Metric,
    /// `z_re_min_n_s_m`: min over the coherent bins of Re(F/V) = Im Z/ω, N·s/m.
    pub z_re_min_n_s_m: Metric,
    /// `z_condition_max`: max over the coherent bins of |Z_hand|/|Z|, dimensionless.
    pub z_condition_max: Metric,
    /// `z_rel_err_max`: max over the coherent bins of the relative standard error of Z.
    pub z_rel_err_max: Metric,
    /// `z_periods_needed`: periods (segments) for the worst coherent bin to reach
    /// [`MAX_REL_ERR`], count.
    pub z_periods_needed: Metric,
    /// `z_pred_err_db_max`: max over the coherent bins of |20 log10 |Z/Z_pred||, dB.
    pub z_pred_err_db_max: Metric,
    /// `z_pred_err_deg_max`: max over the coherent bins of |∠Z − ∠Z_pred|, degrees.
    pub z_pred_err_deg_max: Metric,
    /// `k_id_rel_err`, dimensionless.
    pub k_id_rel_err: Metric,
    /// `b_id_rel_err`, dimensionless.
    pub b_id_rel_err: Metric,
    /// `m_id_rel_err`, dimensionless.
    pub m_id_rel_err: Metric,
    /// `id_fit_residual_rel`: normalised residual of the second-order fit, dimensionless.
    pub id_fit_residual_rel: Metric,
    /// `id_band_lo_hz`: lowest frequency of the fit, Hz.
    pub id_band_lo_hz: Metric,
    /// `id_band_hi_hz`: highest frequency of the fit, Hz.
    pub id_band_hi_hz: Metric,
}

impl FrfMetrics {
    /// Every figure NaN with `reason`.
    #[must_use]
    pub fn nan(reason: &str) -> Self {
        let n = Metric::nan(reason);
        Self {
            z_mag_err_db_max: n.clone(),
            z_phase_err_deg_max: n.clone(),
            z_band_hz: n.clone(),
            z_coherence_min: n.clone(),
            z_distortion_db: n.clone(),
            z_linearity_err_db: n.clone(),
            z_linearity_err_deg: n.clone(),
            z_active_band_hz: n.clone(),
            z_re_min_n_s_m: n.clone(),
            z_condition_max: n.clone(),
            z_rel_err_max: n.clone(),
            z_periods_needed: n.clone(),
            z_pred_err_db_max: n.clone(),
            z_pred_err_deg_max: n.clone(),
            k_id_rel_err: n.clone(),
            b_id_rel_err: n.clone(),
            m_id_rel_err: n.clone(),
            id_fit_residual_rel: n.clone(),
            id_band_lo_hz: n.clone(),
            id_band_hi_hz: n,
        }
    }

    /// Writes the figures into the run's `metrics`.
    pub fn store(self, m: &mut crate::metrics::Metrics) {
        m.z_mag_err_db_max = self.z_mag_err_db_max;
        m.z_phase_err_deg_max = self.z_phase_err_deg_max;
        m.z_band_hz = self.z_band_hz;
        m.z_coherence_min = self.z_coherence_min;
        m.z_distortion_db = self.z_distortion_db;
        m.z_linearity_err_db = self.z_linearity_err_db;
        m.z_linearity_err_deg = self.z_linearity_err_deg;
        m.z_active_band_hz = self.z_active_band_hz;
        m.z_re_min_n_s_m = self.z_re_min_n_s_m;
        m.z_condition_max = self.z_condition_max;
        m.z_rel_err_max = self.z_rel_err_max;
        m.z_periods_needed = self.z_periods_needed;
        m.z_pred_err_db_max = self.z_pred_err_db_max;
        m.z_pred_err_deg_max = self.z_pred_err_deg_max;
        m.k_id_rel_err = self.k_id_rel_err;
        m.b_id_rel_err = self.b_id_rel_err;
        m.m_id_rel_err = self.m_id_rel_err;
        m.id_fit_residual_rel = self.id_fit_residual_rel;
        m.id_band_lo_hz = self.id_band_lo_hz;
        m.id_band_hi_hz = self.id_band_hi_hz;
    }
}

/// The estimate of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// The bins in the band, ascending frequency (of the first window).
    pub bins: Vec<Bin>,
    /// The figures.
    pub metrics: FrfMetrics,
    /// The second-order fit, when it could be made (its K̂, B̂, M̂ may still be NaN in
    /// the figures: the reasons are there).
    pub fit: Option<Fit>,
    /// Whether the window was in contact (the force from outside differs from the
    /// hand's): the prediction models free space only.
    pub in_contact: bool,
}

/// Why the frequency response cannot be estimated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrfError {
    /// The trace does not cover the analysed window (the run ended or diverged early).
    #[error(
        "the trace ends at {end_s:.3} s, before the end of the excitation window {need_s:.3} s"
    )]
    TooShort {
        /// Last sample time, s.
        end_s: f64,
        /// Needed end, s.
        need_s: f64,
    },
    /// A trace field has the wrong length.
    #[error("trace field {0} does not hold one entry per sample")]
    Field(&'static str),
    /// Non-finite samples in the analysed window.
    #[error("non-finite samples in the excitation window")]
    NonFinite,
}

/// Estimates the rendered impedance of a run along the excited axis and its figures
/// (the prediction's left NaN: [`Frf::set_prediction`]).
///
/// `dt_s` is the control period (the trace's sample spacing), s.
///
/// # Errors
/// [`FrfError`] when the trace does not hold the analysed windows.
pub fn estimate(
    trace: &Trace,
    ex: &Excitation,
    target: &Target,
    dt_s: f64,
) -> Result<Frf, FrfError> {
    let windows = ex.windows();
    let main = estimate::window(trace, ex, &windows[0], target, dt_s)?;
    let lin = match windows.get(1) {
        Some(w) => Some(estimate::window(trace, ex, w, target, dt_s)?),
        None => None,
    };
    let mut bins = main.bins.clone();
    if let Some(l) = &lin {
        for (b, o) in bins.iter_mut().zip(&l.bins) {
            b.z_lin = Some(o.z);
        }
    }
    let (metrics, fit) = figures::figures(&main, lin.as_ref(), target, ex.signal);
    Ok(Frf {
        bins,
        metrics,
        fit,
        in_contact: main.in_contact,
    })
}

impl Frf {
    /// Sets the prediction of `Z` at the bins (or the reason it is missing) and the
    /// figures that hold the measurement against it.
    pub fn set_prediction(&mut self, prediction: Result<Vec<Complex<f64>>, String>) {
        let prediction = if self.in_contact {
            Err("in contact: the prediction models free space only".to_owned())
        } else {
            prediction
        };
        match prediction {
            Ok(z) if z.len() == self.bins.len() => {
                for (b, zp) in self.bins.iter_mut().zip(z) {
                    b.z_pred = Some(zp);
                }
                let (db, deg) = figures::prediction_errors(&self.bins);
                self.metrics.z_pred_err_db_max = db;
                self.metrics.z_pred_err_deg_max = deg;
            }
            Ok(_) => {
                let n = Metric::nan("the prediction does not hold one value per bin");
                self.metrics.z_pred_err_db_max = n.clone();
                self.metrics.z_pred_err_deg_max = n;
            }
            Err(reason) => {
                let n = Metric::nan(format!("no prediction: {reason}"));
                self.metrics.z_pred_err_db_max = n.clone();
                self.metrics.z_pred_err_deg_max = n;
            }
        }
    }
}

/// The span of simulation time the estimate reads, s, with a second of margin
/// either side: a run that keeps only these samples (besides its last) gets
/// the same estimate as one that keeps its whole trace.
#[must_use]
pub fn window_s(ex: &Excitation) -> (f64, f64) {
    let lo = ex.start_s - 0.5 * ex.period_s;
    let hi = ex.end_s() + 0.5 * ex.period_s;
    (lo - 1.0, hi + 1.0)
}

/// Estimates the frequency response of a finished run and writes its figures into
/// `metrics` (the excited axis's target from `cfg`); `dt_s` is the control period, s;
/// `prediction` the linear loop of the run, or why there is none.
///
/// Returns the estimate, or `None` (with the figures NaN and the reason) when it cannot
/// be made.
pub fn apply(
    trace: &Trace,
    ex: &Excitation,
    cfg: &crate::metrics::MetricsConfig,
    dt_s: f64,
    prediction: Result<&predict::LoopModel, &str>,
    metrics: &mut crate::metrics::Metrics,
) -> Option<Frf> {
    let result = target_of(&cfg.m_d, &cfg.b_d, &cfg.k_d, cfg.active, ex.axis)
        .and_then(|t| estimate(trace, ex, &t, dt_s).map_err(|e| e.to_string()));
    match result {
        Ok(mut frf) => {
            let f: Vec<f64> = frf.bins.iter().map(|b| b.f_hz).collect();
            frf.set_prediction(match prediction {
                Ok(model) => model.rendered_impedance(&f).map_err(|e| e.to_string()),
                Err(reason) => Err(reason.to_owned()),
            });
            frf.metrics.clone().store(metrics);
            Some(frf)
        }
        Err(reason) => {
            FrfMetrics::nan(&reason).store(metrics);
            None
        }
    }
}

/// The target of the `[impedance]` axis `axis` (0…2) when it is compliant.
///
/// # Errors
/// A reason when the axis is not an impedance axis.
pub fn target_of(
    m: &Vector3<f64>,
    b: &Vector3<f64>,
    k: &Vector3<f64>,
    active: [bool; 3],
    axis: usize,
) -> Result<Target, String> {
    if !active[axis] {
        return Err(format!(
            "the excited task axis {} is not an impedance axis ([impedance] active)",
            ["x", "y", "z"][axis]
        ));
    }
    Ok(Target {
        m_kg: m[axis],
        b_n_s_m: b[axis],
        k_n_m: k[axis],
    })
}

/// Whether a signal of this family has unexcited lines to measure distortion at.
fn has_detection_lines(signal: Signal) -> bool {
    signal == Signal::Multisine
}

#[cfg(test)]
mod tests;
