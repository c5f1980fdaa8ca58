//! The sections of a scenario file as written, one module per group; each
//! field's unit is in its name and its doc.

mod controller;
mod environment;
mod excitation;
mod metrics;
mod perturbation;
mod robot;
mod sensor;
mod sweep;
mod task;
mod tune;
mod video;
mod world;
mod zwidth;

pub use controller::*;
pub use environment::*;
pub use excitation::*;
pub use metrics::*;
pub use perturbation::*;
pub use robot::*;
pub use sensor::*;
pub use sweep::*;
pub use task::*;
pub use tune::*;
pub use video::*;
pub use world::*;
pub use zwidth::*;
