//! What a tuning leaves: its manifest (`tune.json`: the scenario it tunes),
//! `tuned.toml` (the overlay), `report.md` (the shipped and tuned values
//! with every figure and constraint) and `bode_<loop>.png`/`.svg` (shipped
//! against tuned, free space), written together.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use implab_core::frf::CsvRow;
use implab_core::output::Staged;
use sha2::{Digest, Sha256};

use crate::evaluate::{Bench, Evaluation};
use crate::{space, LoopTuning, TuneError, MANIFEST};

/// The scenario's fingerprint: SHA-256 of its document as validated.
fn fingerprint(doc: &toml::Table) -> String {
    let text = toml::to_string(doc).unwrap_or_default();
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Writes the manifest of a new tuning, or checks that a resumed one is a
/// tuning of the same scenario.
///
/// # Errors
/// A folder holding a tuning of another scenario; a file that cannot be
/// written.
pub fn check_manifest(
    dir: &Path,
    sc: &implab_scenario::Scenario,
    resume: bool,
) -> Result<(), TuneError> {
    let path = dir.join(MANIFEST);
    let mine = serde_json::json!({
        "scenario": sc.path.display().to_string(),
        "fingerprint": fingerprint(&sc.doc),
    });
    if resume && path.exists() {
        let text = std::fs::read_to_string(&path).map_err(|source| TuneError::Io {
            path: path.clone(),
            source,
        })?;
        let theirs: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        if theirs.get("fingerprint") != mine.get("fingerprint") {
            return Err(TuneError::Foreign {
                dir: dir.to_owned(),
                why: format!(
                    "it tuned {}",
                    theirs
                        .get("scenario")
                        .and_then(|s| s.as_str())
                        .unwrap_or("an unknown scenario")
                ),
            });
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|source| TuneError::Io {
        path: dir.to_owned(),
        source,
    })?;
    implab_core::output::write_bytes(&path, format!("{mine:#}\n"))?;
    Ok(())
}

/// A number in the report: 4 significant digits, NaN as "—".
fn n(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "—".into()
    }
}

/// One evaluation's figures, as the report's columns.
fn figures(e: &Evaluation) -> String {
    format!(
        "{} | {} | {} | {} | {} | {} | {:.2} % (joint {}) | {:.1} % | {} | {} | {}",
        n(e.band_hz()),
        n(e.band_free_hz),
        n(e.band_contact_hz),
        n(e.mag_err_free_db),
        n(e.phase_err_free_deg),
        n(e.tdc_margin),
        100.0 * e.noise_frac,
        e.noise_joint + 1,
        100.0 * e.peak_frac,
        if e.stable { "yes" } else { "no" },
        if e.passive { "yes" } else { "no" },
        if e.feasible() {
            "all met".to_string()
        } else {
            e.note.clone()
        }
    )
}

/// The overlay: each loop's tuned keys in its `[tuned.<loop>]` table, with
/// its figures as comments.
fn overlay(bench: &Bench, loops: &[LoopTuning]) -> String {
    let spec = &bench.spec;
    let sc = &bench.scenario;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# Each inner loop tuned by `implab tune` for the target impedance of\n\
         # `{}` (scenario \"{}\"): the widest band within 1 dB / 10° of the target\n\
         # in free space and in contact at k_e = {} N/m, with TDC's stability margin ≥ 0,\n\
         # a stable, passive press on a {} N/m table (also with the model error of\n\
         # payload {:?} kg × link mass {:?}), the sensing noise's torque at most {} % of\n\
         # every joint's limit, no torque at its limit; {} candidates per loop, seed {}.\n\
         # Include it with `include = \"<path to this file>\"`: a loop's values apply\n\
         # when that loop runs. The procedure: crates/tune (the book's \"Tuning\", docs/src/tuning.md).",
        sc.path
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
        sc.raw.name,
        spec.contact_stiffness_n_m,
        spec.stiffest_table_n_m,
        spec.payload_kg,
        spec.link_mass_scale,
        100.0 * spec.torque_noise_max_frac,
        spec.evaluations,
        spec.seed,
    );
    for l in loops {
        let e = &l.tuned;
        let params = space::params(l.kind, spec.dbic_friction);
        let _ = writeln!(t, "\n[tuned.{}]", l.kind.key());
        let described: Vec<String> = params
            .iter()
            .zip(&e.values)
            .map(|(p, v)| format!("{} = {}", p.name, n(*v)))
            .collect();
        let _ = writeln!(
            t,
            "# {}: {}; band {} Hz (free {}, contact {}), TDC margin {}, noise {:.2} % \
             (joint {}), peak torque {:.1} % of its limit; {}",
            l.kind.label(),
            if described.is_empty() {
                "the scenario's own values".to_string()
            } else {
                described.join(", ")
            },
            n(e.band_hz()),
            n(e.band_free_hz),
            n(e.band_contact_hz),
            n(e.tdc_margin),
            100.0 * e.noise_frac,
            e.noise_joint + 1,
            100.0 * e.peak_frac,
            if e.feasible() {
                "every constraint met".to_string()
            } else {
                format!("constraints missed: {}", e.note)
            },
        );
        for (k, v) in l.keys.iter().filter(|(k, _)| k != "controller.inner") {
            let mut one = toml::Table::new();
            one.insert(k.clone(), v.clone());
            t.push_str(&toml::to_string(&one).unwrap_or_default());
        }
    }
    t
}

/// The report: per loop, the shipped and the tuned values and every figure.
fn report_md(bench: &Bench, loops: &[LoopTuning]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# Tuning of {}\n\nband: the smaller of the free-space and in-contact `z_band_hz` \
         (Hz); err: the free-space `z_mag_err_db_max` (dB) and `z_phase_err_deg_max` (°); \
         noise: the sensing noise's RMS torque over the joint's limit; peak: the largest \
         torque over its limit; stable/passive: the press on the {} N/m table, with the \
         model error.\n",
        bench.scenario.raw.name, bench.spec.stiffest_table_n_m
    );
    let _ = writeln!(
        t,
        "| loop | values | band | free | contact | err dB | err ° | TDC margin | noise | peak | stable | passive | constraints |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for l in loops {
        let params = space::params(l.kind, bench.spec.dbic_friction);
        let values = |e: &Evaluation| {
            if e.values.is_empty() {
                "shipped".to_string()
            } else {
                params
                    .iter()
                    .zip(&e.values)
                    .map(|(p, v)| format!("{} {}", p.name, n(*v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        };
        for e in [&l.shipped, &l.tuned] {
            let _ = writeln!(t, "| {} | {} | {} |", l.kind.label(), values(e), figures(e));
        }
    }
    let _ = writeln!(
        t,
        "\nCandidates evaluated per loop (`history.csv` lists each):"
    );
    for l in loops {
        let feasible = l.history.iter().filter(|e| e.feasible()).count();
        let _ = writeln!(
            t,
            "- {}: {} candidates, {feasible} feasible",
            l.kind.label(),
            l.history.len()
        );
    }
    t
}

/// The free-space Bode rows of a loop's candidate.
fn bode_rows(bench: &Bench, e: &Evaluation) -> Option<Vec<CsvRow>> {
    let keys = bench.keys(&e.candidate);
    let r = bench.run("free", &bench.variants[0].1, &keys).ok()?;
    Some(r.frf?.rows())
}

/// Writes `tuned.toml`, `report.md` and the Bode plots into `dir`,
/// together; the overlay's and the report's paths.
///
/// # Errors
/// A file that cannot be written or drawn.
pub fn write(
    dir: &Path,
    bench: &Bench,
    loops: &[LoopTuning],
) -> Result<(PathBuf, PathBuf), TuneError> {
    let mut set = Staged::new(dir)?;
    let text = overlay(bench, loops);
    set.write("tuned.toml", |p| std::fs::write(p, text))?;
    let text = report_md(bench, loops);
    set.write("report.md", |p| std::fs::write(p, text))?;
    for l in loops {
        let curves: Vec<implab_plot::bode::Curve> = [("shipped", &l.shipped), ("tuned", &l.tuned)]
            .into_iter()
            .filter_map(|(name, e)| Some((name.to_string(), bode_rows(bench, e)?)))
            .collect();
        if curves.is_empty() {
            continue;
        }
        let title = format!("{}: rendered impedance in free space", l.kind.label());
        for ext in ["png", "svg"] {
            set.write(&format!("bode_{}.{ext}", l.kind.key()), |p| {
                implab_plot::bode::plot_bode(&curves, p, &title)
            })?;
        }
    }
    set.commit()?;
    Ok((dir.join("tuned.toml"), dir.join("report.md")))
}
