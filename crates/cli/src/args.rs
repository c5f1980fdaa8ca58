//! The command line's arguments.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Testbed for robot force and impedance control on MuJoCo.
#[derive(Debug, Parser)]
#[command(version, about)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// What `implab` does.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one scenario headlessly and write its CSV, metrics and plots.
    Run {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also film the run as its `[video]` section says: `video.mp4`
        /// (or PNG frames in `frames/` without ffmpeg).
        #[arg(long)]
        video: bool,
        /// Run even if the run costs more than the budget (see the README's limits).
        #[arg(long)]
        yes: bool,
        /// The formats of the tables: `csv`, `parquet` or `both`.
        #[arg(long, value_enum, default_value_t)]
        format: crate::formats::Format,
        /// Also record the run as `run.mcap` (Foxglove, PlotJuggler): the
        /// wrenches, the tool, the joints, the normal force and, with
        /// `--video`, the frames.
        #[arg(long)]
        mcap: bool,
    },
    /// Write PNG stills of a scenario's scene at given simulated times.
    Snapshot {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Simulated times of the stills, s, comma-separated (e.g. 3.5,6.0).
        #[arg(long, required = true)]
        at: String,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// `scene` (the sky of the scene), `white` or `transparent`
        /// (default: the `[video]` section's).
        #[arg(long)]
        background: Option<String>,
        /// Print the time and the normal force on the stills.
        #[arg(long)]
        overlay: bool,
        /// Image width, px (default: the `[video]` section's).
        #[arg(long)]
        width_px: Option<usize>,
        /// Image height, px (default: the `[video]` section's).
        #[arg(long)]
        height_px: Option<usize>,
    },
    /// Run a scenario's `[sweep]` on every core and write `summary.csv`.
    Sweep {
        /// The scenario file (TOML) with a `[sweep]` section.
        scenario: PathBuf,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default, or 0: every core; at most 1024).
        #[arg(long)]
        jobs: Option<usize>,
        /// Also write every run's trace, metrics and plots.
        #[arg(long)]
        trace: bool,
        /// Run even if the sweep expands to more than its `max_runs`, or a run
        /// costs more than the budget.
        #[arg(long)]
        yes: bool,
        /// Keep the runs an interrupted sweep finished and run only the rest.
        #[arg(long)]
        resume: bool,
        /// Film these runs (indices, comma-separated, e.g. 0,17) into their
        /// run folders, as the `[video]` section says.
        #[arg(long)]
        video_runs: Option<String>,
        /// Run only shard K of N (K 0-based; run i belongs to shard i mod N),
        /// into `<out>/shard_K_of_N/`; `env` takes it from a Slurm job array
        /// or a Kubernetes Indexed Job.
        #[arg(long, value_name = "K/N|env")]
        shard: Option<String>,
        /// The number of shards for `--shard env` (default: the
        /// IMPLAB_SHARD_COUNT variable, else SLURM_ARRAY_TASK_COUNT).
        #[arg(long, value_name = "N")]
        shard_count: Option<usize>,
        /// Take the output folder over even if a lock names another holder
        /// (one on another host that is known to be gone).
        #[arg(long)]
        break_lock: bool,
        /// The case of a scenario with `[cases]` whose sweep to run (its
        /// runs go to the case's folder).
        #[arg(long)]
        case: Option<String>,
        /// Do not draw the sweep's plots when it finishes (`implab plot` draws
        /// them later; a shard never draws them, its merge does).
        #[arg(long)]
        no_plots: bool,
        /// The formats of the summary and of the runs' tables: `csv`,
        /// `parquet` or `both`.
        #[arg(long, value_enum, default_value_t)]
        format: crate::formats::Format,
    },
    /// Join the shards of a sweep into one `summary.csv`, identical to the
    /// single-machine sweep's, and draw its plots.
    Merge {
        /// Shard folders (`shard_K_of_N/`), or folders that hold them.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default: the folder the shards lie in).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Take the output folder over even if a lock names another holder.
        #[arg(long)]
        break_lock: bool,
        /// Do not draw the merged sweep's plots.
        #[arg(long)]
        no_plots: bool,
        /// The formats of the merged summary: `csv`, `parquet` or `both`
        /// (the shards' are read in either).
        #[arg(long, value_enum, default_value_t)]
        format: crate::formats::Format,
    },
    /// Trace the stability and passivity map of a scenario's `[zwidth]`: for every
    /// panel and K_d, the limits on B_d by bisection (resumable, shardable).
    Zwidth {
        /// The scenario file (TOML) with `[zwidth]` and `[perturbation]`.
        scenario: PathBuf,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default, or 0: every core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Keep the points an interrupted map evaluated and run only the rest.
        #[arg(long)]
        resume: bool,
        /// Run only shard K of N of the lines (line i belongs to shard i mod N), into
        /// `<out>/shard_K_of_N/`; `env` takes it from a Slurm job array or a
        /// Kubernetes Indexed Job.
        #[arg(long, value_name = "K/N|env")]
        shard: Option<String>,
        /// The number of shards for `--shard env`.
        #[arg(long, value_name = "N")]
        shard_count: Option<usize>,
        /// Join the shards in the output folder into the whole map (runs nothing).
        #[arg(long, conflicts_with_all = ["shard", "resume"])]
        merge: bool,
        /// A TOML file of tunings, one table per inner loop of dotted keys
        /// (`[tdc]` `"tdc.k1" = [...]`), set on that loop's panels.
        #[arg(long)]
        tuning: Option<PathBuf>,
        /// Set a key of the scenario, `KEY=TOML` (e.g. `zwidth.inner=["dbic"]`);
        /// repeatable.
        #[arg(long = "set", value_name = "KEY=TOML")]
        set: Vec<String>,
        /// Take the output folder over even if a lock names another holder.
        #[arg(long)]
        break_lock: bool,
        /// Do not draw the maps.
        #[arg(long)]
        no_plots: bool,
    },
    /// Re-draw the plots of a run folder or a sweep folder from its CSVs
    /// (PNG and SVG), without re-running.
    Plot {
        /// A run's output folder (with `trace.csv`) or a sweep's (with `summary.csv`).
        dir: PathBuf,
    },
    /// Measure the loop against bare `mj_step`, the controllers' tick times,
    /// sweep scaling and sweep memory.
    Bench {
        /// The scenario to measure on.
        #[arg(default_value = "scenarios/press_and_wipe.toml")]
        scenario: PathBuf,
        /// Skip the memory measurement (sweeps of 100, 1 000 and 10 000 short
        /// runs, and an hour-long run, in child processes).
        #[arg(long)]
        no_memory: bool,
        /// Only the memory measurement.
        #[arg(long, conflicts_with = "no_memory")]
        memory_only: bool,
        /// Only the scenario's own loop (sleep off and on, its profile) and
        /// the Python loop: no other inner loop, video, sweep or memory.
        #[arg(long, conflicts_with = "memory_only")]
        quick: bool,
        /// The Python interpreter (with mujoco and numpy) that runs
        /// `bench/python_loop.py` beside implab's loop (default: the first
        /// `python3` or `python` on PATH that imports them; none: the Python
        /// loop is skipped, with the reason).
        #[arg(long, value_name = "INTERPRETER")]
        python: Option<PathBuf>,
        /// Also write the report as JSON to this file (the rows, and implab's
        /// loop against the Python loop with each side's engine).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Check a robot: its MJCF and URDF against each other and every name
    /// against what it claims to be (`robot check`), or write a template
    /// robot to start from (`robot new`).
    Robot {
        /// What to do.
        #[command(subcommand)]
        action: RobotCommand,
    },
    /// Tune every inner loop of a scenario's `[tune]` for its target impedance
    /// by one stated procedure; writes `tuned.toml` (an overlay scenarios
    /// include), `report.md`, Bode plots and `history.csv`.
    Tune {
        /// The tuning scenario (TOML) with a `[tune]` section.
        scenario: PathBuf,
        /// Output folder (default: `<output_dir>/tune`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default, or 0: every core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Continue a tuning in the folder from its `history.csv`.
        #[arg(long)]
        resume: bool,
        /// Tune only these loops (comma-separated keys, e.g. tdc,dbic).
        #[arg(long)]
        loops: Option<String>,
    },
    /// Work on videos: put several runs' videos side by side in one MP4.
    Video {
        /// What to do.
        #[command(subcommand)]
        command: VideoCommand,
    },
    /// Run scenarios with an `[expect]` section and fail naming each figure
    /// that misses its bound.
    Check {
        /// Scenario files or folders of them.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// Run even if a scenario costs more than the budget.
        #[arg(long)]
        yes: bool,
    },
}

/// What `implab robot` does.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Check a robot description (`robot.toml`), or a scenario's robot and
    /// task: one line per check, exit 2 on a mismatch.
    Check {
        /// A robot description or a scenario file (TOML).
        file: PathBuf,
    },
    /// Write a minimal working robot folder `<DIR>/<NAME>/` (a four-joint
    /// arm with the AFT200 and a pad at a table: MJCF, URDF, robot.toml and
    /// a press-and-hold scenario) that runs and passes `robot check`.
    New {
        /// The robot's name (letters, digits, `_` and `-`): its folder and model name.
        name: String,
        /// The folder to write it in.
        #[arg(long, default_value = ".")]
        dir: PathBuf,
    },
}

/// What `implab video` does.
#[derive(Debug, Subcommand)]
pub enum VideoCommand {
    /// Several runs' videos side by side in one MP4 (a row up to three, else
    /// a grid), each scaled to the first one's size; every run's own labels
    /// (controller, phase, time) are in its frames.
    Compose {
        /// Run folders (with `video.mp4`) or MP4 files, left to right.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The MP4 to write.
        #[arg(long)]
        out: PathBuf,
        /// Its title in the metadata (default: the file's name).
        #[arg(long)]
        title: Option<String>,
    },
}
