//! `implab check`: a scenario's runs held against its `[expect]` bounds
//! ([`implab_scenario::expect`]), the check that turns CI red when a
//! controller gets less accurate.

use implab_scenario::expect::{parse, Bound};

use crate::metrics::Metrics;

/// A bound that a run missed.
#[derive(Debug, Clone, PartialEq)]
pub struct Regression {
    /// The bound.
    pub bound: Bound,
    /// The run's value.
    pub value: f64,
    /// Why the value is NaN, where the figure says (none for a number).
    pub reason: Option<String>,
}

impl std::fmt::Display for Regression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} (bound: {})",
            self.bound.metric,
            implab_scenario::num(self.value),
            self.bound
        )?;
        match (&self.reason, self.value.is_nan()) {
            (Some(why), true) => write!(f, "; NaN because {why}"),
            (None, true) => write!(f, "; NaN: the run does not report this figure"),
            _ => Ok(()),
        }
    }
}

/// The scenario files under `paths`: a file as given, a folder's `*.toml`
/// files (one level deep, sorted); what `implab check` runs.
///
/// # Errors
/// A path that is not there, or a folder that cannot be read (naming it).
pub fn scenario_files(
    paths: &[std::path::PathBuf],
) -> Result<Vec<std::path::PathBuf>, crate::output::OutputError> {
    use crate::output::OutputError;
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut found: Vec<_> = std::fs::read_dir(p)
                .map_err(OutputError::io("reading", p))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|e| e == "toml"))
                .collect();
            found.sort();
            files.extend(found);
        } else if p.exists() {
            // read_text says what is wrong with anything that is not a file
            files.push(p.clone());
        } else {
            return Err(OutputError::Io {
                action: "finding",
                path: p.clone(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file or folder"),
            });
        }
    }
    Ok(files)
}

/// The bounds of `sc`'s `[expect]` that a run of it with the user's inner
/// loop from `make` misses (see [`crate::run::run_with_inner_loop`]): the
/// CI regression of a controller of one's own.
///
/// # Errors
/// A malformed `[expect]` (naming the key) or the run's error.
pub fn check_with_inner_loop<F: crate::run::InnerLoopFactory>(
    sc: &implab_scenario::Scenario,
    make: &mut F,
) -> Result<Vec<Regression>, crate::run::RunError> {
    check_with_loops(sc, make, &mut crate::run::Builtin)
}

/// [`check_with_inner_loop`] for a user's outer loop (see
/// [`crate::run::run_with_outer_loop`]).
///
/// # Errors
/// As [`check_with_inner_loop`].
pub fn check_with_outer_loop<F: crate::run::OuterLoopFactory>(
    sc: &implab_scenario::Scenario,
    make: &mut F,
) -> Result<Vec<Regression>, crate::run::RunError> {
    check_with_loops(sc, &mut crate::run::Builtin, make)
}

/// [`check_with_inner_loop`] with the loops from `inner` and `outer`
/// ([`crate::run::Builtin`] for either; see [`crate::run::run_with_loops`]).
///
/// # Errors
/// As [`check_with_inner_loop`].
pub fn check_with_loops<I: crate::run::InnerLoopFactory, O: crate::run::OuterLoopFactory>(
    sc: &implab_scenario::Scenario,
    inner: &mut I,
    outer: &mut O,
) -> Result<Vec<Regression>, crate::run::RunError> {
    let bounds = match &sc.raw.expect {
        Some(e) => parse(e).map_err(|(key, msg)| {
            crate::run::RunError::from(implab_scenario::key_error(&sc.path, &sc.text, &key, msg))
        })?,
        None => Vec::new(),
    };
    let result = crate::run::run_with_loops(sc, inner, outer)?;
    Ok(evaluate(&bounds, &result.metrics))
}

/// The bounds a run's metrics miss.
#[must_use]
pub fn evaluate(bounds: &[Bound], metrics: &Metrics) -> Vec<Regression> {
    let rows = metrics.to_rows();
    let values: Vec<(&str, f64)> = rows.iter().map(|r| (r.0, r.1)).collect();
    let mut missed = evaluate_rows(bounds, &values);
    for m in &mut missed {
        m.reason = rows
            .iter()
            .find(|r| r.0 == m.bound.metric)
            .and_then(|r| r.2.clone());
    }
    missed
}

/// The bounds that the named figures `rows` (name, value) miss; a figure
/// not among them is NaN, which fails every bound.
#[must_use]
pub fn evaluate_rows(bounds: &[Bound], rows: &[(&str, f64)]) -> Vec<Regression> {
    bounds
        .iter()
        .filter_map(|b| {
            let value = rows
                .iter()
                .find(|r| r.0 == b.metric)
                .map_or(f64::NAN, |r| r.1);
            (!b.holds(value)).then(|| Regression {
                bound: b.clone(),
                value,
                reason: None,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn bounds_parse_and_hold() {
        let b = parse(&table("imp_track_rms_m = \"< 5e-4\"\ndiverged = \"== 0\"")).unwrap();
        assert_eq!(b.len(), 2);
        let rms = b.iter().find(|b| b.metric == "imp_track_rms_m").unwrap();
        assert!(rms.holds(4e-4) && !rms.holds(5e-4) && !rms.holds(f64::NAN));
        assert_eq!(rms.to_string(), "imp_track_rms_m < 0.0005");
    }

    #[test]
    fn a_two_sided_bound_holds_only_between_its_sides() {
        let b = parse(&table("k_id_rel_err = \"> -0.2 and < 0.2\"")).unwrap();
        assert_eq!(b.len(), 2);
        let holds = |v: f64| b.iter().all(|b| b.holds(v));
        assert!(holds(0.0) && holds(-0.19) && holds(0.19));
        assert!(!holds(-0.3) && !holds(0.2) && !holds(f64::NAN));
        let e = parse(&table("k_id_rel_err = \"> -0.2 and\"")).unwrap_err();
        assert_eq!(e.0, "expect.k_id_rel_err");
    }

    #[test]
    fn bad_bounds_name_the_key() {
        let e = parse(&table("nonsense_m = \"< 1\"")).unwrap_err();
        assert_eq!(e.0, "expect.nonsense_m");
        let e = parse(&table("imp_track_rms_m = \"about 1\"")).unwrap_err();
        assert!(e.1.contains("about 1"));
        let e = parse(&table("imp_track_rms_m = 1.0")).unwrap_err();
        assert!(e.1.contains("string"));
        // a bound nothing can meet is bad input, not a regression
        for bad in ["< nan", "> inf", "== -inf", "<= NaN", "< 1e999"] {
            let e = parse(&table(&format!("imp_track_rms_m = \"{bad}\""))).unwrap_err();
            assert_eq!(e.0, "expect.imp_track_rms_m", "{bad}");
            assert!(e.1.contains("finite"), "{bad}: {}", e.1);
        }
    }

    #[test]
    fn a_nan_figure_says_why() {
        let b = parse(&table("force_err_rms_n = \"< 1\"")).unwrap();
        let mut missed = evaluate_rows(&b, &[]);
        assert_eq!(missed.len(), 1);
        assert!(
            missed[0].to_string().contains("does not report"),
            "{}",
            missed[0]
        );
        missed[0].reason = Some("no contact phase".into());
        let text = missed[0].to_string();
        assert!(text.contains("NaN because no contact phase"), "{text}");
        // a number carries no reason
        let missed = evaluate_rows(&b, &[("force_err_rms_n", 2.0)]);
        assert!(!missed[0].to_string().contains("NaN"));
    }
}
