//! The limits of a region along one line of the map (fixed K_d, B_d searched): a
//! coarse log-spaced scan of the bracket, then a geometric bisection of every
//! interval whose ends disagree, until its ends differ by at most `1 + resolution`.
//!
//! Several predicates (stable, passive) share the evaluations: a point is evaluated
//! once, whichever predicate asked for it. The algorithm is deterministic: the points
//! it asks for depend only on the answers, so a resumed line asks for the same points
//! and finds them in its cache.

use std::collections::BTreeMap;

/// One limit of a region on a line: the predicate changes between `lo` and `hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// The last B_d with the predicate as below the limit, N·s/m.
    pub lo: f64,
    /// The first B_d with the predicate as above it, N·s/m.
    pub hi: f64,
    /// Whether the region starts here (false below, true above: a lower limit).
    pub rising: bool,
}

impl Limit {
    /// The limit's estimate: the geometric mean of its bracket, N·s/m.
    #[must_use]
    pub fn at(&self) -> f64 {
        (self.lo * self.hi).sqrt()
    }
}

/// What one predicate looks like along a line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Region {
    /// The limits found, in increasing B_d.
    pub limits: Vec<Limit>,
    /// The region's intervals on B_d, N·s/m: from a limit (or the bracket's end) to the
    /// next.
    pub intervals: Vec<(f64, f64)>,
}

impl Region {
    /// Total length of the region in decades of B_d.
    #[must_use]
    pub fn decades(&self) -> f64 {
        self.intervals.iter().map(|(a, b)| (b / a).log10()).sum()
    }

    /// Whether the region is at most one interval (a region with a boundary; two
    /// intervals or more: non-monotone along B_d).
    #[must_use]
    pub fn is_interval(&self) -> bool {
        self.intervals.len() <= 1
    }
}

/// A traced line: one [`Region`] per predicate and the points evaluated.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Line {
    /// One region per predicate, in the order given.
    pub regions: Vec<Region>,
    /// Every B_d evaluated with its predicates, increasing.
    pub points: Vec<(f64, Vec<bool>)>,
}

/// Why a line could not be traced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stopped;

/// Traces `predicates` predicates along the scan `scan` (increasing, N·s/m) to the
/// relative `resolution`; `eval(b_d)` gives every predicate at a point (`Err`: stop,
/// e.g. Ctrl-C or a point missing from a merge).
///
/// # Errors
/// [`Stopped`] when `eval` stops.
pub fn trace<F>(
    predicates: usize,
    scan: &[f64],
    resolution: f64,
    mut eval: F,
) -> Result<Line, Stopped>
where
    F: FnMut(f64) -> Result<Vec<bool>, Stopped>,
{
    let mut seen: BTreeMap<u64, (f64, Vec<bool>)> = BTreeMap::new();
    let mut ask =
        |b: f64, seen: &mut BTreeMap<u64, (f64, Vec<bool>)>| -> Result<Vec<bool>, Stopped> {
            if let Some((_, v)) = seen.get(&b.to_bits()) {
                return Ok(v.clone());
            }
            let v = eval(b)?;
            debug_assert_eq!(v.len(), predicates);
            seen.insert(b.to_bits(), (b, v.clone()));
            Ok(v)
        };
    let coarse: Vec<Vec<bool>> = scan
        .iter()
        .map(|&b| ask(b, &mut seen))
        .collect::<Result<_, _>>()?;
    let mut regions = Vec::new();
    for p in 0..predicates {
        let mut limits = Vec::new();
        for k in 0..scan.len().saturating_sub(1) {
            let (a, b) = (coarse[k][p], coarse[k + 1][p]);
            if a == b {
                continue;
            }
            let (mut lo, mut hi) = (scan[k], scan[k + 1]);
            while hi / lo > 1.0 + resolution {
                let mid = (lo * hi).sqrt();
                if ask(mid, &mut seen)?[p] == a {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            limits.push(Limit { lo, hi, rising: b });
        }
        let mut intervals = Vec::new();
        let mut start = coarse.first().is_some_and(|c| c[p]).then(|| scan[0]);
        for l in &limits {
            match (l.rising, start) {
                (true, _) => start = Some(l.at()),
                (false, Some(s)) => {
                    intervals.push((s, l.at()));
                    start = None;
                }
                (false, None) => {}
            }
        }
        if let (Some(s), Some(&end)) = (start, scan.last()) {
            intervals.push((s, end));
        }
        regions.push(Region { limits, intervals });
    }
    Ok(Line {
        regions,
        points: seen.into_values().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan() -> Vec<f64> {
        (0..7).map(|i| 10f64 * 10f64.powf(i as f64 * 0.5)).collect()
    }

    #[test]
    fn a_band_is_bisected_to_the_resolution() {
        // stable in (120, 4100); passive below 900
        let line = trace(2, &scan(), 0.05, |b| {
            Ok(vec![b > 120.0 && b < 4100.0, b < 900.0])
        })
        .unwrap();
        let st = &line.regions[0];
        assert_eq!(st.limits.len(), 2);
        for (l, truth) in st.limits.iter().zip([120.0, 4100.0]) {
            assert!(
                l.lo <= truth && truth <= l.hi && l.hi / l.lo <= 1.05,
                "{l:?}"
            );
        }
        assert!(st.is_interval());
        let (a, b) = st.intervals[0];
        assert!((a / 120.0 - 1.0).abs() < 0.05 && (b / 4100.0 - 1.0).abs() < 0.05);
        let pa = &line.regions[1];
        assert_eq!(pa.intervals.len(), 1);
        assert_eq!(pa.intervals[0].0, 10.0);
        // every evaluation counted once: 7 scan points, ≤ 5 bisections per limit
        assert!(line.points.len() <= 7 + 3 * 5, "{}", line.points.len());
    }

    #[test]
    fn two_intervals_are_not_monotone_and_stopping_stops() {
        let line = trace(1, &scan(), 0.05, |b| {
            Ok(vec![!(50.0..=2000.0).contains(&b)])
        })
        .unwrap();
        assert_eq!(line.regions[0].intervals.len(), 2);
        assert!(!line.regions[0].is_interval());
        let all = trace(1, &scan(), 0.05, |_| Ok(vec![true])).unwrap();
        assert_eq!(all.regions[0].intervals, vec![(10.0, 10000.0)]);
        assert!((all.regions[0].decades() - 3.0).abs() < 1e-12);
        let mut n = 0;
        assert_eq!(
            trace(1, &scan(), 0.05, |_| {
                n += 1;
                if n > 3 {
                    Err(Stopped)
                } else {
                    Ok(vec![true])
                }
            }),
            Err(Stopped)
        );
    }
}
