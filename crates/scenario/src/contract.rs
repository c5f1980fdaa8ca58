//! The figures of the metrics contract: each name with its unit and the
//! label figures show, in the order every output lists them
//! (`metrics.csv`, the sweep summary, `[expect]` bounds). The name lists
//! ([`NAMES`], [`LATE_NAMES`]) are made from the tables.

/// One figure of the contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Figure {
    /// Its name (unit in the name), as every output writes it.
    pub name: &'static str,
    /// Its unit (empty: dimensionless, a ratio or a count).
    pub unit: &'static str,
    /// What figures call it.
    pub label: &'static str,
}

/// The per-run figures (`metrics.csv`), in their order.
pub const FIGURES: [Figure; 45] = [
    Figure {
        name: "free_track_rms_m",
        unit: "m",
        label: "free-space RMS ‖p − p_d‖",
    },
    Figure {
        name: "imp_track_rms_m",
        unit: "m",
        label: "RMS ‖p − p_r‖ in contact",
    },
    Figure {
        name: "imp_track_max_m",
        unit: "m",
        label: "max ‖p − p_r‖ in contact",
    },
    Figure {
        name: "imp_resid_rms_n",
        unit: "N",
        label: "RMS impedance residual",
    },
    Figure {
        name: "imp_resid_rel",
        unit: "",
        label: "relative impedance residual",
    },
    Figure {
        name: "imp_resid_rel_steady",
        unit: "",
        label: "relative impedance residual, steady",
    },
    Figure {
        name: "imp_resid_impact_rms_n",
        unit: "N",
        label: "RMS impedance residual at impact",
    },
    Figure {
        name: "impact_settle_s",
        unit: "s",
        label: "impact settling time",
    },
    Figure {
        name: "k_id_rel_err",
        unit: "",
        label: "identified K, relative error",
    },
    Figure {
        name: "b_id_rel_err",
        unit: "",
        label: "identified B, relative error",
    },
    Figure {
        name: "m_id_rel_err",
        unit: "",
        label: "identified M, relative error",
    },
    Figure {
        name: "z_mag_err_db_max",
        unit: "dB",
        label: "max impedance magnitude error",
    },
    Figure {
        name: "z_phase_err_deg_max",
        unit: "°",
        label: "max impedance phase error",
    },
    Figure {
        name: "z_band_hz",
        unit: "Hz",
        label: "impedance band",
    },
    Figure {
        name: "z_coherence_min",
        unit: "",
        label: "min coherence",
    },
    Figure {
        name: "z_distortion_db",
        unit: "dB",
        label: "distortion at unexcited lines",
    },
    Figure {
        name: "z_linearity_err_db",
        unit: "dB",
        label: "linearity error, magnitude",
    },
    Figure {
        name: "z_linearity_err_deg",
        unit: "°",
        label: "linearity error, phase",
    },
    Figure {
        name: "z_active_band_hz",
        unit: "Hz",
        label: "active (Re Z < 0) from",
    },
    Figure {
        name: "z_re_min_n_s_m",
        unit: "N·s/m",
        label: "min equivalent damping",
    },
    Figure {
        name: "z_condition_max",
        unit: "",
        label: "max |Z_hand|/|Z|",
    },
    Figure {
        name: "z_rel_err_max",
        unit: "",
        label: "max relative standard error of Z",
    },
    Figure {
        name: "z_periods_needed",
        unit: "",
        label: "periods for 3 % error",
    },
    Figure {
        name: "z_pred_err_db_max",
        unit: "dB",
        label: "max prediction error, magnitude",
    },
    Figure {
        name: "z_pred_err_deg_max",
        unit: "°",
        label: "max prediction error, phase",
    },
    Figure {
        name: "id_fit_residual_rel",
        unit: "",
        label: "second-order fit residual",
    },
    Figure {
        name: "id_band_lo_hz",
        unit: "Hz",
        label: "fit band, low end",
    },
    Figure {
        name: "id_band_hi_hz",
        unit: "Hz",
        label: "fit band, high end",
    },
    Figure {
        name: "tdc_stability_margin_min",
        unit: "",
        label: "min TDC stability margin",
    },
    Figure {
        name: "force_err_rms_n",
        unit: "N",
        label: "RMS force error",
    },
    Figure {
        name: "force_ss_err_n",
        unit: "N",
        label: "steady-state force error",
    },
    Figure {
        name: "force_overshoot_pct",
        unit: "%",
        label: "force overshoot",
    },
    Figure {
        name: "force_settle_s",
        unit: "s",
        label: "force settling time",
    },
    Figure {
        name: "impact_peak_n",
        unit: "N",
        label: "impact peak force",
    },
    Figure {
        name: "contact_loss_frac",
        unit: "",
        label: "contact loss fraction",
    },
    Figure {
        name: "contact_chatter",
        unit: "",
        label: "contact chatter",
    },
    Figure {
        name: "port_energy_min_j",
        unit: "J",
        label: "min port energy",
    },
    Figure {
        name: "dish_peak_force_n",
        unit: "N",
        label: "peak dish contact force",
    },
    Figure {
        name: "dish_disp_max_m",
        unit: "m",
        label: "max dish displacement",
    },
    Figure {
        name: "pos_converge_s",
        unit: "s",
        label: "position convergence time",
    },
    Figure {
        name: "force_converge_s",
        unit: "s",
        label: "force convergence time",
    },
    Figure {
        name: "ctrl_tick_p50_us",
        unit: "µs",
        label: "controller tick, median",
    },
    Figure {
        name: "ctrl_tick_p99_us",
        unit: "µs",
        label: "controller tick, 99th pct.",
    },
    Figure {
        name: "diverged",
        unit: "",
        label: "fraction diverged",
    },
    Figure {
        name: "diverge_reason",
        unit: "s",
        label: "divergence time",
    },
];

/// The final window's tracking figures and the run's peaks (`[metrics]
/// late_window_s`), in their order after [`FIGURES`].
pub const LATE_FIGURES: [Figure; 10] = [
    Figure {
        name: "force_converge_after_step_s",
        unit: "s",
        label: "force convergence after the step",
    },
    Figure {
        name: "pos_err_rms_m",
        unit: "m",
        label: "RMS ‖p − p_d‖",
    },
    Figure {
        name: "pos_err_rms_late_m",
        unit: "m",
        label: "final RMS ‖p − p_d‖",
    },
    Figure {
        name: "pos_err_max_late_m",
        unit: "m",
        label: "final max ‖p − p_d‖",
    },
    Figure {
        name: "tang_err_rms_late_m",
        unit: "m",
        label: "final RMS tangential error",
    },
    Figure {
        name: "normal_err_mean_late_m",
        unit: "m",
        label: "final mean normal error",
    },
    Figure {
        name: "force_err_rms_late_n",
        unit: "N",
        label: "final RMS force error",
    },
    Figure {
        name: "force_mean_late_n",
        unit: "N",
        label: "final mean force",
    },
    Figure {
        name: "force_peak_n",
        unit: "N",
        label: "peak force",
    },
    Figure {
        name: "tau_max_nm",
        unit: "N·m",
        label: "peak joint torque",
    },
];

/// The names of `figures`, in their order.
const fn names<const N: usize>(figures: &[Figure; N]) -> [&'static str; N] {
    let mut out = [""; N];
    let mut i = 0;
    while i < N {
        out[i] = figures[i].name;
        i += 1;
    }
    out
}

/// The per-run figures' names (`metrics.csv`), in their order.
pub const NAMES: [&str; 45] = names(&FIGURES);

/// The figures measured with the wall clock (not reproducible run to run).
pub const TIMING_NAMES: [&str; 2] = ["ctrl_tick_p50_us", "ctrl_tick_p99_us"];

/// The final window's figures' names, in their order after [`NAMES`].
pub const LATE_NAMES: [&str; 10] = names(&LATE_FIGURES);

/// The figure of this name, of either table.
#[must_use]
pub fn figure(name: &str) -> Option<&'static Figure> {
    FIGURES.iter().chain(&LATE_FIGURES).find(|f| f.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_figure_has_one_name_and_a_label() {
        let mut seen: Vec<&str> = NAMES.iter().chain(&LATE_NAMES).copied().collect();
        let n = seen.len();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), n, "a name twice");
        for f in FIGURES.iter().chain(&LATE_FIGURES) {
            assert!(!f.label.is_empty(), "{}", f.name);
            assert!(TIMING_NAMES.iter().all(|t| figure(t).is_some()));
        }
        assert_eq!(figure("imp_track_rms_m").unwrap().unit, "m");
        assert_eq!(figure("tau_max_nm").unwrap().unit, "N·m");
    }
}
