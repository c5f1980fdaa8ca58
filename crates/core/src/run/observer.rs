//! Watching a run tick by tick without changing it, and filming one.

use std::path::Path;

use implab_scenario::Scenario;

use super::world::World;
use crate::BoxError;

/// Something that watches a run tick by tick without changing it: a video
/// recorder or a still camera (implab-video).
pub trait TickObserver {
    /// Called once per control tick, after the tick's ground truth is
    /// recorded: time `t_s` (s), the plant's MuJoCo state at that time
    /// (read-only: an observer that needs to compute copies it first) and the
    /// true normal force of the table on the tool, N.
    ///
    /// # Errors
    /// Any error stops the run and is returned by
    /// [`run_observed`](super::run_observed) (as
    /// [`RunError::User`](super::RunError::User)).
    fn tick(
        &mut self,
        t_s: f64,
        state: &implab_mujoco::Data,
        normal_force_n: f64,
    ) -> Result<(), BoxError>;

    /// Whether the last [`TickObserver::tick`] did heavy work (rendered a
    /// frame) that leaves the CPU's caches cold for the next control tick:
    /// that tick's time is the rendering's after-effect, not the
    /// controller's, and is left out of the tick percentiles
    /// (`ctrl_tick_p50_us`, `ctrl_tick_p99_us`). Default: never.
    fn disturbs_next_tick(&self) -> bool {
        false
    }
}

/// One run being filmed: an observer that is finished when the run ends.
pub trait Film: TickObserver {
    /// Ends the film (encodes or writes its last frames) and says what was
    /// written and where, in one line.
    ///
    /// # Errors
    /// The film cannot be finished or written.
    fn finish(self: Box<Self>) -> Result<String, BoxError>;
}

/// What films the runs a sweep is asked to film (implab-video's `Camera`).
pub trait FilmMaker: Send + Sync {
    /// Checks, before any run, that films can be made at all (the renderer
    /// and the encoder are there, the settings are sound).
    ///
    /// # Errors
    /// What is missing, naming the package or setting.
    fn preflight(&self, sc: &Scenario) -> Result<(), BoxError>;

    /// Starts filming one run of `sc` in `world` into `dir`.
    ///
    /// # Errors
    /// The renderer cannot be made or the folder written.
    fn start(&self, sc: &Scenario, world: &World, dir: &Path) -> Result<Box<dyn Film>, BoxError>;
}
