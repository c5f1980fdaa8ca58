//! Errors of the renderer.

use std::path::PathBuf;

/// The Debian packages that give a headless OpenGL through EGL on Mesa
/// (software rendering with llvmpipe): the EGL loader (`libEGL.so.1`), Mesa's
/// EGL vendor library with the surfaceless platform, and Mesa's drivers.
pub const DEBIAN_GL_PACKAGES: &str = "libegl1 libegl-mesa0 libgl1-mesa-dri";

/// What can go wrong when rendering.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No OpenGL context could be made (no libEGL, no Mesa driver, …).
    #[error(
        "no headless OpenGL: {reason}. implab renders through EGL on Mesa (surfaceless, \
         software rendering); on Debian 12 install it with \
         `apt-get install {DEBIAN_GL_PACKAGES}`"
    )]
    NoGl {
        /// What failed, with the EGL error code where there is one.
        reason: String,
    },
    /// The requested image is larger than the model's offscreen buffer.
    #[error(
        "a {width}×{height} px image does not fit the model's offscreen buffer of \
         {off_width}×{off_height} px; raise it in the scene MJCF with \
         <visual><global offwidth=\"{width}\" offheight=\"{height}\"/></visual> or render smaller"
    )]
    TooLarge {
        /// Requested width, px.
        width: usize,
        /// Requested height, px.
        height: usize,
        /// The model's `offwidth`, px.
        off_width: usize,
        /// The model's `offheight`, px.
        off_height: usize,
    },
    /// A zero image size.
    #[error("an image needs a positive width and height, got {width}×{height} px")]
    Empty {
        /// Requested width, px.
        width: usize,
        /// Requested height, px.
        height: usize,
    },
    /// MuJoCo's renderer failed (a fatal MuJoCo error, or no offscreen buffer).
    #[error("MuJoCo's renderer failed: {0}")]
    MuJoCo(String),
    /// A view or panel of a composed frame outside the frame.
    #[error("a frame's layout does not fit: {0}")]
    Layout(String),
    /// The model and the state to render do not belong together.
    #[error("the state to render belongs to a model of other sizes than the renderer's")]
    ModelMismatch,
    /// A PNG could not be written.
    #[error("writing {path}: {message}")]
    Png {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// MuJoCo could not allocate.
    #[error(transparent)]
    Mj(#[from] implab_mujoco::MjError),
}
