//! `implab tune`: one stated procedure that chooses every inner loop's free
//! parameters for a scenario's target impedance, so that loops compared side
//! by side are tuned the same way for the same target and constraints.
//!
//! # The procedure
//! 1. **The scenario** is a press at a table with an `[excitation]` (a
//!    virtual hand along the task normal) and a `[tune]` section; its target
//!    impedance, sensor and encoders are those of the study.
//! 2. **One rule per loop** ([`space`]) reduces each loop to two or three
//!    physical parameters (a fraction α of the controller's own joint inertia
//!    for M̄, a bandwidth ωn, a damping ratio ζ, an integral ratio, a fuzzy
//!    universe scale, DB-IC's friction slip speed), scaled from what the
//!    controller knows: the diagonal of its joint-space inertia at the pose
//!    where the excitation acts.
//! 3. **Every candidate** runs the scenario five ways ([`evaluate`]): the
//!    rendered impedance in free space and in contact at
//!    `tune.contact_stiffness_n_m`; the torque the sensor's and encoders'
//!    noise causes; a press on the stiffest table; that press with the
//!    study's model error (`tune.payload_kg` × `tune.link_mass_scale`).
//! 4. **The objective** is the band where the rendered impedance stays within
//!    1 dB / 10° of the target in both free space and contact (the smaller
//!    `z_band_hz`; a figure that is not trusted counts as 0 Hz).
//! 5. **The constraints**, each reported: TDC's stability margin ≥ 0 on every
//!    run (TDC loops); no divergence; the press on the stiffest table stable
//!    (no contact loss, chatter < 0.1) and passive (port energy ≥ −1 mJ), also
//!    under the model error; the noise torque's RMS at most
//!    `tune.torque_noise_max_frac` of every joint's actuator limit; no torque
//!    at its actuator limit; DB-IC's rigid task axes (an impedance of their
//!    own, `M·K2`) at least ten times stiffer than the target's `K_d`.
//! 6. **The search** ([`search`]): a seeded Halton design, then a compass
//!    search from its best point, `tune.evaluations` candidates per loop,
//!    each round evaluated in parallel; deterministic whatever the thread
//!    count, resumable from `history.csv` ([`history`]).
//! 7. **The result** ([`report`]): `tuned.toml`, an overlay a scenario
//!    includes (`include = "…/tuned.toml"`: each loop's values in its
//!    `[tuned.<loop>]` table, applied when that loop runs), `report.md` (the
//!    shipped and the tuned values with every figure and constraint) and one
//!    Bode plot per loop, shipped against tuned, in free space.

pub mod evaluate;
pub mod history;
pub mod report;
pub mod search;
pub mod space;

use std::path::PathBuf;

use implab_scenario::{InnerLoopKind, Scenario};
use rayon::prelude::*;

pub use evaluate::{Bench, Candidate, Evaluation};
pub use history::History;

/// Why a tuning could not run or write its results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TuneError {
    /// The scenario has no `[tune]` or no `[excitation]`.
    #[error("the scenario has no [tune] section (and an [excitation] along the task normal)")]
    NoTuneSection,
    /// A variant of the scenario does not validate.
    #[error(transparent)]
    Scenario(#[from] implab_scenario::ScenarioError),
    /// A variant's key cannot be set.
    #[error("a variant of the tuning scenario: {0}")]
    Variant(String),
    /// The world or the controller's model cannot be built.
    #[error(transparent)]
    Run(#[from] implab_core::run::RunError),
    /// The working pose could not be found.
    #[error("finding the working pose (the free-space run with the scenario's own loop): {0}")]
    WorkingPose(String),
    /// The output folder holds a tuning already.
    #[error("{} holds a tuning already (history.csv): pass --resume to continue it, or another --out", .0.display())]
    Exists(PathBuf),
    /// The folder holds a tuning of another scenario.
    #[error("{} holds a tuning of another scenario or setting ({why}); use another --out", dir.display())]
    Foreign {
        /// The folder.
        dir: PathBuf,
        /// What differs.
        why: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The history could not be read.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
    /// A report file could not be written.
    #[error(transparent)]
    Output(#[from] implab_core::output::OutputError),
    /// The thread pool could not be built.
    #[error("building the thread pool: {0}")]
    Pool(String),
}

/// How a tuning is carried out, beyond its scenario.
#[derive(Debug, Clone)]
pub struct TuneOptions {
    /// The output folder.
    pub out_dir: PathBuf,
    /// Worker threads.
    pub jobs: usize,
    /// Continue the tuning in `out_dir` from its `history.csv`.
    pub resume: bool,
    /// Show a progress bar.
    pub progress: bool,
    /// Tune only these loops (none: the scenario's `tune.loops`).
    pub loops: Option<Vec<InnerLoopKind>>,
}

/// A loop's tuning: its shipped and tuned evaluations and every candidate.
#[derive(Debug, Clone)]
pub struct LoopTuning {
    /// The loop.
    pub kind: InnerLoopKind,
    /// The scenario's own values for it.
    pub shipped: Evaluation,
    /// The best candidate.
    pub tuned: Evaluation,
    /// Every candidate, in the order evaluated.
    pub history: Vec<Evaluation>,
    /// The keys the tuned values set.
    pub keys: Vec<(String, toml::Value)>,
}

/// A whole tuning.
#[derive(Debug, Clone)]
pub struct TuneOutcome {
    /// Each loop's tuning, in the order tuned.
    pub loops: Vec<LoopTuning>,
    /// The overlay written (`tuned.toml`).
    pub overlay: PathBuf,
    /// The report written (`report.md`).
    pub report: PathBuf,
}

/// Evaluates batches in parallel on a pool, taking what the history holds,
/// appending what it makes.
struct Parallel<'a> {
    bench: &'a Bench,
    pool: &'a rayon::ThreadPool,
    history: &'a mut History,
    bar: &'a indicatif::ProgressBar,
    failed: Option<TuneError>,
}

impl search::Evaluator for Parallel<'_> {
    fn evaluate(&mut self, batch: &[Candidate]) -> Vec<Evaluation> {
        let todo: Vec<&Candidate> = batch
            .iter()
            .filter(|c| self.history.find(c).is_none())
            .collect();
        let bench = self.bench;
        let bar = self.bar;
        let made: Vec<Evaluation> = self.pool.install(|| {
            todo.par_iter()
                .map(|c| {
                    let e = bench.evaluate(c);
                    bar.inc(1);
                    e
                })
                .collect()
        });
        for e in made {
            if let Err(err) = self.history.push(e) {
                self.failed.get_or_insert(err);
            }
        }
        bar.inc((batch.len() - todo.len()) as u64);
        batch
            .iter()
            .map(|c| {
                self.history
                    .find(c)
                    .cloned()
                    .expect("every candidate was evaluated or found")
            })
            .collect()
    }
}

/// Tunes the loops of `sc`'s `[tune]` into `opts.out_dir`.
///
/// # Errors
/// A scenario without `[tune]`, a variant that does not validate, a folder
/// holding another tuning, a file that cannot be written.
pub fn tune(sc: &Scenario, opts: &TuneOptions) -> Result<TuneOutcome, TuneError> {
    let spec = sc.raw.tune.clone().ok_or(TuneError::NoTuneSection)?;
    let loops = opts.loops.clone().unwrap_or_else(|| spec.loops.clone());
    // the scenario's variants first: a tuning that cannot run writes nothing
    let bench = Bench::new(sc)?;
    report::check_manifest(&opts.out_dir, sc, opts.resume)?;
    let mut history = History::open(&opts.out_dir, opts.resume)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| TuneError::Pool(e.to_string()))?;
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(((spec.evaluations + 1) * loops.len()) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} candidates  {elapsed} elapsed, about {eta} left  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut out = Vec::new();
    for kind in loops {
        bar.set_message(kind.label());
        let d = space::params(kind, spec.dbic_friction).len();
        let mut eval = Parallel {
            bench: &bench,
            pool: &pool,
            history: &mut history,
            bar: &bar,
            failed: None,
        };
        use search::Evaluator;
        let shipped = eval
            .evaluate(&[Candidate {
                kind,
                u: Vec::new(),
            }])
            .remove(0);
        let evs = search::search(kind, d, spec.evaluations, spec.seed, &mut eval);
        if let Some(e) = eval.failed.take() {
            return Err(e);
        }
        let tuned = search::best(&evs)
            .cloned()
            .unwrap_or_else(|| shipped.clone());
        out.push(LoopTuning {
            kind,
            keys: bench.keys(&tuned.candidate),
            shipped,
            tuned,
            history: evs,
        });
    }
    bar.finish_and_clear();
    let (overlay, report) = report::write(&opts.out_dir, &bench, &out)?;
    Ok(TuneOutcome {
        loops: out,
        overlay,
        report,
    })
}

/// The folder's manifest name.
pub const MANIFEST: &str = "tune.json";
