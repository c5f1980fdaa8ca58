//! The code version of the Python package's build (`BUILD`, an
//! `implab_core::BuildInfo`): the script of the `implab` package
//! (`crates/core/build_info.rs`), with the workspace's source, so that a
//! wheel records the version the command line built from the same checkout
//! records.

include!("../crates/core/build_info.rs");
