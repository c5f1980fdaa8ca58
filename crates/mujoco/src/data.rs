//! [`Data`]: the simulation state (`mjData`) of one run, tied to its model by
//! an `Arc`.

use std::ptr::NonNull;
use std::sync::Arc;

use crate::error::MjError;
use crate::model::{BodyId, GeomId, JointId, KeyId, Model, SensorId, SiteId};
use crate::{compat, sys};

/// One contact of the current state, copied out of `mjData.contact`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Index of this contact in `mjData.contact`, for [`Data::contact_force`].
    pub index: usize,
    /// Signed distance between the geoms, m (negative: penetration).
    pub dist: f64,
    /// Contact point in the world frame, m (midway between the surfaces).
    pub pos: [f64; 3],
    /// Contact frame in the world frame, row-major: row 0 is the normal,
    /// pointing from `geom1` to `geom2`; rows 1–2 span the tangent plane.
    pub frame: [f64; 9],
    /// First geom.
    pub geom1: GeomId,
    /// Second geom.
    pub geom2: GeomId,
}

/// MuJoCo's warning counters (`mjData.warning`), one per kind of
/// [`WARNING_NAMES`]. The kinds are MuJoCo 2.2's eight on every engine; a
/// kind the linked engine does not count (4.x has no "too many visual
/// geoms") stays zero.
pub type WarningCounts = [i32; WARNING_NAMES.len()];

/// Names of the warning kinds, in counter order (MuJoCo 2.2's `mjtWarning`).
pub const WARNING_NAMES: [&str; 8] = [
    "inertia matrix too close to singular",
    "too many contacts in contact list",
    "too many constraints",
    "too many visual geoms",
    "NaN, Inf or huge value in qpos",
    "NaN, Inf or huge value in qvel",
    "NaN, Inf or huge value in qacc",
    "NaN, Inf or huge value in ctrl",
];

/// The mutable state of one simulation, owning an `Arc` of its model.
pub struct Data {
    ptr: NonNull<sys::mjData>,
    model: Arc<Model>,
}

// SAFETY: an mjData is a heap block owned by this value and only reached
// through &self/&mut self; its model is kept alive and is Sync.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: the pointer came from mj_makeData and is freed once.
        unsafe { sys::mj_deleteData(self.ptr.as_ptr()) }
    }
}

macro_rules! real_slices {
    ($($(#[$doc:meta])* $get:ident, $get_mut:ident, $field:ident, |$m:ident| $len:expr;)*) => {
        $(
            $(#[$doc])*
            #[must_use]
            pub fn $get(&self) -> &[f64] {
                let $m = self.model.as_ref();
                let len = $len;
                self.reals(self.raw().$field, len)
            }
            $(#[$doc])*
            ///
            /// Mutable view.
            pub fn $get_mut(&mut self) -> &mut [f64] {
                let $m = self.model.as_ref();
                let len = $len;
                let p = self.raw().$field;
                self.reals_mut(p, len)
            }
        )*
    };
}

impl Data {
    /// Allocates a state for `model` (`mj_makeData`), at the model's reference
    /// configuration.
    ///
    /// # Errors
    /// [`MjError::Alloc`] if MuJoCo cannot allocate.
    pub fn new(model: Arc<Model>) -> Result<Self, MjError> {
        // SAFETY: the model is valid for the call and outlives the data (Arc).
        let ptr = unsafe { sys::mj_makeData(model.as_ptr()) };
        let ptr = NonNull::new(ptr).ok_or(MjError::Alloc("mjData"))?;
        Ok(Data { ptr, model })
    }

    /// Makes this state a copy of `src` (`mj_copyData`): time, positions,
    /// velocities, controls, applied forces, contacts and every derived
    /// quantity. `src` is only read, so a copy can be rendered or
    /// recomputed without touching the simulation it came from.
    ///
    /// # Panics
    /// If the two states belong to models of different sizes.
    pub fn copy_from(&mut self, src: &Data) {
        let (a, b) = (self.model.raw(), src.model.raw());
        assert!(
            a.nq == b.nq
                && a.nv == b.nv
                && a.nbody == b.nbody
                && a.ngeom == b.ngeom
                && compat::data_sizes(a) == compat::data_sizes(b),
            "Data::copy_from needs states of models of the same sizes"
        );
        // SAFETY: both states are valid, sized alike (checked above), and
        // distinct (&mut self and &src cannot alias).
        unsafe { sys::mj_copyData(self.ptr.as_ptr(), self.m(), src.ptr.as_ptr()) };
    }

    /// The raw state pointer, for MuJoCo calls this wrapper does not expose
    /// (the visualiser's `mjv_updateScene`). Using it is `unsafe`; `&mut self`
    /// makes it exclusive for as long as the borrow lasts.
    pub fn as_mut_ptr(&mut self) -> *mut sys::mjData {
        self.ptr.as_ptr()
    }

    /// The model this state belongs to.
    #[must_use]
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The raw state, for reading fields this wrapper does not expose.
    #[must_use]
    pub fn raw(&self) -> &sys::mjData {
        // SAFETY: the pointer is valid and owned for self's lifetime.
        unsafe { self.ptr.as_ref() }
    }

    fn m(&self) -> *const sys::mjModel {
        self.model.as_ptr()
    }

    /// Simulation time, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    /// Sets the simulation time, s.
    pub fn set_time(&mut self, t_s: f64) {
        // SAFETY: the time is a plain state value.
        unsafe { self.ptr.as_mut() }.time = t_s;
    }

    /// The model, mutable, if this state is its only owner (no other `Arc`
    /// refers to it): runtime parameters (contact bits, option flags) may be
    /// changed between steps.
    pub fn model_mut(&mut self) -> Option<&mut Model> {
        Arc::get_mut(&mut self.model)
    }

    /// Accumulated duration of one of MuJoCo's internal timers since the
    /// last [`Data::reset_timers`], µs (zero unless [`crate::profile::enable`]
    /// was called, or if the engine has no such timer), and how many times
    /// it ran.
    #[must_use]
    pub fn timer(&self, t: crate::profile::Timer) -> (f64, i32) {
        match compat::timer_index(t) {
            Some(i) => {
                let s = &self.raw().timer[i];
                (s.duration, s.number)
            }
            None => (0.0, 0),
        }
    }

    /// Sets every internal timer back to zero.
    pub fn reset_timers(&mut self) {
        // SAFETY: the timers are plain statistics of this state.
        for t in &mut unsafe { self.ptr.as_mut() }.timer {
            t.duration = 0.0;
            t.number = 0;
        }
    }

    /// How many kinematic trees (the bodies under one child of the world,
    /// with their joints) the engine kept awake at the last step; `None` on
    /// an engine without sleeping ([`crate::Engine::native_sleep`]).
    #[must_use]
    pub fn awake_trees(&self) -> Option<usize> {
        compat::awake_trees(self.raw())
    }

    /// Position of a joint's anchor in the world frame (`xanchor`), m.
    #[must_use]
    pub fn xanchor(&self, j: JointId) -> [f64; 3] {
        let v = self.reals(self.raw().xanchor, 3 * self.model.njnt());
        [v[3 * j.0], v[3 * j.0 + 1], v[3 * j.0 + 2]]
    }

    /// Advances one physics step (`mj_step`).
    pub fn step(&mut self) {
        // SAFETY: model and data are valid and belong together.
        unsafe { sys::mj_step(self.m(), self.ptr.as_ptr()) }
    }
    /// First half of a step (`mj_step1`): positions, velocities and sensors
    /// that do not depend on the control. Set the control, then call [`Data::step2`].
    pub fn step1(&mut self) {
        // SAFETY: as `step`.
        unsafe { sys::mj_step1(self.m(), self.ptr.as_ptr()) }
    }
    /// Second half of a step (`mj_step2`): actuation, acceleration, integration.
    pub fn step2(&mut self) {
        // SAFETY: as `step`.
        unsafe { sys::mj_step2(self.m(), self.ptr.as_ptr()) }
    }
    /// [`Data::step2`] without the acceleration-stage sensors
    /// (`mj_sensorAcc`, which for force, torque and accelerometer sensors
    /// also runs `mj_rnePostConstraint`): for a physics step whose sensor
    /// readings nobody reads before the next step overwrites them. The
    /// state it integrates is the same bit for bit (the sensors feed nothing
    /// back); `sensordata` keeps its previous values, and `cacc`,
    /// `cfrc_int` and `cfrc_ext` are left stale.
    ///
    /// The sensors are switched off on the model for the call
    /// ([`Model::set_sensors_disabled`]), so this needs the state to be
    /// its model's only owner ([`Data::model_mut`]); on a shared model it
    /// is the full [`Data::step2`]. Returns whether the sensors were skipped.
    pub fn step2_unsensed(&mut self) -> bool {
        let Some(m) = self.model_mut() else {
            self.step2();
            return false;
        };
        if m.sensors_disabled() {
            self.step2();
            return true;
        }
        m.set_sensors_disabled(true);
        self.step2();
        if let Some(m) = self.model_mut() {
            m.set_sensors_disabled(false);
        }
        true
    }
    /// Full forward dynamics without integration (`mj_forward`).
    pub fn forward(&mut self) {
        // SAFETY: as `step`.
        unsafe { sys::mj_forward(self.m(), self.ptr.as_ptr()) }
    }
    /// Forward kinematics only (`mj_kinematics`): body, geom and site poses.
    pub fn kinematics(&mut self) {
        // SAFETY: as `step`.
        unsafe { sys::mj_kinematics(self.m(), self.ptr.as_ptr()) }
    }
    /// Centre-of-mass quantities (`mj_comPos`): subtree centres of mass and
    /// motion axes, which Jacobians need. Call after [`Data::kinematics`].
    pub fn com_pos(&mut self) {
        // SAFETY: as `step`.
        unsafe { sys::mj_comPos(self.m(), self.ptr.as_ptr()) }
    }
    /// Computes the constraint-dependent body accelerations and interaction
    /// forces (`mj_rnePostConstraint`), which fill `cacc`, `cfrc_int`, `cfrc_ext`.
    pub fn rne_post_constraint(&mut self) {
        // SAFETY: as `step`.
        unsafe { sys::mj_rnePostConstraint(self.m(), self.ptr.as_ptr()) }
    }
    /// Resets to the model's reference configuration (`mj_resetData`).
    pub fn reset(&mut self) {
        // SAFETY: as `step`.
        unsafe { sys::mj_resetData(self.m(), self.ptr.as_ptr()) }
    }
    /// Resets to a keyframe (`mj_resetDataKeyframe`).
    pub fn reset_keyframe(&mut self, key: KeyId) {
        // SAFETY: as `step`; KeyId came from this model's name lookup.
        unsafe { sys::mj_resetDataKeyframe(self.m(), self.ptr.as_ptr(), key.0 as i32) }
    }

    real_slices! {
        /// Generalized positions (`qpos`, nq).
        qpos, qpos_mut, qpos, |m| m.nq();
        /// Generalized velocities (`qvel`, nv).
        qvel, qvel_mut, qvel, |m| m.nv();
        /// Generalized accelerations of the last step (`qacc`, nv).
        qacc, qacc_mut, qacc, |m| m.nv();
        /// Actuator controls (`ctrl`, nu); N·m for the motor actuators of implab's robots.
        ctrl, ctrl_mut, ctrl, |m| m.nu();
        /// Generalized forces applied by the user (`qfrc_applied`, nv).
        qfrc_applied, qfrc_applied_mut, qfrc_applied, |m| m.nv();
        /// Cartesian wrenches applied to bodies, world frame, at the body's
        /// centre of mass: 6 per body, force then torque (`xfrc_applied`).
        xfrc_applied, xfrc_applied_mut, xfrc_applied, |m| 6 * m.nbody();
        /// Bias forces: Coriolis, centrifugal and gravity (`qfrc_bias`, nv).
        qfrc_bias, qfrc_bias_mut, qfrc_bias, |m| m.nv();
        /// Actuator forces in joint space (`qfrc_actuator`, nv).
        qfrc_actuator, qfrc_actuator_mut, qfrc_actuator, |m| m.nv();
        /// Constraint forces in joint space (`qfrc_constraint`, nv).
        qfrc_constraint, qfrc_constraint_mut, qfrc_constraint, |m| m.nv();
        /// Sensor outputs (`sensordata`).
        sensordata, sensordata_mut, sensordata, |m| m.raw().nsensordata as usize;
        /// Accelerations the constraint solver starts from (`qacc_warmstart`, nv).
        qacc_warmstart, qacc_warmstart_mut, qacc_warmstart, |m| m.nv();
        /// Actuator activations (`act`, na).
        act, act_mut, act, |m| m.na();
    }

    /// The values of one sensor.
    #[must_use]
    pub fn sensor(&self, s: SensorId) -> &[f64] {
        let (adr, dim) = self.model.sensor_span(s);
        &self.sensordata()[adr..adr + dim]
    }

    /// Position of a site in the world frame, m.
    #[must_use]
    pub fn site_xpos(&self, s: SiteId) -> [f64; 3] {
        let v = self.reals(self.raw().site_xpos, 3 * self.model.nsite());
        [v[3 * s.0], v[3 * s.0 + 1], v[3 * s.0 + 2]]
    }
    /// Orientation of a site in the world frame, row-major 3×3 rotation.
    #[must_use]
    pub fn site_xmat(&self, s: SiteId) -> [f64; 9] {
        let v = self.reals(self.raw().site_xmat, 9 * self.model.nsite());
        v[9 * s.0..9 * s.0 + 9].try_into().expect("9 values")
    }
    /// Position of a body frame in the world frame, m.
    #[must_use]
    pub fn xpos(&self, b: BodyId) -> [f64; 3] {
        let v = self.reals(self.raw().xpos, 3 * self.model.nbody());
        [v[3 * b.0], v[3 * b.0 + 1], v[3 * b.0 + 2]]
    }
    /// Orientation of a body frame in the world frame, row-major 3×3 rotation.
    #[must_use]
    pub fn xmat(&self, b: BodyId) -> [f64; 9] {
        let v = self.reals(self.raw().xmat, 9 * self.model.nbody());
        v[9 * b.0..9 * b.0 + 9].try_into().expect("9 values")
    }

    /// Position of a geom in the world frame, m.
    #[must_use]
    pub fn geom_xpos(&self, g: GeomId) -> [f64; 3] {
        let v = self.reals(self.raw().geom_xpos, 3 * self.model.ngeom());
        [v[3 * g.0], v[3 * g.0 + 1], v[3 * g.0 + 2]]
    }
    /// Orientation of a geom in the world frame, row-major 3×3 rotation.
    #[must_use]
    pub fn geom_xmat(&self, g: GeomId) -> [f64; 9] {
        let v = self.reals(self.raw().geom_xmat, 9 * self.model.ngeom());
        v[9 * g.0..9 * g.0 + 9].try_into().expect("9 values")
    }

    /// Centre of mass of a body in the world frame, m.
    #[must_use]
    pub fn xipos(&self, b: BodyId) -> [f64; 3] {
        let v = self.reals(self.raw().xipos, 3 * self.model.nbody());
        [v[3 * b.0], v[3 * b.0 + 1], v[3 * b.0 + 2]]
    }

    /// Linear and angular velocity of a site, world frame (`mj_objectVelocity`):
    /// `[ω (rad/s); v (m/s)]` as MuJoCo orders it.
    #[must_use]
    pub fn site_velocity(&self, s: SiteId) -> [f64; 6] {
        self.object_velocity(compat::obj::mjOBJ_SITE, s.0)
    }

    /// Linear and angular velocity of a geom's frame origin, world frame
    /// (`mj_objectVelocity`): `[ω (rad/s); v (m/s)]` as MuJoCo orders it.
    #[must_use]
    pub fn geom_velocity(&self, g: GeomId) -> [f64; 6] {
        self.object_velocity(compat::obj::mjOBJ_GEOM, g.0)
    }

    fn object_velocity(&self, obj: compat::obj::Type, id: usize) -> [f64; 6] {
        let mut res = [0.0; 6];
        // SAFETY: the id is valid for this model and kind; res holds 6 values.
        unsafe {
            sys::mj_objectVelocity(
                self.m(),
                self.ptr.as_ptr(),
                obj as i32,
                id as i32,
                res.as_mut_ptr(),
                0,
            )
        };
        res
    }

    /// Site Jacobians (`mj_jacSite`): translational `jacp` and rotational `jacr`,
    /// each 3×nv row-major, world frame. Call after kinematics.
    ///
    /// # Panics
    /// If a buffer does not hold exactly 3·nv values.
    pub fn jac_site(&self, s: SiteId, jacp: &mut [f64], jacr: &mut [f64]) {
        let n = 3 * self.model.nv();
        assert_eq!(jacp.len(), n, "jacp must hold 3·nv values");
        assert_eq!(jacr.len(), n, "jacr must hold 3·nv values");
        // SAFETY: both buffers hold 3·nv values; the site id is valid.
        unsafe {
            sys::mj_jacSite(
                self.m(),
                self.ptr.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                s.0 as i32,
            )
        }
    }

    /// Number of active contacts.
    #[must_use]
    pub fn ncon(&self) -> usize {
        self.raw().ncon as usize
    }

    /// The active contacts.
    pub fn contacts(&self) -> impl Iterator<Item = Contact> + '_ {
        let n = self.ncon();
        let all: &[sys::mjContact] = if n == 0 {
            &[]
        } else {
            // SAFETY: `contact` holds at least ncon initialised entries.
            unsafe { std::slice::from_raw_parts(self.raw().contact, n) }
        };
        all.iter().enumerate().map(|(index, c)| Contact {
            index,
            dist: c.dist,
            pos: c.pos,
            frame: c.frame,
            geom1: GeomId(c.geom1 as usize),
            geom2: GeomId(c.geom2 as usize),
        })
    }

    /// The force of one contact in its contact frame (`mj_contactForce`):
    /// `[normal, tangent 1, tangent 2, torsional, rolling 1, rolling 2]`, N and
    /// N·m. The force acts on `geom2` along the frame axes and on `geom1` with
    /// the opposite sign.
    ///
    /// # Panics
    /// If `index` is not below [`Data::ncon`].
    #[must_use]
    pub fn contact_force(&self, index: usize) -> [f64; 6] {
        assert!(index < self.ncon(), "contact index {index} out of range");
        let mut res = [0.0; 6];
        // SAFETY: index < ncon; res holds 6 values.
        unsafe { sys::mj_contactForce(self.m(), self.raw(), index as i32, res.as_mut_ptr()) };
        res
    }

    /// MuJoCo's warning counters.
    #[must_use]
    pub fn warning_counts(&self) -> WarningCounts {
        let mut out = [0; WARNING_NAMES.len()];
        let counters = &self.raw().warning;
        for (o, slot) in out.iter_mut().zip(compat::WARNING_SLOTS) {
            if let Some(i) = slot {
                *o = counters[i as usize].number;
            }
        }
        out
    }

    /// Checks that `qpos`, `qvel` and `qacc` are finite.
    ///
    /// # Errors
    /// The name of the first non-finite array.
    pub fn check_finite(&self) -> Result<(), &'static str> {
        for (name, v) in [
            ("qpos", self.qpos()),
            ("qvel", self.qvel()),
            ("qacc", self.qacc()),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(name);
            }
        }
        Ok(())
    }

    /// Writes the joint-space inertia matrix `M(q)` (dense nv×nv, row-major,
    /// from the last forward pass, `mj_fullM`) into `out`, resized to nv²
    /// (it allocates only when `out` must grow).
    pub fn full_inertia_into(&self, out: &mut Vec<f64>) {
        let nv = self.model.nv();
        out.resize(nv * nv, 0.0);
        if nv == 0 {
            return;
        }
        // SAFETY: out holds nv² values; model and state belong together.
        unsafe { compat::full_inertia(self.m(), self.ptr.as_ptr(), out.as_mut_ptr()) };
    }

    pub(crate) fn reals(&self, p: *mut f64, len: usize) -> &[f64] {
        if len == 0 {
            return &[];
        }
        // SAFETY: p is one of this state's arrays, len its size from the model.
        unsafe { std::slice::from_raw_parts(p, len) }
    }
    fn reals_mut(&mut self, p: *mut f64, len: usize) -> &mut [f64] {
        if len == 0 {
            return &mut [];
        }
        // SAFETY: as `reals`; &mut self makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(p, len) }
    }
}

/// Sum of `counts` (the total number of warnings raised).
#[must_use]
pub fn total_warnings(counts: &WarningCounts) -> i64 {
    counts.iter().map(|&c| i64::from(c)).sum()
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data").field("time", &self.time()).finish()
    }
}
