//! A metric against a swept parameter, one curve per group: the mean over the runs
//! with their min–max band (error bars on a categorical axis).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{Figure, ImageFormat};

use super::axis::{Axis, Quantity, Reference, Ticked};
use super::style::{
    draw_caption, draw_legend_sample, draw_marker, group_style, style_mesh, LegendEntry,
};
use super::summary::group_name;
use super::{
    aggregate, Group, PlotSweepError, Summary, Value, CAPTION_INK, CAPTION_PX, HEIGHT_PX, LEGEND,
    LINE_PX, WIDTH_PX,
};

/// The picture of [`plot_metric_vs_param`].
struct LineFigure {
    pub(super) groups: Vec<Group>,
    pub(super) x: Axis,
    pub(super) y: Axis,
    /// x coordinate of every level, per group (categorical x axes are dodged).
    pub(super) xs: Vec<Vec<f64>>,
}

/// Plots `metric` against `param`: one line per value of `group_by` (typically
/// `controller.inner`) through the means at each value of `param`, a shaded min–max band
/// (error bars on a categorical x axis), markers at the means, a legend counting what
/// was left out ("3 NaN", "1 diverged"; see the module docs). Means at an x where no
/// finite value is left are gaps in the line. PNG or SVG by the extension of `path`.
///
/// # Errors
/// [`PlotSweepError::NoColumn`] for unknown names, [`PlotSweepError::Plot`] when the
/// image cannot be drawn or written.
pub fn plot_metric_vs_param(
    summary: &Summary,
    metric: &str,
    param: &str,
    group_by: Option<&str>,
    path: &Path,
) -> Result<(), PlotSweepError> {
    let groups = aggregate(summary, metric, param, group_by)?;
    let levels = summary.levels(param);
    let pq = Quantity::of(param);
    let numeric_x = summary.is_numeric(param) == Some(true);
    let x = if numeric_x {
        let v: Vec<f64> = levels.iter().filter_map(Value::as_f64).collect();
        Axis::numeric(&pq, &v, true, Reference::Max)
    } else {
        let labels = levels.iter().map(|l| group_name(param, l)).collect();
        Axis::categorical(&pq.name, labels)
    };
    let ng = groups.len();
    let xs: Vec<Vec<f64>> = (0..ng)
        .map(|k| {
            levels
                .iter()
                .enumerate()
                .map(|(i, l)| match l.as_f64() {
                    Some(v) if numeric_x => x.to_coord(v),
                    _ => {
                        // Dodge the groups within a category slot.
                        let w = if ng > 1 { 0.5 } else { 0.0 };
                        i as f64 - w / 2.0 + w * k as f64 / (ng.max(2) - 1) as f64
                    }
                })
                .collect()
        })
        .collect();
    let yv: Vec<f64> = groups
        .iter()
        .flat_map(|g| g.points.iter())
        .flat_map(|p| [p.stats.min, p.stats.max, p.stats.mean])
        .collect();
    let y = Axis::numeric(&Quantity::of(metric), &yv, true, Reference::Max);
    let fig = LineFigure { groups, x, y, xs };
    crate::render(path, (WIDTH_PX, HEIGHT_PX), &fig)?;
    Ok(())
}

impl Figure for LineFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        format: ImageFormat,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (w, _) = root.dim_in_pixel();
        let body = root.margin(10, 6, 6, 6);
        let categorical = self.x.categories.is_some();
        let caption = if categorical {
            "markers: mean over runs · error bars: min–max"
        } else {
            "lines: mean over runs · band: min–max"
        };
        let top = draw_caption(&body, &[(caption.to_owned(), CAPTION_PX, CAPTION_INK)])?;
        let entries: Vec<LegendEntry> = self
            .groups
            .iter()
            .enumerate()
            .map(|(k, g)| {
                let (color, dash, marker) = group_style(k);
                let empty = g.points.iter().all(|p| p.stats.n == 0);
                LegendEntry {
                    label: crate::legend_label(&g.label, empty),
                    color,
                    dash: (!categorical).then_some(dash),
                    marker,
                }
            })
            .collect();
        let (_, body) = body.split_vertically(top + 4);
        let labels: Vec<&str> = entries.iter().map(|e| e.label.as_str()).collect();
        let layout = LEGEND.layout(&body, &labels, w as i32 - 40, w as i32 - 40);
        let (legend, body) = body.split_vertically(LEGEND.height(&layout) + 6);
        LEGEND.draw(&legend, &labels, &layout, 14, |area, k, at| {
            draw_legend_sample(area, &entries[k], at)
        })?;

        let mut chart = ChartBuilder::on(&body)
            .margin(8)
            .margin_right(34)
            .x_label_area_size(104)
            .y_label_area_size(150)
            .build_cartesian_2d(self.x.spec(), self.y.spec())
            .map_err(e)?;
        let (xd, yd) = (self.x.desc(), self.y.desc());
        let xf = |v: &f64| self.x.label(*v);
        let yf = |v: &f64| self.y.label(*v);
        let mut mesh = chart.configure_mesh();
        style_mesh(&mut mesh);
        mesh.x_desc(xd)
            .y_desc(yd)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf);
        if self.x.categories.is_some() {
            mesh.disable_x_mesh();
        }
        mesh.draw().map_err(e)?;

        // Bands (or error bars) first, then the lines, then the markers on top.
        self.draw_bands(root, &mut chart)?;
        self.draw_means(&mut chart, format)?;
        let yc = |v: f64| self.y.to_coord(v);
        for (k, g) in self.groups.iter().enumerate() {
            let (color, _, marker) = group_style(k);
            for (p, &x) in g.points.iter().zip(&self.xs[k]) {
                let y = yc(p.stats.mean);
                if x.is_finite() && y.is_finite() {
                    draw_marker(root, chart.backend_coord(&(x, y)), marker, color)?;
                }
            }
        }
        Ok(())
    }
}

/// The chart of a [`LineFigure`].
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Ticked, Ticked>>;

impl LineFigure {
    /// Each group's min–max band (error bars on a categorical x axis).
    fn draw_bands<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        chart: &mut Chart<'_, DB>,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let yc = |v: f64| self.y.to_coord(v);
        for (k, g) in self.groups.iter().enumerate() {
            let (color, _, _) = group_style(k);
            let pts: Vec<(f64, f64, f64)> = g
                .points
                .iter()
                .zip(&self.xs[k])
                .map(|(p, &x)| (x, yc(p.stats.min), yc(p.stats.max)))
                .collect();
            let valid = |p: &(f64, f64, f64)| p.0.is_finite() && p.1.is_finite() && p.2.is_finite();
            for run in pts.split(|p| !valid(p)).filter(|r| !r.is_empty()) {
                if run.len() >= 2 && self.x.categories.is_none() {
                    let poly: Vec<(f64, f64)> = run
                        .iter()
                        .map(|p| (p.0, p.2))
                        .chain(run.iter().rev().map(|p| (p.0, p.1)))
                        .collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            poly,
                            color.mix(0.16).filled(),
                        )))
                        .map_err(e)?;
                } else {
                    for &(x, lo, hi) in run {
                        let (px, plo) = chart.backend_coord(&(x, lo));
                        let (_, phi) = chart.backend_coord(&(x, hi));
                        let style = color.stroke_width(3);
                        let cap = 12;
                        for seg in [
                            [(px, plo), (px, phi)],
                            [(px - cap, plo), (px + cap, plo)],
                            [(px - cap, phi), (px + cap, phi)],
                        ] {
                            root.draw(&PathElement::new(seg.to_vec(), style))
                                .map_err(e)?;
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Each group's line through its means (none on a categorical x axis).
    fn draw_means<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        format: ImageFormat,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let yc = |v: f64| self.y.to_coord(v);
        for (k, g) in self.groups.iter().enumerate() {
            let (color, dash, _) = group_style(k);
            let mean: Vec<(f64, f64)> = g
                .points
                .iter()
                .zip(&self.xs[k])
                .map(|(p, &x)| (x, yc(p.stats.mean)))
                .collect();
            let style = color.stroke_width(LINE_PX);
            for seg in mean.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
                if seg.len() < 2 || self.x.categories.is_some() {
                    continue;
                }
                let to_px = |p: &(f64, f64)| {
                    let (x, y) = chart.backend_coord(p);
                    (f64::from(x), f64::from(y))
                };
                let pieces = crate::stroke_pieces(seg, to_px, dash.pattern());
                chart
                    .draw_series(
                        crate::polylines(pieces, format)
                            .into_iter()
                            .map(|l| PathElement::new(l, style)),
                    )
                    .map_err(e)?;
            }
        }
        Ok(())
    }
}
