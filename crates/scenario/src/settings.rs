//! Settings that do nothing in the scenario they are written in: refused,
//! naming the key and the setting that would make them count.
//!
//! A key the file (or a case, or a sweep axis) writes whose effect depends
//! on another setting is a no-op without it: `world.joint_stiffness_nm_rad`
//! on rigid joints, `excitation.segment_s` of a multisine. Such a key is
//! almost always a mistake (the run silently ignores it), so it is refused.
//! Only keys the user wrote count: a robot description gives the elastic
//! drive's stiffness as a default for when `world.joint_elastic` is set.

use crate::error::Invalid;
use crate::raw::RawScenario;

/// A setting that only acts under a condition: `(key, condition key, the
/// condition, its wording)`.
pub type Conditional = (
    &'static str,
    &'static str,
    fn(&RawScenario) -> bool,
    &'static str,
);

fn elastic(r: &RawScenario) -> bool {
    r.world.joint_elastic
}

fn multisine(r: &RawScenario) -> bool {
    r.excitation
        .as_ref()
        .is_some_and(|e| e.signal == crate::Signal::Multisine)
}

fn chirp(r: &RawScenario) -> bool {
    r.excitation
        .as_ref()
        .is_some_and(|e| e.signal == crate::Signal::Chirp)
}

/// Every conditional setting of the schema.
pub const CONDITIONAL: &[Conditional] = &[
    (
        "world.joint_stiffness_nm_rad",
        "world.joint_elastic",
        elastic,
        "`world.joint_elastic = true` (rigid joints have no drive stiffness)",
    ),
    (
        "world.joint_elastic_damping_nm_s_rad",
        "world.joint_elastic",
        elastic,
        "`world.joint_elastic = true` (rigid joints have no drive damping)",
    ),
    (
        "excitation.resolution_hz",
        "excitation.signal",
        multisine,
        "`excitation.signal = \"multisine\"`",
    ),
    (
        "excitation.lines",
        "excitation.signal",
        multisine,
        "`excitation.signal = \"multisine\"`",
    ),
    (
        "excitation.settle_periods",
        "excitation.signal",
        multisine,
        "`excitation.signal = \"multisine\"`",
    ),
    (
        "excitation.segment_s",
        "excitation.signal",
        chirp,
        "`excitation.signal = \"chirp\"`",
    ),
];

/// Whether the written key `written` is `key` or one of its elements.
fn is_key(written: &str, key: &str) -> bool {
    written == key
        || written
            .strip_prefix(key)
            .is_some_and(|rest| rest.starts_with('['))
}

/// The written keys of scenario text: its leaf keys, dotted (none when it
/// does not parse: the parser's own error is reported elsewhere).
#[must_use]
pub fn written_keys(text: &str) -> Vec<String> {
    toml::from_str::<toml::Table>(text)
        .map(|t| {
            crate::case_keys::leaf_keys(&t)
                .into_iter()
                .map(|(k, _)| k)
                .collect()
        })
        .unwrap_or_default()
}

/// Refuses a written key whose setting does nothing in `r`.
///
/// # Errors
/// `(key, message)` naming the key and what it needs.
pub fn check_written(written: &[String], r: &RawScenario) -> Result<(), Invalid> {
    for w in written {
        for &(key, _, acts, needs) in CONDITIONAL {
            if is_key(w, key) && !acts(r) {
                return Err((
                    w.clone(),
                    format!("has no effect here: it needs {needs}; remove it or set that"),
                ));
            }
        }
    }
    Ok(())
}

/// Refuses a sweep axis on a conditional setting that acts in no run: the
/// base scenario does not meet its condition and no axis sweeps the
/// condition's key.
///
/// # Errors
/// `(key, message)` at the axis.
pub fn check_axes(axes: &[&str], base: &RawScenario) -> Result<(), Invalid> {
    for a in axes {
        for &(key, cond, acts, needs) in CONDITIONAL {
            let swept = axes.iter().any(|b| is_key(b, cond));
            if is_key(a, key) && !acts(base) && !swept {
                return Err((
                    "sweep.grid".into(),
                    format!(
                        "the axis on `{a}` changes nothing: it needs {needs} in the scenario \
                         or on another axis"
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_keys_count_as_their_array() {
        assert!(is_key(
            "world.joint_stiffness_nm_rad[2]",
            "world.joint_stiffness_nm_rad"
        ));
        assert!(is_key("excitation.lines", "excitation.lines"));
        assert!(!is_key("excitation.lines_x", "excitation.lines"));
    }

    #[test]
    fn written_keys_are_leaves() {
        let k = written_keys("[world]\njoint_stiffness_nm_rad = [1.0]\n[a.b]\nc = 1\n");
        assert_eq!(k, ["a.b.c", "world.joint_stiffness_nm_rad"]);
        assert!(written_keys("not toml = = =").is_empty());
    }
}
