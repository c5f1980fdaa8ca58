//! Per-run figures of impedance and force accuracy, computed from a [`Trace`](crate::record::Trace).
//!
//! The names, units and definitions are the project's metrics contract
//! (the metrics contract of the project); this module is its reference implementation.
//! A figure that cannot be computed for a run (no contact phase, no desired force,
//! an ill-conditioned fit, a field the loop did not record) is a [`Metric`] whose
//! value is NaN and whose `reason` says why: never 0.
//!
//! # Phases
//! - *Contact phase*: samples whose true normal contact force
//!   [`Trace::contact_normal_n`](crate::record::Trace::contact_normal_n) exceeds [`MetricsConfig::contact_threshold_n`].
//! - *Contact run*: a maximal run of consecutive contact samples; its first sample is a
//!   *contact onset*.
//! - *Steady window*: the contact phase minus the samples less than
//!   [`MetricsConfig::steady_skip_s`] after the onset of their contact run.
//! - *Free phase*: the samples before the first contact onset (the whole run when it
//!   never touches).
//! - *Hold*: a maximal run of consecutive contact samples with the same finite
//!   [`Trace::f_des_n`](crate::record::Trace::f_des_n).
//!
//! Averages (RMS, mean) are over samples: the control loop ticks at a fixed rate.
//! Force figures use the magnitude convention of the trace: `F_n` =
//! [`Trace::contact_normal_n`](crate::record::Trace::contact_normal_n) (≥ 0) against `F_des` = [`Trace::f_des_n`](crate::record::Trace::f_des_n), a pressing
//! force of the same sign.
//!
//! # Files
//! This module holds the contract's figures ([`Metrics`], [`NAMES`], [`MetricsConfig`])
//! and their CSV and JSON forms; `compute.rs` is the reference [`compute`] over a whole
//! trace, [`streaming`] the same figures folded tick by tick as the loop runs,
//! [`stability`] the two figures of the Z-width map and [`tdc_margin`] TDC's stability
//! margin along the path run.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};

mod compute;
mod json;
pub mod late;
mod phases;
pub mod stability;
pub mod streaming;
pub mod tdc_margin;

pub use compute::compute;

/// Default contact threshold on the true normal force, N (the contract's 0.5 N).
pub const DEFAULT_CONTACT_THRESHOLD_N: f64 = 0.5;
/// Default time skipped after each contact onset to form the steady window, s.
pub const DEFAULT_STEADY_SKIP_S: f64 = 0.2;
/// Default length of the impact window after each contact onset, s.
pub const DEFAULT_IMPACT_WINDOW_S: f64 = 0.1;
pub use implab_scenario::sections::{DEFAULT_FORCE_BAND_N, DEFAULT_POS_BAND_M};
/// Settling band of `force_settle_s`: fraction of |F_des| (the band is the larger of
/// this and [`SETTLE_BAND_MIN_N`]).
pub const SETTLE_BAND_FRAC: f64 = 0.05;
/// Smallest settling band of `force_settle_s`, N.
pub const SETTLE_BAND_MIN_N: f64 = 0.5;

/// Why the identification figures are NaN in a run without `[excitation]`.
pub const NOT_IDENTIFIABLE: &str = "not identifiable without excitation";
/// Why the frequency-response figures are NaN in a run without `[excitation]`.
pub const NO_EXCITATION: &str = "no excitation: the run has no [excitation] section";
/// Why `tdc_stability_margin_min` is NaN for a loop that is not TDC.
pub const NOT_TDC: &str = "not a TDC inner loop (tdc, tdc_pid)";

/// Tolerance on time comparisons against window edges, s (absorbs the rounding of
/// `t = k·dt`).
const TIME_EPS_S: f64 = 1e-9;

/// What the metrics need to know beyond the trace: the target impedance and the
/// thresholds of the phases.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsConfig {
    /// Desired translational inertia `M_d`, diagonal in the task frame, kg.
    pub m_d: Vector3<f64>,
    /// Desired translational damping `B_d`, diagonal in the task frame, N·s/m.
    pub b_d: Vector3<f64>,
    /// Desired translational stiffness `K_d`, diagonal in the task frame, N/m.
    pub k_d: Vector3<f64>,
    /// Which task-frame axes (x, y, z) are impedance-controlled. The impedance residual
    /// (`imp_resid_*`) is computed on these axes only: an inactive axis is treated as
    /// infinitely stiff (the controller tracks `x_d` there), so it has no target
    /// impedance to check. The identification (`k_id_*`, `b_id_*`) needs the task z
    /// axis active.
    pub active: [bool; 3],
    /// Orientation of the task frame in the base frame (columns: task axes in base
    /// coordinates); its z axis is the planned contact normal.
    pub task_rot: Rotation3<f64>,
    /// Contact threshold on the true normal force, N.
    pub contact_threshold_n: f64,
    /// Time skipped after each contact onset to form the steady window, s.
    pub steady_skip_s: f64,
    /// Length of the impact window after each contact onset (`impact_peak_n`), s.
    pub impact_window_s: f64,
    /// Band on ‖p − p_d‖ for `pos_converge_s`, m.
    pub pos_band_m: f64,
    /// Band on |F_n − F_des| for `force_converge_s`, N.
    pub force_band_n: f64,
}

impl MetricsConfig {
    /// A configuration with the given target impedance (task frame: kg, N·s/m, N/m), all
    /// three axes active, the task frame equal to the base frame (normal = base z) and
    /// the default thresholds (`DEFAULT_*` constants of this module).
    #[must_use]
    pub fn new(m_d: Vector3<f64>, b_d: Vector3<f64>, k_d: Vector3<f64>) -> Self {
        Self {
            m_d,
            b_d,
            k_d,
            active: [true; 3],
            task_rot: Rotation3::identity(),
            contact_threshold_n: DEFAULT_CONTACT_THRESHOLD_N,
            steady_skip_s: DEFAULT_STEADY_SKIP_S,
            impact_window_s: DEFAULT_IMPACT_WINDOW_S,
            pos_band_m: DEFAULT_POS_BAND_M,
            force_band_n: DEFAULT_FORCE_BAND_N,
        }
    }
}

/// One figure: its value in the unit its name gives, or NaN with the reason it could
/// not be computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// The value, in the unit of the figure's name; NaN when it cannot be computed.
    pub value: f64,
    /// Why the value is NaN (`None` when it is finite).
    pub reason: Option<String>,
}

impl Metric {
    /// A computed value. A non-finite value (from non-finite samples in the trace) gets
    /// a reason saying so and is stored as NaN.
    #[must_use]
    pub fn new(value: f64) -> Self {
        if value.is_finite() {
            Self {
                value,
                reason: None,
            }
        } else {
            Self::nan("non-finite samples in the trace")
        }
    }

    /// A figure that cannot be computed: NaN with `reason`.
    #[must_use]
    pub fn nan(reason: impl Into<String>) -> Self {
        Self {
            value: f64::NAN,
            reason: Some(reason.into()),
        }
    }

    /// Whether the value is finite (the figure was computed).
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.value.is_finite()
    }
}

impl From<Result<f64, String>> for Metric {
    fn from(r: Result<f64, String>) -> Self {
        match r {
            Ok(v) => Self::new(v),
            Err(reason) => Self::nan(reason),
        }
    }
}

/// Every per-run figure of the metrics contract, under the contract's names.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// RMS of ‖p − p_d‖ over the free phase, m.
    pub free_track_rms_m: Metric,
    /// RMS of ‖p − p_r‖ over the contact phase, m.
    pub imp_track_rms_m: Metric,
    /// Max of ‖p − p_r‖ over the contact phase, m.
    pub imp_track_max_m: Metric,
    /// RMS over the contact phase of the translational impedance residual
    /// ‖M_d(ẍ_d − ẍ) + B_d(ẋ_d − ẋ) + K_d(x_d − x) − F_int‖ on the active task axes,
    /// with ground truth, N.
    pub imp_resid_rms_n: Metric,
    /// `imp_resid_rms_n` over the RMS of ‖F_int‖ (active task axes) in the contact
    /// phase, dimensionless (0 = perfect target impedance).
    pub imp_resid_rel: Metric,
    /// The residual of `imp_resid_rms_n` over the steady window only, relative to the
    /// RMS of ‖F_int‖ there, dimensionless (the rendered impedance, not the impact).
    pub imp_resid_rel_steady: Metric,
    /// RMS of the residual over the contact samples less than `steady_skip_s` after
    /// their contact onset (the impacts), N.
    pub imp_resid_impact_rms_n: Metric,
    /// Worst time over the contact runs from the onset until the normal force stays
    /// within max(5 % of its steady-window mean, 0.5 N) of that mean to the end of the
    /// run, s.
    pub impact_settle_s: Metric,
    /// Relative error (K̂ − K_d)/K_d of the stiffness identified from excitation
    /// ([`crate::frf`]), dimensionless; NaN without excitation.
    pub k_id_rel_err: Metric,
    /// Relative error (B̂ − B_d)/B_d of the identified damping, dimensionless.
    pub b_id_rel_err: Metric,
    /// Relative error (M̂ − M_d)/M_d of the identified inertia, dimensionless.
    pub m_id_rel_err: Metric,
    /// Max over the coherent bins of the band of |20 log10 |Z/Z_d||, dB.
    pub z_mag_err_db_max: Metric,
    /// Max over the coherent bins of |∠Z − ∠Z_d|, degrees.
    pub z_phase_err_deg_max: Metric,
    /// Highest frequency up to which the magnitude error stays within 1 dB and the
    /// phase error within 10°, Hz.
    pub z_band_hz: Metric,
    /// Lowest magnitude-squared coherence over the band, dimensionless.
    pub z_coherence_min: Metric,
    /// Power at the multisine's unexcited lines relative to the excited ones, dB
    /// ([`crate::frf`]: above −30 dB the band and the identification are NaN).
    pub z_distortion_db: Metric,
    /// Largest change of |Z| between the two amplitudes of the linearity check, dB.
    pub z_linearity_err_db: Metric,
    /// Largest change of ∠Z between the two amplitudes, degrees.
    pub z_linearity_err_deg: Metric,
    /// Lowest coherent frequency where the rendering is active (Re(F/V) = Im Z/ω < 0), Hz.
    pub z_active_band_hz: Metric,
    /// Min over the coherent bins of Re(F/V) = Im Z/ω, the equivalent damping, N·s/m.
    pub z_re_min_n_s_m: Metric,
    /// Max over the coherent bins of |Z_hand|/|Z| (1 in free space), dimensionless.
    pub z_condition_max: Metric,
    /// Max over the coherent bins of the relative standard error of Z, dimensionless.
    pub z_rel_err_max: Metric,
    /// Periods the worst coherent bin needs for a 3 % standard error, count.
    pub z_periods_needed: Metric,
    /// Max over the coherent bins of |20 log10 |Z/Z_pred|| (the linear prediction), dB.
    pub z_pred_err_db_max: Metric,
    /// Max over the coherent bins of |∠Z − ∠Z_pred|, degrees.
    pub z_pred_err_deg_max: Metric,
    /// Normalised residual of the second-order fit of Z, dimensionless.
    pub id_fit_residual_rel: Metric,
    /// Lowest frequency of the second-order fit, Hz.
    pub id_band_lo_hz: Metric,
    /// Highest frequency of the second-order fit, Hz.
    pub id_band_hi_hz: Metric,
    /// TDC loops: min over the run of 1 − ‖I − M(q)⁻¹M̄‖₂ with the true joint-space
    /// inertia, dimensionless (positive: the sufficient condition holds).
    pub tdc_stability_margin_min: Metric,
    /// RMS of (F_n − F_des) over the steady window where F_des is finite, N.
    pub force_err_rms_n: Metric,
    /// Mean of (F_n − F_des) over the last 20 % of the samples of every hold, N.
    pub force_ss_err_n: Metric,
    /// Peak of (F_n − F_des)/F_des over the contact phase, % (negative when F_n never
    /// reaches F_des).
    pub force_overshoot_pct: Metric,
    /// Time from contact onset until F_n stays within max(5 % |F_des|, 0.5 N) of F_des,
    /// s: judged on the contact samples with a finite F_des of each run of planned
    /// contact (the whole run when none is planned), from its first contact sample;
    /// the worst segment.
    pub force_settle_s: Metric,
    /// Max normal force within `impact_window_s` after any contact onset, N.
    pub impact_peak_n: Metric,
    /// Fraction of the planned-contact samples without contact, dimensionless.
    pub contact_loss_frac: Metric,
    /// Standard deviation over mean of the normal force over the steady window,
    /// dimensionless (0: a quiet contact; ≳ 0.3: chatter).
    pub contact_chatter: Metric,
    /// Minimum over the run of the energy delivered to the robot through the contact
    /// port (velocity relative to the desired motion) minus the energy the target
    /// impedance would store on the tool's motion, J; below −1e-3 J the loop generated energy
    /// (see [`stability`]).
    pub port_energy_min_j: Metric,
    /// Max contact force between the robot/tool and any dinnerware, N.
    pub dish_peak_force_n: Metric,
    /// Max displacement of any dinnerware body from its initial position, m.
    pub dish_disp_max_m: Metric,
    /// Time from the first sample after which ‖p − p_d‖ stays within `pos_band_m`, s.
    pub pos_converge_s: Metric,
    /// Time from the first sample after which |F_n − F_des| stays within
    /// `force_band_n`, s, judged on the samples with a finite F_des and planned contact
    /// (all samples with a finite F_des when no contact is planned).
    pub force_converge_s: Metric,
    /// Median wall time of one controller update, µs.
    pub ctrl_tick_p50_us: Metric,
    /// 99th percentile of the wall time of one controller update, µs.
    pub ctrl_tick_p99_us: Metric,
    /// Whether the run diverged (NaN/Inf, a simulator warning, left the workspace);
    /// the other figures are then not trusted.
    pub diverged: bool,
    /// Simulation time at which the run diverged, s (NaN when it did not).
    pub diverge_t_s: f64,
    /// Why the run diverged (empty when it did not).
    pub diverge_reason: String,
    /// The final window's tracking figures (`[metrics] late_window_s`; none
    /// without it), after the contract's in [`Metrics::to_rows`].
    pub late: Option<late::LateFigures>,
    /// The loops that ran (not a figure: set by the run; empty until then).
    pub loops: LoopNames,
}

/// The names of the loops of a run: a user's loop by its name, a built-in
/// one by its `controller.inner` / `controller.outer` key (`tdc`,
/// `impedance`). `metrics.csv` and `metrics.json` end with them
/// (`inner_loop`, `outer_loop`: no value, the name as the note).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LoopNames {
    /// The inner loop's name.
    pub inner: String,
    /// The outer loop's name.
    pub outer: String,
}

/// The names of the rows that name the loops, after the figures.
pub const LOOP_ROWS: [&str; 2] = ["inner_loop", "outer_loop"];

pub use implab_scenario::contract::{NAMES, TIMING_NAMES};

impl Metrics {
    /// The figures in contract order as `(name, value, note)`.
    ///
    /// `diverged` has value 1 or 0. `diverge_reason` carries the divergence time in s
    /// as its value (NaN when the run did not diverge) and the reason as its note.
    #[must_use]
    pub fn to_rows(&self) -> Vec<(&'static str, f64, Option<String>)> {
        let m = |name: &'static str, x: &Metric| (name, x.value, x.reason.clone());
        let mut rows = vec![
            m("free_track_rms_m", &self.free_track_rms_m),
            m("imp_track_rms_m", &self.imp_track_rms_m),
            m("imp_track_max_m", &self.imp_track_max_m),
            m("imp_resid_rms_n", &self.imp_resid_rms_n),
            m("imp_resid_rel", &self.imp_resid_rel),
            m("imp_resid_rel_steady", &self.imp_resid_rel_steady),
            m("imp_resid_impact_rms_n", &self.imp_resid_impact_rms_n),
            m("impact_settle_s", &self.impact_settle_s),
            m("k_id_rel_err", &self.k_id_rel_err),
            m("b_id_rel_err", &self.b_id_rel_err),
            m("m_id_rel_err", &self.m_id_rel_err),
            m("z_mag_err_db_max", &self.z_mag_err_db_max),
            m("z_phase_err_deg_max", &self.z_phase_err_deg_max),
            m("z_band_hz", &self.z_band_hz),
            m("z_coherence_min", &self.z_coherence_min),
            m("z_distortion_db", &self.z_distortion_db),
            m("z_linearity_err_db", &self.z_linearity_err_db),
            m("z_linearity_err_deg", &self.z_linearity_err_deg),
            m("z_active_band_hz", &self.z_active_band_hz),
            m("z_re_min_n_s_m", &self.z_re_min_n_s_m),
            m("z_condition_max", &self.z_condition_max),
            m("z_rel_err_max", &self.z_rel_err_max),
            m("z_periods_needed", &self.z_periods_needed),
            m("z_pred_err_db_max", &self.z_pred_err_db_max),
            m("z_pred_err_deg_max", &self.z_pred_err_deg_max),
            m("id_fit_residual_rel", &self.id_fit_residual_rel),
            m("id_band_lo_hz", &self.id_band_lo_hz),
            m("id_band_hi_hz", &self.id_band_hi_hz),
            m("tdc_stability_margin_min", &self.tdc_stability_margin_min),
            m("force_err_rms_n", &self.force_err_rms_n),
            m("force_ss_err_n", &self.force_ss_err_n),
            m("force_overshoot_pct", &self.force_overshoot_pct),
            m("force_settle_s", &self.force_settle_s),
            m("impact_peak_n", &self.impact_peak_n),
            m("contact_loss_frac", &self.contact_loss_frac),
            m("contact_chatter", &self.contact_chatter),
            m("port_energy_min_j", &self.port_energy_min_j),
            m("dish_peak_force_n", &self.dish_peak_force_n),
            m("dish_disp_max_m", &self.dish_disp_max_m),
            m("pos_converge_s", &self.pos_converge_s),
            m("force_converge_s", &self.force_converge_s),
            m("ctrl_tick_p50_us", &self.ctrl_tick_p50_us),
            m("ctrl_tick_p99_us", &self.ctrl_tick_p99_us),
            ("diverged", if self.diverged { 1.0 } else { 0.0 }, None),
            (
                "diverge_reason",
                self.diverge_t_s,
                Some(if self.diverged {
                    self.diverge_reason.clone()
                } else {
                    "not diverged".to_owned()
                }),
            ),
        ];
        if let Some(l) = &self.late {
            rows.extend(l.to_rows());
        }
        rows
    }

    /// The rows of the output files: [`Metrics::to_rows`], then the loops'
    /// names ([`LOOP_ROWS`]: value NaN, the name as the note) once the run
    /// has set them.
    fn output_rows(&self) -> Vec<(&'static str, f64, Option<String>)> {
        let mut rows = self.to_rows();
        for (row, name) in LOOP_ROWS
            .into_iter()
            .zip([&self.loops.inner, &self.loops.outer])
        {
            if !name.is_empty() {
                rows.push((row, f64::NAN, Some(name.clone())));
            }
        }
        rows
    }

    /// The figures as CSV text: header `metric,value,note`, one row per figure of
    /// [`Metrics::to_rows`], then the loops' names (`inner_loop,,tdc`); NaN is
    /// written `NaN`, an absent note as an empty field, notes quoted as RFC 4180
    /// requires.
    #[must_use]
    pub fn to_csv_string(&self) -> String {
        rows_csv(self.output_rows())
    }

    /// [`Metrics::to_rows`], the loops' names and, last, the row
    /// `code_version` (value NaN, the code version as its note;
    /// [`crate::provenance`]): what a run's `metrics.csv` and `metrics.json`
    /// hold.
    #[must_use]
    pub fn to_rows_with_code_version(
        &self,
        code_version: &str,
    ) -> Vec<(&'static str, f64, Option<String>)> {
        let mut rows = self.output_rows();
        rows.push((
            "code_version",
            f64::NAN,
            Some(crate::provenance::or_unknown(code_version).to_owned()),
        ));
        rows
    }

    /// [`Metrics::to_csv_string`] with the `code_version` row.
    #[must_use]
    pub fn to_csv_string_with_code_version(&self, code_version: &str) -> String {
        rows_csv(self.to_rows_with_code_version(code_version))
    }

    /// [`Metrics::to_json_string`] with the `code_version` member.
    #[must_use]
    pub fn to_json_string_with_code_version(&self, code_version: &str) -> String {
        json::to_string(&self.to_rows_with_code_version(code_version))
    }

    /// Writes [`Metrics::to_csv_string`] to `path`.
    ///
    /// # Errors
    /// Any I/O error creating or writing the file.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_csv_string())
    }

    /// The figures as a JSON object `{ "name": { "value": number|null, "note":
    /// string|null }, … }` in contract order, then the loops' names
    /// (`"inner_loop": {"value": null, "note": "tdc"}`); NaN (not representable in
    /// JSON) is `null`, with its reason as the note.
    #[must_use]
    pub fn to_json_string(&self) -> String {
        json::to_string(&self.output_rows())
    }

    /// Writes [`Metrics::to_json_string`] to `path`.
    ///
    /// # Errors
    /// Any I/O error creating or writing the file.
    pub fn write_json(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_json_string())
    }
}

/// Rows of figures as CSV text: header `metric,value,note`; the loops' rows
/// ([`LOOP_ROWS`]) with an empty value.
fn rows_csv(rows: Vec<(&'static str, f64, Option<String>)>) -> String {
    let rows = rows.into_iter().map(|(name, value, note)| {
        let value = if LOOP_ROWS.contains(&name) {
            String::new()
        } else {
            fmt_value(value)
        };
        [name.to_owned(), value, note.unwrap_or_default()]
    });
    crate::record::csv_text(
        std::iter::once(["metric", "value", "note"].map(String::from)).chain(rows),
    )
}

/// A value as CSV/JSON text: shortest round-trip form (`15.0`, `1e-7`), `NaN`, `inf`.
pub(crate) fn fmt_value(v: f64) -> String {
    format!("{v:?}")
}

/// Every figure NaN with the same reason, but the tick times and the divergence.
pub(crate) fn all_nan(
    nan: Metric,
    (ctrl_tick_p50_us, ctrl_tick_p99_us): (Metric, Metric),
    (diverged, diverge_t_s, diverge_reason): (bool, f64, String),
) -> Metrics {
    Metrics {
        free_track_rms_m: nan.clone(),
        imp_track_rms_m: nan.clone(),
        imp_track_max_m: nan.clone(),
        imp_resid_rms_n: nan.clone(),
        imp_resid_rel: nan.clone(),
        imp_resid_rel_steady: nan.clone(),
        imp_resid_impact_rms_n: nan.clone(),
        impact_settle_s: nan.clone(),
        k_id_rel_err: nan.clone(),
        b_id_rel_err: nan.clone(),
        m_id_rel_err: nan.clone(),
        z_mag_err_db_max: nan.clone(),
        z_phase_err_deg_max: nan.clone(),
        z_band_hz: nan.clone(),
        z_coherence_min: nan.clone(),
        z_distortion_db: nan.clone(),
        z_linearity_err_db: nan.clone(),
        z_linearity_err_deg: nan.clone(),
        z_active_band_hz: nan.clone(),
        z_re_min_n_s_m: nan.clone(),
        z_condition_max: nan.clone(),
        z_rel_err_max: nan.clone(),
        z_periods_needed: nan.clone(),
        z_pred_err_db_max: nan.clone(),
        z_pred_err_deg_max: nan.clone(),
        id_fit_residual_rel: nan.clone(),
        id_band_lo_hz: nan.clone(),
        id_band_hi_hz: nan.clone(),
        tdc_stability_margin_min: nan.clone(),
        force_err_rms_n: nan.clone(),
        force_ss_err_n: nan.clone(),
        force_overshoot_pct: nan.clone(),
        force_settle_s: nan.clone(),
        impact_peak_n: nan.clone(),
        contact_loss_frac: nan.clone(),
        contact_chatter: nan.clone(),
        port_energy_min_j: nan.clone(),
        dish_peak_force_n: nan.clone(),
        dish_disp_max_m: nan.clone(),
        pos_converge_s: nan.clone(),
        force_converge_s: nan,
        ctrl_tick_p50_us,
        ctrl_tick_p99_us,
        diverged,
        diverge_t_s,
        diverge_reason,
        late: None,
        loops: LoopNames::default(),
    }
}

/// The figures of `a` and `b` that differ (value bits, or NaN against a number, or the
/// note), leaving out those named in `skip`: one line each, empty when they agree.
#[must_use]
pub fn differences(a: &Metrics, b: &Metrics, skip: &[&str]) -> Vec<String> {
    a.to_rows()
        .into_iter()
        .zip(b.to_rows())
        .filter(|(x, _)| !skip.contains(&x.0))
        .filter(|(x, y)| {
            !(x.1.to_bits() == y.1.to_bits() || (x.1.is_nan() && y.1.is_nan())) || x.2 != y.2
        })
        .map(|(x, y)| {
            format!(
                "{}: {:?} ({:?}) against {:?} ({:?})",
                x.0, x.1, x.2, y.1, y.2
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::compute::tests::{cfg, compute, pulse_trace};
    use crate::record::Trace;

    #[test]
    fn csv_and_json_output() {
        let mut m = compute(&pulse_trace(), &cfg(), &[], None);
        m.force_settle_s = Metric::nan("a \"quoted\", reason");
        let csv = m.to_csv_string();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "metric,value,note");
        assert_eq!(lines.len(), 1 + m.to_rows().len());
        assert!(lines.contains(&"impact_peak_n,15.0,"));
        assert!(lines.contains(&"ctrl_tick_p50_us,NaN,no controller tick timings"));
        assert!(lines.contains(&"force_settle_s,NaN,\"a \"\"quoted\"\", reason\""));
        assert!(lines.contains(&"diverged,0.0,"));
        assert!(lines.contains(&"diverge_reason,NaN,not diverged"));
        // the loops' names, once a run has set them
        m.loops = LoopNames {
            inner: "clik".into(),
            outer: "impedance".into(),
        };
        let named = m.to_csv_string();
        assert!(
            named.ends_with("inner_loop,,clik\nouter_loop,,impedance\n"),
            "{named}"
        );
        assert!(m
            .to_json_string()
            .contains("\"inner_loop\": {\"value\": null, \"note\": \"clik\"}"));
        m.loops = LoopNames::default();

        let json = m.to_json_string();
        assert!(json.contains("\"impact_peak_n\": {\"value\": 15.0, \"note\": null},"));
        assert!(json.contains(
            "\"force_settle_s\": {\"value\": null, \"note\": \"a \\\"quoted\\\", reason\"}"
        ));
        assert!(json.trim_end().ends_with('}'));

        let dir = std::env::temp_dir();
        let id = std::process::id();
        let csv_path = dir.join(format!("implab-metrics-{id}.csv"));
        let json_path = dir.join(format!("implab-metrics-{id}.json"));
        m.write_csv(&csv_path).unwrap();
        m.write_json(&json_path).unwrap();
        assert_eq!(std::fs::read_to_string(&csv_path).unwrap(), csv);
        assert_eq!(std::fs::read_to_string(&json_path).unwrap(), json);
        std::fs::remove_file(csv_path).unwrap();
        std::fs::remove_file(json_path).unwrap();
    }

    #[test]
    fn names_match_rows() {
        let m = compute(
            &Trace::default(),
            &MetricsConfig::new(
                Vector3::repeat(1.0),
                Vector3::repeat(1.0),
                Vector3::repeat(1.0),
            ),
            &[],
            None,
        );
        let names: Vec<&str> = m.to_rows().iter().map(|r| r.0).collect();
        assert_eq!(names, NAMES);
    }
}
