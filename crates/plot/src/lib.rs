//! PNG and SVG plots of one run, drawn with plotters on its bitmap or SVG backend.
//!
//! The image format follows the extension of the path ([`ImageFormat::from_path`]):
//! `.svg` writes a vector SVG, anything else a PNG.
//! Every figure is [`WIDTH_PX`] × [`HEIGHT_PX`] with large type and thick lines, so that it
//! stays readable when shrunk to one journal column. Series differ by colour *and* line
//! style (solid, dashed, short-dashed, dotted), so they stay apart in grey print.
//! Non-finite samples are skipped: a series is broken where it is NaN, and a series with
//! no finite sample shows in the legend as "(no data)". The text uses DejaVu Sans,
//! embedded from `assets/fonts/DejaVuSans.ttf` (licence in `assets/fonts/LICENSE`) and
//! registered with plotters once per process.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use implab_core::metrics::MetricsConfig;
use implab_core::record::Trace;

pub mod bode;
pub mod outputs;
pub mod sweep;

pub use outputs::{draw_comparison, RunPlots, COMPARISON_PNG};

/// Width of every plot, px.
pub const WIDTH_PX: u32 = 1600;
/// Height of every plot, px.
pub const HEIGHT_PX: u32 = 1200;

/// DejaVu Sans (Bitstream Vera licence), embedded so that plots need no system font.
static FONT_TTF: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/fonts/DejaVuSans.ttf"
));

/// Font family name the plots use; [`FONT_TTF`] is registered under it (and SVG viewers
/// fall back to their own sans-serif face).
pub(crate) const FONT: &str = "sans-serif";
const TITLE_PX: u32 = 48;
const AXIS_DESC_PX: u32 = 40;
const TICK_PX: u32 = 34;
const LEGEND_PX: u32 = 34;
pub(crate) const LINE_PX: u32 = 4;
/// Longest polyline drawn per segment; longer ones are reduced by min/max buckets, which
/// keeps every peak.
const MAX_POINTS: usize = 4000;

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The embedded font could not be registered with plotters.
    #[error("cannot register the embedded plot font: {0}")]
    Font(String),
    /// Drawing or writing the image failed (e.g. the directory does not exist).
    #[error("cannot draw {path}: {msg}")]
    Draw {
        /// The image being written.
        path: PathBuf,
        /// The plotters error.
        msg: String,
    },
    /// Writing the image failed: the system's error (a full disk, a folder
    /// in the way) as the system gives it.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The image being written.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// The file format of a plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// A PNG raster image (plotters' bitmap backend).
    Png,
    /// An SVG vector image; its text is SVG text in the `sans-serif` family.
    Svg,
}

impl ImageFormat {
    /// The format a path asks for: [`ImageFormat::Svg`] when its extension is `svg` (any
    /// case), else [`ImageFormat::Png`].
    #[must_use]
    pub fn from_path(path: &Path) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("svg") => ImageFormat::Svg,
            _ => ImageFormat::Png,
        }
    }

    /// The file extension of the format, without the dot.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Svg => "svg",
        }
    }
}

/// A picture that can be drawn on any plotters backend.
pub(crate) trait Figure {
    /// Draws the picture on `root` (already filled white); `format` is the format being
    /// written. Errors are returned as text.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        format: ImageFormat,
    ) -> Result<(), String>;
}

/// Writes `fig` to `path`, `size` px, as PNG or SVG by the path's extension.
/// The image is drawn under a temporary name and renamed once complete
/// ([`implab_core::output::write_with`]), so a failed plot leaves no partial file.
pub(crate) fn render(path: &Path, size: (u32, u32), fig: &impl Figure) -> Result<(), PlotError> {
    ensure_font()?;
    let mut drawn = Ok(());
    let written = implab_core::output::write_with(path, |tmp| {
        drawn = render_to(tmp, path, size, fig);
        drawn.as_ref().map_err(ToString::to_string).copied()
    });
    drawn?;
    written.map_err(|e| {
        // the innermost cause: the target in the way, or the rename's I/O error
        let mut cause: &dyn std::error::Error = &e;
        while let Some(c) = cause.source() {
            cause = c;
        }
        PlotError::Draw {
            path: path.to_owned(),
            msg: cause.to_string(),
        }
    })
}

/// Draws `fig` into `file` (named `path` in errors), as PNG or SVG by `path`'s extension.
/// The picture is drawn in memory and written here (the PNG by the `png` crate), so that
/// a failed write is the system's own error ([`PlotError::Write`]).
fn render_to(
    file: &Path,
    path: &Path,
    size: (u32, u32),
    fig: &impl Figure,
) -> Result<(), PlotError> {
    let err = |msg: String| PlotError::Draw {
        path: path.to_owned(),
        msg,
    };
    let write = |source: std::io::Error| PlotError::Write {
        path: path.to_owned(),
        source,
    };
    let format = ImageFormat::from_path(path);
    match format {
        ImageFormat::Png => {
            let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
                fig.draw(&root, format).map_err(err)?;
                root.present().map_err(|e| err(e.to_string()))?;
            }
            let f = std::fs::File::create(file).map_err(write)?;
            let mut enc = png::Encoder::new(std::io::BufWriter::new(f), size.0, size.1);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let png_err = |e: png::EncodingError| match e {
                png::EncodingError::IoError(io) => write(io),
                other => err(other.to_string()),
            };
            let mut w = enc.write_header().map_err(png_err)?;
            w.write_image_data(&rgb).map_err(png_err)?;
            w.finish().map_err(png_err)
        }
        ImageFormat::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
                fig.draw(&root, format).map_err(err)?;
                root.present().map_err(|e| err(e.to_string()))?;
            }
            std::fs::write(file, text).map_err(write)
        }
    }
}

/// Registers [`FONT_TTF`] under [`FONT`], once per process.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, FONT_TTF)
                .map_err(|_| "assets/fonts/DejaVuSans.ttf is not a valid TrueType font".into())
        })
        .clone()
        .map_err(PlotError::Font)
}

/// Line style of a series.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Dash {
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dashes.
    Short,
    /// Dots.
    Dotted,
}

impl Dash {
    /// Dash and gap length, px (`None` for solid).
    pub(crate) fn pattern(self) -> Option<(u32, u32)> {
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some((22, 12)),
            Dash::Short => Some((10, 10)),
            Dash::Dotted => Some((4, 10)),
        }
    }
}

/// Colour-blind-safe palette (Okabe & Ito).
pub(crate) const BLUE: RGBColor = RGBColor(0, 114, 178);
pub(crate) const ORANGE: RGBColor = RGBColor(230, 159, 0);
pub(crate) const VERMILION: RGBColor = RGBColor(213, 94, 0);
pub(crate) const GREEN: RGBColor = RGBColor(0, 158, 115);
pub(crate) const SKY: RGBColor = RGBColor(86, 180, 233);
pub(crate) const PURPLE: RGBColor = RGBColor(204, 121, 167);
pub(crate) const INK: RGBColor = RGBColor(0, 0, 0);

/// One curve of a panel.
struct Series {
    label: String,
    color: RGBColor,
    dash: Dash,
    /// Finite stretches of the curve, each decimated to at most [`MAX_POINTS`].
    segments: Vec<Vec<(f64, f64)>>,
}

impl Series {
    /// A curve from `(t, y)` samples; non-finite ones break it.
    fn new(
        label: &str,
        color: RGBColor,
        dash: Dash,
        pts: impl IntoIterator<Item = (f64, f64)>,
    ) -> Self {
        let mut segments = Vec::new();
        let mut cur = Vec::new();
        for (x, y) in pts {
            if x.is_finite() && y.is_finite() {
                cur.push((x, y));
            } else if !cur.is_empty() {
                segments.push(decimate(std::mem::take(&mut cur)));
            }
        }
        if !cur.is_empty() {
            segments.push(decimate(cur));
        }
        Self {
            label: label.to_owned(),
            color,
            dash,
            segments,
        }
    }

    fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.segments.iter().flatten()
    }
}

/// Reduces a polyline to at most about [`MAX_POINTS`] points, keeping the min and the max
/// of each bucket in time order.
fn decimate(pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if pts.len() <= MAX_POINTS {
        return pts;
    }
    let bucket = pts.len().div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for chunk in pts.chunks(bucket) {
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = k;
            }
            if p.1 > chunk[hi].1 {
                hi = k;
            }
        }
        out.push(chunk[lo.min(hi)]);
        if lo != hi {
            out.push(chunk[lo.max(hi)]);
        }
    }
    out
}

/// `[lo, hi]` of the values padded by 5 % (or to a unit-free minimum span when flat);
/// `default` when there is no value.
fn padded_range(values: impl Iterator<Item = f64>, default: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return default;
    }
    // halves first: hi − lo overflows for values near ±f64::MAX
    let half = hi / 2.0 - lo / 2.0;
    let pad = if half > 0.0 {
        0.1 * half
    } else {
        (0.05 * lo.abs()).max(1e-6)
    };
    finite_range(lo - pad, hi + pad)
}

/// Largest magnitude of an axis end: its span (at most twice this) stays finite.
const AXIS_LIMIT: f64 = f64::MAX / 4.0;

/// An axis range plotters can tick: finite ends within ±[`AXIS_LIMIT`], `lo < hi`,
/// and a span of at least 1e-9 of the magnitude (a narrower one has ticks that
/// rounding cannot tell apart, and plotters' tick search never ends on it).
pub(crate) fn finite_range(lo: f64, hi: f64) -> (f64, f64) {
    let clamp = |v: f64| {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        }
    };
    let (lo, hi) = (clamp(lo.min(hi)), clamp(hi.max(lo)));
    let mid = lo / 2.0 + hi / 2.0;
    let min_half = (mid.abs() * 1e-9).max(1e-12);
    let half = (hi / 2.0 - lo / 2.0).max(min_half);
    let mid = mid.clamp(-AXIS_LIMIT, AXIS_LIMIT);
    (
        (mid - half).clamp(-AXIS_LIMIT * 2.0, AXIS_LIMIT * 2.0),
        (mid + half).clamp(-AXIS_LIMIT * 2.0, AXIS_LIMIT * 2.0),
    )
}

/// What one panel shows. All panels of a figure list the same curves in the same
/// order; the figure's legend is taken from them.
struct Panel {
    y_desc: String,
    /// Whether to write the time axis description under this panel.
    x_desc: bool,
    series: Vec<Series>,
}

/// A tick label with about `decimals` decimals, trailing zeros dropped, a true minus
/// sign and no "−0".
pub(crate) fn tick_label(v: f64, decimals: usize) -> String {
    // huge values in exponent form, never as hundreds of digits
    if v.is_finite() && v.abs() >= 1e9 {
        return format!("{v:.3e}").replacen('-', "−", 1);
    }
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_owned();
    }
    if s.trim_start_matches('-').chars().all(|c| c == '0') {
        return "0".to_owned();
    }
    s.replacen('-', "−", 1)
}

/// Decimals that resolve a tick step of about a sixth of `span`.
fn tick_decimals(span: f64) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    (-(span / 6.0).log10().floor()).clamp(0.0, 12.0) as usize
}

/// Draws one panel; errors are returned as text.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    t_range: (f64, f64),
    format: ImageFormat,
) -> Result<(), String> {
    let (y0, y1) = padded_range(
        panel.series.iter().flat_map(|s| s.points().map(|p| p.1)),
        (-1.0, 1.0),
    );
    let mut chart = ChartBuilder::on(area)
        .margin(14)
        .margin_right(36)
        .x_label_area_size(if panel.x_desc { 100 } else { 56 })
        .y_label_area_size(200)
        .build_cartesian_2d(t_range.0..t_range.1, y0..y1)
        .map_err(|e| e.to_string())?;
    let x_dec = tick_decimals(t_range.1 - t_range.0);
    let y_dec = tick_decimals(y1 - y0);
    let x_fmt = |v: &f64| tick_label(*v, x_dec);
    let y_fmt = |v: &f64| tick_label(*v, y_dec);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(panel.y_desc.as_str())
        .axis_desc_style((FONT, AXIS_DESC_PX))
        .label_style((FONT, TICK_PX))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(1))
        .axis_style(INK.stroke_width(2))
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    if panel.x_desc {
        mesh.x_desc("time (s)");
    }
    mesh.draw().map_err(|e| e.to_string())?;

    for s in &panel.series {
        let style = s.color.stroke_width(LINE_PX);
        for seg in &s.segments {
            let to_px = |p: &(f64, f64)| {
                let (x, y) = chart.backend_coord(p);
                (f64::from(x), f64::from(y))
            };
            let pieces = stroke_pieces(seg, to_px, s.dash.pattern());
            chart
                .draw_series(
                    polylines(pieces, format)
                        .into_iter()
                        .map(|line| PathElement::new(line, style)),
                )
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Splits a polyline into the two-point pieces to stroke: all of it when `pattern` is
/// `None`, else its dashes of `(dash, gap)` px measured along the curve on screen
/// (`to_px` maps a point to pixels).
///
/// Thick lines are stroked piece by piece because plotters joins the segments of a
/// thick polyline with unlimited miters, which spike on noisy data.
pub(crate) fn stroke_pieces(
    pts: &[(f64, f64)],
    to_px: impl Fn(&(f64, f64)) -> (f64, f64),
    pattern: Option<(u32, u32)>,
) -> Vec<[(f64, f64); 2]> {
    let Some((dash, gap)) = pattern else {
        return pts.windows(2).map(|w| [w[0], w[1]]).collect();
    };
    let (dash, gap) = (f64::from(dash.max(1)), f64::from(gap));
    let lerp =
        |a: (f64, f64), b: (f64, f64), t: f64| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
    let mut out = Vec::new();
    let (mut on, mut left) = (true, dash);
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (pa, pb) = (to_px(&a), to_px(&b));
        let len = (pb.0 - pa.0).hypot(pb.1 - pa.1);
        if len == 0.0 {
            continue;
        }
        let mut t = 0.0;
        while t < 1.0 {
            let t_end = (t + left / len).min(1.0);
            if on {
                out.push([lerp(a, b, t), lerp(a, b, t_end)]);
            }
            left -= (t_end - t) * len;
            t = t_end;
            if left <= 1e-9 {
                on = !on;
                left = if on { dash } else { gap };
            }
        }
    }
    out
}

/// The polylines to stroke for the two-point `pieces` of [`stroke_pieces`]: each piece
/// alone for PNG (plotters' bitmap backend joins the segments of a thick polyline with
/// unlimited miters, which spike on noisy data), chains of touching pieces for SVG
/// (whose renderers limit miters), which keeps the file small.
pub(crate) fn polylines(pieces: Vec<[(f64, f64); 2]>, format: ImageFormat) -> Vec<Vec<(f64, f64)>> {
    if format == ImageFormat::Png {
        return pieces.into_iter().map(|[a, b]| vec![a, b]).collect();
    }
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    for [a, b] in pieces {
        match out.last_mut() {
            Some(line) if line.last() == Some(&a) => line.push(b),
            _ => out.push(vec![a, b]),
        }
    }
    out
}

/// The legend of the time-series figures.
const LEGEND: Legend = Legend {
    text_px: LEGEND_PX,
    line_px: 64,
    gap_px: 14,
    row_px: 46,
};

/// The sizes of a family of figures' legend, px. A legend is a list of entries, each a
/// sample (a line, a marker) followed by its label, laid out in centred rows; every
/// family of figures (a run's time series, a sweep's curves) lays its legend out with
/// [`Legend::layout`] and draws it with [`Legend::draw`], its own samples drawn by
/// the caller.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Legend {
    /// Type size of the labels.
    pub text_px: u32,
    /// Length of the sample before each label.
    pub line_px: i32,
    /// Gap between the sample and its label (three of them between entries).
    pub gap_px: i32,
    /// Height of one row.
    pub row_px: i32,
}

impl Legend {
    /// Lays `labels` out in rows that fit `wrap_px`, each row centred in `centre_px`:
    /// `(x, row)` of each entry's sample, px from the left of the legend.
    pub(crate) fn layout<DB: DrawingBackend, S: AsRef<str>>(
        &self,
        area: &DrawingArea<DB, Shift>,
        labels: &[S],
        wrap_px: i32,
        centre_px: i32,
    ) -> Vec<(i32, i32)> {
        let font: TextStyle = (FONT, self.text_px).into();
        let widths: Vec<i32> = labels
            .iter()
            .map(|l| {
                let l = l.as_ref();
                let tw = area.estimate_text_size(l, &font).map_or(
                    l.chars().count() as i32 * self.text_px as i32 / 2,
                    |(w, _)| w as i32,
                );
                self.line_px + self.gap_px + tw
            })
            .collect();
        let mut pos = Vec::with_capacity(labels.len());
        let (mut x, mut row) = (0, 0);
        for &w in &widths {
            if x > 0 && x + w > wrap_px {
                x = 0;
                row += 1;
            }
            pos.push((x, row));
            x += w + 3 * self.gap_px;
        }
        // Centre each row: its right end is the right end of its last entry.
        for r in 0..Self::rows(&pos) {
            let end = pos
                .iter()
                .zip(&widths)
                .filter(|(p, _)| p.1 == r)
                .map(|(p, w)| p.0 + w)
                .max()
                .unwrap_or(0);
            let shift = (centre_px - end) / 2;
            pos.iter_mut()
                .filter(|p| p.1 == r)
                .for_each(|p| p.0 += shift);
        }
        pos
    }

    /// The number of rows of a [`Legend::layout`].
    pub(crate) fn rows(layout: &[(i32, i32)]) -> i32 {
        layout.iter().map(|p| p.1 + 1).max().unwrap_or(0)
    }

    /// The height of a [`Legend::layout`], px.
    pub(crate) fn height(&self, layout: &[(i32, i32)]) -> i32 {
        Self::rows(layout) * self.row_px
    }

    /// Draws the entries of `labels` at the positions of `layout` shifted right by `x0`
    /// px: `sample(area, k, (x, y))` draws entry `k`'s sample from `(x, y)` (its left
    /// end on the row's centre line, `line_px` long), then the label follows it.
    pub(crate) fn draw<DB: DrawingBackend, S: AsRef<str>>(
        &self,
        area: &DrawingArea<DB, Shift>,
        labels: &[S],
        layout: &[(i32, i32)],
        x0: i32,
        mut sample: impl FnMut(&DrawingArea<DB, Shift>, usize, (i32, i32)) -> Result<(), String>,
    ) -> Result<(), String> {
        let font = (FONT, self.text_px)
            .into_font()
            .color(&INK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (k, (label, &(x, row))) in labels.iter().zip(layout).enumerate() {
            let x = x0 + x;
            let y = self.row_px / 2 + row * self.row_px;
            sample(area, k, (x, y))?;
            area.draw(&Text::new(
                label.as_ref(),
                (x + self.line_px + self.gap_px, y),
                font.clone(),
            ))
            .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// A label with "(no data)" appended when its series has no finite sample to show.
pub(crate) fn legend_label(label: &str, empty: bool) -> String {
    if empty {
        format!("{label} (no data)")
    } else {
        label.to_owned()
    }
}

/// A figure of time-series panels laid out in `rows` × `cols` (row-major) under a title.
struct TimeFigure<'a> {
    trace: &'a Trace,
    title: &'a str,
    grid: (usize, usize),
    panels: &'a [Panel],
}

/// Writes `panels` laid out in `rows` × `cols` (row-major) under `title`, as PNG or SVG by
/// the extension of `path`.
fn draw_figure(
    trace: &Trace,
    path: &Path,
    title: &str,
    grid: (usize, usize),
    panels: &[Panel],
) -> Result<(), PlotError> {
    let fig = TimeFigure {
        trace,
        title,
        grid,
        panels,
    };
    render(path, (WIDTH_PX, HEIGHT_PX), &fig)
}

impl Figure for TimeFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        format: ImageFormat,
    ) -> Result<(), String> {
        let panels = self.panels;
        // Time axis: the run's span, no padding.
        let (lo, hi) = self
            .trace
            .t_s
            .iter()
            .filter(|t| t.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &t| {
                (lo.min(t), hi.max(t))
            });
        let t_range = if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi > lo {
            finite_range(lo, hi)
        } else {
            finite_range(lo - 0.5, hi + 0.5)
        };
        let body = root
            .margin(16, 8, 8, 8)
            .titled(self.title, (FONT, TITLE_PX))
            .map_err(|e| e.to_string())?;
        // One legend for the figure, above the panels: every curve label of every panel,
        // once, in order of appearance; a curve with no finite sample in any panel is
        // marked "(no data)".
        let mut items: Vec<(String, RGBColor, Dash)> = Vec::new();
        let mut seen: Vec<&str> = Vec::new();
        for s in panels.iter().flat_map(|p| &p.series) {
            if seen.contains(&s.label.as_str()) {
                continue;
            }
            seen.push(&s.label);
            let empty = panels
                .iter()
                .flat_map(|p| &p.series)
                .filter(|o| o.label == s.label)
                .all(|o| o.segments.is_empty());
            items.push((legend_label(&s.label, empty), s.color, s.dash));
        }
        let labels: Vec<&str> = items.iter().map(|i| i.0.as_str()).collect();
        let (w, _) = body.dim_in_pixel();
        let layout = LEGEND.layout(&body, &labels, WIDTH_PX as i32 - 40, w as i32);
        let (legend, body) = body.split_vertically(LEGEND.height(&layout) + 8);
        LEGEND.draw(&legend, &labels, &layout, 0, |area, k, (x, y)| {
            let (_, color, dash) = items[k];
            let line = vec![(x, y), (x + LEGEND.line_px, y)];
            let style = color.stroke_width(LINE_PX);
            match dash.pattern() {
                None => area.draw(&PathElement::new(line, style)),
                Some((d, g)) => area.draw(&DashedPathElement::new(line, d, g, style)),
            }
            .map_err(|e| e.to_string())
        })?;
        let areas = body.split_evenly(self.grid);
        for (area, panel) in areas.iter().zip(panels) {
            draw_panel(area, panel, t_range, format)?;
        }
        Ok(())
    }
}

/// `(t, f(i))` for every sample the trace has both of.
fn xy<'a, T>(
    trace: &'a Trace,
    v: &'a [T],
    f: impl Fn(&T) -> f64 + 'a,
) -> impl Iterator<Item = (f64, f64)> + 'a {
    trace.t_s.iter().zip(v).map(move |(&t, x)| (t, f(x)))
}

/// Plots the tool-point position: three stacked panels x, y, z (m) against time (s),
/// each with the desired `p_d`, the impedance reference `p_r` and the actual (true) `p`.
///
/// # Errors
/// [`PlotError`] when the font cannot be registered or the image cannot be drawn
/// or written.
pub fn plot_position(trace: &Trace, path: &Path, title: &str) -> Result<(), PlotError> {
    let panels: Vec<Panel> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(k, axis)| Panel {
            y_desc: format!("{axis} (m)"),
            x_desc: k == 2,
            series: vec![
                Series::new(
                    "p (actual)",
                    BLUE,
                    Dash::Solid,
                    xy(trace, &trace.p_m, |v| v[k]),
                ),
                Series::new(
                    "p_r (impedance reference)",
                    ORANGE,
                    Dash::Dashed,
                    xy(trace, &trace.p_r_m, |v| v[k]),
                ),
                Series::new(
                    "p_d (desired)",
                    INK,
                    Dash::Dotted,
                    xy(trace, &trace.p_d_m, |v| v[k]),
                ),
            ],
        })
        .collect();
    draw_figure(trace, path, title, (3, 1), &panels)
}

/// Plots the normal force (N) against time (s): the true normal contact force, the
/// pressing force `−F_int,z` true and as the controller measured it (negated so that all
/// curves share the sign of the contact force: `F_int,z < 0` when pressing down), and the
/// desired force `F_des` where it is defined.
///
/// # Errors
/// [`PlotError`] when the font cannot be registered or the image cannot be drawn
/// or written.
pub fn plot_force(trace: &Trace, path: &Path, title: &str) -> Result<(), PlotError> {
    let mut panel = Panel {
        y_desc: "normal force (N)".to_owned(),
        x_desc: true,
        // Drawn in this order: the (noisy) measurement underneath.
        series: vec![
            Series::new(
                "−F_int,z (measured by the controller)",
                GREEN,
                Dash::Solid,
                xy(trace, &trace.f_int_meas, |w| -w[2]),
            ),
            Series::new(
                "contact normal force (true)",
                BLUE,
                Dash::Dashed,
                xy(trace, &trace.contact_normal_n, |&f| f),
            ),
            Series::new(
                "−F_int,z (true)",
                VERMILION,
                Dash::Short,
                xy(trace, &trace.f_int_true, |w| -w[2]),
            ),
        ],
    };
    // the desired force only where the run has one (force tracking)
    if trace.f_des_n.iter().any(|f| f.is_finite()) {
        panel.series.push(Series::new(
            "F_des (desired)",
            INK,
            Dash::Dotted,
            xy(trace, &trace.f_des_n, |&f| f),
        ));
    }
    draw_figure(trace, path, title, (1, 1), &[panel])
}

/// The colours of the cases of [`plot_cases`], in order (then repeated).
const CASE_COLORS: [RGBColor; 6] = [BLUE, VERMILION, GREEN, ORANGE, PURPLE, SKY];

/// Plots the named cases of one scenario side by side against time (s): the
/// true normal contact force of each (with the first case's desired force,
/// where defined), and each case's tracking error ‖p − p_d‖ (m). The time axis
/// is the first case's.
///
/// # Errors
/// [`PlotError`] when there is no case, the font cannot be registered or the
/// image cannot be drawn or written.
pub fn plot_cases(cases: &[(&str, &Trace)], path: &Path, title: &str) -> Result<(), PlotError> {
    let Some((_, first)) = cases.first() else {
        return Err(PlotError::Draw {
            path: path.to_owned(),
            msg: "no case to plot".into(),
        });
    };
    let color = |i: usize| CASE_COLORS[i % CASE_COLORS.len()];
    let mut force: Vec<Series> = cases
        .iter()
        .enumerate()
        .map(|(i, (label, tr))| {
            Series::new(
                label,
                color(i),
                Dash::Solid,
                xy(tr, &tr.contact_normal_n, |&f| f),
            )
        })
        .collect();
    if first.f_des_n.iter().any(|f| f.is_finite()) {
        force.push(Series::new(
            "F_des (desired)",
            INK,
            Dash::Dotted,
            xy(first, &first.f_des_n, |&f| f),
        ));
    }
    let error = cases
        .iter()
        .enumerate()
        .map(|(i, (label, tr))| {
            let e: Vec<(f64, f64)> = tr
                .t_s
                .iter()
                .zip(tr.p_m.iter().zip(&tr.p_d_m))
                .map(|(&t, (p, d))| (t, (p - d).norm()))
                .collect();
            Series::new(label, color(i), Dash::Solid, e)
        })
        .collect();
    let panels = [
        Panel {
            y_desc: "contact normal force (N)".to_owned(),
            x_desc: false,
            series: force,
        },
        Panel {
            y_desc: "tracking error ‖p − p_d‖ (m)".to_owned(),
            x_desc: true,
            series: error,
        },
    ];
    draw_figure(first, path, title, (2, 1), &panels)
}

/// Plots the sensor-frame wrench against time (s), true (ideal sensor) against the
/// reading delivered to the controller: six panels, forces Fx, Fy, Fz (N) on the left,
/// moments Tx, Ty, Tz (N·m) on the right.
///
/// # Errors
/// [`PlotError`] when the font cannot be registered or the image cannot be drawn
/// or written.
pub fn plot_wrench_true_vs_measured(
    trace: &Trace,
    path: &Path,
    title: &str,
) -> Result<(), PlotError> {
    // Row-major 3 × 2 layout: row r holds force axis r and moment axis r.
    let names = [
        "Fx (N)",
        "Tx (N·m)",
        "Fy (N)",
        "Ty (N·m)",
        "Fz (N)",
        "Tz (N·m)",
    ];
    let panels: Vec<Panel> = (0..6)
        .map(|cell| {
            let (row, col) = (cell / 2, cell % 2);
            let k = row + 3 * col;
            Panel {
                y_desc: names[cell].to_owned(),
                x_desc: row == 2,
                // The (noisy) measurement underneath the truth.
                series: vec![
                    Series::new(
                        "measured (delivered to the controller)",
                        ORANGE,
                        Dash::Solid,
                        xy(trace, &trace.ft_meas, |w| w[k]),
                    ),
                    Series::new(
                        "true (ideal sensor)",
                        BLUE,
                        Dash::Dashed,
                        xy(trace, &trace.ft_true, |w| w[k]),
                    ),
                ],
            }
        })
        .collect();
    draw_figure(trace, path, title, (3, 2), &panels)
}

/// The translational impedance residual of every sample,
/// ‖M_d Δẍ + B_d Δẋ + K_d Δx − F_int‖ (N) with Δ = desired − true, in the task frame of
/// `target` on its active axes, with the true `F_int`: the per-sample quantity whose RMS
/// over the contact phase is the metric `imp_resid_rms_n`. The accelerations are the
/// trace's, or central differences of its velocities when it has none. Empty when the
/// trace lacks positions, velocities or `F_int`.
#[must_use]
pub fn impedance_residual(trace: &Trace, target: &MetricsConfig) -> Vec<f64> {
    let n = trace.len();
    let lens = [
        trace.p_d_m.len(),
        trace.v_d_m_s.len(),
        trace.p_m.len(),
        trace.v_m_s.len(),
        trace.f_int_true.len(),
    ];
    if lens.iter().any(|&l| l != n) {
        return Vec::new();
    }
    let accel = |a: &[nalgebra::Vector3<f64>], v: &[nalgebra::Vector3<f64>]| {
        if a.len() == n {
            a.to_vec()
        } else {
            implab_core::record::read::derivative(&trace.t_s, v)
        }
    };
    let a_d = accel(&trace.a_d_m_s2, &trace.v_d_m_s);
    let a = accel(&trace.a_m_s2, &trace.v_m_s);
    let r = target.task_rot.inverse();
    let mask = nalgebra::Vector3::from_fn(|k, _| if target.active[k] { 1.0 } else { 0.0 });
    (0..n)
        .map(|i| {
            let f = trace.f_int_true[i].fixed_rows::<3>(0).into_owned();
            let e = target.m_d.component_mul(&(r * (a_d[i] - a[i])))
                + target
                    .b_d
                    .component_mul(&(r * (trace.v_d_m_s[i] - trace.v_m_s[i])))
                + target
                    .k_d
                    .component_mul(&(r * (trace.p_d_m[i] - trace.p_m[i])))
                - r * f;
            e.component_mul(&mask).norm()
        })
        .collect()
}

/// Plots the impedance error against time (s) without a target impedance: the
/// inner-loop error ‖p − p_r‖ (mm) and, in the second panel, only ‖F_int‖; the impedance
/// residual needs the target impedance and shows as "(no data)". Use
/// [`plot_impedance_error_with`] to draw it.
///
/// # Errors
/// [`PlotError`] when the font cannot be registered or the image cannot be drawn
/// or written.
pub fn plot_impedance_error(trace: &Trace, path: &Path, title: &str) -> Result<(), PlotError> {
    plot_impedance_error_with(trace, None, path, title)
}

/// Plots the impedance error against time (s) in two panels:
/// - the inner-loop error ‖p − p_r‖ (mm), true position against the impedance reference
///   (what `imp_track_rms_m` averages over the contact phase);
/// - the translational impedance residual ‖M_d Δẍ + B_d Δẋ + K_d Δx − F_int‖ (N),
///   Δ = desired − true, on the active axes of `target` in its task frame, as
///   `imp_resid_rms_n` defines it (with the true `F_int`), beside ‖F_int‖ on the same
///   axes for scale. The residual needs `target` (it shows as "(no data)" without one);
///   the accelerations are the trace's, or central differences of its velocities when
///   the trace has none (as after [`implab_core::record::read::read_csv`]).
///
/// Unlike the metric, the curves cover the whole run, free phase included.
///
/// # Errors
/// [`PlotError`] when the font cannot be registered or the image cannot be drawn
/// or written.
pub fn plot_impedance_error_with(
    trace: &Trace,
    target: Option<&MetricsConfig>,
    path: &Path,
    title: &str,
) -> Result<(), PlotError> {
    let inner = Series::new(
        "‖p − p_r‖ (inner-loop error)",
        BLUE,
        Dash::Solid,
        trace
            .t_s
            .iter()
            .zip(trace.p_m.iter().zip(&trace.p_r_m))
            .map(|(&t, (p, r))| (t, 1e3 * (p - r).norm())),
    );
    let mask =
        |active: [bool; 3]| nalgebra::Vector3::from_fn(|k, _| if active[k] { 1.0 } else { 0.0 });
    let active = target.map_or([true; 3], |c| c.active);
    let to_task = target.map(|c| c.task_rot.inverse());
    let force: Vec<(f64, f64)> = trace
        .t_s
        .iter()
        .zip(&trace.f_int_true)
        .map(|(&t, w)| {
            let f = w.fixed_rows::<3>(0).into_owned();
            let f = to_task.map_or(f, |r| r * f);
            (t, f.component_mul(&mask(active)).norm())
        })
        .collect();
    let resid: Vec<(f64, f64)> = target.map_or_else(Vec::new, |cfg| {
        trace
            .t_s
            .iter()
            .copied()
            .zip(impedance_residual(trace, cfg))
            .collect()
    });
    let panels = [
        Panel {
            y_desc: "‖p − p_r‖ (mm)".to_owned(),
            x_desc: false,
            series: vec![inner],
        },
        Panel {
            y_desc: "force (N)".to_owned(),
            x_desc: true,
            series: vec![
                Series::new("‖F_int‖ (true)", INK, Dash::Dotted, force),
                Series::new("impedance residual", VERMILION, Dash::Solid, resid),
            ],
        },
    ];
    draw_figure(trace, path, title, (2, 1), &panels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector6};

    /// A 3 s run at 1 kHz: approach, contact from 1 s with a 10 N desired force, some
    /// NaN samples and an empty `p_r_m`.
    fn synthetic() -> Trace {
        let n = 3000;
        let mut tr = Trace::default();
        for i in 0..n {
            let t = i as f64 * 1e-3;
            let contact = t >= 1.0;
            let z = if contact { 0.1 - 0.01 } else { 0.2 - 0.11 * t };
            tr.t_s.push(t);
            tr.p_d_m.push(Vector3::new(
                0.4 + 0.01 * t,
                0.05 * (2.0 * t).sin(),
                z - 0.005,
            ));
            tr.p_m.push(Vector3::new(
                0.4 + 0.01 * t - 0.001,
                0.05 * (2.0 * t).sin(),
                z,
            ));
            let f = if contact {
                10.0 + 4.0 * (-(t - 1.0) / 0.05).exp() * (60.0 * (t - 1.0)).sin()
            } else {
                0.0
            };
            let noise = 0.3 * (1234.5 * t).sin();
            tr.contact_normal_n.push(f);
            tr.f_int_true
                .push(Vector6::new(0.5, -0.2, -f, 0.01, 0.02, 0.0));
            tr.f_int_meas
                .push(Vector6::new(0.5, -0.2, -f + noise, 0.01, 0.02, 0.0));
            tr.f_des_n.push(if contact { 10.0 } else { f64::NAN });
            tr.ft_true.push(Vector6::new(
                0.5,
                -0.2,
                f,
                0.1 * f * 0.01,
                -0.05 * f * 0.01,
                0.001,
            ));
            tr.ft_meas.push(Vector6::new(
                0.5 + noise,
                -0.2 + noise,
                f + noise,
                0.001 * f + 0.01 * noise,
                -0.0005 * f,
                0.001,
            ));
        }
        tr.p_m[1500].y = f64::NAN;
        tr.ft_meas[2000][2] = f64::INFINITY;
        tr
    }

    fn out(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("implab-plot-{}-{name}.png", std::process::id()))
    }

    /// Checks the PNG signature, the IHDR size and the file size, then deletes it.
    fn check_png(path: &Path) {
        let bytes = std::fs::read(path).expect("PNG written");
        assert!(bytes.len() > 10_000, "{} bytes only", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), (WIDTH_PX, HEIGHT_PX));
        assert_eq!(&bytes[bytes.len() - 8..bytes.len() - 4], b"IEND");
        if std::env::var_os("IMPLAB_KEEP_PLOTS").is_none() {
            std::fs::remove_file(path).unwrap();
        }
    }

    #[test]
    fn plots_a_synthetic_trace() {
        let tr = synthetic();
        let p = out("position");
        plot_position(&tr, &p, "Position: synthetic press").unwrap();
        check_png(&p);
        let p = out("force");
        plot_force(&tr, &p, "Normal force: synthetic press").unwrap();
        check_png(&p);
        let p = out("wrench");
        plot_wrench_true_vs_measured(&tr, &p, "Sensor wrench: true vs measured").unwrap();
        check_png(&p);
        let p = out("imp_error");
        plot_impedance_error(&tr, &p, "Impedance error: synthetic press").unwrap();
        check_png(&p);
        // SVG by extension: vector text, one polyline per unbroken curve stretch.
        let p = out("force").with_extension("svg");
        assert_eq!(ImageFormat::from_path(&p), ImageFormat::Svg);
        assert_eq!(ImageFormat::from_path(Path::new("a.SVG")), ImageFormat::Svg);
        assert_eq!(ImageFormat::from_path(Path::new("a.png")), ImageFormat::Png);
        assert_eq!(ImageFormat::from_path(Path::new("a")), ImageFormat::Png);
        plot_force(&tr, &p, "Normal force: synthetic press").unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("<svg") || text.starts_with("<?xml"));
        assert!(text.contains("<text") && text.trim_end().ends_with("</svg>"));
        assert!(text.len() > 10_000);
        std::fs::remove_file(&p).unwrap();
    }

    #[test]
    fn residual_is_the_metric_per_sample() {
        // A press with a wrong impedance: the RMS of the plotted residual over the
        // contact phase is the metric.
        let mut tr = Trace::default();
        for i in 0..1500 {
            let t = i as f64 * 1e-3;
            let c = t >= 0.5;
            let dz = if c {
                0.01 + 0.002 * (9.0 * t).sin()
            } else {
                0.0
            };
            tr.t_s.push(t);
            tr.p_d_m.push(Vector3::new(0.5, 0.0, 0.1 - dz));
            tr.p_r_m.push(Vector3::new(0.5, 0.0, 0.1));
            tr.p_m.push(Vector3::new(0.5 + 1e-4 * t, 0.0, 0.1));
            tr.v_d_m_s
                .push(Vector3::new(0.0, 0.0, 0.018 * (9.0 * t).cos()));
            tr.v_m_s.push(Vector3::new(1e-4, 0.0, 0.0));
            tr.a_d_m_s2.push(Vector3::zeros());
            tr.a_m_s2.push(Vector3::zeros());
            let f = if c { 10.0 + (5.0 * t).sin() } else { 0.0 };
            tr.f_int_true
                .push(Vector6::new(0.1, 0.0, -f, 0.0, 0.0, 0.0));
            tr.contact_normal_n.push(f);
        }
        let mut cfg = MetricsConfig::new(
            Vector3::repeat(2.0),
            Vector3::repeat(600.0),
            Vector3::repeat(1000.0),
        );
        cfg.active = [false, false, true];
        let r = impedance_residual(&tr, &cfg);
        assert_eq!(r.len(), tr.len());
        let contact: Vec<f64> = r
            .iter()
            .zip(&tr.contact_normal_n)
            .filter(|(_, &f)| f > implab_core::metrics::DEFAULT_CONTACT_THRESHOLD_N)
            .map(|(x, _)| *x)
            .collect();
        let rms = (contact.iter().map(|x| x * x).sum::<f64>() / contact.len() as f64).sqrt();
        let want = implab_core::metrics::compute(&tr, &cfg, &[], None).imp_resid_rms_n;
        assert!(rms > 1.0, "{rms}");
        assert!((rms - want.value).abs() < 1e-9 * rms, "{rms} vs {want:?}");
        // Without accelerations they come from the velocities.
        tr.a_m_s2.clear();
        assert_eq!(impedance_residual(&tr, &cfg).len(), tr.len());
        tr.v_m_s.pop();
        assert!(impedance_residual(&tr, &cfg).is_empty());
    }

    #[test]
    fn empty_trace_still_plots() {
        let tr = Trace::default();
        let p = out("empty");
        plot_force(&tr, &p, "empty").unwrap();
        check_png(&p);
    }

    #[test]
    fn a_failed_write_is_the_systems_error_in_both_formats() {
        let dir = std::env::temp_dir().join("implab-no-such-dir-for-plot-test");
        for name in ["x.png", "x.svg"] {
            let p = dir.join(name);
            let e = plot_position(&synthetic(), &p, "x").unwrap_err();
            let PlotError::Write { path, source } = &e else {
                panic!("{name}: {e}");
            };
            assert_eq!(path, &p);
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound, "{e}");
            // the system's words, once, and no debug formatting
            let text = e.to_string();
            assert!(text.contains("os error"), "{text}");
            assert!(
                !text.contains("Custom {") && !text.contains("IoError("),
                "{text}"
            );
        }
    }

    #[test]
    fn dashes_follow_the_screen_length() {
        // Identity pixel map; a 100 px line in 20 px dashes with 10 px gaps.
        let pts = [(0.0, 0.0), (40.0, 0.0), (100.0, 0.0)];
        let pieces = stroke_pieces(&pts, |p| *p, Some((20, 10)));
        let on: f64 = pieces.iter().map(|[a, b]| b.0 - a.0).sum();
        // Dashes 0–20, 30–40 + 40–50, 60–80, 90–100.
        assert!((on - 70.0).abs() < 1e-9, "{pieces:?}");
        assert_eq!(pieces[0], [(0.0, 0.0), (20.0, 0.0)]);
        assert_eq!(pieces.last().unwrap(), &[(90.0, 0.0), (100.0, 0.0)]);
        assert_eq!(stroke_pieces(&pts, |p| *p, None).len(), 2);
    }

    #[test]
    fn decimation_keeps_peaks() {
        let mut pts: Vec<(f64, f64)> = (0..100_000).map(|i| (f64::from(i), 0.0)).collect();
        pts[54_321].1 = 7.0;
        pts[77_777].1 = -3.0;
        let d = decimate(pts);
        assert!(d.len() <= MAX_POINTS + 2);
        assert!(d.contains(&(54_321.0, 7.0)));
        assert!(d.contains(&(77_777.0, -3.0)));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
