//! The sweep manifest (`manifest.json`): what a sweep folder is a sweep of.
//!
//! Its fingerprint is SHA-256 over every run's fully expanded scenario (the
//! base document with the run's values and seed), written canonically: one
//! `key = value` line per scalar, keys dotted (`a.b[2]`) and sorted, floats
//! in Rust's shortest round-trip form, strings JSON-quoted; followed by the
//! SHA-256 of each run's scene and URDF file. The text depends on nothing but
//! the scenario and the model files, so the same sweep gets the same
//! fingerprint on every machine, wherever the files lie. Keys that cannot
//! change a run's figures are left out: `output_dir`, `sweep.max_runs` and
//! `[expect]`.
//!
//! The manifest also keeps the flattened base scenario, the swept keys and
//! this folder's runs (id, seed, values), so that a mismatch can be told in
//! words: which keys changed from what to what, how many runs there are.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::shard::Shard;
use super::{value_text, Sweep};

/// The manifest's file name inside a sweep (or shard) folder.
pub const FILE: &str = "manifest.json";

/// Version of the manifest's layout.
pub const FORMAT: u32 = 1;

/// Keys of the scenario that cannot change a run's figures.
fn ignored(key: &str) -> bool {
    key == "output_dir" || key == "sweep.max_runs" || key == "expect" || key.starts_with("expect.")
}

/// One run as the manifest lists it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunRecord {
    /// `run_<index>`.
    pub id: String,
    /// The run's seed.
    pub seed: u64,
    /// The swept values, as the summary writes them, in the order of `param_names`.
    pub values: Vec<String>,
}

/// A shard a merged folder was joined from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MergedShard {
    /// The shard.
    pub shard: Shard,
    /// Its folder, as given to `implab merge`.
    pub dir: String,
    /// The host that wrote it.
    pub host: String,
}

/// What a sweep folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Layout version ([`FORMAT`]).
    pub format: u32,
    /// The implab that wrote it.
    pub implab_version: String,
    /// The code that ran its runs: version, git revision, dirty flag
    /// (`implab_core::BuildInfo::code_version`; `unknown` when not known,
    /// empty in a manifest written before it was recorded).
    #[serde(default)]
    pub code_version: String,
    /// The scenario file, as given on the command line.
    pub scenario_file: String,
    /// The scenario's `name`.
    pub scenario_name: String,
    /// SHA-256 (hex) of every run's expanded scenario and model files.
    pub fingerprint: String,
    /// Runs of the whole sweep (all shards).
    pub run_count: usize,
    /// The swept keys, in summary column order.
    pub param_names: Vec<String>,
    /// The shard this folder holds (none: the whole sweep).
    pub shard: Option<Shard>,
    /// The host that wrote this folder.
    pub host: String,
    /// The base scenario (before any run's values), flattened to canonical `key → value`.
    pub base: BTreeMap<String, String>,
    /// SHA-256 (hex) of each model file, by the path as the scenario writes it.
    pub files: BTreeMap<String, String>,
    /// The runs of this folder (the shard's, or all), in run order.
    pub runs: RunList,
    /// For a merged folder: the shards it was joined from.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<MergedShard>,
    /// The user's loops its runs run (`inner clik`, `outer admittance`),
    /// sorted; none for a sweep of the built-in loops only.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub user_loops: Vec<String>,
}

/// The runs a manifest lists: read from a file (or assembled by a merge), or
/// generated from the sweep one at a time as the manifest is written, so
/// that a sweep of many runs never holds its listing in memory.
#[derive(Debug, Clone)]
pub enum RunList {
    /// Records in memory.
    Listed(Vec<RunRecord>),
    /// The runs of a sweep in a shard (or all), generated from their index.
    Generated(Sweep, Option<Shard>),
}

impl RunList {
    /// The records, in run order.
    pub fn iter(&self) -> Box<dyn Iterator<Item = RunRecord> + '_> {
        match self {
            RunList::Listed(v) => Box::new(v.iter().cloned()),
            RunList::Generated(sweep, shard) => {
                let (first, step) = shard.map_or((0, 1), |s| (s.index, s.count));
                Box::new((first..sweep.len()).step_by(step).map(|i| RunRecord {
                    id: run_id(i),
                    seed: sweep.seed(i),
                    values: sweep.params(i).iter().map(|(_, v)| value_text(v)).collect(),
                }))
            }
        }
    }
}

impl From<Vec<RunRecord>> for RunList {
    fn from(v: Vec<RunRecord>) -> Self {
        RunList::Listed(v)
    }
}

impl PartialEq for RunList {
    fn eq(&self, other: &Self) -> bool {
        self.iter().eq(other.iter())
    }
}

impl Serialize for RunList {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl<'de> Deserialize<'de> for RunList {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Vec::<RunRecord>::deserialize(d).map(RunList::Listed)
    }
}

/// A manifest that cannot be built, read or written.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// A run's scenario could not be rebuilt.
    #[error(transparent)]
    Scenario(#[from] implab_scenario::ScenarioError),
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
    /// A manifest that is not valid JSON of this layout.
    #[error("{path}: not a sweep manifest: {why}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        why: String,
    },
}

impl Manifest {
    /// The manifest of the whole sweep (every run, for the fingerprint, each
    /// generated, hashed and dropped in turn), listing the runs of `shard`
    /// (or all), generated again as it is written.
    ///
    /// # Errors
    /// A run's scenario that cannot be rebuilt or a model file that cannot be read.
    pub fn build(sweep: &Sweep, shard: Option<Shard>) -> Result<Manifest, ManifestError> {
        Self::build_with(sweep, shard, &|_| None)
    }

    /// [`Manifest::build`] for a sweep whose runs may run a user's loops:
    /// `user_loops` names those a run runs (none: the built-in ones its
    /// scenario names), and the fingerprint covers them, so that a folder of
    /// one controller is never resumed as a sweep of another.
    ///
    /// # Errors
    /// As [`Manifest::build`].
    pub fn build_with(
        sweep: &Sweep,
        shard: Option<Shard>,
        user_loops: &dyn Fn(&implab_scenario::Scenario) -> Option<String>,
    ) -> Result<Manifest, ManifestError> {
        let mut users = std::collections::BTreeSet::new();
        let mut hasher = Sha256::new();
        hasher.update(b"implab sweep fingerprint v1\n");
        let mut files: BTreeMap<String, String> = BTreeMap::new();
        let mut file_hash: BTreeMap<PathBuf, String> = BTreeMap::new();
        let mut hash_of = |p: &Path| -> Result<String, ManifestError> {
            if let Some(h) = file_hash.get(p) {
                return Ok(h.clone());
            }
            let bytes = std::fs::read(p).map_err(|source| ManifestError::Io {
                path: p.to_owned(),
                source,
            })?;
            let h = hex(&Sha256::digest(&bytes));
            file_hash.insert(p.to_owned(), h.clone());
            Ok(h)
        };
        for i in 0..sweep.len() {
            let (r, sc) = sweep.generate(i)?;
            let flat = flatten(&sc.doc);
            hasher.update(format!("run {}\n", r.id).as_bytes());
            hasher.update(canonical(&flat).as_bytes());
            // only a user's loop adds a line: built-in sweeps keep their fingerprint
            if let Some(loops) = user_loops(&sc) {
                hasher.update(format!("loops {loops}\n").as_bytes());
                users.insert(loops);
            }
            for (key, path) in [
                ("robot.mjcf", &sc.scene_path),
                ("robot.urdf", &sc.urdf_path),
            ] {
                let h = hash_of(path)?;
                hasher.update(format!("file {key} {h}\n").as_bytes());
                let written = flat.get(key).cloned().unwrap_or_else(|| key.to_string());
                files.insert(written, h);
            }
        }
        let base = sweep.scenario();
        Ok(Manifest {
            format: FORMAT,
            implab_version: env!("CARGO_PKG_VERSION").into(),
            code_version: implab_core::provenance::UNKNOWN.into(),
            scenario_file: base.path.display().to_string(),
            scenario_name: base.raw.name.clone(),
            fingerprint: hex(&hasher.finalize()),
            run_count: sweep.len(),
            param_names: sweep.param_names(),
            shard,
            host: super::lock::host_name(),
            base: flatten(&sweep.base.doc),
            files,
            runs: RunList::Generated(sweep.clone(), shard),
            merged_from: Vec::new(),
            user_loops: users.into_iter().collect(),
        })
    }

    /// Reads `<dir>/manifest.json`, if there is one.
    ///
    /// # Errors
    /// An unreadable or malformed manifest.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, ManifestError> {
        let path = dir.join(FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(ManifestError::Io { path, source }),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| ManifestError::Malformed {
                path,
                why: e.to_string(),
            })
    }

    /// Writes `<dir>/manifest.json` (through a temporary file and a rename).
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), ManifestError> {
        let path = dir.join(FILE);
        let tmp = dir.join(format!("{FILE}.tmp"));
        // streamed: a sweep of many runs holds no second copy of its manifest
        let write = || -> std::io::Result<()> {
            let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
            serde_json::to_writer_pretty(&mut w, self)?;
            std::io::Write::write_all(&mut w, b"\n")?;
            std::io::Write::flush(&mut w)
        };
        write()
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|source| ManifestError::Io { path, source })
    }

    /// Whether `other` is a folder of the same sweep (same fingerprint,
    /// version and code version).
    #[must_use]
    pub fn same_sweep(&self, other: &Manifest) -> bool {
        self.fingerprint == other.fingerprint
            && self.implab_version == other.implab_version
            && self.code_version == other.code_version
    }

    /// The code version as a message says it (`unknown (written before code
    /// versions were recorded)` for an old manifest).
    #[must_use]
    pub fn code_version_text(&self) -> &str {
        if self.code_version.is_empty() {
            "unknown (written before code versions were recorded)"
        } else {
            &self.code_version
        }
    }

    /// What differs between this manifest (the folder's) and `now`, in words;
    /// empty when they are of the same sweep.
    #[must_use]
    pub fn differences(&self, now: &Manifest) -> Vec<String> {
        if self.same_sweep(now) {
            return Vec::new();
        }
        const MAX: usize = 12;
        let mut out = Vec::new();
        if self.implab_version != now.implab_version {
            out.push(format!(
                "implab version: {} in the folder, {} now",
                self.implab_version, now.implab_version
            ));
        }
        if self.code_version != now.code_version {
            out.push(format!(
                "code version: {} in the folder, {} now (its rows were computed by other code)",
                self.code_version_text(),
                now.code_version_text()
            ));
        }
        if self.run_count != now.run_count {
            out.push(format!(
                "the sweep expands to {} runs now, the folder holds a sweep of {}",
                now.run_count, self.run_count
            ));
        }
        if self.user_loops != now.user_loops {
            let list = |l: &[String]| match l {
                [] => "the built-in ones".to_string(),
                l => l.join("; "),
            };
            out.push(format!(
                "loops: {} in the folder, {} now",
                list(&self.user_loops),
                list(&now.user_loops)
            ));
        }
        if self.param_names != now.param_names {
            out.push(format!(
                "swept keys: [{}] in the folder, [{}] now",
                self.param_names.join(", "),
                now.param_names.join(", ")
            ));
        }
        let mut keys: Vec<String> = Vec::new();
        for (k, v) in &self.base {
            match now.base.get(k) {
                Some(w) if w == v => {}
                Some(w) => keys.push(format!("`{k}`: {v} in the folder, {w} now")),
                None => keys.push(format!("`{k}`: {v} in the folder, not set now")),
            }
        }
        for (k, w) in &now.base {
            if !self.base.contains_key(k) {
                keys.push(format!("`{k}`: not set in the folder, {w} now"));
            }
        }
        for (f, h) in &self.files {
            if now.files.get(f).is_some_and(|g| g != h) {
                keys.push(format!("model file {f}: its content changed"));
            }
        }
        let n_keys = keys.len();
        out.extend(keys.into_iter().take(MAX));
        if n_keys > MAX {
            out.push(format!("… and {} more changed keys", n_keys - MAX));
        }
        if out.is_empty() {
            let runs: Vec<String> = self
                .runs
                .iter()
                .zip(now.runs.iter())
                .filter(|(a, b)| a != b)
                .take(3)
                .map(|(a, b)| {
                    format!(
                        "{}: seed {} values [{}] in the folder, seed {} values [{}] now",
                        a.id,
                        a.seed,
                        a.values.join(", "),
                        b.seed,
                        b.values.join(", ")
                    )
                })
                .collect();
            out.extend(runs);
        }
        if out.is_empty() {
            out.push(format!(
                "the expanded runs differ (fingerprint {} in the folder, {} now)",
                short(&self.fingerprint),
                short(&now.fingerprint)
            ));
        }
        out
    }

    /// The runs of this folder's shard: ids of the whole sweep that it should hold.
    #[must_use]
    pub fn expected_ids(&self) -> Vec<String> {
        (0..self.run_count)
            .filter(|&i| self.shard.map_or(true, |s| s.contains(i)))
            .map(run_id)
            .collect()
    }
}

/// The id of run `index`.
#[must_use]
pub fn run_id(index: usize) -> String {
    format!("run_{index:05}")
}

/// The index of a run id (`run_00042` → 42).
#[must_use]
pub fn run_index(id: &str) -> Option<usize> {
    id.strip_prefix("run_")?.parse().ok()
}

/// The first 12 hex digits of a fingerprint.
#[must_use]
pub fn short(fingerprint: &str) -> &str {
    &fingerprint[..fingerprint.len().min(12)]
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A TOML document flattened to canonical `dotted key → value text`, sorted,
/// without the keys that cannot change a run.
#[must_use]
pub fn flatten(doc: &toml::Table) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for (k, v) in doc {
        flatten_into(&key_text(k), v, &mut out);
    }
    out.retain(|k, _| !ignored(k));
    out
}

fn flatten_into(prefix: &str, value: &toml::Value, out: &mut BTreeMap<String, String>) {
    match value {
        toml::Value::Table(t) if !t.is_empty() => {
            for (k, v) in t {
                flatten_into(&format!("{prefix}.{}", key_text(k)), v, out);
            }
        }
        toml::Value::Table(_) => {
            out.insert(prefix.into(), "{}".into());
        }
        toml::Value::Array(a) if !a.is_empty() => {
            for (i, v) in a.iter().enumerate() {
                flatten_into(&format!("{prefix}[{i}]"), v, out);
            }
        }
        toml::Value::Array(_) => {
            out.insert(prefix.into(), "[]".into());
        }
        scalar => {
            out.insert(prefix.into(), scalar_text(scalar));
        }
    }
}

/// A key as written in the flattened form: bare when it can be, else quoted.
fn key_text(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        serde_json::to_string(k).expect("a string serialises")
    }
}

/// A scalar in canonical text: platform-independent (Rust's float formatting
/// is its own, not the C library's).
fn scalar_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => serde_json::to_string(s).expect("a string serialises"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) if f.is_nan() => "nan".into(),
        toml::Value::Float(f) => format!("{f:?}"),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => d.to_string(),
        toml::Value::Array(_) | toml::Value::Table(_) => unreachable!("flattened"),
    }
}

/// The canonical text of a flattened document.
fn canonical(flat: &BTreeMap<String, String>) -> String {
    flat.iter().map(|(k, v)| format!("{k} = {v}\n")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_a_known_text() {
        // FIPS 180-2 test vector
        assert_eq!(
            hex(&Sha256::digest(b"abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn canonical_text_is_sorted_dotted_and_platform_independent() {
        let doc: toml::Table = toml::from_str(
            r#"
seed = 7
output_dir = "out/x"
name = "a \"b\""
[table]
stiffness_n_m = 1.0e5
rpy_rad = [0.0, 0.1, -2.5e-7]
[world.dish_xy_m]
"dish plate" = [0.15, 0.22]
[expect]
imp_track_rms_m = "< 1"
[sweep]
max_runs = 10
seeds = 2
"#,
        )
        .unwrap();
        assert_eq!(
            canonical(&flatten(&doc)),
            "name = \"a \\\"b\\\"\"\n\
             seed = 7\n\
             sweep.seeds = 2\n\
             table.rpy_rad[0] = 0.0\n\
             table.rpy_rad[1] = 0.1\n\
             table.rpy_rad[2] = -2.5e-7\n\
             table.stiffness_n_m = 100000.0\n\
             world.dish_xy_m.\"dish plate\"[0] = 0.15\n\
             world.dish_xy_m.\"dish plate\"[1] = 0.22\n"
        );
    }

    #[test]
    fn run_ids_round_trip() {
        assert_eq!(run_id(42), "run_00042");
        assert_eq!(run_index("run_00042"), Some(42));
        assert_eq!(run_index(&run_id(123_456)), Some(123_456));
        assert_eq!(run_index("shard_1"), None);
    }
}
