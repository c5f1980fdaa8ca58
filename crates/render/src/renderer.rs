//! [`Renderer`]: MuJoCo's `mjv_`/`mjr_` renderer on a headless context,
//! drawing a copy of a simulation state into an offscreen buffer.
//!
//! Per frame: the simulation's state is copied into the renderer's own
//! `mjData` (`mj_copyData`) and recomputed there (`mj_forward`, with its
//! warnings kept away from the run), so rendering never writes to the
//! simulation; then `mjv_updateScene`, `mjr_render`, an optional overlay
//! (`mjr_overlay`) and `mjr_readPixels` (rows bottom-up, flipped here).

use std::ffi::CString;
use std::sync::Arc;

use implab_mujoco::{compat, handlers, sys, BodyId, CameraId, Data, Model};

use crate::egl::GlContext;
use crate::error::RenderError;
use crate::frame::Frame;

/// Where the camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// A free camera orbiting a point (MuJoCo's `mjCAMERA_FREE`).
    Free {
        /// The point looked at, world frame, m.
        lookat_m: [f64; 3],
        /// Distance from the point, m.
        distance_m: f64,
        /// Azimuth about the world z axis, deg.
        azimuth_deg: f64,
        /// Elevation, deg (negative: looking down).
        elevation_deg: f64,
    },
    /// A free camera whose look-at point follows a body's subtree centre of
    /// mass (MuJoCo's `mjCAMERA_TRACKING`).
    Tracking {
        /// The body followed.
        body: BodyId,
        /// Distance from the point, m.
        distance_m: f64,
        /// Azimuth, deg.
        azimuth_deg: f64,
        /// Elevation, deg.
        elevation_deg: f64,
    },
    /// A camera defined in the MJCF (`<camera>`), `mjCAMERA_FIXED`.
    Fixed(CameraId),
}

/// What fills the pixels where no geometry is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Background {
    /// The model's skybox and haze.
    #[default]
    Scene,
    /// Opaque white, without the floor (for papers).
    White,
    /// Fully transparent (alpha 0; PNG only), without the floor.
    Transparent,
}

/// Settings of a renderer.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Image width, px (at most the model's `offwidth`).
    pub width: usize,
    /// Image height, px (at most the model's `offheight`).
    pub height: usize,
    /// Background.
    pub background: Background,
    /// Draw MuJoCo's contact points (`mjVIS_CONTACTPOINT`).
    pub contact_points: bool,
    /// Draw MuJoCo's contact forces (`mjVIS_CONTACTFORCE`), scaled by the
    /// model's `<visual><map force/>` (m/N).
    pub contact_forces: bool,
    /// Draw the forces applied to bodies through `xfrc_applied` (implab's
    /// table surface force on the tool pad) as arrows at the body's centre of
    /// mass, with the contact-force scale and colour.
    pub applied_forces: bool,
    /// Which geom groups 0–5 are drawn (MuJoCo's default: 0, 1, 2).
    pub geom_groups: [bool; 6],
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 640,
            height: 480,
            background: Background::Scene,
            contact_points: false,
            contact_forces: false,
            applied_forces: false,
            geom_groups: [true, true, true, false, false, false],
        }
    }
}

/// Largest number of geoms a scene holds (model geoms plus decorations).
const MAX_GEOMS: i32 = 2000;

/// MuJoCo's renderer for one model on a headless OpenGL context. Owns the
/// context, the scene (`mjvScene`), the renderer state (`mjrContext`) and a
/// scratch `mjData`; all are freed on drop. Not `Send` (its OpenGL context
/// is current on the thread that made it).
pub struct Renderer {
    model: Arc<Model>,
    scratch: Data,
    opt: Box<sys::mjvOption>,
    pert: Box<sys::mjvPerturb>,
    cam: Box<sys::mjvCamera>,
    scene: Box<sys::mjvScene>,
    con: Box<sys::mjrContext>,
    options: RenderOptions,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    // dropped last, after the MuJoCo resources above are freed in Drop
    gl: GlContext,
}

/// A zeroed MuJoCo plain-data struct, to be filled by its `mjv_default*`.
fn zeroed<T>() -> Box<T> {
    // SAFETY: only used for MuJoCo's C structs of numbers, arrays and
    // pointers, for which all-zero bytes are a valid (empty) value.
    Box::new(unsafe { std::mem::zeroed() })
}

/// Runs a MuJoCo renderer call, turning a MuJoCo fatal error (a panic from
/// implab's handler) into [`RenderError::MuJoCo`].
fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, RenderError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        let why = p
            .downcast_ref::<handlers::MjFatal>()
            .map(|f| f.0.clone())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "unknown error".into());
        RenderError::MuJoCo(why)
    })
}

impl Renderer {
    /// A renderer for `model` at the size of `options`.
    ///
    /// # Errors
    /// [`RenderError::NoGl`] when no OpenGL context can be made (naming the
    /// Debian packages), [`RenderError::TooLarge`] when the size exceeds the
    /// model's offscreen buffer, [`RenderError::MuJoCo`] if MuJoCo's renderer
    /// cannot start.
    pub fn new(model: Arc<Model>, options: RenderOptions) -> Result<Self, RenderError> {
        let (w, h) = (options.width, options.height);
        if w == 0 || h == 0 {
            return Err(RenderError::Empty {
                width: w,
                height: h,
            });
        }
        let (off_w, off_h) = model.offscreen_size();
        if w > off_w || h > off_h {
            return Err(RenderError::TooLarge {
                width: w,
                height: h,
                off_width: off_w,
                off_height: off_h,
            });
        }
        let gl = GlContext::new()?;
        let scratch = Data::new(model.clone())?;
        let m: *const sys::mjModel = model.raw();
        let mut opt = zeroed::<sys::mjvOption>();
        let mut pert = zeroed::<sys::mjvPerturb>();
        let mut cam = zeroed::<sys::mjvCamera>();
        let mut scene = zeroed::<sys::mjvScene>();
        let mut con = zeroed::<sys::mjrContext>();
        let font = if h >= 720 {
            sys::mjtFontScale_::mjFONTSCALE_200
        } else if h >= 480 {
            sys::mjtFontScale_::mjFONTSCALE_150
        } else {
            sys::mjtFontScale_::mjFONTSCALE_100
        };
        // SAFETY: each default function fills the struct it is given; the
        // model is valid; the GL context is current on this thread, which
        // mjr_makeContext needs.
        guarded(|| unsafe {
            sys::mjv_defaultOption(&mut *opt);
            sys::mjv_defaultPerturb(&mut *pert);
            sys::mjv_defaultCamera(&mut *cam);
            sys::mjv_defaultScene(&mut *scene);
            sys::mjr_defaultContext(&mut *con);
            sys::mjv_makeScene(m, &mut *scene, MAX_GEOMS);
            sys::mjr_makeContext(m, &mut *con, font as i32);
            sys::mjr_setBuffer(sys::mjtFramebuffer_::mjFB_OFFSCREEN as i32, &mut *con);
        })?;
        let mut r = Renderer {
            model,
            scratch,
            opt,
            pert,
            cam,
            scene,
            con,
            rgb: vec![0; 3 * w * h],
            depth: vec![0.0; w * h],
            options,
            gl,
        };
        if r.con.currentBuffer != sys::mjtFramebuffer_::mjFB_OFFSCREEN as i32 || r.con.offFBO == 0 {
            return Err(RenderError::MuJoCo(
                "the OpenGL context offers no offscreen framebuffer".into(),
            ));
        }
        let flags = &mut r.opt.flags;
        flags[sys::mjtVisFlag_::mjVIS_CONTACTPOINT as usize] = u8::from(r.options.contact_points);
        flags[sys::mjtVisFlag_::mjVIS_CONTACTFORCE as usize] = u8::from(r.options.contact_forces);
        for (g, &on) in r.opt.geomgroup.iter_mut().zip(&r.options.geom_groups) {
            *g = u8::from(on);
        }
        if r.options.background != Background::Scene {
            r.scene.flags[sys::mjtRndFlag_::mjRND_SKYBOX as usize] = 0;
            r.scene.flags[sys::mjtRndFlag_::mjRND_HAZE as usize] = 0;
        }
        Ok(r)
    }

    /// The options this renderer was made with.
    #[must_use]
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// The EGL vendor of the context (e.g. "Mesa Project").
    #[must_use]
    pub fn gl_vendor(&self) -> &str {
        self.gl.vendor()
    }

    /// Renders `state` (only read: it is copied first) from `camera`, with
    /// an optional overlay: two columns of text in the top-left corner
    /// (labels and values, lines separated by `\n`).
    ///
    /// # Errors
    /// [`RenderError::ModelMismatch`] if `state` belongs to a model of other
    /// sizes; [`RenderError::MuJoCo`] on a MuJoCo fatal error.
    pub fn render(
        &mut self,
        state: &Data,
        camera: &Camera,
        overlay: Option<(&str, &str)>,
    ) -> Result<Frame, RenderError> {
        let (a, b) = (state.model().raw(), self.model.raw());
        if (a.nq, a.nv, a.nbody, a.ngeom, a.nbuffer) != (b.nq, b.nv, b.nbody, b.ngeom, b.nbuffer) {
            return Err(RenderError::ModelMismatch);
        }
        self.gl.make_current()?;
        self.scratch.copy_from(state);
        // contact forces and body poses of the copy, consistent with its state;
        // any warning of this recomputation belongs to the copy, not the run
        let scratch = &mut self.scratch;
        guarded(|| handlers::without_warnings(|| scratch.forward()))?;
        self.set_camera(camera);
        let m: *const sys::mjModel = self.model.raw();
        let d = self.scratch.as_mut_ptr();
        let (w, h) = (self.options.width, self.options.height);
        let viewport = || sys::mjrRect {
            left: 0,
            bottom: 0,
            width: w as i32,
            height: h as i32,
        };
        let overlay = overlay
            .map(|(l, r)| {
                Ok::<_, RenderError>((
                    CString::new(l).map_err(|_| RenderError::MuJoCo("NUL in overlay".into()))?,
                    CString::new(r).map_err(|_| RenderError::MuJoCo("NUL in overlay".into()))?,
                ))
            })
            .transpose()?;
        let (opt, pert, cam, scene, con) = (
            &*self.opt,
            &*self.pert,
            &mut *self.cam,
            &mut *self.scene,
            &mut *self.con,
        );
        let applied = self.options.applied_forces;
        let plain = self.options.background != Background::Scene;
        let model = &*self.model;
        let (rgb, depth) = (&mut self.rgb, &mut self.depth);
        // SAFETY: model, copy, option, perturbation, camera and scene are valid
        // and belong together (the scene was made for this model); the GL
        // context is current; the pixel buffers hold 3·w·h bytes and w·h
        // floats for a w×h viewport within the offscreen buffer (checked in new).
        guarded(|| unsafe {
            sys::mjv_updateScene(
                m,
                d,
                opt,
                pert,
                cam,
                sys::mjtCatBit_::mjCAT_ALL as i32,
                scene,
            );
            if applied {
                add_applied_forces(model, &*d, scene);
            }
            if plain {
                drop_world_planes(model, scene);
            }
            sys::mjr_render(viewport(), scene, con);
            // depth before the overlay, which draws without depth: the
            // background test must not take the overlay box for sky
            sys::mjr_readPixels(std::ptr::null_mut(), depth.as_mut_ptr(), viewport(), con);
            if let Some((l, r)) = &overlay {
                sys::mjr_overlay(
                    sys::mjtFont_::mjFONT_NORMAL as i32,
                    sys::mjtGridPos_::mjGRID_TOPLEFT as i32,
                    viewport(),
                    l.as_ptr(),
                    r.as_ptr(),
                    con,
                );
            }
            sys::mjr_readPixels(rgb.as_mut_ptr(), std::ptr::null_mut(), viewport(), con);
        })?;
        Ok(self.frame())
    }

    fn set_camera(&mut self, camera: &Camera) {
        let c = &mut *self.cam;
        match *camera {
            Camera::Free {
                lookat_m,
                distance_m,
                azimuth_deg,
                elevation_deg,
            } => {
                c.type_ = sys::mjtCamera_::mjCAMERA_FREE as i32;
                c.lookat = lookat_m;
                c.distance = distance_m;
                c.azimuth = azimuth_deg;
                c.elevation = elevation_deg;
            }
            Camera::Tracking {
                body,
                distance_m,
                azimuth_deg,
                elevation_deg,
            } => {
                c.type_ = sys::mjtCamera_::mjCAMERA_TRACKING as i32;
                c.trackbodyid = body.index() as i32;
                c.distance = distance_m;
                c.azimuth = azimuth_deg;
                c.elevation = elevation_deg;
            }
            Camera::Fixed(id) => {
                c.type_ = sys::mjtCamera_::mjCAMERA_FIXED as i32;
                c.fixedcamid = id.index() as i32;
            }
        }
    }

    /// The pixels read back, flipped to rows from the top, with the background
    /// replaced where nothing was drawn (depth at the far plane).
    fn frame(&self) -> Frame {
        let (w, h) = (self.options.width, self.options.height);
        let mut rgba = vec![0u8; 4 * w * h];
        for y in 0..h {
            let src = h - 1 - y;
            for x in 0..w {
                let (s, o) = (src * w + x, 4 * (y * w + x));
                let empty = self.depth[s] >= 1.0;
                let px = match (self.options.background, empty) {
                    (Background::White, true) => [255, 255, 255, 255],
                    (Background::Transparent, true) => [0, 0, 0, 0],
                    _ => [
                        self.rgb[3 * s],
                        self.rgb[3 * s + 1],
                        self.rgb[3 * s + 2],
                        255,
                    ],
                };
                rgba[o..o + 4].copy_from_slice(&px);
            }
        }
        Frame {
            width: w,
            height: h,
            rgba,
        }
    }
}

/// Appends an arrow per body with a non-zero applied force (`xfrc_applied`),
/// from the body's centre of mass along the force, `map.force` m per N long.
///
/// # Safety
/// `d` is a state of `model` after a forward pass; `scene` was made for it.
unsafe fn add_applied_forces(model: &Model, d: &sys::mjData, scene: &mut sys::mjvScene) {
    let m = model.raw();
    let nbody = model.nbody();
    // SAFETY: xfrc_applied and xipos hold 6·nbody and 3·nbody values.
    let (xfrc, xipos) = unsafe {
        (
            std::slice::from_raw_parts(d.xfrc_applied, 6 * nbody),
            std::slice::from_raw_parts(d.xipos, 3 * nbody),
        )
    };
    let scale = f64::from(m.vis.map.force);
    let width = f64::from(m.vis.scale.forcewidth) * m.stat.meansize;
    let rgba = m.vis.rgba.contactforce;
    for b in 1..nbody {
        let f = &xfrc[6 * b..6 * b + 3];
        if f.iter().all(|v| *v == 0.0) || scene.ngeom >= scene.maxgeom {
            continue;
        }
        let p = &xipos[3 * b..3 * b + 3];
        let q = [
            p[0] + scale * f[0],
            p[1] + scale * f[1],
            p[2] + scale * f[2],
        ];
        // SAFETY: ngeom < maxgeom, so the slot exists in the scene's geom array;
        // the size, position and matrix arrays are overwritten by the connector.
        unsafe {
            let g = scene.geoms.add(scene.ngeom as usize);
            let zero = [0.0f64; 9];
            sys::mjv_initGeom(
                g,
                compat::geom::mjGEOM_ARROW as i32,
                zero.as_ptr(),
                zero.as_ptr(),
                zero.as_ptr(),
                rgba.as_ptr(),
            );
            compat::connector(
                g,
                compat::geom::mjGEOM_ARROW as i32,
                width,
                [p[0], p[1], p[2]],
                q,
            );
            (*g).category = sys::mjtCatBit_::mjCAT_DECOR as i32;
        }
        scene.ngeom += 1;
    }
}

/// Removes the world body's planes (the floor) from the scene, so that a
/// white or transparent background shows behind the robot and the table.
///
/// # Safety
/// `scene` was made for `model` and updated by `mjv_updateScene`.
unsafe fn drop_world_planes(model: &Model, scene: &mut sys::mjvScene) {
    let m = model.raw();
    let ngeom = model.ngeom();
    // SAFETY: geom_type and geom_bodyid hold ngeom ints of this model.
    let (types, bodies) = unsafe {
        (
            std::slice::from_raw_parts(m.geom_type, ngeom),
            std::slice::from_raw_parts(m.geom_bodyid, ngeom),
        )
    };
    let n = scene.ngeom.max(0) as usize;
    // SAFETY: the scene's geom array holds ngeom ≤ maxgeom initialised entries,
    // reached only through this exclusive borrow.
    let geoms = unsafe { std::slice::from_raw_parts_mut(scene.geoms, n) };
    let mut kept = 0;
    for i in 0..n {
        let g = &geoms[i];
        let floor = g.objtype == compat::obj::mjOBJ_GEOM as i32
            && usize::try_from(g.objid).is_ok_and(|id| {
                id < ngeom && types[id] == compat::geom::mjGEOM_PLANE as i32 && bodies[id] == 0
            });
        if !floor {
            geoms.swap(kept, i);
            kept += 1;
        }
    }
    scene.ngeom = kept as i32;
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // the MuJoCo resources need their context current; if it cannot be
        // made current, leak them rather than free GL objects of no context
        if self.gl.make_current().is_ok() {
            // SAFETY: the scene and context were made by mjv_makeScene and
            // mjr_makeContext and are freed once, with their GL context current.
            unsafe {
                sys::mjr_freeContext(&mut *self.con);
                sys::mjv_freeScene(&mut *self.scene);
            }
        }
    }
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("options", &self.options)
            .finish()
    }
}
