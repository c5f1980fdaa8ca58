//! The simulation crate's error type.

use implab_mujoco::MjError;

use crate::encoder::EncoderConfigError;

/// Errors of the simulation crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A MuJoCo error (loading, names, allocation).
    #[error(transparent)]
    Model(#[from] MjError),
    /// The scene is not what the simulation expects.
    #[error("scene: {message}")]
    Scene {
        /// What is wrong.
        message: String,
    },
    /// An encoder setting is invalid.
    #[error("encoders: {0}")]
    Encoder(#[from] EncoderConfigError),
    /// The control period is not a whole multiple of the physics step.
    #[error(
        "control period {control_period_s:?} s is not a positive whole multiple of the physics \
         timestep {timestep_s:?} s"
    )]
    Timing {
        /// Control period, s.
        control_period_s: f64,
        /// Physics timestep, s.
        timestep_s: f64,
    },
    /// The simulation diverged.
    #[error("diverged at t = {time_s:.4} s: {reason}")]
    Diverged {
        /// Simulation time, s.
        time_s: f64,
        /// What happened.
        reason: String,
    },
}
