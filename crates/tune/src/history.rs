//! `history.csv`: every evaluation of a tuning, one row each, appended as it
//! finishes (one write per row, flushed), so a tuning killed at any moment
//! keeps every finished evaluation and `--resume` takes them from here
//! instead of running them again. Numbers are written with their shortest
//! round-trip digits: a resumed point is the same point bit for bit.

use std::io::Write;
use std::path::{Path, PathBuf};

use implab_scenario::InnerLoopKind;

use crate::evaluate::{Candidate, Evaluation};
use crate::TuneError;

/// The columns of `history.csv`.
pub const HEADER: [&str; 15] = [
    "loop",
    "u",
    "values",
    "band_free_hz",
    "band_contact_hz",
    "mag_err_free_db",
    "phase_err_free_deg",
    "tdc_margin",
    "noise_frac",
    "noise_joint",
    "peak_frac",
    "stable",
    "passive",
    "violation",
    "note",
];

/// The history of one tuning: what is on disk and the file it grows.
#[derive(Debug)]
pub struct History {
    path: PathBuf,
    /// The evaluations read back (a resumed tuning) and made since.
    pub evaluations: Vec<Evaluation>,
}

fn list(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(" ")
}

fn parse_list(s: &str) -> Option<Vec<f64>> {
    s.split_whitespace().map(|v| v.parse().ok()).collect()
}

/// One evaluation as a CSV row.
fn row(e: &Evaluation) -> Vec<String> {
    vec![
        e.candidate.kind.key().to_string(),
        list(&e.candidate.u),
        list(&e.values),
        e.band_free_hz.to_string(),
        e.band_contact_hz.to_string(),
        e.mag_err_free_db.to_string(),
        e.phase_err_free_deg.to_string(),
        e.tdc_margin.to_string(),
        e.noise_frac.to_string(),
        e.noise_joint.to_string(),
        e.peak_frac.to_string(),
        e.stable.to_string(),
        e.passive.to_string(),
        e.violation.to_string(),
        e.note.clone(),
    ]
}

/// An evaluation from a CSV row (none: a torn or foreign row).
fn parse_row(r: &csv::StringRecord) -> Option<Evaluation> {
    let f = |i: usize| r.get(i)?.parse::<f64>().ok();
    Some(Evaluation {
        candidate: Candidate {
            kind: InnerLoopKind::from_key(r.get(0)?)?,
            u: parse_list(r.get(1)?)?,
        },
        values: parse_list(r.get(2)?)?,
        band_free_hz: f(3)?,
        band_contact_hz: f(4)?,
        mag_err_free_db: f(5)?,
        phase_err_free_deg: f(6)?,
        tdc_margin: f(7)?,
        noise_frac: f(8)?,
        noise_joint: r.get(9)?.parse().ok()?,
        peak_frac: f(10)?,
        stable: r.get(11)?.parse().ok()?,
        passive: r.get(12)?.parse().ok()?,
        violation: f(13)?,
        note: r.get(14)?.to_string(),
    })
}

impl History {
    /// The history in `dir`: read back with `resume` (a torn last row is
    /// dropped), else a new one (refused if one is there).
    ///
    /// # Errors
    /// A folder that holds a tuning without `resume`; a file that cannot be
    /// read or created.
    pub fn open(dir: &Path, resume: bool) -> Result<Self, TuneError> {
        let path = dir.join("history.csv");
        let io = |e: std::io::Error| TuneError::Io {
            path: path.clone(),
            source: e,
        };
        std::fs::create_dir_all(dir).map_err(|e| TuneError::Io {
            path: dir.to_owned(),
            source: e,
        })?;
        let mut evaluations = Vec::new();
        if path.exists() {
            if !resume {
                return Err(TuneError::Exists(dir.to_owned()));
            }
            let mut rd = csv::ReaderBuilder::new()
                .flexible(true)
                .from_path(&path)
                .map_err(|e| TuneError::Csv {
                    path: path.clone(),
                    source: e,
                })?;
            for rec in rd.records().flatten() {
                if let Some(e) = parse_row(&rec) {
                    evaluations.push(e);
                }
            }
            // rewritten whole: a torn last row would corrupt the next append
            let mut text = csv_line(&HEADER.map(String::from));
            for e in &evaluations {
                text.push_str(&csv_line(&row(e)));
            }
            std::fs::write(&path, text).map_err(io)?;
        } else {
            std::fs::write(&path, csv_line(&HEADER.map(String::from))).map_err(io)?;
        }
        Ok(History { path, evaluations })
    }

    /// The evaluation of `c` already made, if any.
    #[must_use]
    pub fn find(&self, c: &Candidate) -> Option<&Evaluation> {
        self.evaluations.iter().find(|e| &e.candidate == c)
    }

    /// Appends an evaluation (one write, flushed).
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn push(&mut self, e: Evaluation) -> Result<(), TuneError> {
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&self.path)
            .map_err(|source| TuneError::Io {
                path: self.path.clone(),
                source,
            })?;
        f.write_all(csv_line(&row(&e)).as_bytes())
            .and_then(|()| f.flush())
            .map_err(|source| TuneError::Io {
                path: self.path.clone(),
                source,
            })?;
        self.evaluations.push(e);
        Ok(())
    }
}

/// One CSV line of `fields`.
fn csv_line(fields: &[String]) -> String {
    implab_core::record::csv_line(fields)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(u: Vec<f64>) -> Evaluation {
        Evaluation {
            candidate: Candidate {
                kind: InnerLoopKind::TdcPid,
                u,
            },
            values: vec![0.1 + 0.2, 1e-300],
            band_free_hz: 12.5,
            band_contact_hz: f64::NAN,
            mag_err_free_db: 0.3,
            phase_err_free_deg: 4.0,
            tdc_margin: -0.01,
            noise_frac: 0.004,
            noise_joint: 2,
            peak_frac: 0.3,
            stable: true,
            passive: false,
            violation: 0.1,
            note: "stiff: not passive, \"quoted\"".into(),
        }
    }

    #[test]
    fn evaluations_come_back_bit_for_bit_and_a_torn_row_is_dropped() {
        let dir = std::env::temp_dir().join(format!("implab-tune-history-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut h = History::open(&dir, false).unwrap();
        let a = ev(vec![0.5, 1.0 / 3.0]);
        h.push(a.clone()).unwrap();
        assert!(matches!(
            History::open(&dir, false),
            Err(TuneError::Exists(_))
        ));
        // a kill in the middle of a row
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(dir.join("history.csv"))
            .unwrap();
        f.write_all(b"tdc_pid,0.5 0.2,0.1").unwrap();
        drop(f);
        let h = History::open(&dir, true).unwrap();
        assert_eq!(h.evaluations.len(), 1);
        let b = &h.evaluations[0];
        assert_eq!(b.candidate, a.candidate);
        assert_eq!(b.values, a.values);
        assert!(b.band_contact_hz.is_nan() && b.note == a.note && b.violation == a.violation);
        assert!(h.find(&a.candidate).is_some());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
