//! Stability judged by the loop itself: the decay of the closed loop's response to a
//! short pulse from the virtual hand (`[perturbation]`,
//! [`implab_scenario::plan::perturbation`]).
//!
//! A point is run twice with the same seed, once without the pulses (the *baseline*)
//! and once with them. Everything the pulse did not cause (the plan's transients, the
//! sensor's noise, a contact that is still settling) is the same in both runs, bit for
//! bit, so the difference of the tool's true velocity along the pulse's axis `a`,
//! `r(t) = a·(v_pulsed − v_base)`, is the loop's response to the pulse alone. The
//! baseline's own motion along the axis, `b(t) = a·(v_base − v_d)`, says whether the loop
//! was at rest to begin with.
//!
//! Over the window `[t_k, t_k + W)` after a pulse starting at `t_k`, with the envelope
//! `E(t)` the RMS over sub-windows of `W/16`:
//!
//! - `A_pk` is the envelope's peak (the pulse's own response);
//! - the **tail** is the second half of the window, where the signals are detrended by
//!   their least-squares quadratic (a slow creep back to equilibrium, such as the
//!   target's own pole `K_d/B_d`, is not an oscillation); its decay rate `σ` is minus
//!   the slope of `ln E` fitted over the tail's sub-windows, 1/s;
//! - the response **decays** when the tail's last envelope is below
//!   `decay_to · A_pk` or `σ_r ≥ min_decay_per_s`;
//! - the loop is **at rest** when the baseline's detrended tail ends below
//!   [`REST_RATIO`]` · A_pk` or decays at `σ_b ≥ min_decay_per_s`.
//!
//! The verdict, first match: [`Verdict::Diverged`] (a run diverged or ended before the
//! window did); [`Verdict::NotPressing`] (a pulse during a planned contact before
//! which the baseline does not press: its mean normal force over the
//! [`PRESS_WINDOW_S`] before the pulse is below half the static force of the target
//! impedance on the surface, `K_d·k_e/(K_d + k_e)·depth` (the metrics contract's
//! oracle), or, where that is not known, it has not touched the surface at all: the
//! reference has not reached the surface, which is the contact layer's business, so
//! the window is not judged, unless the baseline lifts off the surface in the
//! [`PRESS_WINDOW_S`] before the pulse: then it bounces, [`Verdict::Bouncing`]);
//! [`Verdict::Bouncing`] (the pressing baseline lifts off the surface in the window while it moves by more than `decay_to` of the response's peak
//! (RMS over the window): with the plan at rest, only the loop's own oscillation can do
//! that); [`Verdict::Growing`] (the tail has not fallen below `decay_to` of the peak,
//! and the envelope's last quarter rises above its first or `σ_r ≤ −min_decay_per_s`); [`Verdict::Restless`] (the baseline is
//! not at rest: an oscillation the pulse did not start); [`Verdict::Sustained`] (the
//! response does not decay); else [`Verdict::Decaying`]. A point is stable when every
//! window is [`Verdict::Decaying`] or [`Verdict::NotPressing`].
//!
//! Contact loss and chatter are not part of the verdict; they are figures of their own
//! (the baseline run's `contact_loss_frac` and `contact_chatter`).

use implab_scenario::plan::perturbation::Perturbation;
use nalgebra::Vector3;

use crate::record::Trace;

/// The baseline's detrended tail must end below this fraction of the response's peak,
/// or decay, for the loop to be at rest.
pub const REST_RATIO: f64 = 0.5;

/// The stretch before a contact pulse over which the baseline's mean normal force
/// tells whether it presses, s (a few periods of a bounce).
pub const PRESS_WINDOW_S: f64 = 0.2;

/// Sub-windows per response window (the envelope's resolution).
pub const SUB_WINDOWS: usize = 16;

/// Envelope values below this fraction of the peak are the numerical floor: not fitted.
const FLOOR_FRAC: f64 = 1e-7;

/// What the response to one pulse did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The response decays and the loop was at rest: stable.
    Decaying,
    /// The response does not decay (a sustained oscillation, or one decaying more
    /// slowly than `min_decay_per_s`).
    Sustained,
    /// The response grows.
    Growing,
    /// The loop oscillates without the pulse (its baseline is not at rest).
    Restless,
    /// The baseline lifts off the surface during a static press: the loop bounces.
    Bouncing,
    /// A run diverged, or ended before the window did.
    Diverged,
    /// Contact was planned but the baseline did not touch the surface before the pulse:
    /// the window is not judged (the contact layer shows it).
    NotPressing,
}

impl Verdict {
    /// The word in the CSVs.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Decaying => "decaying",
            Verdict::Sustained => "sustained",
            Verdict::Growing => "growing",
            Verdict::Restless => "restless",
            Verdict::Bouncing => "bouncing",
            Verdict::Diverged => "diverged",
            Verdict::NotPressing => "not_pressing",
        }
    }

    /// Whether the verdict does not make the point unstable (decaying, or a contact
    /// window not judged).
    #[must_use]
    pub fn stable(self) -> bool {
        matches!(self, Verdict::Decaying | Verdict::NotPressing)
    }
}

/// The thresholds of the verdict (from `[perturbation]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Fraction of the peak the tail's envelope must end below (or decay).
    pub decay_to: f64,
    /// Smallest decay rate of a decaying tail, 1/s.
    pub min_decay_per_s: f64,
}

impl Criteria {
    /// The criteria of a `[perturbation]`.
    #[must_use]
    pub fn of(p: &Perturbation) -> Self {
        Criteria {
            decay_to: p.decay_to,
            min_decay_per_s: p.min_decay_per_s,
        }
    }
}

/// The response to one pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseResponse {
    /// The pulse's start, s.
    pub t0_s: f64,
    /// Whether contact was planned at the pulse's start.
    pub in_contact: bool,
    /// What the response did.
    pub verdict: Verdict,
    /// Peak of the response's envelope, m/s (NaN when not judged).
    pub peak_m_s: f64,
    /// The tail's last (detrended) envelope over the peak.
    pub tail_ratio: f64,
    /// Decay rate of the response's tail, 1/s (+∞: fell to the numerical floor).
    pub decay_per_s: f64,
    /// The baseline's last (detrended) tail envelope over the response's peak.
    pub rest_ratio: f64,
    /// Decay rate of the baseline's tail, 1/s.
    pub rest_decay_per_s: f64,
}

impl PulseResponse {
    /// A window that could not be judged (a run diverged or ended before it did).
    #[must_use]
    pub fn diverged(t0_s: f64, in_contact: bool) -> Self {
        PulseResponse {
            t0_s,
            in_contact,
            verdict: Verdict::Diverged,
            peak_m_s: f64::NAN,
            tail_ratio: f64::NAN,
            decay_per_s: f64::NAN,
            rest_ratio: f64::NAN,
            rest_decay_per_s: f64::NAN,
        }
    }
}

/// RMS of `x` over consecutive sub-windows of `dt` from `from` (`n` of them), with
/// their centre times; a sub-window without samples is left out.
fn envelope(t: &[f64], x: &[f64], from: f64, dt: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .filter_map(|i| {
            let (a, b) = (from + i as f64 * dt, from + (i + 1) as f64 * dt);
            let (mut s, mut k) = (0.0, 0usize);
            for (ti, xi) in t.iter().zip(x) {
                if *ti >= a - 1e-12 && *ti < b - 1e-12 {
                    s += xi * xi;
                    k += 1;
                }
            }
            (k > 0).then(|| (0.5 * (a + b), (s / k as f64).sqrt()))
        })
        .collect()
}

/// Minus the least-squares slope of `ln E` over the envelope values above `floor`, 1/s;
/// +∞ when fewer than three lie above it (the signal fell to the floor).
fn decay_rate(env: &[(f64, f64)], floor: f64) -> f64 {
    let pts: Vec<(f64, f64)> = env
        .iter()
        .filter(|p| p.1 > floor)
        .map(|&(t, e)| (t, e.ln()))
        .collect();
    if pts.len() < 3 {
        return f64::INFINITY;
    }
    let n = pts.len() as f64;
    let (mt, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mt) * (p.1 - my), b + (p.0 - mt).powi(2))
    });
    -sxy / sxx
}

/// `x` minus its least-squares quadratic in `t` (the samples given only).
fn detrended(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n < 4 {
        return x.to_vec();
    }
    let t0 = t.iter().sum::<f64>() / n as f64;
    let span = t
        .iter()
        .fold(0.0f64, |m, ti| m.max((ti - t0).abs()))
        .max(1e-12);
    // normal equations of a + b u + c u², u = (t − t0)/span ∈ [−1, 1]
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = Vector3::<f64>::zeros();
    for (ti, xi) in t.iter().zip(x) {
        let u = (ti - t0) / span;
        let phi = Vector3::new(1.0, u, u * u);
        m += phi * phi.transpose();
        rhs += phi * *xi;
    }
    let c = m.lu().solve(&rhs).unwrap_or_else(Vector3::zeros);
    t.iter()
        .zip(x)
        .map(|(ti, xi)| {
            let u = (ti - t0) / span;
            xi - (c[0] + c[1] * u + c[2] * u * u)
        })
        .collect()
}

/// The verdict of one window from the sampled response `r` (m/s), the baseline's own
/// motion `b` (m/s) at times `t` (s), whether the baseline lifted off the surface during
/// it, the pulse's start and the window's length (s); see the module docs.
#[must_use]
#[allow(clippy::too_many_arguments)] // the window's signals and its three times, as named
pub fn judge(
    t: &[f64],
    r: &[f64],
    b: &[f64],
    lift_off: bool,
    t0_s: f64,
    window_s: f64,
    in_contact: bool,
    crit: Criteria,
) -> PulseResponse {
    let dt = window_s / SUB_WINDOWS as f64;
    let env = envelope(t, r, t0_s, dt, SUB_WINDOWS);
    let peak = env.iter().map(|e| e.1).fold(0.0, f64::max);
    let quarter = (env.len() / 4).max(1);
    let early = env.iter().take(quarter).map(|e| e.1).fold(0.0, f64::max);
    let late = env
        .iter()
        .rev()
        .take(quarter)
        .map(|e| e.1)
        .fold(0.0, f64::max);
    // the tail: the second half, detrended
    let tail_from = t0_s + 0.5 * window_s;
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= tail_from - 1e-12 && t[i] < t0_s + window_s - 1e-12)
        .collect();
    let tt: Vec<f64> = idx.iter().map(|&i| t[i]).collect();
    let rt = detrended(&tt, &idx.iter().map(|&i| r[i]).collect::<Vec<_>>());
    let bt = detrended(&tt, &idx.iter().map(|&i| b[i]).collect::<Vec<_>>());
    let half = SUB_WINDOWS / 2;
    let env_r = envelope(&tt, &rt, tail_from, dt, half);
    let env_b = envelope(&tt, &bt, tail_from, dt, half);
    let floor = FLOOR_FRAC * peak;
    let sigma_r = decay_rate(&env_r, floor);
    let sigma_b = decay_rate(&env_b, floor);
    let ratio = |e: &[(f64, f64)]| e.last().map_or(f64::NAN, |l| l.1 / peak);
    let (tail, rest) = if peak > 0.0 {
        (ratio(&env_r), ratio(&env_b))
    } else {
        (0.0, 0.0)
    };
    // a tail already below `decay_to` of the peak has decayed: what is left is the
    // numerical floor or the slow creep the detrending leaves, and neither its fitted
    // slope nor the raw envelope's (which holds the creep) is growth
    let fallen = tail <= crit.decay_to;
    let decays = fallen || sigma_r >= crit.min_decay_per_s;
    let at_rest = rest <= REST_RATIO || sigma_b >= crit.min_decay_per_s;
    let growing = !fallen && (late > early || sigma_r <= -crit.min_decay_per_s);
    // the baseline's whole motion over the window, against the response's peak
    let moves = {
        let (mut s2, mut k) = (0.0, 0usize);
        for (ti, bi) in t.iter().zip(b) {
            if *ti >= t0_s - 1e-12 && *ti < t0_s + window_s - 1e-12 {
                s2 += bi * bi;
                k += 1;
            }
        }
        k > 0 && (s2 / k as f64).sqrt() > crit.decay_to * peak
    };
    let verdict = if lift_off && moves {
        Verdict::Bouncing
    } else if growing {
        Verdict::Growing
    } else if !at_rest {
        Verdict::Restless
    } else if !decays {
        Verdict::Sustained
    } else {
        Verdict::Decaying
    };
    PulseResponse {
        t0_s,
        in_contact,
        verdict,
        peak_m_s: peak,
        tail_ratio: tail,
        decay_per_s: sigma_r,
        rest_ratio: rest,
        rest_decay_per_s: sigma_b,
    }
}

/// The responses to every pulse of `p` from the baseline run's trace and the pulsed
/// run's (same scenario and seed), with the static normal force the target impedance
/// would press with, N (`None`: unknown); a window either trace does not reach (a run
/// that diverged stops) is [`Verdict::Diverged`]; see the module docs.
#[must_use]
pub fn responses(
    base: &Trace,
    pulsed: &Trace,
    p: &Perturbation,
    press_force_n: Option<f64>,
) -> Vec<PulseResponse> {
    let n = base.t_s.len().min(pulsed.t_s.len());
    let end = if n == 0 {
        f64::NEG_INFINITY
    } else {
        base.t_s[n - 1]
    };
    let a = p.direction;
    let t = &base.t_s[..n];
    let r: Vec<f64> = (0..n)
        .map(|i| a.dot(&(pulsed.v_m_s[i] - base.v_m_s[i])))
        .collect();
    let b: Vec<f64> = (0..n)
        .map(|i| a.dot(&(base.v_m_s[i] - base.v_d_m_s[i])))
        .collect();
    let crit = Criteria::of(p);
    p.at_s
        .iter()
        .map(|&t0| {
            let k0 = t.partition_point(|&ti| ti < t0 - 1e-12);
            let in_contact = base.planned_contact.get(k0).copied().unwrap_or(false);
            let t_end = t0 + p.window_s;
            // a run that diverged stopped early: a window it did not reach is not judged
            // (one that diverged later judges its earlier windows)
            let covered = end >= t_end - 1.5 * (t.get(1).map_or(0.0, |t1| t1 - t[0]));
            if !covered {
                return PulseResponse::diverged(t0, in_contact);
            }
            let f_n = &base.contact_normal_n[..n];
            let presses = match press_force_n {
                Some(f) => mean_over(t, f_n, t0 - PRESS_WINDOW_S, t0) >= 0.5 * f,
                None => touching(t, f_n, f64::NEG_INFINITY, t0),
            };
            if in_contact && !presses {
                // touching and leaving the surface again just before the pulse, with
                // the plan holding still: the contact bounces (an unstable contact's
                // limit cycle); never touching: the reference has not reached it
                let verdict = if lifts_off(t, f_n, t0 - PRESS_WINDOW_S, t0) {
                    Verdict::Bouncing
                } else {
                    Verdict::NotPressing
                };
                return PulseResponse {
                    verdict,
                    ..PulseResponse::diverged(t0, in_contact)
                };
            }
            let lift_off = in_contact && lifts_off(t, f_n, t0 - p.before_s, t_end);
            judge(t, &r, &b, lift_off, t0, p.window_s, in_contact, crit)
        })
        .collect()
}

/// The mean of `x` over the ticks in `[from, to)` (0 without one).
fn mean_over(t: &[f64], x: &[f64], from: f64, to: f64) -> f64 {
    let (mut s, mut k) = (0.0, 0usize);
    for (ti, xi) in t.iter().zip(x) {
        if *ti >= from - 1e-12 && *ti < to - 1e-12 {
            s += xi;
            k += 1;
        }
    }
    if k == 0 {
        0.0
    } else {
        s / k as f64
    }
}

/// Whether the normal force is positive at some tick in `[from, to)`.
fn touching(t: &[f64], f_n: &[f64], from: f64, to: f64) -> bool {
    t.iter()
        .zip(f_n)
        .any(|(ti, f)| *ti >= from - 1e-12 && *ti < to - 1e-12 && *f > 0.0)
}

/// Whether the normal force falls from positive to zero at some tick in `[from, to)`.
fn lifts_off(t: &[f64], f_n: &[f64], from: f64, to: f64) -> bool {
    t.windows(2)
        .zip(f_n.windows(2))
        .any(|(tw, fw)| tw[1] >= from && tw[1] < to && fw[0] > 0.0 && fw[1] <= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CRIT: Criteria = Criteria {
        decay_to: 0.01,
        min_decay_per_s: 1.0,
    };

    /// A 1 kHz time base over [0, 1) s.
    fn time() -> Vec<f64> {
        (0..1000).map(|i| i as f64 * 1e-3).collect()
    }

    /// `e^{−σ(t−t0)} sin(2π f (t−t0))` after `t0`, zero before.
    fn ringing(t: &[f64], t0: f64, sigma: f64, f: f64) -> Vec<f64> {
        t.iter()
            .map(|&ti| {
                if ti < t0 {
                    0.0
                } else {
                    let s = ti - t0;
                    (-sigma * s).exp() * (2.0 * std::f64::consts::PI * f * s).sin()
                }
            })
            .collect()
    }

    #[test]
    fn decay_rates_of_damped_and_growing_ringing() {
        let t = time();
        let quiet = vec![0.0; t.len()];
        for sigma in [-6.0, -2.0, 2.0, 6.0, 20.0] {
            let r = ringing(&t, 0.3, sigma, 40.0);
            let j = judge(&t, &r, &quiet, false, 0.3, 0.4, false, CRIT);
            // near the boundary (|σ| ≤ 6 /s) the fit recovers the rate within 10 %
            // (40 Hz in 25 ms sub-windows); a fast decay only needs its verdict
            if sigma.abs() <= 6.0 {
                assert!(
                    (j.decay_per_s - sigma).abs() < 0.1 * sigma.abs() + 0.2,
                    "σ = {sigma}: fitted {}",
                    j.decay_per_s
                );
            }
            let want = if sigma > 0.0 {
                Verdict::Decaying
            } else {
                Verdict::Growing
            };
            assert_eq!(j.verdict, want, "σ = {sigma}: {j:?}");
        }
    }

    #[test]
    fn a_tail_at_the_floor_is_not_growing() {
        let t = time();
        let quiet = vec![0.0; t.len()];
        // a fast decay to 1e-4 of the peak, then a faint rising ripple (σ = −4 /s)
        let r: Vec<f64> = ringing(&t, 0.3, 60.0, 30.0)
            .iter()
            .zip(ringing(&t, 0.3, -4.0, 45.0))
            .map(|(a, b)| a + 1e-5 * b)
            .collect();
        let j = judge(&t, &r, &quiet, false, 0.3, 0.4, false, CRIT);
        assert!(
            j.decay_per_s < -1.0 && j.tail_ratio < CRIT.decay_to,
            "{j:?}"
        );
        assert_eq!(j.verdict, Verdict::Decaying, "{j:?}");
    }

    #[test]
    fn a_sustained_oscillation_and_a_restless_baseline() {
        let t = time();
        let quiet = vec![0.0; t.len()];
        let r = ringing(&t, 0.3, 0.0, 40.0);
        assert_eq!(
            judge(&t, &r, &quiet, false, 0.3, 0.4, false, CRIT).verdict,
            Verdict::Sustained
        );
        // the response decays, but the loop oscillates on its own at the same level
        let r = ringing(&t, 0.3, 20.0, 40.0);
        let b: Vec<f64> = ringing(&t, 0.0, 0.0, 33.0);
        assert_eq!(
            judge(&t, &r, &b, false, 0.3, 0.4, false, CRIT).verdict,
            Verdict::Restless
        );
        assert_eq!(
            judge(&t, &r, &b, true, 0.3, 0.4, true, CRIT).verdict,
            Verdict::Bouncing
        );
    }

    #[test]
    fn a_slow_creep_is_not_an_oscillation() {
        let t = time();
        // the pulse's ringing plus a creep back at the target's slow pole (0.5 /s),
        // 5 % of the peak: the tail's detrended envelope is the ringing alone
        let r: Vec<f64> = ringing(&t, 0.3, 30.0, 25.0)
            .iter()
            .zip(&t)
            .map(|(x, &ti)| {
                x + if ti >= 0.3 {
                    -0.05 * (-0.5 * (ti - 0.3)).exp()
                } else {
                    0.0
                }
            })
            .collect();
        let creep: Vec<f64> = t.iter().map(|&ti| 0.2 * (-0.3 * ti).exp()).collect();
        let j = judge(&t, &r, &creep, false, 0.3, 0.4, false, CRIT);
        assert_eq!(j.verdict, Verdict::Decaying, "{j:?}");
    }

    #[test]
    fn detrending_removes_a_quadratic_exactly() {
        let t: Vec<f64> = (0..50).map(|i| 0.5 + i as f64 * 1e-3).collect();
        let x: Vec<f64> = t.iter().map(|ti| 3.0 - 2.0 * ti + 7.0 * ti * ti).collect();
        assert!(detrended(&t, &x).iter().all(|v| v.abs() < 1e-9));
    }
}
