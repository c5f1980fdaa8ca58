//! Numbers in messages and outputs: bounded length, round-trip digits.

/// A number with a bounded length: shortest round-trip digits, in exponent
/// form outside 1e-5 ≤ |v| < 1e16 (never a 309-digit fixed-point string).
#[must_use]
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-5..1e16).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
