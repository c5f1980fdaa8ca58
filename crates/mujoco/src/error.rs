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
    /// The linked library is not MuJoCo 2.2.x.
    #[error(
        "the linked MuJoCo library is version {found} but implab needs 2.2.x (222); \
         install Debian's libmujoco-dev 2.2.2 or point MUJOCO_LIB_DIR at a 2.2 build"
    )]
    Version {
        /// `mj_version()` of the linked library.
        found: i32,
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
