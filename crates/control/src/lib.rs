//! Controllers for robot force and impedance control (placeholder).
#![forbid(unsafe_code)]
