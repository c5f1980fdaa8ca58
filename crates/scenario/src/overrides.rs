//! Setting dotted keys in a scenario document: what cases and sweep runs do.

use crate::kinds::OuterLoopKind;

/// The `[controller]` keys that only some outer loops use: each with the
/// loops that use it. A case or sweep run that switches `controller.outer`
/// to a loop that does not use one (and does not set it itself) drops it
/// ([`drop_unused_outer_keys`]).
const OUTER_LOOP_KEYS: [(&str, &[OuterLoopKind]); 1] =
    [("f_des_n", &[OuterLoopKind::ForceTracking])];

/// After a case or sweep run set the dotted keys `set` in `doc`: a run that
/// switches `controller.outer` leaves the keys of the file's own loop
/// (`controller.f_des_n` of a force-tracking file) unused, so they go,
/// unless the run sets them itself (and the validation then refuses what
/// its loop does not use).
pub fn drop_unused_outer_keys(doc: &mut toml::Table, set: &[&str]) {
    if !set.contains(&"controller.outer") {
        return;
    }
    let Some(ctl) = doc.get_mut("controller").and_then(|c| c.as_table_mut()) else {
        return;
    };
    let Some(outer) = ctl
        .get("outer")
        .and_then(|v| v.as_str())
        .and_then(OuterLoopKind::from_key)
    else {
        return;
    };
    for (key, users) in OUTER_LOOP_KEYS {
        let dotted = format!("controller.{key}");
        if !users.contains(&outer) && !set.contains(&dotted.as_str()) {
            ctl.remove(key);
        }
    }
}

/// Sets a dotted key (`a.b`, `a.b[2]`) in a TOML table, creating missing
/// tables; an integer slot takes an integral float as an integer.
///
/// # Errors
/// A message naming what is missing or mistyped.
pub fn set_key(doc: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().ok_or("empty key")?;
    let mut table = doc;
    for p in path {
        table = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    let (name, index) = match last.split_once('[') {
        Some((n, rest)) => {
            let i = rest
                .strip_suffix(']')
                .and_then(|i| i.parse::<usize>().ok())
                .ok_or_else(|| format!("bad index in `{last}`"))?;
            (n, Some(i))
        }
        None => (*last, None),
    };
    let slot = match index {
        None => table.entry(name.to_string()).or_insert(value.clone()),
        Some(i) => table
            .get_mut(name)
            .and_then(|v| v.as_array_mut())
            .ok_or_else(|| format!("`{name}` is not an array in the scenario"))?
            .get_mut(i)
            .ok_or_else(|| format!("`{name}` has no element {i}"))?,
    };
    *slot = match (&*slot, value) {
        (toml::Value::Integer(_), toml::Value::Float(f)) if f.fract() == 0.0 => {
            toml::Value::Integer(f as i64)
        }
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (_, v) => v,
    };
    Ok(())
}
