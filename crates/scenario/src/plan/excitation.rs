//! `[excitation]`: a known force on the tool beyond the sensor (a "virtual
//! hand"), to measure the impedance the robot renders over frequency.
//!
//! ```toml
//! [excitation]
//! signal = "multisine"      # or "chirp" (logarithmic sweep)
//! band_hz = [1.0, 40.0]     # excited band, Hz
//! amplitude_n = 4.0         # peak force of the signal, N
//! axis = "z"                # task-frame axis (planned table frame) it pushes along
//! start_s = 5.0             # when the hand starts pushing, s
//! duration_s = 6.0          # how long, s
//! settle_periods = 2        # multisine: periods before the analysed ones (the first ramps in)
//! design = "odd"            # multisine: which bins are excited ("odd" or "log")
//! lines = 24                # multisine: the most excited DFT lines
//! resolution_hz = 1.0       # multisine: line spacing = 1 / period (default: band_hz[0])
//! segment_s = 4.0           # chirp: Welch segment length (default: 4 / band_hz[0])
//! linearity_amplitude_n = 1.0  # optional: a second window at this peak force
//! ```
//!
//! **Multisine.** `f(t) = s·e(τ)·Σ_k cos(2π f_k τ + φ_k)`, τ = t − start_s, with the
//! lines `f_k = n_k·resolution_hz` on the DFT grid of one period `T_p = 1/resolution_hz`
//! (a whole number of control periods), Schroeder phases `φ_k = −π k(k−1)/K` (low crest
//! factor), the scale `s` that makes the peak of one period `amplitude_n`, and the
//! envelope `e` a raised-cosine ramp over the first period (1 after it). `duration_s` must
//! be a whole number of periods, at least `settle_periods + 2`: the periods after the
//! settling ones are analysed (exact bins, no window, no leakage) and their spread gives
//! the coherence.
//!
//! **Which bins are excited** (`design`), of the bins `n` of the band
//! (`band_hz[0] ≤ n·resolution_hz ≤ band_hz[1]`):
//! - `odd` (default), an odd multisine with detection lines, as in system
//!   identification (Pintelon and Schoukens, *System Identification: A Frequency
//!   Domain Approach*, ch. 3 and 4): the odd bins are the candidates; of every three
//!   consecutive odd bins the middle one is left unexcited (`c_i` with `i mod 3 = 1`, the
//!   last candidate always excited), and so is every even bin. A linear system responds
//!   only at the excited bins; power at an unexcited one is nonlinear distortion (or
//!   noise and transients). The even bins see even-order distortion; the unexcited odd
//!   bins odd-order distortion, which an odd-only excitation leaves on odd bins (Coulomb
//!   friction is odd). With the band starting on bin 1 the unexcited odd bins are the odd
//!   multiples of 3, where every excited line's third harmonic falls. When more than
//!   `lines` candidates remain excited, `lines` of them are kept, log-spaced (the others
//!   unexcited too).
//! - `log`: up to `lines` log-spaced bins over the band (rounded to the grid; repeats
//!   merge, so fewer distinct lines may remain: 1–30 Hz at 1 Hz with `lines = 20` gives
//!   15); the other bins of the band are unexcited.
//!
//! **Chirp.** `f(t) = amplitude_n·sin(2π f_lo T/ln(f_hi/f_lo)·(exp(τ ln(f_hi/f_lo)/T) − 1))`
//! over `T = duration_s`, analysed with Welch's method (Hann segments of `segment_s`, half
//! overlapping) as the ratio of cross-spectra with the known force. A chirp has no
//! unexcited lines: its distortion cannot be measured.
//!
//! **Linearity check** (`linearity_amplitude_n`): a second window follows the first at
//! `start_s + duration_s`, as long, of the same signal scaled to that peak force (a
//! multisine continues its periods without a new ramp: its first `settle_periods` settle
//! the amplitude step; a chirp sweeps again). The figures come from the first window;
//! the second one's impedance is compared with it (`z_linearity_err_db`,
//! `z_linearity_err_deg`). The run must last until `start_s + 2·duration_s`.
//!
//! The force acts at the tool point along the task axis (`+axis` for a positive value).

use std::f64::consts::PI;

use crate::error::Invalid;
use crate::rules::positive;
use crate::sections::ExcitationSection;
use nalgebra::{Rotation3, Vector3};

pub use crate::kinds::{Design, Signal};

/// One analysis window of an excitation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Start of the window, s.
    pub start_s: f64,
    /// Start of the analysed part (after the settling periods of a multisine), s.
    pub from_s: f64,
    /// End of the window, s.
    pub end_s: f64,
    /// Peak force of the window, N.
    pub amplitude_n: f64,
}

/// One excited line of a multisine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// DFT bin of one period (the line's frequency is `bin / period_s`).
    pub bin: usize,
    /// Frequency, Hz.
    pub f_hz: f64,
    /// Amplitude, N.
    pub amplitude_n: f64,
    /// Phase, rad.
    pub phase_rad: f64,
}

/// A validated excitation, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// The signal family.
    pub signal: Signal,
    /// Excited band [f_lo, f_hi], Hz.
    pub band_hz: [f64; 2],
    /// Peak force, N.
    pub amplitude_n: f64,
    /// Task axis index (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// Unit direction of the force in the base frame.
    pub direction: Vector3<f64>,
    /// The task frame the axis is of (its rotation in the base frame).
    pub task_rot: Rotation3<f64>,
    /// Start, s.
    pub start_s: f64,
    /// Length, s.
    pub duration_s: f64,
    /// Multisine: the lines (empty for a chirp).
    pub lines: Vec<Line>,
    /// Multisine: period, s (the chirp: its Welch segment length, s).
    pub period_s: f64,
    /// Multisine: settling periods before the analysed ones.
    pub settle_periods: usize,
    /// Multisine: which bins are excited (`Log` for a chirp, unused).
    pub design: Design,
    /// Multisine: the DFT bins of the band, excited or not: `[first, last]`.
    pub band_bins: [usize; 2],
    /// Peak force of the second (linearity) window, N, if any.
    pub linearity_amplitude_n: Option<f64>,
}

impl ExcitationSection {
    /// Checks the section against the control period `period_s` (s); the error names
    /// the key.
    ///
    /// # Errors
    /// `(key, message)` of the first bad value.
    pub fn validate(&self, period_s: f64) -> Result<(), Invalid> {
        self.build(period_s, Rotation3::identity()).map(|_| ())
    }

    /// The excitation for a control period `period_s` (s) and a task frame `task_rot`.
    ///
    /// # Errors
    /// `(key, message)` of the first bad value.
    pub fn build(&self, period_s: f64, task_rot: Rotation3<f64>) -> Result<Excitation, Invalid> {
        let key = |k: &str| format!("excitation.{k}");
        let signal = self.signal;
        let [f_lo, f_hi] = self.band_hz;
        positive(&key("band_hz"), f_lo)?;
        positive(&key("band_hz"), f_hi)?;
        let nyquist = 0.5 / period_s;
        if f_hi <= f_lo || f_hi >= nyquist {
            return Err((
                key("band_hz"),
                format!(
                    "needs 0 < f_lo < f_hi < the control Nyquist frequency {nyquist} Hz, \
                     got [{f_lo}, {f_hi}]"
                ),
            ));
        }
        positive(&key("amplitude_n"), self.amplitude_n)?;
        let axis = self.axis.index();
        if !(self.start_s.is_finite() && self.start_s >= 0.0) {
            return Err((
                key("start_s"),
                format!("must be zero or positive, got {}", self.start_s),
            ));
        }
        positive(&key("duration_s"), self.duration_s)?;
        if let Some(a) = self.linearity_amplitude_n {
            positive(&key("linearity_amplitude_n"), a)?;
        }
        let design = self.design.unwrap_or(Design::Odd);
        let whole = |x: f64| (x - x.round()).abs() < 1e-6 * x.abs().max(1.0);
        let direction = task_rot * Vector3::ith(axis, 1.0);
        let base = Excitation {
            signal,
            band_hz: self.band_hz,
            amplitude_n: self.amplitude_n,
            axis,
            direction,
            task_rot,
            start_s: self.start_s,
            duration_s: self.duration_s,
            lines: Vec::new(),
            period_s: 0.0,
            settle_periods: self.settle_periods,
            design: Design::Log,
            band_bins: [0, 0],
            linearity_amplitude_n: self.linearity_amplitude_n,
        };
        match signal {
            Signal::Chirp => {
                let seg = self.segment_s.unwrap_or(4.0 / f_lo);
                positive(&key("segment_s"), seg)?;
                if 2.0 * seg > self.duration_s + 1e-9 {
                    return Err((
                        key("segment_s"),
                        format!(
                            "Welch needs at least two segments: segment_s {seg} s > duration_s/2"
                        ),
                    ));
                }
                if seg * f_lo < 1.0 - 1e-9 {
                    return Err((
                        key("segment_s"),
                        format!("a segment of {seg} s does not resolve f_lo = {f_lo} Hz"),
                    ));
                }
                Ok(Excitation {
                    period_s: seg,
                    ..base
                })
            }
            Signal::Multisine => {
                let res = self.resolution_hz.unwrap_or(f_lo);
                positive(&key("resolution_hz"), res)?;
                let period = 1.0 / res;
                if !whole(period / period_s) {
                    return Err((
                        key("resolution_hz"),
                        format!(
                            "the period 1/resolution_hz = {period} s must be a whole number of \
                             control periods ({period_s} s)"
                        ),
                    ));
                }
                if self.settle_periods == 0 {
                    return Err((
                        key("settle_periods"),
                        "at least 1 (the first period ramps the signal in)".into(),
                    ));
                }
                let periods = self.duration_s / period;
                if !whole(periods) || (periods.round() as usize) < self.settle_periods + 2 {
                    return Err((
                        key("duration_s"),
                        format!(
                            "must be a whole number of periods ({period} s), at least \
                             settle_periods + 2 = {}, got {periods:.3} periods",
                            self.settle_periods + 2
                        ),
                    ));
                }
                let (band_bins, lines) = multisine_lines(f_lo, f_hi, res, self.lines, design)
                    .map_err(|m| (key("lines"), m))?;
                let mut ex = Excitation {
                    period_s: period,
                    lines,
                    design,
                    band_bins,
                    ..base
                };
                ex.normalise_peak(period_s);
                Ok(ex)
            }
        }
    }
}

/// `n` indices into `0..len`, log-spaced over `from..=to` values `at(i)` (rounded to the
/// nearest index, repeats merged), ascending.
fn log_spaced(len: usize, n: usize, at: impl Fn(usize) -> f64) -> Vec<usize> {
    if n >= len {
        return (0..len).collect();
    }
    if n == 1 {
        return vec![0];
    }
    let (lo, hi) = (at(0).ln(), at(len - 1).ln());
    let mut picked: Vec<usize> = (0..n)
        .map(|i| {
            let target = lo + i as f64 / (n - 1) as f64 * (hi - lo);
            // the candidate nearest to the log-spaced target
            (0..len)
                .min_by(|&a, &b| {
                    (at(a).ln() - target)
                        .abs()
                        .total_cmp(&(at(b).ln() - target).abs())
                })
                .unwrap_or(0)
        })
        .collect();
    picked.dedup();
    picked
}

/// The bins of the band `[f_lo, f_hi]` at spacing `res` (`[first, last]`) and the excited
/// lines of `design` (at most `lines`), with Schroeder phases and equal (unit) amplitudes.
fn multisine_lines(
    f_lo: f64,
    f_hi: f64,
    res: f64,
    lines: usize,
    design: Design,
) -> Result<([usize; 2], Vec<Line>), String> {
    let (k_lo, k_hi) = ((f_lo / res - 1e-9).ceil(), (f_hi / res + 1e-9).floor());
    if k_hi < k_lo || k_lo < 1.0 {
        return Err(format!(
            "no DFT line of spacing {res} Hz lies in [{f_lo}, {f_hi}] Hz"
        ));
    }
    let (k_lo, k_hi) = (k_lo as usize, k_hi as usize);
    if lines == 0 {
        return Err("at least one line".into());
    }
    let bins: Vec<usize> = match design {
        Design::Log => {
            let mut bins: Vec<usize> = if lines == 1 {
                vec![k_lo]
            } else {
                (0..lines)
                    .map(|i| {
                        let r = i as f64 / (lines - 1) as f64;
                        ((k_lo as f64).ln() + r * ((k_hi as f64).ln() - (k_lo as f64).ln()))
                            .exp()
                            .round() as usize
                    })
                    .collect()
            };
            bins.dedup();
            bins
        }
        Design::Odd => {
            let odd: Vec<usize> = (k_lo..=k_hi).filter(|k| k % 2 == 1).collect();
            let last = odd.len().saturating_sub(1);
            let candidates: Vec<usize> = odd
                .iter()
                .enumerate()
                .filter(|&(i, _)| i % 3 != 1 || i == last)
                .map(|(_, &k)| k)
                .collect();
            if candidates.is_empty() {
                return Err(format!(
                    "no odd DFT bin of spacing {res} Hz lies in [{f_lo}, {f_hi}] Hz \
                     (design \"odd\" excites odd multiples of resolution_hz)"
                ));
            }
            log_spaced(candidates.len(), lines, |i| candidates[i] as f64)
                .into_iter()
                .map(|i| candidates[i])
                .collect()
        }
    };
    let n = bins.len() as f64;
    Ok((
        [k_lo, k_hi],
        bins.iter()
            .enumerate()
            .map(|(i, &bin)| {
                let k = (i + 1) as f64;
                Line {
                    bin,
                    f_hz: bin as f64 * res,
                    amplitude_n: 1.0,
                    phase_rad: -PI * k * (k - 1.0) / n,
                }
            })
            .collect(),
    ))
}

impl Excitation {
    /// Scales the multisine lines so that the peak over one period (sampled 16 times
    /// finer than the control period `dt` s) is `amplitude_n`.
    fn normalise_peak(&mut self, dt: f64) {
        let n = (self.period_s / dt * 16.0).round() as usize;
        let peak = (0..n)
            .map(|i| self.sum_of_lines(i as f64 * self.period_s / n as f64).abs())
            .fold(0.0, f64::max);
        if peak > 0.0 {
            let s = self.amplitude_n / peak;
            for l in &mut self.lines {
                l.amplitude_n *= s;
            }
        }
    }

    fn sum_of_lines(&self, tau: f64) -> f64 {
        self.lines
            .iter()
            .map(|l| l.amplitude_n * (2.0 * PI * l.f_hz * tau + l.phase_rad).cos())
            .sum()
    }

    /// End of the excitation (of its last window), s.
    #[must_use]
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s * self.windows().len() as f64
    }

    /// The analysis windows: the first at `amplitude_n`, then the linearity window, if any.
    #[must_use]
    pub fn windows(&self) -> Vec<Window> {
        let settle = match self.signal {
            Signal::Multisine => self.settle_periods as f64 * self.period_s,
            Signal::Chirp => 0.0,
        };
        std::iter::once(self.amplitude_n)
            .chain(self.linearity_amplitude_n)
            .enumerate()
            .map(|(i, amplitude_n)| {
                let start_s = self.start_s + i as f64 * self.duration_s;
                Window {
                    start_s,
                    from_s: start_s + settle,
                    end_s: start_s + self.duration_s,
                    amplitude_n,
                }
            })
            .collect()
    }

    /// The unexcited DFT bins of the band of a multisine (empty for a chirp), ascending.
    #[must_use]
    pub fn unexcited_bins(&self) -> Vec<usize> {
        if self.signal == Signal::Chirp {
            return Vec::new();
        }
        let [lo, hi] = self.band_bins;
        (lo..=hi)
            .filter(|k| self.lines.iter().all(|l| l.bin != *k))
            .collect()
    }

    /// The force along the task axis at time `t_s` (s), N (0 outside the windows).
    #[must_use]
    pub fn force_n(&self, t_s: f64) -> f64 {
        let mut tau = t_s - self.start_s;
        let mut scale = 1.0;
        if tau >= self.duration_s {
            if let Some(a) = self.linearity_amplitude_n {
                scale = a / self.amplitude_n;
                if self.signal == Signal::Chirp {
                    tau -= self.duration_s;
                } else if tau < 2.0 * self.duration_s {
                    // the periods continue: no new ramp
                    return scale * self.sum_of_lines(tau);
                }
            }
        }
        if !(0.0..self.duration_s).contains(&tau) {
            return 0.0;
        }
        scale
            * match self.signal {
                Signal::Multisine => {
                    let ramp = if tau < self.period_s {
                        0.5 * (1.0 - (PI * tau / self.period_s).cos())
                    } else {
                        1.0
                    };
                    ramp * self.sum_of_lines(tau)
                }
                Signal::Chirp => {
                    let [f0, f1] = self.band_hz;
                    let r = (f1 / f0).ln();
                    let t = self.duration_s;
                    self.amplitude_n * (2.0 * PI * f0 * t / r * ((tau * r / t).exp() - 1.0)).sin()
                }
            }
    }

    /// The force vector in the base frame at `t_s`, N.
    #[must_use]
    pub fn force_vec_n(&self, t_s: f64) -> Vector3<f64> {
        self.direction * self.force_n(t_s)
    }

    /// The analysed part of the first window (after the settling periods of a
    /// multisine), s: [from, to).
    #[must_use]
    pub fn analysed_s(&self) -> (f64, f64) {
        let w = self.windows()[0];
        (w.from_s, w.end_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(signal: &str) -> ExcitationSection {
        ExcitationSection {
            signal: signal.parse().unwrap(),
            band_hz: [1.0, 40.0],
            amplitude_n: 4.0,
            axis: crate::TranslationAxis::Z,
            start_s: 1.0,
            duration_s: 6.0,
            settle_periods: 2,
            lines: 24,
            design: None,
            linearity_amplitude_n: None,
            resolution_hz: None,
            segment_s: None,
        }
    }

    #[test]
    fn multisine_lines_are_on_the_grid_and_peak_is_the_amplitude() {
        let mut s = section("multisine");
        s.design = Some(Design::Log);
        let ex = s.build(0.001, Rotation3::identity()).unwrap();
        assert_eq!(ex.period_s, 1.0);
        assert!(ex.lines.len() >= 15, "{}", ex.lines.len());
        assert_eq!(ex.lines[0].bin, 1);
        assert_eq!(ex.lines.last().unwrap().bin, 40);
        for w in ex.lines.windows(2) {
            assert!(w[1].bin > w[0].bin);
        }
        // peak over the steady periods
        let peak = (0..4000)
            .map(|i| ex.force_n(3.0 + i as f64 * 0.00025).abs())
            .fold(0.0, f64::max);
        assert!((peak - 4.0).abs() < 0.05, "{peak}");
        // periodic after the ramp, zero outside the window
        assert!((ex.force_n(3.123) - ex.force_n(4.123)).abs() < 1e-9);
        assert_eq!(ex.force_n(0.5), 0.0);
        assert_eq!(ex.force_n(7.0), 0.0);
        // ramps in from zero
        assert!(ex.force_n(1.0).abs() < 1e-12);
        // Schroeder phases keep the crest factor (peak / rms) well below that of equal
        // phases, √(2·lines) (measured 2.64 for these 20 log-spaced lines)
        let rms = (ex
            .lines
            .iter()
            .map(|l| l.amplitude_n.powi(2) / 2.0)
            .sum::<f64>())
        .sqrt();
        let equal_phases = (2.0 * ex.lines.len() as f64).sqrt();
        assert!(4.0 / rms < 0.5 * equal_phases, "crest factor {}", 4.0 / rms);
    }

    #[test]
    fn the_odd_design_leaves_detection_lines() {
        // 1–30 Hz at 1 Hz: odd bins 1, 3, …, 29; the middle of every three (3, 9, 15,
        // 21, 27) and every even bin are unexcited
        let mut s = section("multisine");
        s.band_hz = [1.0, 30.0];
        let ex = s.build(0.001, Rotation3::identity()).unwrap();
        assert_eq!(ex.design, Design::Odd);
        let bins: Vec<usize> = ex.lines.iter().map(|l| l.bin).collect();
        assert_eq!(bins, [1, 5, 7, 11, 13, 17, 19, 23, 25, 29]);
        let unexcited = ex.unexcited_bins();
        assert_eq!(unexcited.len(), 30 - bins.len());
        for k in [2, 3, 9, 15, 21, 27, 30] {
            assert!(unexcited.contains(&k), "{k}");
        }
        // every excited line's third harmonic in the band is unexcited
        for b in bins.iter().map(|b| 3 * b).filter(|&h| h <= 30) {
            assert!(unexcited.contains(&b), "{b}");
        }
        // the peak is still the amplitude
        let peak = (0..4000)
            .map(|i| ex.force_n(3.0 + i as f64 * 0.00025).abs())
            .fold(0.0, f64::max);
        assert!((peak - 4.0).abs() < 0.05, "{peak}");
        // more candidates than lines: thinned, log-spaced, the ends kept
        s.lines = 4;
        let ex = s.build(0.001, Rotation3::identity()).unwrap();
        let bins: Vec<usize> = ex.lines.iter().map(|l| l.bin).collect();
        assert_eq!(bins.len(), 4);
        assert_eq!((bins[0], bins[3]), (1, 29));
        assert!(ex.unexcited_bins().contains(&5) || ex.unexcited_bins().contains(&7));
        // the log design, for comparison: 20 requested log-spaced lines are 15 distinct
        s.design = Some(Design::Log);
        s.lines = 20;
        let ex = s.build(0.001, Rotation3::identity()).unwrap();
        assert_eq!(ex.lines.len(), 15);
    }

    #[test]
    fn the_linearity_window_follows_at_its_amplitude() {
        let mut s = section("multisine");
        s.linearity_amplitude_n = Some(1.0);
        let ex = s.build(0.001, Rotation3::identity()).unwrap();
        let w = ex.windows();
        assert_eq!(w.len(), 2);
        assert_eq!((w[1].start_s, w[1].from_s, w[1].end_s), (7.0, 9.0, 13.0));
        assert_eq!(ex.end_s(), 13.0);
        // the same periodic signal, a quarter as strong, without a new ramp
        // (against the first window past its ramp, whole periods back)
        for t in [7.0, 7.31, 9.5, 12.99] {
            let back = if t < 11.0 { 4.0 } else { 8.0 };
            let a = ex.force_n(t);
            let b = ex.force_n(t - back);
            assert!((a - 0.25 * b).abs() < 1e-9, "{t}: {a} {b}");
        }
        assert_eq!(ex.force_n(13.0), 0.0);
        let mut s = section("chirp");
        s.duration_s = 8.0;
        s.linearity_amplitude_n = Some(2.0);
        let ex = s.build(0.001, Rotation3::identity()).unwrap();
        assert!((ex.force_n(10.3) - 0.5 * ex.force_n(2.3)).abs() < 1e-9);
        s.linearity_amplitude_n = Some(-1.0);
        assert_eq!(
            s.validate(0.001).unwrap_err().0,
            "excitation.linearity_amplitude_n"
        );
    }

    #[test]
    fn bad_sections_name_their_key() {
        let mut s = section("multisine");
        s.duration_s = 6.5;
        assert_eq!(s.validate(0.001).unwrap_err().0, "excitation.duration_s");
        let mut s = section("multisine");
        s.band_hz = [1.0, 600.0];
        assert_eq!(s.validate(0.001).unwrap_err().0, "excitation.band_hz");
        let mut s = section("multisine");
        s.resolution_hz = Some(0.3);
        assert_eq!(s.validate(0.001).unwrap_err().0, "excitation.resolution_hz");
        let mut s = section("chirp");
        s.segment_s = Some(4.0);
        assert_eq!(s.validate(0.001).unwrap_err().0, "excitation.segment_s");
        section("chirp").validate(0.001).unwrap_err(); // 4 s segments in 6 s
        let mut s = section("chirp");
        s.duration_s = 8.0;
        s.validate(0.001).unwrap();
    }

    #[test]
    fn chirp_sweeps_the_band_with_the_amplitude() {
        let mut s = section("chirp");
        s.duration_s = 8.0;
        let ex = s.build(0.001, Rotation3::identity()).unwrap();
        assert!(ex.force_n(1.0).abs() < 1e-12);
        let peak = (0..80000)
            .map(|i| ex.force_n(1.0 + i as f64 * 1e-4).abs())
            .fold(0.0, f64::max);
        assert!((peak - 4.0).abs() < 1e-3, "{peak}");
        // the direction is the task axis in the base frame
        let r = Rotation3::from_euler_angles(0.1, 0.0, 0.0);
        let ex = s.build(0.001, r).unwrap();
        assert!((ex.direction - r * Vector3::z()).norm() < 1e-12);
    }
}
