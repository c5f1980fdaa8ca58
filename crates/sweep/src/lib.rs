//! Sweeps: a scenario's `[sweep]` expanded into runs, run in parallel, and
//! summarised one row per run.
//!
//! Expansion is deterministic: grid axes form a Cartesian product in file
//! order (the first axis varies slowest), each grid point gets `samples`
//! random draws and each of those `seeds` replicates. Run `i` is `run_<i>`,
//! its seed is derived from the base seed and `i` alone, so ids, seeds and
//! results never depend on the thread count or on scheduling.
//!
//! A sweep may be split into shards ([`shard`]) run on different machines and
//! joined by [`merge`]; every folder records what it is a sweep of
//! ([`manifest`]) and is locked while written ([`lock`]).

pub mod lock;
pub mod manifest;
pub mod merge;
pub mod shard;
mod summary_rows;
pub mod zwidth;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use implab_mujoco::Model;
use rayon::prelude::*;

use implab_core::metrics::{NAMES, TIMING_NAMES};
use implab_core::output::OutputError;
use implab_core::record::csv_line;
use implab_core::run::{self, RunError, World};
use implab_scenario::{Distribution, GridAxis, Scenario, ScenarioError, Spacing, SweepSection};

/// Why a sweep could not run or write its results (a run that fails is a
/// `failed` row of the summary, not a sweep error).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The sweep's manifest could not be built, read or written.
    #[error(transparent)]
    Manifest(#[from] manifest::ManifestError),
    /// The output folder is locked by another writer.
    #[error(transparent)]
    Lock(#[from] lock::LockError),
    /// An output file or folder could not be written or read.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A run could not be built or written (inside a run: its failed row).
    #[error(transparent)]
    Run(#[from] RunError),
    /// A run's film could not be made (inside a run: its failed row).
    #[error(transparent)]
    Film(implab_core::BoxError),
    /// A summary that cannot be read back.
    #[error("reading {}", path.display())]
    Csv {
        /// The summary file.
        path: PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
    /// The folder holds the rows of another sweep (what differs is listed).
    #[error("{0}")]
    OtherSweep(String),
    /// A finished run could not be appended to the partial summary.
    #[error(
        "appending a finished run to {} failed ({why}); the sweep stopped, since its \
         results would no longer survive a crash; the rows already there are kept \
         (free space, then `--resume`)",
        path.display()
    )]
    Append {
        /// The partial summary.
        path: PathBuf,
        /// The failure.
        why: String,
    },
    /// The worker threads could not be started.
    #[error("starting the worker threads")]
    Threads(#[source] rayon::ThreadPoolBuildError),
}

/// An error and its causes, `: `-separated (a failed run's row says all of it).
fn chain_text(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// The scenario a sweep starts from, shared by all its runs.
#[derive(Debug)]
struct SweepBase {
    scenario: Scenario,
    doc: toml::Table,
}

/// One run of a sweep: its values, not its scenario, which is rebuilt when the
/// run starts, so a sweep's memory does not grow with its number of runs.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Position in the expansion.
    pub index: usize,
    /// Stable id, `run_<index>`.
    pub id: String,
    /// Seed of this run (sensor noise and every other random process).
    pub seed: u64,
    /// The swept values of this run, by dotted key, in axis order.
    pub params: Vec<(String, toml::Value)>,
    /// The scene file of this run.
    pub scene_path: PathBuf,
    /// What the run costs (ticks, physics steps), counted when it was expanded.
    pub cost: implab_scenario::limits::Cost,
    base: Arc<SweepBase>,
}

impl RunSpec {
    /// The scenario of this run: the base with the run's values and seed.
    ///
    /// # Errors
    /// As [`expand`], which has already checked it.
    pub fn scenario(&self) -> Result<Scenario, ScenarioError> {
        if self.params.is_empty() && self.base.scenario.raw.sweep.is_none() {
            return Ok(self.base.scenario.clone());
        }
        with_params(
            &self.base.scenario,
            &self.base.doc,
            &self.params,
            self.seed,
            &self.id,
        )
    }
}

/// The seed generator of runs (one family with the random axes' draws and the
/// sensor's noise: [`implab_sim::rng`]).
pub use implab_sim::rng::SplitMix64;

/// The seed of run `index` of a sweep with base seed `base` (63 bits, so that
/// it is a valid TOML integer too).
#[must_use]
pub fn run_seed(base: u64, index: usize) -> u64 {
    let mut g = SplitMix64(base ^ (index as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93));
    g.next_u64() >> 1
}

/// The values of one grid axis; a range starts at `from` and ends at `to`
/// exactly (log spacing would otherwise end at 10000.00000000001).
fn grid_values(axis: &GridAxis) -> Vec<toml::Value> {
    if let Some(v) = &axis.values {
        return v.clone();
    }
    let (a, b, n) = (
        axis.from.unwrap_or(0.0),
        axis.to.unwrap_or(0.0),
        axis.steps.unwrap_or(2),
    );
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            let v = match axis.spacing {
                _ if i == 0 => a,
                _ if i == n - 1 => b,
                Spacing::Linear => a + (b - a) * t,
                Spacing::Log => (a.ln() + (b.ln() - a.ln()) * t).exp(),
            };
            toml::Value::Float(v)
        })
        .collect()
}

/// Number of values of a grid axis, without making them.
fn grid_len(axis: &GridAxis) -> usize {
    axis.values
        .as_ref()
        .map_or(axis.steps.unwrap_or(2), Vec::len)
}

/// Number of runs a sweep expands to, counted without allocating (saturating
/// at `usize::MAX`, so a sweep of 1e12 steps is refused, not allocated).
#[must_use]
pub fn count(sw: &SweepSection) -> usize {
    sw.grid
        .iter()
        .map(grid_len)
        .fold(1usize, usize::saturating_mul)
        .saturating_mul(sw.samples)
        .saturating_mul(sw.seeds)
}

/// A run count of [`count`] as words: "12 runs", or, where the count
/// saturated, "more than 18446744073709551614 runs" (never a capped count
/// shown as exact).
#[must_use]
pub fn runs_text(n: usize) -> String {
    if n == usize::MAX {
        format!("more than {} runs", usize::MAX - 1)
    } else {
        format!("{n} runs")
    }
}

/// A sweep's runs, generated one at a time from their index: run `i`'s
/// values, seed and scenario are a function of the scenario and `i` alone, so
/// nothing is kept per run and a sweep's memory does not grow with its number
/// of runs. Cheap to clone (the base scenario is shared).
#[derive(Debug, Clone)]
pub struct Sweep {
    base: Arc<SweepBase>,
    /// The values of every grid axis, in file order.
    axes: Arc<Vec<Vec<toml::Value>>>,
    /// Number of runs.
    n: usize,
    /// The largest cost of any run, field by field.
    cost: implab_scenario::limits::Cost,
}

impl Sweep {
    /// The sweep of a scenario (a scenario without `[sweep]` is one run).
    /// Every run is generated and checked once, one at a time, so that an
    /// invalid run is refused before any starts.
    ///
    /// # Errors
    /// A sweep of too many runs, or a run whose values make the scenario
    /// invalid, naming the key and the run.
    pub fn new(sc: &Scenario) -> Result<Sweep, ScenarioError> {
        let mut base_doc = sc.doc.clone();
        materialise_plan(&mut base_doc);
        let base = Arc::new(SweepBase {
            scenario: sc.clone(),
            doc: base_doc,
        });
        let (axes, n) = match &sc.raw.sweep {
            None => (Vec::new(), 1),
            Some(sw) => {
                let n = count(sw);
                if n as u64 > implab_scenario::limits::MAX_SWEEP_RUNS {
                    return Err(implab_scenario::key_error(
                        &sc.path,
                        &sc.text,
                        "sweep",
                        format!(
                            "the sweep expands to {}, more than the {} a sweep may have; \
                             split it into several",
                            runs_text(n),
                            implab_scenario::limits::MAX_SWEEP_RUNS
                        ),
                    ));
                }
                let keys: Vec<&str> = sw.grid.iter().map(|g| g.key.as_str()).collect();
                implab_scenario::settings::check_axes(&keys, &sc.raw)
                    .map_err(|(k, m)| implab_scenario::key_error(&sc.path, &sc.text, &k, m))?;
                (sw.grid.iter().map(grid_values).collect(), n)
            }
        };
        let mut sweep = Sweep {
            base,
            axes: Arc::new(axes),
            n,
            cost: implab_scenario::limits::Cost::default(),
        };
        let mut cost = implab_scenario::limits::Cost::default();
        for i in 0..n {
            cost = cost.max(sweep.spec(i)?.cost);
        }
        sweep.cost = cost;
        Ok(sweep)
    }

    /// Number of runs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the sweep has no run (a `[sweep]` of zero values).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The largest cost (ticks, physics steps) of any run.
    #[must_use]
    pub fn cost(&self) -> implab_scenario::limits::Cost {
        self.cost
    }

    /// The scenario the sweep starts from.
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.base.scenario
    }

    /// The swept keys (grid keys with their links, then random keys), in the
    /// order of every run's `params` and of the summary's columns.
    #[must_use]
    pub fn param_names(&self) -> Vec<String> {
        let Some(sw) = &self.base.scenario.raw.sweep else {
            return Vec::new();
        };
        sw.grid
            .iter()
            .flat_map(|a| std::iter::once(&a.key).chain(&a.link))
            .chain(sw.random.iter().map(|a| &a.key))
            .cloned()
            .collect()
    }

    /// The seed of run `index`.
    #[must_use]
    pub fn seed(&self, index: usize) -> u64 {
        let raw = &self.base.scenario.raw;
        match raw.sweep {
            None => raw.seed,
            Some(_) => run_seed(raw.seed, index),
        }
    }

    /// The swept values of run `index`, by dotted key, in axis order.
    ///
    /// # Panics
    /// If `index` is not below [`Sweep::len`].
    #[must_use]
    pub fn params(&self, index: usize) -> Vec<(String, toml::Value)> {
        assert!(index < self.n, "run {index} of a sweep of {}", self.n);
        let sc = &self.base.scenario;
        let Some(sw) = &sc.raw.sweep else {
            return Vec::new();
        };
        // index = (g · samples + sample) · seeds + replicate
        let point = index / sw.seeds;
        let g = point / sw.samples;
        // mixed-radix digits of g, first axis slowest
        let mut rem = g;
        let mut picks = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            picks[k] = rem % a.len();
            rem /= a.len();
        }
        let mut params: Vec<(String, toml::Value)> = sw
            .grid
            .iter()
            .zip(&picks)
            .zip(self.axes.iter())
            .flat_map(|((axis, &p), vals)| {
                std::iter::once(&axis.key)
                    .chain(&axis.link)
                    .map(move |k| (k.clone(), vals[p].clone()))
            })
            .collect();
        // random draws depend on the grid point and sample, not on the seed replicate
        let mut rng = implab_sim::rng::Rng::new(run_seed(sc.raw.seed ^ 0x5EED, point));
        for a in &sw.random {
            let v = match a.distribution {
                Distribution::Uniform => {
                    let (l, h) = (a.low.unwrap_or(0.0), a.high.unwrap_or(0.0));
                    l + (h - l) * rng.unit()
                }
                Distribution::Normal => a.mean.unwrap_or(0.0) + a.std.unwrap_or(0.0) * rng.normal(),
            };
            params.push((a.key.clone(), toml::Value::Float(v)));
        }
        params
    }

    /// Run `index`: its values, seed, scene and cost.
    ///
    /// # Errors
    /// As [`Sweep::new`], which has already checked every run.
    ///
    /// # Panics
    /// If `index` is not below [`Sweep::len`].
    pub fn spec(&self, index: usize) -> Result<RunSpec, ScenarioError> {
        self.generate(index).map(|(spec, _)| spec)
    }

    /// Run `index` and its scenario, built once.
    ///
    /// # Errors
    /// As [`Sweep::spec`].
    pub fn generate(&self, index: usize) -> Result<(RunSpec, Scenario), ScenarioError> {
        let params = self.params(index);
        let spec = RunSpec {
            index,
            id: manifest::run_id(index),
            seed: self.seed(index),
            params,
            scene_path: PathBuf::new(),
            cost: implab_scenario::limits::Cost::default(),
            base: self.base.clone(),
        };
        let sc = &self.base.scenario;
        let run = spec.scenario()?;
        let cost =
            implab_scenario::limits::cost(&run.raw).map_err(|(k, m)| match sc.raw.sweep {
                None => implab_scenario::key_error(&sc.path, &sc.text, &k, m),
                Some(_) => ScenarioError {
                    path: sc.path.clone(),
                    line: implab_scenario::text::line_of_key(&sc.text, "sweep"),
                    message: format!("sweep {}: `{k}`: {m}", spec.id),
                },
            })?;
        let spec = RunSpec {
            scene_path: run.scene_path.clone(),
            cost,
            ..spec
        };
        Ok((spec, run))
    }

    /// Every run, generated in order.
    pub fn specs(&self) -> impl Iterator<Item = Result<RunSpec, ScenarioError>> + '_ {
        (0..self.n).map(|i| self.spec(i))
    }
}

/// Expands a scenario's sweep into every run's spec, all in memory (a
/// scenario without one is a single run); [`Sweep`] generates them one at a
/// time instead.
///
/// # Errors
/// As [`Sweep::new`].
pub fn expand(sc: &Scenario) -> Result<Vec<RunSpec>, ScenarioError> {
    Sweep::new(sc)?.specs().collect()
}

/// `[plan]` defaults to the true table; write it out so its elements can be swept.
fn materialise_plan(doc: &mut toml::Table) {
    let table = doc.get("table").and_then(|t| t.as_table()).cloned();
    let plan = doc
        .entry("plan")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let (Some(t), Some(p)) = (table, plan.as_table_mut()) {
        for (from, to) in [
            ("position_m", "table_position_m"),
            ("rpy_rad", "table_rpy_rad"),
        ] {
            if !p.contains_key(to) {
                let v = t
                    .get(from)
                    .cloned()
                    .unwrap_or_else(|| toml::Value::Array(vec![toml::Value::Float(0.0); 3]));
                p.insert(to.into(), v);
            }
        }
    }
}

/// The scenario of one run: the base document with the run's values and seed.
fn with_params(
    sc: &Scenario,
    base: &toml::Table,
    params: &[(String, toml::Value)],
    seed: u64,
    id: &str,
) -> Result<Scenario, ScenarioError> {
    // the line of the axis that set the key, else of the sweep
    let line = |key: &str| {
        let swept = params
            .iter()
            .any(|(k, _)| key.starts_with(k.as_str()) || k.starts_with(key));
        let sweep = || implab_scenario::text::line_of_key(&sc.text, "sweep");
        if swept {
            sweep()
        } else {
            implab_scenario::text::line_of_key(&sc.text, key).or_else(sweep)
        }
    };
    let fail = |key: &str, message: String| ScenarioError {
        path: sc.path.clone(),
        line: line(key),
        message: format!("sweep {id}: `{key}`: {message}"),
    };
    let mut doc = base.clone();
    for (key, value) in params {
        implab_scenario::overrides::set_key(&mut doc, key, value.clone())
            .map_err(|m| fail(key, m))?;
    }
    let set: Vec<&str> = params.iter().map(|(k, _)| k.as_str()).collect();
    implab_scenario::overrides::drop_unused_outer_keys(&mut doc, &set);
    doc.insert("seed".into(), toml::Value::Integer(seed as i64));
    // the same path as a scenario file: types, lengths, values, limits
    let raw =
        implab_scenario::check_doc_with(&doc, &sc.registry).map_err(|(key, m)| fail(&key, m))?;
    // a sweep may change the files too
    let (scene_path, urdf_path) = implab_scenario::document::model_files(
        &sc.path,
        &sc.text,
        &raw.robot.mjcf,
        &raw.robot.urdf,
    )
    .map_err(|e| ScenarioError {
        message: format!("sweep {id}: {}", e.message),
        ..e
    })?;
    Ok(Scenario {
        doc,
        raw,
        scene_path,
        urdf_path,
        ..sc.clone()
    })
}

/// How one run of a sweep ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// It ran to its end.
    Ok,
    /// It diverged (its figures are not trusted).
    Diverged,
    /// It could not run or crashed.
    Failed,
}

impl Status {
    /// The word in the summary's `status` column.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Failed => "failed",
        }
    }
}

/// Options of a sweep.
#[derive(Clone)]
pub struct SweepOptions {
    /// Worker threads.
    pub jobs: usize,
    /// Write each run's trace, metrics and plots into `<out>/<run_id>/`.
    pub trace: bool,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Show a progress bar.
    pub progress: bool,
    /// Keep the runs already in `summary.partial.csv` and run only the rest.
    pub resume: bool,
    /// Set from outside (Ctrl-C) to stop starting new runs.
    pub stop: Option<Arc<AtomicBool>>,
    /// Indices of the runs to film into their run folders (`[video]`).
    pub video_runs: Vec<usize>,
    /// What films them (implab-video's; required by `video_runs`).
    pub film: Option<Arc<dyn run::FilmMaker>>,
    /// The figures of a run's folder (implab-plot's; none: tables only).
    pub figures: Option<Arc<dyn run::RunFigures>>,
    /// Run only this shard's runs, into `<out_dir>/shard_K_of_N/`.
    pub shard: Option<shard::Shard>,
    /// Take the folder over even if its lock names another holder.
    pub break_lock: bool,
    /// The formats of the summary and of the runs' tables (default: CSV).
    pub tables: implab_core::tables::Tables,
    /// The code version the manifest and every run's outputs record
    /// (`implab_core::BuildInfo::code_version`; empty: `unknown`). Resuming a
    /// folder, or merging shards, of another code version is refused.
    pub code_version: String,
}

impl std::fmt::Debug for SweepOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SweepOptions")
            .field("jobs", &self.jobs)
            .field("trace", &self.trace)
            .field("out_dir", &self.out_dir)
            .field("progress", &self.progress)
            .field("resume", &self.resume)
            .field("video_runs", &self.video_runs)
            .field("film", &self.film.is_some())
            .field("figures", &self.figures.is_some())
            .field("shard", &self.shard)
            .field("break_lock", &self.break_lock)
            .field("tables", &self.tables)
            .field("code_version", &self.code_version)
            .finish_non_exhaustive()
    }
}

impl SweepOptions {
    /// Options for `jobs` threads into `out_dir`, no traces, no progress bar.
    #[must_use]
    pub fn new(jobs: usize, out_dir: PathBuf) -> Self {
        SweepOptions {
            jobs,
            trace: false,
            out_dir,
            progress: false,
            resume: false,
            stop: None,
            video_runs: Vec::new(),
            film: None,
            figures: None,
            shard: None,
            break_lock: false,
            tables: implab_core::tables::Tables::default(),
            code_version: String::new(),
        }
    }
}

/// What a sweep produced.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The summary CSV (written only when every run finished).
    pub summary: PathBuf,
    /// Status of every run, in run order (None: not run, the sweep was stopped).
    pub status: Vec<Option<Status>>,
    /// Runs taken from an earlier, interrupted sweep (`resume`).
    pub resumed: usize,
    /// A stale lock this sweep took over.
    pub took_over: Option<lock::Holder>,
}

impl SweepOutcome {
    /// Whether the sweep was stopped before every run finished.
    #[must_use]
    pub fn interrupted(&self) -> bool {
        self.status.iter().any(Option::is_none)
    }

    /// Number of runs that ended with `status`.
    #[must_use]
    pub fn count(&self, status: Status) -> usize {
        self.status.iter().filter(|&&s| s == Some(status)).count()
    }
}

/// The summary columns before the parameters: the run, its seed, how it
/// ended and the loops it ran (a user's by its name, a built-in one by its
/// key).
pub const LEAD: [&str; 5] = ["run_id", "seed", "status", "inner_loop", "outer_loop"];

/// One finished run: its summary row and its wall-clock tick times.
type Finished = (Status, Vec<String>, [f64; 2]);

/// Runs every run of a sweep (or of its shard) and writes `summary.csv` (a
/// row per run, in run order), `timing.csv` and `manifest.json` into the
/// output folder (a shard's: `<out_dir>/shard_K_of_N/`), which it locks while
/// it runs. Each finished run is also appended, as one write, to
/// `summary.partial.csv`, so a sweep killed at any moment keeps every
/// finished row intact; `resume` reruns only what that file (or a finished
/// folder's summary) lacks.
///
/// `sweep` is the whole sweep, also for a shard: the manifest's fingerprint
/// covers every run. Runs are generated from their index as a worker takes
/// them, so nothing but a finished run's status and place in the partial file
/// is kept per run.
///
/// # Errors
/// A folder locked by another writer, resuming into a folder (or running a
/// shard next to shards) of a different sweep, writing the outputs.
pub fn run_sweep(sweep: &Sweep, opts: &SweepOptions) -> Result<SweepOutcome, SweepError> {
    run_sweep_with(sweep, opts, &run::Builtin, &run::Builtin)
}

/// [`run_sweep`] with a user's inner loop, outer loop or both ([`run::Builtin`]
/// for either): each run builds the user's loop where its scenario names it
/// or names no loop of that role (else the built-in loop it names), from its
/// own copies of `inner` and `outer` ([`run::run_with_loops`]). The summary
/// names every run's loops (`inner_loop`, `outer_loop`), and the manifest's
/// fingerprint covers the user's loops (`--resume` never takes a folder of
/// another controller for this sweep).
///
/// # Errors
/// As [`run_sweep`].
pub fn run_sweep_with<I, O>(
    sweep: &Sweep,
    opts: &SweepOptions,
    inner: &I,
    outer: &O,
) -> Result<SweepOutcome, SweepError>
where
    I: run::InnerLoopFactory + Clone + Sync,
    O: run::OuterLoopFactory + Clone + Sync,
{
    let dir = match opts.shard {
        Some(s) => opts.out_dir.join(s.dir_name()),
        None => opts.out_dir.clone(),
    };
    // each run's MuJoCo buffers go back to the system when it ends (else the
    // heap fragments and the sweep's memory grows with its number of runs)
    implab_mujoco::alloc::fix_mmap_threshold(128 * 1024);
    let (manifest, pool) = prepare(sweep, opts, &|sc| run::user_loops(sc, inner, outer))?;
    // a folder this sweep makes is removed again if it fails before its first run
    let unmade = Unmade {
        dir: dir.clone(),
        armed: !dir.exists(),
    };
    let lock = open_folder(&dir, manifest, opts)?;
    // this folder's runs: indices first, first + step, … below the sweep's count
    let (first, step) = opts.shard.map_or((0, 1), |s| (s.index, s.count));
    let mine = sweep.len().saturating_sub(first).div_ceil(step);
    let index_of = |j: usize| first + j * step;
    let metrics = summary_metrics(sweep.scenario().raw.metrics.late_window_s.is_some());
    let header = header(&sweep.param_names(), &metrics);
    let partial_path = dir.join("summary.partial.csv");
    let (kept, end_of_kept) =
        restart_partial(&dir, &partial_path, &header, opts, (0..mine).map(index_of))?;
    let resumed = kept.len();
    // the summary of an earlier sweep in this folder is no longer its result
    for stale in ["summary.csv", "summary.parquet", "timing.csv"] {
        match std::fs::remove_file(dir.join(stale)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(OutputError::io("removing", &dir.join(stale))(e).into())
            }
            _ => {}
        }
    }
    let partial = std::fs::OpenOptions::new()
        .append(true)
        .open(&partial_path)
        .map_err(OutputError::io("opening", &partial_path))?;
    let partial = Mutex::new((partial, end_of_kept));
    let scenes = Scenes::default();
    let bar = progress_bar(mine, opts.progress);
    bar.inc(resumed as u64);
    unmade.disarm();
    // a failed append ends the sweep: without its rows on disk it is no longer crash-safe
    let append_failed: Mutex<Option<String>> = Mutex::new(None);
    let failed = || append_failed.lock().map_or(true, |f| f.is_some());
    let stopped = || failed() || opts.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst));
    let rows: Vec<Option<Line>> = pool.install(|| {
        (0..mine)
            .into_par_iter()
            .map(|j| {
                let i = index_of(j);
                if let Some(&line) = kept.get(&i) {
                    return Some(line);
                }
                if stopped() {
                    return None;
                }
                let (status, mut line, timing) =
                    finish_run(sweep, i, &scenes, opts, &dir, (inner, outer), &metrics);
                line.extend(timing.iter().map(|v| implab_scenario::num(*v)));
                let text = csv_line(&line);
                drop(line);
                match append(&partial, &text) {
                    Err(e) => {
                        if let Ok(mut slot) = append_failed.lock() {
                            slot.get_or_insert(e);
                        }
                        None
                    }
                    Ok(at) => {
                        bar.inc(1);
                        Some((status, at, text.len() as u32))
                    }
                }
            })
            .collect()
    });
    bar.finish_and_clear();
    if let Some(e) = append_failed.lock().ok().and_then(|mut f| f.take()) {
        return Err(SweepError::Append {
            path: partial_path,
            why: e,
        });
    }
    let summary = match opts.tables.other_name("summary") {
        Some(name) if !opts.tables.csv => dir.join(name),
        _ => dir.join("summary.csv"),
    };
    let status: Vec<Option<Status>> = rows.iter().map(|r| r.as_ref().map(|f| f.0)).collect();
    let outcome = SweepOutcome {
        summary: summary.clone(),
        status,
        resumed,
        took_over: lock.took_over.clone(),
    };
    if outcome.interrupted() {
        return Ok(outcome);
    }
    drop(partial);
    write_summary(
        &partial_path,
        &header,
        &rows,
        &dir.join("timing.csv"),
        opts.tables.csv.then(|| dir.join("summary.csv")).as_deref(),
    )?;
    if let (Some(o), Some(name)) = (
        opts.tables.writes_other(),
        opts.tables.other_name("summary"),
    ) {
        let partial = summary_rows::PartialRows::open(&partial_path, &header, &rows)?;
        let path = dir.join(name);
        o.write_table(&path, &partial, &summary_rows::metadata(sweep.scenario()))
            .map_err(|source| OutputError::Write { path, source })?;
    }
    let _ = std::fs::remove_file(&partial_path);
    Ok(outcome)
}

/// This sweep's manifest and its worker threads, made before its folder
/// exists, so that a refused sweep leaves nothing behind: refused when a
/// sibling shard holds another sweep, the threads cannot start (a memory
/// limit) or the renderer of a filmed sweep does not work. `user_loops`
/// names the user's loops a run runs (the fingerprint's).
fn prepare(
    sweep: &Sweep,
    opts: &SweepOptions,
    user_loops: &dyn Fn(&Scenario) -> Option<String>,
) -> Result<(manifest::Manifest, rayon::ThreadPool), SweepError> {
    let mut manifest = manifest::Manifest::build_with(sweep, opts.shard, user_loops)?;
    manifest.code_version = implab_core::provenance::or_unknown(&opts.code_version).to_owned();
    check_siblings(&manifest, opts)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(SweepError::Threads)?;
    if let (Some(film), false) = (&opts.film, opts.video_runs.is_empty()) {
        film.preflight(sweep.scenario()).map_err(SweepError::Film)?;
    }
    Ok((manifest, pool))
}

/// The sweep's folder `dir`, made and locked, with `manifest` in it:
/// refused when it holds another sweep (on `resume`); the temporaries of a
/// killed sweep in it (its summary's, a manifest's) removed.
fn open_folder(
    dir: &Path,
    manifest: manifest::Manifest,
    opts: &SweepOptions,
) -> Result<lock::Lock, SweepError> {
    std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
    let lock = lock::Lock::acquire(dir, opts.break_lock)?;
    implab_core::stale::remove_stale_temps(dir);
    check_resume(dir, &manifest, opts)?;
    manifest.write(dir)?;
    Ok(lock)
}

/// (Re)starts the partial summary with the rows kept from an earlier sweep
/// of this folder (on `opts.resume`) of the runs `mine`, so a truncated last
/// line is dropped (and a run that failed for an I/O reason is run again):
/// where each kept run's line is, and where the file ends.
fn restart_partial(
    dir: &Path,
    partial_path: &Path,
    header: &[String],
    opts: &SweepOptions,
    mine: impl Iterator<Item = usize>,
) -> Result<(BTreeMap<usize, Line>, u64), SweepError> {
    let mut partial_header = header.to_vec();
    partial_header.extend(TIMING_NAMES.iter().map(|s| s.to_string()));
    let done = match opts.resume {
        true if partial_path.exists() => read_partial(partial_path, &partial_header)?,
        true => read_finished(dir, header, &opts.tables)?,
        false => BTreeMap::new(),
    };
    let mut text = csv_line(&partial_header);
    // where each run's line is in the partial file: the summary is assembled
    // from there at the end, so no finished row stays in memory
    let mut kept: BTreeMap<usize, Line> = BTreeMap::new();
    if !done.is_empty() {
        for i in mine {
            if let Some(row) = done
                .get(&manifest::run_id(i))
                .filter(|row| !failed_for_io(row, header.len()))
            {
                let line = csv_line(row);
                let status = from_partial(row, header.len()).0;
                kept.insert(i, (status, text.len() as u64, line.len() as u32));
                text.push_str(&line);
            }
        }
    }
    implab_core::output::write_bytes(partial_path, &text)?;
    Ok((kept, text.len() as u64))
}

/// Appends one row to the partial file in one write; where it starts.
fn append(partial: &Mutex<(std::fs::File, u64)>, text: &str) -> Result<u64, String> {
    let mut f = partial.lock().map_err(|_| "a worker crashed".to_string())?;
    let at = f.1;
    f.0.write_all(text.as_bytes())
        .and_then(|()| f.0.flush())
        .map_err(|e| e.to_string())?;
    f.1 += text.len() as u64;
    Ok(at)
}

/// Each distinct scene of a sweep, parsed once, when a run first needs it;
/// runs copy and edit it; a scene that does not load fails the runs that
/// use it, not the sweep.
#[derive(Default)]
struct Scenes(Mutex<BTreeMap<PathBuf, Result<Arc<Model>, String>>>);

impl Scenes {
    fn get(&self, path: &Path) -> Result<Arc<Model>, String> {
        let mut bases = self.0.lock().map_err(|_| "a worker crashed".to_string())?;
        bases
            .entry(path.to_owned())
            .or_insert_with(|| {
                Model::from_xml(path)
                    .map(Arc::new)
                    .map_err(|e| e.to_string())
            })
            .clone()
    }
}

/// Run `i` of the sweep, from its generation to its row (a run that cannot
/// be generated or whose scene does not load is a failed row).
fn finish_run<I: run::InnerLoopFactory + Clone, O: run::OuterLoopFactory + Clone>(
    sweep: &Sweep,
    i: usize,
    scenes: &Scenes,
    opts: &SweepOptions,
    dir: &Path,
    make: (&I, &O),
    metrics: &[&str],
) -> Finished {
    match sweep.generate(i) {
        Ok((r, scenario)) => match scenes.get(&r.scene_path) {
            Ok(base) => one_run(&r, scenario, &base, opts, dir, make, metrics),
            Err(why) => {
                let names = run::loop_names(&scenario, make.0, make.1);
                failed_spec(&r, &names, &why, metrics)
            }
        },
        Err(e) => {
            let r = RunSpec {
                index: i,
                id: manifest::run_id(i),
                seed: sweep.seed(i),
                params: sweep.params(i),
                scene_path: PathBuf::new(),
                cost: implab_scenario::limits::Cost::default(),
                base: sweep.base.clone(),
            };
            let names = run::loop_names(sweep.scenario(), make.0, make.1);
            failed_spec(&r, &names, &e.to_string(), metrics)
        }
    }
}

/// The output folder a sweep made, removed (with the manifest and partial
/// summary written into it) if the sweep fails before its first run starts:
/// a refused sweep leaves nothing behind. The lock is released first (it is
/// declared after this guard).
struct Unmade {
    dir: PathBuf,
    armed: bool,
}

impl Unmade {
    /// The runs start: the folder stays, whatever happens next.
    fn disarm(mut self) {
        self.armed = false;
    }
}

impl Drop for Unmade {
    fn drop(&mut self) {
        if self.armed {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// A finished run's line in the partial file: status, byte offset, length.
type Line = (Status, u64, u32);

/// Writes `summary.csv` and `timing.csv` in run order from the lines of the
/// partial file (the summary row, then the two tick times), one line in
/// memory at a time.
fn write_summary(
    partial: &Path,
    header: &[String],
    lines: &[Option<Line>],
    timing: &Path,
    summary: Option<&Path>,
) -> Result<(), OutputError> {
    use std::io::BufWriter;
    use std::os::unix::fs::FileExt;
    let f = std::fs::File::open(partial).map_err(OutputError::io("opening", partial))?;
    let write = |timing_tmp: &Path,
                 summary_tmp: Option<&Path>|
     -> Result<(), implab_core::BoxError> {
        let mut t = csv::Writer::from_writer(BufWriter::new(std::fs::File::create(timing_tmp)?));
        // without the CSV summary (another format alone) only the timing is written here
        let mut s = match summary_tmp {
            Some(p) => Some(csv::Writer::from_writer(BufWriter::new(
                std::fs::File::create(p)?,
            ))),
            None => None,
        };
        t.write_record(TIMING_HEADER)?;
        if let Some(s) = s.as_mut() {
            s.write_record(header)?;
        }
        let mut buf = Vec::new();
        for &(_, at, len) in lines.iter().flatten() {
            buf.resize(len as usize, 0);
            f.read_exact_at(&mut buf, at)
                .map_err(OutputError::io("reading", partial))?;
            let rec = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(&buf[..])
                .records()
                .next()
                .transpose()?
                .ok_or_else(|| format!("{}: a run's line is empty", partial.display()))?;
            if let Some(s) = s.as_mut() {
                s.write_record(rec.iter().take(header.len()))?;
            }
            let cell = |k: usize| rec.get(header.len() + k).unwrap_or("NaN");
            t.write_record([&rec[0], cell(0), cell(1)])?;
        }
        if let Some(s) = s.as_mut() {
            s.flush()?;
        }
        t.flush()?;
        Ok(())
    };
    implab_core::output::write_with(timing, |timing_tmp| match summary {
        Some(summary) => implab_core::output::write_with(summary, |summary_tmp| {
            write(timing_tmp, Some(summary_tmp))
        })
        .map_err(implab_core::BoxError::from),
        None => write(timing_tmp, None),
    })
}

/// The header of `timing.csv`: a run's wall-clock tick times, µs.
const TIMING_HEADER: [&str; 3] = ["run_id", "ctrl_tick_p50_us", "ctrl_tick_p99_us"];

/// The lines of a mismatch, as a list.
fn bullet_list(lines: &[String]) -> String {
    lines.iter().map(|l| format!("\n  - {l}")).collect()
}

/// On `resume`, refuses a folder whose manifest is of another sweep, or
/// whose rows have no manifest.
fn check_resume(
    dir: &Path,
    now: &manifest::Manifest,
    opts: &SweepOptions,
) -> Result<(), SweepError> {
    let scenario = &now.scenario_file;
    if opts.resume {
        match manifest::Manifest::read(dir)? {
            Some(m) => {
                let d = m.differences(now);
                if !d.is_empty() {
                    return Err(SweepError::OtherSweep(format!(
                        "{} holds a sweep of a different scenario (or code) than {scenario}; \
                         --resume would mix their rows:{}\n\
                         resume with the scenario it was started with, or run without \
                         --resume (or into another --out) to start afresh",
                        dir.display(),
                        bullet_list(&d)
                    )));
                }
            }
            None => {
                if ["summary.partial.csv", "summary.csv", "summary.parquet"]
                    .iter()
                    .any(|f| dir.join(f).exists())
                {
                    return Err(SweepError::OtherSweep(format!(
                        "{} has rows but no {}, so which sweep they belong to is unknown; \
                         run without --resume to start afresh",
                        dir.display(),
                        manifest::FILE
                    )));
                }
            }
        }
    }
    Ok(())
}

/// For a shard, refuses a sweep folder whose other shards (or whose own
/// manifest) are of another sweep, so that one folder never mixes two sweeps.
fn check_siblings(now: &manifest::Manifest, opts: &SweepOptions) -> Result<(), SweepError> {
    let scenario = &now.scenario_file;
    let Some(shard) = opts.shard else {
        return Ok(());
    };
    let mut others = vec![opts.out_dir.clone()];
    if let Ok(entries) = std::fs::read_dir(&opts.out_dir) {
        let mut subs: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .filter(|e| {
                e.file_name()
                    .to_str()
                    .and_then(shard::Shard::from_dir_name)
                    .is_some_and(|s| s != shard)
            })
            .map(|e| e.path())
            .collect();
        subs.sort();
        others.extend(subs);
    }
    for other in others {
        if let Some(m) = manifest::Manifest::read(&other)? {
            let d = m.differences(now);
            if !d.is_empty() {
                return Err(SweepError::OtherSweep(format!(
                    "{} holds a sweep of a different scenario (or code) than {scenario}, and shard {shard} \
                     would go next to it:{}\n\
                     run the shards of one sweep into one --out, and another sweep into another",
                    other.display(),
                    bullet_list(&d)
                )));
            }
        }
    }
    Ok(())
}

/// The rows of a finished sweep folder (`summary.csv` and `timing.csv`) in
/// the partial file's layout, by run id: what `resume` keeps when there is
/// no partial file.
fn read_finished(
    dir: &Path,
    header: &[String],
    tables: &implab_core::tables::Tables,
) -> Result<Rows, SweepError> {
    let mut out = BTreeMap::new();
    let path = dir.join("summary.csv");
    if !path.exists() {
        // a sweep that wrote its summary in another format alone
        if let Some(other) = tables.find(dir, "summary") {
            return read_finished_rows(dir, &other, header, tables);
        }
        return Ok(out);
    }
    let csv_error = |source| SweepError::Csv {
        path: path.clone(),
        source,
    };
    let mut reader = csv::Reader::from_path(&path).map_err(csv_error)?;
    let found: Vec<String> = reader
        .headers()
        .map_err(csv_error)?
        .iter()
        .map(String::from)
        .collect();
    if found != header {
        return Err(other_columns(&path));
    }
    let mut timing = read_timing(dir);
    for rec in reader.records() {
        let rec = rec.map_err(csv_error)?;
        let mut row: Vec<String> = rec.iter().map(String::from).collect();
        let nan = || ["NaN".to_string(), "NaN".to_string()];
        row.extend(timing.remove(&row[0]).unwrap_or_else(nan));
        out.insert(row[0].clone(), row);
    }
    Ok(out)
}

/// [`read_finished`] of a summary in another format.
fn read_finished_rows(
    dir: &Path,
    path: &Path,
    header: &[String],
    tables: &implab_core::tables::Tables,
) -> Result<Rows, SweepError> {
    let timing = read_timing(dir);
    let mut out = BTreeMap::new();
    let found = tables
        .read_rows(path, &mut |cells| {
            let mut row = cells.to_vec();
            let t = timing.get(&row[0]).cloned();
            row.extend(t.unwrap_or_else(|| ["NaN".to_string(), "NaN".to_string()]));
            out.insert(row[0].clone(), row);
            Ok(())
        })
        .map_err(|e| SweepError::OtherSweep(format!("{}: {e}", path.display())))?;
    if found != header {
        return Err(other_columns(path));
    }
    Ok(out)
}

/// A finished folder's `timing.csv` by run id (none where it is missing).
fn read_timing(dir: &Path) -> BTreeMap<String, [String; 2]> {
    let mut timing = BTreeMap::new();
    if let Ok(mut t) = csv::Reader::from_path(dir.join("timing.csv")) {
        for rec in t.records().filter_map(Result::ok) {
            if rec.len() == 3 {
                timing.insert(rec[0].to_string(), [rec[1].to_string(), rec[2].to_string()]);
            }
        }
    }
    timing
}

/// The finished rows of an interrupted sweep, by run id; lines that are not
/// whole rows (cut by a kill) are dropped.
fn read_partial(path: &Path, header: &[String]) -> Result<Rows, SweepError> {
    let mut out = BTreeMap::new();
    if !path.exists() {
        return Ok(out);
    }
    let text = std::fs::read_to_string(path).map_err(OutputError::io("reading", path))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(text.as_bytes());
    let found: Vec<String> = reader
        .headers()
        .map_err(|source| SweepError::Csv {
            path: path.to_owned(),
            source,
        })?
        .iter()
        .map(String::from)
        .collect();
    if found != header {
        return Err(other_columns(path));
    }
    let complete = text.ends_with('\n');
    let records: Vec<csv::StringRecord> = reader.records().filter_map(Result::ok).collect();
    let n = records.len();
    for (i, rec) in records.into_iter().enumerate() {
        // a last line without its newline was cut mid-write
        if rec.len() == header.len() && (complete || i + 1 < n) {
            out.insert(rec[0].to_string(), rec.iter().map(String::from).collect());
        }
    }
    Ok(out)
}

/// Summary rows by run id.
type Rows = BTreeMap<String, Vec<String>>;

/// A summary of a sweep with other columns than this one.
fn other_columns(path: &Path) -> SweepError {
    SweepError::OtherSweep(format!(
        "{} belongs to a different sweep (its columns differ); resume into a fresh folder",
        path.display()
    ))
}

/// A finished run read back from the partial file.
fn from_partial(row: &[String], summary_len: usize) -> Finished {
    let status = match row[2].as_str() {
        "ok" => Status::Ok,
        "diverged" => Status::Diverged,
        _ => Status::Failed,
    };
    let timing = [
        row[summary_len].parse().unwrap_or(f64::NAN),
        row[summary_len + 1].parse().unwrap_or(f64::NAN),
    ];
    (status, row[..summary_len].to_vec(), timing)
}

fn progress_bar(n: usize, show: bool) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The metrics of the summary: every figure but the wall-clock ones (those
/// go to `timing.csv`, so that the summary is reproducible bit for bit) and
/// `diverge_reason` (the last column, as text); then, where the scenario sets
/// `[metrics] late_window_s` (`late`), the final window's figures.
#[must_use]
pub fn summary_metrics(late: bool) -> Vec<&'static str> {
    NAMES
        .into_iter()
        .filter(|n| !TIMING_NAMES.contains(n) && *n != "diverge_reason")
        .chain(
            late.then_some(implab_core::metrics::late::LATE_NAMES)
                .into_iter()
                .flatten(),
        )
        .collect()
}

/// The summary header for these parameter names and metric columns
/// ([`summary_metrics`]).
#[must_use]
pub fn header(params: &[String], metrics: &[&str]) -> Vec<String> {
    let mut h: Vec<String> = LEAD.iter().map(|s| s.to_string()).collect();
    h.extend(params.iter().cloned());
    h.extend(metrics.iter().map(|m| m.to_string()));
    h.push("diverge_reason".into());
    h
}

/// One run with the loops from copies of the factories `make`.
fn run_one_loop<I: run::InnerLoopFactory + Clone, O: run::OuterLoopFactory + Clone>(
    make: (&I, &O),
    sc: &Scenario,
    world: World,
    opts: &run::RunOptions,
    observer: Option<&mut dyn run::TickObserver>,
) -> Result<run::RunResult, run::RunError> {
    let (mut inner, mut outer) = (make.0.clone(), make.1.clone());
    run::run_in_with_loops(sc, world, opts, observer, &mut inner, &mut outer)
}

fn one_run<I: run::InnerLoopFactory + Clone, O: run::OuterLoopFactory + Clone>(
    r: &RunSpec,
    scenario: Scenario,
    base: &Model,
    opts: &SweepOptions,
    dir: &Path,
    make: (&I, &O),
    metrics: &[&str],
) -> (Status, Vec<String>, [f64; 2]) {
    let mut row = vec![r.id.clone(), r.seed.to_string()];
    let names = run::loop_names(&scenario, make.0, make.1);
    let mut params: Vec<String> = vec![names.inner.clone(), names.outer.clone()];
    params.extend(r.params.iter().map(|(_, v)| value_text(v)));
    // a failed run leaves no half-written folder (its streamed trace goes)
    let streamed =
        implab_core::output::Streamed::new(&dir.join(&r.id), &["trace.csv", "trace.csv.partial"]);
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let world = World::build(&scenario, base)?;
        // memory flat in the run's duration; with --trace the trace streams
        // into the run's folder
        let tables = &opts.tables;
        let run_opts = run::RunOptions {
            bounded: true,
            trace_csv: (opts.trace && tables.csv).then(|| dir.join(&r.id).join("trace.csv")),
            sinks: match (
                opts.trace,
                tables.writes_other(),
                tables.other_name("trace"),
            ) {
                (true, Some(o), Some(name)) => vec![implab_core::record::SinkTo::new(
                    o.clone(),
                    dir.join(&r.id).join(name),
                )],
                _ => Vec::new(),
            },
            code_version: opts.code_version.clone(),
            ..run::RunOptions::default()
        };
        let film = match &opts.film {
            Some(f) if opts.video_runs.contains(&r.index) => Some(
                f.start(&scenario, &world, &dir.join(&r.id))
                    .map_err(SweepError::Film)?,
            ),
            _ => None,
        };
        let result = match film {
            Some(mut film) => {
                let result = run_one_loop(make, &scenario, world, &run_opts, Some(film.as_mut()))?;
                eprintln!(
                    "implab: {}: {}",
                    r.id,
                    film.finish().map_err(SweepError::Film)?
                );
                result
            }
            None => run_one_loop(make, &scenario, world, &run_opts, None)?,
        };
        let figures = opts.figures.as_deref();
        if opts.trace {
            run::write_outputs_as(&scenario, &result, &dir.join(&r.id), figures, tables)?;
        } else if let Some(frf) = &result.frf {
            // the frequency response is small: kept for every run (`implab plot`)
            run::write_frf_as(&scenario, frf, &dir.join(&r.id), figures, tables)?;
        }
        Ok::<_, SweepError>(result)
    }));
    match outcome {
        Ok(Ok(result)) => {
            streamed.keep();
            let status = if result.divergence.is_some() {
                Status::Diverged
            } else {
                Status::Ok
            };
            row.push(status.as_str().into());
            row.extend(params);
            let rows = result.metrics.to_rows();
            let value = |name: &str| rows.iter().find(|r| r.0 == name).map_or(f64::NAN, |r| r.1);
            row.extend(metrics.iter().map(|n| implab_scenario::num(value(n))));
            let timing = TIMING_NAMES.map(value);
            row.push(
                result
                    .divergence
                    .map(|(t, why)| format!("t = {t:.4} s: {why}"))
                    .unwrap_or_default(),
            );
            (status, row, timing)
        }
        Ok(Err(e)) => {
            let why = match io_caused(&e) {
                true => format!("{IO_FAILURE}{}", chain_text(&e)),
                false => chain_text(&e),
            };
            failed_row(row, params, &why, metrics)
        }
        Err(panic) => failed_row(
            row,
            params,
            &format!("crashed: {}", panic_message(panic.as_ref())),
            metrics,
        ),
    }
}

/// The start of a failed run's reason when a file operation failed (a full
/// disk, a folder that vanished): not the run's fault, so `--resume` runs
/// it again.
pub const IO_FAILURE: &str = "I/O failure: ";

/// Whether a file operation failed somewhere in `e`'s causes: an
/// [`std::io::Error`], a CSV writer's I/O error, or (for errors that keep
/// only the text of theirs, as plotters' and the PNG encoder's do) the
/// operating system's error text, which every OS error's message ends with.
fn io_caused(e: &(dyn std::error::Error + 'static)) -> bool {
    let mut cause = Some(e);
    while let Some(c) = cause {
        let csv_io = c
            .downcast_ref::<csv::Error>()
            .is_some_and(csv::Error::is_io_error);
        if c.is::<std::io::Error>() || csv_io || c.to_string().contains("(os error ") {
            return true;
        }
        cause = c.source();
    }
    false
}

/// Whether a summary row (as the partial file keeps it, `summary_len`
/// summary columns first) is a run that failed for an I/O reason.
fn failed_for_io(row: &[String], summary_len: usize) -> bool {
    row.get(2).is_some_and(|s| s == Status::Failed.as_str())
        && summary_len
            .checked_sub(1)
            .and_then(|k| row.get(k))
            .is_some_and(|why| why.starts_with(IO_FAILURE))
}

/// The text of a panic's payload (a MuJoCo fatal error, a message, or "panic").
#[must_use]
pub fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<implab_mujoco::handlers::MjFatal>()
        .map(ToString::to_string)
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panic".into())
}

/// The row of a run that could not start (with the loops it would have run).
fn failed_spec(
    r: &RunSpec,
    loops: &implab_core::metrics::LoopNames,
    why: &str,
    metrics: &[&str],
) -> Finished {
    let row = vec![r.id.clone(), r.seed.to_string()];
    let mut params = vec![loops.inner.clone(), loops.outer.clone()];
    params.extend(r.params.iter().map(|(_, v)| value_text(v)));
    failed_row(row, params, why, metrics)
}

fn failed_row(
    mut row: Vec<String>,
    params: Vec<String>,
    why: &str,
    metrics: &[&str],
) -> (Status, Vec<String>, [f64; 2]) {
    row.push(Status::Failed.as_str().into());
    row.extend(params);
    row.extend(metrics.iter().map(|_| "NaN".to_string()));
    row.push(why.to_string());
    (Status::Failed, row, [f64::NAN; 2])
}

/// A parameter value as the summary writes it.
fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => implab_scenario::num(*f),
        other => other.to_string(),
    }
}

/// Where a sweep writes by default: the scenario's output folder.
#[must_use]
pub fn default_out(sc: &Scenario) -> &Path {
    &sc.raw.output_dir
}

#[cfg(test)]
mod tests {
    use super::*;
    use implab_scenario::OuterLoopSpec;

    #[test]
    fn a_sweep_run_that_switches_the_outer_loop_drops_its_desired_force() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let good = std::fs::read_to_string(root.join("scenarios/press_and_wipe.toml")).unwrap();
        let ft = good.replace(
            "[sensor]\n",
            "[controller]\nouter = \"force_tracking\"\nf_des_n = 10.0\n[sensor]\n",
        );
        let (head, _) = ft.split_once("[expect]").unwrap_or((&ft, ""));
        let text = format!(
            "{head}\n[sweep]\n[[sweep.grid]]\nkey = \"controller.outer\"\n\
             values = [\"impedance\", \"force_tracking\"]\n"
        );
        let sc = Scenario::parse(&root.join("scenarios/test.toml"), &text).unwrap();
        let runs = Sweep::new(&sc).unwrap();
        let specs: Vec<_> = (0..2)
            .map(|i| runs.generate(i).unwrap().1.raw.outer_loop().unwrap())
            .collect();
        // the impedance run drops the file's force; the force-tracking run keeps it
        assert_eq!(specs[0], OuterLoopSpec::Impedance { fuzzy: false });
        assert_eq!(specs[1].f_des_n(), Some(10.0));
    }

    /// Every way a file operation's failure reaches a run's error is
    /// classed I/O (so `--resume` reruns the run); a run's own failure is not.
    #[test]
    fn io_failures_are_told_from_the_runs_own() {
        let full = || std::io::Error::from_raw_os_error(28);
        let out = implab_core::output::OutputError::io("writing", Path::new("x"))(full());
        let csv_err = csv::Error::from(full());
        let text_only = implab_core::BoxError::from(format!("cannot draw x.png: {}", full()));
        let ios: [&(dyn std::error::Error + 'static); 4] =
            [&out, &csv_err, text_only.as_ref(), &full()];
        for e in ios {
            assert!(io_caused(e), "{e}");
        }
        let own = SweepError::OtherSweep("the run diverged".into());
        assert!(!io_caused(&own));
        let row = |status: &str, why: &str| -> Vec<String> {
            ["run_00000", "1", status, "0.5", why]
                .iter()
                .map(|s| s.to_string())
                .collect()
        };
        let io_row = row("failed", &format!("{IO_FAILURE}writing x"));
        assert!(failed_for_io(&io_row, 5));
        assert!(!failed_for_io(&row("failed", "crashed: panic"), 5));
        assert!(!failed_for_io(&row("ok", &format!("{IO_FAILURE}x")), 5));
        // the partial file's rows carry the tick times after the summary's columns
        let mut with_timing = io_row.clone();
        with_timing.extend(["1.0".to_string(), "2.0".to_string()]);
        assert!(failed_for_io(&with_timing, 5));
    }
}
