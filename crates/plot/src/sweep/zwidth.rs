//! The Z-width map of a sweep: which target impedances (K_d × B_d) each inner loop
//! renders stable and passive on each table stiffness k_e, drawn from the sweep's
//! `summary.csv` alone (classification by [`implab_core::zwidth::Class`]).
//!
//! A summary is a Z-width sweep when it sweeps [`K_D_PARAM`] and [`B_D_PARAM`] and has
//! the figures the classification needs. [`plot_zwidth_maps`] draws one figure per
//! combination of the other swept parameters (e.g. `world.joint_elastic`,
//! `sim.control_period_s`): a grid of panels, one row per inner loop and one column per
//! k_e, each a log–log K_d × B_d plane with one marker per grid point. A point pools its
//! seeds: it is stable (passive) when every run of it is. Next to each figure,
//! `zwidth_*.csv` lists every point with its class and figures, and `zwidth_counts.csv`
//! counts the stable and passive points per figure, inner loop and k_e.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{PlotSweepError, Run, Status, Summary, Value, GROUP_PARAM};
use crate::{Figure, ImageFormat, FONT, INK};
use implab_core::zwidth::Class;

/// The swept target stiffness along the contact normal, N/m (x axis).
pub const K_D_PARAM: &str = "impedance.stiffness_n_m[2]";
/// The swept target damping along the contact normal, N·s/m (y axis).
pub const B_D_PARAM: &str = "impedance.damping_n_s_m[2]";
/// The swept table stiffness, N/m (panel columns).
pub const K_E_PARAM: &str = "table.stiffness_n_m";
/// The figures the classification reads.
const NEEDED: [&str; 4] = [
    "diverged",
    "contact_loss_frac",
    "contact_chatter",
    "port_energy_min_j",
];

const PANEL_W: u32 = 520;
const PANEL_H: u32 = 440;
const HEAD_PX: u32 = 150;

/// Whether a summary is a Z-width sweep (see the module docs).
#[must_use]
pub fn is_zwidth(summary: &Summary) -> bool {
    let p = summary.param_names();
    let m = summary.metric_names();
    p.iter().any(|x| x == K_D_PARAM)
        && p.iter().any(|x| x == B_D_PARAM)
        && NEEDED.iter().all(|n| m.iter().any(|x| x == n))
}

/// One grid point of a map: its parameter values and pooled class.
struct Point {
    k_d: f64,
    b_d: f64,
    class: Class,
}

fn pooled(summary: &Summary, runs: &[&Run]) -> Option<(Class, f64, f64, f64)> {
    if runs.is_empty() {
        return None;
    }
    let mut class = Class {
        stable: true,
        passive: Some(true),
    };
    let (mut loss, mut chatter, mut energy) = (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::INFINITY);
    for r in runs {
        let get = |m: &str| summary.metric(r, m).unwrap_or(f64::NAN);
        let diverged = r.status != Status::Ok || get("diverged") > 0.5;
        let c = Class::from_figures(
            diverged,
            get("contact_loss_frac"),
            get("contact_chatter"),
            get("port_energy_min_j"),
        );
        class.stable &= c.stable;
        class.passive = match (class.passive, c.passive) {
            (Some(false), _) | (_, Some(false)) => Some(false),
            (Some(true), Some(true)) => Some(true),
            _ => None,
        };
        loss = loss.max(get("contact_loss_frac"));
        chatter = chatter.max(get("contact_chatter"));
        energy = energy.min(get("port_energy_min_j"));
    }
    Some((class, loss, chatter, energy))
}

/// Marker style of a class: (label, colour, filled, shape) with shape 0 circle,
/// 1 triangle, 2 square, 3 cross.
fn style(c: &Class) -> (&'static str, RGBColor, bool, u8) {
    match (c.stable, c.passive) {
        (true, Some(true)) => ("stable, passive", RGBColor(0, 158, 115), true, 0),
        (true, _) => ("stable, not passive", RGBColor(230, 159, 0), true, 1),
        (false, Some(true)) => ("unstable, passive", RGBColor(86, 180, 233), false, 2),
        (false, _) => (
            "unstable, not passive / diverged",
            RGBColor(213, 94, 0),
            false,
            3,
        ),
    }
}

struct ZMap {
    title: String,
    rows: Vec<String>,
    cols: Vec<f64>,
    /// points[row][col]
    points: Vec<Vec<Vec<Point>>>,
    x_range: (f64, f64),
    y_range: (f64, f64),
}

fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    class: &Class,
    r: i32,
) -> Result<(), String> {
    let (_, colour, filled, shape) = style(class);
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let st = if filled {
        colour.filled()
    } else {
        colour.stroke_width(4)
    };
    let (x, y) = at;
    match shape {
        0 => area.draw(&Circle::new(at, r, st)).map_err(e),
        1 => area
            .draw(&Polygon::new(
                vec![(x, y - r), (x - r, y + r * 3 / 4), (x + r, y + r * 3 / 4)],
                st,
            ))
            .map_err(e),
        2 => area
            .draw(&Rectangle::new([(x - r, y - r), (x + r, y + r)], st))
            .map_err(e),
        _ => {
            area.draw(&PathElement::new(vec![(x - r, y - r), (x + r, y + r)], st))
                .map_err(e)?;
            area.draw(&PathElement::new(vec![(x - r, y + r), (x + r, y - r)], st))
                .map_err(e)
        }
    }
}

impl Figure for ZMap {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _format: ImageFormat,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (head, body) = root.split_vertically(HEAD_PX);
        head.draw(&Text::new(
            self.title.clone(),
            (20, 12),
            (FONT, 34).into_font().color(&INK),
        ))
        .map_err(e)?;
        // legend
        let classes = [
            Class {
                stable: true,
                passive: Some(true),
            },
            Class {
                stable: true,
                passive: Some(false),
            },
            Class {
                stable: false,
                passive: Some(true),
            },
            Class {
                stable: false,
                passive: Some(false),
            },
        ];
        let mut x = 30;
        for c in &classes {
            draw_marker(&head, (x, 85), c, 13)?;
            let label = style(c).0;
            head.draw(&Text::new(
                label.to_owned(),
                (x + 24, 72),
                (FONT, 26).into_font().color(&INK),
            ))
            .map_err(e)?;
            x += 30 + 14 * label.chars().count() as i32 + 40;
        }
        let panels = body.split_evenly((self.rows.len(), self.cols.len()));
        for (ri, row) in self.rows.iter().enumerate() {
            for (ci, k_e) in self.cols.iter().enumerate() {
                let area = &panels[ri * self.cols.len() + ci];
                let caption = if k_e.is_nan() {
                    row.clone()
                } else {
                    format!("{row}, k_e = {k_e:.0e} N/m")
                };
                let (x0, x1) = self.x_range;
                let (y0, y1) = self.y_range;
                let mut chart = ChartBuilder::on(area)
                    .caption(caption, (FONT, 26).into_font().color(&INK))
                    .margin(12)
                    .x_label_area_size(56)
                    .y_label_area_size(84)
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(|err| err.to_string())?;
                chart
                    .configure_mesh()
                    .x_desc("K_d (N/m)")
                    .y_desc("B_d (N·s/m)")
                    .x_label_formatter(&|v| format!("{v:.0}"))
                    .y_label_formatter(&|v| format!("{v:.0}"))
                    .label_style((FONT, 20).into_font().color(&INK))
                    .axis_desc_style((FONT, 22).into_font().color(&INK))
                    .light_line_style(RGBColor(236, 236, 236))
                    .draw()
                    .map_err(|err| err.to_string())?;
                let plotting = chart.plotting_area();
                for p in &self.points[ri][ci] {
                    let at = plotting.map_coordinate(&(p.k_d, p.b_d));
                    draw_marker(root, at, &p.class, 14)?;
                }
            }
        }
        Ok(())
    }
}

/// Draws the Z-width maps of a Z-width sweep summary into `out_dir` (PNG and SVG) with
/// their point tables (`zwidth_*.csv`) and `zwidth_counts.csv`; returns the files
/// written. A summary that is not a Z-width sweep ([`is_zwidth`]) gives no file.
///
/// # Errors
/// Drawing or writing a file.
pub fn plot_zwidth_maps(summary: &Summary, out_dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> {
    if !is_zwidth(summary) {
        return Ok(Vec::new());
    }
    let names = summary.param_names();
    let idx = |p: &str| names.iter().position(|x| x == p);
    let (ikd, ibd) = (idx(K_D_PARAM).unwrap_or(0), idx(B_D_PARAM).unwrap_or(0));
    let ike = idx(K_E_PARAM);
    let iin = idx(GROUP_PARAM);
    let others: Vec<usize> = (0..names.len())
        .filter(|&i| i != ikd && i != ibd && Some(i) != ike && Some(i) != iin)
        .collect();
    let rows: Vec<Value> = iin.map_or_else(Vec::new, |_| summary.levels(GROUP_PARAM));
    let cols: Vec<Value> = ike.map_or_else(Vec::new, |_| summary.levels(K_E_PARAM));
    let kds: Vec<f64> = summary
        .levels(K_D_PARAM)
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    let bds: Vec<f64> = summary
        .levels(B_D_PARAM)
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    let span = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min).max(1e-9);
        let hi = v
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            .max(lo * 1.01);
        (lo / 1.6, hi * 1.6)
    };
    // every combination of the other swept parameters
    let mut combos: Vec<Vec<(usize, Value)>> = vec![Vec::new()];
    for &o in &others {
        let levels = summary.levels(&names[o]);
        combos = combos
            .into_iter()
            .flat_map(|c| {
                levels.iter().map(move |l| {
                    let mut c = c.clone();
                    c.push((o, l.clone()));
                    c
                })
            })
            .collect();
    }
    let mut written = Vec::new();
    let mut counts: Vec<Vec<String>> = vec![[
        "figure",
        "inner",
        "k_e_n_m",
        "points",
        "stable",
        "passive",
        "stable_and_passive",
    ]
    .map(String::from)
    .to_vec()];
    for combo in combos {
        let label: Vec<String> = combo
            .iter()
            .map(|(o, v)| format!("{} = {v}", names[*o]))
            .collect();
        let stem = if combo.is_empty() {
            "zwidth".to_owned()
        } else {
            let parts: Vec<String> = combo
                .iter()
                .map(|(o, v)| slug(&format!("{}_{v}", names[*o])))
                .collect();
            format!("zwidth_{}", parts.join("_"))
        };
        let in_combo = |r: &Run| {
            combo
                .iter()
                .all(|(o, v)| r.params[*o].matches(&v.to_string()))
        };
        let row_labels: Vec<String> = if rows.is_empty() {
            vec![String::from("all runs")]
        } else {
            rows.iter().map(ToString::to_string).collect()
        };
        let col_vals: Vec<f64> = if cols.is_empty() {
            vec![f64::NAN]
        } else {
            cols.iter()
                .map(|v| v.as_f64().unwrap_or(f64::NAN))
                .collect()
        };
        let mut points = Vec::new();
        let mut table: Vec<Vec<String>> = vec![[
            "inner",
            "k_e_n_m",
            "k_d_n_m",
            "b_d_n_s_m",
            "runs",
            "stable",
            "passive",
            "contact_loss_frac",
            "contact_chatter",
            "port_energy_min_j",
        ]
        .map(String::from)
        .to_vec()];
        for (ri, rl) in row_labels.iter().enumerate() {
            let mut row_pts = Vec::new();
            for (ci, &ke) in col_vals.iter().enumerate() {
                let mut pts = Vec::new();
                for &kd in &kds {
                    for &bd in &bds {
                        let runs: Vec<&Run> = summary
                            .runs()
                            .iter()
                            .filter(|r| in_combo(r))
                            .filter(|r| {
                                iin.map_or(true, |i| r.params[i].matches(&rows[ri].to_string()))
                            })
                            .filter(|r| {
                                ike.map_or(true, |i| r.params[i].matches(&cols[ci].to_string()))
                            })
                            .filter(|r| r.params[ikd].as_f64() == Some(kd))
                            .filter(|r| r.params[ibd].as_f64() == Some(bd))
                            .collect();
                        if let Some((class, loss, chatter, energy)) = pooled(summary, &runs) {
                            table.push(vec![
                                rl.clone(),
                                format!("{ke:?}"),
                                format!("{kd:?}"),
                                format!("{bd:?}"),
                                runs.len().to_string(),
                                class.stable.to_string(),
                                class
                                    .passive
                                    .map_or("unknown".to_owned(), |p| p.to_string()),
                                format!("{loss:?}"),
                                format!("{chatter:?}"),
                                format!("{energy:?}"),
                            ]);
                            pts.push(Point {
                                k_d: kd,
                                b_d: bd,
                                class,
                            });
                        }
                    }
                }
                let n = pts.len();
                let st = pts.iter().filter(|p| p.class.stable).count();
                let pa = pts.iter().filter(|p| p.class.passive == Some(true)).count();
                let both = pts
                    .iter()
                    .filter(|p| p.class.stable && p.class.passive == Some(true))
                    .count();
                counts.push(vec![
                    stem.clone(),
                    rl.clone(),
                    format!("{ke:?}"),
                    n.to_string(),
                    st.to_string(),
                    pa.to_string(),
                    both.to_string(),
                ]);
                row_pts.push(pts);
            }
            points.push(row_pts);
        }
        let title = if label.is_empty() {
            "Z-width: stable and passive K_d × B_d".to_owned()
        } else {
            format!(
                "Z-width: stable and passive K_d × B_d ({})",
                label.join(", ")
            )
        };
        let map = ZMap {
            title,
            rows: if rows.is_empty() {
                row_labels.clone()
            } else {
                rows.iter()
                    .map(|v| crate::sweep::value_label(GROUP_PARAM, v))
                    .collect()
            },
            cols: col_vals.clone(),
            points,
            x_range: span(&kds),
            y_range: span(&bds),
        };
        let size = (
            PANEL_W * col_vals.len() as u32,
            HEAD_PX + PANEL_H * row_labels.len() as u32,
        );
        for ext in ["png", "svg"] {
            let path = out_dir.join(format!("{stem}.{ext}"));
            crate::render(&path, size, &map)?;
            written.push(path);
        }
        let path = out_dir.join(format!("{stem}.csv"));
        write(&path, &implab_core::record::csv_text(table))?;
        written.push(path);
    }
    let path = out_dir.join("zwidth_counts.csv");
    write(&path, &implab_core::record::csv_text(counts))?;
    written.push(path);
    Ok(written)
}

fn write(path: &Path, text: &str) -> Result<(), PlotSweepError> {
    std::fs::write(path, text).map_err(|source| PlotSweepError::Io {
        path: path.to_owned(),
        source,
    })
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect::<String>()
        .trim_matches('_')
        .to_owned()
}
