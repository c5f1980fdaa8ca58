//! 7×7 rule tables and two-input Mamdani inference.
//!
//! A rule table maps the pair (value of input 1, value of input 2) to the
//! value of the output: row = input 1 (`NB … PB`), column = input 2. For
//! normalised inputs `(x̂₁, x̂₂)`:
//!
//! 1. fuzzify both (at most two values each are non-zero, see
//!    [`Partition7`]);
//! 2. each rule `IF x₁ is A AND x₂ is B THEN u is C` fires with strength
//!    `min(μ_A(x̂₁), μ_B(x̂₂))` (min for AND) — at most four rules fire;
//! 3. aggregation by `max`: the output value `C` gets `w_C = max` of the
//!    strengths of the rules concluding `C`;
//! 4. defuzzification ([`Defuzzifier`]):
//!    - [`Defuzzifier::WeightedAverage`] (default): `û = Σ w_C p_C / Σ w_C`
//!      with `p_C` the peak of the output set `C` (centre of sets with the
//!      peaks as centres; exact, cheap, `û` in `[p_NB, p_PB]`);
//!    - [`Defuzzifier::Centroid`]: the centroid of the aggregated set
//!      `μ(u) = max_C min(w_C, μ_C(u))` over the universe `[−1, 1]`, by the
//!      trapezoidal rule on [`CENTROID_SAMPLES`] equally spaced points
//!      (error `O(h²)`, `h = 2/(CENTROID_SAMPLES − 1)`).
//!
//! Both are bounded to `[−1, 1]`; both are allocation-free.

use super::membership::{Active, Partition7, Term};
use crate::error::ControlError;

/// Number of grid points of the centroid defuzzifier.
pub const CENTROID_SAMPLES: usize = 201;

/// How the aggregated output set becomes a number (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Defuzzifier {
    /// Weighted average of the output sets' peaks, weights = aggregated strengths.
    #[default]
    WeightedAverage,
    /// Centroid of the max-aggregated, min-clipped output sets over `[−1, 1]`.
    Centroid,
}

/// A 7×7 rule table: `table[i][j]` is the output value for input 1 = `Term::ALL[i]`
/// and input 2 = `Term::ALL[j]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RuleTable {
    table: [[Term; 7]; 7],
}

impl RuleTable {
    /// A table from its entries (rows: input 1 `NB … PB`; columns: input 2 `NB … PB`).
    #[must_use]
    pub const fn new(table: [[Term; 7]; 7]) -> Self {
        Self { table }
    }

    /// Parse seven rows of seven whitespace-separated names, e.g.
    /// `"PB PB PM PM PS ZO ZO"`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] (value = row index) for a row without
    /// exactly seven valid names.
    pub fn parse(rows: &[&str; 7]) -> Result<Self, ControlError> {
        let mut table = [[Term::ZO; 7]; 7];
        for (i, row) in rows.iter().enumerate() {
            let mut n = 0;
            for word in row.split_whitespace() {
                let t = Term::parse(word).ok_or_else(|| {
                    ControlError::invalid(
                        format!("rule row {i}: `{word}`"),
                        i as f64,
                        "not one of NB NM NS ZO PS PM PB",
                    )
                })?;
                if n < 7 {
                    table[i][n] = t;
                }
                n += 1;
            }
            if n != 7 {
                return Err(ControlError::invalid(
                    format!("rule row {i}"),
                    n as f64,
                    "must have exactly 7 entries",
                ));
            }
        }
        Ok(Self { table })
    }

    /// The entries.
    #[must_use]
    pub fn table(&self) -> &[[Term; 7]; 7] {
        &self.table
    }

    /// The output value of the rule `(a, b)`.
    #[must_use]
    pub fn consequent(&self, a: Term, b: Term) -> Term {
        self.table[a.index()][b.index()]
    }

    /// The table as text: a header row and one row per input-1 value (for docs and logs).
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut s = String::from("      NB NM NS ZO PS PM PB\n");
        for (i, row) in self.table.iter().enumerate() {
            s += Term::ALL[i].name();
            s += "  ";
            for t in row {
                s += " ";
                s += t.name();
            }
            s += "\n";
        }
        s
    }
}

/// A two-input, one-output Mamdani fuzzy inference system on normalised universes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fis2 {
    /// Membership functions of input 1 (rows of the table).
    pub in1: Partition7,
    /// Membership functions of input 2 (columns of the table).
    pub in2: Partition7,
    /// Membership functions of the output.
    pub out: Partition7,
    /// The rules.
    pub rules: RuleTable,
    /// The defuzzification method.
    pub defuzzifier: Defuzzifier,
}

impl Fis2 {
    /// Uniform partitions everywhere, weighted-average defuzzification.
    #[must_use]
    pub fn new(rules: RuleTable) -> Self {
        Self {
            in1: Partition7::uniform(),
            in2: Partition7::uniform(),
            out: Partition7::uniform(),
            rules,
            defuzzifier: Defuzzifier::WeightedAverage,
        }
    }

    /// Aggregated strength `w_C` of every output value `C` (`NB … PB`) for the
    /// normalised inputs `(x1, x2)` (saturated to the universe).
    #[must_use]
    pub fn strengths(&self, x1: f64, x2: f64) -> [f64; 7] {
        self.strengths_of(self.in1.active(x1), self.in2.active(x2))
    }

    /// [`strengths`](Self::strengths) from the inputs' active values
    /// ([`Partition7::active`] of `in1` and `in2`), e.g. shared by two systems
    /// with the same input partitions.
    #[must_use]
    pub fn strengths_of(&self, a: Active, b: Active) -> [f64; 7] {
        let mut w = [0.0f64; 7];
        for (i, mi) in [a.0, a.1] {
            for (j, mj) in [b.0, b.1] {
                let s = mi.min(mj);
                if s > 0.0 {
                    let c = self.rules.table[i][j].index();
                    w[c] = w[c].max(s);
                }
            }
        }
        w
    }

    /// Defuzzify aggregated strengths into a normalised output in `[−1, 1]`
    /// (0 if no rule fires).
    #[must_use]
    pub fn defuzzify(&self, w: &[f64; 7]) -> f64 {
        match self.defuzzifier {
            Defuzzifier::WeightedAverage => {
                let (mut num, mut den) = (0.0, 0.0);
                for (k, &wk) in w.iter().enumerate() {
                    num += wk * self.out.peaks()[k];
                    den += wk;
                }
                if den > 0.0 {
                    (num / den).clamp(-1.0, 1.0)
                } else {
                    0.0
                }
            }
            Defuzzifier::Centroid => {
                let h = 2.0 / (CENTROID_SAMPLES - 1) as f64;
                let (mut num, mut den) = (0.0, 0.0);
                for n in 0..CENTROID_SAMPLES {
                    let u = -1.0 + h * n as f64;
                    let mut mu: f64 = 0.0;
                    for (k, &wk) in w.iter().enumerate() {
                        if wk > 0.0 {
                            let g = self.out.grade(Term::ALL[k], u);
                            mu = mu.max(g.min(wk));
                        }
                    }
                    let weight = if n == 0 || n == CENTROID_SAMPLES - 1 {
                        0.5
                    } else {
                        1.0
                    };
                    num += weight * mu * u;
                    den += weight * mu;
                }
                if den > 0.0 {
                    (num / den).clamp(-1.0, 1.0)
                } else {
                    0.0
                }
            }
        }
    }

    /// Inference: normalised inputs → normalised output in `[−1, 1]`.
    #[must_use]
    pub fn infer(&self, x1: f64, x2: f64) -> f64 {
        self.defuzzify(&self.strengths(x1, x2))
    }

    /// [`infer`](Self::infer) from the inputs' active values (see
    /// [`strengths_of`](Self::strengths_of)). The weighted average visits
    /// only the (at most four) rules that fire instead of all seven output
    /// values: the same figure up to rounding.
    #[must_use]
    pub fn infer_of(&self, a: Active, b: Active) -> f64 {
        if self.defuzzifier != Defuzzifier::WeightedAverage {
            return self.defuzzify(&self.strengths_of(a, b));
        }
        let mut w = [0.0f64; 7];
        let mut fired = [0usize; 4];
        let mut n = 0;
        for (i, mi) in [a.0, a.1] {
            for (j, mj) in [b.0, b.1] {
                // grades are never NaN: min and max without NaN handling
                let s = if mi < mj { mi } else { mj };
                if s > 0.0 {
                    let c = self.rules.table[i][j].index();
                    if s > w[c] {
                        w[c] = s;
                    }
                    fired[n] = c;
                    n += 1;
                }
            }
        }
        let (mut num, mut den) = (0.0, 0.0);
        for &c in &fired[..n] {
            // each output value once, with its aggregated strength
            let wc = w[c];
            if wc > 0.0 {
                num += wc * self.out.peaks()[c];
                den += wc;
                w[c] = 0.0;
            }
        }
        if den > 0.0 {
            (num / den).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use Term::*;

    /// Output = the sum of the two inputs' indices, saturated: a "PD-like" table.
    fn sum_table() -> RuleTable {
        RuleTable::new(core::array::from_fn(|i| {
            core::array::from_fn(|j| Term::ALL[(i + j).saturating_sub(3).min(6)])
        }))
    }

    #[test]
    fn parse_and_print_round_trip() {
        let rows = [
            "NB NB NB NB NM NS ZO",
            "NB NB NB NM NS ZO PS",
            "NB NB NM NS ZO PS PM",
            "NB NM NS ZO PS PM PB",
            "NM NS ZO PS PM PB PB",
            "NS ZO PS PM PB PB PB",
            "ZO PS PM PB PB PB PB",
        ];
        let t = RuleTable::parse(&rows).unwrap();
        assert_eq!(t, sum_table());
        assert_eq!(t.consequent(ZO, PS), PS);
        let text = t.to_text();
        assert!(text.contains("ZO   NB NM NS ZO PS PM PB"), "{text}");
        assert!(RuleTable::parse(&["NB"; 7]).is_err());
        let mut bad = rows;
        bad[2] = "NB NB NM NS ZO PS XX";
        assert!(RuleTable::parse(&bad).is_err());
    }

    #[test]
    fn rule_firing_by_hand() {
        let fis = Fis2::new(sum_table());
        // x1 = 0.1: ZO 0.7, PS 0.3; x2 = 0.5: PS 0.5, PM 0.5.
        // Rules: (ZO,PS)→PS min .5; (ZO,PM)→PM .5; (PS,PS)→PM .3; (PS,PM)→PB .3.
        let w = fis.strengths(0.1, 0.5);
        let expect = [0.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.3];
        for k in 0..7 {
            assert_relative_eq!(w[k], expect[k], epsilon = 1e-12);
        }
        // Weighted average: (0.5·⅓ + 0.5·⅔ + 0.3·1)/1.3 = 0.8/1.3.
        assert_relative_eq!(fis.infer(0.1, 0.5), 0.8 / 1.3, epsilon = 1e-12);
    }

    #[test]
    fn inference_from_active_values_is_the_full_inference() {
        for defuzzifier in [Defuzzifier::WeightedAverage, Defuzzifier::Centroid] {
            let mut fis = Fis2::new(sum_table());
            fis.defuzzifier = defuzzifier;
            fis.in2 = Partition7::new([-0.9, -0.5, -0.2, 0.1, 0.3, 0.6, 0.95]).unwrap();
            for i in -25..=25 {
                for j in -25..=25 {
                    // both inputs beyond the universe at the ends, on peaks and between them
                    let (x1, x2) = (f64::from(i) / 21.0, f64::from(j) / 19.0);
                    let (a, b) = (fis.in1.active(x1), fis.in2.active(x2));
                    assert_relative_eq!(fis.infer_of(a, b), fis.infer(x1, x2), epsilon = 1e-15);
                }
            }
        }
    }

    #[test]
    fn centroid_by_hand() {
        // Single firing set ZO clipped at 1: symmetric triangle → centroid 0.
        let mut fis = Fis2::new(sum_table());
        fis.defuzzifier = Defuzzifier::Centroid;
        assert_relative_eq!(fis.infer(0.0, 0.0), 0.0, epsilon = 1e-12);
        // Only PB at strength 1: the right shoulder on [⅔, 1] inside the
        // universe, a right triangle from ⅔ to 1 → centroid at ⅔ + ⅔·⅓ = 8/9.
        let mut w = [0.0; 7];
        w[6] = 1.0;
        assert_relative_eq!(fis.defuzzify(&w), 8.0 / 9.0, epsilon = 1e-4);
        // PS and PM both at ½: clipped triangles form a trapezoid from 0 to 1
        // ... symmetric about ½ → centroid ½.
        let mut w = [0.0; 7];
        w[4] = 0.5;
        w[5] = 0.5;
        assert_relative_eq!(fis.defuzzify(&w), 0.5, epsilon = 1e-9);
        // Two sets at different strengths, hand integral: PS at 1 (triangle 0…⅔),
        // ZO at ½ clipped (trapezoid −⅓…⅓, top −⅙…⅙). Aggregated max on a fine
        // grid computed independently:
        let mut w = [0.0; 7];
        w[4] = 1.0;
        w[3] = 0.5;
        let p = Partition7::uniform();
        let (mut num, mut den) = (0.0, 0.0);
        for n in 0..=200_000 {
            let u = -1.0 + 2.0 * f64::from(n) / 200_000.0;
            let mu = p.grade(PS, u).max(p.grade(ZO, u).min(0.5));
            num += mu * u;
            den += mu;
        }
        assert_relative_eq!(fis.defuzzify(&w), num / den, epsilon = 1e-3);
    }

    #[test]
    fn outputs_are_bounded_and_odd_for_an_odd_table() {
        for defuzzifier in [Defuzzifier::WeightedAverage, Defuzzifier::Centroid] {
            let mut fis = Fis2::new(sum_table());
            fis.defuzzifier = defuzzifier;
            for i in -30..=30 {
                for j in -30..=30 {
                    let (x1, x2) = (f64::from(i) / 20.0, f64::from(j) / 20.0);
                    let u = fis.infer(x1, x2);
                    assert!((-1.0..=1.0).contains(&u));
                    assert_relative_eq!(fis.infer(-x1, -x2), -u, epsilon = 1e-9);
                }
            }
            assert_relative_eq!(
                fis.infer(5.0, 5.0),
                if defuzzifier == Defuzzifier::WeightedAverage {
                    1.0
                } else {
                    8.0 / 9.0
                },
                epsilon = 1e-4
            );
        }
    }
}
