//! Headless rendering of implab's MuJoCo scenes, for videos and stills.
//!
//! - [`GlContext`]: a desktop OpenGL context through EGL on Mesa's
//!   surfaceless platform (software rendering with llvmpipe; no display, no
//!   GPU). `libEGL.so.1` is opened at run time, so a machine without it gets
//!   [`RenderError::NoGl`] naming the Debian packages to install
//!   ([`DEBIAN_GL_PACKAGES`]) instead of a link failure.
//! - [`Renderer`]: safe wrappers over MuJoCo's `mjv_`/`mjr_` calls
//!   (`mjv_makeScene`, `mjr_makeContext`, `mjr_setBuffer(mjFB_OFFSCREEN)`,
//!   `mjv_updateScene`, `mjr_render`, `mjr_overlay`, `mjr_readPixels`), every
//!   resource freed on drop. It renders a *copy* of a simulation state
//!   (`mj_copyData` into its own `mjData`), so rendering never changes the
//!   simulation.
//! - [`Layout`]: a frame of several camera views side by side with text in
//!   their corners, force arrows drawn over them and a plot panel
//!   (`mjr_figure`), drawn by [`Renderer::compose`].
//! - [`Frame`]: an RGBA image, rows from the top, written as PNG.
//!
//! With `implab-mujoco`, the only crate of implab with `unsafe` code; every
//! block carries a `// SAFETY:` line.
#![deny(clippy::undocumented_unsafe_blocks)]

mod camera;
mod compose;
mod egl;
mod error;
mod frame;
mod renderer;

pub use compose::{Arrow, Corner, Layout, Plot, PlotLine, Rect, Text, View};
pub use egl::GlContext;
pub use error::{RenderError, DEBIAN_GL_PACKAGES};
pub use frame::Frame;
pub use renderer::{Background, Camera, RenderOptions, Renderer};
