//! A frame of several parts: camera views side by side, text in their
//! corners, force arrows drawn over them, and a plot panel
//! ([`Layout`], drawn by [`crate::Renderer::compose`]).
//!
//! The arrows are drawn in 2D onto the rendered image, after MuJoCo has drawn
//! the scene: each is projected through its view's OpenGL camera, so it
//! starts where its 3D anchor appears, and it stays visible in front of the
//! geometry it belongs to (a force on a tool is drawn over the tool, where a
//! 3D arrow would vanish inside it).

use crate::camera::Camera;
use crate::frame::Frame;

/// A rectangle of the frame, px, from its top-left corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left edge, px.
    pub x: usize,
    /// Top edge, px.
    pub y: usize,
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
}

/// A corner of a view, for text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// Top left.
    TopLeft,
    /// Top right.
    TopRight,
    /// Bottom left.
    BottomLeft,
    /// Bottom right.
    BottomRight,
}

/// Two columns of text (names and values, lines separated by `\n`) in a
/// corner of a view, on MuJoCo's translucent box (`mjr_overlay`).
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    /// Where.
    pub corner: Corner,
    /// The left column.
    pub left: String,
    /// The right column.
    pub right: String,
}

/// An arrow in the world, drawn over a view: from a point along a vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrow {
    /// Where it starts, world frame, m.
    pub from_m: [f64; 3],
    /// Its extent, world frame, m (a force times a scale).
    pub vector_m: [f64; 3],
    /// Its colour.
    pub rgb: [u8; 3],
    /// Its shaft's width, px (the head is three times as wide).
    pub width_px: f64,
}

/// One camera view of the frame.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// Where in the frame.
    pub rect: Rect,
    /// Its camera.
    pub camera: Camera,
    /// Text in its corners.
    pub texts: Vec<Text>,
}

/// One line of a [`Plot`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlotLine {
    /// Its name in the legend.
    pub name: String,
    /// Its colour, 0–1.
    pub rgb: [f32; 3],
    /// Its points (x, y), in order of x; at most the engine's points per
    /// line (`mjMAXLINEPNT`, 1000), the rest dropped.
    pub points: Vec<[f64; 2]>,
}

/// A 2D plot panel (MuJoCo's `mjr_figure`): lines, a grid with tick
/// labels, a legend and a vertical cursor.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Where in the frame.
    pub rect: Rect,
    /// The title (above the plot).
    pub title: String,
    /// The x axis' label.
    pub x_label: String,
    /// The x axis' range.
    pub x_range: [f64; 2],
    /// The y axis' range.
    pub y_range: [f64; 2],
    /// The lines (at most 100).
    pub lines: Vec<PlotLine>,
    /// A vertical line at this x (the current time), if any.
    pub cursor_x: Option<f64>,
    /// Dark text on a light panel (for a white background), else light on dark.
    pub light: bool,
}

/// What one frame holds: its views, the arrows over them and a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The camera views.
    pub views: Vec<View>,
    /// A plot panel, if any.
    pub plot: Option<Plot>,
}

impl Layout {
    /// One view filling a `width` × `height` frame, with an optional
    /// overlay in its top-left corner (what [`crate::Renderer::render`] draws).
    #[must_use]
    pub fn single(
        width: usize,
        height: usize,
        camera: Camera,
        overlay: Option<(&str, &str)>,
    ) -> Self {
        Layout {
            views: vec![View {
                rect: Rect {
                    x: 0,
                    y: 0,
                    width,
                    height,
                },
                camera,
                texts: overlay
                    .map(|(l, r)| Text {
                        corner: Corner::TopLeft,
                        left: l.to_owned(),
                        right: r.to_owned(),
                    })
                    .into_iter()
                    .collect(),
            }],
            plot: None,
        }
    }
}

/// The OpenGL camera MuJoCo rendered a view with (`mjvGLCamera`, mono:
/// the average of the scene's two eyes), for projecting points onto it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GlCamera {
    /// Position, world frame, m.
    pub(crate) pos: [f64; 3],
    /// Unit forward direction.
    pub(crate) forward: [f64; 3],
    /// Unit up direction.
    pub(crate) up: [f64; 3],
    /// Frustum: horizontal centre, bottom and top at the near plane, and the near distance.
    pub(crate) center: f64,
    pub(crate) bottom: f64,
    pub(crate) top: f64,
    pub(crate) near: f64,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl GlCamera {
    /// Where the world point `p` appears in `rect`, px from the frame's
    /// top-left corner (none behind the camera). As `mjr_render` projects:
    /// a frustum of the camera's bottom and top, as wide as the view's
    /// aspect ratio makes it.
    pub(crate) fn project(&self, p: [f64; 3], rect: Rect) -> Option<[f64; 2]> {
        let v = [p[0] - self.pos[0], p[1] - self.pos[1], p[2] - self.pos[2]];
        let depth = dot(v, self.forward);
        if depth <= 1e-9 {
            return None;
        }
        let right = cross(self.forward, self.up);
        let (x, y) = (dot(v, right), dot(v, self.up));
        let half_h = 0.5 * (self.top - self.bottom);
        let half_w = half_h * rect.width as f64 / rect.height as f64;
        let xn = (self.near * x / depth - self.center) / half_w;
        let yn = (self.near * y / depth - 0.5 * (self.top + self.bottom)) / half_h;
        Some([
            rect.x as f64 + 0.5 * (xn + 1.0) * rect.width as f64,
            rect.y as f64 + 0.5 * (1.0 - yn) * rect.height as f64,
        ])
    }
}

/// Draws `arrow` as seen by `cam` into `frame`, within `rect`: a shaft and
/// a head, each with a dark outline one pixel wide so that it reads on any
/// background. An arrow that projects to less than a pixel (seen end on)
/// is drawn as a dot.
pub(crate) fn draw_arrow(frame: &mut Frame, rect: Rect, cam: &GlCamera, arrow: &Arrow) {
    let to = [
        arrow.from_m[0] + arrow.vector_m[0],
        arrow.from_m[1] + arrow.vector_m[1],
        arrow.from_m[2] + arrow.vector_m[2],
    ];
    let (Some(a), Some(b)) = (cam.project(arrow.from_m, rect), cam.project(to, rect)) else {
        return;
    };
    let w = arrow.width_px.max(1.0);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    let outline = [20, 20, 20];
    if len < 1.0 {
        fill_disc(frame, rect, a, 1.5 * w + 1.0, outline);
        fill_disc(frame, rect, a, 1.5 * w, arrow.rgb);
        return;
    }
    let (ux, uy) = (dx / len, dy / len);
    let head_len = (3.0 * w).min(0.5 * len);
    let neck = [b[0] - ux * head_len, b[1] - uy * head_len];
    let head = |grow: f64| {
        let half = 1.5 * w + grow;
        [
            [b[0] + ux * grow, b[1] + uy * grow],
            [
                neck[0] - uy * half - ux * grow,
                neck[1] + ux * half - uy * grow,
            ],
            [
                neck[0] + uy * half - ux * grow,
                neck[1] - ux * half - uy * grow,
            ],
        ]
    };
    fill_segment(frame, rect, a, neck, 0.5 * w + 1.0, outline);
    fill_triangle(frame, rect, head(1.0), outline);
    fill_segment(frame, rect, a, neck, 0.5 * w, arrow.rgb);
    fill_triangle(frame, rect, head(0.0), arrow.rgb);
}

fn put(frame: &mut Frame, rect: Rect, x: i64, y: i64, rgb: [u8; 3]) {
    let inside = x >= rect.x as i64
        && y >= rect.y as i64
        && x < (rect.x + rect.width) as i64
        && y < (rect.y + rect.height) as i64
        && (x as usize) < frame.width
        && (y as usize) < frame.height;
    if inside {
        let i = 4 * (y as usize * frame.width + x as usize);
        frame.rgba[i..i + 3].copy_from_slice(&rgb);
        frame.rgba[i + 3] = 255;
    }
}

/// The pixels whose centres lie within `half` of the segment a–b.
fn fill_segment(frame: &mut Frame, rect: Rect, a: [f64; 2], b: [f64; 2], half: f64, rgb: [u8; 3]) {
    let (x0, x1) = (a[0].min(b[0]) - half, a[0].max(b[0]) + half);
    let (y0, y1) = (a[1].min(b[1]) - half, a[1].max(b[1]) + half);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = (dx * dx + dy * dy).max(1e-12);
    for y in y0.floor() as i64..=y1.ceil() as i64 {
        for x in x0.floor() as i64..=x1.ceil() as i64 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let t = (((px - a[0]) * dx + (py - a[1]) * dy) / l2).clamp(0.0, 1.0);
            let (qx, qy) = (a[0] + t * dx - px, a[1] + t * dy - py);
            if qx * qx + qy * qy <= half * half {
                put(frame, rect, x, y, rgb);
            }
        }
    }
}

fn fill_disc(frame: &mut Frame, rect: Rect, c: [f64; 2], r: f64, rgb: [u8; 3]) {
    fill_segment(frame, rect, c, c, r, rgb);
}

/// The pixels whose centres lie inside the triangle `t`.
fn fill_triangle(frame: &mut Frame, rect: Rect, t: [[f64; 2]; 3], rgb: [u8; 3]) {
    let edge = |p: [f64; 2], q: [f64; 2], x: f64, y: f64| {
        (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])
    };
    let x0 = t.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    let x1 = t.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
    let y0 = t.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    let y1 = t.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
    for y in y0.floor() as i64..=y1.ceil() as i64 {
        for x in x0.floor() as i64..=x1.ceil() as i64 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let e = [
                edge(t[0], t[1], px, py),
                edge(t[1], t[2], px, py),
                edge(t[2], t[0], px, py),
            ];
            if e.iter().all(|v| *v >= 0.0) || e.iter().all(|v| *v <= 0.0) {
                put(frame, rect, x, y, rgb);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera at (0, 0, 1) looking down −z, up +y, a 90° field of view.
    fn down() -> GlCamera {
        GlCamera {
            pos: [0.0, 0.0, 1.0],
            forward: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            center: 0.0,
            bottom: -0.1,
            top: 0.1,
            near: 0.1,
        }
    }

    const RECT: Rect = Rect {
        x: 0,
        y: 0,
        width: 200,
        height: 100,
    };

    #[test]
    fn projection_puts_the_axis_at_the_centre_and_up_at_the_top() {
        let c = down();
        assert_eq!(c.project([0.0, 0.0, 0.0], RECT), Some([100.0, 50.0]));
        // 1 m below the camera the view spans ±1 m vertically, ±2 m across
        assert_eq!(c.project([0.0, 1.0, 0.0], RECT), Some([100.0, 0.0]));
        assert_eq!(c.project([2.0, 0.0, 0.0], RECT), Some([200.0, 50.0]));
        assert_eq!(c.project([0.0, 0.0, 2.0], RECT), None, "behind the camera");
    }

    #[test]
    fn an_arrow_is_drawn_along_its_projection_with_its_width() {
        let mut f = Frame {
            width: 200,
            height: 100,
            rgba: vec![0; 4 * 200 * 100],
        };
        let arrow = Arrow {
            from_m: [0.0, -0.5, 0.0],
            vector_m: [0.0, 1.0, 0.0],
            rgb: [255, 0, 0],
            width_px: 4.0,
        };
        draw_arrow(&mut f, RECT, &down(), &arrow);
        let red = |x, y| f.pixel(x, y)[..3] == [255, 0, 0];
        // the shaft: from y = 75 (the tail) up the centre column, 4 px wide
        assert!(red(100, 70) && red(98, 60) && red(101, 60));
        assert!(!red(104, 60) && !red(96, 60));
        // the head near y = 25 is wider than the shaft; nothing beyond the tip
        assert!(red(104, 36) && red(96, 36));
        assert!(!red(100, 22));
    }
}
