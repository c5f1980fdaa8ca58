//! What a frame shows, from a scenario's `[video]` section ([`Shot`]): its
//! camera views side by side, the time and force (top left), the controller
//! and the task's phase (top right), the table's force on the pad as an
//! arrow over every view, and the force panel under the views.

use implab_mujoco::{BodyId, Data, GeomId, SiteId};
use implab_render::{
    Arrow, Background, Camera, Corner, Layout, Plot, PlotLine, Rect, RenderOptions, Renderer, Text,
    View,
};
use implab_scenario::{InnerLoopKind, OuterLoopKind, Scenario, VideoSection};

use super::VideoError;
use implab_core::run::World;

/// The force arrow's length at most, m (a larger force is drawn this long).
pub const ARROW_MAX_M: f64 = 0.25;
/// The force arrow's length at least, m (a force of a newton is still seen).
pub const ARROW_MIN_M: f64 = 0.03;
/// The force arrow's colour (orange, apart from the scene's colours).
pub const ARROW_RGB: [u8; 3] = [255, 110, 0];
/// Forces below this are not drawn, N.
const ARROW_LEAST_N: f64 = 0.05;
/// Buckets of the force panel's trace (two points each: its least and its
/// largest force, within the engine's 1000 points per line).
const BUCKETS: usize = 450;

/// Where the table's force on the tool is read and drawn.
#[derive(Debug, Clone, Copy)]
struct ForceAt {
    /// The body the force is applied to (`xfrc_applied`).
    body: BodyId,
    /// The pad whose contact face (+z) the arrow starts from (none: the site).
    pad: Option<GeomId>,
    /// The tool point, where the arrow starts without a pad.
    tcp: SiteId,
    /// Arrow length per force, m/N (the scene's `<visual><map force/>`).
    scale_m_per_n: f64,
    /// The shaft's width, px.
    width_px: f64,
}

impl ForceAt {
    /// The arrow of the applied force in a forwarded state: from the pad's
    /// contact face along the force, scaled and clamped.
    fn arrow(&self, d: &Data) -> Option<Arrow> {
        let b = self.body.index();
        let f = d.xfrc_applied().get(6 * b..6 * b + 3)?;
        let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if !(n.is_finite() && n > ARROW_LEAST_N) {
            return None;
        }
        let from_m = match self.pad {
            Some(g) => {
                let (p, r) = (d.geom_xpos(g), d.geom_xmat(g));
                let half = d.model().geom_size(g)[2];
                // the face away from the flange: +z of the pad's frame
                [0, 1, 2].map(|i| p[i] + r[3 * i + 2] * half)
            }
            None => d.site_xpos(self.tcp),
        };
        let len = (self.scale_m_per_n * n).clamp(ARROW_MIN_M, ARROW_MAX_M);
        Some(Arrow {
            from_m,
            vector_m: [0, 1, 2].map(|i| f[i] / n * len),
            rgb: ARROW_RGB,
            width_px: self.width_px,
        })
    }
}

/// The force panel: the true normal force over the filmed time, kept as the
/// least and largest force of each of its buckets, drawn up to now.
#[derive(Debug, Clone)]
struct ForcePanel {
    x_range: [f64; 2],
    f_des_n: Option<f64>,
    /// Per bucket: (time, force) of its least and of its largest force.
    buckets: Vec<Option<([f64; 2], [f64; 2])>>,
    /// The y axis' top, N (grows to a round number above the largest force).
    top_n: f64,
}

impl ForcePanel {
    fn push(&mut self, t_s: f64, f_n: f64) {
        let [x0, x1] = self.x_range;
        if !(f_n.is_finite() && t_s >= x0 - 1e-9 && t_s <= x1 + 1e-9) {
            return;
        }
        let k = (((t_s - x0) / (x1 - x0)) * BUCKETS as f64).floor() as usize;
        let slot = &mut self.buckets[k.min(BUCKETS - 1)];
        let p = [t_s, f_n];
        *slot = Some(match *slot {
            None => (p, p),
            Some((lo, hi)) => (
                if f_n < lo[1] { p } else { lo },
                if f_n > hi[1] { p } else { hi },
            ),
        });
        while f_n > 0.95 * self.top_n {
            self.top_n = next_round(self.top_n);
        }
    }

    fn plot(&self, rect: Rect, t_s: f64, light: bool) -> Plot {
        let mut points = Vec::with_capacity(2 * BUCKETS);
        for (lo, hi) in self.buckets.iter().flatten() {
            if lo[0] <= hi[0] {
                points.extend([*lo, *hi]);
            } else {
                points.extend([*hi, *lo]);
            }
        }
        points.dedup();
        let mut lines = vec![PlotLine {
            name: "F_n (true)".into(),
            rgb: if light {
                [0.1, 0.3, 0.8]
            } else {
                [0.35, 0.7, 1.0]
            },
            points,
        }];
        if let Some(f) = self.f_des_n {
            lines.push(PlotLine {
                name: format!("F_des = {} N", implab_scenario::num(f)),
                rgb: [0.95, 0.45, 0.1],
                points: vec![[self.x_range[0], f], [self.x_range[1], f]],
            });
        }
        Plot {
            rect,
            title: "normal force of the table on the pad, N, over simulated time, s".into(),
            x_label: String::new(),
            x_range: self.x_range,
            y_range: [0.0, self.top_n],
            lines,
            cursor_x: Some(t_s.clamp(self.x_range[0], self.x_range[1])),
            light,
        }
    }
}

/// The next round number above `v` (1, 2, 5 × 10^k).
fn next_round(v: f64) -> f64 {
    let e = 10f64.powf(v.max(1e-9).log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * e)
        .find(|&r| r > v * (1.0 + 1e-12))
        .unwrap_or(10.0 * e)
}

/// What every frame of a run's video (or still) shows, and how.
#[derive(Debug, Clone)]
pub struct Shot {
    views: Vec<(String, Camera)>,
    tile: (usize, usize),
    overlay: bool,
    labels: Option<String>,
    /// Each phase of the task and when it ends, s.
    phases: Vec<(String, f64)>,
    playback_speed: f64,
    force: Option<ForceAt>,
    panel: Option<(usize, ForcePanel)>,
    light: bool,
}

impl Shot {
    /// The renderer and the shot a scenario's `[video]` section describes
    /// for its world, with the background `background` (default: the
    /// section's).
    ///
    /// # Errors
    /// An unknown camera or body name (naming the key), a frame larger than
    /// the scene's offscreen buffer (naming the key), or no OpenGL (naming
    /// the Debian packages to install).
    pub fn new(
        sc: &Scenario,
        world: &World,
        background: Option<Background>,
    ) -> Result<(Renderer, Shot), VideoError> {
        let v = sc.raw.video.clone().unwrap_or_default();
        let model = &world.model;
        let key_error = |key: &str, msg: String| {
            VideoError::Scenario(implab_scenario::key_error(
                &sc.path,
                &sc.text,
                &format!("video.{key}"),
                msg,
            ))
        };
        let start = start_tool_point(world)?;
        let mut views = Vec::new();
        for (i, name) in v.view_names().into_iter().enumerate() {
            let key = if v.views.is_empty() {
                "camera".to_owned()
            } else {
                format!("views[{i}]")
            };
            let cam = camera(name, &v, world, start).map_err(|m| key_error(&key, m))?;
            views.push((view_title(name), cam));
        }
        let background = background
            .or_else(|| super::parse_background(v.background.key()))
            .unwrap_or_default();
        let (width, height) = v.frame_size();
        let options = RenderOptions {
            width,
            height,
            background,
            contact_points: v.contact_points,
            contact_forces: v.contact_forces,
            ..RenderOptions::default()
        };
        let r = Renderer::new(model.clone(), options).map_err(|e| match e {
            e @ implab_render::RenderError::TooLarge { .. } => {
                let key = if v.views.len() > 1 {
                    "views"
                } else {
                    "width_px"
                };
                key_error(key, format!("the whole frame, {width}×{height} px: {e}"))
            }
            e => VideoError::Render(e),
        })?;
        let force = v.surface_force.then(|| {
            let body = match world.scene.pad {
                Some(g) => model.geom_body(g),
                None => model.site_body(world.scene.tcp),
            };
            ForceAt {
                body,
                pad: world.scene.pad,
                tcp: world.scene.tcp,
                scale_m_per_n: f64::from(model.raw().vis.map.force),
                width_px: (v.height_px as f64 / 90.0).max(3.0),
            }
        });
        let end = v
            .end_s
            .unwrap_or(f64::INFINITY)
            .min(implab_core::run::duration_s(sc));
        let panel = (v.force_plot && end > v.start_s).then(|| {
            let f_des_n = (sc.raw.controller.outer == OuterLoopKind::ForceTracking)
                .then_some(sc.raw.controller.f_des_n);
            let top_n = next_round(f_des_n.unwrap_or(0.0).max(4.0) * 1.15);
            (
                v.plot_height(),
                ForcePanel {
                    x_range: [v.start_s, end],
                    f_des_n,
                    buckets: vec![None; BUCKETS],
                    top_n,
                },
            )
        });
        let shot = Shot {
            views,
            tile: (v.width_px, v.height_px),
            overlay: v.overlay,
            labels: v
                .labels
                .then(|| v.label.clone().unwrap_or_else(|| controller_label(sc))),
            phases: phases(sc),
            playback_speed: v.playback_speed,
            force,
            panel,
            light: background != Background::Scene,
        };
        Ok((r, shot))
    }

    /// The first view's camera.
    #[must_use]
    pub fn camera(&self) -> Camera {
        self.views[0].1
    }

    /// Takes the tick at `t_s` with the true normal force `f_n` into the
    /// force panel (every tick, filmed or not).
    pub fn observe(&mut self, t_s: f64, f_n: f64) {
        if let Some((_, p)) = self.panel.as_mut() {
            p.push(t_s, f_n);
        }
    }

    /// The task's phase at `t_s`: `approach`, `descend`, `press`, `wipe`, …
    #[must_use]
    pub fn phase_at(&self, t_s: f64) -> &str {
        self.phases
            .iter()
            .find(|(_, end)| t_s < *end - 1e-9)
            .map_or("end", |(name, _)| name.as_str())
    }

    /// The frame at `t_s` with the true normal force `f_n`: views, texts, panel.
    #[must_use]
    pub fn layout(&self, t_s: f64, f_n: f64, overlay: bool) -> Layout {
        let (w, h) = self.tile;
        let mut views: Vec<View> = self
            .views
            .iter()
            .enumerate()
            .map(|(k, (name, cam))| View {
                rect: Rect {
                    x: k * w,
                    y: 0,
                    width: w,
                    height: h,
                },
                camera: *cam,
                texts: if self.views.len() > 1 {
                    vec![Text {
                        corner: Corner::BottomLeft,
                        left: name.clone(),
                        right: String::new(),
                    }]
                } else {
                    Vec::new()
                },
            })
            .collect();
        if overlay {
            let (mut l, mut r) = ("t\nF_n".to_owned(), format!("{t_s:.3} s\n{f_n:.2} N"));
            if (self.playback_speed - 1.0).abs() > 1e-12 {
                l.push_str("\nspeed");
                r.push_str(&format!("\n{}x", implab_scenario::num(self.playback_speed)));
            }
            views[0].texts.push(Text {
                corner: Corner::TopLeft,
                left: l,
                right: r,
            });
        }
        if let (Some(label), Some(last)) = (&self.labels, views.last_mut()) {
            last.texts.push(Text {
                corner: Corner::TopRight,
                left: "controller\nphase".into(),
                right: format!("{label}\n{}", self.phase_at(t_s)),
            });
        }
        let plot = self.panel.as_ref().map(|(ph, p)| {
            let rect = Rect {
                x: 0,
                y: h,
                width: w * self.views.len(),
                height: *ph,
            };
            p.plot(rect, t_s, self.light)
        });
        Layout { views, plot }
    }

    /// The arrows over the views in a forwarded state (the table's force on
    /// the pad, with `surface_force`).
    #[must_use]
    pub fn arrows(&self, d: &Data) -> Vec<Arrow> {
        self.force.and_then(|f| f.arrow(d)).into_iter().collect()
    }

    /// Whether the section draws the time and force overlay.
    #[must_use]
    pub fn overlay(&self) -> bool {
        self.overlay
    }
}

/// Where the tool point is at the run's start: the scene reset to its
/// start keyframe, with the scenario's start joint angles.
fn start_tool_point(world: &World) -> Result<[f64; 3], VideoError> {
    let mut d = Data::new(world.model.clone()).map_err(implab_render::RenderError::from)?;
    world.scene.reset(&mut d, &world.spec);
    d.kinematics();
    Ok(d.site_xpos(world.scene.tcp))
}

/// The camera of a view name, or why there is none.
fn camera(name: &str, v: &VideoSection, world: &World, start: [f64; 3]) -> Result<Camera, String> {
    let model = &world.model;
    Ok(match name {
        "free" => Camera::Free {
            lookat_m: v.lookat_m.unwrap_or(start),
            distance_m: v.distance_m,
            azimuth_deg: v.azimuth_deg,
            elevation_deg: v.elevation_deg,
        },
        "wide" => {
            // MuJoCo's own default view of the whole model
            let stat = &model.raw().stat;
            Camera::Free {
                lookat_m: stat.center,
                distance_m: 1.5 * stat.extent,
                azimuth_deg: v.azimuth_deg,
                elevation_deg: v.elevation_deg,
            }
        }
        "closeup" => Camera::Follow {
            site: world.scene.tcp,
            distance_m: v.closeup_distance_m,
            azimuth_deg: v.azimuth_deg,
            elevation_deg: v.elevation_deg,
        },
        "tracking" => {
            let body = match &v.track_body {
                Some(b) => model
                    .body(b)
                    .map_err(|e| format!("video.track_body: {e}"))?,
                None => model.site_body(world.scene.tcp),
            };
            Camera::Tracking {
                body,
                distance_m: v.distance_m,
                azimuth_deg: v.azimuth_deg,
                elevation_deg: v.elevation_deg,
            }
        }
        other => Camera::Fixed(model.camera(other).map_err(|e| {
            format!("{e} (the scene's <camera> names, or free, tracking, closeup, wide)")
        })?),
    })
}

/// A view's name as its frame shows it.
fn view_title(name: &str) -> String {
    match name {
        "free" => "view".into(),
        "closeup" => "close-up".into(),
        other => other.into(),
    }
}

/// The controller as a label: the inner loop and the outer loop (and the
/// desired force), e.g. `TDC + impedance`, `TDC-PID + force tracking 20 N`.
#[must_use]
pub fn controller_label(sc: &Scenario) -> String {
    let c = &sc.raw.controller;
    if c.inner == InnerLoopKind::Dbic {
        return c.inner.label().to_owned();
    }
    let fuzzy = if c.fuzzy_impedance { "fuzzy " } else { "" };
    // a user's loop by its own name
    let outer = match c.outer.builtin() {
        Some(OuterLoopKind::ForceTracking) => {
            format!(
                "{fuzzy}force tracking {} N",
                implab_scenario::num(c.f_des_n)
            )
        }
        _ => format!("{fuzzy}{}", c.outer.label()),
    };
    format!("{} + {outer}", c.inner.label())
}

/// The task's phases and when each ends, s: the segments of its plan
/// (`trajectory.press_s` → `press`; a circle's `lead-in` and `circle`; the
/// waypoints' `waypoint 1`, …).
fn phases(sc: &Scenario) -> Vec<(String, f64)> {
    let mut end = 0.0;
    implab_scenario::limits::segments(&sc.raw)
        .into_iter()
        .map(|(key, d)| {
            end += d;
            let last = key.rsplit('.').next().unwrap_or(&key);
            let name = if let Some(i) = key
                .split_once("point[")
                .and_then(|(_, r)| r.split(']').next())
                .and_then(|i| i.parse::<usize>().ok())
            {
                format!("waypoint {}", i + 1)
            } else {
                match last.trim_end_matches("_s") {
                    "lead_in" => "lead-in".to_owned(),
                    "duration" => "circle".to_owned(),
                    n => n.to_owned(),
                }
            };
            (name, end)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_numbers_grow_in_steps_of_one_two_five() {
        assert_eq!(next_round(4.6), 5.0);
        assert_eq!(next_round(5.0), 10.0);
        assert_eq!(next_round(23.0), 50.0);
        assert_eq!(next_round(0.3), 0.5);
    }

    #[test]
    fn the_panel_keeps_the_extremes_of_each_bucket_and_grows_its_axis() {
        let mut p = ForcePanel {
            x_range: [0.0, 1.0],
            f_des_n: Some(10.0),
            buckets: vec![None; BUCKETS],
            top_n: 20.0,
        };
        for k in 0..=1000 {
            let t = f64::from(k) * 1e-3;
            p.push(t, if k == 500 { 45.0 } else { 10.0 });
        }
        p.push(2.0, 99.0); // outside the filmed time: ignored
        let rect = Rect {
            x: 0,
            y: 0,
            width: 10,
            height: 10,
        };
        let plot = p.plot(rect, 0.5, false);
        let line = &plot.lines[0].points;
        assert!(line.len() <= 2 * BUCKETS && line.len() >= BUCKETS);
        assert!(line.iter().any(|q| q[1] == 45.0), "the impact peak is kept");
        assert!(line.windows(2).all(|w| w[0][0] <= w[1][0]), "in time order");
        assert_eq!(plot.y_range, [0.0, 50.0], "45 N is below 0.95 of 50 N");
        assert_eq!(plot.cursor_x, Some(0.5));
        assert_eq!(plot.lines[1].points, vec![[0.0, 10.0], [1.0, 10.0]]);
    }
}
