//! `include`: overlay files whose keys are defaults a scenario's own keys
//! override, e.g. the `tuned.toml` that `implab tune` writes.
//!
//! ```toml
//! include = ["../assets/doosan_m1013/tuned/tdc.toml"]   # or one path as a string
//! ```
//!
//! Paths are relative to the scenario file. Files are applied in order, a
//! later one over an earlier one, the scenario over all of them; tables merge
//! key by key. An included file may not include others, nor set `include`,
//! `output_dir`, `[sweep]`, `[cases]` or `[expect]` (those belong to the
//! scenario). Its `robot.mjcf`, `robot.urdf` and `robot.description` are
//! relative to the included file. The `include` key is removed once merged,
//! so the document then says everything itself (a run's rerunnable copy and a
//! sweep's runs need no second file).

use std::path::{Path, PathBuf};

use crate::document::read_text;
use crate::error::{key_error, toml_error, ScenarioError};

/// Top-level keys an included file may not set.
const SCENARIO_ONLY: [&str; 5] = ["include", "output_dir", "sweep", "cases", "expect"];

/// Merges the files `include` names into `doc` (the scenario at `path`, its
/// text `text` for locating errors).
///
/// # Errors
/// [`ScenarioError`] at `include` for a value that is not a path or a list of
/// paths, or a file that cannot be read; in the included file for its own
/// syntax or a key it may not set.
pub fn merge_includes(path: &Path, text: &str, doc: &mut toml::Table) -> Result<(), ScenarioError> {
    let Some(value) = doc.remove("include") else {
        return Ok(());
    };
    let err = |m: String| key_error(path, text, "include", m);
    let files: Vec<String> = match value {
        toml::Value::String(s) => vec![s],
        toml::Value::Array(a) => a
            .into_iter()
            .map(|v| match v {
                toml::Value::String(s) => Ok(s),
                other => Err(err(format!("`{other}` is not a path (a string)"))),
            })
            .collect::<Result<_, _>>()?,
        other => {
            return Err(err(format!(
                "`{other}`: give a path or a list of paths to overlay files"
            )))
        }
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    // the later file over the earlier, the scenario over both
    let mut overlay = toml::Table::new();
    for rel in files {
        let rel = PathBuf::from(rel);
        let file = dir.join(&rel);
        let ftext = read_text(&file).map_err(|e| err(e.message))?;
        let mut fdoc: toml::Table =
            toml::from_str(&ftext).map_err(|e| toml_error(&file, &ftext, &e))?;
        if let Some(k) = SCENARIO_ONLY.iter().find(|k| fdoc.contains_key(**k)) {
            return Err(key_error(
                &file,
                &ftext,
                k,
                format!("an included file may not set `{k}`: it belongs to the scenario"),
            ));
        }
        relative_to(rel.parent().unwrap_or(Path::new("")), &mut fdoc);
        deep_merge(&mut overlay, fdoc, true);
    }
    deep_merge(doc, overlay, false);
    Ok(())
}

/// Rewrites an included file's model paths relative to the scenario's folder.
fn relative_to(base: &Path, fdoc: &mut toml::Table) {
    if let Some(r) = fdoc.get_mut("robot").and_then(toml::Value::as_table_mut) {
        for k in ["mjcf", "urdf", "description"] {
            if let Some(toml::Value::String(p)) = r.get_mut(k) {
                *p = base.join(&*p).display().to_string();
            }
        }
    }
}

/// Merges `from` into `into` table by table: a key `into` lacks is taken;
/// a key both hold is `from`'s when `overwrite`, else `into`'s.
fn deep_merge(into: &mut toml::Table, from: toml::Table, overwrite: bool) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => deep_merge(a, b, overwrite),
            (Some(slot), v) => {
                if overwrite {
                    *slot = v;
                }
            }
            (None, v) => {
                into.insert(k, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn the_scenario_wins_over_its_overlays_and_a_later_overlay_over_an_earlier_one() {
        let dir = std::env::temp_dir().join(format!("implab-include-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(
            dir.join("sub/a.toml"),
            "[tdc]\nk1 = [1.0]\nk2 = [2.0]\n[robot]\nurdf = \"arm.urdf\"\n",
        )
        .unwrap();
        std::fs::write(dir.join("b.toml"), "[tdc]\nk2 = [3.0]\nm_bar = [4.0]\n").unwrap();
        let text = "include = [\"sub/a.toml\", \"b.toml\"]\n[tdc]\nm_bar = [5.0]\n";
        let mut doc = table(text);
        merge_includes(&dir.join("s.toml"), text, &mut doc).unwrap();
        assert_eq!(
            doc,
            table(
                "[tdc]\nm_bar = [5.0]\nk1 = [1.0]\nk2 = [3.0]\n\
                 [robot]\nurdf = \"sub/arm.urdf\"\n"
            )
        );
        // an overlay may not set what belongs to the scenario, named in its own file
        std::fs::write(
            dir.join("c.toml"),
            "[tdc]\nk1 = [1.0]\n[sweep]\nseeds = 2\n",
        )
        .unwrap();
        let text = "include = \"c.toml\"\n";
        let e = merge_includes(&dir.join("s.toml"), text, &mut table(text)).unwrap_err();
        assert!(
            e.path.ends_with("c.toml") && e.message.contains("`sweep`"),
            "{e}"
        );
        assert_eq!(e.line, Some(3));
        // a missing file is named at the scenario's `include`
        let text = "include = \"none.toml\"\n";
        let e = merge_includes(&dir.join("s.toml"), text, &mut table(text)).unwrap_err();
        assert!(e.message.contains("`include`") && e.line == Some(1), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
