//! `implab zwidth`: the stability and passivity map (Z-width) of a scenario's
//! `[zwidth]`, traced as a boundary rather than sampled on a grid.
//!
//! The map has one *panel* per inner loop × joint model × control period × table
//! stiffness, and one *line* per panel and K_d of the section's log-spaced range. Along a
//! line B_d is searched in the section's bracket ([`search`]): a coarse scan, then a
//! bisection of every limit to the relative resolution. A *point* (panel, K_d, B_d) is
//! two runs of the scenario with the same seed, with and without `[perturbation]`'s
//! pulses ([`eval`]); it is
//!
//! - **stable** when the response to every pulse decays
//!   ([`implab_core::zwidth::response`]);
//! - **passive** when the baseline run's `port_energy_min_j` ≥ −1e-3 J (the metrics
//!   contract; unknown when the run diverged);
//! - **in contact** when the baseline keeps contact: `contact_loss_frac` < 0.01 and
//!   `contact_chatter` < 0.05 (its own layer of the map, never part of stability).
//!
//! Lines are independent: they run in parallel, a shard takes the lines `i` with
//! `i mod N == K` ([`crate::shard`]), every evaluated point is appended to the folder's
//! `points.partial.csv` as it finishes, and `--resume` (or a merge) replays the same
//! deterministic search against those points ([`driver`]). The folder is locked
//! ([`crate::lock`]) and its `zwidth.json` fingerprints the map ([`store`]).

pub mod driver;
pub mod eval;
pub mod search;
pub mod store;

use std::collections::BTreeMap;

use implab_scenario::{
    check_doc, document::model_files, key_error, overrides::set_key, InnerLoopKind, Scenario,
    ScenarioError, ZwidthSection, ZWIDTH_B_D_KEY, ZWIDTH_K_D_KEY,
};

pub use driver::{merge_map, run_map, ZwidthOptions, ZwidthOutcome};

/// The predicates traced along every line, in the order of [`search::Line::regions`].
pub const PREDICATES: [&str; 2] = ["stable", "passive"];

/// Why a map could not be run or written (a point whose run fails is an unstable
/// point with its reason, not an error).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ZwidthError {
    /// The scenario or one of its panels is not valid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The folder is locked by another writer.
    #[error(transparent)]
    Lock(#[from] crate::lock::LockError),
    /// A file could not be read or written.
    #[error(transparent)]
    Output(#[from] implab_core::output::OutputError),
    /// A points file that cannot be read back.
    #[error("reading {}: {why}", path.display())]
    Csv {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        why: String,
    },
    /// The folder holds (or its shards hold) another map.
    #[error("{0}")]
    OtherMap(String),
    /// A merge found lines that no shard finished.
    #[error("{0}")]
    Missing(String),
    /// The worker threads could not be started.
    #[error("starting the worker threads")]
    Threads(#[source] rayon::ThreadPoolBuildError),
}

/// One panel of the map.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The inner loop (scenario spelling).
    pub inner: String,
    /// Elastic joints.
    pub joint_elastic: bool,
    /// Control period L, s.
    pub control_period_s: f64,
    /// Table stiffness k_e, N/m.
    pub table_stiffness_n_m: f64,
}

impl Panel {
    /// The loop's label (`TDC`, not `tdc`).
    #[must_use]
    pub fn loop_label(&self) -> &'static str {
        InnerLoopKind::from_key(&self.inner).map_or("?", InnerLoopKind::label)
    }

    /// `TDC, rigid, L = 1 ms, k_e = 1e6 N/m`.
    #[must_use]
    pub fn label(&self) -> String {
        format!(
            "{}, {}, L = {} ms, k_e = {:.3e} N/m",
            self.loop_label(),
            if self.joint_elastic {
                "elastic"
            } else {
                "rigid"
            },
            self.control_period_s * 1e3,
            self.table_stiffness_n_m
        )
    }
}

/// A scenario's `[zwidth]` map: its panels, K_d values and B_d scan.
#[derive(Debug, Clone)]
pub struct Map {
    base: Scenario,
    /// The section (with the tuning in effect).
    pub section: ZwidthSection,
    /// The panels, first axis (inner loop) slowest.
    pub panels: Vec<Panel>,
    /// The K_d values, N/m.
    pub k_d: Vec<f64>,
    /// The coarse B_d scan of every line, N·s/m.
    pub scan: Vec<f64>,
}

impl Map {
    /// The map of a scenario with `[zwidth]`; `tuning` (per inner loop, dotted keys)
    /// replaces the section's tuning of the loops it names. Every panel's scenario is
    /// built at the ends of the K_d range and of the B_d bracket, so that a bad
    /// combination is refused before any run starts.
    ///
    /// # Errors
    /// A scenario without `[zwidth]`, a tuning for a loop the map does not have, or a
    /// panel whose scenario is not valid (naming the key).
    pub fn new(
        sc: &Scenario,
        tuning: Option<&BTreeMap<String, toml::Table>>,
    ) -> Result<Map, ScenarioError> {
        let Some(section) = sc.raw.zwidth.clone() else {
            return Err(key_error(
                &sc.path,
                &sc.text,
                "zwidth",
                "the scenario has no [zwidth] section".into(),
            ));
        };
        let mut section = section;
        let mut base = sc.clone();
        if let Some(t) = tuning {
            for (name, keys) in t {
                if !section.inner.contains(name) {
                    return Err(key_error(
                        &sc.path,
                        &sc.text,
                        "zwidth.inner",
                        format!(
                            "the tuning names `{name}`, which is not one of the map's loops ({})",
                            section.inner.join(", ")
                        ),
                    ));
                }
                section.tuning.insert(name.clone(), keys.clone());
            }
            // the tuning is part of what the map is (its fingerprint)
            let z = toml::Value::try_from(tuning_table(&section.tuning))
                .map_err(|e| key_error(&sc.path, &sc.text, "zwidth", e.to_string()))?;
            if let Some(zt) = base.doc.get_mut("zwidth").and_then(|v| v.as_table_mut()) {
                zt.insert("tuning".into(), z);
            }
        }
        let mut panels = Vec::new();
        for inner in &section.inner {
            for &joint_elastic in &section.joint_elastic {
                for &control_period_s in &section.control_period_s {
                    for &table_stiffness_n_m in &section.table_stiffness_n_m {
                        panels.push(Panel {
                            inner: inner.clone(),
                            joint_elastic,
                            control_period_s,
                            table_stiffness_n_m,
                        });
                    }
                }
            }
        }
        let map = Map {
            k_d: section.k_d_values(),
            scan: section.b_d_scan(),
            base,
            section,
            panels,
        };
        let (k, b) = (map.k_d.clone(), map.scan.clone());
        for p in 0..map.panels.len() {
            for &kd in [k[0], k[k.len() - 1]].iter() {
                for &bd in [b[0], b[b.len() - 1]].iter() {
                    map.scenario(p, kd, bd, true)?;
                }
            }
        }
        Ok(map)
    }

    /// The scenario the map was built from.
    #[must_use]
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// Number of lines (panels × K_d values).
    #[must_use]
    pub fn lines(&self) -> usize {
        self.panels.len() * self.k_d.len()
    }

    /// Line `i`: its panel's index and its K_d (N/m), K_d fastest.
    ///
    /// # Panics
    /// If `i` is not below [`Map::lines`].
    #[must_use]
    pub fn line(&self, i: usize) -> (usize, f64) {
        assert!(i < self.lines(), "line {i} of {}", self.lines());
        (i / self.k_d.len(), self.k_d[i % self.k_d.len()])
    }

    /// The scenario of one point: the base with the panel's settings, its tuning, K_d
    /// and B_d along the normal, without `[zwidth]` (and without `[perturbation]` for
    /// the baseline run, `pulses = false`).
    ///
    /// # Errors
    /// A key that cannot be set, or a scenario that does not validate (named with the
    /// panel).
    pub fn scenario(
        &self,
        panel: usize,
        k_d: f64,
        b_d: f64,
        pulses: bool,
    ) -> Result<Scenario, ScenarioError> {
        let sc = &self.base;
        let p = &self.panels[panel];
        let fail = |key: &str, m: String| {
            key_error(
                &sc.path,
                &sc.text,
                "zwidth",
                format!(
                    "panel {} (K_d = {k_d}, B_d = {b_d}): `{key}`: {m}",
                    p.label()
                ),
            )
        };
        let mut doc = sc.doc.clone();
        for k in ["zwidth", "sweep", "cases", "expect"] {
            doc.remove(k);
        }
        if !pulses {
            doc.remove("perturbation");
        }
        let mut set: Vec<(String, toml::Value)> = vec![
            (
                "controller.inner".into(),
                toml::Value::String(p.inner.clone()),
            ),
            (
                "world.joint_elastic".into(),
                toml::Value::Boolean(p.joint_elastic),
            ),
            (
                "sim.control_period_s".into(),
                toml::Value::Float(p.control_period_s),
            ),
            (
                "table.stiffness_n_m".into(),
                toml::Value::Float(p.table_stiffness_n_m),
            ),
            (ZWIDTH_K_D_KEY.into(), toml::Value::Float(k_d)),
            (ZWIDTH_B_D_KEY.into(), toml::Value::Float(b_d)),
        ];
        if let Some(t) = self.section.tuning.get(&p.inner) {
            set.extend(t.iter().map(|(k, v)| (k.clone(), v.clone())));
        }
        for (k, v) in set {
            set_key(&mut doc, &k, v).map_err(|m| fail(&k, m))?;
        }
        let raw = check_doc(&doc).map_err(|(k, m)| fail(&k, m))?;
        let (scene_path, urdf_path) =
            model_files(&sc.path, &sc.text, &raw.robot.mjcf, &raw.robot.urdf)?;
        Ok(Scenario {
            doc,
            raw,
            scene_path,
            urdf_path,
            ..sc.clone()
        })
    }
}

/// The tuning as a TOML table of tables.
fn tuning_table(t: &BTreeMap<String, toml::Table>) -> toml::Table {
    t.iter()
        .map(|(k, v)| (k.clone(), toml::Value::Table(v.clone())))
        .collect()
}

/// A float as the CSVs write it: Rust's shortest round-trip form.
#[must_use]
pub fn num(v: f64) -> String {
    format!("{v:?}")
}
