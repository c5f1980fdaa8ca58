//! Linguistic values, membership functions and scaling.
//!
//! # Universe and scaling
//! Every fuzzy variable lives on the normalised universe `[−1, 1]`. A
//! physical input `x` with universe `[−X, X]` enters as
//! `x̂ = clamp(k_in·x, −1, 1)` with the *scaling factor* `k_in = 1/X`
//! ([`normalise`] takes `X`); inputs beyond the universe saturate (they are
//! then fully `NB` or `PB`). A normalised output `û ∈ [−1, 1]` leaves as
//! `u = k_out·û` with `k_out = U` the half-width of the output universe
//! ([`denormalise`]).
//!
//! # Membership functions
//! [`Partition7`] places the seven values at increasing peaks
//! `p_NB < p_NM < … < p_PB` in `[−1, 1]`:
//! - `NM … PM` are triangles rising from the previous peak to their own and
//!   falling to the next one;
//! - `NB` is a trapezoid (left shoulder): grade 1 for `x ≤ p_NB`, falling to 0
//!   at `p_NM`; `PB` mirrors it (grade 1 for `x ≥ p_PB`).
//!
//! Adjacent functions cross at grade ½ halfway between peaks, at most two are
//! non-zero at any `x`, and the grades sum to exactly 1 everywhere (a
//! Ruspini partition). The default [`Partition7::uniform`] has peaks
//! `−1, −⅔, −⅓, 0, ⅓, ⅔, 1`, so the shoulders' plateaus are the saturated
//! inputs `|x̂| ≥ 1` (the trapezoids' inner edges are the universe ends);
//! [`Partition7::new`] with `p_NB > −1` gives plateaus inside the universe.

use crate::error::ControlError;

/// The seven linguistic values, negative big … positive big.
#[allow(clippy::upper_case_acronyms)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Term {
    /// Negative big.
    NB,
    /// Negative medium.
    NM,
    /// Negative small.
    NS,
    /// Zero.
    ZO,
    /// Positive small.
    PS,
    /// Positive medium.
    PM,
    /// Positive big.
    PB,
}

impl Term {
    /// All values in order `NB … PB` (index 0 … 6).
    pub const ALL: [Term; 7] = [
        Term::NB,
        Term::NM,
        Term::NS,
        Term::ZO,
        Term::PS,
        Term::PM,
        Term::PB,
    ];

    /// Position in [`Term::ALL`] (`NB` = 0 … `PB` = 6).
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The value at `index` (0 … 6); `None` otherwise.
    #[must_use]
    pub fn from_index(index: usize) -> Option<Term> {
        Self::ALL.get(index).copied()
    }

    /// The two-letter name (`"NB"` … `"PB"`).
    #[must_use]
    pub fn name(self) -> &'static str {
        ["NB", "NM", "NS", "ZO", "PS", "PM", "PB"][self.index()]
    }

    /// Parse a two-letter name (also accepts `"Z"` and `"ZE"` for `ZO`).
    #[must_use]
    pub fn parse(s: &str) -> Option<Term> {
        match s {
            "NB" => Some(Term::NB),
            "NM" => Some(Term::NM),
            "NS" => Some(Term::NS),
            "ZO" | "ZE" | "Z" => Some(Term::ZO),
            "PS" => Some(Term::PS),
            "PM" => Some(Term::PM),
            "PB" => Some(Term::PB),
            _ => None,
        }
    }

    /// The mirror value (`NB ↔ PB`, `ZO ↔ ZO`).
    #[must_use]
    pub fn negate(self) -> Term {
        Self::ALL[6 - self.index()]
    }
}

/// One membership function on the normalised universe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MembershipShape {
    /// Trapezoid open to the left: 1 for `x ≤ top_end`, linear to 0 at `zero_at`.
    LeftShoulder {
        /// End of the plateau.
        top_end: f64,
        /// Where the grade reaches 0 (> `top_end`).
        zero_at: f64,
    },
    /// Triangle: 0 at `left`, 1 at `peak`, 0 at `right`.
    Triangle {
        /// Left foot.
        left: f64,
        /// Peak.
        peak: f64,
        /// Right foot.
        right: f64,
    },
    /// Trapezoid open to the right: 0 at `zero_at`, linear to 1 at `top_start`, 1 beyond.
    RightShoulder {
        /// Where the grade leaves 0 (< `top_start`).
        zero_at: f64,
        /// Start of the plateau.
        top_start: f64,
    },
}

impl MembershipShape {
    /// Grade of membership of `x` (in `[0, 1]`).
    #[must_use]
    pub fn grade(&self, x: f64) -> f64 {
        match *self {
            MembershipShape::LeftShoulder { top_end, zero_at } => {
                ((zero_at - x) / (zero_at - top_end)).clamp(0.0, 1.0)
            }
            MembershipShape::Triangle { left, peak, right } => {
                if x <= left || x >= right {
                    0.0
                } else if x <= peak {
                    (x - left) / (peak - left)
                } else {
                    (right - x) / (right - peak)
                }
            }
            MembershipShape::RightShoulder { zero_at, top_start } => {
                ((x - zero_at) / (top_start - zero_at)).clamp(0.0, 1.0)
            }
        }
    }
}

/// The (at most two) values of a [`Partition7`] with non-zero grade at an
/// input, `((index, grade), (index, grade))`, as [`Partition7::active`] gives them.
pub type Active = ((usize, f64), (usize, f64));

/// Seven membership functions `NB … PB` forming a partition of unity (see the
/// [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Partition7 {
    peaks: [f64; 7],
}

impl Default for Partition7 {
    fn default() -> Self {
        Self::uniform()
    }
}

impl Partition7 {
    /// Peaks at `−1, −⅔, −⅓, 0, ⅓, ⅔, 1`.
    #[must_use]
    pub fn uniform() -> Self {
        Self {
            peaks: core::array::from_fn(|i| (i as f64 - 3.0) / 3.0),
        }
    }

    /// Peaks `p_NB … p_PB`, strictly increasing, inside `[−1, 1]`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] otherwise.
    pub fn new(peaks: [f64; 7]) -> Result<Self, ControlError> {
        for (i, &p) in peaks.iter().enumerate() {
            if !(p.is_finite() && (-1.0..=1.0).contains(&p)) {
                return Err(ControlError::invalid(
                    format!("peaks[{i}]"),
                    p,
                    "must be in [-1, 1]",
                ));
            }
            if i > 0 && p <= peaks[i - 1] {
                return Err(ControlError::invalid(
                    format!("peaks[{i}]"),
                    p,
                    "peaks must be strictly increasing",
                ));
            }
        }
        Ok(Self { peaks })
    }

    /// The peaks `p_NB … p_PB`.
    #[must_use]
    pub fn peaks(&self) -> &[f64; 7] {
        &self.peaks
    }

    /// The membership function of `term`.
    #[must_use]
    pub fn shape(&self, term: Term) -> MembershipShape {
        let p = &self.peaks;
        match term.index() {
            0 => MembershipShape::LeftShoulder {
                top_end: p[0],
                zero_at: p[1],
            },
            6 => MembershipShape::RightShoulder {
                zero_at: p[5],
                top_start: p[6],
            },
            i => MembershipShape::Triangle {
                left: p[i - 1],
                peak: p[i],
                right: p[i + 1],
            },
        }
    }

    /// Grade of `x` in `term`.
    #[must_use]
    pub fn grade(&self, term: Term, x: f64) -> f64 {
        self.shape(term).grade(x)
    }

    /// Grades of `x` in all seven values, `NB … PB`; they sum to 1.
    #[must_use]
    pub fn fuzzify(&self, x: f64) -> [f64; 7] {
        let mut g = [0.0; 7];
        let ((i, a), (j, b)) = self.active(x);
        g[i] += a;
        g[j] += b;
        g
    }

    /// The (at most two) values with non-zero grade at `x`, as
    /// `((index, grade), (index + 1, 1 − grade))` for `x` between two peaks,
    /// or `((k, 1), (k, 0))` on a plateau / at a peak. Grades sum to 1.
    #[must_use]
    pub fn active(&self, x: f64) -> Active {
        let p = &self.peaks;
        if x.is_nan() || x <= p[0] {
            return ((0, 1.0), (0, 0.0));
        }
        if x >= p[6] {
            return ((6, 1.0), (6, 0.0));
        }
        let mut k = 0;
        while k < 5 && x >= p[k + 1] {
            k += 1;
        }
        // p[k] <= x < p[k+1]
        let lower = (p[k + 1] - x) / (p[k + 1] - p[k]);
        ((k, lower), (k + 1, 1.0 - lower))
    }
}

/// Map a physical value onto the normalised universe: `clamp(x / half_width, −1, 1)`
/// (scaling factor `1/half_width`; `half_width` > 0 in the value's units). NaN maps to 0.
#[must_use]
pub fn normalise(x: f64, half_width: f64) -> f64 {
    let v = x / half_width;
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-1.0, 1.0)
    }
}

/// Map a normalised output back: `half_width · clamp(u, −1, 1)`.
#[must_use]
pub fn denormalise(u: f64, half_width: f64) -> f64 {
    half_width * u.clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn grades_sum_to_one_across_the_universe() {
        for part in [
            Partition7::uniform(),
            Partition7::new([-0.8, -0.5, -0.2, 0.0, 0.1, 0.5, 0.9]).unwrap(),
        ] {
            for k in -1200..=1200 {
                let x = f64::from(k) / 1000.0;
                let all: f64 = Term::ALL.iter().map(|&t| part.grade(t, x)).sum();
                assert_relative_eq!(all, 1.0, epsilon = 1e-12);
                let fz = part.fuzzify(x);
                for t in Term::ALL {
                    assert_relative_eq!(fz[t.index()], part.grade(t, x), epsilon = 1e-12);
                }
                // At most two non-zero grades, adjacent.
                let nz: Vec<usize> = (0..7).filter(|&i| fz[i] > 0.0).collect();
                assert!(nz.len() <= 2 && (nz.len() < 2 || nz[1] == nz[0] + 1));
            }
        }
    }

    #[test]
    fn shapes_are_triangles_inside_and_trapezoids_at_the_ends() {
        let p = Partition7::uniform();
        let third = 1.0 / 3.0;
        // Triangles: 1 at the peak, ½ halfway, 0 at the neighbours' peaks.
        for i in 1..6 {
            let t = Term::from_index(i).unwrap();
            let c = p.peaks()[i];
            assert_relative_eq!(p.grade(t, c), 1.0);
            assert_relative_eq!(p.grade(t, c + third / 2.0), 0.5, epsilon = 1e-12);
            assert_relative_eq!(p.grade(t, c - third / 2.0), 0.5, epsilon = 1e-12);
            assert_eq!(p.grade(t, c + third + 1e-12), 0.0);
            assert!(matches!(p.shape(t), MembershipShape::Triangle { .. }));
        }
        // Shoulders: plateau at and beyond the ends.
        assert_eq!(p.grade(Term::NB, -1.0), 1.0);
        assert_eq!(p.grade(Term::NB, -5.0), 1.0);
        assert_relative_eq!(p.grade(Term::NB, -5.0 / 6.0), 0.5, epsilon = 1e-12);
        assert_eq!(p.grade(Term::PB, 3.0), 1.0);
        assert_eq!(p.grade(Term::PB, 0.5), 0.0);
        // Interior plateau with a non-uniform partition.
        let q = Partition7::new([-0.8, -0.5, -0.2, 0.0, 0.2, 0.5, 0.8]).unwrap();
        assert_eq!(q.grade(Term::NB, -0.9), 1.0);
        assert_eq!(q.grade(Term::NB, -0.8), 1.0);
        assert_relative_eq!(q.grade(Term::NB, -0.65), 0.5, epsilon = 1e-12);
        assert_eq!(q.grade(Term::PB, 0.85), 1.0);
        // Hand values.
        let ((i, a), (j, b)) = p.active(0.5);
        assert_eq!((i, j), (4, 5));
        assert_relative_eq!(a, 0.5, epsilon = 1e-12);
        assert_relative_eq!(b, 0.5, epsilon = 1e-12);
        let ((i, a), (j, b)) = p.active(0.1);
        assert_eq!((i, j), (3, 4));
        assert_relative_eq!(a, 0.7, epsilon = 1e-12);
        assert_relative_eq!(b, 0.3, epsilon = 1e-12);
    }

    #[test]
    fn scaling_and_terms() {
        assert_eq!(normalise(0.05, 0.1), 0.5);
        assert_eq!(normalise(-3.0, 0.1), -1.0);
        assert_eq!(normalise(f64::NAN, 0.1), 0.0);
        assert_eq!(denormalise(0.5, 20.0), 10.0);
        assert_eq!(denormalise(2.0, 20.0), 20.0);
        assert_eq!(Term::parse("PM"), Some(Term::PM));
        assert_eq!(Term::NB.negate(), Term::PB);
        assert_eq!(Term::from_index(3), Some(Term::ZO));
        assert_eq!(Term::ZO.name(), "ZO");
        assert!(Partition7::new([0.0, -0.1, 0.2, 0.3, 0.4, 0.5, 0.6]).is_err());
        assert!(Partition7::new([-2.0, -0.1, 0.2, 0.3, 0.4, 0.5, 0.6]).is_err());
    }
}
