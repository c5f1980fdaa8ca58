//! `metrics.json` through serde: the figures as a JSON object, one figure per
//! line, each number in Rust's shortest round-trip form (`15.0`, `1e-7`: the
//! same text as `metrics.csv`), NaN and infinities as `null`.

use std::io;

use serde::ser::{Serialize, Serializer};
use serde_json::ser::{CharEscape, Formatter};

/// One figure: its value (`None` for NaN and infinities) and its note.
#[derive(serde::Serialize)]
struct Figure<'a> {
    value: Option<f64>,
    note: Option<&'a str>,
}

/// The rows of [`super::Metrics::to_rows`] as a JSON object in their order.
struct Figures<'a>(&'a [(&'static str, f64, Option<String>)]);

impl Serialize for Figures<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(name, value, note)| {
            let figure = Figure {
                value: value.is_finite().then_some(*value),
                note: note.as_deref(),
            };
            (name, figure)
        }))
    }
}

/// The layout of `metrics.json`: the outer object one member per line
/// (indented two spaces), the inner objects on that line (`{"value": v,
/// "note": n}`), floats as Rust's `{:?}` prints them, and control characters
/// other than `\n`, `\r`, `\t` as `\u00XX`.
#[derive(Default)]
struct Layout {
    depth: usize,
}

impl Formatter for Layout {
    fn write_f64<W: ?Sized + io::Write>(&mut self, w: &mut W, value: f64) -> io::Result<()> {
        write!(w, "{value:?}")
    }

    fn write_char_escape<W: ?Sized + io::Write>(
        &mut self,
        w: &mut W,
        escape: CharEscape,
    ) -> io::Result<()> {
        let text: &[u8] = match escape {
            CharEscape::Quote => b"\\\"",
            CharEscape::ReverseSolidus => b"\\\\",
            CharEscape::LineFeed => b"\\n",
            CharEscape::CarriageReturn => b"\\r",
            CharEscape::Tab => b"\\t",
            CharEscape::Solidus => b"/",
            CharEscape::Backspace => b"\\u0008",
            CharEscape::FormFeed => b"\\u000c",
            CharEscape::AsciiControl(c) => return write!(w, "\\u{c:04x}"),
        };
        w.write_all(text)
    }

    fn begin_object<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.depth += 1;
        w.write_all(b"{")
    }

    fn end_object<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.depth -= 1;
        w.write_all(if self.depth == 0 { b"\n}" } else { b"}" })
    }

    fn begin_object_key<W: ?Sized + io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> io::Result<()> {
        let sep: &[u8] = match (self.depth, first) {
            (1, true) => b"\n  ",
            (1, false) => b",\n  ",
            (_, true) => b"",
            (_, false) => b", ",
        };
        w.write_all(sep)
    }

    fn begin_object_value<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(b": ")
    }
}

/// The rows as the text of `metrics.json` (with its final newline).
pub(super) fn to_string(rows: &[(&'static str, f64, Option<String>)]) -> String {
    let mut out = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut out, Layout::default());
    Figures(rows)
        .serialize(&mut ser)
        .expect("figures serialise to memory");
    out.push(b'\n');
    String::from_utf8(out).expect("serde_json writes UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_one_figure_per_line_with_rust_float_text() {
        let rows = [
            ("a_m", 15.0, None),
            ("b_s", 1e-7, Some("tab\tand \u{8}\u{1f}\"\\".to_owned())),
            ("c_n", f64::NAN, Some("why".to_owned())),
            ("d_n", 1e16, None),
            ("e_n", f64::NEG_INFINITY, None),
        ];
        assert_eq!(
            to_string(&rows),
            "{\n  \"a_m\": {\"value\": 15.0, \"note\": null},\n  \
             \"b_s\": {\"value\": 1e-7, \"note\": \"tab\\tand \\u0008\\u001f\\\"\\\\\"},\n  \
             \"c_n\": {\"value\": null, \"note\": \"why\"},\n  \
             \"d_n\": {\"value\": 1e16, \"note\": null},\n  \
             \"e_n\": {\"value\": null, \"note\": null}\n}\n"
        );
        // what serde_json reads back is what was written
        let back: serde_json::Value = serde_json::from_str(&to_string(&rows)).unwrap();
        assert_eq!(back["b_s"]["value"].as_f64(), Some(1e-7));
        assert_eq!(
            back["b_s"]["note"].as_str(),
            Some("tab\tand \u{8}\u{1f}\"\\")
        );
        assert!(back["c_n"]["value"].is_null());
    }
}
