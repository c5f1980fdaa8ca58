//! The one place that knows which MuJoCo engine the binding was generated
//! for: every line that differs between MuJoCo 2.2.x and 4.x lives here,
//! selected by the cfg `mujoco_v4` that the build script sets from the
//! header's `mjVERSION_HEADER`.
//!
//! The rest of the crate (and `implab-render`, which calls the renderer's raw
//! FFI) uses the version-neutral names below; everything above the safe
//! wrapper reads the engine only through [`crate::engine`].
//!
//! The differences bridged here, 2.2.2 → 4.2.0:
//!
//! - enum modules are named after the enum tag, which lost its trailing
//!   underscore (`mjtObj_` → `mjtObj`, likewise `mjtGeom`, `mjtTimer`,
//!   `mjtWarning`, `mjtDisableBit`, `mjtEnableBit`, `mjtJoint`, `mjtSensor`):
//!   re-exported as [`obj`], [`geom`], [`timer`], [`warning`], [`disable`],
//!   [`joint`], [`sensor`];
//! - `mjtWarning` lost `mjWARN_VGEOMFULL` (8 → 7 counters): implab keeps the
//!   eight kinds of 2.2 and maps the engine's counters onto them;
//! - `mjtTimer` lost `mjTIMER_ACCELERATION` and gained `mjTIMER_ADVANCE`
//!   and the two collision phases: the acceleration stage reads zero on 4.x;
//! - the dense inertia: `mj_fullM(m, dst, d->qM)` became
//!   `mj_fullM(m, d, dst)` (the sparse `qM` is gone; `mjData.M` is CSR);
//! - the size of `mjData`'s scratch memory: `nstack` (mjtNums) became
//!   `narena` (bytes, stack included), and every size became `mjtSize` (i64);
//! - `exclude_signature` holds the body ids of an `<exclude>` pair as they
//!   are on 4.x, each plus one on 2.2 ([`EXCLUDE_SIGNATURE_OFFSET`]);
//! - the virtual file system: `mj_makeEmptyFileVFS` plus a copy into
//!   `filedata[nfile - 1]` became `mj_addBufferVFS` (the `mjVFS` struct is
//!   opaque);
//! - `mjv_makeConnector(g, type, width, a0, a1, a2, b0, b1, b2)` was removed
//!   for `mjv_connector(g, type, width, from, to)`;
//! - the MJCF attribute of that size: `<size nstack=…>` (mjtNums) became
//!   `<size memory=…>` (bytes; 4.x ignores `nstack`);
//! - native sleeping of resting kinematic trees (`mjENBL_SLEEP`) exists only
//!   on 4.x;
//! - `mjVERSION_HEADER`'s encoding: `222` for 2.2.2, `4002000` for 4.2.0
//!   (decoded by magnitude, without a cfg, in `version.rs`).
//!
//! Boolean arrays of the model (`jnt_limited`) are `mjtByte` in 2.2 and
//! `mjtBool` (C `_Bool`) in 4.x; both are one byte holding 0 or 1 and are
//! read as bytes, without a cfg.

use std::ffi::CStr;

use crate::error::MjError;
use crate::profile::Timer;
use crate::sys;

#[cfg(mujoco_v4)]
pub use sys::{
    mjtDisableBit as disable, mjtGeom as geom, mjtJoint as joint, mjtObj as obj,
    mjtSensor as sensor, mjtTimer as timer, mjtWarning as warning,
};
#[cfg(not(mujoco_v4))]
pub use sys::{
    mjtDisableBit_ as disable, mjtGeom_ as geom, mjtJoint_ as joint, mjtObj_ as obj,
    mjtSensor_ as sensor, mjtTimer_ as timer, mjtWarning_ as warning,
};

/// Whether the engine puts resting kinematic trees to sleep by itself.
pub(crate) const NATIVE_SLEEP: bool = cfg!(mujoco_v4);

/// What `mjModel.exclude_signature` adds to each body id of an
/// `<exclude>` pair (`(body1 + o) << 16 | (body2 + o)`): 1 on 2.2, 0 on 4.x.
pub(crate) const EXCLUDE_SIGNATURE_OFFSET: i32 = if cfg!(mujoco_v4) { 0 } else { 1 };

/// The MJCF `<size>` attribute that sizes the scratch memory of a step:
/// 2.2's `nstack` (mjtNums); 4.x's `memory` (bytes of the arena, which also
/// holds the contacts and constraints; 4.x ignores `nstack`).
#[cfg(not(mujoco_v4))]
pub(crate) const SCRATCH_SIZE: (&str, usize) = ("nstack", std::mem::size_of::<f64>());
#[cfg(mujoco_v4)]
pub(crate) const SCRATCH_SIZE: (&str, usize) = ("memory", 1);

/// The `mjModel.opt.enableflags` bit of native sleeping, on an engine that has it.
pub(crate) fn sleep_enable_bit() -> Option<i32> {
    #[cfg(not(mujoco_v4))]
    return None;
    #[cfg(mujoco_v4)]
    return Some(sys::mjtEnableBit::mjENBL_SLEEP as i32);
}

/// How many kinematic trees were awake at the last step (`ntree_awake`),
/// on an engine with sleeping.
pub(crate) fn awake_trees(d: &sys::mjData) -> Option<usize> {
    #[cfg(not(mujoco_v4))]
    return {
        let _ = d;
        None
    };
    #[cfg(mujoco_v4)]
    return usize::try_from(d.ntree_awake).ok();
}

/// The engine's counter behind each of implab's warning kinds
/// ([`crate::WARNING_NAMES`], 2.2's eight), `None` where the engine has none.
pub(crate) const WARNING_SLOTS: [Option<u32>; 8] = [
    Some(warning::mjWARN_INERTIA),
    Some(warning::mjWARN_CONTACTFULL),
    Some(warning::mjWARN_CNSTRFULL),
    #[cfg(not(mujoco_v4))]
    Some(warning::mjWARN_VGEOMFULL),
    #[cfg(mujoco_v4)]
    None,
    Some(warning::mjWARN_BADQPOS),
    Some(warning::mjWARN_BADQVEL),
    Some(warning::mjWARN_BADQACC),
    Some(warning::mjWARN_BADCTRL),
];

/// The index of a timer in `mjData.timer`, `None` if the engine has no such timer.
pub(crate) fn timer_index(t: Timer) -> Option<usize> {
    let i = match t {
        Timer::Step => timer::mjTIMER_STEP,
        Timer::Forward => timer::mjTIMER_FORWARD,
        Timer::Inverse => timer::mjTIMER_INVERSE,
        Timer::Position => timer::mjTIMER_POSITION,
        Timer::Velocity => timer::mjTIMER_VELOCITY,
        Timer::Actuation => timer::mjTIMER_ACTUATION,
        #[cfg(not(mujoco_v4))]
        Timer::Acceleration => timer::mjTIMER_ACCELERATION,
        #[cfg(mujoco_v4)]
        Timer::Acceleration => return None,
        Timer::Constraint => timer::mjTIMER_CONSTRAINT,
        Timer::PosKinematics => timer::mjTIMER_POS_KINEMATICS,
        Timer::PosInertia => timer::mjTIMER_POS_INERTIA,
        Timer::PosCollision => timer::mjTIMER_POS_COLLISION,
        Timer::PosMake => timer::mjTIMER_POS_MAKE,
        Timer::PosProject => timer::mjTIMER_POS_PROJECT,
    };
    Some(i as usize)
}

/// The sizes that make two states of two models interchangeable for
/// `mj_copyData`: the main buffer and the scratch memory (2.2: `nstack`
/// mjtNums; 4.x: `narena` bytes).
pub(crate) fn data_sizes(m: &sys::mjModel) -> (i64, i64) {
    #[cfg(not(mujoco_v4))]
    return (i64::from(m.nbuffer), i64::from(m.nstack));
    #[cfg(mujoco_v4)]
    return (m.nbuffer, m.narena);
}

/// Writes the dense joint-space inertia of the last forward pass into `dst`.
///
/// # Safety
/// `m` and `d` are a valid model and a state of it; `dst` holds nv² values.
pub(crate) unsafe fn full_inertia(m: *const sys::mjModel, d: *const sys::mjData, dst: *mut f64) {
    // SAFETY: the caller's contract; 2.2 reads the packed qM of `d`.
    #[cfg(not(mujoco_v4))]
    unsafe {
        sys::mj_fullM(m, dst, (*d).qM)
    };
    // SAFETY: the caller's contract; 4.x reads the CSR inertia of `d`.
    #[cfg(mujoco_v4)]
    unsafe {
        sys::mj_fullM(m, d, dst)
    };
}

/// Adds a file holding `bytes` under `name` to an initialised VFS.
///
/// # Errors
/// [`MjError::Alloc`] if the file cannot be added.
pub(crate) fn vfs_add(vfs: &mut sys::mjVFS, name: &CStr, bytes: &[u8]) -> Result<(), MjError> {
    let size = i32::try_from(bytes.len()).map_err(|_| MjError::Alloc("a VFS file"))?;
    #[cfg(not(mujoco_v4))]
    {
        // SAFETY: the VFS is initialised and the name NUL-terminated.
        let rc = unsafe { sys::mj_makeEmptyFileVFS(vfs, name.as_ptr(), size) };
        if rc != 0 {
            return Err(MjError::Alloc("a VFS file"));
        }
        let slot = (vfs.nfile - 1) as usize;
        // SAFETY: mj_makeEmptyFileVFS allocated `size` bytes at filedata[slot].
        unsafe {
            std::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                vfs.filedata[slot].cast::<u8>(),
                bytes.len(),
            );
        }
    }
    #[cfg(mujoco_v4)]
    {
        // SAFETY: the VFS is initialised, the name NUL-terminated, and the
        // buffer holds `size` bytes, which MuJoCo copies.
        let rc = unsafe { sys::mj_addBufferVFS(vfs, name.as_ptr(), bytes.as_ptr().cast(), size) };
        if rc != 0 {
            return Err(MjError::Alloc("a VFS file"));
        }
    }
    Ok(())
}

/// Makes `geom` a connector of `type_` (`mjGEOM_ARROW`, …) and `width` m
/// from `from` to `to` (world frame, m).
///
/// # Safety
/// `geom` points to an `mjvGeom` initialised by `mjv_initGeom`.
pub unsafe fn connector(
    geom: *mut sys::mjvGeom,
    type_: i32,
    width: f64,
    from: [f64; 3],
    to: [f64; 3],
) {
    // SAFETY: the caller's contract.
    #[cfg(not(mujoco_v4))]
    unsafe {
        sys::mjv_makeConnector(
            geom, type_, width, from[0], from[1], from[2], to[0], to[1], to[2],
        )
    };
    // SAFETY: the caller's contract; both points are 3 values.
    #[cfg(mujoco_v4)]
    unsafe {
        sys::mjv_connector(geom, type_, width, from.as_ptr(), to.as_ptr())
    };
}
