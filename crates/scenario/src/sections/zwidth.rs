//! `[zwidth]`: the stability and passivity map traced as a boundary (run by
//! `implab zwidth`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::Invalid;
use crate::kinds::InnerLoopKind;
use crate::number::num;
use crate::rules::positive;

/// The dotted key of the target stiffness along the contact normal (the map's x axis).
pub const ZWIDTH_K_D_KEY: &str = "impedance.stiffness_n_m[2]";
/// The dotted key of the target damping along the contact normal (the searched axis).
pub const ZWIDTH_B_D_KEY: &str = "impedance.damping_n_s_m[2]";

/// `[zwidth]` as written in a scenario: for every panel (inner loop × joints × control
/// period × table stiffness, in that order, the first slowest) and every K_d of a
/// log-spaced range, the stable and the passive limits on B_d are searched in a bracket
/// to a relative resolution. Each point is judged by `[perturbation]` (required).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ZwidthSection {
    /// The K_d range along the contact normal, [first, last], N/m.
    pub k_d_n_m: [f64; 2],
    /// Number of log-spaced K_d values over the range (≥ 2).
    pub k_d_steps: usize,
    /// The B_d bracket searched along the contact normal, [low, high], N·s/m.
    pub b_d_n_s_m: [f64; 2],
    /// Relative resolution of every limit: the bracket around a limit is narrowed until
    /// its ends differ by at most this factor minus one (0 < resolution ≤ 0.05).
    #[serde(default = "default_resolution")]
    pub resolution: f64,
    /// Coarse log-spaced B_d points per decade of the bracket, evaluated before the
    /// limits between them are bisected (≥ 1).
    #[serde(default = "default_scan")]
    pub scan_per_decade: usize,
    /// The inner loops (scenario spellings, e.g. `tdc`).
    pub inner: Vec<String>,
    /// Joint models: `false` rigid, `true` elastic (`world.joint_elastic`).
    #[serde(default = "default_joints")]
    pub joint_elastic: Vec<bool>,
    /// Control periods L, s (`sim.control_period_s`).
    pub control_period_s: Vec<f64>,
    /// Table stiffnesses k_e, N/m (`table.stiffness_n_m`).
    pub table_stiffness_n_m: Vec<f64>,
    /// Per inner loop (its scenario spelling), dotted scenario keys set on its panels:
    /// a tuning, e.g. `[zwidth.tuning.tdc]` with `"tdc.k1" = [...]`.
    #[serde(default)]
    pub tuning: BTreeMap<String, toml::Table>,
}

fn default_resolution() -> f64 {
    0.05
}

fn default_scan() -> usize {
    2
}

fn default_joints() -> Vec<bool> {
    vec![false]
}

impl ZwidthSection {
    /// Checks the section (`perturbation`: whether the scenario has a
    /// `[perturbation]`); the error names the key.
    ///
    /// # Errors
    /// `(key, message)` of the first bad value.
    pub fn validate(&self, perturbation: bool) -> Result<(), Invalid> {
        let key = |k: &str| format!("zwidth.{k}");
        if !perturbation {
            return Err((
                "zwidth".into(),
                "the map judges every point by the decay of its response to the pulses of \
                 [perturbation]; add that section"
                    .into(),
            ));
        }
        for v in self.k_d_n_m {
            positive(&key("k_d_n_m"), v)?;
        }
        if self.k_d_n_m[1] <= self.k_d_n_m[0] {
            return Err((key("k_d_n_m"), "needs first < last".into()));
        }
        if self.k_d_steps < 2 {
            return Err((key("k_d_steps"), "at least 2".into()));
        }
        for v in self.b_d_n_s_m {
            positive(&key("b_d_n_s_m"), v)?;
        }
        if self.b_d_n_s_m[1] <= self.b_d_n_s_m[0] * (1.0 + self.resolution) {
            return Err((
                key("b_d_n_s_m"),
                "needs low < high, wider than the resolution".into(),
            ));
        }
        if !(self.resolution > 0.0 && self.resolution <= 0.05) {
            return Err((
                key("resolution"),
                format!("must lie in (0, 0.05], got {}", num(self.resolution)),
            ));
        }
        if self.scan_per_decade == 0 {
            return Err((key("scan_per_decade"), "at least 1".into()));
        }
        if self.inner.is_empty() {
            return Err((key("inner"), "at least one inner loop".into()));
        }
        for i in &self.inner {
            if InnerLoopKind::from_key(i).is_none() {
                return Err((
                    key("inner"),
                    format!("unknown inner loop `{i}`; one of {}", InnerLoopKind::keys()),
                ));
            }
        }
        if self.joint_elastic.is_empty() {
            return Err((key("joint_elastic"), "at least one value".into()));
        }
        if self.control_period_s.is_empty() {
            return Err((key("control_period_s"), "at least one period".into()));
        }
        for &v in &self.control_period_s {
            positive(&key("control_period_s"), v)?;
        }
        if self.table_stiffness_n_m.is_empty() {
            return Err((key("table_stiffness_n_m"), "at least one stiffness".into()));
        }
        for &v in &self.table_stiffness_n_m {
            positive(&key("table_stiffness_n_m"), v)?;
        }
        for name in self.tuning.keys() {
            if !self.inner.contains(name) {
                return Err((
                    format!("zwidth.tuning.{name}"),
                    format!(
                        "a tuning for `{name}`, which is not one of zwidth.inner ({})",
                        self.inner.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The K_d values, N/m: log-spaced, the ends exact.
    #[must_use]
    pub fn k_d_values(&self) -> Vec<f64> {
        let [a, b] = self.k_d_n_m;
        let n = self.k_d_steps;
        (0..n)
            .map(|i| match i {
                0 => a,
                i if i == n - 1 => b,
                i => (a.ln() + (b.ln() - a.ln()) * i as f64 / (n - 1) as f64).exp(),
            })
            .collect()
    }

    /// The coarse scan of the B_d bracket, N·s/m: log-spaced, the ends exact, at least
    /// `scan_per_decade` per decade.
    #[must_use]
    pub fn b_d_scan(&self) -> Vec<f64> {
        let [a, b] = self.b_d_n_s_m;
        let decades = (b / a).log10();
        let n = ((decades * self.scan_per_decade as f64).ceil() as usize).max(1) + 1;
        (0..n)
            .map(|i| match i {
                0 => a,
                i if i == n - 1 => b,
                i => (a.ln() + (b.ln() - a.ln()) * i as f64 / (n - 1) as f64).exp(),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> ZwidthSection {
        ZwidthSection {
            k_d_n_m: [100.0, 10000.0],
            k_d_steps: 13,
            b_d_n_s_m: [10.0, 10000.0],
            resolution: 0.05,
            scan_per_decade: 2,
            inner: vec!["tdc".into(), "dbic".into()],
            joint_elastic: vec![false],
            control_period_s: vec![0.001],
            table_stiffness_n_m: vec![1e3, 1e6],
            tuning: BTreeMap::new(),
        }
    }

    #[test]
    fn values_are_log_spaced_with_exact_ends() {
        let s = section();
        let k = s.k_d_values();
        assert_eq!(k.len(), 13);
        assert_eq!((k[0], k[12]), (100.0, 10000.0));
        assert!((k[6] - 1000.0).abs() < 1e-9);
        let b = s.b_d_scan();
        assert_eq!(b.len(), 7);
        assert_eq!((b[0], b[6]), (10.0, 10000.0));
        assert!((b[2] - 100.0).abs() < 1e-9);
    }

    #[test]
    fn bad_sections_name_their_key() {
        let bad = |f: fn(&mut ZwidthSection), key: &str| {
            let mut s = section();
            f(&mut s);
            assert_eq!(s.validate(true).unwrap_err().0, key);
        };
        bad(|s| s.k_d_n_m = [100.0, 10.0], "zwidth.k_d_n_m");
        bad(|s| s.k_d_steps = 1, "zwidth.k_d_steps");
        bad(|s| s.b_d_n_s_m = [10.0, 10.2], "zwidth.b_d_n_s_m");
        bad(|s| s.resolution = 0.1, "zwidth.resolution");
        bad(|s| s.inner = vec!["pid".into()], "zwidth.inner");
        bad(|s| s.control_period_s = vec![], "zwidth.control_period_s");
        bad(
            |s| s.table_stiffness_n_m = vec![-1.0],
            "zwidth.table_stiffness_n_m",
        );
        bad(
            |s| {
                s.tuning.insert("joint_pd".into(), toml::Table::new());
            },
            "zwidth.tuning.joint_pd",
        );
        assert_eq!(section().validate(false).unwrap_err().0, "zwidth");
        section().validate(true).unwrap();
    }
}
