//! Bode plot of the rendered impedance: magnitude (dB re 1 N/m) and phase (degrees)
//! against frequency (log axis), the target `Z_d` against one or several rendered
//! curves (one per inner loop when a sweep compares them), PNG or SVG by extension.

use std::path::Path;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::{
    ensure_font, render, Dash, Figure, ImageFormat, PlotError, BLUE, FONT, GREEN, HEIGHT_PX, INK,
    LINE_PX, ORANGE, PURPLE, SKY, VERMILION, WIDTH_PX,
};
use implab_core::frf::CsvRow;

const COLORS: [RGBColor; 6] = [BLUE, VERMILION, GREEN, ORANGE, SKY, PURPLE];
const DASHES: [Dash; 4] = [Dash::Solid, Dash::Short, Dash::Dotted, Dash::Solid];

/// One curve of a Bode plot: its label and the rows of its `frf.csv`.
pub type Curve = (String, Vec<CsvRow>);

/// The curves of one Bode plot.
struct Bode<'a> {
    curves: &'a [Curve],
    title: &'a str,
}

/// Draws the Bode plot of `curves` (label and the rows of its `frf.csv`) against the
/// target of the first curve, to `path`.
///
/// # Errors
/// [`PlotError`] when the image cannot be written.
pub fn plot_bode(curves: &[Curve], path: &Path, title: &str) -> Result<(), PlotError> {
    ensure_font()?;
    render(path, (WIDTH_PX, HEIGHT_PX), &Bode { curves, title })
}

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1.0);
    (lo - pad, hi + pad)
}

impl Figure for Bode<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _format: ImageFormat,
    ) -> Result<(), String> {
        let root = root
            .titled(self.title, (FONT, 48))
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((2, 1));
        let all = || self.curves.iter().flat_map(|(_, r)| r.iter());
        let (f0, f1) = range(all().map(|r| r[0].log10()));
        let (f0, f1) = (
            f0.max(all().map(|r| r[0].log10()).fold(f64::INFINITY, f64::min) - 0.05),
            f1,
        );
        let f1 = f1.min(
            all()
                .map(|r| r[0].log10())
                .fold(f64::NEG_INFINITY, f64::max)
                + 0.05,
        );
        let x_fmt = |v: &f64| {
            let f = 10f64.powf(*v);
            if f >= 10.0 {
                format!("{f:.0}")
            } else {
                format!("{f:.1}")
            }
        };
        for (k, area) in panels.iter().enumerate() {
            let value = |r: &CsvRow, target: bool| match (k, target) {
                (0, false) => db(r[1]),
                (0, true) => db(r[3]),
                (_, false) => r[2],
                (_, true) => r[4],
            };
            let (y0, y1) = range(all().flat_map(|r| [value(r, false), value(r, true)]));
            let mut chart = ChartBuilder::on(area)
                .margin(14)
                .margin_right(36)
                .x_label_area_size(if k == 1 { 100 } else { 56 })
                .y_label_area_size(200)
                .build_cartesian_2d(f0..f1, y0..y1)
                .map_err(|e| e.to_string())?;
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(if k == 0 {
                "|Z| (dB re 1 N/m)"
            } else {
                "∠Z (°)"
            })
            .axis_desc_style((FONT, 40))
            .label_style((FONT, 34))
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(215, 215, 215).stroke_width(1))
            .axis_style(INK.stroke_width(2))
            .x_labels(8)
            .y_labels(6)
            .x_label_formatter(&x_fmt);
            if k == 1 {
                mesh.x_desc("frequency (Hz, log scale)");
            }
            mesh.draw().map_err(|e| e.to_string())?;
            if let Some((_, rows)) = self.curves.first() {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .map(|r| (r[0].log10(), value(r, true)))
                    .collect();
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        pts,
                        22,
                        12,
                        INK.stroke_width(LINE_PX),
                    )))
                    .map_err(|e| e.to_string())?
                    .label("target Z_d")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 60, y)], INK.stroke_width(LINE_PX))
                    });
            }
            for (i, (label, rows)) in self.curves.iter().enumerate() {
                let color = COLORS[i % COLORS.len()];
                let style = color.stroke_width(LINE_PX);
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .map(|r| (r[0].log10(), value(r, false)))
                    .filter(|p| p.1.is_finite())
                    .collect();
                let series = match DASHES[i % DASHES.len()].pattern() {
                    None => {
                        chart.draw_series(std::iter::once(PathElement::new(pts.clone(), style)))
                    }
                    Some((d, g)) => chart.draw_series(std::iter::once(DashedPathElement::new(
                        pts.clone(),
                        d,
                        g,
                        style,
                    ))),
                }
                .map_err(|e| e.to_string())?;
                series
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 60, y)], style));
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 6, color.filled())))
                    .map_err(|e| e.to_string())?;
            }
            if k == 0 {
                chart
                    .configure_series_labels()
                    .label_font((FONT, 30))
                    .background_style(WHITE.mix(0.85))
                    .border_style(INK)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_png_and_svg() {
        let rows: Vec<CsvRow> = (1..=20)
            .map(|i| {
                let f = i as f64 * 2.0;
                [
                    f,
                    1000.0 + f * f,
                    10.0 * i as f64,
                    1000.0 + 0.9 * f * f,
                    9.0 * i as f64,
                    0.99,
                ]
            })
            .collect();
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
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
