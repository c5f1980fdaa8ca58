//! Bode plot of the rendered impedance: the target `Z_d` against one or several
//! rendered curves (one per inner loop when a sweep compares them) and their linear
//! predictions, over a log frequency axis, in five panels sharing it:
//!
//! 1. |Z| in dB re 1 N/m;
//! 2. ∠Z in degrees, unwrapped along frequency (a smooth rise through 180° stays a
//!    rise), each curve shifted by whole turns to start within half a turn of the
//!    target;
//! 3. the magnitude error 20 log10 |Z/Z_d| (dB) with the ±1 dB band of `z_band_hz`
//!    shaded;
//! 4. the phase error ∠Z − ∠Z_d (degrees, unwrapped) with the ±10° band shaded;
//! 5. the coherence γ² with the 0.9 gate of the judged bins.
//!
//! A measured curve is a thick line of its colour and dash with a marker at every
//! bin; its prediction a thin dashed line drawn over it (vermilion beside a single
//! curve, the curve's own colour among several); the target a black dashed line. The legend above
//! the panels shows each entry in its own style, before its label. PNG or SVG by
//! extension.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{
    ensure_font, polylines, render, stroke_pieces, Dash, Figure, ImageFormat, Legend, PlotError,
    BLUE, FONT, GREEN, INK, LINE_PX, ORANGE, PURPLE, SKY, VERMILION, WIDTH_PX,
};
use implab_core::frf::{CsvRow, BAND_MAG_DB, BAND_PHASE_DEG, MIN_COHERENCE};

const COLORS: [RGBColor; 6] = [BLUE, VERMILION, GREEN, ORANGE, SKY, PURPLE];
const DASHES: [Dash; 4] = [Dash::Solid, Dash::Short, Dash::Dotted, Dash::Solid];
/// Height of the Bode figure, px (five panels).
const HEIGHT_PX: u32 = 2000;
/// Width of a prediction's line, px.
const PRED_PX: u32 = 3;
/// Radius of a measured bin's marker, px.
const MARKER_PX: i32 = 6;
/// Shade of the tolerance bands.
const BAND_FILL: RGBColor = RGBColor(228, 228, 228);
const GRID: RGBColor = RGBColor(215, 215, 215);

/// One curve of a Bode plot: its label and the rows of its `frf.csv`.
pub type Curve = (String, Vec<CsvRow>);

/// Draws the Bode plot of `curves` (label and the rows of its `frf.csv`) against the
/// target of the first curve, to `path`.
///
/// # Errors
/// [`PlotError`] when the image cannot be written.
pub fn plot_bode(curves: &[Curve], path: &Path, title: &str) -> Result<(), PlotError> {
    ensure_font()?;
    render(path, (WIDTH_PX, HEIGHT_PX), &Bode { curves, title })
}

/// The curves of one Bode plot.
struct Bode<'a> {
    curves: &'a [Curve],
    title: &'a str,
}

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// `deg` unwrapped along the sequence (each step within ±180°), then shifted by whole
/// turns so that its first finite value is within 180° of `near`.
#[must_use]
pub fn unwrap_deg(deg: &[f64], near: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(deg.len());
    let mut prev: Option<f64> = None;
    for &d in deg {
        if !d.is_finite() {
            out.push(f64::NAN);
            continue;
        }
        let v = match prev {
            Some(p) => d + 360.0 * ((p - d) / 360.0).round(),
            None if near.is_finite() => d + 360.0 * ((near - d) / 360.0).round(),
            None => d,
        };
        out.push(v);
        prev = Some(v);
    }
    out
}

/// A line of one panel: its points (non-finite ones break it), colour, dash, width
/// and whether its bins carry markers.
struct Line {
    pts: Vec<(f64, f64)>,
    color: RGBColor,
    dash: Dash,
    width: u32,
    markers: bool,
}

/// The values one curve contributes to the panels, in panel order.
struct Traced {
    f: Vec<f64>,
    mag: Vec<f64>,
    phase: Vec<f64>,
    mag_err: Vec<f64>,
    phase_err: Vec<f64>,
    coherence: Vec<f64>,
}

fn trace_of(
    rows: &[CsvRow],
    mag: impl Fn(&CsvRow) -> f64,
    phase: impl Fn(&CsvRow) -> f64,
) -> Traced {
    let target: Vec<f64> = rows.iter().map(|r| r.z_d_phase_deg).collect();
    let target = unwrap_deg(&target, f64::NAN);
    let raw: Vec<f64> = rows.iter().map(&phase).collect();
    let phase = unwrap_deg(&raw, target.first().copied().unwrap_or(f64::NAN));
    let err_raw: Vec<f64> = rows
        .iter()
        .zip(&phase)
        .zip(&target)
        .map(|((_, p), t)| p - t)
        .collect();
    let phase_err = unwrap_deg(&err_raw, 0.0);
    Traced {
        f: rows.iter().map(|r| r.f_hz.log10()).collect(),
        mag: rows.iter().map(|r| db(mag(r))).collect(),
        phase,
        mag_err: rows.iter().map(|r| db(mag(r) / r.z_d_mag)).collect(),
        phase_err,
        coherence: rows.iter().map(|r| r.coherence).collect(),
    }
}

/// One panel: its axis title, lines, a shaded band `±band` (with its label), and
/// whether it carries the frequency axis's description.
struct Panel {
    y_desc: &'static str,
    lines: Vec<Line>,
    band: Option<(f64, f64)>,
    gate: Option<f64>,
    bottom: bool,
}

fn y_range(panel: &Panel) -> (f64, f64) {
    let (mut lo, mut hi) = panel
        .lines
        .iter()
        .flat_map(|l| l.pts.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if let Some((a, b)) = panel.band {
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if let Some(g) = panel.gate {
        lo = lo.min(g);
        hi = hi.max(1.0);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(if panel.gate.is_some() { 0.01 } else { 0.5 });
    (lo - pad, hi + pad)
}

fn tick(v: f64, span: f64) -> String {
    let dec = if span >= 20.0 {
        0
    } else if span >= 2.0 {
        1
    } else if span >= 0.2 {
        2
    } else {
        3
    };
    format!("{v:.dec$}").replace('-', "−")
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    (f0, f1): (f64, f64),
    format: ImageFormat,
) -> Result<(), String> {
    let (y0, y1) = y_range(panel);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(36)
        .x_label_area_size(if panel.bottom { 100 } else { 46 })
        .y_label_area_size(190)
        .build_cartesian_2d(f0..f1, y0..y1)
        .map_err(|e| e.to_string())?;
    let x_fmt = |v: &f64| {
        let f = 10f64.powf(*v);
        if f >= 10.0 {
            format!("{f:.0}")
        } else {
            format!("{f:.1}")
        }
    };
    let span = y1 - y0;
    let y_fmt = |v: &f64| tick(*v, span);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(panel.y_desc)
        .axis_desc_style((FONT, 36))
        .label_style((FONT, 30))
        .light_line_style(TRANSPARENT)
        .bold_line_style(GRID.stroke_width(1))
        .axis_style(INK.stroke_width(2))
        .x_labels(8)
        .y_labels(5)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    if panel.bottom {
        mesh.x_desc("frequency (Hz, log scale)");
    }
    mesh.draw().map_err(|e| e.to_string())?;
    if let Some((a, b)) = panel.band {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(f0, a), (f1, b)],
                BAND_FILL.filled(),
            )))
            .map_err(|e| e.to_string())?;
        for y in [a, b] {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(f0, y), (f1, y)],
                    RGBColor(150, 150, 150).stroke_width(2),
                )))
                .map_err(|e| e.to_string())?;
        }
    }
    if let Some(g) = panel.gate {
        let pieces = stroke_pieces(
            &[(f0, g), (f1, g)],
            |p| {
                let (x, y) = chart.backend_coord(p);
                (f64::from(x), f64::from(y))
            },
            Dash::Dashed.pattern(),
        );
        chart
            .draw_series(
                polylines(pieces, format)
                    .into_iter()
                    .map(|l| PathElement::new(l, RGBColor(120, 120, 120).stroke_width(2))),
            )
            .map_err(|e| e.to_string())?;
    }
    for line in &panel.lines {
        let style = line.color.stroke_width(line.width);
        // finite stretches, each stroked in the line's dash
        for seg in line
            .pts
            .split(|p| !(p.0.is_finite() && p.1.is_finite()))
            .filter(|s| !s.is_empty())
        {
            let pieces = stroke_pieces(
                seg,
                |p| {
                    let (x, y) = chart.backend_coord(p);
                    (f64::from(x), f64::from(y))
                },
                line.dash.pattern(),
            );
            chart
                .draw_series(
                    polylines(pieces, format)
                        .into_iter()
                        .map(|l| PathElement::new(l, style)),
                )
                .map_err(|e| e.to_string())?;
        }
        if line.markers {
            chart
                .draw_series(
                    line.pts
                        .iter()
                        .filter(|p| p.1.is_finite())
                        .map(|&p| Circle::new(p, MARKER_PX, line.color.filled())),
                )
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// A legend entry: label, colour, dash, width, marker.
type Entry = (String, RGBColor, Dash, u32, bool);

impl Bode<'_> {
    /// The legend's entries and the five panels.
    fn panels(&self) -> (Vec<Entry>, Vec<Panel>) {
        let mut entries: Vec<Entry> = Vec::new();
        let mut p: Vec<Panel> = [
            "|Z| (dB re 1 N/m)",
            "∠Z (°)",
            "|Z|/|Z_d| (dB)",
            "∠Z − ∠Z_d (°)",
            "coherence γ²",
        ]
        .iter()
        .enumerate()
        .map(|(k, &y_desc)| Panel {
            y_desc,
            lines: Vec::new(),
            band: match k {
                2 => Some((-BAND_MAG_DB, BAND_MAG_DB)),
                3 => Some((-BAND_PHASE_DEG, BAND_PHASE_DEG)),
                _ => None,
            },
            gate: (k == 4).then_some(MIN_COHERENCE),
            bottom: k == 4,
        })
        .collect();
        if let Some((_, rows)) = self.curves.first() {
            let t = trace_of(rows, |r| r.z_d_mag, |r| r.z_d_phase_deg);
            for (k, v) in [&t.mag, &t.phase].into_iter().enumerate() {
                p[k].lines.push(Line {
                    pts: t.f.iter().copied().zip(v.iter().copied()).collect(),
                    color: INK,
                    dash: Dash::Dashed,
                    width: LINE_PX,
                    markers: false,
                });
            }
            entries.push(("target Z_d".into(), INK, Dash::Dashed, LINE_PX, false));
        }
        let single = self.curves.len() == 1;
        for (i, (label, rows)) in self.curves.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let dash = DASHES[i % DASHES.len()];
            let m = trace_of(rows, |r| r.z_mag, |r| r.z_phase_deg);
            let measured = |v: &[f64]| Line {
                pts: m.f.iter().copied().zip(v.iter().copied()).collect(),
                color,
                dash,
                width: LINE_PX,
                markers: true,
            };
            for (k, v) in [&m.mag, &m.phase, &m.mag_err, &m.phase_err, &m.coherence]
                .into_iter()
                .enumerate()
            {
                p[k].lines.push(measured(v));
            }
            entries.push((
                if single {
                    format!("{label} (measured)")
                } else {
                    label.clone()
                },
                color,
                dash,
                LINE_PX,
                true,
            ));
            if rows.iter().any(|r| r.z_pred_mag.is_finite()) {
                let pc = if single { VERMILION } else { color };
                let pr = trace_of(rows, |r| r.z_pred_mag, |r| r.z_pred_phase_deg);
                for (k, v) in [&pr.mag, &pr.phase, &pr.mag_err, &pr.phase_err]
                    .into_iter()
                    .enumerate()
                {
                    p[k].lines.push(Line {
                        pts: pr.f.iter().copied().zip(v.iter().copied()).collect(),
                        color: pc,
                        dash: Dash::Dashed,
                        width: PRED_PX,
                        markers: false,
                    });
                }
                entries.push((
                    if single {
                        "predicted (sampled-data linear model)".into()
                    } else {
                        format!("{label}, predicted")
                    },
                    pc,
                    Dash::Dashed,
                    PRED_PX,
                    false,
                ));
            }
        }
        // the predictions are drawn last, thin, over the measurements they follow
        for panel in &mut p {
            panel.lines.sort_by_key(|l| l.width == PRED_PX);
        }
        (entries, p)
    }
}

/// The legend of the Bode figure.
const LEGEND: Legend = Legend {
    text_px: 32,
    line_px: 72,
    gap_px: 14,
    row_px: 44,
};

impl Figure for Bode<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        format: ImageFormat,
    ) -> Result<(), String> {
        let body = root
            .margin(12, 8, 8, 8)
            .titled(self.title, (FONT, 46))
            .map_err(|e| e.to_string())?;
        let (entries, panels) = self.panels();
        let labels: Vec<&str> = entries.iter().map(|e| e.0.as_str()).collect();
        let (w, _) = body.dim_in_pixel();
        let layout = LEGEND.layout(&body, &labels, w as i32 - 60, w as i32);
        let (legend, body) = body.split_vertically(LEGEND.height(&layout) + 10);
        LEGEND.draw(&legend, &labels, &layout, 0, |area, k, (x, y)| {
            let (_, color, dash, width, marker) = entries[k];
            let style = color.stroke_width(width);
            let pts = [
                (f64::from(x), f64::from(y)),
                (f64::from(x + LEGEND.line_px), f64::from(y)),
            ];
            for piece in stroke_pieces(&pts, |p| *p, dash.pattern()) {
                let line: Vec<(i32, i32)> = piece
                    .iter()
                    .map(|p| (p.0.round() as i32, p.1.round() as i32))
                    .collect();
                area.draw(&PathElement::new(line, style))
                    .map_err(|e| e.to_string())?;
            }
            if marker {
                area.draw(&Circle::new(
                    (x + LEGEND.line_px / 2, y),
                    MARKER_PX,
                    color.filled(),
                ))
                .map_err(|e| e.to_string())?;
            }
            Ok(())
        })?;
        let f_all: Vec<f64> = self
            .curves
            .iter()
            .flat_map(|(_, r)| r.iter().map(|r| r.f_hz.log10()))
            .filter(|v| v.is_finite())
            .collect();
        let lo = f_all.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = f_all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (f0, f1) = if lo.is_finite() && hi > lo {
            let pad = 0.03 * (hi - lo);
            (lo - pad, hi + pad)
        } else if lo.is_finite() {
            (lo - 0.1, lo + 0.1)
        } else {
            (0.0, 1.0)
        };
        // panel heights: the magnitude and the phase larger than the three below
        let (_, h) = body.dim_in_pixel();
        let shares = [0.27, 0.23, 0.16, 0.16, 0.18];
        let mut rest = body;
        for (k, panel) in panels.iter().enumerate() {
            let area = if k + 1 == panels.len() {
                rest.clone()
            } else {
                let (a, b) = rest.split_vertically((shares[k] * f64::from(h)) as i32);
                rest = b;
                a
            };
            draw_panel(&area, panel, (f0, f1), format)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(f: f64, i: f64) -> CsvRow {
        CsvRow {
            f_hz: f,
            z_mag: 1000.0 + f * f,
            z_phase_deg: 10.0 * i,
            z_d_mag: 1000.0 + 0.9 * f * f,
            z_d_phase_deg: 9.0 * i,
            coherence: 0.99,
            z_pred_mag: 1000.0 + 0.95 * f * f,
            z_pred_phase_deg: 9.5 * i,
            z_lin_mag: f64::NAN,
            z_lin_phase_deg: f64::NAN,
            rel_err: 0.01,
        }
    }

    #[test]
    fn unwrapping_keeps_a_rise_through_180_degrees() {
        // 170°, then −175° (= 185°) and −160° (= 200°): a rise, not a 345° drop
        let u = unwrap_deg(&[170.0, -175.0, -160.0, f64::NAN, -150.0], f64::NAN);
        assert_eq!(u[..3], [170.0, 185.0, 200.0]);
        assert!(u[3].is_nan());
        assert_eq!(u[4], 210.0);
        // shifted by whole turns to start near the reference
        let u = unwrap_deg(&[-179.0, -170.0], 175.0);
        assert_eq!(u, [181.0, 190.0]);
    }

    #[test]
    fn draws_png_and_svg() {
        let rows: Vec<CsvRow> = (1..=20).map(|i| row(i as f64 * 2.0, i as f64)).collect();
        let dir = std::env::temp_dir().join(format!("implab-bode-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for ext in ["png", "svg"] {
            let p = dir.join(format!("bode.{ext}"));
            plot_bode(
                &[
                    ("tdc".into(), rows.clone()),
                    ("joint_pd".into(), rows.clone()),
                ],
                &p,
                "test",
            )
            .unwrap();
            assert!(std::fs::metadata(&p).unwrap().len() > 1000);
            plot_bode(&[("rendered".into(), rows.clone())], &p, "one").unwrap();
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
