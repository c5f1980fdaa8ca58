//! Impedance and time-delay controllers for robot manipulators, free of any simulator.
//!
//! This crate implements the robust position-based impedance control (PB-IC)
//! of Kim, Jo & Moon, "Toward a simple implementation of robust impedance
//! control for robot manipulator" (eqs. 1–7), for a serial chain read from a
//! URDF. It never depends on a simulator: it sees only what a real robot offers
//! (joint positions/velocities and a wrist force/torque sensor).
//!
//! # Data flow, once per control period `L`
//! ```text
//!  x_d (CartesianState) ─┐
//!  F_int (base frame) ───┴─► ImpedanceFilter ─► x_r (CartesianState, eq. 1)
//!                                             │  TaskTarget::from_cartesian
//!  q, q̇ (JointMeasurement) ─► InnerLoop: Tdc (eq. 6) / TdcPid (eq. 7) ─► τ (N·m)
//!                              uses Chain: fk, geometric Jacobian
//! ```
//!
//! # Main types
//! - [`Chain<N>`]: kinematics (FK, geometric Jacobian, limits, inertials) from a URDF.
//! - [`ImpedanceParams`], [`ImpedanceFilter`]: the target impedance
//!   `M_d ë + B_d ė + K_d e = F_int` with `e = x_d − x_r`, integrated exactly
//!   per task-frame axis; [`ImpedanceFilter::reference`] forms `x_r`.
//! - [`Tdc<N>`] and [`TdcPid<N>`] with [`TdcParams<N>`]: the TDC inner loop and
//!   its PID form; both implement [`InnerLoop<N>`].
//! - [`spatial`]: the 6-vector convention `[force/position; moment/orientation]`,
//!   orientation error [`rot_err`], [`CartesianState`].
//! - [`ControlError`]: construction-time errors; per-tick code is infallible.
//!
//! # Conventions
//! SI units, robot base frame unless a name ends in `_task`. `F_int` is the
//! wrench the robot exerts on the environment (pressing down on a table gives
//! `F_int,z < 0`), moments about the tool point. Per-tick functions use
//! fixed-size `nalgebra` types and const generics and do not allocate.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod error;
pub mod impedance;
pub mod kinematics;
pub mod spatial;
pub mod tdc;
pub mod traits;

pub use error::ControlError;
pub use impedance::{ImpedanceFilter, ImpedanceOutput, ImpedanceParams};
pub use kinematics::{Chain, ChainJoint, JointKind, JointLimits, LinkInertial};
pub use spatial::{pose_err, rot_err, CartesianState};
pub use tdc::{FintFeedforward, Tdc, TdcOutput, TdcParams, TdcPid};
pub use traits::{InnerLoop, InnerOutput, JointMeasurement, TaskTarget};
