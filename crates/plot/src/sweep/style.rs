//! The drawing style shared by the sweep plots: one colour, dash and marker per group,
//! markers, the legend's samples, the caption and the mesh.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{Dash, FONT, INK};

use super::axis::Ticked;
use super::{DESC_PX, GRID, GRID_LIGHT, LEGEND, LINE_PX, MARKER_R, TICK_PX};

/// Marker shapes, one per group.
#[derive(Debug, Clone, Copy)]
pub(super) enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Pentagon,
}

/// Colour, dash and marker of group `k`.
pub(super) fn group_style(k: usize) -> (RGBColor, Dash, Marker) {
    const COLORS: [RGBColor; 7] = [
        crate::BLUE,
        crate::VERMILION,
        crate::GREEN,
        crate::ORANGE,
        crate::SKY,
        crate::PURPLE,
        INK,
    ];
    const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Short, Dash::Dotted];
    const MARKERS: [Marker; 6] = [
        Marker::Circle,
        Marker::Square,
        Marker::TriangleUp,
        Marker::Diamond,
        Marker::TriangleDown,
        Marker::Pentagon,
    ];
    (
        COLORS[k % COLORS.len()],
        DASHES[k % DASHES.len()],
        MARKERS[k % MARKERS.len()],
    )
}

/// Vertices of a marker of radius `r` around the origin, px (`None` for a circle).
fn marker_shape(m: Marker, r: f64) -> Option<Vec<(f64, f64)>> {
    let poly = |n: usize, rot: f64, scale: f64| {
        (0..n)
            .map(|k| {
                let a = rot + std::f64::consts::TAU * k as f64 / n as f64;
                (scale * r * a.cos(), scale * r * a.sin())
            })
            .collect()
    };
    use std::f64::consts::FRAC_PI_2;
    match m {
        Marker::Circle => None,
        Marker::Square => Some(vec![
            (-0.9 * r, -0.9 * r),
            (0.9 * r, -0.9 * r),
            (0.9 * r, 0.9 * r),
            (-0.9 * r, 0.9 * r),
        ]),
        Marker::TriangleUp => Some(poly(3, -FRAC_PI_2, 1.25)),
        Marker::TriangleDown => Some(poly(3, FRAC_PI_2, 1.25)),
        Marker::Diamond => Some(poly(4, -FRAC_PI_2, 1.25)),
        Marker::Pentagon => Some(poly(5, -FRAC_PI_2, 1.1)),
    }
}

/// Draws a marker centred at pixel `(x, y)` of `area` (pixel coordinates): filled with
/// `color`, with a white rim that keeps it apart from lines and other markers.
pub(super) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    m: Marker,
    color: RGBColor,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    for (r, c) in [(MARKER_R + 2.5, WHITE), (MARKER_R, color)] {
        match marker_shape(m, r) {
            None => area
                .draw(&Circle::new((x, y), r.round() as i32, c.filled()))
                .map_err(e)?,
            Some(pts) => {
                let pts: Vec<(i32, i32)> = pts
                    .iter()
                    .map(|(dx, dy)| (x + dx.round() as i32, y + dy.round() as i32))
                    .collect();
                area.draw(&Polygon::new(pts, c.filled())).map_err(e)?;
            }
        }
    }
    Ok(())
}

/// One legend entry: label, colour, line style (`None`: the marker alone) and marker.
#[derive(Debug, Clone)]
pub(super) struct LegendEntry {
    pub(super) label: String,
    pub(super) color: RGBColor,
    pub(super) dash: Option<Dash>,
    pub(super) marker: Marker,
}

/// Draws the sample of a legend entry from `(x, y)`: its line (if any) with its marker
/// in the middle.
pub(super) fn draw_legend_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entry: &LegendEntry,
    (x, y): (i32, i32),
) -> Result<(), String> {
    if let Some(dash) = entry.dash {
        let pts = [
            (f64::from(x), f64::from(y)),
            (f64::from(x + LEGEND.line_px), f64::from(y)),
        ];
        let style = entry.color.stroke_width(LINE_PX);
        for [a, b] in crate::stroke_pieces(&pts, |p| *p, dash.pattern()) {
            let p = |q: (f64, f64)| (q.0.round() as i32, q.1.round() as i32);
            area.draw(&PathElement::new(vec![p(a), p(b)], style))
                .map_err(|e| e.to_string())?;
        }
    }
    draw_marker(area, (x + LEGEND.line_px / 2, y), entry.marker, entry.color)
}

/// Draws centred text lines at the top of `area`; returns the height used, px.
pub(super) fn draw_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[(String, u32, RGBColor)],
) -> Result<i32, String> {
    let (w, _) = area.dim_in_pixel();
    let mut y = 0;
    for (text, size, color) in lines {
        let font = (FONT, *size)
            .into_font()
            .color(color)
            .pos(Pos::new(HPos::Center, VPos::Top));
        area.draw(&Text::new(text.as_str(), (w as i32 / 2, y), font))
            .map_err(|e| e.to_string())?;
        y += *size as i32 * 13 / 10;
    }
    Ok(y)
}

/// The mesh style shared by the charts: light grid, thick axes, large labels.
pub(super) fn style_mesh<'a, DB: DrawingBackend>(
    mesh: &mut plotters::chart::MeshStyle<'a, '_, Ticked, Ticked, DB>,
) {
    mesh.axis_desc_style((FONT, DESC_PX))
        .label_style((FONT, TICK_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(GRID_LIGHT.stroke_width(1))
        .axis_style(INK.stroke_width(2))
        .set_all_tick_mark_size(8)
        .x_labels(64)
        .y_labels(64);
}
