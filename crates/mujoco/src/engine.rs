//! Which MuJoCo engine implab runs on, and what it can do: the only way the
//! rest of implab learns the engine.

use std::ffi::CStr;

use crate::{compat, sys, version};

/// The MuJoCo engine this build binds and links.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct Engine {
    /// Version of the linked library (`mj_versionString`), e.g. `"2.2.2"`
    /// (Debian's libmujoco-dev) or `"4.2.0"` (PyPI's mujoco-core).
    pub version: &'static str,
    /// Version of the headers the binding was generated from, e.g. `"4.2.0"`;
    /// [`crate::check_version`] fails unless it matches the library.
    pub header_version: String,
    /// Whether the engine puts resting kinematic trees to sleep by itself
    /// (MuJoCo 4.x's `mjENBL_SLEEP`; MuJoCo 2.2 has no sleeping): see
    /// [`crate::Model::set_native_sleep`].
    pub native_sleep: bool,
    /// The MJCF attribute of `<size>` that sizes the scratch memory of a
    /// step (MuJoCo's stack): `"nstack"` on 2.2, `"memory"` on 4.x (where
    /// the same arena also holds the step's contacts and constraints).
    pub scratch_size_attribute: &'static str,
    /// Bytes per unit of [`Engine::scratch_size_attribute`]: 8 (`nstack`
    /// counts mjtNums) or 1 (`memory` counts bytes).
    pub scratch_size_unit_bytes: usize,
}

/// The engine this build runs on.
#[must_use]
pub fn engine() -> Engine {
    Engine {
        version: library_version(),
        header_version: version::display(sys::mjVERSION_HEADER),
        native_sleep: compat::NATIVE_SLEEP,
        scratch_size_attribute: compat::SCRATCH_SIZE.0,
        scratch_size_unit_bytes: compat::SCRATCH_SIZE.1,
    }
}

/// The linked library's version string (`mj_versionString`).
pub(crate) fn library_version() -> &'static str {
    // SAFETY: mj_versionString returns a pointer to a static NUL-terminated
    // string, which lives as long as the process.
    let s: &'static CStr = unsafe { CStr::from_ptr(sys::mj_versionString()) };
    s.to_str().unwrap_or("unknown")
}
