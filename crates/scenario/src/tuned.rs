//! `[tuned.<loop>]`: each inner loop's own values, applied when that loop
//! runs, so that one scenario (or one sweep over `controller.inner`) runs
//! every loop with the values tuned for it.
//!
//! ```toml
//! include = "../assets/doosan_m1013/tuned.toml"   # written by `implab tune`
//! # which holds, for instance:
//! [tuned.tdc]
//! "tdc.m_bar" = [4.1, 5.3, 2.1, 0.36, 0.34, 0.32]
//! "tdc.k1" = [480.0, 480.0, 480.0, 480.0, 480.0, 480.0]
//! ```
//!
//! Each table is named by a built-in loop's key and holds dotted keys of the
//! loop's own sections (`tdc`, `joint`, `dbic`, `nominal`); the values of the
//! running loop are set over the document's before it is validated
//! ([`crate::document::check_doc`]), the same way for a file, a case and a
//! sweep's run. A case or sweep run that sets one of those keys itself keeps
//! its own value only where the loop has no tuned value for it.

use crate::error::Invalid;
use crate::kinds::InnerLoopKind;
use crate::overrides::set_key;

/// The sections a loop's tuned values may set.
pub const TUNED_SECTIONS: [&str; 4] = ["tdc", "joint", "dbic", "nominal"];

/// `doc` with the `[tuned.<loop>]` values of the loop `controller.inner`
/// names set over its own (`None`: no tuned values apply; the document is
/// used as it is).
///
/// # Errors
/// `(key, message)` for a `[tuned]` that is not a table of loop tables, a
/// table named by no built-in loop, or a key outside the loop's sections.
pub fn apply(doc: &toml::Table) -> Result<Option<toml::Table>, Invalid> {
    let Some(tuned) = doc.get("tuned") else {
        return Ok(None);
    };
    let tuned = tuned.as_table().ok_or_else(|| {
        (
            "tuned".to_string(),
            "must be a table of loop tables".to_string(),
        )
    })?;
    for (name, keys) in tuned {
        let here = format!("tuned.{name}");
        if InnerLoopKind::from_key(name).is_none() {
            return Err((
                here,
                format!(
                    "`{name}` is not a built-in inner loop; one of {}",
                    InnerLoopKind::keys()
                ),
            ));
        }
        let keys = keys
            .as_table()
            .ok_or_else(|| (here.clone(), "must be a table of dotted keys".to_string()))?;
        for key in keys.keys() {
            let section = key.split(['.', '[']).next().unwrap_or(key);
            if !TUNED_SECTIONS.contains(&section) || !key.contains('.') {
                return Err((
                    format!("{here}.{key}"),
                    format!(
                        "a loop's tuned values set keys of [{}] only",
                        TUNED_SECTIONS.join("], [")
                    ),
                ));
            }
        }
    }
    let inner = doc
        .get("controller")
        .and_then(|c| c.get("inner"))
        .and_then(toml::Value::as_str)
        .unwrap_or(InnerLoopKind::Tdc.key());
    let Some(keys) = tuned.get(inner).and_then(toml::Value::as_table) else {
        return Ok(None);
    };
    let mut out = doc.clone();
    for (key, value) in keys {
        set_key(&mut out, key, value.clone()).map_err(|m| (format!("tuned.{inner}.{key}"), m))?;
    }
    Ok(Some(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn the_running_loops_values_are_set_and_the_others_left() {
        let doc = table(
            "[controller]\ninner = \"joint_pd\"\n[joint]\nkp_nm_rad = [1.0]\n\
             [tuned.joint_pd]\n\"joint.kp_nm_rad\" = [2.0]\n\
             [tuned.tdc]\n\"tdc.m_bar\" = [3.0]\n",
        );
        let out = apply(&doc).unwrap().unwrap();
        assert_eq!(out["joint"]["kp_nm_rad"], table("a = [2.0]")["a"]);
        assert!(out.get("tdc").is_none());
        // the default loop (tdc) takes its own
        let mut doc = doc;
        doc.remove("controller");
        let out = apply(&doc).unwrap().unwrap();
        assert_eq!(out["tdc"]["m_bar"], table("a = [3.0]")["a"]);
        // no tuned values for the loop: the document as it is
        let doc = table("[controller]\ninner = \"dbic\"\n[tuned.tdc]\n\"tdc.k1\" = [1.0]\n");
        assert!(apply(&doc).unwrap().is_none());
    }

    #[test]
    fn a_bad_tuned_table_is_named() {
        let e = apply(&table("[tuned.pid]\n\"tdc.k1\" = [1.0]\n")).unwrap_err();
        assert_eq!(e.0, "tuned.pid");
        let e = apply(&table("[tuned.tdc]\n\"table.stiffness_n_m\" = 1.0\n")).unwrap_err();
        assert_eq!(e.0, "tuned.tdc.table.stiffness_n_m");
    }
}
