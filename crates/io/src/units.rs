//! The unit a column's name says, for the field metadata of a Parquet column
//! (`unit`) and the JSON schemas of a recording.
//!
//! implab's column names end in their SI unit (`_m`, `_m_s`, `_n`, `_nm`,
//! `_rad`, `_s`, …, see the README); a figure with no unit (a ratio, a
//! fraction, a coherence) says so with `1`.

/// Name endings and their units, longest first where one ends another.
const SUFFIXES: [(&str, &str); 19] = [
    ("_n_s_m", "N·s/m"),
    ("_nm_rad", "N·m/rad"),
    ("_kg_m2", "kg·m²"),
    ("_m_s2", "m/s²"),
    ("_n_m", "N/m"),
    ("_m_s", "m/s"),
    ("_rad_s", "rad/s"),
    ("_deg_max", "deg"),
    ("_db_max", "dB"),
    ("_nm", "N·m"),
    ("_kg", "kg"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_db", "dB"),
    ("_hz", "Hz"),
    ("_pct", "%"),
    ("_us", "µs"),
    ("_j", "J"),
    ("_n", "N"),
];

/// Names of figures without a unit (the metrics contract's ratios, fractions
/// and flags), by their ending.
const DIMENSIONLESS: [&str; 11] = [
    "_rel",
    "_rel_err_max",
    "_condition_max",
    "_periods_needed",
    "_rel_err",
    "_rel_steady",
    "_frac",
    "coherence",
    "coherence_min",
    "chatter",
    "margin_min",
];

/// The unit of a column by its name: `N`, `m/s`, … ; `1` for a figure
/// without one; `None` when the name says nothing (an identifier, a text).
#[must_use]
pub fn unit_of(name: &str) -> Option<&'static str> {
    // a swept parameter is a dotted scenario key: its last part is the name
    let base = name.rsplit('.').next().unwrap_or(name);
    if let Some((_, u)) = SUFFIXES.iter().find(|(s, _)| base.ends_with(s)) {
        return Some(u);
    }
    if base.ends_with("_m") || base == "m" {
        return Some("m");
    }
    if base.ends_with("_s") || base == "t" {
        return Some("s");
    }
    if DIMENSIONLESS.iter().any(|d| base.ends_with(d)) || base == "diverged" {
        return Some("1");
    }
    None
}

/// The frame a trace column is in: `sensor` for the sensor-frame wrenches,
/// `joint` for joint values, `base` for the other vectors and forces; `None`
/// for time and flags.
#[must_use]
pub fn frame_of(name: &str) -> Option<&'static str> {
    let joint = |prefix: &str| {
        name.strip_prefix(prefix)
            .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
    };
    if name.starts_with("ft_sensor") {
        Some("sensor")
    } else if joint("q") || joint("tau") {
        Some("joint")
    } else if name == "t_s" || name == "planned_contact" {
        None
    } else {
        Some("base")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_trace_and_contract_column_has_its_unit() {
        for name in implab_core::record::header(7) {
            let want = if name == "planned_contact" {
                None
            } else if name.ends_with("_m_s") {
                Some("m/s")
            } else if name.ends_with("_nm") {
                Some("N·m")
            } else if name.ends_with("_n") {
                Some("N")
            } else if name.ends_with("_rad") {
                Some("rad")
            } else if name.ends_with("_m") {
                Some("m")
            } else {
                Some("s")
            };
            assert_eq!(unit_of(&name), want, "{name}");
        }
        for name in implab_scenario::contract::NAMES {
            assert!(
                unit_of(name).is_some() || name == "diverge_reason",
                "{name}"
            );
        }
        for name in implab_scenario::contract::LATE_NAMES {
            assert!(unit_of(name).is_some(), "{name}");
        }
        assert_eq!(unit_of("z_phase_err_deg_max"), Some("deg"));
        assert_eq!(unit_of("environment.table_stiffness_n_m"), Some("N/m"));
        assert_eq!(unit_of("imp_resid_rel"), Some("1"));
        assert_eq!(unit_of("run_id"), None);
        assert_eq!(frame_of("ft_sensor_meas_fx_n"), Some("sensor"));
        assert_eq!(frame_of("tau3_nm"), Some("joint"));
        assert_eq!(frame_of("q1_rad"), Some("joint"));
        assert_eq!(frame_of("p_r_x_m"), Some("base"));
        assert_eq!(frame_of("t_s"), None);
    }
}
