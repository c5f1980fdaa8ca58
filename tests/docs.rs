//! The README and the book (`docs/`, mdBook) hold together: every relative
//! link and anchor resolves, every chapter is in `SUMMARY.md`, and the README
//! stays a page (CI also builds the book with `mdbook build docs`).

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::root;

/// The README's length limit, lines (what fits on a few screens).
const README_MAX_LINES: usize = 250;

/// The text outside fenced code blocks.
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// The targets of the inline links and images `[..](target)` of `text`.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, _) in text.match_indices("](") {
        let rest = &text[i + 2..];
        if let Some(end) = rest.find(')') {
            let target = rest[..end].split_whitespace().next().unwrap_or("");
            out.push(target.to_string());
        }
    }
    out
}

/// The anchors mdBook gives the headings of `text` (GitHub's rule: lower
/// case, spaces to `-`, other punctuation dropped, repeats numbered).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    for line in prose(text).lines() {
        let Some(h) = line.strip_prefix('#') else {
            continue;
        };
        let title = h.trim_start_matches('#').trim();
        let mut slug: String = title
            .chars()
            .filter_map(|c| {
                if c.is_alphanumeric() || c == '-' || c == '_' {
                    Some(c.to_lowercase().next().unwrap())
                } else if c == ' ' {
                    Some('-')
                } else {
                    None
                }
            })
            .collect();
        if seen.contains(&slug) {
            let mut n = 1;
            while seen.contains(&format!("{slug}-{n}")) {
                n += 1;
            }
            slug = format!("{slug}-{n}");
        }
        seen.insert(slug);
    }
    seen
}

fn check_link(doc: &Path, target: &str) -> Result<(), String> {
    if target.is_empty()
        || target.starts_with("http://")
        || target.starts_with("https://")
        || target.starts_with("mailto:")
    {
        return Ok(());
    }
    let (file, anchor) = match target.split_once('#') {
        Some((f, a)) => (f, Some(a)),
        None => (target, None),
    };
    let path = if file.is_empty() {
        doc.to_path_buf()
    } else {
        doc.parent().unwrap().join(file)
    };
    if !path.exists() {
        return Err(format!("{target}: no such file"));
    }
    if let Some(a) = anchor {
        if path.extension().is_some_and(|x| x == "md") {
            let text = std::fs::read_to_string(&path).unwrap();
            if !anchors(&text).contains(a) {
                return Err(format!("{target}: no heading with the anchor #{a}"));
            }
        }
    }
    Ok(())
}

#[test]
fn every_link_and_anchor_resolves() {
    let mut broken = Vec::new();
    for doc in common::markdown_documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        for target in links(&prose(&text)) {
            if let Err(why) = check_link(&doc, &target) {
                broken.push(format!("{}: {why}", doc.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn every_chapter_is_in_the_summary() {
    let src = root().join("docs/src");
    let summary = std::fs::read_to_string(src.join("SUMMARY.md")).unwrap();
    let listed: BTreeSet<PathBuf> = links(&summary).iter().map(|l| src.join(l)).collect();
    for doc in common::markdown_documents() {
        if doc.starts_with(&src) && !doc.ends_with("SUMMARY.md") {
            assert!(
                listed.contains(&doc),
                "{} is not in docs/src/SUMMARY.md",
                doc.display()
            );
        }
    }
}

#[test]
fn the_readme_fits_on_a_few_screens() {
    let n = std::fs::read_to_string(root().join("README.md"))
        .unwrap()
        .lines()
        .count();
    assert!(
        n <= README_MAX_LINES,
        "README.md has {n} lines (at most {README_MAX_LINES}: the rest belongs in the book, docs/)"
    );
}

#[test]
fn the_anchor_rule_is_mdbooks() {
    let a = anchors("# Z-width: a boundary\n## Sweeps, checks and benchmarks\n## Sweeps, checks and benchmarks\n```\n# not a heading\n```\n");
    let want: BTreeSet<String> = [
        "z-width-a-boundary",
        "sweeps-checks-and-benchmarks",
        "sweeps-checks-and-benchmarks-1",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    assert_eq!(a, want);
}
