//! The crate's error type.
//!
//! Errors only arise at construction time (URDF parsing, parameter validation);
//! the per-tick `update`/`step` functions are infallible and allocation-free.

/// Everything that can go wrong when building a kinematic chain or a controller.
///
/// Every variant carries the context needed to find the offending input.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The URDF could not be read or parsed.
    #[error("URDF `{path}`: {message}")]
    Urdf {
        /// File the URDF was read from, or `<string>` for [`from_urdf_str`](crate::Chain::from_urdf_str).
        path: String,
        /// The parser's (or file system's) message.
        message: String,
    },
    /// A link named as base or tip does not exist in the URDF.
    #[error("unknown link `{name}`")]
    UnknownLink {
        /// The link name that was asked for.
        name: String,
    },
    /// The tip link is not a descendant of the base link.
    #[error("no joint path from link `{base}` down to link `{tip}`")]
    NoPath {
        /// Base link name.
        base: String,
        /// Tip link name.
        tip: String,
    },
    /// The number of movable joints between base and tip differs from the chain's `N`.
    #[error("expected {expected} movable joints between base and tip, found {found}")]
    JointCount {
        /// The const generic `N` of the chain.
        expected: usize,
        /// Movable (revolute, continuous, prismatic) joints found on the path.
        found: usize,
    },
    /// A joint type that a serial chain of 1-DOF joints cannot represent lies on the path.
    #[error("joint `{name}` has unsupported type {kind}")]
    UnsupportedJoint {
        /// Joint name.
        name: String,
        /// The URDF joint type (floating, planar, spherical).
        kind: String,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParam {
        /// Parameter name, with the axis/row index where applicable (e.g. `m_d[2]`).
        name: String,
        /// The offending value (SI units of that parameter).
        value: f64,
        /// Why it is invalid.
        reason: String,
    },
}

impl ControlError {
    /// Shorthand for [`ControlError::InvalidParam`].
    pub(crate) fn invalid(name: impl Into<String>, value: f64, reason: impl Into<String>) -> Self {
        Self::InvalidParam {
            name: name.into(),
            value,
            reason: reason.into(),
        }
    }
}

/// Check that `value` is finite and strictly positive.
pub(crate) fn check_positive(name: impl Into<String>, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ControlError::invalid(name, value, "must be finite and > 0"))
    }
}

/// Check that `value` is finite and non-negative.
pub(crate) fn check_non_negative(name: impl Into<String>, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::invalid(
            name,
            value,
            "must be finite and >= 0",
        ))
    }
}
