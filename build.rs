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
//!
//! The script is `crates/core/build_info.rs` (beside the type it fills),
//! which the Python package's build script includes too: a wheel records the
//! version the command line built from the same checkout records.

include!("crates/core/build_info.rs");
