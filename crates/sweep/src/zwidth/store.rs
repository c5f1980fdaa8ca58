//! What a map folder holds: `zwidth.json` (what map it is), the points (one CSV row
//! per evaluated point, appended to `points.partial.csv` as each finishes) and their
//! wall times (`timing.csv`, kept apart so that `points.csv` is reproducible bit for
//! bit).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use implab_core::zwidth::response::{PulseResponse, Verdict};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::eval::Point;
use super::{num, Map, ZwidthError};
use crate::shard::Shard;

/// The map folder's description.
pub const MANIFEST: &str = "zwidth.json";
/// The points appended as they finish.
pub const PARTIAL: &str = "points.partial.csv";
/// Every point of a finished folder.
pub const POINTS: &str = "points.csv";
/// The wall time of every point.
pub const TIMING: &str = "timing.csv";

/// `zwidth.json`: what map a folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// implab's version.
    pub implab_version: String,
    /// The scenario file, as given.
    pub scenario_file: String,
    /// The scenario's name.
    pub scenario_name: String,
    /// SHA-256 over the scenario flattened to canonical `key = value` lines (with the
    /// tuning in effect; `output_dir` and `[expect]` left out) and the scene and URDF
    /// files' SHA-256: the same on every machine for the same map.
    pub fingerprint: String,
    /// Lines of the whole map.
    pub lines: usize,
    /// The shard this folder is (none: the whole map).
    pub shard: Option<Shard>,
    /// The host that wrote it.
    pub host: String,
    /// The code that wrote it (`implab_core::BuildInfo::code_version`;
    /// `unknown` when not known, and for a folder written before code versions
    /// were recorded).
    #[serde(default = "unknown_code")]
    pub code_version: String,
}

fn unknown_code() -> String {
    implab_core::provenance::UNKNOWN.into()
}

impl Manifest {
    /// The manifest of `map` for `shard`, written by code `code_version`.
    ///
    /// # Errors
    /// A model file that cannot be read.
    pub fn of(
        map: &Map,
        shard: Option<Shard>,
        code_version: &str,
    ) -> Result<Manifest, ZwidthError> {
        let sc = map.base();
        let mut h = Sha256::new();
        h.update(b"implab zwidth fingerprint v1\n");
        for (k, v) in crate::manifest::flatten(&sc.doc) {
            h.update(format!("{k} = {v}\n").as_bytes());
        }
        for (key, path) in [
            ("robot.mjcf", &sc.scene_path),
            ("robot.urdf", &sc.urdf_path),
        ] {
            let bytes = std::fs::read(path)
                .map_err(implab_core::output::OutputError::io("reading", path))?;
            let d: String = Sha256::digest(&bytes)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect();
            h.update(format!("file {key} {d}\n").as_bytes());
        }
        Ok(Manifest {
            implab_version: env!("CARGO_PKG_VERSION").into(),
            scenario_file: sc.path.display().to_string(),
            scenario_name: sc.raw.name.clone(),
            fingerprint: h.finalize().iter().map(|b| format!("{b:02x}")).collect(),
            lines: map.lines(),
            shard,
            host: crate::lock::host_name(),
            code_version: implab_core::provenance::or_unknown(code_version).to_owned(),
        })
    }

    /// Reads `<dir>/zwidth.json`, if there is one.
    ///
    /// # Errors
    /// An unreadable or malformed file.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, ZwidthError> {
        let path = dir.join(MANIFEST);
        match std::fs::read_to_string(&path) {
            Ok(t) => serde_json::from_str(&t)
                .map(Some)
                .map_err(|e| ZwidthError::Csv {
                    path,
                    why: e.to_string(),
                }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(implab_core::output::OutputError::io("reading", &path)(e).into()),
        }
    }

    /// Writes `<dir>/zwidth.json` atomically.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), ZwidthError> {
        let text = serde_json::to_string_pretty(self).expect("a manifest serialises") + "\n";
        implab_core::output::write_bytes(&dir.join(MANIFEST), text)?;
        Ok(())
    }

    /// Whether `other` is the same map by the same code (fingerprint, version
    /// and code version).
    #[must_use]
    pub fn same_map(&self, other: &Manifest) -> bool {
        self.fingerprint == other.fingerprint
            && self.implab_version == other.implab_version
            && self.code_version == other.code_version
    }
}

/// Columns per pulse in the points files.
const PULSE_COLUMNS: usize = 8;

/// The header of the points files for `pulses` pulses (`timing`: with the wall time,
/// the partial file's last column).
#[must_use]
pub fn header(pulses: usize, timing: bool) -> Vec<String> {
    let mut h: Vec<String> = [
        "line",
        "panel",
        "inner",
        "joint_elastic",
        "control_period_s",
        "table_stiffness_n_m",
        "k_d_n_m",
        "b_d_n_s_m",
        "stable",
        "passive",
        "contact_kept",
    ]
    .map(String::from)
    .to_vec();
    for k in 0..pulses {
        for f in [
            "t_s",
            "in_contact",
            "verdict",
            "decay_per_s",
            "tail_ratio",
            "rest_ratio",
            "rest_decay_per_s",
            "peak_m_s",
        ] {
            h.push(format!("pulse{k}_{f}"));
        }
    }
    h.extend(
        [
            "contact_loss_frac",
            "contact_chatter",
            "port_energy_min_j",
            "diverged",
            "reason",
        ]
        .map(String::from),
    );
    if timing {
        h.push("wall_s".into());
    }
    h
}

/// A point's row (with its wall time last when `timing`).
#[must_use]
pub fn row(map: &Map, p: &Point, timing: bool) -> Vec<String> {
    let (panel, k_d) = map.line(p.line);
    let pn = &map.panels[panel];
    let mut r = vec![
        p.line.to_string(),
        panel.to_string(),
        pn.inner.clone(),
        pn.joint_elastic.to_string(),
        num(pn.control_period_s),
        num(pn.table_stiffness_n_m),
        num(k_d),
        num(p.b_d),
        p.stable.to_string(),
        p.passive.map_or("unknown".into(), |v| v.to_string()),
        p.contact_kept.to_string(),
    ];
    for q in &p.pulses {
        r.extend([
            num(q.t0_s),
            q.in_contact.to_string(),
            q.verdict.as_str().into(),
            num(q.decay_per_s),
            num(q.tail_ratio),
            num(q.rest_ratio),
            num(q.rest_decay_per_s),
            num(q.peak_m_s),
        ]);
    }
    r.extend([
        num(p.contact_loss_frac),
        num(p.contact_chatter),
        num(p.port_energy_min_j),
        p.diverged.to_string(),
        p.reason.clone(),
    ]);
    if timing {
        r.push(num(p.wall_s));
    }
    r
}

fn verdict_of(s: &str) -> Option<Verdict> {
    [
        Verdict::Decaying,
        Verdict::Sustained,
        Verdict::Growing,
        Verdict::Restless,
        Verdict::Bouncing,
        Verdict::Diverged,
        Verdict::NotPressing,
    ]
    .into_iter()
    .find(|v| v.as_str() == s)
}

/// A point read back from a row of [`header`]`(pulses, true)`.
fn parse(rec: &csv::StringRecord, pulses: usize) -> Option<Point> {
    let f = |i: usize| rec.get(i).and_then(|s| s.parse::<f64>().ok());
    let b = |i: usize| rec.get(i).and_then(|s| s.parse::<bool>().ok());
    let mut out = Vec::new();
    for k in 0..pulses {
        let o = 11 + PULSE_COLUMNS * k;
        out.push(PulseResponse {
            t0_s: f(o)?,
            in_contact: b(o + 1)?,
            verdict: verdict_of(rec.get(o + 2)?)?,
            decay_per_s: f(o + 3)?,
            tail_ratio: f(o + 4)?,
            rest_ratio: f(o + 5)?,
            rest_decay_per_s: f(o + 6)?,
            peak_m_s: f(o + 7)?,
        });
    }
    let o = 11 + PULSE_COLUMNS * pulses;
    Some(Point {
        line: rec.get(0)?.parse().ok()?,
        b_d: f(7)?,
        stable: b(8)?,
        passive: match rec.get(9)? {
            "unknown" => None,
            s => Some(s.parse().ok()?),
        },
        contact_kept: b(10)?,
        pulses: out,
        contact_loss_frac: f(o)?,
        contact_chatter: f(o + 1)?,
        port_energy_min_j: f(o + 2)?,
        diverged: b(o + 3)?,
        reason: rec.get(o + 4)?.to_string(),
        wall_s: f(o + 5)?,
    })
}

/// The points of a folder, by line and B_d (bits): its `points.partial.csv`, else
/// its finished `points.csv` with `timing.csv`. Rows cut by a kill are dropped.
///
/// # Errors
/// A file of another layout.
pub fn read_points(
    dir: &Path,
    pulses: usize,
) -> Result<BTreeMap<(usize, u64), Point>, ZwidthError> {
    let mut out = BTreeMap::new();
    let partial = dir.join(PARTIAL);
    let (path, timing): (PathBuf, Option<Timing>) = if partial.exists() {
        (partial, None)
    } else if dir.join(POINTS).exists() {
        (dir.join(POINTS), Some(read_timing(dir)))
    } else {
        return Ok(out);
    };
    let text = std::fs::read_to_string(&path)
        .map_err(implab_core::output::OutputError::io("reading", &path))?;
    let complete = text.ends_with('\n');
    let mut rd = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    let want = header(pulses, timing.is_none());
    let found: Vec<String> = rd
        .headers()
        .map_err(|e| ZwidthError::Csv {
            path: path.clone(),
            why: e.to_string(),
        })?
        .iter()
        .map(String::from)
        .collect();
    if found != want {
        return Err(ZwidthError::OtherMap(format!(
            "{} has other columns than this map's points (another [perturbation]?); \
             run without --resume, or into another --out",
            path.display()
        )));
    }
    let recs: Vec<csv::StringRecord> = rd.records().filter_map(Result::ok).collect();
    let n = recs.len();
    for (i, mut rec) in recs.into_iter().enumerate() {
        if rec.len() != want.len() {
            continue;
        }
        if !complete && i + 1 == n {
            continue;
        }
        if let Some(t) = &timing {
            let w = t
                .get(&(rec[0].to_string(), rec[7].to_string()))
                .cloned()
                .unwrap_or_else(|| "NaN".into());
            rec.push_field(&w);
        }
        if let Some(p) = parse(&rec, pulses) {
            out.insert((p.line, p.b_d.to_bits()), p);
        }
    }
    Ok(out)
}

/// Wall times by (line, B_d) as written.
type Timing = BTreeMap<(String, String), String>;

fn read_timing(dir: &Path) -> Timing {
    let mut t = BTreeMap::new();
    if let Ok(mut rd) = csv::Reader::from_path(dir.join(TIMING)) {
        for rec in rd.records().filter_map(Result::ok) {
            if rec.len() == 3 {
                t.insert((rec[0].to_string(), rec[1].to_string()), rec[2].to_string());
            }
        }
    }
    t
}

/// Writes `points.csv` and `timing.csv` of `points` (in line and B_d order) into `dir`.
///
/// # Errors
/// A file cannot be written.
pub fn write_points<'a>(
    map: &Map,
    dir: &Path,
    points: impl Iterator<Item = &'a Point> + Clone,
    pulses: usize,
) -> Result<(), ZwidthError> {
    let rows =
        std::iter::once(header(pulses, false)).chain(points.clone().map(|p| row(map, p, false)));
    implab_core::output::write_bytes(&dir.join(POINTS), implab_core::record::csv_text(rows))?;
    let rows = std::iter::once(vec![
        "line".to_string(),
        "b_d_n_s_m".into(),
        "wall_s".into(),
    ])
    .chain(points.map(|p| vec![p.line.to_string(), num(p.b_d), num(p.wall_s)]));
    implab_core::output::write_bytes(&dir.join(TIMING), implab_core::record::csv_text(rows))?;
    Ok(())
}
