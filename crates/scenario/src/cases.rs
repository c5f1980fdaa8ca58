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
            // leaf by leaf: `controller.inner = …` keeps the file's other [controller] keys
            let leaves = crate::case_keys::leaf_keys(keys);
            for (key, value) in &leaves {
                if let Some(why) = crate::case_keys::refused(key) {
                    return Err(err(&here, format!("`{key}`: {why}")));
                }
                set_key(&mut doc, key, value.clone())
                    .map_err(|m| err(&here, format!("`{key}`: {m}")))?;
            }
            let set: Vec<&str> = leaves.iter().map(|(k, _)| k.as_str()).collect();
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
            let mut written = crate::settings::written_keys(&self.text);
            written.extend(set.iter().map(|k| k.to_string()));
            crate::settings::check_written(&written, &raw)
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

#[cfg(test)]
mod tests {
    use crate::{InnerLoopKind, OuterLoopKind, Scenario};

    /// A case that sets one `[controller]` key, written in each TOML form,
    /// keeps every other key of the file's `[controller]`.
    #[test]
    fn a_case_merges_into_the_files_sections_key_by_key() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let good = std::fs::read_to_string(dir.join("press_and_wipe.toml")).unwrap();
        let (head, _) = good.split_once("[expect]").unwrap_or((&good, ""));
        let file = head.replace(
            "[sensor]\n",
            "[controller]\nouter = \"force_tracking\"\nf_des_n = 10.0\n[sensor]\n",
        );
        for case in [
            "[cases.a]\ncontroller.inner = \"tdc_pid\"\n",
            "[cases.a]\n\"controller.inner\" = \"tdc_pid\"\n",
            "[cases.a.controller]\ninner = \"tdc_pid\"\n",
        ] {
            let sc = Scenario::parse(&dir.join("test.toml"), &format!("{file}\n{case}")).unwrap();
            let cases = sc.cases().unwrap();
            let c = &cases[0].1.raw.controller;
            assert_eq!(c.inner, InnerLoopKind::TdcPid, "{case}");
            assert_eq!(c.outer, OuterLoopKind::ForceTracking, "{case}");
            assert_eq!(c.f_des_n, 10.0, "{case}");
        }
    }
}
