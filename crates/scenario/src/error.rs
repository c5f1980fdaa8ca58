//! Errors of a scenario: where (file, line, dotted key) and what.

use std::path::{Path, PathBuf};

use crate::text::{key_at_line, line_of_key, line_of_offset};

/// A scenario error: where and what.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ScenarioError {
    /// The scenario file.
    pub path: PathBuf,
    /// 1-based line of the offending key, where known.
    pub line: Option<usize>,
    /// What is wrong, naming the key.
    pub message: String,
}

/// A [`ScenarioError`] about a dotted key, at the key's line in `text`.
#[must_use]
pub fn key_error(path: &Path, text: &str, key: &str, message: String) -> ScenarioError {
    ScenarioError {
        path: path.to_path_buf(),
        line: line_of_key(text, key),
        message: format!("`{key}`: {message}"),
    }
}

/// A TOML syntax or type error as a [`ScenarioError`] with its line.
#[must_use]
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> ScenarioError {
    let line = e.span().map(|s| line_of_offset(text, s.start));
    // some syntax errors carry their description only in the full text
    let mut message = if e.message().trim().is_empty() {
        e.to_string().trim().to_string()
    } else {
        e.message().to_string()
    };
    // a value the TOML parser refuses (an integer beyond 64 bits, a bad
    // escape) names no key: name the one its line assigns
    if let Some(key) = line.and_then(|l| key_at_line(text, l)) {
        if !message.contains(&format!("`{key}`")) {
            message = format!("`{key}`: {message}");
        }
    }
    ScenarioError {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// A validation failure: the dotted key and what is wrong with it.
pub type Invalid = (String, String);
