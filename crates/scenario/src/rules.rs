//! The sign rules of a value (positive, non-negative, finite), naming its key.

use crate::error::Invalid;
use crate::number::num;

/// A positive finite value.
pub(crate) fn positive(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be a positive number, got {}", num(v)),
        ))
    }
}

/// A finite value ≥ 0.
pub(crate) fn non_negative(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be zero or positive, got {}", num(v)),
        ))
    }
}

/// Finite values only.
pub(crate) fn finite(key: &str, v: &[f64]) -> Result<(), Invalid> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err((key.into(), format!("element {i} is not a finite number"))),
    }
}
