//! `implab zwidth`: a scenario's `[zwidth]` map traced on every core (or one shard
//! of it), the shards joined, and the maps drawn.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use implab_core::run::{InnerLoopFactory, OuterLoopFactory};
use implab_scenario::Scenario;
use implab_sweep::shard::Shard;
use implab_sweep::zwidth::{self, Map, ZwidthOptions};

use super::load;
use super::sweep::{jobs_of, stop_flag};
use crate::{Loops, EXIT_INTERRUPTED};

/// The flags of `implab zwidth`.
pub(super) struct Request {
    /// Output folder (default: the scenario's `output_dir`).
    pub(super) out: Option<PathBuf>,
    /// Worker threads.
    pub(super) jobs: Option<usize>,
    /// Keep the points already evaluated.
    pub(super) resume: bool,
    /// This machine's shard.
    pub(super) shard: Option<Shard>,
    /// Join the shards instead of running.
    pub(super) merge: bool,
    /// The tuning file.
    pub(super) tuning: Option<PathBuf>,
    /// `KEY=TOML` overrides of the scenario.
    pub(super) set: Vec<String>,
    /// Take the folder over whatever its lock says.
    pub(super) break_lock: bool,
    /// Draw the maps when the map is whole.
    pub(super) plots: bool,
    /// The code version the map's folder records.
    pub(super) code_version: String,
}

/// The scenario with the `--set` overrides, validated again.
fn with_overrides(sc: Scenario, set: &[String]) -> anyhow::Result<Scenario> {
    if set.is_empty() {
        return Ok(sc);
    }
    let mut doc = sc.doc.clone();
    for s in set {
        let Some((key, value)) = s.split_once('=') else {
            bail!("--set {s}: expected KEY=TOML, e.g. zwidth.inner=[\"dbic\"]");
        };
        let parsed: toml::Table = toml::from_str(&format!("v = {value}"))
            .with_context(|| format!("--set {s}: `{value}` is not a TOML value"))?;
        let v = parsed
            .get("v")
            .cloned()
            .unwrap_or(toml::Value::Boolean(false));
        implab_scenario::overrides::set_key(&mut doc, key.trim(), v)
            .map_err(|m| anyhow::anyhow!("--set {s}: {m}"))?;
    }
    let raw = implab_scenario::check_doc(&doc)
        .map_err(|(k, m)| anyhow::anyhow!("{}: with --set: `{k}`: {m}", sc.path.display()))?;
    let (scene_path, urdf_path) = implab_scenario::document::model_files(
        &sc.path,
        &sc.text,
        &raw.robot.mjcf,
        &raw.robot.urdf,
    )?;
    Ok(Scenario {
        doc,
        raw,
        scene_path,
        urdf_path,
        ..sc
    })
}

/// The tuning file: a table per inner loop of dotted keys (`[tdc]`), or the
/// `tuned.toml` of `implab tune` (`[tuned.tdc]`).
fn read_tuning(path: &Path) -> anyhow::Result<BTreeMap<String, toml::Table>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the tuning {}", path.display()))?;
    let mut t: toml::Table =
        toml::from_str(&text).with_context(|| format!("parsing the tuning {}", path.display()))?;
    if let Some(toml::Value::Table(tuned)) = t.remove("tuned") {
        t.extend(tuned);
    }
    t.into_iter()
        .map(|(k, v)| match v {
            toml::Value::Table(keys) => Ok((k, keys)),
            _ => bail!(
                "{}: `{k}` must be a table of dotted keys for that inner loop",
                path.display()
            ),
        })
        .collect()
}

/// Draws the maps of a whole map folder into `dir/plots/`.
fn plots(dir: &Path) -> anyhow::Result<()> {
    let written = implab_plot::sweep::zwidth_map::plot_map_dir(dir).with_context(|| {
        format!(
            "the map is saved in {}, but drawing it failed",
            dir.display()
        )
    })?;
    eprintln!(
        "implab: wrote {} map files under {} (skip with --no-plots)",
        written.len(),
        dir.join("plots").display()
    );
    Ok(())
}

/// Runs (or merges) the map of `scenario` with `loops`.
pub(super) fn zwidth<I, O>(
    scenario: &Path,
    req: Request,
    loops: &Loops<I, O>,
) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory + Clone + Send + Sync,
    O: OuterLoopFactory + Clone + Send + Sync,
{
    let jobs = jobs_of(req.jobs)?;
    let sc = with_overrides(load(scenario, loops)?, &req.set)?;
    let tuning = req.tuning.as_deref().map(read_tuning).transpose()?;
    let map = Map::new(&sc, tuning.as_ref())?;
    let out_dir = req.out.unwrap_or_else(|| sc.raw.output_dir.clone());
    if req.merge {
        let o = zwidth::merge_map(&map, &out_dir, req.break_lock)?;
        eprintln!(
            "implab: merged {} lines ({} points) into {}",
            o.traced,
            o.points,
            o.dir.display()
        );
        if req.plots {
            plots(&o.dir)?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    let lines = (0..map.lines())
        .filter(|&i| req.shard.map_or(true, |s| s.contains(i)))
        .count();
    eprintln!(
        "implab: {lines} lines ({} panels × {} K_d{}) of {} on {jobs} threads into {}",
        map.panels.len(),
        map.k_d.len(),
        req.shard
            .map(|s| format!(", shard {s}"))
            .unwrap_or_default(),
        sc.raw.name,
        out_dir
            .join(req.shard.map(|s| s.dir_name()).unwrap_or_default())
            .display()
    );
    let start = std::time::Instant::now();
    let mut opts = ZwidthOptions::new(jobs, out_dir);
    opts.resume = req.resume;
    opts.stop = Some(stop_flag()?);
    opts.shard = req.shard;
    opts.break_lock = req.break_lock;
    opts.progress = true;
    opts.code_version = req.code_version.clone();
    let o = zwidth::run_map(&map, &opts, &loops.inner, &loops.outer)?;
    if let Some(h) = &o.took_over {
        eprintln!("implab: took over the stale lock of {h} (that process is gone)");
    }
    let wall = start.elapsed().as_secs_f64();
    let per_point = o.point_wall_s / o.points.max(1) as f64;
    if o.interrupted() {
        eprintln!(
            "implab: interrupted after {} of {} lines; the points are in {}; the same \
             command with --resume continues",
            o.traced,
            o.lines,
            o.dir.join(implab_sweep::zwidth::store::PARTIAL).display()
        );
        return Ok(ExitCode::from(EXIT_INTERRUPTED));
    }
    eprintln!(
        "implab: {} lines, {} points ({} kept, {} runs) in {wall:.1} s wall; {per_point:.2} s \
         per point and thread; results in {}",
        o.traced,
        o.points,
        o.kept,
        o.runs,
        o.dir.display()
    );
    if req.plots && req.shard.is_none() {
        plots(&o.dir)?;
    }
    Ok(ExitCode::SUCCESS)
}
