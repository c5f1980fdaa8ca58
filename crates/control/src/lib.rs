//! Impedance and time-delay controllers for robot manipulators, free of any simulator.
//!
//! This crate implements the robust position-based impedance control (PB-IC)
//! of Kim, Jo & Moon, "Toward a simple implementation of robust impedance
//! control for robot manipulator" (eqs. 1–7, paper 000), the fuzzy impedance
//! control of paper 001 (force-tracking impedance, fuzzy impedance regulator,
//! fuzzy self-tuning joint PD), and the baselines both compare against (joint
//! PID with gravity compensation, plain joint PD, dynamics-based impedance
//! control), for a serial chain read from a URDF. It never depends on a simulator: it sees only what a real robot offers
//! (joint positions/velocities and a wrist force/torque sensor).
//!
//! # Data flow, once per control period `L`
//! ```text
//!  x_d (CartesianState) ─┐
//!  F_int (base frame) ───┴─► ImpedanceFilter ─► x_r (CartesianState, eq. 1)
//!                                             │  TaskTarget::from_cartesian
//!  q, q̇ (JointMeasurement) ─► InnerLoop: Tdc (eq. 6) / TdcPid (eq. 7) ─► τ (N·m)
//!                              uses Chain: fk, geometric Jacobian
//!
//!  or  ImpedanceFilter::step_base_with_desired(F_int, F_des)  (force tracking, paper 001)
//!  and FuzzyImpedanceRegulator::apply(filter, e)               (B, K from the error, paper 001)
//!  and InnerLoop: JointPid (+ g̃) / JointPd / FuzzyPd  ← DlsIk: q_r = IK(x_r)
//!  or  InnerLoop: DbIc (target = x_d, no filter; uses NominalModel)
//! ```
//!
//! # Main types
//! - [`Chain<N>`]: kinematics (FK, geometric Jacobian, limits, inertials) from a URDF.
//! - [`ImpedanceParams`], [`ImpedanceFilter`]: the target impedance
//!   `M_d ë + B_d ė + K_d e = F_int` with `e = x_d − x_r`, integrated exactly
//!   per task-frame axis; [`ImpedanceFilter::reference`] forms `x_r`.
//! - [`Tdc<N>`] and [`TdcPid<N>`] with [`TdcParams<N>`]: the TDC inner loop and
//!   its PID form; both implement [`InnerLoop<N>`].
//!   [`AxisMode`] selects pure impedance or force tracking per axis.
//! - [`NominalModel<N>`]: the controller's rigid-body dynamics from the URDF
//!   inertials (RNEA, CRBA, `g(q)`, armature, friction, payload, mass scale).
//! - Joint-space inner loops through [`DlsIk`]: [`JointPid`] (conventional
//!   PB-IC, gravity-compensated PID), [`JointPd`], [`FuzzyPd`] (fuzzy
//!   self-tuning PD); and [`DbIc`] (dynamics-based impedance control). All
//!   implement [`InnerLoop<N>`].
//! - [`OuterLoop`] with [`OuterInput`]: what turns `x_d`, the task frame and
//!   `F_int` into `x_r`; [`ImpedanceOuterLoop`] is the built-in one (the
//!   filter, force tracking, the fuzzy regulator).
//! - [`fuzzy`]: seven-term partitions, 7×7 rule tables, Mamdani inference;
//!   [`FuzzyImpedanceRegulator`] adapts `B_d`, `K_d` of the filter.
//! - [`spatial`]: the 6-vector convention `[force/position; moment/orientation]`,
//!   orientation error [`rot_err`], [`CartesianState`].
//! - [`ToolCompensation`]: removes an estimated tool's gravity (and optionally
//!   inertial) load from a wrist force/torque reading.
//! - [`ControlError`]: construction-time errors; per-tick code is infallible.
//!
//! # Conventions
//! SI units, robot base frame unless a name ends in `_task`. `F_int` is the
//! wrench the robot exerts on the environment (pressing down on a table gives
//! `F_int,z < 0`), moments about the tool point. Per-tick functions use
//! fixed-size `nalgebra` types and const generics and do not allocate.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod dbic;
pub mod dynamics;
pub mod error;
pub mod fuzzy;
pub mod fuzzy_impedance;
pub mod fuzzy_pd;
pub mod impedance;
pub mod joint;
pub mod kinematics;
pub mod outer;
pub mod spatial;
pub mod task;
pub mod tdc;
pub mod tool_comp;
pub mod traits;

pub use dbic::{DbIc, DbIcOutput, DbIcParams};
pub use dynamics::{urdf_joint_friction, NominalModel, Payload};
pub use error::ControlError;
pub use fuzzy_impedance::{
    FuzzyImpedanceParams, FuzzyImpedanceRegulator, FUZZY_IMPEDANCE_B_RULES, FUZZY_IMPEDANCE_K_RULES,
};
pub use fuzzy_pd::{FuzzyPd, FuzzyPdParams, FUZZY_PD_KD_RULES, FUZZY_PD_KP_RULES};
pub use impedance::{AxisMode, ImpedanceFilter, ImpedanceOutput, ImpedanceParams};
pub use joint::{
    DlsIk, IkParams, JointLoopOutput, JointPd, JointPid, JointPidParams, JointReference,
};
pub use kinematics::{
    read_urdf, urdf_tool_inertial, Chain, ChainJoint, JointKind, JointLimits, LinkInertial,
    TipKinematics,
};
pub use outer::{ImpedanceOuterLoop, OuterInput, OuterLoop};
pub use spatial::{pose_err, rot_err, so3_left_jacobian, CartesianState};
pub use task::{align_free_rotations, TaskRow, TaskRows};
pub use tdc::{FintFeedforward, Tdc, TdcOutput, TdcParams, TdcPid};
pub use tool_comp::ToolCompensation;
pub use traits::{InnerLoop, InnerOutput, JointMeasurement, TaskTarget};
