//! `implab bench`: the speed of the loop against the physical limit of the
//! engine, the controllers' tick times, sweep scaling, and sweep memory.
//!
//! Everything is measured in one process on the machine at hand (the memory
//! figures in child processes, so that each sweep's peak is its own).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use implab_mujoco::{Data, Model};

use implab_core::output::OutputError;
use implab_core::record::JointSeries;
use implab_core::run::{self, LoopProfile, RunError, RunOptions, RunResult, World};
use implab_scenario::sections::INNER_LOOPS;
use implab_scenario::{Scenario, ScenarioError};
use implab_sweep::{self as sweep, SweepError, SweepOptions};

pub mod python;

use python::PythonOutcome;

/// Why the bench could not measure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The scenario does not parse or validate.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A run could not be built or carried out.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A sweep could not be carried out.
    #[error(transparent)]
    Sweep(#[from] SweepError),
    /// MuJoCo refused the model or the data.
    #[error(transparent)]
    Model(#[from] implab_mujoco::MjError),
    /// The plant refused the scene.
    #[error(transparent)]
    Sim(#[from] implab_sim::SimError),
    /// The renderer failed.
    #[error(transparent)]
    Render(#[from] implab_render::RenderError),
    /// A temporary file or folder could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The temporary scenario could not be written (`what`).
    #[error("{what}")]
    Toml {
        /// What was being written.
        what: &'static str,
        /// The TOML writer's error.
        source: toml::ser::Error,
    },
    /// A child `implab` process could not be started.
    #[error("starting an implab {command}")]
    Child {
        /// `run` or `sweep`.
        command: &'static str,
        /// The spawn error.
        source: std::io::Error,
    },
    /// A scenario the bench cannot measure on, or a child that reported no figure.
    #[error("{0}")]
    Unusable(String),
}

/// One line of the report.
#[derive(Debug, Clone)]
pub struct Row {
    /// What was measured.
    pub what: String,
    /// The figure, with its unit.
    pub value: String,
    /// The target, where the issue sets one.
    pub target: String,
}

/// What `implab bench` measures besides the loops against the engine.
#[derive(Debug, Clone, Default)]
pub struct BenchOptions {
    /// The memory measurements (child processes, about half an hour).
    pub memory: bool,
    /// Only the scenario's own loop (sleep off and on, its profile) and the
    /// Python loop: no other inner loop, video, sweep or memory figure.
    pub quick: bool,
    /// The interpreter for the Python user's loop (`bench/python_loop.py`);
    /// `None`: the first `python3`/`python` on `PATH` that imports mujoco
    /// and numpy, else the Python loop is skipped with the reason.
    pub python: Option<PathBuf>,
}

/// The default scenario's loop against the Python user's loop, in control
/// ticks per second, each with the engine it ran on.
#[derive(Debug, Clone)]
pub struct PythonComparison {
    /// implab's engine (`mj_versionString`).
    pub implab_engine: String,
    /// implab's closed loop, control ticks per wall-clock second (the
    /// fastest of its runs, the scenario's sleep setting).
    pub implab_ticks_per_s: f64,
    /// The Python loop's figure, or why it was skipped.
    pub python: PythonOutcome,
}

impl PythonComparison {
    /// implab's ticks/s over the Python loop's (`None`: skipped).
    #[must_use]
    pub fn ratio(&self) -> Option<f64> {
        match &self.python {
            PythonOutcome::Ran(p) => Some(self.implab_ticks_per_s / p.ticks_per_s),
            PythonOutcome::Skipped(_) => None,
        }
    }

    /// The comparison as a JSON object.
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::json!({
            "implab_engine": self.implab_engine,
            "implab_ticks_per_s": self.implab_ticks_per_s,
            "ratio": self.ratio(),
        });
        match &self.python {
            PythonOutcome::Ran(p) => {
                v["python"] = serde_json::json!({
                    "interpreter": p.interpreter.display().to_string(),
                    "mujoco": p.mujoco,
                    "ticks_per_s": p.ticks_per_s,
                    "ticks": p.ticks,
                    "wall_s": p.wall_s,
                    "sleep": p.sleep,
                    "hold_normal_force_n": p.hold_normal_force_n,
                });
            }
            PythonOutcome::Skipped(why) => v["python_skipped"] = why.clone().into(),
        }
        v
    }
}

/// The bench's report: its rows and the comparison with the Python loop.
#[derive(Debug, Clone)]
pub struct Report {
    /// The rows, in order.
    pub rows: Vec<Row>,
    /// implab's loop against the Python loop (`None`: memory only).
    pub python: Option<PythonComparison>,
}

impl Report {
    /// The report as JSON: `engine`, `rows` (`what`, `value`, `target`) and
    /// `python` ([`PythonComparison::to_json`], or null).
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        let rows: Vec<_> = self
            .rows
            .iter()
            .map(|r| serde_json::json!({"what": r.what, "value": r.value, "target": r.target}))
            .collect();
        serde_json::json!({
            "engine": implab_mujoco::engine().version,
            "rows": rows,
            "python": self.python.as_ref().map(PythonComparison::to_json),
        })
    }
}

/// Peak resident memory of this process so far (`VmHWM`), MiB, where the
/// system tells it.
#[must_use]
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// The models the bare replays of a loop step, loaded once for all its
/// rounds: the full scene, and (sleep on) the model the sleeping loop steps
/// while every dish sleeps (the scene without its dishes, prepared as the
/// plant prepares it).
struct BareModels {
    world: World,
    lite: Option<Arc<Model>>,
}

impl BareModels {
    fn load(s: &Scenario) -> Result<Self, BenchError> {
        let mut world = World::load(s)?;
        let lite = match world.robot_only.take() {
            Some(mut lite) => {
                implab_sim::prepare_robot_only(&world.model, &mut lite, &world.scene)?;
                Some(Arc::new(lite))
            }
            None => None,
        };
        Ok(Self { world, lite })
    }

    /// Bare `mj_step` throughput, physics steps per second: the first `ticks`
    /// rows of a closed-loop run's joint torques replayed with nothing but
    /// `mj_step` (no sensor, controller, surface law, sleep test or
    /// recording), on the robot-only model (`asleep`) or the full scene.
    fn rate(
        &self,
        torques: &JointSeries,
        ticks: usize,
        substeps: usize,
        asleep: bool,
    ) -> Result<f64, BenchError> {
        let world = &self.world;
        let mut data = if asleep {
            let lite = self
                .lite
                .clone()
                .ok_or_else(|| BenchError::Unusable("the scene has no robot-only model".into()))?;
            let mut d = Data::new(lite)?;
            let home = world.model.key_qpos(world.scene.home);
            let n = d.qpos().len();
            d.qpos_mut().copy_from_slice(&home[..n]);
            d.forward();
            d
        } else {
            let mut d = Data::new(world.model.clone())?;
            world.scene.reset(&mut d, &world.spec);
            d
        };
        let ticks = ticks.min(torques.len());
        let start = Instant::now();
        for tau in torques.iter().take(ticks) {
            for (a, t) in world.scene.actuators.iter().zip(tau) {
                data.ctrl_mut()[a.index()] = *t;
            }
            for _ in 0..substeps {
                data.step();
            }
        }
        Ok((ticks * substeps) as f64 / start.elapsed().as_secs_f64())
    }
}

/// Rounds of every timed measurement; the fastest of each counts (the others
/// met more of the machine's other work: a shared machine only ever slows a
/// run down).
const REPEATS: usize = 5;

/// Bare `mj_step` throughput on the schedule a sleeping run stepped, physics
/// steps per second: its ticks with every dish asleep at the robot-only rate,
/// the others (the dishes settling before they may sleep, and any wake) at
/// the full scene's rate. This is the bare engine on the same sleeping scene:
/// a loop cannot step the robot-only model before its dishes have slept.
fn bare_schedule_rate(stats: &implab_sim::SleepStats, bare_awake: f64, bare_asleep: f64) -> f64 {
    let (lite, all) = (stats.robot_only_ticks as f64, stats.ticks.max(1) as f64);
    all / (lite / bare_asleep + (all - lite) / bare_awake)
}

/// A closed loop timed beside the bare engine on the scene it steps.
struct Paired {
    /// The fastest of the loop's runs (all the same bit for bit).
    result: RunResult,
    /// Each tick's fastest controller time over the runs, µs.
    best_ticks: Vec<f64>,
    /// The loop's physics steps per second, in its fastest run.
    rate: f64,
    /// Bare `mj_step` on the full scene, steps/s (over the ticks the loop
    /// stepped it: all of them with sleep off, the awake ones with sleep on).
    bare_awake: f64,
    /// Bare `mj_step` on the robot-only model, steps/s (sleep on only).
    bare_asleep: Option<f64>,
}

impl Paired {
    /// The bare engine's rate on the loop's own schedule, steps/s.
    fn bare(&self) -> f64 {
        match (self.bare_asleep, &self.result.sleep) {
            (Some(lite), Some(stats)) => bare_schedule_rate(stats, self.bare_awake, lite),
            _ => self.bare_awake,
        }
    }

    /// The loop's rate over the bare engine's on its schedule.
    fn ratio(&self) -> f64 {
        self.rate / self.bare()
    }
}

/// [`REPEATS`] rounds of a closed-loop run followed by the bare replays of its
/// torques on the models it stepped; the fastest of each counts. Timed in
/// alternation, the loop and its bare figure meet the same machine: a ratio
/// of two figures measured seconds apart carries the machine's drift between
/// them (tens of per cent on a shared machine).
fn paired(sc: &Scenario, sleep: bool, substeps: usize) -> Result<Paired, BenchError> {
    let mut s = sc.clone();
    s.raw.sim.sleep = sleep;
    let plain = RunOptions::default();
    let bare = BareModels::load(&s)?;
    let mut best: Option<Paired> = None;
    for _ in 0..REPEATS {
        let r = bench_run(&s, &plain)?;
        let rate = loop_rate(&r, substeps);
        let stats = r.sleep.unwrap_or_default();
        let (awake_ticks, lite) = if sleep {
            let awake = usize::try_from(stats.ticks.saturating_sub(stats.robot_only_ticks))
                .unwrap_or(usize::MAX);
            let lite = bare.rate(&r.trace.tau_nm, usize::MAX, substeps, true)?;
            (awake, Some(lite))
        } else {
            (usize::MAX, None)
        };
        let full = if awake_ticks == 0 {
            f64::INFINITY
        } else {
            bare.rate(&r.trace.tau_nm, awake_ticks, substeps, false)?
        };
        best = Some(match best {
            None => Paired {
                best_ticks: r.tick_times_us.clone(),
                result: r,
                rate,
                bare_awake: full,
                bare_asleep: lite,
            },
            Some(mut b) => {
                for (t, u) in b.best_ticks.iter_mut().zip(&r.tick_times_us) {
                    *t = t.min(*u);
                }
                if r.wall_s < b.result.wall_s {
                    (b.result, b.rate) = (r, rate);
                }
                b.bare_awake = b.bare_awake.max(full);
                b.bare_asleep = b.bare_asleep.zip(lite).map(|(x, y)| x.max(y));
                b
            }
        });
    }
    best.ok_or_else(|| BenchError::Unusable("no repetition ran".into()))
}

/// The controller's tick times of a sleeping loop: p50 and p99 of its
/// fastest run, and of each tick's fastest over the runs.
fn tick_row(inner: &impl std::fmt::Display, p: &Paired) -> Row {
    let mut ticks = p.result.tick_times_us.clone();
    let (p50, p99) = (percentile(&mut ticks, 0.5), percentile(&mut ticks, 0.99));
    let mut best_ticks = p.best_ticks.clone();
    let (b50, b99) = (
        percentile(&mut best_ticks, 0.5),
        percentile(&mut best_ticks, 0.99),
    );
    Row {
        what: format!("controller tick, {inner}"),
        value: format!(
            "p50 {p50:.2} µs, p99 {p99:.2} µs in the fastest run; each tick's fastest of \
             {REPEATS}: p50 {b50:.2} µs, p99 {b99:.2} µs"
        ),
        target: "p99 < 10 µs".into(),
    }
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// A closed-loop run for the bench; one that diverges or runs no tick is an
/// error (its figures would be meaningless).
fn bench_run(s: &Scenario, opts: &RunOptions) -> Result<RunResult, BenchError> {
    let sleep = s.raw.sim.sleep;
    let result = run::run_in_with(s, World::load(s)?, opts, None)?;
    if let Some((t, why)) = &result.divergence {
        return Err(BenchError::Unusable(format!(
            "{} ({}, sleep {}) diverged at t = {t:.4} s: {why}; the bench needs a scenario \
             that runs to its end",
            s.path.display(),
            s.raw.controller.inner,
            if sleep { "on" } else { "off" }
        )));
    }
    if result.trace.len() < 2 || result.tick_times_us.is_empty() || result.wall_s <= 0.0 {
        return Err(BenchError::Unusable(format!(
            "{} ran no control tick: the bench needs a trajectory of at least two ticks",
            s.path.display()
        )));
    }
    Ok(result)
}

/// Physics steps per second of a closed-loop run.
fn loop_rate(result: &RunResult, substeps: usize) -> f64 {
    (result.trace.len() * substeps) as f64 / result.wall_s
}

/// The name of the scenario `bench/python_loop.py` writes out in Python.
const PYTHON_SCENARIO: &str = "press_and_wipe";

/// The Python user's loop timed beside implab's `own` loop (the scenario's
/// sleep setting), and the report's rows of both.
fn python_rows(sc: &Scenario, own: &Paired, opts: &BenchOptions) -> (Vec<Row>, PythonComparison) {
    let sleep = sc.raw.sim.sleep;
    let outcome = if sc.raw.name == PYTHON_SCENARIO {
        python::measure(opts.python.as_deref(), run::duration_s(sc), sleep, REPEATS)
    } else {
        PythonOutcome::Skipped(format!(
            "{} is the `{PYTHON_SCENARIO}` scenario's loop, not `{}`'s",
            python::SCRIPT,
            sc.raw.name
        ))
    };
    let cmp = PythonComparison {
        implab_engine: implab_mujoco::engine().version.to_owned(),
        implab_ticks_per_s: own.result.trace.len() as f64 / own.result.wall_s,
        python: outcome,
    };
    let sleeping = if sleep { "on" } else { "off" };
    let mut rows = Vec::new();
    match &cmp.python {
        PythonOutcome::Ran(p) => {
            rows.push(Row {
                what: format!(
                    "Python user's loop ({}, mujoco {} from PyPI + numpy, MuJoCo's sleeping {})",
                    python::SCRIPT,
                    p.mujoco,
                    if p.sleep { "on" } else { "off" }
                ),
                value: format!(
                    "{:.0} ticks/s (fastest of {REPEATS}; {} ticks in {:.3} s; hold force {} N)",
                    p.ticks_per_s,
                    p.ticks,
                    p.wall_s,
                    p.hold_normal_force_n
                        .map_or_else(|| "—".to_owned(), |f| format!("{f:.2}"))
                ),
                target: String::new(),
            });
            rows.push(Row {
                what: format!(
                    "closed loop, {}, sleep {sleeping}, over the Python loop (control ticks/s)",
                    sc.raw.controller.inner
                ),
                value: format!(
                    "{:.2}× (implab on MuJoCo {}: {:.0} ticks/s; Python on mujoco {}: {:.0} \
                     ticks/s)",
                    cmp.ratio().unwrap_or(f64::NAN),
                    cmp.implab_engine,
                    cmp.implab_ticks_per_s,
                    p.mujoco,
                    p.ticks_per_s
                ),
                target: "≥ 10×".into(),
            });
        }
        PythonOutcome::Skipped(why) => {
            eprintln!("implab bench: the Python loop is skipped: {why}");
            rows.push(Row {
                what: "Python user's loop".into(),
                value: format!("skipped: {why}"),
                target: String::new(),
            });
        }
    }
    (rows, cmp)
}

/// Runs the benchmark on a scenario (the default press-and-wipe) and returns
/// the report. `exe` is the implab binary, for the memory measurements.
///
/// # Errors
/// Loading the scenario or its models, writing the temporary sweeps, or a
/// scenario that diverges or runs no tick.
pub fn bench(scenario: &Path, exe: &Path, opts: &BenchOptions) -> Result<Report, BenchError> {
    let sc = Scenario::load(scenario)?;
    let mut rows = vec![Row {
        what: "engine".into(),
        value: format!("MuJoCo {}", implab_mujoco::engine().version),
        target: String::new(),
    }];
    let substeps = implab_sim::substeps(sc.raw.sim.control_period_s, sc.raw.sim.timestep_s)?;
    // side by side: the loop without and with sleeping dinnerware, each timed
    // in alternation with the bare engine on the scene it steps
    let awake = paired(&sc, false, substeps)?;
    let asleep = paired(&sc, true, substeps)?;
    rows.extend(loop_rows(&sc, &awake, &asleep));
    let (py_rows, comparison) =
        python_rows(&sc, if sc.raw.sim.sleep { &asleep } else { &awake }, opts);
    rows.extend(py_rows);
    rows.extend(profile_rows(&sc)?);
    let report = |rows| Report {
        rows,
        python: Some(comparison),
    };
    if opts.quick {
        rows.push(tick_row(&sc.raw.controller.inner, &asleep));
        return Ok(report(rows));
    }
    rows.extend(inner_loop_rows(&sc, &asleep, substeps)?);
    rows.extend(video_rows(&sc)?);
    rows.push(sweep_row(&sc)?);
    if opts.memory {
        rows.extend(memory_rows(&sc, exe)?);
    }
    Ok(report(rows))
}

/// The closed loop's rates against the bare engine's, sleep off and on.
fn loop_rows(sc: &Scenario, awake: &Paired, asleep: &Paired) -> Vec<Row> {
    let mut rows = Vec::new();
    let bare_asleep = asleep.bare_asleep.unwrap_or(f64::NAN);
    let slept = asleep.result.sleep.unwrap_or_default();
    rows.push(Row {
        what: "bare mj_step, every dish awake (the loop's torques replayed)".into(),
        value: format!(
            "{:.0} steps/s ({:.2} µs/step)",
            awake.bare_awake,
            1e6 / awake.bare_awake
        ),
        target: "the physical limit".into(),
    });
    rows.push(Row {
        what: "bare mj_step, every dish asleep (the robot-only model)".into(),
        value: format!(
            "{bare_asleep:.0} steps/s ({:.2} µs/step)",
            1e6 / bare_asleep
        ),
        target: "the physical limit".into(),
    });
    rows.push(Row {
        what: format!("closed loop, {}, sleep off", sc.raw.controller.inner),
        value: format!(
            "{:.0} steps/s, ratio {:.2} to bare awake; {:.2} s simulated in {:.3} s",
            awake.rate,
            awake.ratio(),
            awake.result.trace.t_s.last().copied().unwrap_or(0.0),
            awake.result.wall_s
        ),
        target: "ratio ≥ 0.9".into(),
    });
    rows.push(Row {
        what: format!("closed loop, {}, sleep on", sc.raw.controller.inner),
        value: format!(
            "{:.0} steps/s, ratio {:.2} to bare on the same schedule ({:.0} steps/s), {:.2} \
             to bare asleep throughout; {:.3} s wall; all dishes asleep for {} of {} ticks",
            asleep.rate,
            asleep.ratio(),
            asleep.bare(),
            asleep.rate / bare_asleep,
            asleep.result.wall_s,
            slept.robot_only_ticks,
            slept.ticks
        ),
        target: "ratio ≥ 0.9".into(),
    });
    rows.push(Row {
        what: "sleep speed-up of the closed loop".into(),
        value: format!("{:.2}×", asleep.rate / awake.rate),
        target: "≥ 2.5×".into(),
    });
    rows
}

/// The per-step profile of the loop's parts, sleep off and on, and
/// MuJoCo's share of the loop.
fn profile_rows(sc: &Scenario) -> Result<Vec<Row>, BenchError> {
    let mut rows = Vec::new();
    // the per-step profile, in separate runs (the clock reads cost a little);
    // the fastest of the repetitions counts
    implab_mujoco::profile::enable();
    let profiled = RunOptions {
        profile: true,
        ..RunOptions::default()
    };
    let prof = [false, true].map(|sleep| {
        let mut s = sc.clone();
        s.raw.sim.sleep = sleep;
        let mut best: Option<LoopProfile> = None;
        for _ in 0..REPEATS {
            let p = bench_run(&s, &profiled)?.profile.unwrap_or_default();
            if best.as_ref().map_or(true, |b| p.wall_us < b.wall_us) {
                best = Some(p);
            }
        }
        Ok::<_, BenchError>(best.unwrap_or_default())
    });
    implab_mujoco::profile::disable();
    let prof: Vec<LoopProfile> = prof.into_iter().collect::<Result<_, BenchError>>()?;
    for (what, f) in PROFILE_PARTS {
        let per_step = |p: &LoopProfile| f(p) / p.plant.physics_steps.max(1) as f64;
        rows.push(Row {
            what: format!("profile: {what}"),
            value: format!(
                "{:.2} µs/step sleep off, {:.2} µs/step sleep on",
                per_step(&prof[0]),
                per_step(&prof[1])
            ),
            target: String::new(),
        });
    }
    // MuJoCo's time over the loop's, both from the same run: the loop's speed
    // against the engine doing exactly the loop's steps (the same states and
    // contacts), untouched by the machine's drift between runs
    let share = |p: &LoopProfile| p.plant.mujoco_us / p.wall_us.max(f64::MIN_POSITIVE);
    rows.push(Row {
        what:
            "profile: MuJoCo's share of the loop's wall time (its steps' own rate over the loop's)"
                .into(),
        value: format!(
            "{:.2} sleep off, {:.2} sleep on",
            share(&prof[0]),
            share(&prof[1])
        ),
        target: "≥ 0.9".into(),
    });
    Ok(rows)
}

/// Every inner loop the scenario has gains for: its rate and tick times.
fn inner_loop_rows(
    sc: &Scenario,
    asleep: &Paired,
    substeps: usize,
) -> Result<Vec<Row>, BenchError> {
    let mut rows = Vec::new();
    for &inner in INNER_LOOPS {
        let mut s = sc.clone();
        s.raw.controller.inner = inner.into();
        if s.raw.inner_loop().is_err() {
            // a loop whose gains the scenario does not give (no `[tdc]`)
            rows.push(Row {
                what: format!("closed loop, {inner}, sleep on"),
                value: format!("not run: the scenario has no section for {}", inner.key()),
                target: String::new(),
            });
            continue;
        }
        // the scenario's own loop was timed above
        let fresh;
        let p = if sc.raw.controller.inner == inner {
            asleep
        } else {
            fresh = paired(&s, true, substeps)?;
            &fresh
        };
        rows.push(Row {
            what: format!("closed loop, {inner}, sleep on"),
            value: format!(
                "{:.0} steps/s, ratio {:.2} to bare on the same schedule, {:.2} to bare \
                 asleep throughout; {:.3} s wall",
                p.rate,
                p.ratio(),
                p.rate / p.bare_asleep.unwrap_or(f64::NAN),
                p.result.wall_s
            ),
            target: "ratio ≥ 0.9".into(),
        });
        rows.push(tick_row(&inner, p));
    }
    Ok(rows)
}

/// A sweep of 4 runs per core, on one thread and on all: the parallel efficiency.
fn sweep_row(sc: &Scenario) -> Result<Row, BenchError> {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let runs = seeds_sweep(sc, 4 * cores)?;
    let mut times = Vec::new();
    for jobs in [1, cores] {
        let dir = std::env::temp_dir().join(format!("implab-bench-{}-{jobs}", std::process::id()));
        let start = Instant::now();
        sweep::run_sweep(&runs, &SweepOptions::new(jobs, dir.clone()))?;
        times.push(start.elapsed().as_secs_f64());
        std::fs::remove_dir_all(&dir).ok();
    }
    Ok(Row {
        what: format!("sweep of {} runs", runs.len()),
        value: format!(
            "--jobs 1: {:.2} s, --jobs {cores}: {:.2} s, parallel efficiency {:.2}",
            times[0],
            times[1],
            times[0] / (cores as f64 * times[1])
        ),
        target: "efficiency ≥ 0.9".into(),
    })
}

/// Peak resident memory of child processes: sweeps of 100, 1 000 and 10 000
/// short runs, and one run of the scenario as it is and stretched to an hour
/// of simulated time.
///
/// # Errors
/// Writing the temporary scenarios, or a child that reports no peak.
pub fn memory_rows(sc: &Scenario, exe: &Path) -> Result<Vec<Row>, BenchError> {
    let mut rows = Vec::new();
    let mut sweeps = Vec::new();
    for n in [100, 1000, 10000] {
        let start = Instant::now();
        let mib = sweep_peak_memory(sc, exe, n)?;
        sweeps.push(mib);
        rows.push(Row {
            what: format!("peak memory, sweep of {n} runs of 0.06 s"),
            value: format!("{mib:.1} MiB ({:.0} s wall)", start.elapsed().as_secs_f64()),
            target: "within 5 % of each other".into(),
        });
    }
    let spread = |v: &[f64]| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(l, h), &x| (l.min(x), h.max(x)));
        100.0 * (hi - lo) / lo
    };
    rows.push(Row {
        what: "peak memory spread, sweeps of 100 to 10 000 runs".into(),
        value: format!("{:.1} %", spread(&sweeps)),
        target: "≤ 5 %".into(),
    });
    let mut runs = Vec::new();
    for extra_s in [0.0, 3600.0 - run::duration_s(sc)] {
        let start = Instant::now();
        let (mib, sim_s) = run_peak_memory(sc, exe, extra_s.max(0.0))?;
        runs.push(mib);
        rows.push(Row {
            what: format!("peak memory, one `implab run` of {sim_s:.0} s simulated"),
            value: format!("{mib:.1} MiB ({:.0} s wall)", start.elapsed().as_secs_f64()),
            target: "flat in duration".into(),
        });
    }
    rows.push(Row {
        what: "peak memory, the hour-long run against the short one".into(),
        value: format!("{:+.1} %", 100.0 * (runs[1] - runs[0]) / runs[0]),
        target: "≤ 5 %".into(),
    });
    Ok(rows)
}

/// The parts of the per-step profile, each as µs summed over a run.
type ProfilePart = (&'static str, fn(&LoopProfile) -> f64);
const PROFILE_PARTS: [ProfilePart; 6] = [
    ("MuJoCo collision detection", |p| p.plant.collision_us),
    ("MuJoCo constraints (build, project, solve)", |p| {
        p.plant.constraint_us
    }),
    (
        "rest of MuJoCo (kinematics, inertia, dynamics, integration)",
        |p| p.plant.mujoco_us - p.plant.collision_us - p.plant.constraint_us,
    ),
    (
        "plant (surface law, sensor emulation, contacts, sleep test)",
        |p| p.plant.plant_us,
    ),
    ("controller", |p| p.controller_us),
    ("recording (ground truth, trace)", |p| p.recording_us),
];

/// Peak RSS (MiB) of an `implab run` child on the scenario with `extra_s`
/// seconds added to its hold phase, and the simulated duration.
fn run_peak_memory(sc: &Scenario, exe: &Path, extra_s: f64) -> Result<(f64, f64), BenchError> {
    // model paths made absolute: the child's scenario lives in a temporary folder
    let mut doc = run::rerunnable_doc(sc);
    doc.remove("expect");
    doc.remove("sweep");
    // the phase that holds (or repeats) what the task does in steady state
    let key = match sc.raw.task {
        implab_scenario::TaskKind::PressAndWipe => Some("trajectory.hold_s".to_string()),
        implab_scenario::TaskKind::PressAndHold => Some("press_and_hold.press_s".to_string()),
        _ => implab_scenario::limits::last_segment_key(&sc.raw),
    }
    .ok_or_else(|| BenchError::Unusable("the task has no segment to lengthen".into()))?;
    let held = implab_scenario::limits::segments(&sc.raw)
        .into_iter()
        .find(|s| s.0 == key)
        .map_or(0.0, |s| s.1);
    implab_scenario::overrides::set_key(&mut doc, &key, toml::Value::Float(held + extra_s))
        .map_err(BenchError::Unusable)?;
    let sim_s = run::duration_s(sc) + extra_s;
    let text = toml::to_string(&doc).map_err(|source| BenchError::Toml {
        what: "writing the bench scenario",
        source,
    })?;
    let tag = format!("run_{}_{}", std::process::id(), extra_s as u64);
    let mib = child_peak_memory(exe, &text, &tag, "run")?;
    Ok((mib, sim_s))
}

/// A sweep of `n` full-length runs of the scenario over seeds.
fn seeds_sweep(sc: &Scenario, n: usize) -> Result<sweep::Sweep, BenchError> {
    // model paths made absolute: the child's scenario lives in a temporary folder
    let mut doc = run::rerunnable_doc(sc);
    doc.remove("expect");
    doc.remove("sweep");
    let mut text = toml::to_string(&doc).map_err(|source| BenchError::Toml {
        what: "writing the bench sweep",
        source,
    })?;
    text.push_str(&format!("\n[sweep]\nseeds = {n}\n"));
    let sc = Scenario::parse(&sc.path, &text)?;
    Ok(sweep::Sweep::new(&sc)?)
}

fn short_sweep_text(sc: &Scenario, n: usize) -> Result<String, BenchError> {
    // model paths made absolute: the child's scenario lives in a temporary folder
    let mut doc = run::rerunnable_doc(sc);
    doc.remove("expect");
    doc.remove("sweep");
    // very short runs (60 ticks), the dishes awake (no robot-only model to
    // load per run): the sweep's own footprint per run is what is measured
    for (key, _) in implab_scenario::limits::segments(&sc.raw) {
        implab_scenario::overrides::set_key(&mut doc, &key, toml::Value::Float(0.01))
            .map_err(BenchError::Unusable)?;
    }
    implab_scenario::overrides::set_key(&mut doc, "sim.sleep", toml::Value::Boolean(false))
        .map_err(BenchError::Unusable)?;
    let mut text = toml::to_string(&doc).map_err(|source| BenchError::Toml {
        what: "writing the bench sweep",
        source,
    })?;
    text.push_str(&format!("\n[sweep]\nseeds = {n}\nmax_runs = {n}\n"));
    Ok(text)
}

/// Peak RSS (MiB) of an `implab sweep` child running `n` short runs.
fn sweep_peak_memory(sc: &Scenario, exe: &Path, n: usize) -> Result<f64, BenchError> {
    let text = short_sweep_text(sc, n)?;
    child_peak_memory(
        exe,
        &text,
        &format!("sweep_{}_{n}", std::process::id()),
        "sweep",
    )
}

/// Peak RSS (MiB) of an implab child (`command` = `run` or `sweep`) on a
/// scenario text, as the child reports it.
fn child_peak_memory(
    exe: &Path,
    text: &str,
    tag: &str,
    command: &'static str,
) -> Result<f64, BenchError> {
    let base = format!("implab-bench-mem-{}-{tag}", std::process::id());
    let dir = std::env::temp_dir().join(&base);
    std::fs::create_dir_all(&dir).map_err(OutputError::io("creating", &dir))?;
    let file = std::env::temp_dir().join(format!("{base}.toml"));
    std::fs::write(&file, text).map_err(OutputError::io("writing", &file))?;
    let out = std::process::Command::new(exe)
        .arg(command)
        .arg(&file)
        .arg("--out")
        .arg(&dir)
        // the hour-long run and the 10 000-run sweep are over the default budget
        .arg("--yes")
        .output();
    std::fs::remove_file(&file).ok();
    std::fs::remove_dir_all(&dir).ok();
    let out = out.map_err(|source| BenchError::Child { command, source })?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    stderr
        .lines()
        .find_map(|l| l.strip_prefix("implab: peak memory "))
        .and_then(|v| v.trim_end_matches(" MiB").parse().ok())
        .ok_or_else(|| {
            BenchError::Unusable(format!("the {command} printed no peak memory: {stderr}"))
        })
}

/// An observer that does nothing: the cost of the per-tick hook itself.
struct NoOp;

impl run::TickObserver for NoOp {
    fn tick(
        &mut self,
        _t_s: f64,
        _state: &Data,
        _normal_force_n: f64,
    ) -> Result<(), implab_core::BoxError> {
        Ok(())
    }
}

/// The video hook's cost when off (no observer) against an observer called
/// on every tick that does nothing, best of three runs each; and the
/// renderer's frame rate at the scenario's `[video]` size.
fn video_rows(sc: &Scenario) -> Result<Vec<Row>, BenchError> {
    let mut best = [f64::INFINITY; 2];
    for _ in 0..3 {
        best[0] = best[0].min(run::run_in(sc, World::load(sc)?)?.wall_s);
        let mut noop = NoOp;
        best[1] = best[1].min(run::run_observed(sc, World::load(sc)?, Some(&mut noop))?.wall_s);
    }
    let mut rows = vec![Row {
        what: "video off: loop without observer / with a no-op observer every tick".into(),
        value: format!(
            "{:.3} s / {:.3} s (best of 3); ratio {:.3}",
            best[0],
            best[1],
            best[1] / best[0]
        ),
        target: "no measurable cost when off".into(),
    }];
    let world = World::load(sc)?;
    let v = sc.raw.video.clone().unwrap_or_default();
    let value = match implab_video::renderer(sc, &world, None) {
        Ok((mut r, cam)) => {
            let mut data = Data::new(world.model.clone())?;
            world.scene.reset(&mut data, &world.spec);
            data.forward();
            r.render(&data, &cam, None)?;
            let n = 20;
            let start = Instant::now();
            for _ in 0..n {
                r.render(&data, &cam, Some(("t", "0 s")))?;
            }
            let dt = start.elapsed().as_secs_f64() / f64::from(n);
            format!(
                "{:.1} frames/s ({:.1} ms/frame, {})",
                1.0 / dt,
                1e3 * dt,
                r.gl_vendor()
            )
        }
        Err(e) => format!("unavailable: {e}"),
    };
    rows.push(Row {
        what: format!(
            "rendering {}×{} px (copy, mj_forward, render, read back)",
            v.width_px, v.height_px
        ),
        value,
        target: "—".into(),
    });
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_rate_weighs_each_model_by_its_ticks() {
        let stats = |lite, ticks| implab_sim::SleepStats {
            robot_only_ticks: lite,
            ticks,
            ..implab_sim::SleepStats::default()
        };
        let (awake, asleep) = (1_000.0, 9_000.0);
        assert_eq!(bare_schedule_rate(&stats(10, 10), awake, asleep), asleep);
        assert_eq!(bare_schedule_rate(&stats(0, 10), awake, asleep), awake);
        // half the ticks at each rate: the harmonic mean, 1 800 steps/s
        let half = bare_schedule_rate(&stats(5, 10), awake, asleep);
        assert!((half - 1_800.0).abs() < 1e-9, "{half}");
    }
}
