//! Fuzzy-logic machinery for the fuzzy self-tuning PD ([`crate::fuzzy_pd`])
//! and the fuzzy impedance regulator ([`crate::fuzzy_impedance`]) of paper 001.
//!
//! - [`membership`]: the seven linguistic values `NB NM NS ZO PS PM PB`
//!   ([`Term`]) over the normalised universe `[−1, 1]`: triangular inside,
//!   trapezoidal (shoulders) at both ends, a partition of unity
//!   ([`Partition7`]); and the scaling between physical values and the
//!   normalised universe ([`normalise`], [`denormalise`]).
//! - [`rules`]: 7×7 rule tables ([`RuleTable`]) and the two-input,
//!   one-output Mamdani inference ([`Fis2`]): `min` for AND, `max`
//!   aggregation, defuzzification by weighted average of the consequent
//!   sets' peaks (default) or by the centroid of the aggregated set
//!   ([`Defuzzifier`]).
//!
//! Everything is fixed-size; inference does not allocate.

pub mod membership;
pub mod rules;

pub use membership::{denormalise, normalise, Active, MembershipShape, Partition7, Term};
pub use rules::{Defuzzifier, Fis2, RuleTable, CENTROID_SAMPLES};
