//! The sign rules of a value (positive, non-negative, finite), naming its
//! key: the wording of [`crate::schema::Sign`]'s checks.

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

/// A finite value.
pub(crate) fn finite(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() {
        Ok(())
    } else {
        Err((key.into(), format!("{} is not a finite number", num(v))))
    }
}
