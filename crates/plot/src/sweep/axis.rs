//! Names, units and axes of the sweep plots: a quantity's label and unit from the
//! scenario schema or the metrics contract, SI prefixes, linear and logarithmic ticks.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// How an axis shows a quantity's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unit {
    /// No unit (ratios, counts).
    Plain,
    /// An SI unit that takes a prefix (m → mm, N/m → kN/m).
    Si(&'static str),
    /// A unit shown as it is (%, µs, kg).
    Fixed(&'static str),
    /// Radians, shown in degrees.
    Degrees,
}

/// SI units that take a prefix on an axis (m → mm, N/m → kN/m).
const PREFIXED: [&str; 10] = [
    "m", "N", "s", "N/m", "N·s/m", "N·m", "m/s", "m/s²", "Hz", "J",
];

impl Unit {
    /// How an axis shows a quantity of the unit the schema gives
    /// ([`implab_scenario::schema`], [`implab_scenario::contract`]).
    fn of(unit: &'static str) -> Self {
        match unit {
            "" | "1" => Unit::Plain,
            "rad" => Unit::Degrees,
            u if PREFIXED.contains(&u) => Unit::Si(u),
            u => Unit::Fixed(u),
        }
    }
}

/// A named quantity: its human name (no unit) and its unit.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Quantity {
    pub(super) name: String,
    unit: Unit,
}

impl Quantity {
    /// The quantity a metric or parameter name stands for, as the scenario
    /// schema and the metrics contract describe it: `table.rpy_rad[0]` is
    /// "table roll" in degrees, `plan.table_position_m[2]` "planned table
    /// position z" in m, `imp_track_rms_m` "RMS ‖p − p_r‖ in contact" in m. A
    /// name neither knows (a user loop's own setting, `clik.gain`) is shown as
    /// its words, without a unit.
    pub(super) fn of(name: &str) -> Self {
        match implab_scenario::schema::quantity(name) {
            Some((label, unit)) => Quantity {
                name: label,
                unit: Unit::of(unit),
            },
            None => Quantity {
                name: name.replace(['.', '_'], " "),
                unit: Unit::Plain,
            },
        }
    }
}

/// Which magnitude sets the SI prefix of a linear axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Reference {
    /// The largest |value|: tick labels run from about 0 to it.
    Max,
    /// The geometric mean of the smallest and largest non-zero |value|: for labels of
    /// discrete levels spread over decades.
    Geometric,
}

/// An axis: the map from a value (in the name's base unit) to the plotted coordinate,
/// its range, ticks and labels.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    /// Logarithmic: coordinates are log10 of the shown value.
    pub(super) log: bool,
    /// Shown value = value × `mul` (unit conversion and SI prefix).
    pub(super) mul: f64,
    /// Unit of the shown value, e.g. "mm"; or a scale factor such as "×10⁻³".
    pub(super) unit: String,
    /// Name for the axis description.
    pub(super) name: String,
    /// Coordinate range.
    pub(super) range: (f64, f64),
    /// Labelled ticks, coordinates.
    pub(super) ticks: Vec<f64>,
    /// Unlabelled (minor) ticks, coordinates.
    pub(super) minor: Vec<f64>,
    /// Decimals of the linear tick labels.
    pub(super) decimals: usize,
    /// Labels of a categorical axis (coordinate = index).
    pub(super) categories: Option<Vec<String>>,
}

const SI_PREFIXES: [(i32, &str); 7] = [
    (-9, "n"),
    (-6, "µ"),
    (-3, "m"),
    (0, ""),
    (3, "k"),
    (6, "M"),
    (9, "G"),
];

/// `10` with a superscript exponent: "10³", "10⁻⁴".
fn pow10_label(e: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(SUP[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// `v` with about `sig` significant digits, trailing zeros dropped, a true minus sign.
pub(super) fn sig_label(v: f64, sig: i32) -> String {
    if !v.is_finite() {
        return "NaN".to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (sig - 1 - mag).clamp(0, 9) as usize;
    crate::tick_label(v, decimals)
}

/// The multiples of `step` within `range`: a handful, or just the two ends when the
/// step is lost in rounding (never billions).
pub(super) fn linear_ticks(range: (f64, f64), step: f64) -> Vec<f64> {
    let (k0, k1) = ((range.0 / step).ceil(), (range.1 / step).floor());
    if k0.is_finite() && k1.is_finite() && (0.0..=50.0).contains(&(k1 - k0)) {
        (k0 as i64..=k1 as i64).map(|k| k as f64 * step).collect()
    } else {
        vec![range.0, range.1]
    }
}

/// A 1–2–5 step near `raw`.
pub(super) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let f = raw / p;
    let m = if f < 1.5 {
        1.0
    } else if f < 3.0 {
        2.0
    } else if f < 7.0 {
        5.0
    } else {
        10.0
    };
    m * p
}

impl Axis {
    /// A numeric axis over `values` (base unit; non-finite ones ignored): logarithmic
    /// when `allow_log` and the values are all > 0 and span more than two decades, else
    /// linear with an SI prefix (or a ×10ⁿ factor) chosen by `reference`.
    pub(super) fn numeric(
        q: &Quantity,
        values: &[f64],
        allow_log: bool,
        reference: Reference,
    ) -> Self {
        let conv = if q.unit == Unit::Degrees {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        let v: Vec<f64> = values
            .iter()
            .map(|x| x * conv)
            .filter(|x| x.is_finite())
            .collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut ax = Axis {
            log: false,
            mul: conv,
            unit: String::new(),
            name: q.name.clone(),
            range: (0.0, 1.0),
            ticks: Vec::new(),
            minor: Vec::new(),
            decimals: 1,
            categories: None,
        };
        if allow_log && lo > 0.0 && hi / lo > 100.0 {
            ax.log = true;
            ax.unit = Self::unit_string(q.unit, 0);
            let (l, h) = (lo.log10(), hi.log10());
            let pad = 0.05 * (h - l);
            ax.range = (l - pad, h + pad);
            let decades: Vec<f64> = ((ax.range.0.ceil() as i32)..=(ax.range.1.floor() as i32))
                .map(f64::from)
                .collect();
            let thin = decades.len().div_ceil(7).max(1);
            ax.ticks = decades.iter().step_by(thin).copied().collect();
            ax.minor = ((ax.range.0.floor() as i32)..=(ax.range.1.ceil() as i32))
                .flat_map(|d| (1..10).map(move |k| f64::from(d) + f64::from(k).log10()))
                .filter(|c| *c > ax.range.0 && *c < ax.range.1)
                .collect();
            return ax;
        }
        // Linear: an SI prefix (or a power-of-ten factor) for the magnitude.
        let nonzero: Vec<f64> = v.iter().map(|x| x.abs()).filter(|x| *x > 0.0).collect();
        let magnitude = match reference {
            Reference::Max => nonzero.iter().copied().fold(0.0, f64::max),
            Reference::Geometric => {
                let a = nonzero.iter().copied().fold(f64::INFINITY, f64::min);
                let b = nonzero.iter().copied().fold(0.0, f64::max);
                (a * b).sqrt()
            }
        };
        let e = Self::exponent(q.unit, magnitude);
        ax.mul = conv * 10f64.powi(-e);
        ax.unit = Self::unit_string(q.unit, e);
        let (lo, hi) = if v.is_empty() {
            (0.0, 1.0)
        } else {
            (lo * 10f64.powi(-e), hi * 10f64.powi(-e))
        };
        let span = hi - lo;
        let pad = if span > 0.0 {
            0.06 * span
        } else if lo != 0.0 {
            0.1 * lo.abs()
        } else {
            1.0
        };
        ax.range = crate::finite_range(lo - pad, hi + pad);
        let step = nice_step((ax.range.1 - ax.range.0) / 5.0);
        ax.decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
        ax.ticks = linear_ticks(ax.range, step);
        ax
    }

    /// A categorical axis: one slot per label, at coordinates 0, 1, ….
    pub(super) fn categorical(name: &str, labels: Vec<String>) -> Self {
        let n = labels.len().max(1);
        Axis {
            log: false,
            mul: 1.0,
            unit: String::new(),
            name: name.to_owned(),
            range: (-0.5, n as f64 - 0.5),
            ticks: (0..labels.len()).map(|i| i as f64).collect(),
            minor: Vec::new(),
            decimals: 0,
            categories: Some(labels),
        }
    }

    /// Power of ten shown by the prefix: engineering steps for SI units; for other units
    /// only for magnitudes below 0.01 or from 10⁴ on; none for degrees.
    fn exponent(unit: Unit, magnitude: f64) -> i32 {
        if !(magnitude.is_finite() && magnitude > 0.0) || unit == Unit::Degrees {
            return 0;
        }
        let eng = ((magnitude.log10() / 3.0).floor() as i32) * 3;
        match unit {
            Unit::Si(_) => eng.clamp(-9, 9),
            _ if !(0.01..1e4).contains(&magnitude) => eng,
            _ => 0,
        }
    }

    /// The unit text for a power of ten `e`: "mm", "kN/m", "×10⁻³", "×10³ µs", "°".
    fn unit_string(unit: Unit, e: i32) -> String {
        match unit {
            Unit::Si(u) => {
                let p = SI_PREFIXES
                    .iter()
                    .find(|(x, _)| *x == e)
                    .map_or("", |p| p.1);
                format!("{p}{u}")
            }
            Unit::Degrees => "°".to_owned(),
            Unit::Plain if e == 0 => String::new(),
            Unit::Plain => format!("×{}", pow10_label(e)),
            Unit::Fixed(u) if e == 0 => u.to_owned(),
            Unit::Fixed(u) => format!("×{} {u}", pow10_label(e)),
        }
    }

    /// The unit text of the axis.
    pub(super) fn unit_text(&self) -> &str {
        &self.unit
    }

    /// The axis description: "name (unit)".
    pub(super) fn desc(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} ({})", self.name, self.unit)
        }
    }

    /// The coordinate of a value (NaN for a non-positive value on a log axis).
    pub(super) fn to_coord(&self, v: f64) -> f64 {
        let s = v * self.mul;
        if self.log {
            if s > 0.0 {
                s.log10()
            } else {
                f64::NAN
            }
        } else {
            s
        }
    }

    /// The label of a tick at coordinate `c`.
    pub(super) fn label(&self, c: f64) -> String {
        if let Some(cats) = &self.categories {
            let i = c.round();
            return if i >= 0.0 && (i as usize) < cats.len() {
                cats[i as usize].clone()
            } else {
                String::new()
            };
        }
        if self.log {
            pow10_label(c.round() as i32)
        } else {
            crate::tick_label(c, self.decimals)
        }
    }

    /// The plotters coordinate of the axis, with its own ticks.
    pub(super) fn spec(&self) -> Ticked {
        Ticked {
            lo: self.range.0,
            hi: self.range.1,
            ticks: self.ticks.clone(),
            minor: self.minor.clone(),
        }
    }
}

/// A linear plotters coordinate over `lo..hi` whose bold key points (labelled ticks and
/// grid lines) are `ticks` and light ones `minor`; labels come from the chart's formatter.
#[derive(Debug, Clone)]
pub(super) struct Ticked {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
    pub(super) minor: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let span = self.hi - self.lo;
        let len = f64::from(limit.1 - limit.0);
        if span == 0.0 || !value.is_finite() {
            return limit.0;
        }
        let r = (value - self.lo) / span;
        limit.0 + (len * r + 1e-3).floor() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::slug;
    use crate::sweep::tests::STIFFNESS;

    #[test]
    fn units_and_names() {
        let q = Quantity::of("table.stiffness_n_m");
        assert_eq!(
            (q.name.as_str(), q.unit),
            ("table stiffness k_e", Unit::Si("N/m"))
        );
        let q = Quantity::of("table.rpy_rad[0]");
        assert_eq!((q.name.as_str(), q.unit), ("table roll", Unit::Degrees));
        let q = Quantity::of("plan.table_position_m[2]");
        assert_eq!(
            (q.name.as_str(), q.unit),
            ("planned table position z", Unit::Si("m"))
        );
        assert_eq!(Quantity::of("force_overshoot_pct").unit, Unit::Fixed("%"));
        assert_eq!(Quantity::of("ctrl_tick_p99_us").unit, Unit::Fixed("µs"));
        assert_eq!(Quantity::of("table.damping_n_s_m").unit, Unit::Si("N·s/m"));
        assert_eq!(Quantity::of("impact_peak_n").unit, Unit::Si("N"));
        assert_eq!(Quantity::of("force_settle_s").unit, Unit::Si("s"));
        assert_eq!(Quantity::of("imp_resid_rel").unit, Unit::Plain);
        assert_eq!(Quantity::of("sensor.noise_scale").unit, Unit::Plain);
        assert_eq!(
            Quantity::of("sensor.noise_scale").name,
            "sensor noise scale"
        );
        assert_eq!(Quantity::of("z_phase_err_deg_max").unit, Unit::Fixed("°"));
        assert_eq!(Quantity::of("port_energy_min_j").unit, Unit::Si("J"));
        let user = Quantity::of("clik.gain");
        assert_eq!((user.name.as_str(), user.unit), ("clik gain", Unit::Plain));

        // Linear metres get a prefix; wide positive spans go logarithmic.
        let q = Quantity::of("imp_track_rms_m");
        let ax = Axis::numeric(&q, &[1e-4, 3e-4], true, Reference::Max);
        assert!(!ax.log);
        assert_eq!(ax.desc(), "RMS ‖p − p_r‖ in contact (µm)");
        assert!((ax.to_coord(3e-4) - 300.0).abs() < 1e-9);
        let ax = Axis::numeric(
            &Quantity::of("table.stiffness_n_m"),
            &STIFFNESS,
            true,
            Reference::Max,
        );
        assert!(ax.log);
        assert_eq!(ax.desc(), "table stiffness k_e (N/m)");
        assert_eq!(ax.ticks, [3.0, 4.0, 5.0, 6.0]);
        assert_eq!(ax.label(4.0), "10⁴");
        assert_eq!(pow10_label(-4), "10⁻⁴");
        // Two decades exactly stay linear; a zero prevents log.
        assert!(!Axis::numeric(&q, &[1e-4, 1e-2], true, Reference::Max).log);
        assert!(!Axis::numeric(&q, &[0.0, 1e-6, 1e-2], true, Reference::Max).log);
        // Degrees, ratios with a power-of-ten factor.
        let ax = Axis::numeric(
            &Quantity::of("table.rpy_rad[1]"),
            &[-0.0523599, 0.0523599],
            true,
            Reference::Max,
        );
        assert_eq!(ax.desc(), "table pitch (°)");
        assert!((ax.to_coord(0.0523599) - 3.0).abs() < 1e-4);
        let ax = Axis::numeric(
            &Quantity::of("imp_resid_rel"),
            &[0.002, 0.006],
            true,
            Reference::Max,
        );
        assert_eq!(ax.unit_text(), "×10⁻³");
        // Level labels over decades use the geometric prefix.
        let ax = Axis::numeric(
            &Quantity::of("table.stiffness_n_m"),
            &STIFFNESS,
            false,
            Reference::Geometric,
        );
        assert_eq!(ax.unit_text(), "kN/m");
        assert_eq!(sig_label(ax.to_coord(1e3), 3), "1");
        assert_eq!(sig_label(ax.to_coord(3162.3), 3), "3.16");
        assert_eq!(sig_label(-0.0123456, 3), "−0.0123");
        assert_eq!(slug("plan.table_position_m[2]"), "plan.table_position_m_2");
        assert_eq!(nice_step(0.23), 0.2);
        assert_eq!(nice_step(37.0), 50.0);
    }
}
