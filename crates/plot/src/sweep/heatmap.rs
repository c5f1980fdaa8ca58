//! A metric over two swept parameters as a heat map (viridis), the cells with no
//! finite value hatched.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::Cartesian2d;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{Figure, ImageFormat, FONT, INK};

use super::axis::{linear_ticks, nice_step, sig_label, Axis, Quantity, Reference, Ticked};
use super::style::{draw_caption, style_mesh};
use super::summary::{counts, group_name};
use super::{
    PlotSweepError, Run, Stats, Status, Summary, Value, CAPTION_INK, CAPTION_PX, DESC_PX,
    HEATMAP_HEIGHT_PX, NAN_FILL, NAN_HATCH, TICK_PX, WIDTH_PX,
};

/// Viridis, 11 stops (perceptually uniform, colour-blind safe, prints in grey).
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];

/// Viridis at `t` ∈ [0, 1].
pub(super) fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The picture of [`plot_heatmap`].
struct HeatFigure {
    pub(super) title: String,
    pub(super) caption: String,
    pub(super) x: Axis,
    pub(super) y: Axis,
    /// Colour axis (ticks of the colour bar), over the finite cell means.
    pub(super) c: Axis,
    /// Colour coordinate range.
    c_range: (f64, f64),
    /// `cells[j][i]`: statistics at x level i, y level j.
    pub(super) cells: Vec<Vec<Stats>>,
}

/// Plots a heat map of the mean of `metric` over the levels of `param_x` and `param_y`
/// (every other parameter and the seeds pooled in each cell), with a colour bar
/// (viridis; logarithmic when the means are > 0 and span more than two decades), the
/// means written in the cells when the grid is at most 12 × 12, and cells without a
/// finite value grey and hatched. Levels are equally spaced slots labelled with their
/// values. PNG or SVG by the extension of `path`.
///
/// # Errors
/// As [`plot_metric_vs_param`](super::plot_metric_vs_param).
pub fn plot_heatmap(
    summary: &Summary,
    metric: &str,
    param_x: &str,
    param_y: &str,
    path: &Path,
) -> Result<(), PlotSweepError> {
    plot_heatmap_where(summary, metric, param_x, param_y, &[], path)
}

/// [`plot_heatmap`] over the runs whose parameters have the given values only (e.g.
/// `&[("controller.inner", "tdc")]`; a number matches an equal number); the condition is
/// stated in the caption.
///
/// # Errors
/// As [`plot_metric_vs_param`](super::plot_metric_vs_param), also for an unknown parameter in `only`.
pub fn plot_heatmap_where(
    summary: &Summary,
    metric: &str,
    param_x: &str,
    param_y: &str,
    only: &[(&str, &str)],
    path: &Path,
) -> Result<(), PlotSweepError> {
    let m = summary.need_metric(metric)?;
    let px = summary.need_param(param_x)?;
    let py = summary.need_param(param_y)?;
    let conds: Vec<(usize, &str)> = only
        .iter()
        .map(|(p, v)| summary.need_param(p).map(|i| (i, *v)))
        .collect::<Result<_, _>>()?;
    let runs: Vec<&Run> = summary
        .runs
        .iter()
        .filter(|r| conds.iter().all(|(i, v)| r.params[*i].matches(v)))
        .collect();
    let lx = summary.levels(param_x);
    let ly = summary.levels(param_y);
    // the runs of each cell that count, row by row (y), then column (x)
    let in_cell = |xv: &Value, yv: &Value| {
        runs.iter()
            .filter(|r| counts(r, metric))
            .filter(|r| r.params[px].same(xv) && r.params[py].same(yv))
            .copied()
            .collect::<Vec<&Run>>()
    };
    let cells: Vec<Vec<Stats>> = ly
        .iter()
        .map(|yv| {
            lx.iter()
                .map(|xv| Stats::of(in_cell(xv, yv).iter().map(|r| r.metrics[m])))
                .collect()
        })
        .collect();
    let counted: Vec<usize> = ly
        .iter()
        .flat_map(|yv| lx.iter().map(|xv| in_cell(xv, yv).len()))
        .collect();
    let means: Vec<f64> = cells.iter().flatten().map(|s| s.mean).collect();
    let (c, c_range) = colour_axis(metric, &means);
    let fig = HeatFigure {
        title: heat_title(summary, metric, only),
        caption: heat_caption(&runs, metric, &cells, &counted),
        x: level_axis(param_x, &lx),
        y: level_axis(param_y, &ly),
        c,
        c_range,
        cells,
    };
    crate::render(path, (WIDTH_PX, HEATMAP_HEIGHT_PX), &fig)?;
    Ok(())
}

/// The axis of a parameter's levels: equally spaced slots, labelled with
/// their values (in the unit of a numeric parameter) or their names.
fn level_axis(param: &str, levels: &[Value]) -> Axis {
    let q = Quantity::of(param);
    let nums: Vec<f64> = levels.iter().filter_map(Value::as_f64).collect();
    if nums.len() == levels.len() && !nums.is_empty() {
        let ax = Axis::numeric(&q, &nums, false, Reference::Geometric);
        let labels = nums.iter().map(|&v| sig_label(ax.to_coord(v), 3)).collect();
        let mut cat = Axis::categorical(&q.name, labels);
        cat.unit = ax.unit;
        cat
    } else {
        let labels = levels.iter().map(|l| group_name(param, l)).collect();
        Axis::categorical(&q.name, labels)
    }
}

/// The colour axis over the cells' means, and its coordinate range (its
/// ticks inside the range only).
fn colour_axis(metric: &str, means: &[f64]) -> (Axis, (f64, f64)) {
    let mut c = Axis::numeric(&Quantity::of(metric), means, true, Reference::Max);
    let coords: Vec<f64> = means
        .iter()
        .map(|&v| c.to_coord(v))
        .filter(|v| v.is_finite())
        .collect();
    let lo = coords.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = coords.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let c_range = if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        crate::finite_range(lo, hi)
    } else {
        crate::finite_range(lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9))
    };
    c.ticks
        .retain(|t| *t >= c_range.0 - 1e-9 && *t <= c_range.1 + 1e-9);
    c.minor.retain(|t| *t >= c_range.0 && *t <= c_range.1);
    if c.ticks.len() < 2 && !c.log {
        let step = nice_step((c_range.1 - c_range.0) / 4.0);
        c.decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
        c.ticks = linear_ticks(c_range, step);
    }
    (c, c_range)
}

/// The caption: the runs per cell, those left out, the hatching.
fn heat_caption(runs: &[&Run], metric: &str, cells: &[Vec<Stats>], counted: &[usize]) -> String {
    let (nmin, nmax) = (
        counted.iter().copied().min().unwrap_or(0),
        counted.iter().copied().max().unwrap_or(0),
    );
    let mut caption = if nmin == nmax {
        format!("mean over {nmin} runs per cell")
    } else {
        format!("mean over {nmin}–{nmax} runs per cell")
    };
    let n_div = runs
        .iter()
        .filter(|r| r.status == Status::Diverged && !counts(r, metric))
        .count();
    let n_failed = runs.iter().filter(|r| r.status == Status::Failed).count();
    for (n, what) in [(n_div, "diverged"), (n_failed, "failed")] {
        if n > 0 {
            caption.push_str(&format!(", {n} {what} left out"));
        }
    }
    if cells.iter().flatten().any(|s| s.n == 0) {
        caption.push_str(" · hatched: no value");
    }
    caption
}

/// The title: the metric, and the condition on the runs (the inner loop by
/// its name alone).
fn heat_title(summary: &Summary, metric: &str, only: &[(&str, &str)]) -> String {
    let title = Quantity::of(metric).name;
    let cond: Vec<String> = only
        .iter()
        .map(|(p, v)| {
            let q = Quantity::of(p);
            let val = summary
                .levels(p)
                .into_iter()
                .find(|l| l.matches(v))
                .map_or_else(|| (*v).to_owned(), |l| group_name(p, &l));
            if *p == super::GROUP_PARAM {
                val
            } else {
                format!("{} = {val}", q.name)
            }
        })
        .collect();
    if cond.is_empty() {
        title
    } else {
        format!("{title}: {}", cond.join(", "))
    }
}

/// Diagonal hatch segments of the unit cell at `(i, j)` (cell centred on the integers).
fn hatch(i: f64, j: f64) -> Vec<[(f64, f64); 2]> {
    (-3..=3)
        .map(|k| f64::from(k) * 0.3)
        .filter_map(|c| {
            // u − v = c inside [0, 1]².
            let (u0, u1) = (c.max(0.0), (1.0 + c).min(1.0));
            (u1 - u0 > 1e-6).then_some([
                (i - 0.5 + u0, j - 0.5 + u0 - c),
                (i - 0.5 + u1, j - 0.5 + u1 - c),
            ])
        })
        .collect()
}

impl Figure for HeatFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _format: ImageFormat,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let body = root.margin(10, 6, 6, 6);
        let top = draw_caption(
            &body,
            &[
                (self.title.clone(), DESC_PX, INK),
                (self.caption.clone(), CAPTION_PX, CAPTION_INK),
            ],
        )?;
        let (_, body) = body.split_vertically(top + 8);
        let (bw, _) = body.dim_in_pixel();
        let bar_w = 220;
        let (left, right) = body.split_horizontally(bw as i32 - bar_w);
        let (top_m, x_area) = (10, 104);

        let mut chart = ChartBuilder::on(&left)
            .margin(top_m)
            .margin_right(16)
            .x_label_area_size(x_area)
            .y_label_area_size(180)
            .build_cartesian_2d(self.x.spec(), self.y.spec())
            .map_err(e)?;
        let (xd, yd) = (self.x.desc(), self.y.desc());
        let xf = |v: &f64| self.x.label(*v);
        let yf = |v: &f64| self.y.label(*v);
        let mut mesh = chart.configure_mesh();
        style_mesh(&mut mesh);
        mesh.disable_mesh()
            .x_desc(xd)
            .y_desc(yd)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf);
        mesh.draw().map_err(e)?;

        self.draw_cells(&mut chart)?;
        // Colour bar, aligned with the plotting area of the map.
        self.draw_bar(&right, top_m, x_area)
    }
}

impl HeatFigure {
    /// The cells: their colour and value, grey and hatched without one.
    fn draw_cells<DB: DrawingBackend>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<Ticked, Ticked>>,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let span = (self.c_range.1 - self.c_range.0).max(f64::MIN_POSITIVE);
        let t_of = |v: f64| (self.c.to_coord(v) - self.c_range.0) / span;
        let nx = self.cells.first().map_or(0, Vec::len);
        let ny = self.cells.len();
        let (p00, p11) = (
            chart.backend_coord(&(-0.5, -0.5)),
            chart.backend_coord(&(0.5, 0.5)),
        );
        let (cell_w, cell_h) = ((p11.0 - p00.0).abs(), (p11.1 - p00.1).abs());
        let text_px = (cell_h / 3).min(cell_w / 5).clamp(14, 30) as u32;
        let label_cells = nx <= 12 && ny <= 12 && cell_w >= 50;
        for (j, row) in self.cells.iter().enumerate() {
            for (i, s) in row.iter().enumerate() {
                let (x, y) = (i as f64, j as f64);
                let rect = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
                if s.n == 0 || !self.c.to_coord(s.mean).is_finite() {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(rect, NAN_FILL.filled())))
                        .map_err(e)?;
                    chart
                        .draw_series(
                            hatch(x, y).into_iter().map(|seg| {
                                PathElement::new(seg.to_vec(), NAN_HATCH.stroke_width(2))
                            }),
                        )
                        .map_err(e)?;
                } else {
                    let col = viridis(t_of(s.mean));
                    chart
                        .draw_series(std::iter::once(Rectangle::new(rect, col.filled())))
                        .map_err(e)?;
                    if label_cells {
                        let lum = 0.2126 * f64::from(col.0)
                            + 0.7152 * f64::from(col.1)
                            + 0.0722 * f64::from(col.2);
                        let ink = if lum < 128.0 { WHITE } else { INK };
                        let font = (FONT, text_px)
                            .into_font()
                            .color(&ink)
                            .pos(Pos::new(HPos::Center, VPos::Center));
                        let text = if self.c.log {
                            sig_label(s.mean * self.c.mul, 2)
                        } else {
                            sig_label(self.c.to_coord(s.mean), 3)
                        };
                        chart
                            .draw_series(std::iter::once(Text::new(text, (x, y), font)))
                            .map_err(e)?;
                    }
                }
                chart
                    .draw_series(std::iter::once(Rectangle::new(rect, WHITE.stroke_width(2))))
                    .map_err(e)?;
            }
        }

        Ok(())
    }

    /// The colour bar beside the map, `top_m` px below its top and
    /// `top_m + x_area` above its bottom, as the map's plotting area.
    fn draw_bar<DB: DrawingBackend>(
        &self,
        right: &DrawingArea<DB, Shift>,
        top_m: u32,
        x_area: u32,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let span = (self.c_range.1 - self.c_range.0).max(f64::MIN_POSITIVE);
        let mut bar = ChartBuilder::on(right)
            .margin_top(top_m)
            .margin_bottom(top_m + x_area)
            .margin_left(14)
            .margin_right(6)
            .set_label_area_size(LabelAreaPosition::Right, 150)
            .build_cartesian_2d(
                Ticked {
                    lo: 0.0,
                    hi: 1.0,
                    ticks: Vec::new(),
                    minor: Vec::new(),
                },
                Ticked {
                    lo: self.c_range.0,
                    hi: self.c_range.1,
                    ticks: self.c.ticks.clone(),
                    minor: self.c.minor.clone(),
                },
            )
            .map_err(e)?;
        let cd = self.c.desc();
        let cf = |v: &f64| self.c.label(*v);
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .axis_desc_style((FONT, DESC_PX))
            .label_style((FONT, TICK_PX))
            .axis_style(INK.stroke_width(2))
            .set_all_tick_mark_size(10)
            .y_labels(64)
            .y_desc(cd)
            .y_label_formatter(&cf)
            .draw()
            .map_err(e)?;
        let steps = 128;
        bar.draw_series((0..steps).map(|k| {
            let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            let c0 = self.c_range.0 + a * span;
            let c1 = self.c_range.0 + b * span;
            Rectangle::new([(0.0, c0), (1.0, c1)], viridis((a + b) / 2.0).filled())
        }))
        .map_err(e)?;
        bar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, self.c_range.0), (1.0, self.c_range.1)],
            INK.stroke_width(2),
        )))
        .map_err(e)?;
        Ok(())
    }
}
