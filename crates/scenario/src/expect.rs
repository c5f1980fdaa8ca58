//! `[expect]`: bounds on a scenario's metrics, and the check that turns CI red
//! when a controller gets less accurate.
//!
//! ```toml
//! [expect]
//! imp_track_rms_m = "< 6e-5"     # measured 4.0e-5; margin +50 %
//! diverged = "== 0"
//! ```
//! Operators: `<`, `<=`, `>`, `>=`, `==`; a two-sided bound joins two of them
//! with `and` (`k_id_rel_err = "> -0.2 and < 0.2"`). A NaN figure fails every
//! bound.

use crate::contract::{LATE_NAMES, NAMES};
use crate::number::num;

/// One bound on one figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The figure's name (a metrics-contract name).
    pub metric: String,
    /// The comparison.
    pub op: Op,
    /// The value compared against.
    pub value: f64,
}

/// A comparison operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// Strictly below.
    Lt,
    /// At most.
    Le,
    /// Strictly above.
    Gt,
    /// At least.
    Ge,
    /// Equal.
    Eq,
}

impl Op {
    fn text(self) -> &'static str {
        match self {
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
            Op::Eq => "==",
        }
    }
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} {}", self.metric, self.op.text(), num(self.value))
    }
}

impl Bound {
    /// Whether a value satisfies the bound (NaN never does).
    #[must_use]
    pub fn holds(&self, v: f64) -> bool {
        match self.op {
            Op::Lt => v < self.value,
            Op::Le => v <= self.value,
            Op::Gt => v > self.value,
            Op::Ge => v >= self.value,
            Op::Eq => v == self.value,
        }
    }
}

/// Parses an `[expect]` table.
///
/// # Errors
/// `(key, message)` for an unknown figure or a malformed bound.
pub fn parse(table: &toml::Table) -> Result<Vec<Bound>, (String, String)> {
    parse_figures(table, "expect", &contract_figures(), "the metrics contract")
}

/// The figures a bound may name: every one of the metrics contract but the
/// text `diverge_reason`, and the final window's (`[metrics] late_window_s`).
#[must_use]
pub fn contract_figures() -> Vec<&'static str> {
    NAMES
        .iter()
        .chain(&LATE_NAMES)
        .copied()
        .filter(|&n| n != "diverge_reason")
        .collect()
}

/// Parses a table of bounds on the figures `names` (`what` names them in
/// errors); keys are reported as `{prefix}.{figure}`.
///
/// # Errors
/// `(key, message)` for an unknown figure or a malformed bound.
pub fn parse_figures(
    table: &toml::Table,
    prefix: &str,
    names: &[&str],
    what: &str,
) -> Result<Vec<Bound>, (String, String)> {
    let mut out = Vec::new();
    for (metric, v) in table {
        let key = format!("{prefix}.{metric}");
        if !names.contains(&metric.as_str()) {
            return Err((key, format!("`{metric}` is not a figure of {what}")));
        }
        let text = v
            .as_str()
            .ok_or_else(|| {
                (
                    key.clone(),
                    "a bound is a string such as \"< 5e-4\"".to_string(),
                )
            })?
            .trim();
        // a two-sided bound joins its sides with `and`: "> -0.2 and < 0.2"
        for part in text.split(" and ").map(str::trim) {
            let (op, value) = parse_side(part).map_err(|m| (key.clone(), m))?;
            out.push(Bound {
                metric: metric.clone(),
                op,
                value,
            });
        }
    }
    Ok(out)
}

/// One side of a bound: an operator and a finite number.
fn parse_side(text: &str) -> Result<(Op, f64), String> {
    let (op, rest) = [
        ("<=", Op::Le),
        (">=", Op::Ge),
        ("==", Op::Eq),
        ("<", Op::Lt),
        (">", Op::Gt),
    ]
    .iter()
    .find_map(|(p, op)| text.strip_prefix(p).map(|r| (*op, r)))
    .ok_or_else(|| format!("`{text}` does not start with <, <=, >, >= or =="))?;
    let value = rest
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| format!("`{}` is not a finite number", rest.trim()))?;
    Ok((op, value))
}
