//! [`Renderer`]: MuJoCo's `mjv_`/`mjr_` renderer on a headless context,
//! drawing a copy of a simulation state into an offscreen buffer.
//!
//! Per frame: the simulation's state is copied into the renderer's own
//! `mjData` (`mj_copyData`) and recomputed there (`mj_forward`, with its
//! warnings kept away from the run), so rendering never writes to the
//! simulation; then, per view of the frame's [`Layout`], `mjv_updateScene`
//! and `mjr_render` into the view's rectangle, the text overlays
//! (`mjr_overlay`), an optional plot panel (`mjr_figure`) and
//! `mjr_readPixels` (rows bottom-up, flipped here); force arrows are drawn
//! over the views last ([`crate::compose`]).

use std::ffi::CString;
use std::sync::Arc;

use implab_mujoco::{compat, handlers, sys, Data, Model};

pub use crate::camera::Camera;
use crate::compose::{Arrow, Corner, GlCamera, Layout, Plot, Rect};
use crate::egl::GlContext;
use crate::error::RenderError;
use crate::frame::Frame;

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
    /// One MuJoCo camera per view slot (a tracking camera keeps its smoothed
    /// look-at point from frame to frame), with the camera it was set for.
    cams: Vec<(Option<Camera>, Box<sys::mjvCamera>)>,
    figure: Option<Box<sys::mjvFigure>>,
    /// Whether a frame has been drawn (the first draws the textured floor
    /// differently from every later one: it is drawn twice).
    warm: bool,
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
            cams: Vec::new(),
            figure: None,
            warm: false,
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
        let layout = Layout::single(self.options.width, self.options.height, *camera, overlay);
        self.compose(state, &layout, &|_| Vec::new())
    }

    /// Renders `state` (only read: it is copied first) as `layout` says:
    /// each view from its camera into its rectangle with its texts, the plot
    /// panel, and over every view the arrows that `arrows` finds in the
    /// copied state (after its forward pass: poses, applied forces).
    ///
    /// # Errors
    /// [`RenderError::ModelMismatch`] if `state` belongs to a model of other
    /// sizes; [`RenderError::Layout`] for a view or panel outside the frame;
    /// [`RenderError::MuJoCo`] on a MuJoCo fatal error.
    pub fn compose(
        &mut self,
        state: &Data,
        layout: &Layout,
        arrows: &dyn Fn(&Data) -> Vec<Arrow>,
    ) -> Result<Frame, RenderError> {
        if !self.warm {
            // the first frame of a context differs from the next ones of the
            // same state (llvmpipe finishes the floor's texture on first
            // use): it is drawn and dropped, so every still of a state is the same
            self.warm = true;
            self.compose(state, layout, arrows)?;
        }
        let (a, b) = (state.model().raw(), self.model.raw());
        if (a.nq, a.nv, a.nbody, a.ngeom, a.nbuffer) != (b.nq, b.nv, b.nbody, b.ngeom, b.nbuffer) {
            return Err(RenderError::ModelMismatch);
        }
        let (w, h) = (self.options.width, self.options.height);
        let rects: Vec<Rect> = layout
            .views
            .iter()
            .map(|v| v.rect)
            .chain(layout.plot.as_ref().map(|p| p.rect))
            .collect();
        if let Some(r) = rects
            .iter()
            .find(|r| r.width == 0 || r.height == 0 || r.x + r.width > w || r.y + r.height > h)
        {
            return Err(RenderError::Layout(format!(
                "a {}×{} part at ({}, {}) does not fit the {w}×{h} frame",
                r.width, r.height, r.x, r.y
            )));
        }
        self.gl.make_current()?;
        self.scratch.copy_from(state);
        // contact forces and body poses of the copy, consistent with its state;
        // any warning of this recomputation belongs to the copy, not the run
        let scratch = &mut self.scratch;
        guarded(|| handlers::without_warnings(|| scratch.forward()))?;
        while self.cams.len() < layout.views.len() {
            let mut cam = zeroed::<sys::mjvCamera>();
            // SAFETY: fills the plain struct it is given.
            unsafe { sys::mjv_defaultCamera(&mut *cam) };
            self.cams.push((None, cam));
        }
        for (k, v) in layout.views.iter().enumerate() {
            self.set_camera(k, &v.camera);
        }
        let nul = |_| RenderError::MuJoCo("NUL in overlay".into());
        let mut texts = Vec::new();
        for (k, v) in layout.views.iter().enumerate() {
            for t in &v.texts {
                texts.push((
                    k,
                    t.corner,
                    CString::new(t.left.as_str()).map_err(nul)?,
                    CString::new(t.right.as_str()).map_err(nul)?,
                ));
            }
        }
        if layout.plot.is_some() && self.figure.is_none() {
            let mut fig = zeroed::<sys::mjvFigure>();
            // SAFETY: fills the plain struct it is given.
            unsafe { sys::mjv_defaultFigure(&mut *fig) };
            self.figure = Some(fig);
        }
        if let (Some(plot), Some(fig)) = (&layout.plot, self.figure.as_deref_mut()) {
            fill_figure(fig, plot);
        }
        let m: *const sys::mjModel = self.model.raw();
        let d = self.scratch.as_mut_ptr();
        let gl_rect = |r: &Rect| sys::mjrRect {
            left: r.x as i32,
            bottom: (h - r.y - r.height) as i32,
            width: r.width as i32,
            height: r.height as i32,
        };
        let full = Rect {
            x: 0,
            y: 0,
            width: w,
            height: h,
        };
        let views: Vec<Rect> = layout.views.iter().map(|v| v.rect).collect();
        let plot_rect = layout.plot.as_ref().map(|p| p.rect);
        let (opt, pert, scene, con) = (&*self.opt, &*self.pert, &mut *self.scene, &mut *self.con);
        let cams = &mut self.cams;
        let figure = self.figure.as_deref_mut();
        let plain = self.options.background != Background::Scene;
        let model = &*self.model;
        let (rgb, depth) = (&mut self.rgb, &mut self.depth);
        let mut eyes = Vec::with_capacity(views.len());
        // SAFETY: model, copy, option, perturbation, cameras and scene are
        // valid and belong together (the scene was made for this model); the
        // GL context is current; every rectangle lies within the w×h frame
        // (checked above), which lies within the offscreen buffer (checked in
        // new); the pixel buffers hold 3·w·h bytes and w·h floats.
        guarded(|| unsafe {
            // a frame the views and the panel do not cover is black, not stale
            sys::mjr_rectangle(gl_rect(&full), 0.0, 0.0, 0.0, 1.0);
            for (k, rect) in views.iter().enumerate() {
                sys::mjv_updateScene(
                    m,
                    d,
                    opt,
                    pert,
                    &mut *cams[k].1,
                    sys::mjtCatBit_::mjCAT_ALL as i32,
                    scene,
                );
                if plain {
                    drop_world_planes(model, scene);
                }
                eyes.push(gl_camera(scene));
                sys::mjr_render(gl_rect(rect), scene, con);
            }
            // depth before the overlays and the panel, which draw without
            // depth: the background test must not take them for sky
            sys::mjr_readPixels(
                std::ptr::null_mut(),
                depth.as_mut_ptr(),
                gl_rect(&full),
                con,
            );
            for (k, corner, l, r) in &texts {
                sys::mjr_overlay(
                    sys::mjtFont_::mjFONT_NORMAL as i32,
                    grid_pos(*corner),
                    gl_rect(&views[*k]),
                    l.as_ptr(),
                    r.as_ptr(),
                    con,
                );
            }
            if let (Some(rect), Some(fig)) = (plot_rect, figure) {
                sys::mjr_figure(gl_rect(&rect), fig, con);
            }
            sys::mjr_readPixels(rgb.as_mut_ptr(), std::ptr::null_mut(), gl_rect(&full), con);
        })?;
        let view_rects = views;
        let mut frame = self.frame(&view_rects);
        let list = arrows(&self.scratch);
        for (v, eye) in view_rects.iter().zip(&eyes) {
            for a in &list {
                crate::compose::draw_arrow(&mut frame, *v, eye, a);
            }
        }
        Ok(frame)
    }

    /// Sets view slot `k`'s MuJoCo camera for `camera`, from the copied state
    /// (after its forward pass). A tracking camera new to its slot starts
    /// looking at its body's centre of mass.
    fn set_camera(&mut self, k: usize, camera: &Camera) {
        let fresh = self.cams[k].0.as_ref() != Some(camera);
        let c = &mut *self.cams[k].1;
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
            Camera::Follow {
                site,
                distance_m,
                azimuth_deg,
                elevation_deg,
            } => {
                c.type_ = sys::mjtCamera_::mjCAMERA_FREE as i32;
                c.lookat = self.scratch.site_xpos(site);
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
                if fresh {
                    // MuJoCo moves the look-at point only part of the way
                    // to the centre of mass each frame: start it there
                    let nbody = self.model.nbody();
                    let b = body.index().min(nbody.saturating_sub(1));
                    // SAFETY: subtree_com holds 3·nbody values of the copy,
                    // computed by its forward pass; b < nbody.
                    let com = unsafe {
                        std::slice::from_raw_parts(self.scratch.raw().subtree_com, 3 * nbody)
                    };
                    c.lookat.copy_from_slice(&com[3 * b..3 * b + 3]);
                }
            }
            Camera::Fixed(id) => {
                c.type_ = sys::mjtCamera_::mjCAMERA_FIXED as i32;
                c.fixedcamid = id.index() as i32;
            }
        }
        self.cams[k].0 = Some(*camera);
    }

    /// The pixels read back, flipped to rows from the top, with the background
    /// replaced where a view drew nothing (depth at the far plane).
    fn frame(&self, views: &[Rect]) -> Frame {
        let (w, h) = (self.options.width, self.options.height);
        let mut rgba = vec![0u8; 4 * w * h];
        for y in 0..h {
            let src = h - 1 - y;
            for x in 0..w {
                let (s, o) = (src * w + x, 4 * (y * w + x));
                rgba[o..o + 3].copy_from_slice(&self.rgb[3 * s..3 * s + 3]);
                rgba[o + 3] = 255;
            }
        }
        if self.options.background != Background::Scene {
            let px = match self.options.background {
                Background::White => [255, 255, 255, 255],
                _ => [0, 0, 0, 0],
            };
            for r in views {
                for y in r.y..r.y + r.height {
                    let src = h - 1 - y;
                    for x in r.x..r.x + r.width {
                        if self.depth[src * w + x] >= 1.0 {
                            let o = 4 * (y * w + x);
                            rgba[o..o + 4].copy_from_slice(&px);
                        }
                    }
                }
            }
        }
        Frame {
            width: w,
            height: h,
            rgba,
        }
    }
}

/// MuJoCo's grid position of a corner, for `mjr_overlay`.
fn grid_pos(c: Corner) -> i32 {
    (match c {
        Corner::TopLeft => sys::mjtGridPos_::mjGRID_TOPLEFT,
        Corner::TopRight => sys::mjtGridPos_::mjGRID_TOPRIGHT,
        Corner::BottomLeft => sys::mjtGridPos_::mjGRID_BOTTOMLEFT,
        Corner::BottomRight => sys::mjtGridPos_::mjGRID_BOTTOMRIGHT,
    }) as i32
}

/// The OpenGL camera the scene was just updated for: the average of its two
/// eyes, as `mjr_render` draws a mono view.
fn gl_camera(scene: &sys::mjvScene) -> GlCamera {
    let [a, b] = &scene.camera;
    let avg =
        |p: &[f32; 3], q: &[f32; 3]| [0, 1, 2].map(|i| 0.5 * (f64::from(p[i]) + f64::from(q[i])));
    let unit = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-12);
        v.map(|x| x / n)
    };
    GlCamera {
        pos: avg(&a.pos, &b.pos),
        forward: unit(avg(&a.forward, &b.forward)),
        up: unit(avg(&a.up, &b.up)),
        center: 0.5 * (f64::from(a.frustum_center) + f64::from(b.frustum_center)),
        bottom: f64::from(a.frustum_bottom),
        top: f64::from(a.frustum_top),
        near: f64::from(a.frustum_near),
    }
}

/// Writes `text` into a C string field, truncated to fit with its NUL.
fn set_text(field: &mut [std::os::raw::c_char], text: &str) {
    let n = text.len().min(field.len().saturating_sub(1));
    for (f, b) in field.iter_mut().zip(text.as_bytes()[..n].iter()) {
        *f = *b as std::os::raw::c_char;
    }
    if let Some(end) = field.get_mut(n) {
        *end = 0;
    }
}

/// Fills MuJoCo's figure with `plot` (lines beyond the figure's capacity
/// of lines and points are dropped).
fn fill_figure(fig: &mut sys::mjvFigure, plot: &Plot) {
    fig.flg_legend = 1;
    fig.flg_ticklabel = [1, 1];
    fig.flg_extend = 0;
    fig.flg_barplot = 0;
    fig.flg_symmetric = 0;
    fig.flg_selection = i32::from(plot.cursor_x.is_some());
    fig.selection = plot.cursor_x.unwrap_or(0.0) as f32;
    fig.range = [
        [plot.x_range[0] as f32, plot.x_range[1] as f32],
        [plot.y_range[0] as f32, plot.y_range[1] as f32],
    ];
    fig.gridsize = [11, 5];
    fig.linewidth = 2.0;
    fig.gridwidth = 1.0;
    let (figure, pane, text, grid) = if plot.light {
        (
            [1.0, 1.0, 1.0, 1.0],
            [0.97, 0.97, 0.97, 1.0],
            [0.0, 0.0, 0.0],
            [0.75, 0.75, 0.75],
        )
    } else {
        (
            [0.08, 0.08, 0.1, 1.0],
            [0.14, 0.14, 0.17, 1.0],
            [1.0, 1.0, 1.0],
            [0.35, 0.35, 0.4],
        )
    };
    fig.figurergba = figure;
    fig.panergba = pane;
    fig.legendrgba = [pane[0], pane[1], pane[2], 0.8];
    fig.textrgb = text;
    fig.gridrgb = grid;
    set_text(&mut fig.xformat, "%.1f");
    set_text(&mut fig.yformat, "%.0f");
    set_text(&mut fig.minwidth, "000");
    set_text(&mut fig.title, &plot.title);
    set_text(&mut fig.xlabel, &plot.x_label);
    for n in fig.linepnt.iter_mut() {
        *n = 0;
    }
    for (k, line) in plot.lines.iter().take(fig.linepnt.len()).enumerate() {
        let cap = fig.linedata[k].len() / 2;
        let pts = &line.points[..line.points.len().min(cap)];
        for (i, p) in pts.iter().enumerate() {
            fig.linedata[k][2 * i] = p[0] as f32;
            fig.linedata[k][2 * i + 1] = p[1] as f32;
        }
        fig.linepnt[k] = pts.len() as i32;
        fig.linergb[k] = line.rgb;
        set_text(&mut fig.linename[k], &line.name);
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
