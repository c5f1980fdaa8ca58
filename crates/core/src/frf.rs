//! The impedance the robot renders, over frequency, from a run with a known
//! excitation ([`implab_scenario::plan::excitation`]).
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
//! the loop cannot correlate with its own noise):
//! - multisine: the DFT of each analysed period at the excited bins (exact, no window);
//!   `Z = Σ_p F_p / Σ_p X_p`, and the magnitude-squared coherence of the periods
//!   `γ² = |Σ H_p* Y_p|² / (Σ|H_p|² Σ|Y_p|²)` for `Y = X` and `Y = F_ext`, the smaller;
//! - chirp: Welch cross-spectra (Hann segments, half overlapping, each segment's mean
//!   removed) `Z = S_hF/S_hx`, `γ² = min(|S_hx|²/(S_hh S_xx), |S_hF|²/(S_hh S_FF))`.
//!
//! # Figures (metrics contract, "Frequency response")
//! Over the bins in the band with `γ² ≥` [`MIN_COHERENCE`] ("coherent"):
//! `z_mag_err_db_max = max |20 log10 |Z/Z_d||`, `z_phase_err_deg_max = max |∠Z − ∠Z_d|`
//! (wrapped to ±180°); `z_band_hz` the highest coherent frequency up to which every
//! coherent bin is within [`BAND_MAG_DB`] and [`BAND_PHASE_DEG`] (the top of the band
//! when all are: a lower bound); `z_coherence_min` the lowest `γ²` of all bins in the
//! band. Identification: weighted least squares over the coherent bins of
//! `Re Z = K − M ω²`, `Im Z = B ω`, each bin weighted by `1/|Z_d|` (every bin counts in
//! relative terms); `k_id_rel_err = (K̂ − K_d)/K_d` and likewise for B and M.

use std::path::Path;

use nalgebra::{Complex, Matrix2, Vector2, Vector3};

use crate::metrics::Metric;
use crate::record::Trace;
use implab_scenario::plan::excitation::{Excitation, Signal};

/// Coherence (magnitude squared) a bin needs to be judged.
pub const MIN_COHERENCE: f64 = 0.9;
/// Magnitude error bound of `z_band_hz`, dB.
pub const BAND_MAG_DB: f64 = 1.0;
/// Phase error bound of `z_band_hz`, degrees.
pub const BAND_PHASE_DEG: f64 = 10.0;
/// Largest accepted condition number of the equilibrated K–M normal matrix.
pub const MAX_FIT_CONDITION: f64 = 1e10;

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

    fn coherent(&self) -> bool {
        self.coherence >= MIN_COHERENCE
    }
}

/// The frequency-response figures of one run.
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
    /// `k_id_rel_err`, dimensionless.
    pub k_id_rel_err: Metric,
    /// `b_id_rel_err`, dimensionless.
    pub b_id_rel_err: Metric,
    /// `m_id_rel_err`, dimensionless.
    pub m_id_rel_err: Metric,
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
            k_id_rel_err: n.clone(),
            b_id_rel_err: n.clone(),
            m_id_rel_err: n,
        }
    }
}

/// The estimate of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// The bins in the band, ascending frequency.
    pub bins: Vec<Bin>,
    /// The figures.
    pub metrics: FrfMetrics,
    /// Identified (K̂ N/m, B̂ N·s/m, M̂ kg), when the fit succeeded.
    pub identified: Option<[f64; 3]>,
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

/// The analysed signals: hand force `h`, displacement `x`, external force `f`.
struct Signals {
    h: Vec<f64>,
    x: Vec<f64>,
    f: Vec<f64>,
}

/// Samples from the first one at or after `from_s` to the end of the window `to_s`.
fn signals(trace: &Trace, ex: &Excitation, from_s: f64, n: usize) -> Result<Signals, FrfError> {
    let len = trace.len();
    for (name, l) in [
        ("p_m", trace.p_m.len()),
        ("p_d_m", trace.p_d_m.len()),
        ("f_int_true", trace.f_int_true.len()),
    ] {
        if l != len {
            return Err(FrfError::Field(name));
        }
    }
    let i0 = trace
        .t_s
        .iter()
        .position(|&t| t >= from_s - 1e-9)
        .unwrap_or(len);
    if i0 + n > len {
        return Err(FrfError::TooShort {
            end_s: trace.t_s.last().copied().unwrap_or(0.0),
            need_s: ex.end_s(),
        });
    }
    let a = ex.direction;
    let r = i0..i0 + n;
    let s = Signals {
        h: trace.t_s[r.clone()]
            .iter()
            .map(|&t| ex.force_n(t))
            .collect(),
        x: r.clone()
            .map(|i| a.dot(&(trace.p_m[i] - trace.p_d_m[i])))
            .collect(),
        f: r.map(|i| -a.dot(&trace.f_int_true[i].fixed_rows::<3>(0).into_owned()))
            .collect(),
    };
    if s.x.iter().chain(&s.f).any(|v| !v.is_finite()) {
        return Err(FrfError::NonFinite);
    }
    Ok(s)
}

/// `Σ_n w_n y_n e^{−j2πkn/N}` over one record.
fn dft(y: &[f64], w: Option<&[f64]>, k: usize) -> Complex<f64> {
    let n = y.len() as f64;
    let step = -2.0 * std::f64::consts::PI * k as f64 / n;
    let rot = Complex::from_polar(1.0, step);
    let mut ph = Complex::new(1.0, 0.0);
    let mut acc = Complex::new(0.0, 0.0);
    for (i, &v) in y.iter().enumerate() {
        let wv = w.map_or(v, |w| w[i] * v);
        acc += ph * wv;
        ph *= rot;
        if i % 256 == 255 {
            // re-anchor the phasor to keep rounding from accumulating
            ph = Complex::from_polar(1.0, step * (i + 1) as f64);
        }
    }
    acc
}

fn mean_removed(y: &[f64]) -> Vec<f64> {
    let m = y.iter().sum::<f64>() / y.len() as f64;
    y.iter().map(|v| v - m).collect()
}

/// Estimates the rendered impedance of a run along the excited axis and its figures.
///
/// `dt_s` is the control period (the trace's sample spacing), s.
///
/// # Errors
/// [`FrfError`] when the trace does not hold the analysed window.
pub fn estimate(
    trace: &Trace,
    ex: &Excitation,
    target: &Target,
    dt_s: f64,
) -> Result<Frf, FrfError> {
    let bins = match ex.signal {
        Signal::Multisine => multisine_bins(trace, ex, target, dt_s)?,
        Signal::Chirp => welch_bins(trace, ex, target, dt_s)?,
    };
    let (metrics, identified) = figures(&bins, target);
    Ok(Frf {
        bins,
        metrics,
        identified,
    })
}

fn coherence(h: &[Complex<f64>], y: &[Complex<f64>]) -> f64 {
    let cross: Complex<f64> = h.iter().zip(y).map(|(a, b)| a.conj() * b).sum();
    let (shh, syy): (f64, f64) = (
        h.iter().map(|a| a.norm_sqr()).sum(),
        y.iter().map(|b| b.norm_sqr()).sum(),
    );
    if shh == 0.0 || syy == 0.0 {
        0.0
    } else {
        cross.norm_sqr() / (shh * syy)
    }
}

fn multisine_bins(
    trace: &Trace,
    ex: &Excitation,
    target: &Target,
    dt_s: f64,
) -> Result<Vec<Bin>, FrfError> {
    let np = (ex.period_s / dt_s).round() as usize;
    let (from, to) = ex.analysed_s();
    let periods = ((to - from) / ex.period_s).round() as usize;
    let s = signals(trace, ex, from, np * periods)?;
    let per = |y: &[f64], p: usize| mean_removed(&y[p * np..(p + 1) * np]);
    let recs: Vec<[Vec<f64>; 3]> = (0..periods)
        .map(|p| [per(&s.h, p), per(&s.x, p), per(&s.f, p)])
        .collect();
    Ok(ex
        .lines
        .iter()
        .map(|l| {
            let spec = |c: usize| -> Vec<Complex<f64>> {
                recs.iter().map(|r| dft(&r[c], None, l.bin)).collect()
            };
            let (h, x, f) = (spec(0), spec(1), spec(2));
            let sum = |v: &[Complex<f64>]| v.iter().sum::<Complex<f64>>();
            let (sh, sx, sf) = (sum(&h), sum(&x), sum(&f));
            Bin {
                f_hz: l.f_hz,
                z: sf / sx,
                z_d: target.z(l.f_hz),
                z_hand: sh / sx,
                coherence: coherence(&h, &x).min(coherence(&h, &f)),
            }
        })
        .collect())
}

fn welch_bins(
    trace: &Trace,
    ex: &Excitation,
    target: &Target,
    dt_s: f64,
) -> Result<Vec<Bin>, FrfError> {
    let ns = (ex.period_s / dt_s).round() as usize;
    // half a segment of quiet before and after the sweep, so that its first and last
    // frequencies fall in the middle of a segment's window
    let from = (ex.start_s - 0.5 * ex.period_s).max(0.0);
    let n = ((ex.end_s() + 0.5 * ex.period_s - from) / dt_s).round() as usize;
    let s = signals(trace, ex, from, n)?;
    let hop = (ns / 2).max(1);
    let starts: Vec<usize> = (0..)
        .map(|k| k * hop)
        .take_while(|&a| a + ns <= n)
        .collect();
    let w: Vec<f64> = (0..ns)
        .map(|i| 0.5 * (1.0 - (2.0 * std::f64::consts::PI * i as f64 / ns as f64).cos()))
        .collect();
    let seg = ns as f64 * dt_s;
    let [f_lo, f_hi] = ex.band_hz;
    let (k_lo, k_hi) = (
        (f_lo * seg - 1e-9).ceil() as usize,
        (f_hi * seg + 1e-9).floor() as usize,
    );
    let recs: Vec<[Vec<f64>; 3]> = starts
        .iter()
        .map(|&a| {
            let r = a..a + ns;
            [
                mean_removed(&s.h[r.clone()]),
                mean_removed(&s.x[r.clone()]),
                mean_removed(&s.f[r]),
            ]
        })
        .collect();
    Ok((k_lo.max(1)..=k_hi)
        .map(|k| {
            let spec = |c: usize| -> Vec<Complex<f64>> {
                recs.iter().map(|r| dft(&r[c], Some(&w), k)).collect()
            };
            let (h, x, f) = (spec(0), spec(1), spec(2));
            let cross = |a: &[Complex<f64>], b: &[Complex<f64>]| -> Complex<f64> {
                a.iter().zip(b).map(|(p, q)| p.conj() * q).sum()
            };
            let (shx, shf, shh) = (cross(&h, &x), cross(&h, &f), cross(&h, &h));
            let f_hz = k as f64 / seg;
            Bin {
                f_hz,
                z: shf / shx,
                z_d: target.z(f_hz),
                z_hand: shh / shx,
                coherence: coherence(&h, &x).min(coherence(&h, &f)),
            }
        })
        .collect())
}

/// The contract's figures from the bins.
fn figures(bins: &[Bin], target: &Target) -> (FrfMetrics, Option<[f64; 3]>) {
    let coherent: Vec<&Bin> = bins
        .iter()
        .filter(|b| b.coherent() && b.z.re.is_finite() && b.z.im.is_finite())
        .collect();
    let z_coherence_min = if bins.is_empty() {
        Metric::nan("no frequency bin in the band")
    } else {
        Metric::new(
            bins.iter()
                .map(|b| b.coherence)
                .fold(f64::INFINITY, f64::min),
        )
    };
    if coherent.is_empty() {
        let mut m = FrfMetrics::nan(&format!(
            "no bin of the band reaches coherence {MIN_COHERENCE}"
        ));
        m.z_coherence_min = z_coherence_min;
        return (m, None);
    }
    let max_of = |g: &dyn Fn(&Bin) -> f64| coherent.iter().map(|b| g(b).abs()).fold(0.0, f64::max);
    let mut band = None;
    for b in &coherent {
        if b.mag_err_db().abs() <= BAND_MAG_DB && b.phase_err_deg().abs() <= BAND_PHASE_DEG {
            band = Some(b.f_hz);
        } else {
            break;
        }
    }
    let z_band_hz = band.map_or_else(
        || {
            Metric::nan(format!(
                "the error exceeds {BAND_MAG_DB} dB or {BAND_PHASE_DEG}° already at the lowest \
                 coherent frequency {:.3} Hz",
                coherent[0].f_hz
            ))
        },
        Metric::new,
    );
    let (k_id, b_id, m_id, identified) = match fit(&coherent) {
        Ok([k, b, m]) => {
            let rel = |est: f64, want: f64, what: &str| {
                if want == 0.0 {
                    Metric::nan(format!("{what} is zero on the excited axis"))
                } else {
                    Metric::new((est - want) / want)
                }
            };
            (
                rel(k, target.k_n_m, "K_d"),
                rel(b, target.b_n_s_m, "B_d"),
                rel(m, target.m_kg, "M_d"),
                Some([k, b, m]),
            )
        }
        Err(e) => (
            Metric::nan(e.clone()),
            Metric::nan(e.clone()),
            Metric::nan(e),
            None,
        ),
    };
    (
        FrfMetrics {
            z_mag_err_db_max: Metric::new(max_of(&|b| b.mag_err_db())),
            z_phase_err_deg_max: Metric::new(max_of(&|b| b.phase_err_deg())),
            z_band_hz,
            z_coherence_min,
            k_id_rel_err: k_id,
            b_id_rel_err: b_id,
            m_id_rel_err: m_id,
        },
        identified,
    )
}

/// Weighted least squares `Re Z = K − Mω²`, `Im Z = Bω` (weights `1/|Z_d|`): [K, B, M].
fn fit(bins: &[&Bin]) -> Result<[f64; 3], String> {
    let mut distinct: Vec<f64> = bins.iter().map(|b| b.f_hz).collect();
    distinct.dedup();
    if distinct.len() < 2 {
        return Err("the fit needs at least two coherent frequencies".into());
    }
    let mut g = Matrix2::zeros();
    let mut rhs = Vector2::zeros();
    let (mut bw, mut bb) = (0.0, 0.0);
    for b in bins {
        let w = 2.0 * std::f64::consts::PI * b.f_hz;
        let wt = 1.0 / b.z_d.norm().max(f64::MIN_POSITIVE);
        let row = Vector2::new(wt, -wt * w * w);
        g += row * row.transpose();
        rhs += row * (wt * b.z.re);
        bw += (wt * w).powi(2);
        bb += wt * w * wt * b.z.im;
    }
    let scale = Vector2::new(1.0 / g[(0, 0)].sqrt(), 1.0 / g[(1, 1)].sqrt());
    let gs = Matrix2::from_diagonal(&scale) * g * Matrix2::from_diagonal(&scale);
    let eig = gs.symmetric_eigenvalues();
    let cond = eig.max() / eig.min().max(0.0);
    if !cond.is_finite() || cond > MAX_FIT_CONDITION {
        return Err(format!(
            "ill-conditioned K–M fit: condition number {cond:.3e} > {MAX_FIT_CONDITION:.0e}"
        ));
    }
    let km = gs
        .cholesky()
        .ok_or_else(|| "ill-conditioned K–M fit: singular normal matrix".to_owned())?
        .solve(&Vector2::from_fn(|i, _| scale[i] * rhs[i]))
        .component_mul(&scale);
    Ok([km[0], bb / bw, km[1]])
}

/// Estimates the frequency response of a finished run and writes its figures into
/// `metrics` (the excited axis's target from `cfg`); `dt_s` is the control period, s.
/// The span of simulation time the estimate reads, s, with a second of margin
/// either side: a run that keeps only these samples (besides its last) gets
/// the same estimate as one that keeps its whole trace.
#[must_use]
pub fn window_s(ex: &Excitation) -> (f64, f64) {
    let (from, to) = ex.analysed_s();
    let lo = from.min(ex.start_s - 0.5 * ex.period_s);
    let hi = to.max(ex.end_s() + 0.5 * ex.period_s);
    (lo - 1.0, hi + 1.0)
}

/// Returns the estimate, or `None` (with the figures NaN and the reason) when it cannot
/// be made.
pub fn apply(
    trace: &Trace,
    ex: &Excitation,
    cfg: &crate::metrics::MetricsConfig,
    dt_s: f64,
    metrics: &mut crate::metrics::Metrics,
) -> Option<Frf> {
    let result = target_of(&cfg.m_d, &cfg.b_d, &cfg.k_d, cfg.active, ex.axis)
        .and_then(|t| estimate(trace, ex, &t, dt_s).map_err(|e| e.to_string()));
    let (fm, frf) = match result {
        Ok(frf) => (frf.metrics.clone(), Some(frf)),
        Err(reason) => (FrfMetrics::nan(&reason), None),
    };
    metrics.z_mag_err_db_max = fm.z_mag_err_db_max;
    metrics.z_phase_err_deg_max = fm.z_phase_err_deg_max;
    metrics.z_band_hz = fm.z_band_hz;
    metrics.z_coherence_min = fm.z_coherence_min;
    metrics.k_id_rel_err = fm.k_id_rel_err;
    metrics.b_id_rel_err = fm.b_id_rel_err;
    metrics.m_id_rel_err = fm.m_id_rel_err;
    frf
}

impl Frf {
    /// The bins as CSV: `f_hz, z_mag_n_m, z_phase_deg, z_d_mag_n_m, z_d_phase_deg,
    /// mag_err_db, phase_err_deg, coherence, z_hand_mag_n_m, z_hand_phase_deg`.
    #[must_use]
    pub fn to_csv_string(&self) -> String {
        let header = CSV_HEADER.split(',').map(String::from).collect();
        let rows = self
            .rows()
            .into_iter()
            .map(|row| row.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>());
        crate::record::csv_text(std::iter::once(header).chain(rows))
    }

    /// The bins as the numbers of the rows of `frf.csv`, in the order of
    /// [`CSV_HEADER`].
    #[must_use]
    pub fn rows(&self) -> Vec<[f64; 10]> {
        self.bins
            .iter()
            .map(|b| {
                [
                    b.f_hz,
                    b.z.norm(),
                    b.z.arg().to_degrees(),
                    b.z_d.norm(),
                    b.z_d.arg().to_degrees(),
                    b.mag_err_db(),
                    b.phase_err_deg(),
                    b.coherence,
                    b.z_hand.norm(),
                    b.z_hand.arg().to_degrees(),
                ]
            })
            .collect()
    }

    /// Writes [`Frf::to_csv_string`] to `path`.
    ///
    /// # Errors
    /// I/O errors.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_csv_string())
    }
}

/// Header of `frf.csv`.
pub const CSV_HEADER: &str = "f_hz,z_mag_n_m,z_phase_deg,z_d_mag_n_m,z_d_phase_deg,mag_err_db,\
phase_err_deg,coherence,z_hand_mag_n_m,z_hand_phase_deg";

/// One row of a `frf.csv` read back: (f Hz, |Z| N/m, ∠Z °, |Z_d| N/m, ∠Z_d °, γ²).
pub type CsvRow = [f64; 6];

/// Reads `frf.csv` back (for plots).
///
/// # Errors
/// I/O errors and malformed rows, as text naming the file.
pub fn read_csv(path: &Path) -> Result<Vec<CsvRow>, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let header = rdr
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if !header.iter().eq(CSV_HEADER.split(',')) {
        return Err(format!("{}: not an frf.csv (header)", path.display()));
    }
    rdr.records()
        .map(|rec| {
            let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
            let line = rec.position().map_or(0, csv::Position::line);
            let v: Vec<f64> = rec
                .iter()
                .map(str::parse::<f64>)
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{}:{line}: {e}", path.display()))?;
            if v.len() != 10 {
                return Err(format!("{}:{line}: expected 10 fields", path.display()));
            }
            Ok([v[0], v[1], v[2], v[3], v[4], v[7]])
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use implab_scenario::ExcitationSection;
    use nalgebra::{Rotation3, Vector6};

    /// A trace of an ideal impedance `M ẍ + B ẋ + K x = h(t)` along z (free space),
    /// integrated with RK4 at 10 sub-steps per 1 ms sample.
    fn msd_trace(ex: &Excitation, m: f64, b: f64, k: f64, t_end: f64) -> Trace {
        let dt = 1e-3;
        let sub = 10;
        let h = dt / sub as f64;
        let n = (t_end / dt).round() as usize + 1;
        let mut tr = Trace::default();
        let (mut x, mut v) = (0.0, 0.0);
        let acc = |t: f64, x: f64, v: f64| (ex.force_n(t) - b * v - k * x) / m;
        let p_d = Vector3::new(0.5, 0.0, 0.3);
        for i in 0..n {
            let t = i as f64 * dt;
            tr.t_s.push(t);
            tr.p_d_m.push(p_d);
            tr.p_m.push(p_d + Vector3::new(0.0, 0.0, x));
            let mut w = Vector6::zeros();
            w[2] = -ex.force_n(t);
            tr.f_int_true.push(w);
            for s in 0..sub {
                let t0 = t + s as f64 * h;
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
        tr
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
            signal: signal.into(),
            band_hz: [1.0, 40.0],
            amplitude_n: 5.0,
            axis: "z".into(),
            start_s: 0.5,
            duration_s,
            settle_periods: settle,
            lines: 20,
            resolution_hz: None,
            segment_s: None,
        }
    }

    #[test]
    fn multisine_recovers_a_known_mass_spring_damper() {
        // the contact mode of the default target: M 2 kg, B 600 N·s/m, K 1000 N/m has a
        // slow pole at ≈ 1.7 /s, so six periods settle it
        let ex = section("multisine", 9.0, 6)
            .build(1e-3, Rotation3::identity())
            .unwrap();
        let (m, b, k) = (2.0, 600.0, 1000.0);
        let tr = msd_trace(&ex, m, b, k, 9.6);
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
        let tr = msd_trace(&ex, m, 0.5 * b, 1.2 * k, 9.6);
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
        let ex = s.build(1e-3, Rotation3::identity()).unwrap();
        let (m, b, k) = (2.0, 100.0, 1000.0);
        let tr = msd_trace(&ex, m, b, k, 20.1);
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
    }

    #[test]
    fn noise_lowers_the_coherence_and_a_short_trace_is_an_error() {
        let ex = section("multisine", 4.0, 1)
            .build(1e-3, Rotation3::identity())
            .unwrap();
        let mut tr = msd_trace(&ex, 2.0, 600.0, 1000.0, 4.6);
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
        let ex = section("multisine", 4.0, 1)
            .build(1e-3, Rotation3::identity())
            .unwrap();
        let tr = msd_trace(&ex, 2.0, 600.0, 1000.0, 4.6);
        let t = target(2.0, 600.0, 1000.0);
        let frf = estimate(&tr, &ex, &t, 1e-3).unwrap();
        let dir = std::env::temp_dir().join(format!("implab-frf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("frf.csv");
        frf.write_csv(&p).unwrap();
        let rows = read_csv(&p).unwrap();
        assert_eq!(rows.len(), frf.bins.len());
        assert_eq!(rows[0][0], frf.bins[0].f_hz);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
