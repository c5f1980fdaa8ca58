// The build script shared by the `implab` package (build.rs) and the Python
// package (python/build.rs): it writes `$OUT_DIR/build_info.rs`, the
// `BUILD` constant of the including crate (see build.rs for what it records).
// Included, so without inner doc comments.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// The source folders and files whose changes make a build dirty.
const SOURCES: [&str; 5] = ["src", "crates", "build.rs", "Cargo.toml", "Cargo.lock"];

/// The workspace's folder: this package's, or its parent for a package in a
/// folder of its own (python/, which has no `crates/`).
fn workspace_root() -> std::path::PathBuf {
    let manifest = std::path::PathBuf::from(
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"),
    );
    if manifest.join("crates").is_dir() {
        manifest
    } else {
        manifest.parent().map_or(manifest.clone(), Path::to_path_buf)
    }
}

fn main() {
    let root = workspace_root();
    for s in SOURCES {
        println!("cargo:rerun-if-changed={}", root.join(s).display());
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
                let p = root.join(&dir).join(f);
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
        .current_dir(workspace_root())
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
        .current_dir(workspace_root())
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
