//! `implab._native`: implab's run, sweep and check from Python (the
//! `implab` package wraps it: `python/implab/__init__.py`).
//!
//! A run returns its metrics and its trace (every column of `trace.csv`, as
//! little-endian f64 bytes the package views as numpy arrays); a Python
//! inner or outer loop is an object with an `update(tick)` method, called
//! once per control tick with the GIL taken for that call only
//! ([`loops`]). Scenario errors are raised as `implab.ScenarioError` with
//! the file, line and key as attributes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use implab_core::run::{self, Builtin, RunError, RunResult};
use implab_scenario::{Scenario, ScenarioError};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

mod loops;

// `BUILD`: this build's version, git revision and dirty flag (build.rs)
include!(concat!(env!("OUT_DIR"), "/build_info.rs"));

/// The options of a run or sweep from Python: this build's code version recorded.
fn run_options() -> run::RunOptions {
    run::RunOptions {
        code_version: BUILD.code_version(),
        ..run::RunOptions::default()
    }
}

create_exception!(
    _native,
    ImplabError,
    PyException,
    "An implab error: a run that could not be built, carried out or written."
);
create_exception!(
    _native,
    ScenarioErrorPy,
    ImplabError,
    "A bad scenario: `file`, `line` (or None) and `key` (or None) say where."
);

/// The dotted key a scenario message names (its first `` `key` ``).
fn key_of(message: &str) -> Option<String> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(message[start..start + len].to_string())
}

/// A scenario error as `implab.ScenarioError` with `file`, `line`, `key`,
/// `message`.
fn scenario_err(py: Python<'_>, e: &ScenarioError) -> PyErr {
    let err = ScenarioErrorPy::new_err(e.to_string());
    let v = err.value(py);
    let key = key_of(&e.message);
    // setting attributes on a fresh exception object cannot fail
    let _ = v.setattr("file", e.path.display().to_string());
    let _ = v.setattr("line", e.line);
    let _ = v.setattr("key", key);
    let _ = v.setattr("message", e.message.clone());
    err
}

/// Any error of a run as a Python exception: a scenario's as
/// `ScenarioError`, any other as `ImplabError` with its causes.
fn run_err(py: Python<'_>, e: &(dyn std::error::Error + 'static)) -> PyErr {
    let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cur {
        if let Some(se) = c.downcast_ref::<ScenarioError>() {
            return scenario_err(py, se);
        }
        cur = c.source();
    }
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let t = c.to_string();
        if !text.contains(&t) {
            text.push_str(": ");
            text.push_str(&t);
        }
        cause = c.source();
    }
    ImplabError::new_err(text)
}

/// A Python value as a TOML value (bool before int: a Python bool is an int).
fn toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(b) = v.extract::<bool>() {
        if v.is_instance_of::<pyo3::types::PyBool>() {
            return Ok(toml::Value::Boolean(b));
        }
    }
    if v.is_instance_of::<pyo3::types::PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract()?, toml_value(&x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(items) = v.extract::<Vec<Bound<'_, PyAny>>>() {
        return Ok(toml::Value::Array(
            items.iter().map(toml_value).collect::<PyResult<_>>()?,
        ));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "an override of type {} is not a TOML value (bool, int, float, str, list, dict)",
        v.get_type().name()?
    )))
}

/// Loads a scenario and applies `overrides` (dotted key → value), checked
/// as a scenario file is; an error about an overridden key names it (and
/// has no line: the value is not in the file).
fn load(py: Python<'_>, path: &Path, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
    let sc = Scenario::load(path).map_err(|e| scenario_err(py, &e))?;
    let Some(ov) = overrides.filter(|d| !d.is_empty()) else {
        return Ok(sc);
    };
    let mut set: Vec<(String, toml::Value)> = Vec::new();
    for (k, v) in ov.iter() {
        set.push((k.extract()?, toml_value(&v)?));
    }
    let fail = |key: &str, message: String| ScenarioError {
        path: sc.path.clone(),
        line: None,
        message: format!("`{key}` (override): {message}"),
    };
    let mut doc = sc.doc.clone();
    for (key, value) in &set {
        implab_scenario::overrides::set_key(&mut doc, key, value.clone())
            .map_err(|m| scenario_err(py, &fail(key, m)))?;
    }
    let keys: Vec<&str> = set.iter().map(|(k, _)| k.as_str()).collect();
    implab_scenario::overrides::drop_unused_outer_keys(&mut doc, &keys);
    let raw = implab_scenario::check_doc(&doc).map_err(|(key, m)| {
        let e = if keys
            .iter()
            .any(|k| key.starts_with(k) || k.starts_with(key.as_str()))
        {
            fail(&key, m)
        } else {
            implab_scenario::key_error(&sc.path, &sc.text, &key, m)
        };
        scenario_err(py, &e)
    })?;
    let (scene_path, urdf_path) = implab_scenario::document::model_files(
        &sc.path,
        &sc.text,
        &raw.robot.mjcf,
        &raw.robot.urdf,
    )
    .map_err(|e| scenario_err(py, &e))?;
    Ok(Scenario {
        doc,
        raw,
        scene_path,
        urdf_path,
        ..sc
    })
}

/// A run's result as a dict: `metrics` (name → value, NaN where the figure
/// cannot be computed), `notes` (name → why it is NaN), `columns` and
/// `data` (the trace: each column's values as little-endian f64 bytes),
/// `ticks`, `end_s`, `wall_s`, `diverged` (None, or (time s, reason)).
fn result_dict<'py>(py: Python<'py>, r: &RunResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let metrics = PyDict::new(py);
    let notes = PyDict::new(py);
    for (name, value, note) in r.metrics.to_rows() {
        metrics.set_item(name, value)?;
        if let Some(n) = note {
            notes.set_item(name, n)?;
        }
    }
    d.set_item("metrics", metrics)?;
    d.set_item("notes", notes)?;
    let n_joints = r.trace.q_rad.joints();
    let header = implab_core::record::header(n_joints);
    let mut cols: Vec<Vec<u8>> = vec![Vec::with_capacity(8 * r.trace.len()); header.len()];
    let mut row = Vec::new();
    for k in 0..r.trace.len() {
        implab_core::record::row_values(&r.trace, k, &mut row);
        for (c, v) in cols.iter_mut().zip(&row) {
            c.extend_from_slice(&v.to_le_bytes());
        }
    }
    d.set_item("columns", PyList::new(py, &header)?)?;
    let data: Vec<Bound<'py, PyBytes>> = cols.iter().map(|c| PyBytes::new(py, c)).collect();
    d.set_item("data", PyList::new(py, data)?)?;
    match &r.frf {
        Some(frf) => {
            let f = PyDict::new(py);
            let rows = frf.csv_values();
            for (c, name) in implab_core::frf::CSV_HEADER.split(',').enumerate() {
                f.set_item(name, rows.iter().map(|row| row[c]).collect::<Vec<f64>>())?;
            }
            d.set_item("frf", f)?;
        }
        None => d.set_item("frf", py.None())?,
    }
    d.set_item("code_version", &r.code_version)?;
    d.set_item("ticks", r.ticks)?;
    d.set_item("end_s", r.end_s)?;
    d.set_item("wall_s", r.wall_s)?;
    d.set_item("diverged", r.divergence.clone())?;
    Ok(d)
}

/// `run(path, overrides=None, inner=None, outer=None)`: runs a scenario,
/// with a Python inner or outer loop in place of the scenario's where given.
#[pyfunction]
#[pyo3(name = "run", signature = (path, overrides=None, inner=None, outer=None))]
fn run_scenario<'py>(
    py: Python<'py>,
    path: PathBuf,
    overrides: Option<&Bound<'py, PyDict>>,
    inner: Option<Py<PyAny>>,
    outer: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = load(py, &path, overrides)?;
    let failure = loops::Failure::default();
    let result = {
        let mut make_inner = inner.map(|o| loops::PyInner::new(o, failure.clone()));
        let mut make_outer = outer.map(|o| loops::PyOuter::new(o, failure.clone()));
        // the loop runs without the GIL; a Python loop takes it for its call
        py.detach(|| {
            let world = run::World::load(&sc)?;
            let opts = run_options();
            match (make_inner.as_mut(), make_outer.as_mut()) {
                (None, None) => {
                    run::run_in_with_loops(&sc, world, &opts, None, &mut Builtin, &mut Builtin)
                }
                (Some(i), None) => run::run_in_with_loops(&sc, world, &opts, None, i, &mut Builtin),
                (None, Some(o)) => run::run_in_with_loops(&sc, world, &opts, None, &mut Builtin, o),
                (Some(i), Some(o)) => run::run_in_with_loops(&sc, world, &opts, None, i, o),
            }
        })
    };
    if let Some(e) = failure.take() {
        return Err(e);
    }
    let result = result.map_err(|e: RunError| run_err(py, &e))?;
    result_dict(py, &result)
}

/// `check(paths)`: runs every scenario (and case) with `[expect]` under
/// `paths` and holds it against its bounds; one dict per scenario run:
/// `file`, `case`, `bounds` (how many), `failed` (one line per missed bound).
#[pyfunction]
fn check<'py>(py: Python<'py>, paths: Vec<PathBuf>) -> PyResult<Bound<'py, PyList>> {
    let files = implab_core::check::scenario_files(&paths).map_err(|e| run_err(py, &e))?;
    let out = PyList::empty(py);
    for f in &files {
        let sc = Scenario::load(f).map_err(|e| scenario_err(py, &e))?;
        let cases = sc.cases().map_err(|e| scenario_err(py, &e))?;
        let runs: Vec<(Option<String>, Scenario)> = if cases.is_empty() {
            vec![(None, sc)]
        } else {
            cases.into_iter().map(|(l, c)| (Some(l), c)).collect()
        };
        for (label, sc) in runs {
            let Some(e) = &sc.raw.expect else {
                continue;
            };
            let at = label
                .as_ref()
                .map_or(String::new(), |l| format!("expect.{l}."));
            let bounds = implab_scenario::expect::parse(e).map_err(|(k, m)| {
                scenario_err(
                    py,
                    &implab_scenario::key_error(&sc.path, &sc.text, &format!("{at}{k}"), m),
                )
            })?;
            let result = py.detach(|| run::run(&sc)).map_err(|e| run_err(py, &e))?;
            let missed = implab_core::check::evaluate(&bounds, &result.metrics);
            let d = PyDict::new(py);
            d.set_item("file", f.display().to_string())?;
            d.set_item("case", label)?;
            d.set_item("bounds", bounds.len())?;
            let failed: Vec<String> = missed.iter().map(ToString::to_string).collect();
            d.set_item("failed", failed)?;
            out.append(d)?;
        }
    }
    Ok(out)
}

/// `sweep(path, out, overrides=None, jobs=None)`: runs a scenario's
/// `[sweep]` into `out`; a dict with `summary` (the path of `summary.csv`)
/// and `status` (runs by `ok`, `diverged`, `failed`).
#[pyfunction]
#[pyo3(signature = (path, out, overrides=None, jobs=None))]
fn sweep<'py>(
    py: Python<'py>,
    path: PathBuf,
    out: PathBuf,
    overrides: Option<&Bound<'py, PyDict>>,
    jobs: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = load(py, &path, overrides)?;
    if sc.raw.sweep.is_none() {
        return Err(scenario_err(
            py,
            &ScenarioError {
                path: sc.path.clone(),
                line: None,
                message: "`sweep`: the scenario has no [sweep] section".into(),
            },
        ));
    }
    let runs = implab_sweep::Sweep::new(&sc).map_err(|e| scenario_err(py, &e))?;
    let jobs = jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(usize::from)
            .unwrap_or(1)
    });
    let mut opts = implab_sweep::SweepOptions::new(jobs, out);
    opts.code_version = BUILD.code_version();
    let outcome = py
        .detach(|| implab_sweep::run_sweep(&runs, &opts))
        .map_err(|e| run_err(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("summary", outcome.summary.display().to_string())?;
    let mut status: BTreeMap<&str, usize> = BTreeMap::new();
    for s in [
        implab_sweep::Status::Ok,
        implab_sweep::Status::Diverged,
        implab_sweep::Status::Failed,
    ] {
        status.insert(s.as_str(), outcome.count(s));
    }
    d.set_item("status", status)?;
    Ok(d)
}

/// The names of the figures of the metrics contract, in their order.
#[pyfunction]
fn metric_names() -> Vec<&'static str> {
    implab_scenario::contract::NAMES.to_vec()
}

/// The Python module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ImplabError", py.get_type::<ImplabError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioErrorPy>())?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(metric_names, m)?)?;
    m.add_class::<loops::InnerTick>()?;
    m.add_class::<loops::OuterTick>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // MuJoCo's buffers freed to the system when a run ends, as the CLI does
    implab_mujoco::alloc::fix_mmap_threshold(128 * 1024);
    Ok(())
}
