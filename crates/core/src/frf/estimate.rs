//! The spectra of one excitation window: the bins of the rendered impedance, the
//! spread of the periods, and the multisine's unexcited lines.

use nalgebra::Complex;

use super::{Bin, FrfError, Target, MIN_SPREAD_PERIODS};
use crate::record::Trace;
use implab_scenario::plan::excitation::{Excitation, Signal, Window};

/// What one window gives.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct WindowEstimate {
    /// The bins in the band, ascending frequency.
    pub bins: Vec<Bin>,
    /// Analysed periods (multisine) or segments (chirp).
    pub periods: usize,
    /// The multisine's distortion level (see [`distortion_db`]), or why there is none.
    pub distortion_db: Result<Distortion, String>,
    /// Whether the force from outside differs from the hand's (a contact).
    pub in_contact: bool,
}

/// The distortion level of a multisine and how far the noise leaves it uncertain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Distortion {
    /// The estimate, dB (`z_distortion_db`).
    pub db: f64,
    /// The estimate less two of its standard errors from the noise, dB: above the
    /// stated level the distortion is there, not a noise draw.
    pub lower_db: f64,
}

/// The analysed signals: hand force `h`, displacement `x`, external force `f`.
struct Signals {
    h: Vec<f64>,
    x: Vec<f64>,
    f: Vec<f64>,
}

/// The floor of the distortion level, dB: the level reported when no detection line
/// carries power above its noise.
pub const DISTORTION_FLOOR_DB: f64 = -120.0;

/// Relative difference between the force from outside and the hand's above which the
/// window counts as in contact.
const CONTACT_REL: f64 = 1e-9;

/// `n` samples from the first one at or after `from_s`; `need_s` is the window's end
/// (for the error).
fn signals(
    trace: &Trace,
    ex: &Excitation,
    from_s: f64,
    n: usize,
    need_s: f64,
) -> Result<Signals, FrfError> {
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
            need_s,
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

/// The relative standard error of `Z = Σ w_p Z_p / Σ w_p` (the estimate as a weighted
/// mean of the records' `Z_p = F_p/X_p`, weights `w_p`): `√(P/(P−1)·Σ|w_p|²|Z_p − Z|²)
/// / (|Σ w_p|·|Z|)`, the standard error of the mean for equal weights. NaN with fewer
/// than [`MIN_SPREAD_PERIODS`] records.
fn rel_std_err(w: &[Complex<f64>], x: &[Complex<f64>], f: &[Complex<f64>]) -> f64 {
    let p = w.len();
    if p < MIN_SPREAD_PERIODS {
        return f64::NAN;
    }
    let sw: Complex<f64> = w.iter().sum();
    let z = w
        .iter()
        .zip(x)
        .zip(f)
        .map(|((w, x), f)| w * f / x)
        .sum::<Complex<f64>>()
        / sw;
    let spread: f64 = w
        .iter()
        .zip(x)
        .zip(f)
        .map(|((w, x), f)| w.norm_sqr() * (f / x - z).norm_sqr())
        .sum();
    (p as f64 / (p as f64 - 1.0) * spread).sqrt() / (sw.norm() * z.norm())
}

/// The relative standard error of a Welch estimate from `n` segments with coherence
/// `γ²`, `√((1 − γ²)/(2nγ²))` (Bendat and Piersol, *Random Data*, the normalised
/// random error of a frequency response): the segments of a chirp see different
/// frequencies, so their spread is not that of repeats. Half-overlapping segments are
/// not independent: a lower bound. NaN with fewer than [`MIN_SPREAD_PERIODS`].
fn chirp_rel_err(coherence: f64, n: usize) -> f64 {
    if n < MIN_SPREAD_PERIODS || coherence <= 0.0 {
        return f64::NAN;
    }
    ((1.0 - coherence).max(0.0) / (2.0 * n as f64 * coherence)).sqrt()
}

/// The estimate of one window of `ex`.
pub(super) fn window(
    trace: &Trace,
    ex: &Excitation,
    w: &Window,
    target: &Target,
    dt_s: f64,
) -> Result<WindowEstimate, FrfError> {
    match ex.signal {
        Signal::Multisine => multisine(trace, ex, w, target, dt_s),
        Signal::Chirp => welch(trace, ex, w, target, dt_s),
    }
}

fn in_contact(s: &Signals) -> bool {
    let peak = s.h.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    s.h.iter()
        .zip(&s.f)
        .any(|(h, f)| (h - f).abs() > CONTACT_REL * peak.max(f64::MIN_POSITIVE))
}

fn multisine(
    trace: &Trace,
    ex: &Excitation,
    w: &Window,
    target: &Target,
    dt_s: f64,
) -> Result<WindowEstimate, FrfError> {
    let np = (ex.period_s / dt_s).round() as usize;
    let periods = ((w.end_s - w.from_s) / ex.period_s).round() as usize;
    let s = signals(trace, ex, w.from_s, np * periods, w.end_s)?;
    let per = |y: &[f64], p: usize| mean_removed(&y[p * np..(p + 1) * np]);
    let recs: Vec<[Vec<f64>; 3]> = (0..periods)
        .map(|p| [per(&s.h, p), per(&s.x, p), per(&s.f, p)])
        .collect();
    let spec = |c: usize, bin: usize| -> Vec<Complex<f64>> {
        recs.iter().map(|r| dft(&r[c], None, bin)).collect()
    };
    let bins = ex
        .lines
        .iter()
        .map(|l| {
            let (h, x, f) = (spec(0, l.bin), spec(1, l.bin), spec(2, l.bin));
            let sum = |v: &[Complex<f64>]| v.iter().sum::<Complex<f64>>();
            let (sh, sx, sf) = (sum(&h), sum(&x), sum(&f));
            Bin {
                f_hz: l.f_hz,
                z: sf / sx,
                z_d: target.z(l.f_hz),
                z_hand: sh / sx,
                coherence: coherence(&h, &x).min(coherence(&h, &f)),
                // Z = ΣF/ΣX: the records' Z_p weighted by X_p
                rel_err: rel_std_err(&x, &x, &f),
                z_pred: None,
                z_lin: None,
            }
        })
        .collect();
    // the displacement's periodic power at every bin of the band: the power of its mean
    // spectrum over the periods less that mean's noise variance (estimated from the
    // spread of the periods), so that noise does not pass for distortion, and that
    // variance
    let [lo, hi] = ex.band_bins;
    let power: Vec<(usize, f64, f64)> = (lo..=hi)
        .map(|k| {
            let xs = spec(1, k);
            let p = periods as f64;
            let mean = xs.iter().sum::<Complex<f64>>() / p;
            let noise = if periods > 1 {
                xs.iter().map(|x| (x - mean).norm_sqr()).sum::<f64>() / (p * (p - 1.0))
            } else {
                0.0
            };
            (k, mean.norm_sqr() - noise, noise)
        })
        .collect();
    Ok(WindowEstimate {
        bins,
        periods,
        distortion_db: distortion_db(&power, &ex.unexcited_bins()),
        in_contact: in_contact(&s),
    })
}

/// The distortion level of a multisine, dB: `10 log10` of the mean `r̄` over its
/// unexcited bins `k` of `D_k/P_k`, where `D` is the displacement's periodic power at a
/// bin, `|X̄_k|² − N_k` (`X̄` its mean spectrum over the `P` periods, `N_k = s_k²/P` the
/// noise variance of that mean from the periods' spread `s_k²`: a periodic distortion
/// survives the averaging, the noise's share is taken out, unbiased: not clamped per
/// line), and `P_k` the mean of `D` at the nearest excited bin below and above `k` (the
/// one there is at an end of the band): each detection line against the response
/// around it, so that a response falling by orders of magnitude over the band weighs
/// every part of it alike. Noise alone leaves `r̄` a draw of standard error
/// `σ = √(Σ (N_k/P_k)²)/L` over the `L` lines (`|X̄_k|²` of noise alone is exponential,
/// its standard deviation its mean `N_k`); the lower figure is `r̄ − 2σ`. Both are
/// floored at [`DISTORTION_FLOOR_DB`] (no power above the noise).
///
/// `power` holds `(k, D_k, N_k)` for every bin of the band.
fn distortion_db(power: &[(usize, f64, f64)], unexcited: &[usize]) -> Result<Distortion, String> {
    if unexcited.is_empty() {
        return Err("every bin of the band is excited: no line to detect distortion".into());
    }
    let excited: Vec<(usize, f64)> = power
        .iter()
        .filter(|(k, _, _)| !unexcited.contains(k))
        .map(|&(k, d, _)| (k, d))
        .collect();
    let at = |k: usize| {
        power
            .iter()
            .find(|p| p.0 == k)
            .map_or((0.0, 0.0), |p| (p.1, p.2))
    };
    let (mut sum, mut var) = (0.0, 0.0);
    for &k in unexcited {
        let below = excited.iter().rev().find(|e| e.0 < k);
        let above = excited.iter().find(|e| e.0 > k);
        let reference = match (below, above) {
            (Some(a), Some(b)) => 0.5 * (a.1 + b.1),
            (Some(a), None) | (None, Some(a)) => a.1,
            (None, None) => return Err("no excited line in the band".into()),
        };
        if reference <= 0.0 {
            return Err("no response at the excited lines".into());
        }
        let (d, noise) = at(k);
        sum += d / reference;
        var += (noise / reference).powi(2);
    }
    let l = unexcited.len() as f64;
    let (mean, se) = (sum / l, var.sqrt() / l);
    let db = |r: f64| (10.0 * r.log10()).max(DISTORTION_FLOOR_DB);
    Ok(Distortion {
        db: db(mean),
        lower_db: db(mean - 2.0 * se),
    })
}

fn welch(
    trace: &Trace,
    ex: &Excitation,
    win: &Window,
    target: &Target,
    dt_s: f64,
) -> Result<WindowEstimate, FrfError> {
    let ns = (ex.period_s / dt_s).round() as usize;
    // half a segment of quiet before and after the sweep, so that its first and last
    // frequencies fall in the middle of a segment's window
    let from = (win.start_s - 0.5 * ex.period_s).max(0.0);
    let n = ((win.end_s + 0.5 * ex.period_s - from) / dt_s).round() as usize;
    let s = signals(trace, ex, from, n, win.end_s + 0.5 * ex.period_s)?;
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
    let bins = (k_lo.max(1)..=k_hi)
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
            let coherence = coherence(&h, &x).min(coherence(&h, &f));
            Bin {
                f_hz,
                z: shf / shx,
                z_d: target.z(f_hz),
                z_hand: shh / shx,
                coherence,
                rel_err: chirp_rel_err(coherence, recs.len()),
                z_pred: None,
                z_lin: None,
            }
        })
        .collect();
    Ok(WindowEstimate {
        bins,
        periods: starts.len(),
        distortion_db: Err("a chirp has no unexcited lines to measure distortion at".into()),
        in_contact: in_contact(&s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distortion_level_compares_each_detection_line_with_its_neighbours() {
        // excited bins 1, 3, 5 with powers 100, 1, 0.01 (a response falling fast);
        // detection bins 2 and 4 at 1 % of their neighbours' mean
        let p = [
            (1, 100.0, 0.0),
            (2, 0.01 * 50.5, 0.0),
            (3, 1.0, 0.0),
            (4, 0.01 * 0.505, 0.0),
            (5, 0.01, 0.0),
        ];
        let d = distortion_db(&p, &[2, 4]).unwrap();
        assert!((d.db + 20.0).abs() < 1e-9, "{d:?}");
        assert_eq!(d.db, d.lower_db);
        // a detection bin past the last excited one uses that one alone
        let d = distortion_db(&[(1, 4.0, 0.0), (2, 0.04, 0.0)], &[2]).unwrap();
        assert!((d.db + 20.0).abs() < 1e-9, "{d:?}");
        assert!(distortion_db(&p, &[]).is_err());
        // noise at the detection lines: the estimate stays (unbiased), the lower figure
        // falls by two standard errors (each line's noise 0.5 % of its reference: the
        // mean's standard error 0.5 %/√2); noise above the estimate floors the lower one
        let noisy = [
            (1, 100.0, 0.0),
            (2, 0.505, 0.2525),
            (3, 1.0, 0.0),
            (4, 0.00505, 0.002525),
            (5, 0.01, 0.0),
        ];
        let d = distortion_db(&noisy, &[2, 4]).unwrap();
        assert!((d.db + 20.0).abs() < 1e-9, "{d:?}");
        let lower = 10.0 * (0.01 - 2.0 * 0.005 / 2f64.sqrt()).log10();
        assert!((d.lower_db - lower).abs() < 1e-9, "{d:?} {lower}");
        let noisy = [(1, 100.0, 0.0), (2, 0.505, 5.0), (3, 1.0, 0.0)];
        let d = distortion_db(&noisy, &[2]).unwrap();
        assert_eq!(d.lower_db, DISTORTION_FLOOR_DB);
    }

    #[test]
    fn the_standard_error_of_equal_records_is_that_of_the_mean() {
        // Z_p = 1, 2, 3 with equal weights: mean 2, s = 1, standard error 1/√3
        let x = vec![Complex::new(1.0, 0.0); 3];
        let f: Vec<Complex<f64>> = [1.0, 2.0, 3.0]
            .iter()
            .map(|&v| Complex::new(v, 0.0))
            .collect();
        let e = rel_std_err(&x, &x, &f);
        assert!((e - 1.0 / 3f64.sqrt() / 2.0).abs() < 1e-12, "{e}");
        assert!(rel_std_err(&x[..2], &x[..2], &f[..2]).is_nan());
    }
}
