//! MuJoCo's internal timers (`mjData.timer`), for profiling a step.
//!
//! MuJoCo times the phases of a step (collision, constraint
//! construction, the solver, …) only when the global clock callback
//! `mjcb_time` is set. [`enable`] sets it to a monotonic clock in
//! microseconds; it is global to the process and costs two clock reads per
//! timed phase, so only `implab bench` turns it on.

use std::sync::OnceLock;
use std::time::Instant;

use crate::sys;

static EPOCH: OnceLock<Instant> = OnceLock::new();

/// The timers of `mjtTimer` that implab reads, in MuJoCo 2.2's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timer {
    /// A whole `mj_step`.
    Step,
    /// A whole `mj_forward`.
    Forward,
    /// `mj_inverse`.
    Inverse,
    /// The position stage (kinematics, inertia, collision, constraints).
    Position,
    /// The velocity stage.
    Velocity,
    /// Actuation.
    Actuation,
    /// The acceleration stage (unconstrained dynamics); MuJoCo 4.x does not
    /// time it apart (reads zero).
    Acceleration,
    /// The constraint solver.
    Constraint,
    /// Forward kinematics.
    PosKinematics,
    /// Composite inertia and its factorisation.
    PosInertia,
    /// Collision detection.
    PosCollision,
    /// Building the constraint rows.
    PosMake,
    /// Projecting the constraints (the solver's matrices).
    PosProject,
}

extern "C-unwind" fn clock_us() -> f64 {
    EPOCH.get_or_init(Instant::now).elapsed().as_secs_f64() * 1e6
}

/// Starts MuJoCo's timers for every state of the process (durations in µs).
pub fn enable() {
    EPOCH.get_or_init(Instant::now);
    // SAFETY: mjcb_time is a plain function pointer that MuJoCo reads at the
    // start and end of each timed phase; the callback is thread-safe (it only
    // reads an initialised OnceLock). A torn write cannot occur for an
    // aligned pointer-sized store on the supported platforms.
    unsafe { sys::mjcb_time = Some(clock_us) };
}

/// Stops MuJoCo's timers (the default: no clock reads in a step).
pub fn disable() {
    // SAFETY: as in `enable`.
    unsafe { sys::mjcb_time = None };
}
