//! The code version of this build (`implab::BUILD`, an
//! `implab_core::BuildInfo`): the git revision and whether the source
//! differed from it, written to `$OUT_DIR/build_info.rs`.
//!
//! The source is what the binary is built from: `src/`, `crates/`,
//! `build.rs`, `Cargo.toml`, `Cargo.lock`. The script reruns when any of
//! them changes or the checked-out revision moves, so the dirty flag is that
//! of the source compiled. Dirty means `git status --porcelain` lists a
//! change or a new file there; the digest (8 hex digits of git's hash of the
//! diff and of the new files) tells two dirty builds of one revision apart.
//!
//! Without git (a source tarball, a container build without `.git`),
//! `IMPLAB_BUILD_GIT_HASH` and `IMPLAB_BUILD_DIRTY` (`0` or `1`) say what to
//! record; otherwise the revision is `unknown`.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// The source folders and files whose changes make a build dirty.
const SOURCES: [&str; 5] = ["src", "crates", "build.rs", "Cargo.toml", "Cargo.lock"];

fn main() {
    for s in SOURCES {
        println!("cargo:rerun-if-changed={s}");
    }
    println!("cargo:rerun-if-env-changed=IMPLAB_BUILD_GIT_HASH");
    println!("cargo:rerun-if-env-changed=IMPLAB_BUILD_DIRTY");
    // the revision: HEAD of this checkout (a worktree's own) and the refs it names
    for (flag, files) in [
        ("--git-dir", &["HEAD"][..]),
        ("--git-common-dir", &["refs", "packed-refs"][..]),
    ] {
        if let Some(dir) = git(&["rev-parse", flag]) {
            for f in files {
                let p = Path::new(&dir).join(f);
                if p.exists() {
                    println!("cargo:rerun-if-changed={}", p.display());
                }
            }
        }
    }
    let (hash, dirty, digest) = match std::env::var("IMPLAB_BUILD_GIT_HASH") {
        Ok(h) if !h.trim().is_empty() => {
            let dirty = std::env::var("IMPLAB_BUILD_DIRTY").is_ok_and(|d| d.trim() == "1");
            (h.trim().to_owned(), dirty, String::new())
        }
        _ => match git(&["rev-parse", "--short=12", "HEAD"]) {
            Some(h) => {
                let (dirty, digest) = dirty_digest();
                (h, dirty, digest)
            }
            None => ("unknown".to_owned(), false, String::new()),
        },
    };
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    let text = format!(
        "/// The build of this crate: version, git revision, dirty flag.\n\
         pub const BUILD: implab_core::BuildInfo = implab_core::BuildInfo {{\n    \
         version: env!(\"CARGO_PKG_VERSION\"),\n    git_hash: {hash:?},\n    \
         dirty: {dirty},\n    diff_digest: {digest:?},\n}};\n"
    );
    std::fs::write(Path::new(&out).join("build_info.rs"), text).expect("write build_info.rs");
}

/// A git command's trimmed output, if git runs and succeeds.
fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git")
        .args(args)
        .stderr(Stdio::null())
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    Some(String::from_utf8_lossy(&o.stdout).trim().to_owned())
}

/// Whether the source differs from HEAD, and a digest of how.
fn dirty_digest() -> (bool, String) {
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(SOURCES);
    let listed = git(&status).unwrap_or_default();
    if listed.is_empty() {
        return (false, String::new());
    }
    let mut diff = vec!["diff", "HEAD", "--binary", "--"];
    diff.extend(SOURCES);
    let mut text = git(&diff).unwrap_or_default();
    text.push_str(&listed);
    let mut new = vec!["ls-files", "--others", "--exclude-standard", "--"];
    new.extend(SOURCES);
    for f in git(&new).unwrap_or_default().lines() {
        if let Some(h) = git(&["hash-object", "--", f]) {
            text.push_str(&format!("\n{f} {h}"));
        }
    }
    (
        true,
        hash_object(&text).map_or_else(String::new, |h| h[..8].to_owned()),
    )
}

/// git's object hash of `text` (`git hash-object --stdin`).
fn hash_object(text: &str) -> Option<String> {
    let mut child = Command::new("git")
        .args(["hash-object", "--stdin"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    child.stdin.take()?.write_all(text.as_bytes()).ok()?;
    let o = child.wait_with_output().ok()?;
    let h = String::from_utf8_lossy(&o.stdout).trim().to_owned();
    (o.status.success() && h.len() >= 8).then_some(h)
}
