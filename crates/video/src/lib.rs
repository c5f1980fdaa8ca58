//! Videos and stills of a run, as its `[video]` section says: the recorder
//! that watches the run loop ([`Recorder`], a [`implab_core::run::TickObserver`]),
//! the MP4 writer (Debian's `ffmpeg` as a subprocess, PNG frames without it),
//! snapshots at given times ([`Snapshots`]), and several runs' videos side
//! by side ([`compose`]).
//!
//! A frame ([`Shot`]) holds one or more camera views side by side (`free`,
//! `tracking`, `closeup`, `wide` or the scene's cameras), the time and force
//! (top left), the controller and the task's phase (top right), the table's
//! force on the pad as an arrow over every view, and a panel plotting the
//! normal force up to the frame's time, with a cursor.
//!
//! Frames are rendered from a *copy* of the simulation's state (see
//! `implab_render::Renderer`), so a run with a video has the same trace and
//! metrics as one without.

mod compose;
mod encode;
mod shot;

use std::path::{Path, PathBuf};

use implab_mujoco::Data;
use implab_render::{Background, Camera, Frame, RenderError, Renderer};

pub use compose::{compose, ffprobe_program, grid, MAX_INPUTS};
pub use encode::{ffmpeg_program, VideoOutput, VideoSink};
pub use implab_scenario::VideoSection;
pub use shot::{controller_label, Shot, ARROW_MAX_M, ARROW_MIN_M, ARROW_RGB};

use implab_core::output::OutputError;
use implab_core::run::{Film, FilmMaker, TickObserver, World};
use implab_core::BoxError;
use implab_scenario::{Scenario, ScenarioError};

/// Why a video or a still could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VideoError {
    /// A bad `[video]` value (naming the file, line and key).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The renderer failed (no OpenGL, an image too large, a PNG not written).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The output folder could not be made, or the video not moved in place.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A command-line value that is not a number (`--at`, `--video-runs`).
    #[error("{flag}: `{value}` is not {what}")]
    Parse {
        /// The option.
        flag: &'static str,
        /// Its text.
        value: String,
        /// What it should be.
        what: &'static str,
        /// The parser's error.
        source: implab_core::BoxError,
    },
    /// Times of stills that the run does not have (`--at`).
    #[error("{0}")]
    Times(String),
    /// ffmpeg could not be started.
    #[error("starting {program}")]
    Start {
        /// The ffmpeg program.
        program: String,
        /// The spawn error.
        source: std::io::Error,
    },
    /// A frame of another size than the video's.
    #[error("a {}×{} frame in a {}×{} video", got.0, got.1, want.0, want.1)]
    FrameSize {
        /// The frame's width and height, px.
        got: (usize, usize),
        /// The video's, px.
        want: (usize, usize),
    },
    /// ffmpeg's input was closed already.
    #[error("ffmpeg's input is closed")]
    Closed,
    /// ffmpeg stopped reading frames.
    #[error("ffmpeg stopped reading frames (its messages: {})", log.display())]
    Pipe {
        /// ffmpeg's log file.
        log: PathBuf,
        /// The write error.
        source: std::io::Error,
    },
    /// Waiting for ffmpeg failed.
    #[error("waiting for ffmpeg")]
    Wait(#[source] std::io::Error),
    /// ffmpeg failed, or wrote no frame.
    #[error("ffmpeg could not write {} ({status}, {frames} frames): {messages}", path.display())]
    Ffmpeg {
        /// The video.
        path: PathBuf,
        /// ffmpeg's exit status.
        status: std::process::ExitStatus,
        /// Frames sent.
        frames: usize,
        /// ffmpeg's messages.
        messages: String,
    },
    /// A video without a frame.
    #[error("the video has no frame (check video.start_s, end_s)")]
    NoFrame,
    /// Videos that cannot be put side by side.
    #[error("{0}")]
    Compose(String),
}

/// The renderer and the first view's camera a scenario's `[video]`
/// section describes, for its world (see [`Shot::new`]).
///
/// # Errors
/// An unknown camera or body name (naming the key), or no OpenGL (naming the
/// Debian packages to install).
pub fn renderer(
    sc: &Scenario,
    world: &World,
    background: Option<Background>,
) -> Result<(Renderer, Camera), VideoError> {
    let (r, shot) = Shot::new(sc, world, background)?;
    Ok((r, shot.camera()))
}

/// A background by name: `scene`, `white` or `transparent`.
#[must_use]
pub fn parse_background(name: &str) -> Option<Background> {
    match name {
        "scene" => Some(Background::Scene),
        "white" => Some(Background::White),
        "transparent" => Some(Background::Transparent),
        _ => None,
    }
}

/// Records a run's video: a frame at every `playback_speed / fps` of
/// simulated time from `start_s` to `end_s` (`fps` frames per second of
/// video), each at the first control tick at or after its time (at most one
/// control period late), rendered from a copy of the state.
pub struct Recorder {
    renderer: Renderer,
    shot: Shot,
    start_s: f64,
    end_s: f64,
    /// Simulated time between frames, s.
    step_s: f64,
    next: usize,
    sink: VideoSink,
    tap: Option<FrameTap>,
    /// Whether the last tick rendered a frame.
    rendered: bool,
}

/// What else takes every frame of a film as it is rendered, with its
/// simulated time, s (an MCAP recording's image topic).
pub type FrameTap = Box<dyn FnMut(f64, &Frame) -> Result<(), BoxError>>;

impl Recorder {
    /// A recorder for a scenario's world, writing into `dir` (`video.mp4`,
    /// or `frames/` without ffmpeg).
    ///
    /// # Errors
    /// As [`renderer`]; frames more often than the control rate; the output
    /// folder cannot be written; ffmpeg does not start.
    pub fn new(sc: &Scenario, world: &World, dir: &Path) -> Result<Self, VideoError> {
        Self::with_code_version(sc, world, dir, "")
    }

    /// [`Recorder::new`] whose MP4 names the code version `code_version`
    /// (and the scenario and controller) in its metadata.
    ///
    /// # Errors
    /// As [`Recorder::new`].
    pub fn with_code_version(
        sc: &Scenario,
        world: &World,
        dir: &Path,
        code_version: &str,
    ) -> Result<Self, VideoError> {
        let v = sc.raw.video.clone().unwrap_or_default();
        let rate = 1.0 / sc.raw.sim.control_period_s;
        let sampled = v.fps / v.playback_speed;
        if sampled > rate + 1e-9 {
            return Err(VideoError::Scenario(implab_scenario::key_error(
                &sc.path,
                &sc.text,
                "video.fps",
                format!(
                    "{} frames/s at playback_speed {} take {} frames per simulated second, \
                     more than the control rate {rate} Hz: frames are taken at control ticks",
                    v.fps,
                    implab_scenario::num(v.playback_speed),
                    implab_scenario::num(sampled)
                ),
            )));
        }
        let (renderer, shot) = Shot::new(sc, world, None)?;
        std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
        let (w, h) = v.frame_size();
        let sink = VideoSink::start_with(dir, w, h, v.fps, &metadata(sc, code_version))?;
        Ok(Recorder {
            renderer,
            shot,
            start_s: v.start_s,
            end_s: v.end_s.unwrap_or(f64::INFINITY),
            step_s: v.playback_speed / v.fps,
            next: 0,
            sink,
            tap: None,
            rendered: false,
        })
    }

    /// Hands every frame to `tap` too, as it is rendered.
    #[must_use]
    pub fn with_tap(mut self, tap: FrameTap) -> Self {
        self.tap = Some(tap);
        self
    }

    /// Closes the video (waits for ffmpeg) and says what was written.
    ///
    /// # Errors
    /// ffmpeg failed, or no frame was recorded.
    pub fn finish(self) -> Result<VideoOutput, VideoError> {
        self.sink.finish()
    }
}

/// The MP4's metadata: its title, the scenario, the controller and the code.
fn metadata(sc: &Scenario, code_version: &str) -> Vec<(String, String)> {
    let v = sc.raw.video.clone().unwrap_or_default();
    let code = implab_core::provenance::or_unknown(code_version).to_owned();
    let label = v.label.clone().unwrap_or_else(|| controller_label(sc));
    vec![
        (
            "title".into(),
            v.title.unwrap_or_else(|| sc.raw.name.clone()),
        ),
        (
            "comment".into(),
            format!(
                "implab {code}; scenario {} ({}); controller {label}",
                sc.raw.name,
                sc.path.display()
            ),
        ),
        ("implab_code_version".into(), code),
        ("implab_scenario".into(), sc.raw.name.clone()),
        ("implab_controller".into(), label),
    ]
}

impl TickObserver for Recorder {
    fn tick(&mut self, t_s: f64, state: &Data, normal_force_n: f64) -> Result<(), BoxError> {
        self.rendered = false;
        self.shot.observe(t_s, normal_force_n);
        let due = self.start_s + self.next as f64 * self.step_s;
        // 1 ns of slack: a frame due exactly at a tick is taken at that tick
        if t_s + 1e-9 < due || due > self.end_s + 1e-9 {
            return Ok(());
        }
        let layout = self.shot.layout(t_s, normal_force_n, self.shot.overlay());
        let shot = &self.shot;
        let frame = self.renderer.compose(state, &layout, &|d| shot.arrows(d))?;
        self.sink.push(&frame)?;
        if let Some(tap) = self.tap.as_mut() {
            tap(t_s, &frame)?;
        }
        self.rendered = true;
        self.next += 1;
        // skip frames a late start made impossible (never more than one per tick)
        while self.start_s + self.next as f64 * self.step_s <= t_s {
            self.next += 1;
        }
        Ok(())
    }

    fn disturbs_next_tick(&self) -> bool {
        self.rendered
    }
}

impl Film for Recorder {
    fn finish(self: Box<Self>) -> Result<String, BoxError> {
        Ok(Recorder::finish(*self)?.message())
    }
}

/// Films runs as their scenario's `[video]` section says ([`Recorder`]):
/// what a sweep's `--video-runs` uses.
#[derive(Debug, Clone, Default)]
pub struct Films {
    code_version: String,
}

impl Films {
    /// Films whose MP4s name the code version `code_version` in their metadata.
    #[must_use]
    pub fn new(code_version: &str) -> Self {
        Films {
            code_version: code_version.to_owned(),
        }
    }
}

impl FilmMaker for Films {
    /// An OpenGL context can be made (EGL is there); the `[video]` times
    /// were checked against the run when the scenario was read. Without
    /// ffmpeg a film is PNG frames, so ffmpeg is no prerequisite.
    fn preflight(&self, _sc: &Scenario) -> Result<(), BoxError> {
        implab_render::GlContext::new()?;
        Ok(())
    }

    fn start(&self, sc: &Scenario, world: &World, dir: &Path) -> Result<Box<dyn Film>, BoxError> {
        Ok(Box::new(Recorder::with_code_version(
            sc,
            world,
            dir,
            &self.code_version,
        )?))
    }
}

/// Stills at given times: `snapshot_<t>s.png` each, taken at the first
/// control tick at or after each time.
pub struct Snapshots {
    renderer: Renderer,
    shot: Shot,
    overlay: bool,
    times_s: Vec<f64>,
    next: usize,
    dir: PathBuf,
    /// The files written so far.
    pub written: Vec<PathBuf>,
}

impl Snapshots {
    /// Stills of a scenario's world at `times_s` (sorted here) into `dir`,
    /// with the camera of its `[video]` section, an optional background and
    /// an optional overlay of time and normal force.
    ///
    /// # Errors
    /// As [`renderer`]; a time outside the run; the folder cannot be made.
    pub fn new(
        sc: &Scenario,
        world: &World,
        times_s: &[f64],
        background: Option<Background>,
        overlay: bool,
        dir: &Path,
    ) -> Result<Self, VideoError> {
        let end = implab_core::run::duration_s(sc);
        let mut times: Vec<f64> = times_s.to_vec();
        times.sort_by(f64::total_cmp);
        // the run's last tick is in it (the segments may sum to a hair less)
        let period = sc.raw.sim.control_period_s;
        if let Some(t) = times
            .iter()
            .find(|t| !implab_scenario::windows::in_run(**t, end, period))
        {
            return Err(VideoError::Times(format!(
                "{}: --at {} s lies outside the run (0 to {} s)",
                sc.path.display(),
                implab_scenario::num(*t),
                implab_scenario::num(end)
            )));
        }
        if times.is_empty() {
            return Err(VideoError::Times("--at names no time".into()));
        }
        let (renderer, shot) = Shot::new(sc, world, background)?;
        std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
        Ok(Snapshots {
            renderer,
            shot,
            overlay,
            times_s: times,
            next: 0,
            dir: dir.to_path_buf(),
            written: Vec::new(),
        })
    }

    /// The times no still was taken at (the run ended before them).
    #[must_use]
    pub fn missing(&self) -> &[f64] {
        &self.times_s[self.next..]
    }
}

/// The file name of a still at `t_s`.
#[must_use]
pub fn snapshot_name(t_s: f64) -> String {
    format!("snapshot_{t_s:.3}s.png")
}

impl TickObserver for Snapshots {
    fn tick(&mut self, t_s: f64, state: &Data, normal_force_n: f64) -> Result<(), BoxError> {
        self.shot.observe(t_s, normal_force_n);
        while self.next < self.times_s.len() && t_s + 1e-9 >= self.times_s[self.next] {
            let want = self.times_s[self.next];
            let layout = self.shot.layout(t_s, normal_force_n, self.overlay);
            let shot = &self.shot;
            let frame: Frame = self.renderer.compose(state, &layout, &|d| shot.arrows(d))?;
            let path = self.dir.join(snapshot_name(want));
            frame.write_png(&path)?;
            self.written.push(path);
            self.next += 1;
        }
        Ok(())
    }
}

/// Most stills one `implab snapshot` takes.
pub const MAX_STILLS: usize = 1000;

/// Parses `--at 3.5,6.0` into times, s.
///
/// # Errors
/// A value that is not a number.
pub fn parse_times(s: &str) -> Result<Vec<f64>, VideoError> {
    // each still is a render and a file: the count is bounded before the run
    let n = s.split(',').count();
    if n > MAX_STILLS {
        return Err(VideoError::Times(format!(
            "--at names {n} times; at most {MAX_STILLS} stills a snapshot"
        )));
    }
    s.split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|e| VideoError::Parse {
                flag: "--at",
                value: v.to_owned(),
                what: "a time in s",
                source: e.into(),
            })
        })
        .collect()
}

/// Parses `--video-runs 0,17` into run indices.
///
/// # Errors
/// A value that is not a whole number.
pub fn parse_runs(s: &str) -> Result<Vec<usize>, VideoError> {
    let mut v = s
        .split(',')
        .map(|v| {
            v.trim()
                .trim_start_matches("run_")
                .parse::<usize>()
                .map_err(|e| VideoError::Parse {
                    flag: "--video-runs",
                    value: v.to_owned(),
                    what: "a run index",
                    source: e.into(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_lists_and_times_parse() {
        assert_eq!(parse_runs("17, 0,run_00003,0").unwrap(), vec![0, 3, 17]);
        assert!(parse_runs("a").is_err());
        assert_eq!(parse_times("3.5,6").unwrap(), vec![3.5, 6.0]);
        assert!(parse_times("3.5,x").is_err());
        assert!(parse_times(&vec!["1"; MAX_STILLS].join(",")).is_ok());
        assert!(parse_times(&vec!["1"; MAX_STILLS + 1].join(",")).is_err());
        assert_eq!(snapshot_name(3.5), "snapshot_3.500s.png");
    }
}
