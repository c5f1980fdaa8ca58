//! A validated [`Scenario`]: the document, its validated settings and its
//! resolved model files; reading, merging a robot description, checking.

use std::path::{Path, PathBuf};

use crate::deserialize::deserialize_doc;
use crate::error::{key_error, toml_error, Invalid, ScenarioError};
use crate::raw::RawScenario;
use crate::registry::{Registry, Role};
use crate::validate::validate;

/// A validated scenario with resolved paths.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub path: PathBuf,
    /// The file's text (for locating keys in later errors).
    pub text: String,
    /// The parsed TOML document (sweeps edit copies of it).
    pub doc: toml::Table,
    /// The settings as written, validated.
    pub raw: RawScenario,
    /// Scene file, resolved.
    pub scene_path: PathBuf,
    /// URDF file, resolved.
    pub urdf_path: PathBuf,
    /// The user loops it was read with (what its cases and a sweep's runs
    /// are checked with too).
    pub registry: Registry,
}

impl Scenario {
    /// The scenario with another document (an edited copy of this one's, a
    /// variant), validated the same way; errors name this scenario's file
    /// and the key, prefixed by `what` (e.g. the variant's name).
    ///
    /// # Errors
    /// [`ScenarioError`] for a value of `doc` that does not validate, or a
    /// model file it names that does not exist.
    pub fn with_doc(&self, doc: toml::Table, what: &str) -> Result<Scenario, ScenarioError> {
        let raw = check_doc_with(&doc, &self.registry).map_err(|(key, msg)| {
            key_error(&self.path, &self.text, &key, format!("{what}: {msg}"))
        })?;
        let (scene_path, urdf_path) =
            model_files(&self.path, &self.text, &raw.robot.mjcf, &raw.robot.urdf)?;
        Ok(Scenario {
            path: self.path.clone(),
            text: self.text.clone(),
            doc,
            raw,
            scene_path,
            urdf_path,
            registry: self.registry.clone(),
        })
    }
}

/// The sections a robot description file may give defaults for.
pub const DESCRIPTION_SECTIONS: [&str; 4] = ["robot", "nominal", "joint", "world"];

/// Merges the robot description that `robot.description` names into a
/// scenario document: every key the scenario does not give itself, in the
/// sections [`DESCRIPTION_SECTIONS`]. The description's `robot.mjcf` and
/// `robot.urdf` are relative to the description file; they are rewritten
/// relative to the scenario's folder. The `description` key is removed (the
/// document then says everything itself, so a sweep's runs and a run's
/// rerunnable copy need no second file).
///
/// # Errors
/// [`ScenarioError`] at `robot.description` for a missing or unreadable
/// file, and in the description file for its own syntax or a section it may
/// not hold.
pub fn merge_description(
    path: &Path,
    text: &str,
    doc: &mut toml::Table,
) -> Result<(), ScenarioError> {
    let Some(robot) = doc.get_mut("robot").and_then(toml::Value::as_table_mut) else {
        return Ok(());
    };
    let Some(desc) = robot.remove("description") else {
        return Ok(());
    };
    let key = |m: String| key_error(path, text, "robot.description", m);
    let rel = PathBuf::from(
        desc.as_str()
            .ok_or_else(|| key("must be a path (a string)".into()))?,
    );
    let file = path.parent().unwrap_or(Path::new(".")).join(&rel);
    let dtext = read_text(&file).map_err(|e| key(e.message))?;
    let mut ddoc: toml::Table =
        toml::from_str(&dtext).map_err(|e| toml_error(&file, &dtext, &e))?;
    for (section, _) in ddoc.iter() {
        if !DESCRIPTION_SECTIONS.contains(&section.as_str()) {
            return Err(key_error(
                &file,
                &dtext,
                section,
                format!(
                    "a robot description gives defaults for [{}] only",
                    DESCRIPTION_SECTIONS.join("], [")
                ),
            ));
        }
    }
    // its model files, relative to the scenario's folder
    let base = rel.parent().unwrap_or(Path::new(""));
    if let Some(r) = ddoc.get_mut("robot").and_then(toml::Value::as_table_mut) {
        for k in ["mjcf", "urdf"] {
            if let Some(toml::Value::String(p)) = r.get_mut(k) {
                *p = base.join(&*p).display().to_string();
            }
        }
    }
    for (section, defaults) in ddoc {
        let toml::Value::Table(defaults) = defaults else {
            return Err(key_error(
                &file,
                &dtext,
                &section,
                "must be a table ([section])".into(),
            ));
        };
        let target = doc
            .entry(section.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let Some(target) = target.as_table_mut() else {
            // the scenario's own value is refused by the schema, naming it
            continue;
        };
        for (k, v) in defaults {
            target.entry(k).or_insert(v);
        }
    }
    Ok(())
}

/// The settings of a scenario document, deserialized and validated: the one
/// path every scenario takes (a file, and each run of a sweep), so an array
/// of the wrong length or a mistyped value is refused the same way in both,
/// naming the key (`tdc.k1`, `sensor.bias[2]`).
///
/// # Errors
/// `(key, message)` of the first bad value.
pub fn check_doc(doc: &toml::Table) -> Result<RawScenario, Invalid> {
    check_doc_with(doc, &Registry::new())
}

/// [`check_doc`] for a program with user loops: the loops may be named, and
/// their sections are read into their settings types
/// ([`RawScenario::user`]).
///
/// # Errors
/// `(key, message)` of the first bad value.
pub fn check_doc_with(doc: &toml::Table, registry: &Registry) -> Result<RawScenario, Invalid> {
    // the running loop's tuned values over the document's own
    let tuned = crate::tuned::apply(doc)?;
    let doc = tuned.as_ref().unwrap_or(doc);
    let (rest, user) = registry.split(doc)?;
    let mut raw: RawScenario = deserialize_doc(&rest)?;
    registry.check_choice(Role::Inner, &raw.controller.inner)?;
    registry.check_choice(Role::Outer, &raw.controller.outer)?;
    raw.user = user;
    validate(&raw)?;
    crate::limits::ceiling(doc)?;
    Ok(raw)
}

/// Reads a scenario file once (a pipe cannot be read twice), at most
/// [`crate::limits::MAX_SCENARIO_BYTES`] of it.
///
/// # Errors
/// [`ScenarioError`] naming the file: missing, a folder, too large, not UTF-8.
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    let fail = |message: String| ScenarioError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    // a FIFO or a device would block or never end: refused before opening
    if let Ok(m) = std::fs::metadata(path) {
        if !m.is_dir() && !m.is_file() {
            return Err(fail(
                "is not a regular file (a pipe or a device): give a scenario file".into(),
            ));
        }
    }
    let file = std::fs::File::open(path)
        .map_err(|e| fail(format!("cannot read the scenario file: {e}")))?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(fail("is a folder, not a scenario file".into()));
    }
    let max = crate::limits::MAX_SCENARIO_BYTES;
    let mut bytes = Vec::new();
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot read the scenario file: {e}")))?;
    if bytes.len() as u64 > max {
        return Err(fail(format!(
            "larger than {} MiB: not a scenario file",
            max >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        fail(format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// A scenario's MJCF and URDF files (`robot.mjcf`, `robot.urdf`), resolved
/// against the scenario's folder.
///
/// # Errors
/// [`ScenarioError`] at the key of a file that does not exist.
pub fn model_files(
    path: &Path,
    text: &str,
    scene: &Path,
    urdf: &Path,
) -> Result<(PathBuf, PathBuf), ScenarioError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let (scene, urdf) = (dir.join(scene), dir.join(urdf));
    for (key, p) in [("robot.mjcf", &scene), ("robot.urdf", &urdf)] {
        let why = match std::fs::metadata(p) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Some("no such file".into()),
            Err(e) => Some(format!("cannot open ({e}):")),
            Ok(m) if m.is_dir() => Some("a folder, not a file:".into()),
            Ok(m) if !m.is_file() => Some("not a regular file:".into()),
            Ok(_) => None,
        };
        if let Some(why) = why {
            return Err(key_error(path, text, key, format!("{why} {}", p.display())));
        }
    }
    Ok((scene, urdf))
}
