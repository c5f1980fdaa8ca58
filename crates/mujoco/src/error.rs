//! Errors of the MuJoCo wrapper.

use std::path::PathBuf;

/// What can go wrong when loading or using a MuJoCo model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// The MJCF/URDF compiler rejected a model file.
    #[error("MuJoCo could not load {path}: {message}")]
    Load {
        /// The file given to the compiler.
        path: PathBuf,
        /// The compiler's own error text.
        message: String,
    },
    /// The model compiled, but the compiler reported warnings.
    #[error("MuJoCo compiled {path} with warnings: {message}")]
    LoadWarning {
        /// The file given to the compiler.
        path: PathBuf,
        /// The compiler's warning text.
        message: String,
    },
    /// The linked library is not the MuJoCo whose headers implab was built with.
    #[error(
        "the linked MuJoCo library is version {found} but implab was built against the \
         {expected} headers; run with the library of MUJOCO_LIB_DIR (LD_LIBRARY_PATH) or \
         rebuild against the library found"
    )]
    Version {
        /// Version of the linked library, e.g. "2.2.2".
        found: String,
        /// Version of the headers of the build, e.g. "4.2.0".
        expected: String,
    },
    /// The engine lacks a feature that was asked for.
    #[error("MuJoCo {engine} has no {feature}")]
    Unsupported {
        /// The feature, e.g. "native sleeping".
        feature: &'static str,
        /// The linked engine's version.
        engine: &'static str,
    },
    /// A name that the model does not define.
    #[error("the model has no {kind} named `{name}`")]
    UnknownName {
        /// Object kind: "body", "joint", ….
        kind: &'static str,
        /// The name looked up.
        name: String,
    },
    /// A string with an interior NUL byte where MuJoCo needs a C string.
    #[error("`{0}` contains a NUL byte")]
    Nul(String),
    /// An index out of range for the model.
    #[error("{kind} index {index} out of range (model has {count})")]
    OutOfRange {
        /// Object kind.
        kind: &'static str,
        /// The index given.
        index: usize,
        /// How many of this kind the model has.
        count: usize,
    },
    /// MuJoCo could not allocate.
    #[error("MuJoCo could not allocate {0}")]
    Alloc(&'static str),
}
