//! [`Model`]: an owned, compiled MuJoCo model (`mjModel`), and typed ids.

use std::ffi::{c_char, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use crate::error::MjError;
use crate::{compat, handlers, sys};

/// Size of the buffer that receives the compiler's error text.
const ERROR_BUF_LEN: usize = 1000;

macro_rules! typed_id {
    ($(#[$doc:meta])* $name:ident, $kind:literal, $obj:ident, $count:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(crate) usize);

        impl $name {
            /// The index into the model's arrays of this kind.
            #[must_use]
            pub fn index(self) -> usize {
                self.0
            }
        }

        impl Model {
            #[doc = concat!("Resolves a ", $kind, " name to its id, once (never inside a step loop).")]
            ///
            /// # Errors
            /// [`MjError::UnknownName`] if the model has no such object.
            pub fn $count(&self, name: &str) -> Result<$name, MjError> {
                self.name2id(compat::obj::$obj, $kind, name).map($name)
            }
        }
    };
}

typed_id!(
    /// A body of the model.
    BodyId, "body", mjOBJ_BODY, body
);
typed_id!(
    /// A joint of the model.
    JointId, "joint", mjOBJ_JOINT, joint
);
typed_id!(
    /// A geom of the model.
    GeomId, "geom", mjOBJ_GEOM, geom
);
typed_id!(
    /// A site of the model.
    SiteId, "site", mjOBJ_SITE, site
);
typed_id!(
    /// An actuator of the model.
    ActuatorId, "actuator", mjOBJ_ACTUATOR, actuator
);
typed_id!(
    /// A sensor of the model.
    SensorId, "sensor", mjOBJ_SENSOR, sensor
);
typed_id!(
    /// A keyframe of the model.
    KeyId, "keyframe", mjOBJ_KEY, key
);
typed_id!(
    /// A camera of the model (an MJCF `<camera>`).
    CameraId, "camera", mjOBJ_CAMERA, camera
);

/// An owned, compiled MuJoCo model.
///
/// Read-only once shared: wrap it in an `Arc` and give each thread its own
/// [`crate::Data`]. Edit parameters (table pose, stiffness, masses) on an owned
/// copy ([`Clone`] is `mj_copyModel`) before any `Data` refers to it.
pub struct Model {
    ptr: NonNull<sys::mjModel>,
}

// SAFETY: an mjModel is a plain heap block owned by this value; MuJoCo's
// top-level functions treat a model as const, so shared references can be used
// from many threads at once, and ownership can move between threads.
unsafe impl Send for Model {}
// SAFETY: as above: nothing in MuJoCo mutates a model through `const mjModel*`.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: the pointer came from mj_loadXML/mj_copyModel and is freed once.
        unsafe { sys::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl Clone for Model {
    fn clone(&self) -> Self {
        // SAFETY: a null destination makes mj_copyModel allocate a fresh copy of
        // a valid source model.
        let ptr = unsafe { sys::mj_copyModel(std::ptr::null_mut(), self.ptr.as_ptr()) };
        Model {
            ptr: NonNull::new(ptr).expect("mj_copyModel could not allocate a model"),
        }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .field("nbody", &self.nbody())
            .field("timestep", &self.timestep())
            .finish()
    }
}

/// Checks that the linked library is the MuJoCo the binding was generated
/// for (`mj_version()` equals the headers' `mjVERSION_HEADER`).
///
/// # Errors
/// [`MjError::Version`] for any other library.
pub fn check_version() -> Result<(), MjError> {
    // SAFETY: mj_version only returns a constant.
    let found = unsafe { sys::mj_version() };
    if u32::try_from(found) == Ok(sys::mjVERSION_HEADER) {
        Ok(())
    } else {
        Err(MjError::Version {
            found: crate::engine::library_version().to_string(),
            expected: crate::engine().header_version,
        })
    }
}

/// The linked library's version string, e.g. `"2.2.2"` or `"4.2.0"`.
#[must_use]
pub fn version_string() -> String {
    crate::engine::library_version().to_string()
}

impl Model {
    /// Compiles an MJCF (or URDF) file, wrapping `mj_loadXML`. Relative
    /// `include` and asset paths resolve against the file's directory.
    ///
    /// # Errors
    /// [`MjError::Load`] with the compiler's message and the file name;
    /// [`MjError::LoadWarning`] if the compiler warned; [`MjError::Version`].
    pub fn from_xml(path: impl AsRef<Path>) -> Result<Self, MjError> {
        let path = path.as_ref();
        let cpath = CString::new(path.to_string_lossy().as_bytes())
            .map_err(|_| MjError::Nul(path.display().to_string()))?;
        Self::load(path.to_path_buf(), &cpath, std::ptr::null())
    }

    /// Compiles MJCF text held in memory (through a MuJoCo virtual file
    /// system). `name` is used in error messages and must not contain `/`.
    ///
    /// # Errors
    /// As [`Model::from_xml`].
    pub fn from_xml_str(name: &str, xml: &str) -> Result<Self, MjError> {
        handlers::install();
        let cname = CString::new(name).map_err(|_| MjError::Nul(name.to_string()))?;
        let vfs = Vfs::with_file(&cname, xml.as_bytes())?;
        Self::load(PathBuf::from(name), &cname, vfs.as_ptr())
    }

    fn load(path: PathBuf, cpath: &CStr, vfs: *const sys::mjVFS) -> Result<Self, MjError> {
        handlers::install();
        check_version()?;
        let mut err = [0 as c_char; ERROR_BUF_LEN];
        // SAFETY: cpath is NUL-terminated, vfs is null or a live VFS, and the
        // error buffer length passed is its real length.
        let ptr =
            unsafe { sys::mj_loadXML(cpath.as_ptr(), vfs, err.as_mut_ptr(), ERROR_BUF_LEN as i32) };
        // SAFETY: MuJoCo NUL-terminates the error buffer (zeroed beforehand).
        let message = unsafe { CStr::from_ptr(err.as_ptr()) }
            .to_string_lossy()
            .trim()
            .to_string();
        let model = NonNull::new(ptr).map(|ptr| Model { ptr });
        match model {
            None => Err(MjError::Load {
                path,
                message: if message.is_empty() {
                    "unknown error".into()
                } else {
                    message
                },
            }),
            Some(_) if !message.is_empty() => Err(MjError::LoadWarning { path, message }),
            Some(m) => Ok(m),
        }
    }

    /// The raw model, for reading fields this wrapper does not expose.
    #[must_use]
    pub fn raw(&self) -> &sys::mjModel {
        // SAFETY: the pointer is valid and uniquely owned for self's lifetime.
        unsafe { self.ptr.as_ref() }
    }

    /// The raw model, mutable.
    ///
    /// # Safety
    /// The caller must keep every size field and every array pointer intact
    /// and the values physically valid; only parameter values may change.
    pub unsafe fn raw_mut(&mut self) -> &mut sys::mjModel {
        // SAFETY: the pointer is valid and &mut self gives exclusive access.
        unsafe { self.ptr.as_mut() }
    }

    pub(crate) fn as_ptr(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    fn name2id(
        &self,
        obj: compat::obj::Type,
        kind: &'static str,
        name: &str,
    ) -> Result<usize, MjError> {
        let cname = CString::new(name).map_err(|_| MjError::Nul(name.to_string()))?;
        // SAFETY: the model is valid and cname is NUL-terminated.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), obj as i32, cname.as_ptr()) };
        usize::try_from(id).map_err(|_| MjError::UnknownName {
            kind,
            name: name.to_string(),
        })
    }

    /// Number of generalized coordinates.
    #[must_use]
    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    /// Number of degrees of freedom.
    #[must_use]
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    /// Number of actuators.
    #[must_use]
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Number of bodies, the world body included.
    #[must_use]
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    /// Number of geoms.
    #[must_use]
    pub fn ngeom(&self) -> usize {
        self.raw().ngeom as usize
    }
    /// Number of joints.
    #[must_use]
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    /// Number of sites.
    #[must_use]
    pub fn nsite(&self) -> usize {
        self.raw().nsite as usize
    }
    /// Number of sensors.
    #[must_use]
    pub fn nsensor(&self) -> usize {
        self.raw().nsensor as usize
    }
    /// Number of keyframes.
    #[must_use]
    pub fn nkey(&self) -> usize {
        self.raw().nkey as usize
    }

    /// Physics timestep, s.
    #[must_use]
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }

    /// Sets the physics timestep, s.
    pub fn set_timestep(&mut self, dt_s: f64) {
        // SAFETY: the timestep is a plain parameter.
        unsafe { self.raw_mut() }.opt.timestep = dt_s;
    }

    /// Gravity vector in the world frame, m/s².
    #[must_use]
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }

    /// The name of an object of the given kind (`mj_id2name`), if it has one.
    pub(crate) fn id2name(&self, obj: compat::obj::Type, id: usize) -> Option<String> {
        // SAFETY: the model is valid; MuJoCo returns null for a bad id or no name.
        let p = unsafe { sys::mj_id2name(self.as_ptr(), obj as i32, id as i32) };
        if p.is_null() {
            None
        } else {
            // SAFETY: a non-null name is NUL-terminated and lives in the model.
            Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
        }
    }

    /// The name of a body.
    #[must_use]
    pub fn body_name(&self, b: BodyId) -> Option<String> {
        self.id2name(compat::obj::mjOBJ_BODY, b.0)
    }
    /// The name of a geom.
    #[must_use]
    pub fn geom_name(&self, g: GeomId) -> Option<String> {
        self.id2name(compat::obj::mjOBJ_GEOM, g.0)
    }

    /// All bodies, world (id 0) first.
    pub fn bodies(&self) -> impl Iterator<Item = BodyId> {
        (0..self.nbody()).map(BodyId)
    }
    /// All geoms.
    pub fn geoms(&self) -> impl Iterator<Item = GeomId> {
        (0..self.ngeom()).map(GeomId)
    }
    /// All actuators.
    pub fn actuators(&self) -> impl Iterator<Item = ActuatorId> {
        (0..self.nu()).map(ActuatorId)
    }
    /// All keyframes.
    pub fn keys(&self) -> impl Iterator<Item = KeyId> {
        (0..self.nkey()).map(KeyId)
    }

    /// Parent of a body (the world is its own parent).
    #[must_use]
    pub fn body_parent(&self, b: BodyId) -> BodyId {
        BodyId(self.ints(self.raw().body_parentid, self.nbody())[b.0] as usize)
    }
    /// Whether `b` is `ancestor` or lies in its subtree.
    #[must_use]
    pub fn body_in_subtree(&self, mut b: BodyId, ancestor: BodyId) -> bool {
        loop {
            if b == ancestor {
                return true;
            }
            if b.0 == 0 {
                return false;
            }
            b = self.body_parent(b);
        }
    }
    /// The body a body is welded to (`body_weldid`): the world (id 0) for a
    /// body that cannot move.
    #[must_use]
    pub fn body_weld(&self, b: BodyId) -> BodyId {
        BodyId(self.ints(self.raw().body_weldid, self.nbody())[b.0] as usize)
    }
    /// Name of a joint.
    #[must_use]
    pub fn joint_name(&self, j: JointId) -> Option<String> {
        self.id2name(compat::obj::mjOBJ_JOINT, j.0)
    }
    /// All joints.
    pub fn joints(&self) -> impl Iterator<Item = JointId> {
        (0..self.njnt()).map(JointId)
    }
    /// Body mass of every body, kg (`body_mass`).
    #[must_use]
    pub fn body_masses(&self) -> &[f64] {
        self.reals(self.raw().body_mass, self.nbody())
    }
    /// The first joint of a body, if it has one.
    #[must_use]
    pub fn body_joint(&self, b: BodyId) -> Option<JointId> {
        let n = self.nbody();
        let num = self.ints(self.raw().body_jntnum, n)[b.0];
        let adr = self.ints(self.raw().body_jntadr, n)[b.0];
        (num > 0).then_some(JointId(adr as usize))
    }
    /// Body a geom belongs to.
    #[must_use]
    pub fn geom_body(&self, g: GeomId) -> BodyId {
        BodyId(self.ints(self.raw().geom_bodyid, self.ngeom())[g.0] as usize)
    }
    /// Body a site belongs to.
    #[must_use]
    pub fn site_body(&self, s: SiteId) -> BodyId {
        BodyId(self.ints(self.raw().site_bodyid, self.nsite())[s.0] as usize)
    }
    /// A joint's range (lower, upper) in rad or m, if the joint is limited.
    #[must_use]
    pub fn jnt_range(&self, j: JointId) -> Option<(f64, f64)> {
        let n = self.njnt();
        let raw = self.raw();
        let limited = if n == 0 {
            false
        } else {
            // SAFETY: jnt_limited holds njnt one-byte flags (0 or 1) of this model.
            let flags = unsafe { std::slice::from_raw_parts(raw.jnt_limited.cast::<u8>(), n) };
            flags[j.0] != 0
        };
        let r = self.reals(raw.jnt_range, 2 * n);
        limited.then(|| (r[2 * j.0], r[2 * j.0 + 1]))
    }
    /// The body a joint moves.
    #[must_use]
    pub fn jnt_body(&self, j: JointId) -> BodyId {
        BodyId(self.ints(self.raw().jnt_bodyid, self.njnt())[j.0] as usize)
    }
    /// Address of a joint's first coordinate in `qpos`.
    #[must_use]
    pub fn jnt_qposadr(&self, j: JointId) -> usize {
        self.ints(self.raw().jnt_qposadr, self.njnt())[j.0] as usize
    }
    /// Address of a joint's first degree of freedom in `qvel`.
    #[must_use]
    pub fn jnt_dofadr(&self, j: JointId) -> usize {
        self.ints(self.raw().jnt_dofadr, self.njnt())[j.0] as usize
    }
    /// Address of a sensor's first value in `sensordata`, and its dimension.
    #[must_use]
    pub fn sensor_span(&self, s: SensorId) -> (usize, usize) {
        let n = self.nsensor();
        let adr = self.ints(self.raw().sensor_adr, n)[s.0] as usize;
        let dim = self.ints(self.raw().sensor_dim, n)[s.0] as usize;
        (adr, dim)
    }

    /// Position of a site in its body's frame, m.
    #[must_use]
    pub fn site_pos(&self, s: SiteId) -> [f64; 3] {
        vec3(self.reals(self.raw().site_pos, 3 * self.nsite()), s.0)
    }
    /// Mass of a body, kg.
    #[must_use]
    pub fn body_mass(&self, b: BodyId) -> f64 {
        self.reals(self.raw().body_mass, self.nbody())[b.0]
    }
    /// Mass of a body and all its descendants, kg.
    #[must_use]
    pub fn body_subtreemass(&self, b: BodyId) -> f64 {
        self.reals(self.raw().body_subtreemass, self.nbody())[b.0]
    }
    /// Position of a body in its parent's frame, m.
    #[must_use]
    pub fn body_pos(&self, b: BodyId) -> [f64; 3] {
        vec3(self.reals(self.raw().body_pos, 3 * self.nbody()), b.0)
    }
    /// Orientation of a body in its parent's frame, unit quaternion (w, x, y, z).
    #[must_use]
    pub fn body_quat(&self, b: BodyId) -> [f64; 4] {
        let q = self.reals(self.raw().body_quat, 4 * self.nbody());
        [q[4 * b.0], q[4 * b.0 + 1], q[4 * b.0 + 2], q[4 * b.0 + 3]]
    }
    /// Sets a body's pose in its parent's frame: position m, quaternion (w, x, y, z),
    /// normalised here.
    pub fn set_body_pose(&mut self, b: BodyId, pos: [f64; 3], quat: [f64; 4]) {
        let n = self.nbody();
        let norm = quat.iter().map(|v| v * v).sum::<f64>().sqrt();
        let raw = self.raw();
        let (pp, qp) = (raw.body_pos, raw.body_quat);
        self.reals_mut(pp, 3 * n)[3 * b.0..3 * b.0 + 3].copy_from_slice(&pos);
        let q = &mut self.reals_mut(qp, 4 * n)[4 * b.0..4 * b.0 + 4];
        for (d, s) in q.iter_mut().zip(quat) {
            *d = s / norm;
        }
    }
    /// Sets a body's mass, kg, scaling its inertia tensor by the same factor
    /// (the body's density scales; its shape and centre of mass stay).
    pub fn scale_body_mass(&mut self, b: BodyId, factor: f64) {
        let n = self.nbody();
        let raw = self.raw();
        let (mp, ip) = (raw.body_mass, raw.body_inertia);
        self.reals_mut(mp, n)[b.0] *= factor;
        for v in &mut self.reals_mut(ip, 3 * n)[3 * b.0..3 * b.0 + 3] {
            *v *= factor;
        }
    }

    /// Size parameters of a geom (meaning per geom type, e.g. box half-sizes), m.
    #[must_use]
    pub fn geom_size(&self, g: GeomId) -> [f64; 3] {
        vec3(self.reals(self.raw().geom_size, 3 * self.ngeom()), g.0)
    }
    /// Inertial frame of a body: centre of mass in the body frame (m), the
    /// principal axes as a quaternion (w, x, y, z) in the body frame, and the
    /// principal moments (kg·m²).
    #[must_use]
    pub fn body_inertial(&self, b: BodyId) -> ([f64; 3], [f64; 4], [f64; 3]) {
        let n = self.nbody();
        let raw = self.raw();
        let ipos = vec3(self.reals(raw.body_ipos, 3 * n), b.0);
        let q = self.reals(raw.body_iquat, 4 * n);
        let iquat = [q[4 * b.0], q[4 * b.0 + 1], q[4 * b.0 + 2], q[4 * b.0 + 3]];
        let inertia = vec3(self.reals(raw.body_inertia, 3 * n), b.0);
        (ipos, iquat, inertia)
    }

    /// Replaces a body's mass (kg) and inertial frame (as [`Model::body_inertial`]
    /// returns it). Call [`Model::recompute_constants`] after the last edit.
    pub fn set_body_inertial(
        &mut self,
        b: BodyId,
        mass_kg: f64,
        ipos: [f64; 3],
        iquat: [f64; 4],
        inertia: [f64; 3],
    ) {
        let n = self.nbody();
        let raw = self.raw();
        let (mp, pp, qp, ip) = (
            raw.body_mass,
            raw.body_ipos,
            raw.body_iquat,
            raw.body_inertia,
        );
        self.reals_mut(mp, n)[b.0] = mass_kg;
        self.reals_mut(pp, 3 * n)[3 * b.0..3 * b.0 + 3].copy_from_slice(&ipos);
        self.reals_mut(qp, 4 * n)[4 * b.0..4 * b.0 + 4].copy_from_slice(&iquat);
        self.reals_mut(ip, 3 * n)[3 * b.0..3 * b.0 + 3].copy_from_slice(&inertia);
    }

    /// Recomputes the constants MuJoCo derives from masses and the reference
    /// pose (`mj_setConst`: subtree masses, inverse weights used to scale
    /// constraints, …). Call after editing masses, inertias or armature.
    ///
    /// # Errors
    /// [`MjError::Alloc`] if MuJoCo cannot allocate its scratch state.
    pub fn recompute_constants(&mut self) -> Result<(), MjError> {
        // SAFETY: the model is valid; the scratch data is made for it and
        // freed before returning.
        unsafe {
            let d = sys::mj_makeData(self.ptr.as_ptr());
            if d.is_null() {
                return Err(MjError::Alloc("mjData"));
            }
            sys::mj_setConst(self.ptr.as_ptr(), d);
            sys::mj_deleteData(d);
        }
        Ok(())
    }

    /// Joint spring stiffness (N/m or N·m/rad) of every joint.
    #[must_use]
    pub fn jnt_stiffness(&self) -> &[f64] {
        self.reals(self.raw().jnt_stiffness, self.njnt())
    }
    /// Joint spring stiffness, mutable.
    pub fn jnt_stiffness_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().jnt_stiffness, self.njnt());
        self.reals_mut(p, n)
    }
    /// Viscous damping of every degree of freedom (N·s/m or N·m·s/rad).
    #[must_use]
    pub fn dof_damping(&self) -> &[f64] {
        self.reals(self.raw().dof_damping, self.nv())
    }
    /// Viscous damping, mutable.
    pub fn dof_damping_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().dof_damping, self.nv());
        self.reals_mut(p, n)
    }
    /// Armature (reflected rotor inertia) of every degree of freedom, kg·m² or kg.
    #[must_use]
    pub fn dof_armature(&self) -> &[f64] {
        self.reals(self.raw().dof_armature, self.nv())
    }
    /// Armature, mutable.
    pub fn dof_armature_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().dof_armature, self.nv());
        self.reals_mut(p, n)
    }
    /// Dry friction of every degree of freedom, N or N·m.
    #[must_use]
    pub fn dof_frictionloss(&self) -> &[f64] {
        self.reals(self.raw().dof_frictionloss, self.nv())
    }
    /// Dry friction, mutable.
    pub fn dof_frictionloss_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().dof_frictionloss, self.nv());
        self.reals_mut(p, n)
    }
    /// Spring rest positions of every coordinate (`qpos_spring`).
    #[must_use]
    pub fn qpos_spring(&self) -> &[f64] {
        self.reals(self.raw().qpos_spring, self.nq())
    }
    /// Spring rest positions, mutable.
    pub fn qpos_spring_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qpos_spring, self.nq());
        self.reals_mut(p, n)
    }
    /// Friction coefficients (sliding, torsional, rolling) of every geom, flattened 3 per geom.
    #[must_use]
    pub fn geom_friction(&self) -> &[f64] {
        self.reals(self.raw().geom_friction, 3 * self.ngeom())
    }
    /// Geom friction, mutable.
    pub fn geom_friction_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().geom_friction, 3 * self.ngeom());
        self.reals_mut(p, n)
    }
    /// Actuator control range (lower, upper) in control units (N·m for motors).
    #[must_use]
    pub fn actuator_ctrlrange(&self, a: ActuatorId) -> (f64, f64) {
        let r = self.reals(self.raw().actuator_ctrlrange, 2 * self.nu());
        (r[2 * a.0], r[2 * a.0 + 1])
    }
    /// The joint an actuator drives, if its transmission is a joint
    /// (`mjTRN_JOINT`); `None` for tendon, site or body transmissions.
    #[must_use]
    pub fn actuator_joint(&self, a: ActuatorId) -> Option<JointId> {
        let raw = self.raw();
        let ty = self.ints(raw.actuator_trntype, self.nu());
        let id = self.ints(raw.actuator_trnid, 2 * self.nu());
        (ty[a.0] == 0 && id[2 * a.0] >= 0).then(|| JointId(id[2 * a.0] as usize))
    }
    /// Size of the offscreen buffer, pixels (width, height): the MJCF's
    /// `<visual><global offwidth offheight/>` (MuJoCo's default 640 × 480).
    /// An offscreen rendering cannot be larger.
    #[must_use]
    pub fn offscreen_size(&self) -> (usize, usize) {
        let g = &self.raw().vis.global;
        (g.offwidth.max(0) as usize, g.offheight.max(0) as usize)
    }
    /// Colour of every geom (`geom_rgba`), 4 per geom: red, green, blue, alpha in [0, 1].
    #[must_use]
    pub fn geom_rgba(&self) -> &[f32] {
        let n = 4 * self.ngeom();
        if n == 0 {
            return &[];
        }
        // SAFETY: geom_rgba holds 4·ngeom floats of this model.
        unsafe { std::slice::from_raw_parts(self.raw().geom_rgba, n) }
    }
    /// Geom colours, mutable (a colour changes nothing but rendering).
    pub fn geom_rgba_mut(&mut self) -> &mut [f32] {
        let n = 4 * self.ngeom();
        if n == 0 {
            return &mut [];
        }
        let p = self.raw().geom_rgba;
        // SAFETY: as `geom_rgba`; &mut self makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(p, n) }
    }
    /// Radius of each geom's bounding sphere about its frame origin
    /// (`geom_rbound`), m.
    #[must_use]
    pub fn geom_rbound(&self) -> &[f64] {
        self.reals(self.raw().geom_rbound, self.ngeom())
    }
    /// The shape of a geom as a swept sphere that contains it: the half-length
    /// of a segment along one of the geom's local axes (0, 1, 2 = x, y, z)
    /// through its frame origin, and the radius swept along it, m. Spheres,
    /// capsules, cylinders and boxes are bounded tightly; any other shape by
    /// its bounding sphere (`geom_rbound`, half-length 0).
    #[must_use]
    pub fn geom_swept_sphere(&self, g: GeomId) -> (usize, f64, f64) {
        let t = self.ints(self.raw().geom_type, self.ngeom())[g.0];
        let s = self.geom_size(g);
        match t as u32 {
            x if x == compat::geom::mjGEOM_SPHERE => (2, 0.0, s[0]),
            x if x == compat::geom::mjGEOM_CAPSULE => (2, s[1], s[0]),
            // a cylinder lies inside the capsule of its radius and half-height
            x if x == compat::geom::mjGEOM_CYLINDER => (2, s[1], s[0]),
            x if x == compat::geom::mjGEOM_BOX => {
                let axis = (0..3).max_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap_or(2);
                let r2: f64 = (0..3).filter(|&k| k != axis).map(|k| s[k] * s[k]).sum();
                (axis, s[axis], r2.sqrt())
            }
            _ => (2, 0.0, self.geom_rbound()[g.0]),
        }
    }
    /// Whether a geom is a cylinder.
    #[must_use]
    pub fn geom_is_cylinder(&self, g: GeomId) -> bool {
        self.ints(self.raw().geom_type, self.ngeom())[g.0] as u32 == compat::geom::mjGEOM_CYLINDER
    }
    /// Whether a geom is a box.
    #[must_use]
    pub fn geom_is_box(&self, g: GeomId) -> bool {
        self.ints(self.raw().geom_type, self.ngeom())[g.0] as u32 == compat::geom::mjGEOM_BOX
    }
    /// Contact type bits of every geom (`geom_contype`).
    #[must_use]
    pub fn geom_contype(&self) -> &[i32] {
        self.ints(self.raw().geom_contype, self.ngeom())
    }
    /// Contact affinity bits of every geom (`geom_conaffinity`).
    #[must_use]
    pub fn geom_conaffinity(&self) -> &[i32] {
        self.ints(self.raw().geom_conaffinity, self.ngeom())
    }
    /// Sets a geom's contact type and affinity bits (0 and 0: it collides
    /// with nothing). A runtime parameter: a `Data` of this model sees the
    /// change at its next collision pass.
    pub fn set_geom_contact_bits(&mut self, g: GeomId, contype: i32, conaffinity: i32) {
        let n = self.ngeom();
        let raw = self.raw();
        let (tp, ap) = (raw.geom_contype, raw.geom_conaffinity);
        self.ints_mut(tp, n)[g.0] = contype;
        self.ints_mut(ap, n)[g.0] = conaffinity;
    }
    /// Number of explicit contact pairs (`<contact><pair>`).
    #[must_use]
    pub fn npair(&self) -> usize {
        self.raw().npair as usize
    }
    /// Number of actuator activations (`na`).
    #[must_use]
    pub fn na(&self) -> usize {
        self.raw().na as usize
    }
    /// Number of sensor values (`nsensordata`).
    #[must_use]
    pub fn nsensordata(&self) -> usize {
        self.raw().nsensordata as usize
    }
    /// Whether collision detection is switched off (`mjDSBL_CONTACT`).
    #[must_use]
    pub fn contacts_disabled(&self) -> bool {
        self.raw().opt.disableflags & compat::disable::mjDSBL_CONTACT as i32 != 0
    }
    /// Switches collision detection off or on (`mjDSBL_CONTACT`): no
    /// contacts are sought at all while it is off.
    pub fn set_contacts_disabled(&mut self, off: bool) {
        let bit = compat::disable::mjDSBL_CONTACT as i32;
        // SAFETY: the disable flags are a plain runtime option.
        let opt = &mut unsafe { self.raw_mut() }.opt;
        if off {
            opt.disableflags |= bit;
        } else {
            opt.disableflags &= !bit;
        }
    }
    /// Whether MuJoCo's sensors are switched off (`mjDSBL_SENSOR`).
    #[must_use]
    pub fn sensors_disabled(&self) -> bool {
        self.raw().opt.disableflags & compat::disable::mjDSBL_SENSOR as i32 != 0
    }
    /// Switches MuJoCo's sensors off or on (`mjDSBL_SENSOR`): while off,
    /// `mj_sensorPos`, `mj_sensorVel` and `mj_sensorAcc` return at once and
    /// `sensordata` keeps its last values. Nothing else in a step reads the
    /// flag.
    pub fn set_sensors_disabled(&mut self, off: bool) {
        let bit = compat::disable::mjDSBL_SENSOR as i32;
        // SAFETY: the disable flags are a plain runtime option.
        let opt = &mut unsafe { self.raw_mut() }.opt;
        if off {
            opt.disableflags |= bit;
        } else {
            opt.disableflags &= !bit;
        }
    }
    /// Whether the engine's own sleeping is on (`mjENBL_SLEEP`): resting
    /// kinematic trees leave the pipeline until something wakes them.
    /// Always `false` on an engine without it ([`crate::Engine::native_sleep`]).
    #[must_use]
    pub fn native_sleep(&self) -> bool {
        compat::sleep_enable_bit().is_some_and(|bit| self.raw().opt.enableflags & bit != 0)
    }
    /// Switches the engine's own sleeping on or off (`mjENBL_SLEEP`, MuJoCo
    /// 4.x; the MJCF's `<option><flag sleep="enable"/>` does the same). A
    /// runtime option: a `Data` of this model sees it at its next step.
    ///
    /// # Errors
    /// [`MjError::Unsupported`] when switching it on with an engine that has
    /// no sleeping (MuJoCo 2.2); switching it off always succeeds.
    pub fn set_native_sleep(&mut self, on: bool) -> Result<(), MjError> {
        let Some(bit) = compat::sleep_enable_bit() else {
            return if on {
                Err(MjError::Unsupported {
                    feature: "native sleeping",
                    engine: crate::engine::library_version(),
                })
            } else {
                Ok(())
            };
        };
        // SAFETY: the enable flags are a plain runtime option.
        let opt = &mut unsafe { self.raw_mut() }.opt;
        if on {
            opt.enableflags |= bit;
        } else {
            opt.enableflags &= !bit;
        }
        Ok(())
    }
    /// A keyframe's `qpos`.
    #[must_use]
    pub fn key_qpos(&self, k: KeyId) -> &[f64] {
        let nq = self.nq();
        &self.reals(self.raw().key_qpos, nq * self.nkey())[nq * k.0..nq * (k.0 + 1)]
    }

    pub(crate) fn reals(&self, p: *mut f64, len: usize) -> &[f64] {
        if len == 0 {
            return &[];
        }
        // SAFETY: p is one of this model's arrays and len its element count
        // derived from the model's own size fields.
        unsafe { std::slice::from_raw_parts(p, len) }
    }
    fn reals_mut(&mut self, p: *mut f64, len: usize) -> &mut [f64] {
        if len == 0 {
            return &mut [];
        }
        // SAFETY: as `reals`; &mut self makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(p, len) }
    }
    fn ints_mut(&mut self, p: *mut i32, len: usize) -> &mut [i32] {
        if len == 0 {
            return &mut [];
        }
        // SAFETY: as `ints`; &mut self makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(p, len) }
    }
    pub(crate) fn ints(&self, p: *mut i32, len: usize) -> &[i32] {
        if len == 0 {
            return &[];
        }
        // SAFETY: p is one of this model's int arrays of len elements.
        unsafe { std::slice::from_raw_parts(p, len) }
    }
}

fn vec3(v: &[f64], i: usize) -> [f64; 3] {
    [v[3 * i], v[3 * i + 1], v[3 * i + 2]]
}

/// A MuJoCo virtual file system holding one file, freed on drop.
struct Vfs(Box<sys::mjVFS>);

impl Vfs {
    fn with_file(name: &CStr, bytes: &[u8]) -> Result<Self, MjError> {
        // SAFETY: mjVFS is plain old data (ints, chars, pointers); all-zero is a
        // valid value, and mj_defaultVFS initialises it next.
        let mut vfs: Box<sys::mjVFS> = unsafe { Box::new(std::mem::zeroed()) };
        // SAFETY: vfs points to a live mjVFS.
        unsafe { sys::mj_defaultVFS(vfs.as_mut()) };
        let mut vfs = Vfs(vfs);
        compat::vfs_add(&mut vfs.0, name, bytes)?;
        Ok(vfs)
    }

    fn as_ptr(&self) -> *const sys::mjVFS {
        &*self.0
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: frees the VFS's files and its internal memory, once.
        unsafe { sys::mj_deleteVFS(self.0.as_mut()) }
    }
}
