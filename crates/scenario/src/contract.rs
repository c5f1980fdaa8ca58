//! The names of the figures of the metrics contract, in the order every
//! output lists them (`metrics.csv`, the sweep summary, `[expect]` bounds).

/// The per-run figures (`metrics.csv`), in their order.
pub const NAMES: [&str; 45] = [
    "free_track_rms_m",
    "imp_track_rms_m",
    "imp_track_max_m",
    "imp_resid_rms_n",
    "imp_resid_rel",
    "imp_resid_rel_steady",
    "imp_resid_impact_rms_n",
    "impact_settle_s",
    "k_id_rel_err",
    "b_id_rel_err",
    "m_id_rel_err",
    "z_mag_err_db_max",
    "z_phase_err_deg_max",
    "z_band_hz",
    "z_coherence_min",
    "z_distortion_db",
    "z_linearity_err_db",
    "z_linearity_err_deg",
    "z_active_band_hz",
    "z_re_min_n_s_m",
    "z_condition_max",
    "z_rel_err_max",
    "z_periods_needed",
    "z_pred_err_db_max",
    "z_pred_err_deg_max",
    "id_fit_residual_rel",
    "id_band_lo_hz",
    "id_band_hi_hz",
    "tdc_stability_margin_min",
    "force_err_rms_n",
    "force_ss_err_n",
    "force_overshoot_pct",
    "force_settle_s",
    "impact_peak_n",
    "contact_loss_frac",
    "contact_chatter",
    "port_energy_min_j",
    "dish_peak_force_n",
    "dish_disp_max_m",
    "pos_converge_s",
    "force_converge_s",
    "ctrl_tick_p50_us",
    "ctrl_tick_p99_us",
    "diverged",
    "diverge_reason",
];

/// The figures measured with the wall clock (not reproducible run to run).
pub const TIMING_NAMES: [&str; 2] = ["ctrl_tick_p50_us", "ctrl_tick_p99_us"];

/// The final window's tracking figures and the run's peaks (`[metrics]
/// late_window_s`), in their order after [`NAMES`].
pub const LATE_NAMES: [&str; 10] = [
    "force_converge_after_step_s",
    "pos_err_rms_m",
    "pos_err_rms_late_m",
    "pos_err_max_late_m",
    "tang_err_rms_late_m",
    "normal_err_mean_late_m",
    "force_err_rms_late_n",
    "force_mean_late_n",
    "force_peak_n",
    "tau_max_nm",
];
