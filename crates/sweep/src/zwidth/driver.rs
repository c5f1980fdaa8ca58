//! Running a map (or a shard of it) in parallel, resumably, and joining shards.
//!
//! Every finished point is appended to `points.partial.csv` as one write. A line is
//! traced by the deterministic search of [`super::search`] whose evaluations look the
//! point up first in the points already on disk (`--resume`) and run it only when it is
//! missing; a merge runs no point at all and names the lines no shard finished. When
//! every line of the folder is traced, `points.csv` and `timing.csv` replace the partial
//! file, and a whole map (not a shard) also gets `boundary.csv` and `areas.csv`.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use implab_core::output::OutputError;
use implab_core::record::{csv_line, csv_text};
use implab_core::run::{InnerLoopFactory, OuterLoopFactory};
use implab_mujoco::Model;
use rayon::prelude::*;

use super::eval::{evaluate, Point};
use super::search::{trace, Line, Stopped};
use super::store::{self, Manifest};
use super::{num, Map, ZwidthError, PREDICATES};
use crate::shard::Shard;

/// How a map runs.
#[derive(Debug, Clone)]
pub struct ZwidthOptions {
    /// Worker threads (lines run in parallel).
    pub jobs: usize,
    /// The map's folder (a shard writes into `<out_dir>/shard_K_of_N/`).
    pub out_dir: PathBuf,
    /// Keep the points already in the folder.
    pub resume: bool,
    /// Set from outside (Ctrl-C) to start no new point.
    pub stop: Option<Arc<AtomicBool>>,
    /// Run only this shard's lines.
    pub shard: Option<Shard>,
    /// Take the folder over even if its lock names another holder.
    pub break_lock: bool,
    /// Show a progress bar (over lines).
    pub progress: bool,
    /// The code version `zwidth.json` records
    /// (`implab_core::BuildInfo::code_version`; empty: `unknown`): a folder
    /// of another build is not resumed, shards of different builds not merged.
    pub code_version: String,
}

impl ZwidthOptions {
    /// Options for `jobs` threads into `out_dir`, afresh, no progress bar.
    #[must_use]
    pub fn new(jobs: usize, out_dir: PathBuf) -> Self {
        ZwidthOptions {
            jobs,
            out_dir,
            resume: false,
            stop: None,
            shard: None,
            break_lock: false,
            progress: false,
            code_version: String::new(),
        }
    }
}

/// What a map run produced.
#[derive(Debug, Clone)]
pub struct ZwidthOutcome {
    /// The folder written.
    pub dir: PathBuf,
    /// Lines of this folder.
    pub lines: usize,
    /// Lines traced to the end.
    pub traced: usize,
    /// Points of this folder (evaluated now or kept).
    pub points: usize,
    /// Points kept from an earlier run (`--resume`) or read from the shards (merge).
    pub kept: usize,
    /// Wall time of all the folder's points, summed over threads, s.
    pub point_wall_s: f64,
    /// Runs behind the folder's points (two per point).
    pub runs: usize,
    /// A stale lock taken over.
    pub took_over: Option<crate::lock::Holder>,
}

impl ZwidthOutcome {
    /// Whether some line was not finished (stopped).
    #[must_use]
    pub fn interrupted(&self) -> bool {
        self.traced < self.lines
    }
}

type Cache = BTreeMap<(usize, u64), Point>;

/// Runs the lines of `map` (or of its shard) with the loop factories `inner` and
/// `outer`, into `opts.out_dir`; see the module docs.
///
/// # Errors
/// A folder of another map (`--resume`), a locked folder, a file that cannot be
/// written, a scene that does not load.
pub fn run_map<I, O>(
    map: &Map,
    opts: &ZwidthOptions,
    inner: &I,
    outer: &O,
) -> Result<ZwidthOutcome, ZwidthError>
where
    I: InnerLoopFactory + Clone + Sync,
    O: OuterLoopFactory + Clone + Sync,
{
    let dir = match opts.shard {
        Some(s) => opts.out_dir.join(s.dir_name()),
        None => opts.out_dir.clone(),
    };
    implab_mujoco::alloc::fix_mmap_threshold(128 * 1024);
    let manifest = Manifest::of(map, opts.shard, &opts.code_version)?;
    std::fs::create_dir_all(&dir).map_err(OutputError::io("creating", &dir))?;
    let lock = crate::lock::Lock::acquire(&dir, opts.break_lock)?;
    let pulses = pulse_count(map);
    let kept: Cache = if opts.resume {
        if let Some(m) = Manifest::read(&dir)? {
            if !m.same_map(&manifest) {
                return Err(ZwidthError::OtherMap(format!(
                    "{} holds another map ({} of implab {}, code {}, fingerprint {}; now \
                     code {}, fingerprint {}): --resume would mix their points; run \
                     without --resume or into another --out",
                    dir.display(),
                    m.scenario_file,
                    m.implab_version,
                    m.code_version,
                    crate::manifest::short(&m.fingerprint),
                    manifest.code_version,
                    crate::manifest::short(&manifest.fingerprint)
                )));
            }
        }
        store::read_points(&dir, pulses)?
    } else {
        Cache::new()
    };
    manifest.write(&dir)?;
    for stale in [store::POINTS, store::TIMING, "boundary.csv", "areas.csv"] {
        let _ = std::fs::remove_file(dir.join(stale));
    }
    // restart the partial file with the points kept
    let partial_path = dir.join(store::PARTIAL);
    let mut text = csv_line(store::header(pulses, true));
    for p in kept.values() {
        text.push_str(&csv_line(store::row(map, p, true)));
    }
    implab_core::output::write_bytes(&partial_path, &text)?;
    drop(text);
    let partial = Mutex::new(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&partial_path)
            .map_err(OutputError::io("opening", &partial_path))?,
    );
    let model = Model::from_xml(&map.base().scene_path)
        .map_err(|e| ZwidthError::OtherMap(format!("loading the scene: {e}")))?;
    let mine: Vec<usize> = (0..map.lines())
        .filter(|&i| opts.shard.map_or(true, |s| s.contains(i)))
        .collect();
    let kept_n = kept.len();
    let cache = Mutex::new(kept);
    let append_failed: Mutex<Option<String>> = Mutex::new(None);
    let stopped = || {
        append_failed.lock().map_or(true, |f| f.is_some())
            || opts.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst))
    };
    let bar = crate::progress_bar(mine.len(), opts.progress);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(ZwidthError::Threads)?;
    let lines: Vec<(usize, Option<Line>)> = pool.install(|| {
        mine.par_iter()
            .map(|&line| {
                let traced = trace(PREDICATES.len(), &map.scan, map.section.resolution, |b| {
                    let key = (line, b.to_bits());
                    if let Some(p) = cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
                        return Ok(p.predicates());
                    }
                    if stopped() {
                        return Err(Stopped);
                    }
                    let p = evaluate(map, line, b, &model, (inner, outer)).map_err(|e| {
                        if let Ok(mut f) = append_failed.lock() {
                            f.get_or_insert(e.to_string());
                        }
                        Stopped
                    })?;
                    let text = csv_line(store::row(map, &p, true));
                    let written = partial
                        .lock()
                        .map_err(|_| "a worker crashed".to_string())
                        .and_then(|mut f| {
                            f.write_all(text.as_bytes())
                                .and_then(|()| f.flush())
                                .map_err(|e| e.to_string())
                        });
                    if let Err(e) = written {
                        if let Ok(mut f) = append_failed.lock() {
                            f.get_or_insert(e);
                        }
                        return Err(Stopped);
                    }
                    let pred = p.predicates();
                    if let Ok(mut c) = cache.lock() {
                        c.insert(key, p);
                    }
                    Ok(pred)
                });
                bar.inc(1);
                (line, traced.ok())
            })
            .collect()
    });
    bar.finish_and_clear();
    if let Some(e) = append_failed.lock().ok().and_then(|mut f| f.take()) {
        return Err(ZwidthError::OtherMap(format!(
            "the map stopped: {e}; the points already in {} are kept (`--resume`)",
            partial_path.display()
        )));
    }
    drop(partial);
    let cache = cache.into_inner().unwrap_or_default();
    let traced: Vec<(usize, Line)> = lines
        .into_iter()
        .filter_map(|(i, l)| l.map(|l| (i, l)))
        .collect();
    let outcome = ZwidthOutcome {
        dir: dir.clone(),
        lines: mine.len(),
        traced: traced.len(),
        points: cache.len(),
        kept: kept_n,
        point_wall_s: cache.values().map(|p| p.wall_s).sum(),
        runs: 2 * cache.len(),
        took_over: lock.took_over.clone(),
    };
    if outcome.interrupted() {
        return Ok(outcome);
    }
    store::write_points(map, &dir, cache.values(), pulses)?;
    let _ = std::fs::remove_file(&partial_path);
    if opts.shard.is_none() {
        write_results(map, &dir, &traced, &cache)?;
    }
    Ok(outcome)
}

/// Joins the shards in `out_dir` (`shard_K_of_N/`, all of one count) into the whole
/// map's files there: every line is traced again from the shards' points, and none is
/// run.
///
/// # Errors
/// No shard, shards of another map or count, or lines that no shard finished (named,
/// with the command that runs them).
pub fn merge_map(
    map: &Map,
    out_dir: &Path,
    break_lock: bool,
) -> Result<ZwidthOutcome, ZwidthError> {
    let mut manifest = Manifest::of(map, None, "")?;
    let mut code: Option<(String, PathBuf)> = None;
    let pulses = pulse_count(map);
    let mut cache = Cache::new();
    let mut count = None;
    let mut found = Vec::new();
    let entries = std::fs::read_dir(out_dir).map_err(OutputError::io("reading", out_dir))?;
    let mut dirs: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .filter(|e| {
            e.file_name()
                .to_str()
                .and_then(Shard::from_dir_name)
                .is_some()
        })
        .map(|e| e.path())
        .collect();
    dirs.sort();
    for d in &dirs {
        let Some(m) = Manifest::read(d)? else {
            continue;
        };
        match &code {
            Some((c, first)) if *c != m.code_version => {
                return Err(ZwidthError::OtherMap(format!(
                    "{} was written by code {} and {} by code {}: shards of different \
                     builds do not merge; run the shards of one of them again with the \
                     other's build",
                    first.display(),
                    c,
                    d.display(),
                    m.code_version
                )));
            }
            Some(_) => {}
            None => code = Some((m.code_version.clone(), d.clone())),
        }
        if m.fingerprint != manifest.fingerprint || m.implab_version != manifest.implab_version {
            return Err(ZwidthError::OtherMap(format!(
                "{} is a shard of another map (fingerprint {}, this map's {})",
                d.display(),
                crate::manifest::short(&m.fingerprint),
                crate::manifest::short(&manifest.fingerprint)
            )));
        }
        let s = m
            .shard
            .ok_or_else(|| ZwidthError::OtherMap(format!("{} is not a shard", d.display())))?;
        if count.is_some_and(|c| c != s.count) {
            return Err(ZwidthError::OtherMap(format!(
                "{} holds shards of different counts; merge one count at a time",
                out_dir.display()
            )));
        }
        count = Some(s.count);
        found.push(s);
        cache.extend(store::read_points(d, pulses)?);
    }
    let Some(n) = count else {
        return Err(ZwidthError::Missing(format!(
            "{} holds no shard of this map (shard_K_of_N folders)",
            out_dir.display()
        )));
    };
    let mut traced = Vec::new();
    let mut missing: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for line in 0..map.lines() {
        match trace(PREDICATES.len(), &map.scan, map.section.resolution, |b| {
            cache
                .get(&(line, b.to_bits()))
                .map(Point::predicates)
                .ok_or(Stopped)
        }) {
            Ok(l) => traced.push((line, l)),
            Err(Stopped) => missing.entry(line % n).or_default().push(line),
        }
    }
    if !missing.is_empty() {
        let text: Vec<String> = missing
            .iter()
            .map(|(k, lines)| {
                format!(
                    "shard {k}/{n}: {} line(s) not finished (e.g. line {}){}; run \
                     `implab zwidth {} --shard {k}/{n} --resume`",
                    lines.len(),
                    lines[0],
                    if found.iter().any(|s| s.index == *k) {
                        ""
                    } else {
                        ", no folder"
                    },
                    map.base().path.display()
                )
            })
            .collect();
        return Err(ZwidthError::Missing(format!(
            "the shards in {} do not cover the map:\n  - {}",
            out_dir.display(),
            text.join("\n  - ")
        )));
    }
    let _lock = crate::lock::Lock::acquire(out_dir, break_lock)?;
    // the whole map's code is its shards' one
    if let Some((c, _)) = code {
        manifest.code_version = c;
    }
    manifest.write(out_dir)?;
    // the points of the map only (a shard may hold points a finished line no longer asks for)
    let used: Cache = traced
        .iter()
        .flat_map(|(line, l)| l.points.iter().map(move |(b, _)| (*line, b.to_bits())))
        .filter_map(|k| cache.get(&k).map(|p| (k, p.clone())))
        .collect();
    store::write_points(map, out_dir, used.values(), pulses)?;
    write_results(map, out_dir, &traced, &used)?;
    Ok(ZwidthOutcome {
        dir: out_dir.to_owned(),
        lines: map.lines(),
        traced: traced.len(),
        points: used.len(),
        kept: used.len(),
        point_wall_s: used.values().map(|p| p.wall_s).sum(),
        runs: 2 * used.len(),
        took_over: None,
    })
}

fn pulse_count(map: &Map) -> usize {
    map.base()
        .raw
        .perturbation
        .as_ref()
        .map_or(0, |p| p.at_s.len())
}

/// The intervals of a region as text: `105.3–3890.1; …` (empty: none).
fn intervals_text(r: &super::search::Region) -> String {
    r.intervals
        .iter()
        .map(|(a, b)| format!("{}–{}", sig(*a), sig(*b)))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Four significant digits.
fn sig(v: f64) -> String {
    format!("{}", format!("{v:.4e}").parse::<f64>().unwrap_or(v))
}

/// The area of each panel's region for predicate `p`, decades² (trapezoids in
/// log10 K_d of each line's length in decades of B_d).
#[must_use]
pub fn areas(map: &Map, traced: &[(usize, Line)], p: usize) -> Vec<f64> {
    let by_line: BTreeMap<usize, &Line> = traced.iter().map(|(i, l)| (*i, l)).collect();
    let nk = map.k_d.len();
    (0..map.panels.len())
        .map(|panel| {
            let len = |j: usize| {
                by_line
                    .get(&(panel * nk + j))
                    .map_or(f64::NAN, |l| l.regions[p].decades())
            };
            (0..nk - 1)
                .map(|j| 0.5 * (len(j) + len(j + 1)) * (map.k_d[j + 1] / map.k_d[j]).log10())
                .sum()
        })
        .collect()
}

/// Length in decades of B_d of the intersection of two regions' intervals.
fn both_decades(a: &super::search::Region, b: &super::search::Region) -> f64 {
    let mut s = 0.0;
    for &(a0, a1) in &a.intervals {
        for &(b0, b1) in &b.intervals {
            let (lo, hi) = (a0.max(b0), a1.min(b1));
            if hi > lo {
                s += (hi / lo).log10();
            }
        }
    }
    s
}

/// The closed-form limits on B_d of a panel's loop at `k_d`, N·s/m (NaN: none), from
/// the sampled virtual wall ([`implab_core::zwidth::closed_form`]): DB-IC renders
/// `M_d ẍ = u_k` with the target impedance sampled every L and held, integrated in
/// `n = L / timestep` steps (its free-space band); an admittance loop's filter sees
/// the table as a sampled spring k_e, stable only above Colgate and Schenkel's
/// `B_d > k_e·L/2` (with an ideal inner loop; no upper limit).
#[must_use]
pub fn closed_form(map: &Map, panel: &super::Panel, k_d: f64) -> Option<(f64, f64)> {
    use implab_core::zwidth::closed_form::{AdmittanceWall, SampledRendering};
    if panel.inner != "dbic" {
        return Some((
            AdmittanceWall::lower_damping_n_s_m(panel.table_stiffness_n_m, panel.control_period_s),
            f64::NAN,
        ));
    }
    let raw = &map.base().raw;
    let m_d = raw.impedance.mass_kg[2];
    let l = panel.control_period_s;
    let n = ((l / raw.sim.timestep_s).round() as usize).max(1);
    Some((
        SampledRendering::lower_damping_n_s_m(k_d, l, Some(n)),
        SampledRendering::upper_damping_n_s_m(m_d, k_d, l, Some(n)),
    ))
}

/// Writes `boundary.csv` (a row per line: each predicate's intervals and limits) and
/// `areas.csv` (a row per panel: the log-areas) into `dir`.
///
/// # Errors
/// A file cannot be written.
pub fn write_results(
    map: &Map,
    dir: &Path,
    traced: &[(usize, Line)],
    cache: &Cache,
) -> Result<(), ZwidthError> {
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut head: Vec<String> = [
        "line",
        "panel",
        "inner",
        "joint_elastic",
        "control_period_s",
        "table_stiffness_n_m",
        "k_d_n_m",
        "points",
    ]
    .map(String::from)
    .to_vec();
    for p in PREDICATES {
        for f in [
            "intervals",
            "from_n_s_m",
            "to_n_s_m",
            "limits",
            "one_interval",
        ] {
            head.push(format!("{p}_{f}"));
        }
    }
    head.extend(
        [
            "contact_kept_points",
            "closed_form_lower_n_s_m",
            "closed_form_upper_n_s_m",
        ]
        .map(String::from),
    );
    rows.push(head);
    let res = map.section.resolution;
    for (line, l) in traced {
        let (panel, k_d) = map.line(*line);
        let pn = &map.panels[panel];
        let mut r = vec![
            line.to_string(),
            panel.to_string(),
            pn.inner.clone(),
            pn.joint_elastic.to_string(),
            num(pn.control_period_s),
            num(pn.table_stiffness_n_m),
            num(k_d),
            l.points.len().to_string(),
        ];
        for region in &l.regions {
            // the region's longest interval (its ends may be the bracket's)
            let (lower, upper) = region
                .intervals
                .iter()
                .copied()
                .max_by(|a, b| (a.1 / a.0).total_cmp(&(b.1 / b.0)))
                .unwrap_or((f64::NAN, f64::NAN));
            let limits: Vec<String> = region
                .limits
                .iter()
                .map(|x| {
                    format!(
                        "{} {}–{}",
                        if x.rising { "from" } else { "to" },
                        sig(x.lo),
                        sig(x.hi)
                    )
                })
                .collect();
            r.extend([
                intervals_text(region),
                num(lower),
                num(upper),
                limits.join("; "),
                region.is_interval().to_string(),
            ]);
        }
        let kept = l
            .points
            .iter()
            .filter(|(b, _)| {
                cache
                    .get(&(*line, b.to_bits()))
                    .is_some_and(|p| p.contact_kept)
            })
            .count();
        r.push(format!("{kept}/{}", l.points.len()));
        let (lo, hi) = closed_form(map, pn, k_d).unwrap_or((f64::NAN, f64::NAN));
        r.extend([num(lo), num(hi)]);
        debug_assert!(l
            .regions
            .iter()
            .all(|g| g.limits.iter().all(|x| x.hi / x.lo <= 1.0 + res + 1e-12)));
        rows.push(r);
    }
    implab_core::output::write_bytes(&dir.join("boundary.csv"), csv_text(rows))?;
    let st = areas(map, traced, 0);
    let pa = areas(map, traced, 1);
    let by_line: BTreeMap<usize, &Line> = traced.iter().map(|(i, l)| (*i, l)).collect();
    let nk = map.k_d.len();
    let bracket = (map.section.b_d_n_s_m[1] / map.section.b_d_n_s_m[0]).log10()
        * (map.k_d[nk - 1] / map.k_d[0]).log10();
    let mut rows = vec![[
        "panel",
        "inner",
        "loop",
        "joint_elastic",
        "control_period_s",
        "table_stiffness_n_m",
        "stable_decades2",
        "passive_decades2",
        "stable_and_passive_decades2",
        "bracket_decades2",
        "lines_not_one_interval",
        "points",
    ]
    .map(String::from)
    .to_vec()];
    for (i, pn) in map.panels.iter().enumerate() {
        let lines: Vec<&Line> = (0..nk)
            .filter_map(|j| by_line.get(&(i * nk + j)).copied())
            .collect();
        let both: f64 = (0..nk - 1)
            .map(|j| {
                let d = |j: usize| {
                    by_line
                        .get(&(i * nk + j))
                        .map_or(f64::NAN, |l| both_decades(&l.regions[0], &l.regions[1]))
                };
                0.5 * (d(j) + d(j + 1)) * (map.k_d[j + 1] / map.k_d[j]).log10()
            })
            .sum();
        let odd = lines
            .iter()
            .filter(|l| l.regions.iter().any(|g| !g.is_interval()))
            .count();
        rows.push(vec![
            i.to_string(),
            pn.inner.clone(),
            pn.loop_label().into(),
            pn.joint_elastic.to_string(),
            num(pn.control_period_s),
            num(pn.table_stiffness_n_m),
            format!("{:.3}", st[i]),
            format!("{:.3}", pa[i]),
            format!("{both:.3}"),
            format!("{bracket:.3}"),
            odd.to_string(),
            lines
                .iter()
                .map(|l| l.points.len())
                .sum::<usize>()
                .to_string(),
        ]);
    }
    implab_core::output::write_bytes(&dir.join("areas.csv"), csv_text(rows))?;
    Ok(())
}
