//! Which code produced an output: the build's version, git revision and
//! whether the source differed from that revision when it was built.
//!
//! The root package's build script computes them (`git rev-parse`, `git
//! status --porcelain` over the source folders) and hands a [`BuildInfo`] to
//! the command line, which passes its [`BuildInfo::code_version`] on in
//! [`crate::run::RunOptions::code_version`] (and the sweep's options): every
//! `metrics.csv`, `metrics.json`, copied `scenario.toml`, sweep manifest and
//! video records it, and shards of different code versions are not merged.

/// The code version written when none was given (a library caller that did
/// not set [`crate::run::RunOptions::code_version`]).
pub const UNKNOWN: &str = "unknown";

/// The build of implab: what `implab --version` shows and every output records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuildInfo {
    /// The package version (`Cargo.toml`), e.g. `0.1.0`.
    pub version: &'static str,
    /// The git revision it was built from, 12 hex digits (`unknown` outside a
    /// git checkout).
    pub git_hash: &'static str,
    /// Whether the source (`src/`, `crates/`, `build.rs`, `Cargo.toml`,
    /// `Cargo.lock`) differed from that revision: uncommitted changes or new
    /// files.
    pub dirty: bool,
    /// For a dirty build, 8 hex digits of a hash of those changes (the diff
    /// and the new files' contents), so two different dirty builds of one
    /// revision have different code versions; empty when clean.
    pub diff_digest: &'static str,
}

impl BuildInfo {
    /// A build of which nothing is known but the package version of this crate.
    pub const UNKNOWN: BuildInfo = BuildInfo {
        version: env!("CARGO_PKG_VERSION"),
        git_hash: UNKNOWN,
        dirty: false,
        diff_digest: "",
    };

    /// The code version as outputs record it and merges compare it:
    /// `0.1.0+1a2b3c4d5e6f`, `0.1.0+1a2b3c4d5e6f.dirty.9f8e7d6c` (uncommitted
    /// changes), `0.1.0+unknown` (no git).
    #[must_use]
    pub fn code_version(&self) -> String {
        match (self.dirty, self.diff_digest.is_empty()) {
            (false, _) => format!("{}+{}", self.version, self.git_hash),
            (true, true) => format!("{}+{}.dirty", self.version, self.git_hash),
            (true, false) => format!(
                "{}+{}.dirty.{}",
                self.version, self.git_hash, self.diff_digest
            ),
        }
    }

    /// The lines of `implab --version` after the first: the git revision,
    /// the dirty flag and the code version.
    #[must_use]
    pub fn describe(&self) -> String {
        let dirty = if self.dirty {
            format!(
                "yes (uncommitted changes to the source; digest {})",
                if self.diff_digest.is_empty() {
                    "unknown"
                } else {
                    self.diff_digest
                }
            )
        } else {
            "no".to_owned()
        };
        format!(
            "git revision: {}\ndirty: {dirty}\ncode version: {}",
            self.git_hash,
            self.code_version()
        )
    }
}

/// `code` or, when empty, [`UNKNOWN`]: what an output records.
#[must_use]
pub fn or_unknown(code: &str) -> &str {
    if code.is_empty() {
        UNKNOWN
    } else {
        code
    }
}

/// The comment line the copied `scenario.toml` starts with (a TOML comment,
/// so the copy stays a rerunnable scenario).
#[must_use]
pub fn scenario_comment(code: &str) -> String {
    format!(
        "# written by implab {} (code version); rerun with `implab run <this file>`\n",
        or_unknown(code)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn code_versions_of_clean_dirty_and_unknown_builds() {
        let clean = BuildInfo {
            version: "0.1.0",
            git_hash: "1a2b3c4d5e6f",
            dirty: false,
            diff_digest: "",
        };
        assert_eq!(clean.code_version(), "0.1.0+1a2b3c4d5e6f");
        let dirty = BuildInfo {
            dirty: true,
            diff_digest: "9f8e7d6c",
            ..clean
        };
        assert_eq!(dirty.code_version(), "0.1.0+1a2b3c4d5e6f.dirty.9f8e7d6c");
        assert!(
            dirty.describe().contains("dirty: yes"),
            "{}",
            dirty.describe()
        );
        assert!(clean.describe().contains("dirty: no"));
        assert_eq!(
            BuildInfo::UNKNOWN.code_version(),
            format!("{}+unknown", env!("CARGO_PKG_VERSION"))
        );
        assert_eq!(or_unknown(""), UNKNOWN);
        let comment = scenario_comment(&clean.code_version());
        assert!(
            comment.starts_with('#') && comment.ends_with('\n') && comment.lines().count() == 1
        );
    }
}
