//! The maps of `implab zwidth`: the stable and passive regions of K_d × B_d traced
//! as boundaries, drawn from a map folder's `boundary.csv`, `points.csv` and
//! `areas.csv` alone (implab-sweep's `zwidth` module writes them).
//!
//! One figure per joint model × control period L (`zwidth_<rigid|elastic>_L<ms>ms`),
//! one row of panels per inner loop (its label, `TDC`), one column per table stiffness
//! k_e. In each panel, over a log–log K_d × B_d plane:
//!
//! - the **stable** region (the response to every pulse decays) filled green, the
//!   **passive** region (port energy ≥ −1e-3 J) hatched blue over it, each line's
//!   region a column between the geometric midpoints of its K_d and its neighbours';
//! - the **boundary curves**: the limits of each line's longest stable interval
//!   (solid) and passive interval (dashed), broken where the region reaches the
//!   bracket's end;
//! - the **sampled points**: a dot where the point is stable, a ring where not, and a
//!   cross on a point whose baseline lost contact or chattered (the contact layer,
//!   never part of stability);
//! - the closed form of the sampled virtual wall in black dash-dots
//!   (`implab_core::zwidth::closed_form`): for DB-IC (the torque-based loop) the
//!   sampled rendering's band `(1 − c)·K_d·L < B_d < 2M_d/L − K_d·L/(2n)`, for an
//!   admittance loop Colgate and Schenkel's `B_d > k_e·L/2` (the table a sampled
//!   spring behind the filter);
//! - the log-areas of the stable and the passive region, decades², in the caption.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotSweepError;
use crate::{Figure, ImageFormat, FONT, INK};

const PANEL_W: u32 = 620;
const PANEL_H: u32 = 520;
const HEAD_PX: u32 = 150;
const STABLE_FILL: RGBColor = RGBColor(190, 230, 200);
const STABLE_LINE: RGBColor = RGBColor(0, 120, 80);
const PASSIVE_LINE: RGBColor = crate::BLUE;
const LOST: RGBColor = crate::VERMILION;

/// One line of a panel (one K_d).
#[derive(Debug, Clone, Default)]
struct LineRow {
    k_d: f64,
    stable: Vec<(f64, f64)>,
    passive: Vec<(f64, f64)>,
    /// The closed form's band (NaN: none).
    closed: (f64, f64),
}

/// One sampled point.
#[derive(Debug, Clone, Copy)]
struct Sample {
    k_d: f64,
    b_d: f64,
    stable: bool,
    contact_kept: bool,
}

/// One panel's key: inner loop, joint model, L, k_e (the floats as their bits).
type PanelKey = (String, bool, u64, u64);

#[derive(Debug, Default)]
struct PanelData {
    lines: Vec<LineRow>,
    samples: Vec<Sample>,
    areas: (f64, f64),
}

/// The intervals of `a–b; c–d` (empty text: none).
fn intervals(text: &str) -> Vec<(f64, f64)> {
    text.split(';')
        .filter_map(|part| {
            let (a, b) = part.trim().split_once('–')?;
            Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
        })
        .collect()
}

/// A CSV file as rows of named fields.
fn read_rows(path: &Path) -> Result<Vec<BTreeMap<String, String>>, PlotSweepError> {
    let bad = |msg: String| PlotSweepError::Format {
        path: path.to_owned(),
        msg,
    };
    let mut rd = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let head: Vec<String> = rd
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    rd.records()
        .map(|r| {
            let r = r.map_err(|e| bad(e.to_string()))?;
            Ok(head
                .iter()
                .cloned()
                .zip(r.iter().map(String::from))
                .collect())
        })
        .collect()
}

fn key_of(r: &BTreeMap<String, String>) -> Option<PanelKey> {
    let f = |k: &str| r.get(k).and_then(|v| v.parse::<f64>().ok());
    Some((
        r.get("inner")?.clone(),
        r.get("joint_elastic")?.parse().ok()?,
        f("control_period_s")?.to_bits(),
        f("table_stiffness_n_m")?.to_bits(),
    ))
}

fn num_of(r: &BTreeMap<String, String>, k: &str) -> f64 {
    r.get(k)
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(f64::NAN)
}

/// Reads a map folder's panels.
fn read_panels(dir: &Path) -> Result<BTreeMap<PanelKey, PanelData>, PlotSweepError> {
    let mut panels: BTreeMap<PanelKey, PanelData> = BTreeMap::new();
    for r in read_rows(&dir.join("boundary.csv"))? {
        let Some(k) = key_of(&r) else { continue };
        let get = |c: &str| r.get(c).map(String::as_str).unwrap_or("");
        panels.entry(k).or_default().lines.push(LineRow {
            k_d: num_of(&r, "k_d_n_m"),
            stable: intervals(get("stable_intervals")),
            passive: intervals(get("passive_intervals")),
            closed: (
                num_of(&r, "closed_form_lower_n_s_m"),
                num_of(&r, "closed_form_upper_n_s_m"),
            ),
        });
    }
    for r in read_rows(&dir.join("points.csv"))? {
        let Some(k) = key_of(&r) else { continue };
        let b = |c: &str| r.get(c).is_some_and(|v| v == "true");
        if let Some(p) = panels.get_mut(&k) {
            p.samples.push(Sample {
                k_d: num_of(&r, "k_d_n_m"),
                b_d: num_of(&r, "b_d_n_s_m"),
                stable: b("stable"),
                contact_kept: b("contact_kept"),
            });
        }
    }
    for r in read_rows(&dir.join("areas.csv"))? {
        let Some(k) = key_of(&r) else { continue };
        if let Some(p) = panels.get_mut(&k) {
            p.areas = (
                num_of(&r, "stable_decades2"),
                num_of(&r, "passive_decades2"),
            );
        }
    }
    for p in panels.values_mut() {
        p.lines.sort_by(|a, b| a.k_d.total_cmp(&b.k_d));
    }
    Ok(panels)
}

/// A log axis's label: a power of ten as `100`, `1k`, `10k`; others none (the
/// light grid marks them), so that labels never crowd.
fn decade_label(v: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() > 1e-6 {
        return String::new();
    }
    match e.round() as i32 {
        e @ -3..=2 => format!("{}", 10f64.powi(e)),
        e @ 3..=5 => format!("{}k", 10f64.powi(e - 3)),
        e => format!("1e{e}"),
    }
}

/// The loop's label (`TDC`) of its scenario spelling.
fn loop_label(key: &str) -> String {
    implab_scenario::InnerLoopKind::from_key(key)
        .map_or_else(|| key.to_owned(), |k| k.label().to_owned())
}

struct MapFigure {
    title: String,
    rows: Vec<String>,
    cols: Vec<f64>,
    /// panels[row][col]
    panels: Vec<Vec<Option<PanelData>>>,
    x_range: (f64, f64),
    y_range: (f64, f64),
}

/// The K_d column of line `j` of `lines`: from the geometric midpoint with the
/// previous K_d to the one with the next (the ends the range's).
fn column(lines: &[LineRow], j: usize, range: (f64, f64)) -> (f64, f64) {
    let lo = if j == 0 {
        range.0
    } else {
        (lines[j - 1].k_d * lines[j].k_d).sqrt()
    };
    let hi = if j + 1 == lines.len() {
        range.1
    } else {
        (lines[j].k_d * lines[j + 1].k_d).sqrt()
    };
    (lo, hi)
}

/// The curve of one end of each line's longest interval, broken where it is the
/// bracket's end (`lower`: the lower ends).
fn limit_curves(
    lines: &[LineRow],
    pick: fn(&LineRow) -> &Vec<(f64, f64)>,
    lower: bool,
    bracket: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut curves: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for l in lines {
        let longest = pick(l)
            .iter()
            .copied()
            .max_by(|a, b| (a.1 / a.0).total_cmp(&(b.1 / b.0)));
        let end = longest.map(|(a, b)| if lower { a } else { b });
        let at_bracket =
            |v: f64| (v / bracket.0 - 1.0).abs() < 1e-9 || (v / bracket.1 - 1.0).abs() < 1e-9;
        match end {
            Some(v) if !at_bracket(v) => curves.last_mut().expect("one curve").push((l.k_d, v)),
            _ => {
                if !curves.last().is_some_and(Vec::is_empty) {
                    curves.push(Vec::new());
                }
            }
        }
    }
    curves.retain(|c| !c.is_empty());
    curves
}

impl MapFigure {
    #[allow(clippy::too_many_lines)] // one panel's layers in drawing order, as listed
    fn draw_panel<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &DrawingArea<DB, Shift>,
        caption: String,
        p: &PanelData,
        format: ImageFormat,
    ) -> Result<(), String> {
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 24).into_font().color(&INK))
            .margin(14)
            .x_label_area_size(58)
            .y_label_area_size(78)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("K_d (N/m)")
            .y_desc("B_d (N·s/m)")
            .x_label_formatter(&|v| decade_label(*v))
            .y_label_formatter(&|v| decade_label(*v))
            .label_style((FONT, 22).into_font().color(&INK))
            .axis_desc_style((FONT, 22).into_font().color(&INK))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(RGBColor(242, 242, 242))
            .draw()
            .map_err(|e| e.to_string())?;
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let bracket = self.y_range_bracket();
        // the stable region, then the passive region hatched over it
        for (j, l) in p.lines.iter().enumerate() {
            let (c0, c1) = column(&p.lines, j, self.x_range);
            for &(a, b) in &l.stable {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(c0, a), (c1, b)],
                        STABLE_FILL.filled(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
        let plotting = chart.plotting_area();
        for (j, l) in p.lines.iter().enumerate() {
            let (c0, c1) = column(&p.lines, j, self.x_range);
            for &(a, b) in &l.passive {
                let (px0, py0) = plotting.map_coordinate(&(c0, b));
                let (px1, py1) = plotting.map_coordinate(&(c1, a));
                // diagonal hatching, 14 px apart, clipped to the rectangle
                let mut s = px0 - (py1 - py0);
                while s < px1 {
                    let (mut xa, mut ya) = (s, py1);
                    let (mut xb, mut yb) = (s + (py1 - py0), py0);
                    if xa < px0 {
                        ya -= px0 - xa;
                        xa = px0;
                    }
                    if xb > px1 {
                        yb += xb - px1;
                        xb = px1;
                    }
                    if xb > xa {
                        root.draw(&PathElement::new(
                            vec![(xa, ya), (xb, yb)],
                            PASSIVE_LINE.mix(0.45).stroke_width(2),
                        ))
                        .map_err(e)?;
                    }
                    s += 14;
                }
            }
        }
        // the closed form
        let closed: Vec<(f64, f64, f64)> = p
            .lines
            .iter()
            .filter(|l| l.closed.0.is_finite() || l.closed.1.is_finite())
            .map(|l| (l.k_d, l.closed.0, l.closed.1))
            .collect();
        for side in 0..2 {
            let pts: Vec<(f64, f64)> = closed
                .iter()
                .map(|&(k, lo, hi)| (k, if side == 0 { lo } else { hi }))
                .filter(|&(_, v)| v.is_finite() && v > y0 && v < y1)
                .collect();
            self.stroke(
                root,
                &chart,
                &pts,
                INK.stroke_width(3),
                Some((14, 6, 3)),
                format,
            )?;
        }
        // the boundary curves
        for lower in [true, false] {
            for c in limit_curves(&p.lines, |l| &l.stable, lower, bracket) {
                self.stroke(root, &chart, &c, STABLE_LINE.stroke_width(4), None, format)?;
            }
            for c in limit_curves(&p.lines, |l| &l.passive, lower, bracket) {
                self.stroke(
                    root,
                    &chart,
                    &c,
                    PASSIVE_LINE.stroke_width(4),
                    Some((16, 9, 0)),
                    format,
                )?;
            }
        }
        // the sampled points and the contact layer
        for s in &p.samples {
            let at = plotting.map_coordinate(&(s.k_d, s.b_d));
            if s.stable {
                root.draw(&Circle::new(at, 4, INK.filled())).map_err(e)?;
            } else {
                root.draw(&Circle::new(at, 4, INK.stroke_width(1)))
                    .map_err(e)?;
            }
            if !s.contact_kept {
                let (x, y) = at;
                for d in [(-6, -6, 6, 6), (-6, 6, 6, -6)] {
                    root.draw(&PathElement::new(
                        vec![(x + d.0, y + d.1), (x + d.2, y + d.3)],
                        LOST.stroke_width(2),
                    ))
                    .map_err(e)?;
                }
            }
        }
        Ok(())
    }

    fn y_range_bracket(&self) -> (f64, f64) {
        (self.y_range.0 * 1.15, self.y_range.1 / 1.15)
    }

    /// Strokes `pts` (data coordinates), solid or with `(dash, gap, dot)` px (a dot
    /// after each dash when `dot` > 0).
    #[allow(clippy::too_many_arguments)] // the root, the chart, the curve and its style
    fn stroke<DB: DrawingBackend, CT>(
        &self,
        root: &DrawingArea<DB, Shift>,
        chart: &ChartContext<'_, DB, CT>,
        pts: &[(f64, f64)],
        style: ShapeStyle,
        dash: Option<(u32, u32, u32)>,
        format: ImageFormat,
    ) -> Result<(), String>
    where
        CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
    {
        if pts.len() < 2 {
            return Ok(());
        }
        let plotting = chart.plotting_area();
        let to_px = |p: &(f64, f64)| {
            let (x, y) = plotting.map_coordinate(p);
            (f64::from(x), f64::from(y))
        };
        let pattern = dash.map(|(d, g, dot)| (d, g + dot));
        let pieces = crate::stroke_pieces(pts, to_px, pattern);
        for line in crate::polylines(pieces, format) {
            let px: Vec<(i32, i32)> = line.iter().map(|p| plotting.map_coordinate(p)).collect();
            root.draw(&PathElement::new(px, style))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

impl Figure for MapFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        format: ImageFormat,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (head, body) = root.split_vertically(HEAD_PX);
        head.draw(&Text::new(
            self.title.clone(),
            (20, 10),
            (FONT, 32).into_font().color(&INK),
        ))
        .map_err(e)?;
        // the legend
        let font = (FONT, 22).into_font().color(&INK);
        let mut x = 24;
        let y = 72;
        head.draw(&Rectangle::new(
            [(x, y - 12), (x + 40, y + 12)],
            STABLE_FILL.filled(),
        ))
        .map_err(e)?;
        head.draw(&PathElement::new(
            vec![(x, y - 12), (x + 40, y - 12)],
            STABLE_LINE.stroke_width(4),
        ))
        .map_err(e)?;
        head.draw(&Text::new(
            "stable (decays), its limits",
            (x + 50, y - 11),
            font.clone(),
        ))
        .map_err(e)?;
        x += 360;
        for k in 0..3 {
            let s = x + 14 * k;
            head.draw(&PathElement::new(
                vec![(s, y + 12), (s + 24, y - 12)],
                PASSIVE_LINE.mix(0.45).stroke_width(2),
            ))
            .map_err(e)?;
        }
        head.draw(&Text::new(
            "passive, its limits (dashed)",
            (x + 70, y - 11),
            font.clone(),
        ))
        .map_err(e)?;
        x += 380;
        head.draw(&Circle::new((x, y), 5, INK.filled()))
            .map_err(e)?;
        head.draw(&Circle::new((x + 16, y), 5, INK.stroke_width(1)))
            .map_err(e)?;
        head.draw(&Text::new(
            "points: stable / not",
            (x + 30, y - 11),
            font.clone(),
        ))
        .map_err(e)?;
        x += 280;
        for d in [(-7, -7, 7, 7), (-7, 7, 7, -7)] {
            head.draw(&PathElement::new(
                vec![(x + d.0, y + d.1), (x + d.2, y + d.3)],
                LOST.stroke_width(2),
            ))
            .map_err(e)?;
        }
        head.draw(&Text::new(
            "contact lost or chattering",
            (x + 16, y - 11),
            font.clone(),
        ))
        .map_err(e)?;
        let (x, y) = (24, 118);
        head.draw(&PathElement::new(
            vec![(x, y), (x + 40, y)],
            INK.stroke_width(3),
        ))
        .map_err(e)?;
        head.draw(&Text::new(
            "closed form: DB-IC (1−c)K_d·L < B_d < 2M_d/L − K_d·L/2n; others B_d > k_e·L/2",
            (x + 50, y - 11),
            font,
        ))
        .map_err(e)?;
        let areas = body.split_evenly((self.rows.len(), self.cols.len()));
        for (ri, row) in self.rows.iter().enumerate() {
            for (ci, k_e) in self.cols.iter().enumerate() {
                let area = &areas[ri * self.cols.len() + ci];
                let Some(p) = &self.panels[ri][ci] else {
                    continue;
                };
                let caption = format!(
                    "{row}, k_e = {}: stable {:.2}, passive {:.2} dec²",
                    k_e_label(*k_e),
                    p.areas.0,
                    p.areas.1
                );
                self.draw_panel(root, area, caption, p, format)?;
            }
        }
        Ok(())
    }
}

/// `1e6 N/m`, `3.16e4 N/m`.
fn k_e_label(k: f64) -> String {
    let e = k.log10().floor();
    let m = k / 10f64.powf(e);
    if (m - 1.0).abs() < 1e-9 {
        format!("1e{e} N/m")
    } else {
        format!("{}e{e} N/m", (m * 100.0).round() / 100.0)
    }
}

/// Draws the maps of a finished map folder (`boundary.csv`, `points.csv`,
/// `areas.csv`) into `dir/plots/` (PNG and SVG); returns the files written.
///
/// # Errors
/// A file missing or unreadable, or drawing failed.
pub fn plot_map_dir(dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> {
    let panels = read_panels(dir)?;
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).map_err(|source| PlotSweepError::Io {
        path: out.clone(),
        source,
    })?;
    // the order of the map: inner loops as areas.csv lists the panels
    let mut inner: Vec<String> = Vec::new();
    let mut figures: Vec<(bool, u64)> = Vec::new();
    let mut k_es: Vec<u64> = Vec::new();
    for r in read_rows(&dir.join("areas.csv"))? {
        if let Some(name) = r.get("inner") {
            if !inner.contains(name) {
                inner.push(name.clone());
            }
        }
    }
    for (name, el, l, ke) in panels.keys() {
        if !inner.contains(name) {
            inner.push(name.clone());
        }
        if !figures.contains(&(*el, *l)) {
            figures.push((*el, *l));
        }
        if !k_es.contains(ke) {
            k_es.push(*ke);
        }
    }
    k_es.sort_by(|a, b| f64::from_bits(*a).total_cmp(&f64::from_bits(*b)));
    let all_k: Vec<f64> = panels
        .values()
        .flat_map(|p| p.lines.iter().map(|l| l.k_d))
        .collect();
    let all_b: Vec<f64> = panels
        .values()
        .flat_map(|p| p.samples.iter().map(|s| s.b_d))
        .collect();
    let span = |v: &[f64]| {
        let lo = v
            .iter()
            .copied()
            .filter(|x| *x > 0.0)
            .fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo / 1.15, hi.max(lo * 1.01) * 1.15)
    };
    let (x_range, y_range) = (span(&all_k), span(&all_b));
    let mut written = Vec::new();
    let mut panels = panels;
    for (el, l) in figures {
        let period_ms = f64::from_bits(l) * 1e3;
        let stem = format!(
            "zwidth_{}_L{}ms",
            if el { "elastic" } else { "rigid" },
            format!("{period_ms}").replace('.', "p")
        );
        let grid: Vec<Vec<Option<PanelData>>> = inner
            .iter()
            .map(|name| {
                k_es.iter()
                    .map(|ke| panels.remove(&(name.clone(), el, l, *ke)))
                    .collect()
            })
            .collect();
        let fig = MapFigure {
            title: format!(
                "Z-width: stable and passive K_d × B_d, {} joints, L = {period_ms} ms",
                if el { "elastic" } else { "rigid" }
            ),
            rows: inner.iter().map(|k| loop_label(k)).collect(),
            cols: k_es.iter().map(|k| f64::from_bits(*k)).collect(),
            panels: grid,
            x_range,
            y_range,
        };
        let size = (
            PANEL_W * k_es.len().max(1) as u32,
            HEAD_PX + PANEL_H * inner.len().max(1) as u32,
        );
        for ext in ["png", "svg"] {
            let path = out.join(format!("{stem}.{ext}"));
            crate::render(&path, size, &fig)?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_intervals() {
        assert_eq!(decade_label(100.0), "100");
        assert_eq!(decade_label(1000.0), "1k");
        assert_eq!(decade_label(10000.0), "10k");
        assert_eq!(decade_label(300.0), "");
        assert_eq!(decade_label(10.0), "10");
        assert_eq!(
            intervals("105.3–3890.1; 5000–10000"),
            vec![(105.3, 3890.1), (5000.0, 10000.0)]
        );
        assert!(intervals("").is_empty());
        assert_eq!(k_e_label(1e6), "1e6 N/m");
        assert_eq!(k_e_label(3.16e4), "3.16e4 N/m");
    }

    #[test]
    fn curves_break_at_the_bracket() {
        let row = |k: f64, s: Vec<(f64, f64)>| LineRow {
            k_d: k,
            stable: s,
            passive: vec![],
            closed: (f64::NAN, f64::NAN),
        };
        let lines = vec![
            row(100.0, vec![(10.0, 4000.0)]),
            row(200.0, vec![(12.0, 3900.0)]),
            row(400.0, vec![(10.0, 10000.0)]),
            row(800.0, vec![(20.0, 3000.0)]),
        ];
        let lo = limit_curves(&lines, |l| &l.stable, true, (10.0, 10000.0));
        assert_eq!(lo, vec![vec![(200.0, 12.0)], vec![(800.0, 20.0)]]);
        let hi = limit_curves(&lines, |l| &l.stable, false, (10.0, 10000.0));
        assert_eq!(hi.len(), 2);
        assert_eq!(hi[0], vec![(100.0, 4000.0), (200.0, 3900.0)]);
    }
}
