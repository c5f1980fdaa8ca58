//! Locating a dotted key in a scenario's text: the line an error names.

/// The dotted key that line `line` (1-based) assigns, from the last table
/// header above it: `sweep.seeds` for `seeds = …` under `[sweep]`.
pub(crate) fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let l = l.trim();
        if i + 1 == line {
            let (k, _) = l.split_once('=')?;
            let k = k.trim();
            let plain = !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
            return plain.then(|| {
                if table.is_empty() {
                    k.to_string()
                } else {
                    format!("{table}.{k}")
                }
            });
        }
        if l.starts_with('[') {
            table = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
    }
    None
}

/// 1-based line of a byte offset.
pub fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// 1-based line where a dotted key (`table.stiffness_n_m`) is defined, if it is.
pub fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let doc = toml_edit::Document::parse(text.to_string()).ok()?;
    let mut item = doc.as_item();
    let mut span = None;
    for part in key.split('.') {
        // an element (`k1[2]`) is on its array's line
        let part = part.split('[').next().unwrap_or(part);
        let table = item.as_table_like()?;
        let (k, v) = table.get_key_value(part)?;
        span = k.span().or_else(|| v.span());
        item = v;
    }
    span.map(|s| line_of_offset(text, s.start))
}
