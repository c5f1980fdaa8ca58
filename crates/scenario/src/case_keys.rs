//! The keys a case sets, one leaf at a time.
//!
//! A case written `[cases.a]` with `controller.inner = "tdc_pid"` (a bare
//! dotted key, which TOML reads as the table `controller = { inner = … }`)
//! sets `controller.inner` alone: the file's other `[controller]` keys stay.
//! Quoted dotted keys (`"controller.inner" = …`) and nested tables mean the
//! same. Arrays (of numbers or of tables) are set whole.

/// The leaf keys of a case's table, dotted, in the table's order, each with
/// its value: a table value is merged key by key, never set whole.
#[must_use]
pub fn leaf_keys(keys: &toml::Table) -> Vec<(String, toml::Value)> {
    fn walk(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in table {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(t) if !t.is_empty() => walk(&key, t, out),
                _ => out.push((key, v.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", keys, &mut out);
    out
}

/// Why a case may not set `key` (none: it may): a case's folder is
/// `<output_dir>/<case>`, so a case's own `output_dir` would be ignored;
/// cases and bounds are the file's, not a case's.
#[must_use]
pub fn refused(key: &str) -> Option<String> {
    let first = key.split(['.', '[']).next().unwrap_or(key);
    match first {
        "output_dir" => Some(
            "a case writes into <output_dir>/<case>: set output_dir at the top of the file \
             (or pass --out), not in a case"
                .into(),
        ),
        "cases" | "expect" => {
            Some("a case cannot set cases or bounds (bounds go in [expect.<case>])".into())
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every way of writing a case's keys gives the same leaves.
    #[test]
    fn nested_quoted_and_bare_dotted_keys_are_the_same_leaves() {
        let forms = [
            "controller.inner = \"tdc_pid\"\nimpedance.mass_kg = [1.0, 1.0, 1.0]\n",
            "\"controller.inner\" = \"tdc_pid\"\n\"impedance.mass_kg\" = [1.0, 1.0, 1.0]\n",
            "[controller]\ninner = \"tdc_pid\"\n[impedance]\nmass_kg = [1.0, 1.0, 1.0]\n",
        ];
        for f in forms {
            let t: toml::Table = toml::from_str(f).unwrap();
            let keys: Vec<String> = leaf_keys(&t).into_iter().map(|k| k.0).collect();
            assert_eq!(keys, ["controller.inner", "impedance.mass_kg"], "{f}");
        }
    }

    #[test]
    fn arrays_of_tables_are_set_whole() {
        let t: toml::Table = toml::from_str("[[waypoints.point]]\nduration_s = 1.0\n").unwrap();
        let leaves = leaf_keys(&t);
        assert_eq!(leaves.len(), 1);
        assert_eq!(leaves[0].0, "waypoints.point");
        assert!(leaves[0].1.is_array());
    }

    #[test]
    fn output_dir_cases_and_bounds_are_refused_in_every_form() {
        for key in ["output_dir", "cases.b.x", "expect.a", "expect", "cases"] {
            assert!(refused(key).is_some(), "{key}");
        }
        for key in ["controller.inner", "output", "sim.timestep_s", "expected"] {
            assert!(refused(key).is_none(), "{key}");
        }
    }
}
