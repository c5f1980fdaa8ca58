//! `implab merge`: joins the shards of a sweep into one sweep folder.
//!
//! The merged `summary.csv` holds every run's row in run order, byte for byte
//! the summary the single-machine sweep writes; `timing.csv` joins the
//! shards' wall-clock tick times in the same order (they were measured on
//! whichever machine ran each shard: `manifest.json` lists the shards and
//! their hosts). Shards of another sweep (another fingerprint or implab
//! version), shards computed by different code (their manifests' code
//! versions, each named with its shards), a run found in two shards, and
//! missing runs are refused; the missing runs are named with the command
//! that runs them. The merged manifest keeps the shards' code version.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::lock::{Lock, LockError};
use super::manifest::{self, Manifest, ManifestError, MergedShard, RunList};
use super::shard::Shard;

/// What a merge produced.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The folder written (`summary.csv`, `timing.csv`, `manifest.json`).
    pub out: PathBuf,
    /// Runs in the merged summary.
    pub runs: usize,
    /// The shard folders joined, in shard order.
    pub shards: Vec<PathBuf>,
    /// Runs by their `status` (`ok`, `diverged`, `failed`).
    pub status: BTreeMap<String, usize>,
}

/// Shards that cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A folder that is neither a shard nor holds shards.
    #[error("{0} is neither a shard folder (with {file}) nor a folder of shard_K_of_N/ folders", file = manifest::FILE)]
    NoShards(PathBuf),
    /// Shards in different folders and no `--out`.
    #[error("the shards lie in different folders; pass --out to say where the merged sweep goes")]
    NoOut,
    /// Shards of different sweeps.
    #[error("{0}")]
    Foreign(String),
    /// Shards whose runs were computed by different code (named by version).
    #[error("{0}")]
    CodeVersions(String),
    /// A shard or run given more than once.
    #[error("{0}")]
    Duplicated(String),
    /// Runs that no finished shard holds.
    #[error("{0}")]
    Missing(String),
    /// `--out` is one of the shards (or inside one): the merge would
    /// overwrite a shard's own files.
    #[error("{0}")]
    OutIsInput(String),
    /// A shard's summary that does not fit its manifest.
    #[error("{path}: {why}")]
    BadSummary {
        /// The summary file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A manifest that cannot be read or written.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    /// The output folder is locked.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// The merged summary or timing could not be written.
    #[error(transparent)]
    Output(#[from] implab_core::output::OutputError),
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> MergeError + '_ {
    move |source| MergeError::Io {
        path: path.to_owned(),
        source,
    }
}

/// The shard folders directly inside `dir`, in shard order.
fn shard_folders(dir: &Path) -> Result<Vec<PathBuf>, MergeError> {
    let mut found: Vec<(Shard, PathBuf)> = std::fs::read_dir(dir)
        .map_err(io(dir))?
        .filter_map(Result::ok)
        .filter(|e| e.path().is_dir())
        .filter_map(|e| {
            let s = Shard::from_dir_name(e.file_name().to_str()?)?;
            Some((s, e.path()))
        })
        .collect();
    found.sort_by_key(|(s, _)| (s.count, s.index));
    Ok(found.into_iter().map(|(_, p)| p).collect())
}

/// `path` made absolute through its nearest existing ancestor (symlinks
/// resolved), so a folder not yet made compares with the ones that are.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(c) = path.canonicalize() {
        return c;
    }
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) => {
            let parent = if parent.as_os_str().is_empty() {
                Path::new(".")
            } else {
                parent
            };
            resolved(parent).join(name)
        }
        _ => path.to_owned(),
    }
}

/// Refuses an output folder that is one of the shard folders or inside
/// one: the merged summary would overwrite that shard's, and later merges
/// would find a shard whose rows are the whole sweep's.
fn refuse_out_among_shards(out: &Path, shards: &[PathBuf]) -> Result<(), MergeError> {
    let o = resolved(out);
    match shards.iter().find(|s| o.starts_with(resolved(s))) {
        Some(s) => Err(MergeError::OutIsInput(format!(
            "--out {} is the shard folder {} (or inside it): the merge would overwrite that \
             shard; merge into the folder that holds the shards, or another one",
            out.display(),
            s.display()
        ))),
        None => Ok(()),
    }
}

/// A shard folder as found.
struct Found {
    dir: PathBuf,
    /// Its manifest (none: its task never started, or it is not a shard).
    manifest: Option<Manifest>,
    /// The shard its name or manifest says it is.
    shard: Option<Shard>,
}

/// Merges the shards in `dirs` (shard folders, or folders of them) into
/// `out` (default: the one folder the shards lie in).
///
/// # Errors
/// See [`MergeError`]; nothing is written unless every run is there once.
pub fn merge(dirs: &[PathBuf], out: Option<&Path>, break_lock: bool) -> Result<Merged, MergeError> {
    merge_as(
        dirs,
        out,
        break_lock,
        &implab_core::tables::Tables::default(),
    )
}

/// [`merge`] reading the shards' summaries in CSV or in `tables`' other
/// format, and writing the merged summary in the formats of `tables`.
///
/// # Errors
/// As [`merge`].
pub fn merge_as(
    dirs: &[PathBuf],
    out: Option<&Path>,
    break_lock: bool,
    tables: &implab_core::tables::Tables,
) -> Result<Merged, MergeError> {
    let folders = shard_dirs(dirs)?;
    let out = match out {
        Some(o) => o.to_owned(),
        None => common_parent(&folders)?,
    };
    refuse_out_among_shards(&out, &folders)?;
    std::fs::create_dir_all(&out).map_err(io(&out))?;
    let _lock = Lock::acquire(&out, break_lock)?;
    let found: Vec<Found> = folders
        .into_iter()
        .map(Found::read)
        .collect::<Result<_, _>>()?;
    check_code_versions(&found)?;
    let reference = reference(&found)?;
    check_foreign(&found, &reference, &out)?;
    let n = reference.run_count;
    // the final window's figures are columns where the scenario asks for them
    let late = reference.base.contains_key("metrics.late_window_s");
    let header = super::header(&reference.param_names, &super::summary_metrics(late));
    let g = gather(&found, n, &header, tables)?;
    if !g.duplicated.is_empty() {
        let shown: Vec<String> = g.duplicated.iter().take(10).cloned().collect();
        return Err(MergeError::Duplicated(format!(
            "{} runs are in more than one shard (shards copied, or of different counts?):\n  {}\n\
             give each run's shard once",
            g.duplicated.len(),
            shown.join("\n  ")
        )));
    }
    let missing: Vec<usize> = (0..n).filter(|&i| g.rows[i].is_none()).collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing(missing_message(
            &reference,
            &found,
            &missing,
            &g.unfinished,
            &out,
        )));
    }
    let (summary, times, status) = assemble(&header, &g.rows, &g.timing);
    let mut merged = reference.clone();
    merged.shard = None;
    merged.host = super::lock::host_name();
    merged.runs = RunList::Listed(g.records.into_iter().flatten().collect());
    let mut merged_from = g.merged_from;
    merged_from.sort_by_key(|m| m.shard.index);
    merged.merged_from = merged_from;
    implab_core::output::write_bytes(&out.join("timing.csv"), &times)?;
    write_summaries(&out, tables, &header, &g.rows, &summary, &reference)?;
    merged.write(&out)?;
    Ok(Merged {
        out,
        runs: n,
        shards: found.into_iter().map(|f| f.dir).collect(),
        status,
    })
}

/// The merged summary in the formats of `tables` (`summary`: its CSV
/// text), and no summary of a format not asked for left in `out`.
fn write_summaries(
    out: &Path,
    tables: &implab_core::tables::Tables,
    header: &[String],
    rows: &[Option<(String, usize, String)>],
    summary: &str,
    reference: &Manifest,
) -> Result<(), MergeError> {
    if let (Some(o), Some(name)) = (tables.writes_other(), tables.other_name("summary")) {
        let lines = super::summary_rows::LineRows {
            header,
            lines: rows.iter().flatten().map(|(l, _, _)| l.as_str()).collect(),
        };
        let path = out.join(name);
        let meta = super::summary_rows::merged_metadata(reference);
        o.write_table(&path, &lines, &meta)
            .map_err(|source| implab_core::output::OutputError::Write { path, source })?;
    }
    for stale in ["summary.csv", "summary.parquet"] {
        let path = out.join(stale);
        if !tables.names("summary").iter().any(|n| n == stale) && path.is_file() {
            std::fs::remove_file(&path).map_err(io(&path))?;
        }
    }
    if tables.csv {
        implab_core::output::write_bytes(&out.join("summary.csv"), summary)?;
    }
    Ok(())
}

/// The shard folders `dirs` name (each a shard, or a folder of them), each once.
fn shard_dirs(dirs: &[PathBuf]) -> Result<Vec<PathBuf>, MergeError> {
    let mut folders = Vec::new();
    for d in dirs {
        let subs = shard_folders(d)?;
        if !subs.is_empty() {
            folders.extend(subs);
        } else if d.join(manifest::FILE).is_file()
            || d.file_name()
                .and_then(|n| n.to_str())
                .and_then(Shard::from_dir_name)
                .is_some()
        {
            folders.push(d.clone());
        } else {
            return Err(MergeError::NoShards(d.clone()));
        }
    }
    // the same folder twice
    let mut seen: BTreeMap<PathBuf, &PathBuf> = BTreeMap::new();
    for f in &folders {
        let canon = f.canonicalize().map_err(io(f))?;
        if let Some(first) = seen.insert(canon, f) {
            return Err(MergeError::Duplicated(format!(
                "{} is given twice (also as {}); give each shard once",
                f.display(),
                first.display()
            )));
        }
    }
    Ok(folders)
}

/// The one folder the shards lie in (where the merge goes without `--out`).
fn common_parent(folders: &[PathBuf]) -> Result<PathBuf, MergeError> {
    let parents: Vec<PathBuf> = folders
        .iter()
        .map(|f| f.parent().map(Path::to_owned).unwrap_or_default())
        .collect();
    match parents.first() {
        Some(p) if parents.iter().all(|q| q == p) => Ok(p.clone()),
        _ => Err(MergeError::NoOut),
    }
}

impl Found {
    /// A shard folder with its manifest, if it has one.
    fn read(dir: PathBuf) -> Result<Found, MergeError> {
        let manifest = Manifest::read(&dir)?;
        let shard = manifest.as_ref().and_then(|m| m.shard).or_else(|| {
            dir.file_name()
                .and_then(|n| n.to_str())
                .and_then(Shard::from_dir_name)
        });
        Ok(Found {
            dir,
            manifest,
            shard,
        })
    }
}

/// Every run's row of the finished shards, by run index.
struct Gathered {
    /// Each run's summary line, the shard it came from and its status.
    rows: Vec<Option<(String, usize, String)>>,
    /// Each run's `timing.csv` line.
    timing: Vec<Option<String>>,
    /// Each run's record in its shard's manifest.
    records: Vec<Option<manifest::RunRecord>>,
    /// The runs found in two shards, in words.
    duplicated: Vec<String>,
    /// The shards (by index) that did not finish.
    unfinished: BTreeMap<usize, PathBuf>,
    /// The shards joined.
    merged_from: Vec<MergedShard>,
}

/// The rows of every finished shard of a sweep of `n` runs whose summary
/// has `header`.
fn gather(
    found: &[Found],
    n: usize,
    header: &[String],
    tables: &implab_core::tables::Tables,
) -> Result<Gathered, MergeError> {
    let mut g = Gathered {
        rows: vec![None; n],
        timing: vec![None; n],
        records: vec![None; n],
        duplicated: Vec::new(),
        unfinished: BTreeMap::new(),
        merged_from: Vec::new(),
    };
    for (k, f) in found.iter().enumerate() {
        let summary = tables
            .find(&f.dir, "summary")
            .unwrap_or_else(|| f.dir.join("summary.csv"));
        let m = match &f.manifest {
            Some(m) if summary.is_file() => m,
            m => {
                if let Some(s) = m.as_ref().map_or(f.shard, |m| m.shard) {
                    g.unfinished.insert(s.index, f.dir.clone());
                }
                continue;
            }
        };
        for r in m.runs.iter() {
            if let Some(i) = manifest::run_index(&r.id).filter(|&i| i < n) {
                g.records[i] = Some(r);
            }
        }
        if let Some(s) = m.shard {
            g.merged_from.push(MergedShard {
                shard: s,
                dir: f.dir.display().to_string(),
                host: m.host.clone(),
            });
        }
        read_rows(found, k, m, &summary, header, tables, &mut g)?;
        read_timing(&f.dir, &mut g.timing);
    }
    Ok(g)
}

/// The rows of shard `k`'s summary into `g` (a run already there from
/// another shard is a duplicate).
fn read_rows(
    found: &[Found],
    k: usize,
    m: &Manifest,
    summary: &Path,
    header: &[String],
    tables: &implab_core::tables::Tables,
    g: &mut Gathered,
) -> Result<(), MergeError> {
    let n = g.rows.len();
    let bad = |why: String| MergeError::BadSummary {
        path: summary.to_owned(),
        why,
    };
    let expected = m.expected_ids();
    let mut count = 0;
    // the columns are checked before any row is taken (the first row's call)
    let mut checked = false;
    let found_header = tables
        .read_rows(summary, &mut |row| {
            if !checked {
                checked = true;
                if row.len() != header.len() {
                    return Err("its columns are not those of this sweep".into());
                }
            }
            let id = &row[0];
            let i = manifest::run_index(id)
                .filter(|&i| i < n && m.shard.map_or(true, |s| s.contains(i)))
                .ok_or_else(|| format!("{id} is not a run of this shard"))?;
            match &g.rows[i] {
                Some((_, first, _)) => g.duplicated.push(format!(
                    "{id} is in {} and in {}",
                    found[*first].dir.display(),
                    found[k].dir.display()
                )),
                None => {
                    let status = row.get(2).cloned().unwrap_or_default();
                    g.rows[i] = Some((implab_core::record::csv_line(row), k, status));
                }
            }
            count += 1;
            Ok(())
        })
        .map_err(|e| bad(e.to_string()))?;
    if found_header != header {
        return Err(bad("its columns are not those of this sweep".into()));
    }
    if count != expected.len() {
        return Err(bad(format!(
            "{count} rows where the shard has {} runs",
            expected.len()
        )));
    }
    Ok(())
}

/// The lines of a shard's `timing.csv` (if it has one) into `timing`, by run.
fn read_timing(dir: &Path, timing: &mut [Option<String>]) {
    let n = timing.len();
    if let Ok(mut t) = csv::ReaderBuilder::new()
        .flexible(true)
        .from_path(dir.join("timing.csv"))
    {
        for rec in t.records().filter_map(Result::ok) {
            let id = rec.get(0).unwrap_or_default();
            if let Some(i) = manifest::run_index(id).filter(|&i| i < n) {
                timing[i] = Some(implab_core::record::csv_line(&rec));
            }
        }
    }
}

/// The merged `summary.csv` and `timing.csv` texts, and the runs by status.
fn assemble(
    header: &[String],
    rows: &[Option<(String, usize, String)>],
    timing: &[Option<String>],
) -> (String, String, BTreeMap<String, usize>) {
    let mut summary = implab_core::record::csv_line(header);
    let mut times = implab_core::record::csv_line(super::TIMING_HEADER);
    let mut status: BTreeMap<String, usize> = BTreeMap::new();
    for (i, (row, t)) in rows.iter().zip(timing).enumerate() {
        let (line, _, st) = row.as_ref().expect("checked: every run is there");
        summary.push_str(line);
        *status.entry(st.clone()).or_default() += 1;
        match t {
            Some(t) => times.push_str(t),
            None => times.push_str(&implab_core::record::csv_line([
                manifest::run_id(i).as_str(),
                "NaN",
                "NaN",
            ])),
        }
    }
    (summary, times, status)
}

/// The sweep the shards are of: the manifest most shards share (the first
/// one found on a tie).
fn reference(found: &[Found]) -> Result<Manifest, MergeError> {
    let manifests: Vec<&Manifest> = found.iter().filter_map(|f| f.manifest.as_ref()).collect();
    let best = manifests
        .iter()
        .enumerate()
        .max_by_key(|(i, m)| {
            let same = manifests.iter().filter(|o| o.same_sweep(m)).count();
            (same, std::cmp::Reverse(*i))
        })
        .map(|(_, m)| (*m).clone());
    best.ok_or_else(|| {
        MergeError::Missing(format!(
            "none of {} holds a {}: no shard has started",
            found
                .iter()
                .map(|f| f.dir.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            manifest::FILE
        ))
    })
}

/// Refuses shards whose runs were computed by different code, naming every
/// code version with its shards.
fn check_code_versions(found: &[Found]) -> Result<(), MergeError> {
    let mut by_version: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for f in found {
        if let Some(m) = &f.manifest {
            let which = match m.shard {
                Some(s) => format!("shard {s} ({})", f.dir.display()),
                None => f.dir.display().to_string(),
            };
            by_version
                .entry(m.code_version_text())
                .or_default()
                .push(which);
        }
    }
    if by_version.len() <= 1 {
        return Ok(());
    }
    let lines: Vec<String> = by_version
        .iter()
        .map(|(v, shards)| format!("code version {v}: {}", shards.join(", ")))
        .collect();
    Err(MergeError::CodeVersions(format!(
        "shards computed by different code, not merged (their rows would not be comparable):\n  {}\n\
         run the shards of the other versions again with one build: remove their folders and \
         run `implab sweep <scenario> --out <out> --shard K/N` (a shard folder of other code \
         is refused by --resume)",
        lines.join("\n  ")
    )))
}

/// Refuses shards (and an output folder) of another sweep, saying what differs.
fn check_foreign(found: &[Found], reference: &Manifest, out: &Path) -> Result<(), MergeError> {
    let mut lines = Vec::new();
    for f in found {
        if let Some(m) = f.manifest.as_ref().filter(|m| !m.same_sweep(reference)) {
            lines.push(format!(
                "{} (fingerprint {}) differs from the other shards' sweep (fingerprint {}):\n    {}",
                f.dir.display(),
                manifest::short(&m.fingerprint),
                manifest::short(&reference.fingerprint),
                reference.differences(m).join("\n    ")
            ));
        }
    }
    if let Some(m) = Manifest::read(out)?.filter(|m| m.shard.is_none() && !m.same_sweep(reference))
    {
        lines.push(format!(
            "{} already holds another sweep (fingerprint {}); merge into another --out:\n    {}",
            out.display(),
            manifest::short(&m.fingerprint),
            m.differences(reference).join("\n    ")
        ));
    }
    if lines.is_empty() {
        return Ok(());
    }
    Err(MergeError::Foreign(format!(
        "shards of different sweeps, not merged:\n  {}",
        lines.join("\n  ")
    )))
}

/// The missing runs by shard, and the commands that run them.
fn missing_message(
    reference: &Manifest,
    found: &[Found],
    missing: &[usize],
    unfinished: &BTreeMap<usize, PathBuf>,
    out: &Path,
) -> String {
    let count = reference
        .shard
        .or_else(|| found.iter().find_map(|f| f.shard))
        .map_or(1, |s| s.count);
    let mut by_shard: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    for &i in missing {
        by_shard
            .entry(i % count)
            .or_default()
            .push(manifest::run_id(i));
    }
    let mut text = format!(
        "{} of {} runs are missing:\n",
        missing.len(),
        reference.run_count
    );
    for (k, ids) in &by_shard {
        let why = match unfinished.get(k) {
            Some(d) => format!("{} did not finish", d.display()),
            None => "no folder".into(),
        };
        let shown = ids.iter().take(10).cloned().collect::<Vec<_>>().join(", ");
        let more = if ids.len() > 10 {
            format!(" and {} more", ids.len() - 10)
        } else {
            String::new()
        };
        text.push_str(&format!("  shard {k}/{count} ({why}): {shown}{more}\n"));
    }
    text.push_str("run them with:\n");
    for k in by_shard.keys() {
        text.push_str(&format!(
            "  implab sweep {} --out {} --shard {k}/{count} --resume\n",
            reference.scenario_file,
            out.display()
        ));
    }
    let list = by_shard
        .keys()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(",");
    text.push_str(&format!(
        "or on Slurm: deploy/slurm/submit.sh --only {list} {} {} {count}\n\
         then merge again",
        reference.scenario_file,
        out.display()
    ));
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every way of naming a shard as `--out` is refused; the folder that
    /// holds the shards and a fresh one are not.
    #[test]
    fn an_output_folder_among_the_shards_is_refused_however_it_is_named() {
        let root = std::env::temp_dir().join(format!("implab-merge-out-{}", std::process::id()));
        let (a, b) = (root.join("shard_0_of_2"), root.join("shard_1_of_2"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        let link = root.join("link");
        let _ = std::os::unix::fs::symlink(&a, &link);
        let shards = [a.clone(), b.clone()];
        for bad in [
            a.clone(),
            b.clone(),
            a.join("merged"),
            root.join("shard_1_of_2/../shard_0_of_2"),
            link.clone(),
            link.join("new"),
        ] {
            let e = refuse_out_among_shards(&bad, &shards).unwrap_err();
            assert!(matches!(e, MergeError::OutIsInput(_)), "{}", bad.display());
        }
        for good in [
            root.clone(),
            root.join("merged"),
            root.join("shard_0_of_2x"),
        ] {
            refuse_out_among_shards(&good, &shards).unwrap();
        }
        let _ = std::fs::remove_dir_all(&root);
    }
}
