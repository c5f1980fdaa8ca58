//! Why a run could not be built, carried out or written.

use std::path::PathBuf;

use implab_sim::SimError;

use crate::output::OutputError;
use implab_scenario::{Scenario, ScenarioError};

/// Why a run could not be built, carried out or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A bad scenario value found when the run is built (it names the file and key).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The scene does not load (MuJoCo's error names the file).
    #[error(transparent)]
    Model(#[from] implab_mujoco::MjError),
    /// The plant refused the scene or a setting.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A controller parameter the control crate refuses.
    #[error(transparent)]
    Control(#[from] implab_control::ControlError),
    /// The URDF does not give the chain (or the tool) the controller needs.
    #[error("reading {what}{}", path.display())]
    Urdf {
        /// What was read of it: empty for the chain, `the tool of ` for the tool.
        what: &'static str,
        /// The URDF.
        path: PathBuf,
        /// What is wrong with it.
        source: implab_control::ControlError,
    },
    /// A robot whose joint count has no run loop.
    #[error("a robot of {0} joints: implab drives 2 to 7")]
    Joints(usize),
    /// The metrics' spill file of a bounded run could not be created.
    #[error("creating the metrics' spill file in the temporary folder")]
    Spill(#[source] std::io::Error),
    /// The streamed trace could not be written.
    #[error("writing {}", path.display())]
    Trace {
        /// The trace file (its partial name while the run goes).
        path: PathBuf,
        /// The CSV writer's error.
        source: csv::Error,
    },
    /// A sink of [`super::RunOptions::sinks`] failed.
    #[error("writing {}", path.display())]
    Sink {
        /// The file it writes.
        path: PathBuf,
        /// Its error.
        source: crate::BoxError,
    },
    /// The streamed trace could not be read back for the plots.
    #[error("reading {} back for the plots", path.display())]
    ReadBack {
        /// The trace file.
        path: PathBuf,
        /// What is wrong with it.
        source: crate::BoxError,
    },
    /// The scenario could not be written as it was run.
    #[error("writing the scenario as run")]
    Rerunnable(#[source] toml::ser::Error),
    /// An output file or folder could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The error of a user's inner loop factory or tick observer.
    #[error(transparent)]
    User(crate::BoxError),
}

impl RunError {
    /// A user's own error (from an [`InnerLoopFactory`] or a [`TickObserver`]).
    pub fn user(e: impl Into<crate::BoxError>) -> Self {
        RunError::User(e.into())
    }
}

/// A bad value of scenario `sc` found when its run is built: `{file}: {message}`.
pub(crate) fn invalid(sc: &Scenario, message: String) -> ScenarioError {
    ScenarioError {
        path: sc.path.clone(),
        line: None,
        message,
    }
}

/// A `(key, message)` validation error of scenario `sc`: ``{file}: `key`: message``.
pub(crate) fn invalid_key(sc: &Scenario) -> impl Fn((String, String)) -> ScenarioError + '_ {
    |(k, m)| invalid(sc, format!("`{k}`: {m}"))
}
