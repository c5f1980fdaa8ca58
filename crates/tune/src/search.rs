//! The search: a seeded space-filling design, then a compass search from its
//! best point, every round's candidates evaluated in parallel.
//!
//! 1. **Design**: `n₀ = min(budget/2, 4d + 4)` points of the Halton sequence
//!    (bases 2, 3, 5) in the unit cube, each coordinate shifted by the same
//!    seeded offset modulo 1 (a Cranley–Patterson rotation: the seed moves the
//!    design, the design stays low-discrepancy), plus the cube's centre.
//! 2. **Compass search** (Kolda, Lewis and Torczon, SIAM Review 45(3), 2003)
//!    from the best evaluated point: its 2d neighbours at ±Δ along each axis
//!    (clipped to the cube), Δ = 1/4 at first; the best neighbour that beats
//!    the centre becomes the centre, else Δ halves; it stops when the budget
//!    is spent or Δ < 1/128.
//!
//! "Best" is [`Evaluation::better_than`]: feasible first, then the wider
//! band. Points are evaluated in a fixed order and compared in that order, so
//! the path does not depend on the thread count; an evaluation already in the
//! history (a resumed tuning) is taken from it, so a resumed tuning follows
//! the same path to the same result.

use crate::evaluate::{Candidate, Evaluation};

/// The smallest compass step; below it the search stops.
pub const MIN_STEP: f64 = 1.0 / 128.0;
/// The first compass step.
pub const FIRST_STEP: f64 = 0.25;

/// Evaluates batches of candidates (in parallel, from a history, …), in
/// their order.
pub trait Evaluator {
    /// The evaluations of `batch`, in its order.
    fn evaluate(&mut self, batch: &[Candidate]) -> Vec<Evaluation>;
}

/// The radical inverse of `i` in base `b`: the `i`-th Halton coordinate.
#[must_use]
pub fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The seeded design of `n` points in `d` dimensions (the centre first).
#[must_use]
pub fn design(d: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    const BASES: [u64; 6] = [2, 3, 5, 7, 11, 13];
    let mut state = seed ^ 0x7475_6e65_5f64_6573;
    let shift: Vec<f64> = (0..d)
        .map(|_| {
            // SplitMix64: one offset per axis
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64
        })
        .collect();
    let mut out = vec![vec![0.5; d]];
    for i in 1..n as u64 {
        out.push(
            (0..d)
                .map(|k| (radical_inverse(i, BASES[k % BASES.len()]) + shift[k]).fract())
                .collect(),
        );
    }
    out
}

/// The best evaluation of `evs` (the first of equals).
#[must_use]
pub fn best(evs: &[Evaluation]) -> Option<&Evaluation> {
    evs.iter().fold(None, |b: Option<&Evaluation>, e| match b {
        Some(b) if !e.better_than(b) => Some(b),
        _ => Some(e),
    })
}

/// Searches a loop's `d`-dimensional box with at most `budget` evaluations;
/// every evaluation, in the order made.
pub fn search(
    kind: implab_scenario::InnerLoopKind,
    d: usize,
    budget: usize,
    seed: u64,
    eval: &mut impl Evaluator,
) -> Vec<Evaluation> {
    let cand = |u: Vec<f64>| Candidate { kind, u };
    let n0 = (budget / 2).min(4 * d + 4).max(1);
    let mut all = eval.evaluate(
        &design(d, n0, seed)
            .into_iter()
            .map(cand)
            .collect::<Vec<_>>(),
    );
    let Some(mut centre) = best(&all).cloned() else {
        return all;
    };
    let mut step = FIRST_STEP;
    while all.len() < budget && step >= MIN_STEP {
        let mut batch: Vec<Candidate> = Vec::new();
        for k in 0..d {
            for s in [-1.0, 1.0] {
                let mut u = centre.candidate.u.clone();
                u[k] = (u[k] + s * step).clamp(0.0, 1.0);
                let known =
                    all.iter().any(|e| e.candidate.u == u) || batch.iter().any(|c| c.u == u);
                if !known {
                    batch.push(cand(u));
                }
            }
        }
        batch.truncate(budget - all.len());
        if batch.is_empty() {
            step /= 2.0;
            continue;
        }
        let evs = eval.evaluate(&batch);
        let moved = match best(&evs) {
            Some(b) if b.better_than(&centre) => {
                centre = b.clone();
                true
            }
            _ => false,
        };
        all.extend(evs);
        if !moved {
            step /= 2.0;
        }
    }
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use implab_scenario::InnerLoopKind;

    /// A smooth objective with its maximum band at u = (0.7, 0.2), feasible
    /// where u₀ > 0.3.
    struct Bowl(usize);

    impl Evaluator for Bowl {
        fn evaluate(&mut self, batch: &[Candidate]) -> Vec<Evaluation> {
            self.0 += batch.len();
            batch
                .iter()
                .map(|c| {
                    let (x, y) = (c.u[0], c.u[1]);
                    let band = 30.0 - 50.0 * ((x - 0.7).powi(2) + (y - 0.2).powi(2));
                    Evaluation {
                        candidate: c.clone(),
                        values: c.u.clone(),
                        band_free_hz: band,
                        band_contact_hz: band,
                        mag_err_free_db: 0.0,
                        phase_err_free_deg: 0.0,
                        tdc_margin: f64::NAN,
                        noise_frac: 0.0,
                        noise_joint: 0,
                        peak_frac: 0.0,
                        stable: true,
                        passive: true,
                        violation: (0.3 - x).max(0.0),
                        note: String::new(),
                    }
                })
                .collect()
        }
    }

    #[test]
    fn the_design_fills_the_cube_and_moves_with_its_seed() {
        let a = design(2, 12, 1);
        assert_eq!(a[0], vec![0.5, 0.5]);
        assert!(a.iter().flatten().all(|&v| (0.0..1.0).contains(&v)));
        assert_ne!(a, design(2, 12, 2));
        assert_eq!(a, design(2, 12, 1));
        assert!((radical_inverse(3, 2) - 0.75).abs() < 1e-15);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
    }

    #[test]
    fn the_search_finds_the_optimum_of_a_smooth_bowl_within_its_budget() {
        let mut bowl = Bowl(0);
        let evs = search(InnerLoopKind::Tdc, 2, 60, 7, &mut bowl);
        assert!(evs.len() <= 60 && bowl.0 == evs.len());
        let b = best(&evs).unwrap();
        assert!(b.feasible());
        assert!((b.candidate.u[0] - 0.7).abs() < 0.02, "{:?}", b.candidate.u);
        assert!((b.candidate.u[1] - 0.2).abs() < 0.02, "{:?}", b.candidate.u);
        // the same seed, the same path
        // (the candidates: an evaluation's NaN figures never compare equal)
        let again = search(InnerLoopKind::Tdc, 2, 60, 7, &mut Bowl(0));
        let path = |e: &[Evaluation]| e.iter().map(|e| e.candidate.clone()).collect::<Vec<_>>();
        assert_eq!(path(&evs), path(&again));
    }

    #[test]
    fn where_no_candidate_is_feasible_the_band_still_decides_among_equals() {
        // the same violation everywhere (a constraint nobody meets)
        struct Wall;
        impl Evaluator for Wall {
            fn evaluate(&mut self, batch: &[Candidate]) -> Vec<Evaluation> {
                let mut evs = Bowl(0).evaluate(batch);
                for e in &mut evs {
                    e.violation = 2.0;
                }
                evs
            }
        }
        let evs = search(InnerLoopKind::Tdc, 2, 60, 7, &mut Wall);
        let b = best(&evs).unwrap();
        assert!(!b.feasible());
        assert!((b.candidate.u[0] - 0.7).abs() < 0.05, "{:?}", b.candidate.u);
        assert!((b.candidate.u[1] - 0.2).abs() < 0.05, "{:?}", b.candidate.u);
    }
}
