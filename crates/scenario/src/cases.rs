//! A scenario's `[cases]`: named variants, each a scenario of its own.

use crate::document::{check_doc_with, model_files, Scenario};
use crate::error::{key_error, ScenarioError};
use crate::overrides::{drop_unused_outer_keys, set_key};

impl Scenario {
    /// The scenario's `[cases]`, each a scenario of its own, in the file's
    /// order of labels (sorted): the document with the case's dotted keys
    /// set, `output_dir` its own subfolder `<output_dir>/<case>`, `[expect]`
    /// the case's `[expect.<case>]`, and no `[cases]`. Empty without
    /// `[cases]`.
    ///
    /// # Errors
    /// [`ScenarioError`] at `cases.<case>` for a case that is not a table, a
    /// label that is not a plain name, a key that cannot be set, or a case
    /// whose scenario does not validate; at `expect` for a bound table that
    /// names no case.
    pub fn cases(&self) -> Result<Vec<(String, Scenario)>, ScenarioError> {
        let Some(cases) = &self.raw.cases else {
            return Ok(Vec::new());
        };
        let err = |key: &str, msg: String| key_error(&self.path, &self.text, key, msg);
        if cases.is_empty() {
            return Err(err("cases", "[cases] names no case".into()));
        }
        let expect = self.raw.expect.clone().unwrap_or_default();
        for (label, bounds) in &expect {
            if !cases.contains_key(label) || !bounds.is_table() {
                return Err(err(
                    &format!("expect.{label}"),
                    format!(
                        "with [cases], bounds go in one table per case ([expect.<case>]); \
                         the cases are {}",
                        cases.keys().cloned().collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
        }
        let mut out = Vec::new();
        for (label, keys) in cases {
            let here = format!("cases.{label}");
            if label.is_empty()
                || !label
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(err(
                    &here,
                    format!("`{label}`: a case's label is a plain name (letters, digits, _ and -), its output folder"),
                ));
            }
            let Some(keys) = keys.as_table() else {
                return Err(err(
                    &here,
                    "a case is a table of the dotted keys it sets".into(),
                ));
            };
            let mut doc = self.doc.clone();
            doc.remove("cases");
            doc.remove("expect");
            for (key, value) in keys {
                if key == "cases" || key.starts_with("cases.") || key.starts_with("expect") {
                    return Err(err(
                        &here,
                        format!("`{key}`: a case cannot set cases or bounds"),
                    ));
                }
                set_key(&mut doc, key, value.clone())
                    .map_err(|m| err(&here, format!("`{key}`: {m}")))?;
            }
            let set: Vec<&str> = keys.keys().map(String::as_str).collect();
            drop_unused_outer_keys(&mut doc, &set);
            let dir = self.raw.output_dir.join(label);
            doc.insert(
                "output_dir".into(),
                toml::Value::String(dir.to_string_lossy().into_owned()),
            );
            if let Some(b) = expect.get(label) {
                let table = b.as_table().cloned().unwrap_or_default();
                crate::expect::parse_figures(
                    &table,
                    &format!("expect.{label}"),
                    &crate::expect::contract_figures(),
                    "the metrics contract",
                )
                .map_err(|(key, msg)| err(&key, msg))?;
                doc.insert("expect".into(), b.clone());
            }
            let raw = check_doc_with(&doc, &self.registry)
                .map_err(|(key, msg)| err(&here, format!("case `{label}`: `{key}`: {msg}")))?;
            let (scene_path, urdf_path) =
                model_files(&self.path, &self.text, &raw.robot.mjcf, &raw.robot.urdf)?;
            out.push((
                label.clone(),
                Scenario {
                    path: self.path.clone(),
                    text: self.text.clone(),
                    doc,
                    raw,
                    scene_path,
                    urdf_path,
                    registry: self.registry.clone(),
                },
            ));
        }
        Ok(out)
    }
}
