//! `[sweep]`: grid and random axes over dotted keys.

use serde::{Deserialize, Serialize};

/// `[sweep]`: a deterministic set of runs around the base scenario.
///
/// Grid axes form a Cartesian product; random axes draw a value per run from
/// the run's own seed; every combination is repeated for `seeds` seeds.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// Replicates of every grid point with different seeds.
    #[serde(default = "one")]
    pub seeds: usize,
    /// Random draws per grid point (for the `random` axes).
    #[serde(default = "one")]
    pub samples: usize,
    /// Largest number of runs accepted without `--yes`.
    #[serde(default = "default_max_runs")]
    pub max_runs: usize,
    /// Grid axes.
    #[serde(default)]
    pub grid: Vec<GridAxis>,
    /// Random axes.
    #[serde(default)]
    pub random: Vec<RandomAxis>,
}

fn one() -> usize {
    1
}

fn default_max_runs() -> usize {
    10_000
}

/// One grid axis: either explicit `values`, or `from`/`to`/`steps` with `spacing`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GridAxis {
    /// Dotted scenario key, e.g. `table.stiffness_n_m` or `plan.table_position_m[2]`.
    pub key: String,
    /// Explicit values (numbers, strings or booleans).
    pub values: Option<Vec<toml::Value>>,
    /// First value of a range.
    pub from: Option<f64>,
    /// Last value of a range.
    pub to: Option<f64>,
    /// Number of values of a range (≥ 2).
    pub steps: Option<usize>,
    /// `linear` (default) or `log`.
    #[serde(default)]
    pub spacing: Spacing,
    /// Further keys set to the same value at every point of this axis (a linked
    /// axis, e.g. a design guess that follows the swept truth).
    #[serde(default)]
    pub link: Vec<String>,
}

/// Spacing of a grid range.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    /// Evenly spaced values.
    #[default]
    Linear,
    /// Evenly spaced logarithms (all values > 0).
    Log,
}

/// One random axis.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RandomAxis {
    /// Dotted scenario key.
    pub key: String,
    /// The distribution.
    pub distribution: Distribution,
    /// Lower bound (uniform).
    pub low: Option<f64>,
    /// Upper bound (uniform).
    pub high: Option<f64>,
    /// Mean (normal).
    pub mean: Option<f64>,
    /// Standard deviation (normal).
    pub std: Option<f64>,
}

/// Distribution of a random axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform on [low, high].
    Uniform,
    /// Normal with mean and std.
    Normal,
}

impl crate::kinds::Setting for Spacing {
    fn all() -> &'static [Self] {
        &[Spacing::Linear, Spacing::Log]
    }
    fn key(self) -> &'static str {
        match self {
            Spacing::Linear => "linear",
            Spacing::Log => "log",
        }
    }
    fn label(self) -> &'static str {
        self.key()
    }
}

impl crate::kinds::Setting for Distribution {
    fn all() -> &'static [Self] {
        &[Distribution::Uniform, Distribution::Normal]
    }
    fn key(self) -> &'static str {
        match self {
            Distribution::Uniform => "uniform",
            Distribution::Normal => "normal",
        }
    }
    fn label(self) -> &'static str {
        self.key()
    }
}
