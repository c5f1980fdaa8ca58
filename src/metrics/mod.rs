//! Per-run figures of impedance and force accuracy, computed from a [`Trace`].
//!
//! The names, units and definitions are the project's metrics contract
//! (the metrics contract of the project); this module is its reference implementation.
//! A figure that cannot be computed for a run (no contact phase, no desired force,
//! an ill-conditioned fit, a field the loop did not record) is a [`Metric`] whose
//! value is NaN and whose `reason` says why: never 0.
//!
//! # Phases
//! - *Contact phase*: samples whose true normal contact force
//!   [`Trace::contact_normal_n`] exceeds [`MetricsConfig::contact_threshold_n`].
//! - *Contact run*: a maximal run of consecutive contact samples; its first sample is a
//!   *contact onset*.
//! - *Steady window*: the contact phase minus the samples less than
//!   [`MetricsConfig::steady_skip_s`] after the onset of their contact run.
//! - *Free phase*: the samples before the first contact onset (the whole run when it
//!   never touches).
//! - *Hold*: a maximal run of consecutive contact samples with the same finite
//!   [`Trace::f_des_n`].
//!
//! Averages (RMS, mean) are over samples: the control loop ticks at a fixed rate.
//! Force figures use the magnitude convention of the trace: `F_n` =
//! [`Trace::contact_normal_n`] (≥ 0) against `F_des` = [`Trace::f_des_n`], a pressing
//! force of the same sign.

use std::ops::Range;
use std::path::Path;

use nalgebra::{Rotation3, Vector3};

use crate::record::Trace;

mod json;
pub mod stability;
pub mod streaming;
pub mod tdc_margin;

/// Default contact threshold on the true normal force, N (the contract's 0.5 N).
pub const DEFAULT_CONTACT_THRESHOLD_N: f64 = 0.5;
/// Default time skipped after each contact onset to form the steady window, s.
pub const DEFAULT_STEADY_SKIP_S: f64 = 0.2;
/// Default length of the impact window after each contact onset, s.
pub const DEFAULT_IMPACT_WINDOW_S: f64 = 0.1;
/// Default band of `pos_converge_s` on ‖p − p_d‖, m.
pub const DEFAULT_POS_BAND_M: f64 = 1e-3;
/// Default band of `force_converge_s` on |F_n − F_des|, N.
pub const DEFAULT_FORCE_BAND_N: f64 = 0.5;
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
    /// ([`crate::frequency::frf`]), dimensionless; NaN without excitation.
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
}

/// Names of the figures of [`Metrics::to_rows`], in that order.
pub const NAMES: [&str; 32] = [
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

impl Metrics {
    /// The figures in contract order as `(name, value, note)`.
    ///
    /// `diverged` has value 1 or 0. `diverge_reason` carries the divergence time in s
    /// as its value (NaN when the run did not diverge) and the reason as its note.
    #[must_use]
    pub fn to_rows(&self) -> Vec<(&'static str, f64, Option<String>)> {
        let m = |name: &'static str, x: &Metric| (name, x.value, x.reason.clone());
        vec![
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
        ]
    }

    /// The figures as CSV text: header `metric,value,note`, one row per figure of
    /// [`Metrics::to_rows`]; NaN is written `NaN`, an absent note as an empty field,
    /// notes quoted as RFC 4180 requires.
    #[must_use]
    pub fn to_csv_string(&self) -> String {
        let rows = self.to_rows().into_iter().map(|(name, value, note)| {
            [name.to_owned(), fmt_value(value), note.unwrap_or_default()]
        });
        crate::record::csv_text(
            std::iter::once(["metric", "value", "note"].map(String::from)).chain(rows),
        )
    }

    /// Writes [`Metrics::to_csv_string`] to `path`.
    ///
    /// # Errors
    /// Any I/O error creating or writing the file.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_csv_string())
    }

    /// The figures as a JSON object `{ "name": { "value": number|null, "note":
    /// string|null }, … }` in contract order; NaN (not representable in JSON) is
    /// `null`, with its reason as the note.
    #[must_use]
    pub fn to_json_string(&self) -> String {
        json::to_string(&self.to_rows())
    }

    /// Writes [`Metrics::to_json_string`] to `path`.
    ///
    /// # Errors
    /// Any I/O error creating or writing the file.
    pub fn write_json(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_json_string())
    }
}

/// A value as CSV/JSON text: shortest round-trip form (`15.0`, `1e-7`), `NaN`, `inf`.
pub(crate) fn fmt_value(v: f64) -> String {
    format!("{v:?}")
}

/// Computes every figure of one run.
///
/// - `trace`: the run's samples; a field whose length differs from [`Trace::t_s`]
///   makes the figures that need it NaN with a reason naming it.
/// - `cfg`: target impedance and thresholds.
/// - `tick_times_us`: wall time of each controller update, µs (may be empty).
/// - `divergence`: `Some((t_s, reason))` when the run diverged at simulation time
///   `t_s` (s). The other figures are still computed from the trace as it is.
#[must_use]
pub fn compute(
    trace: &Trace,
    cfg: &MetricsConfig,
    tick_times_us: &[f64],
    divergence: Option<(f64, String)>,
) -> Metrics {
    let (diverged, diverge_t_s, diverge_reason) = match divergence {
        Some((t, r)) => (true, t, r),
        None => (false, f64::NAN, String::new()),
    };
    let (ctrl_tick_p50_us, ctrl_tick_p99_us) = tick_percentiles(tick_times_us);

    let ph = match Phases::new(trace, cfg) {
        Ok(ph) => ph,
        Err(reason) => {
            return all_nan(
                Metric::nan(reason),
                (ctrl_tick_p50_us, ctrl_tick_p99_us),
                (diverged, diverge_t_s, diverge_reason),
            );
        }
    };

    let (imp_track_rms_m, imp_track_max_m) = split(imp_track(trace, &ph));
    let (imp_resid_rms_n, imp_resid_rel) = imp_resid(trace, cfg, &ph);
    let (imp_resid_rel_steady, imp_resid_impact_rms_n) = imp_resid_split(trace, cfg, &ph);
    Metrics {
        free_track_rms_m: free_track(trace, &ph).into(),
        imp_track_rms_m,
        imp_track_max_m,
        imp_resid_rms_n,
        imp_resid_rel,
        imp_resid_rel_steady,
        imp_resid_impact_rms_n,
        impact_settle_s: impact_settle(&ph).into(),
        k_id_rel_err: Metric::nan(NOT_IDENTIFIABLE),
        b_id_rel_err: Metric::nan(NOT_IDENTIFIABLE),
        m_id_rel_err: Metric::nan(NOT_IDENTIFIABLE),
        z_mag_err_db_max: Metric::nan(NO_EXCITATION),
        z_phase_err_deg_max: Metric::nan(NO_EXCITATION),
        z_band_hz: Metric::nan(NO_EXCITATION),
        z_coherence_min: Metric::nan(NO_EXCITATION),
        tdc_stability_margin_min: Metric::nan(NOT_TDC),
        force_err_rms_n: force_err_rms(trace, &ph).into(),
        force_ss_err_n: force_ss_err(trace, &ph).into(),
        force_overshoot_pct: force_overshoot(trace, &ph).into(),
        force_settle_s: force_settle(trace, &ph).into(),
        impact_peak_n: impact_peak(cfg, &ph).into(),
        contact_loss_frac: contact_loss(trace, &ph).into(),
        contact_chatter: stability::contact_chatter(trace, &ph),
        port_energy_min_j: stability::port_energy_min(trace, cfg, ph.n),
        dish_peak_force_n: max_finite("dish_force_n", &trace.dish_force_n, ph.n).into(),
        dish_disp_max_m: max_finite("dish_disp_m", &trace.dish_disp_m, ph.n).into(),
        pos_converge_s: pos_converge(trace, cfg, &ph).into(),
        force_converge_s: force_converge(trace, cfg, &ph).into(),
        ctrl_tick_p50_us,
        ctrl_tick_p99_us,
        diverged,
        diverge_t_s,
        diverge_reason,
    }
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

fn split(r: Result<(f64, f64), String>) -> (Metric, Metric) {
    match r {
        Ok((a, b)) => (Metric::new(a), Metric::new(b)),
        Err(e) => (Metric::nan(e.clone()), Metric::nan(e)),
    }
}

/// A trace field checked to hold one entry per sample.
fn field<'a, T>(name: &str, v: &'a [T], n: usize) -> Result<&'a [T], String> {
    if v.len() == n {
        Ok(v)
    } else {
        Err(format!(
            "trace field {name} has {} samples, expected {n}",
            v.len()
        ))
    }
}

/// The phases of a run (see the module docs).
struct Phases<'a> {
    n: usize,
    t: &'a [f64],
    f_n: &'a [f64],
    contact: Vec<bool>,
    /// Contact runs; each `start` is a contact onset.
    runs: Vec<Range<usize>>,
    steady: Vec<bool>,
    /// End (exclusive) of the free phase.
    free_end: usize,
}

impl<'a> Phases<'a> {
    fn new(trace: &'a Trace, cfg: &MetricsConfig) -> Result<Self, String> {
        let n = trace.len();
        if n == 0 {
            return Err("empty trace".to_owned());
        }
        let t = &trace.t_s[..];
        let f_n = field("contact_normal_n", &trace.contact_normal_n, n)?;
        let contact: Vec<bool> = f_n.iter().map(|&f| f > cfg.contact_threshold_n).collect();
        let mut runs = Vec::new();
        let mut i = 0;
        while i < n {
            if contact[i] {
                let start = i;
                while i < n && contact[i] {
                    i += 1;
                }
                runs.push(start..i);
            } else {
                i += 1;
            }
        }
        let mut steady = vec![false; n];
        for r in &runs {
            let t_on = t[r.start];
            for k in r.clone() {
                steady[k] = t[k] - t_on >= cfg.steady_skip_s - TIME_EPS_S;
            }
        }
        let free_end = runs.first().map_or(n, |r| r.start);
        Ok(Self {
            n,
            t,
            f_n,
            contact,
            runs,
            steady,
            free_end,
        })
    }

    fn contact_idx(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.n).filter(|&i| self.contact[i])
    }

    fn require_contact(&self) -> Result<(), String> {
        if self.runs.is_empty() {
            Err("no contact phase".to_owned())
        } else {
            Ok(())
        }
    }
}

/// RMS of the values; `None` when there is none.
fn rms(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, c), v| (s + v * v, c + 1));
    (count > 0).then(|| (sum / count as f64).sqrt())
}

fn free_track(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let p = field("p_m", &trace.p_m, ph.n)?;
    let p_d = field("p_d_m", &trace.p_d_m, ph.n)?;
    rms((0..ph.free_end).map(|i| (p[i] - p_d[i]).norm()))
        .ok_or_else(|| "no free phase: in contact from the first sample".to_owned())
}

fn imp_track(trace: &Trace, ph: &Phases) -> Result<(f64, f64), String> {
    ph.require_contact()?;
    let p = field("p_m", &trace.p_m, ph.n)?;
    let p_r = field("p_r_m", &trace.p_r_m, ph.n)?;
    let errs: Vec<f64> = ph.contact_idx().map(|i| (p[i] - p_r[i]).norm()).collect();
    let max = if errs.iter().any(|e| e.is_nan()) {
        f64::NAN
    } else {
        errs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    };
    Ok((rms(errs).unwrap_or(f64::NAN), max))
}

/// Task-frame errors `x_d − x`, `ẋ_d − ẋ`, `ẍ_d − ẍ` and force `F_int` (translation) of
/// every sample, from ground truth.
struct TaskErrors {
    dx: Vec<Vector3<f64>>,
    dv: Vec<Vector3<f64>>,
    da: Vec<Vector3<f64>>,
    f: Vec<Vector3<f64>>,
}

impl TaskErrors {
    fn new(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> Result<Self, String> {
        let n = ph.n;
        let p_d = field("p_d_m", &trace.p_d_m, n)?;
        let v_d = field("v_d_m_s", &trace.v_d_m_s, n)?;
        let a_d = field("a_d_m_s2", &trace.a_d_m_s2, n)?;
        let p = field("p_m", &trace.p_m, n)?;
        let v = field("v_m_s", &trace.v_m_s, n)?;
        let a = field("a_m_s2", &trace.a_m_s2, n)?;
        let w = field("f_int_true", &trace.f_int_true, n)?;
        let to_task = cfg.task_rot.inverse();
        let tf = |x: Vector3<f64>| to_task * x;
        Ok(Self {
            dx: (0..n).map(|i| tf(p_d[i] - p[i])).collect(),
            dv: (0..n).map(|i| tf(v_d[i] - v[i])).collect(),
            da: (0..n).map(|i| tf(a_d[i] - a[i])).collect(),
            f: (0..n)
                .map(|i| tf(w[i].fixed_rows::<3>(0).into_owned()))
                .collect(),
        })
    }
}

/// 1 on the active task axes, 0 elsewhere.
fn active_mask(cfg: &MetricsConfig) -> Vector3<f64> {
    Vector3::from_fn(|k, _| if cfg.active[k] { 1.0 } else { 0.0 })
}

impl TaskErrors {
    /// ‖M_d Δẍ + B_d Δẋ + K_d Δx − F_int‖ on the axes of `mask`, at sample `i`, N.
    fn residual(&self, cfg: &MetricsConfig, mask: &Vector3<f64>, i: usize) -> f64 {
        (cfg.m_d.component_mul(&self.da[i])
            + cfg.b_d.component_mul(&self.dv[i])
            + cfg.k_d.component_mul(&self.dx[i])
            - self.f[i])
            .component_mul(mask)
            .norm()
    }
}

fn imp_resid(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> (Metric, Metric) {
    let r = (|| {
        ph.require_contact()?;
        if !cfg.active.iter().any(|&a| a) {
            return Err("no active impedance axis".to_owned());
        }
        let e = TaskErrors::new(trace, cfg, ph)?;
        let mask = active_mask(cfg);
        let resid = ph.contact_idx().map(|i| e.residual(cfg, &mask, i));
        let resid_rms = rms(resid).unwrap_or(f64::NAN);
        let f_rms =
            rms(ph.contact_idx().map(|i| e.f[i].component_mul(&mask).norm())).unwrap_or(f64::NAN);
        Ok((resid_rms, f_rms))
    })();
    match r {
        Err(e) => (Metric::nan(e.clone()), Metric::nan(e)),
        Ok((resid_rms, f_rms)) => {
            let rel = if f_rms == 0.0 {
                Metric::nan("F_int is zero on the active axes over the contact phase")
            } else {
                Metric::new(resid_rms / f_rms)
            };
            (Metric::new(resid_rms), rel)
        }
    }
}

/// The residual and the force split over the steady window and the impact windows:
/// (`imp_resid_rel_steady`, `imp_resid_impact_rms_n`).
fn imp_resid_split(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> (Metric, Metric) {
    let r = (|| {
        ph.require_contact()?;
        if !cfg.active.iter().any(|&a| a) {
            return Err("no active impedance axis".to_owned());
        }
        let e = TaskErrors::new(trace, cfg, ph)?;
        let mask = active_mask(cfg);
        let resid = |i: usize| e.residual(cfg, &mask, i);
        let steady: Vec<usize> = ph.contact_idx().filter(|&i| ph.steady[i]).collect();
        let impact: Vec<usize> = ph.contact_idx().filter(|&i| !ph.steady[i]).collect();
        let rel = if steady.is_empty() {
            Metric::nan("no steady window (every contact run is shorter than steady_skip_s)")
        } else {
            let num = rms(steady.iter().map(|&i| resid(i))).unwrap_or(f64::NAN);
            let den =
                rms(steady.iter().map(|&i| e.f[i].component_mul(&mask).norm())).unwrap_or(f64::NAN);
            if den == 0.0 {
                Metric::nan("F_int is zero on the active axes over the steady window")
            } else {
                Metric::new(num / den)
            }
        };
        let impact = rms(impact.iter().map(|&i| resid(i)))
            .map_or_else(|| Metric::nan("no impact window"), Metric::new);
        Ok((rel, impact))
    })();
    r.unwrap_or_else(|e: String| (Metric::nan(e.clone()), Metric::nan(e)))
}

/// `impact_settle_s`: per contact run with a steady window, the time from its onset to
/// the first sample after which F_n stays within max(5 % of the run's steady-window
/// mean, 0.5 N) of that mean up to the end of the run; the worst run.
fn impact_settle(ph: &Phases) -> Result<f64, String> {
    ph.require_contact()?;
    let mut worst: Option<f64> = None;
    for r in &ph.runs {
        let steady: Vec<f64> = r
            .clone()
            .filter(|&i| ph.steady[i])
            .map(|i| ph.f_n[i])
            .collect();
        if steady.is_empty() {
            continue;
        }
        let mean = steady.iter().sum::<f64>() / steady.len() as f64;
        let band = (SETTLE_BAND_FRAC * mean.abs()).max(SETTLE_BAND_MIN_N);
        let idx: Vec<usize> = r.clone().collect();
        let settled = final_in_band(&idx, |i| (ph.f_n[i] - mean).abs() <= band)
            .map_or(ph.t[r.end - 1], |i| ph.t[i]);
        let dt = settled - ph.t[r.start];
        worst = Some(worst.map_or(dt, |w: f64| w.max(dt)));
    }
    worst.ok_or_else(|| "no contact run lasts beyond steady_skip_s".to_owned())
}

fn f_des<'a>(trace: &'a Trace, ph: &Phases) -> Result<&'a [f64], String> {
    let f = field("f_des_n", &trace.f_des_n, ph.n)?;
    if f.iter().any(|v| v.is_finite()) {
        Ok(f)
    } else {
        Err("no desired force".to_owned())
    }
}

fn force_err_rms(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let fd = f_des(trace, ph)?;
    ph.require_contact()?;
    rms((0..ph.n)
        .filter(|&i| ph.steady[i] && fd[i].is_finite())
        .map(|i| ph.f_n[i] - fd[i]))
    .ok_or_else(|| "no steady contact sample with a desired force".to_owned())
}

fn force_ss_err(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let fd = f_des(trace, ph)?;
    ph.require_contact()?;
    let (mut sum, mut count) = (0.0, 0usize);
    let mut i = 0;
    while i < ph.n {
        if ph.contact[i] && fd[i].is_finite() {
            let start = i;
            while i < ph.n && ph.contact[i] && fd[i] == fd[start] {
                i += 1;
            }
            let len = i - start;
            let tail = ((len as f64 * 0.2).ceil() as usize).clamp(1, len);
            sum += (i - tail..i).map(|k| ph.f_n[k] - fd[k]).sum::<f64>();
            count += tail;
        } else {
            i += 1;
        }
    }
    if count == 0 {
        Err("no contact sample with a desired force".to_owned())
    } else {
        Ok(sum / count as f64)
    }
}

fn force_overshoot(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let fd = f_des(trace, ph)?;
    ph.require_contact()?;
    let peak = ph
        .contact_idx()
        .filter(|&i| fd[i].is_finite() && fd[i] != 0.0)
        .map(|i| (ph.f_n[i] - fd[i]) / fd[i].abs() * 100.0)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    peak.ok_or_else(|| "no contact sample with a non-zero desired force".to_owned())
}

/// The planned-contact flags when the trace records some planned contact.
fn planned<'a>(trace: &'a Trace, ph: &Phases) -> Option<&'a [bool]> {
    field("planned_contact", &trace.planned_contact, ph.n)
        .ok()
        .filter(|pc| pc.iter().any(|&p| p))
}

/// Segments over which the settling is judged: the runs of planned contact when the
/// trace records some, else the whole run.
fn planned_segments(trace: &Trace, ph: &Phases) -> Vec<Range<usize>> {
    let Some(pc) = planned(trace, ph) else {
        return std::iter::once(0..ph.n).collect();
    };
    let mut segs = Vec::new();
    let mut i = 0;
    while i < ph.n {
        if pc[i] {
            let s = i;
            while i < ph.n && pc[i] {
                i += 1;
            }
            segs.push(s..i);
        } else {
            i += 1;
        }
    }
    segs
}

/// Index of the first sample of the final in-band stretch of the samples `idx`, or
/// `None` when the last one is out of band (never settles). `idx` must be non-empty.
fn final_in_band(idx: &[usize], in_band: impl Fn(usize) -> bool) -> Option<usize> {
    match idx.iter().rposition(|&i| !in_band(i)) {
        None => Some(idx[0]),
        Some(k) if k + 1 < idx.len() => Some(idx[k + 1]),
        Some(_) => None,
    }
}

fn force_settle(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let fd = f_des(trace, ph)?;
    ph.require_contact()?;
    let band = |i: usize| (fd[i].abs() * SETTLE_BAND_FRAC).max(SETTLE_BAND_MIN_N);
    let mut worst: Option<f64> = None;
    for seg in planned_segments(trace, ph) {
        let Some(onset) = seg.clone().find(|&i| ph.contact[i]) else {
            continue;
        };
        let idx: Vec<usize> = (onset..seg.end)
            .filter(|&i| ph.contact[i] && fd[i].is_finite())
            .collect();
        if idx.is_empty() {
            continue;
        }
        let settled =
            final_in_band(&idx, |i| (ph.f_n[i] - fd[i]).abs() <= band(i)).ok_or_else(|| {
                format!(
                    "F_n did not settle after the contact onset at t = {:.3} s",
                    ph.t[onset]
                )
            })?;
        let s = ph.t[settled] - ph.t[onset];
        worst = Some(worst.map_or(s, |w: f64| w.max(s)));
    }
    worst.ok_or_else(|| "no planned contact with contact and a desired force".to_owned())
}

fn impact_peak(cfg: &MetricsConfig, ph: &Phases) -> Result<f64, String> {
    ph.require_contact()?;
    let mut peak = f64::NEG_INFINITY;
    for r in &ph.runs {
        let t_on = ph.t[r.start];
        for i in r.start..ph.n {
            if ph.t[i] - t_on > cfg.impact_window_s + TIME_EPS_S {
                break;
            }
            peak = peak.max(ph.f_n[i]);
        }
    }
    Ok(peak)
}

fn contact_loss(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let pc = field("planned_contact", &trace.planned_contact, ph.n)?;
    let planned = pc.iter().filter(|&&p| p).count();
    if planned == 0 {
        return Err("no planned contact".to_owned());
    }
    let lost = (0..ph.n).filter(|&i| pc[i] && !ph.contact[i]).count();
    Ok(lost as f64 / planned as f64)
}

fn max_finite(name: &str, v: &[f64], n: usize) -> Result<f64, String> {
    if v.is_empty() {
        return Err(format!("trace field {name} not recorded (no dinnerware?)"));
    }
    let v = field(name, v, n)?;
    v.iter()
        .copied()
        .filter(|x| x.is_finite())
        .reduce(f64::max)
        .ok_or_else(|| format!("trace field {name} has no finite sample"))
}

fn pos_converge(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> Result<f64, String> {
    let p = field("p_m", &trace.p_m, ph.n)?;
    let p_d = field("p_d_m", &trace.p_d_m, ph.n)?;
    let idx: Vec<usize> = (0..ph.n).collect();
    let k = final_in_band(&idx, |i| (p[i] - p_d[i]).norm() <= cfg.pos_band_m).ok_or_else(|| {
        format!(
            "‖p − p_d‖ does not stay within {} m at the end of the run",
            cfg.pos_band_m
        )
    })?;
    Ok(ph.t[k] - ph.t[0])
}

fn force_converge(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> Result<f64, String> {
    let fd = f_des(trace, ph)?;
    let pc = planned(trace, ph);
    let idx: Vec<usize> = (0..ph.n)
        .filter(|&i| fd[i].is_finite() && pc.map_or(true, |pc| pc[i]))
        .collect();
    if idx.is_empty() {
        return Err("no planned contact with a desired force".to_owned());
    }
    let k = final_in_band(&idx, |i| (ph.f_n[i] - fd[i]).abs() <= cfg.force_band_n).ok_or_else(
        || {
            format!(
                "|F_n − F_des| does not stay within {} N at the end of the run",
                cfg.force_band_n
            )
        },
    )?;
    Ok(ph.t[k] - ph.t[0])
}

/// Linear-interpolation percentile (`q` in 0..=1) of sorted values.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

pub(crate) fn tick_percentiles(ticks: &[f64]) -> (Metric, Metric) {
    let mut v: Vec<f64> = ticks.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        let m = Metric::nan("no controller tick timings");
        return (m.clone(), m);
    }
    v.sort_by(f64::total_cmp);
    (
        Metric::new(percentile(&v, 0.5)),
        Metric::new(percentile(&v, 0.99)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector6};

    const DT: f64 = 1e-3;

    /// [`super::compute`], checked against the streaming path bit for bit on
    /// every trace that records every field the figures read (so each test
    /// of this module tests both).
    fn compute(
        tr: &Trace,
        cfg: &MetricsConfig,
        ticks: &[f64],
        divergence: Option<(f64, String)>,
    ) -> Metrics {
        let m = super::compute(tr, cfg, ticks, divergence.clone());
        let n = tr.len();
        let complete = [
            tr.p_d_m.len(),
            tr.v_d_m_s.len(),
            tr.a_d_m_s2.len(),
            tr.p_r_m.len(),
            tr.p_m.len(),
            tr.v_m_s.len(),
            tr.a_m_s2.len(),
            tr.f_int_true.len(),
            tr.contact_normal_n.len(),
            tr.f_des_n.len(),
            tr.dish_force_n.len(),
            tr.dish_disp_m.len(),
            tr.planned_contact.len(),
        ]
        .iter()
        .all(|&l| l == n);
        if complete {
            let s = streaming::compute_streaming(tr, cfg, ticks, divergence);
            assert_same(&m, &s);
        }
        m
    }

    /// Two sets of figures equal bit for bit (NaN with the same reason).
    pub(crate) fn assert_same(a: &Metrics, b: &Metrics) {
        let d = differences(a, b, &[]);
        assert!(d.is_empty(), "reference against streaming: {d:#?}");
    }

    /// A trace of `n` samples at 1 kHz, everything zero, no desired force, no planned
    /// contact.
    fn blank(n: usize) -> Trace {
        let z3 = vec![Vector3::zeros(); n];
        let z6 = vec![Vector6::zeros(); n];
        Trace {
            t_s: (0..n).map(|i| i as f64 * DT).collect(),
            p_d_m: z3.clone(),
            v_d_m_s: z3.clone(),
            a_d_m_s2: z3.clone(),
            p_r_m: z3.clone(),
            p_m: z3.clone(),
            v_m_s: z3.clone(),
            a_m_s2: z3.clone(),
            rot_err_rad: z3,
            f_int_true: z6.clone(),
            f_int_meas: z6.clone(),
            ft_true: z6.clone(),
            ft_meas: z6,
            contact_normal_n: vec![0.0; n],
            f_des_n: vec![f64::NAN; n],
            dish_force_n: vec![0.0; n],
            dish_disp_m: vec![0.0; n],
            q_rad: vec![vec![0.0; 6]; n],
            tau_nm: vec![vec![0.0; 6]; n],
            planned_contact: vec![false; n],
        }
    }

    fn cfg() -> MetricsConfig {
        MetricsConfig::new(
            Vector3::new(2.0, 2.0, 2.0),
            Vector3::new(80.0, 80.0, 80.0),
            Vector3::new(1000.0, 1000.0, 1000.0),
        )
    }

    fn close(m: &Metric, want: f64, tol: f64) {
        assert!(
            (m.value - want).abs() <= tol,
            "got {:?}, want {want} ± {tol}",
            m
        );
        assert!(m.reason.is_none());
    }

    fn is_nan_with(m: &Metric, words: &str) {
        assert!(m.value.is_nan(), "expected NaN, got {m:?}");
        let r = m.reason.as_deref().expect("NaN needs a reason");
        assert!(r.contains(words), "reason {r:?} lacks {words:?}");
    }

    /// A perfect impedance trace along a tilted normal: the tool presses with
    /// `Δ(t) = x_d − x` along the normal `n` rich enough to identify M, B, K, and the
    /// force is exactly `M_d Δ̈ + B_d Δ̇ + K_d Δ` (scaled by `gain` on K).
    fn impedance_trace(k_scale: f64, b_scale: f64) -> (Trace, MetricsConfig) {
        let n_s = 3000;
        let mut tr = blank(n_s);
        let mut c = cfg();
        c.k_d = Vector3::new(500.0, 700.0, 1000.0);
        c.b_d = Vector3::new(40.0, 50.0, 80.0);
        c.m_d = Vector3::new(1.0, 1.5, 2.0);
        c.task_rot = Rotation3::from_euler_angles(0.3, -0.2, 0.5);
        let axes = [
            c.task_rot * Vector3::x(),
            c.task_rot * Vector3::y(),
            c.task_rot * Vector3::z(),
        ];
        let p_d = Vector3::new(0.4, 0.1, 0.2);
        for i in 0..n_s {
            let t = tr.t_s[i];
            // Δ along each task axis: offset + sine + decaying exponential.
            let w = [7.0, 11.0, 13.0];
            let mut dx = Vector3::zeros();
            let mut dv = Vector3::zeros();
            let mut da = Vector3::zeros();
            for k in 0..3 {
                let (c0, a, e, tau) = (-0.01 * (k as f64 + 1.0), 0.002, 0.004, 0.3);
                dx[k] = c0 + a * (w[k] * t).sin() + e * (-t / tau).exp();
                dv[k] = a * w[k] * (w[k] * t).cos() - e / tau * (-t / tau).exp();
                da[k] = -a * w[k] * w[k] * (w[k] * t).sin() + e / tau / tau * (-t / tau).exp();
            }
            let f_task = Vector3::from_fn(|k, _| {
                c.m_d[k] * da[k] + c.b_d[k] * b_scale * dv[k] + c.k_d[k] * k_scale * dx[k]
            });
            let base = |v: Vector3<f64>| axes[0] * v.x + axes[1] * v.y + axes[2] * v.z;
            tr.p_d_m[i] = p_d;
            tr.p_m[i] = p_d - base(dx);
            tr.v_m_s[i] = -base(dv);
            tr.a_m_s2[i] = -base(da);
            tr.p_r_m[i] = tr.p_m[i] + Vector3::new(0.0, 0.0, 1e-4);
            let f = base(f_task);
            tr.f_int_true[i] = Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
            tr.contact_normal_n[i] = 10.0;
        }
        (tr, c)
    }

    #[test]
    fn perfect_impedance_has_zero_residual() {
        let (tr, c) = impedance_trace(1.0, 1.0);
        let m = compute(&tr, &c, &[], None);
        assert!(m.imp_resid_rms_n.value < 1e-9, "{:?}", m.imp_resid_rms_n);
        assert!(m.imp_resid_rel.value < 1e-9, "{:?}", m.imp_resid_rel);
        assert!(
            m.imp_resid_rel_steady.value < 1e-9,
            "{:?}",
            m.imp_resid_rel_steady
        );
        assert!(
            m.imp_resid_impact_rms_n.value < 1e-9,
            "{:?}",
            m.imp_resid_impact_rms_n
        );
        // identification needs a known excitation (crate::frequency::frf), whatever the trace
        for x in [&m.k_id_rel_err, &m.b_id_rel_err, &m.m_id_rel_err] {
            is_nan_with(x, "not identifiable without excitation");
        }
        is_nan_with(&m.z_band_hz, "no excitation");
        close(&m.imp_track_rms_m, 1e-4, 1e-12);
        close(&m.imp_track_max_m, 1e-4, 1e-12);
        // In contact from the first sample: no free phase.
        is_nan_with(&m.free_track_rms_m, "no free phase");
    }

    #[test]
    fn wrong_impedance_is_seen_by_the_residual() {
        let (tr, c) = impedance_trace(1.1, 0.8);
        let m = compute(&tr, &c, &[], None);
        assert!(m.imp_resid_rel.value > 0.01);
        assert!(m.imp_resid_rel_steady.value > 0.01);
        // With only the normal axis active the residual is the normal one alone:
        // 0.1 K_d,z Δx_z − 0.2 B_d,z Δẋ_z.
        let mut c1 = c.clone();
        c1.active = [false, false, true];
        let m1 = compute(&tr, &c1, &[], None);
        let e = TaskErrors::new(&tr, &c1, &Phases::new(&tr, &c1).unwrap()).unwrap();
        let want = rms((0..tr.len()).map(|i| 100.0 * e.dx[i].z - 16.0 * e.dv[i].z)).unwrap();
        close(&m1.imp_resid_rms_n, want.abs(), 1e-9);
    }

    #[test]
    fn static_press_is_not_identifiable() {
        // x_d constant: the old fit's K̂ = F/Δx would equal K_d whatever the robot did
        let n = 1000;
        let mut tr = blank(n);
        for i in 0..n {
            tr.p_d_m[i] = Vector3::new(0.0, 0.0, -0.01);
            tr.f_int_true[i][2] = -10.0;
            tr.contact_normal_n[i] = 10.0;
        }
        let m = compute(&tr, &cfg(), &[], None);
        is_nan_with(&m.k_id_rel_err, "not identifiable without excitation");
        is_nan_with(&m.b_id_rel_err, "not identifiable without excitation");
        // K_d Δx = 1000·(−0.01) = −10 = F_int: zero residual.
        close(&m.imp_resid_rms_n, 0.0, 1e-12);
        close(&m.imp_resid_rel, 0.0, 1e-12);
        close(&m.impact_settle_s, 0.0, 1e-12);
    }

    #[test]
    fn residual_split_and_impact_settle() {
        // contact from 0.5 s: a 0.1 s impact at 30 N with a residual, then a steady
        // 10 N that the target impedance explains exactly (K_d·Δx), then a wobble
        // of ±2 N from 0.75 s to 0.8 s that settles
        let n = 2000;
        let mut tr = blank(n);
        for i in 500..n {
            let f = match i {
                500..=599 => 30.0,
                750..=799 => 12.0,
                _ => 10.0,
            };
            tr.contact_normal_n[i] = f;
            tr.p_d_m[i] = Vector3::new(0.0, 0.0, -0.01);
            tr.f_int_true[i][2] = -f;
        }
        let m = compute(&tr, &cfg(), &[], None);
        // residual: 20 N over the first 100 of the 200 impact samples
        close(&m.imp_resid_impact_rms_n, (0.5f64 * 400.0).sqrt(), 1e-9);
        // steady: 2 N over 50 of 1300 samples, against 10 N (and 12 N) of force
        let num = (50.0 * 4.0 / 1300.0f64).sqrt();
        let den = ((1250.0 * 100.0 + 50.0 * 144.0) / 1300.0f64).sqrt();
        close(&m.imp_resid_rel_steady, num / den, 1e-9);
        // steady mean 10.077 N, band 0.504 N: 12 N is out until 0.8 s
        close(&m.impact_settle_s, 0.3, 1e-9);
        // tdc margin and excitation figures are filled by the run, not the trace
        is_nan_with(&m.tdc_stability_margin_min, "not a TDC");
    }

    /// Approach (free) for 1 s with a 2 mm tracking error, then a square contact pulse
    /// from 1.0 s to 2.0 s: 15 N for 50 ms, then 10.2 N against F_des = 10 N; planned
    /// contact from 0.9 s to 2.0 s.
    fn pulse_trace() -> Trace {
        let n = 3000;
        let mut tr = blank(n);
        for i in 0..n {
            tr.p_m[i] = Vector3::new(0.002, 0.0, 0.0);
            if (1000..2000).contains(&i) {
                tr.contact_normal_n[i] = if i < 1050 { 15.0 } else { 10.2 };
                tr.f_des_n[i] = 10.0;
                tr.p_r_m[i] = Vector3::new(0.0, 0.003, 0.004);
            }
            tr.planned_contact[i] = (900..2000).contains(&i);
            tr.dish_force_n[i] = if i == 1500 { 3.5 } else { 0.1 };
            tr.dish_disp_m[i] = i as f64 * 1e-6;
        }
        tr
    }

    #[test]
    fn square_pulse_force_figures() {
        let tr = pulse_trace();
        let ticks: Vec<f64> = (1..=100).map(f64::from).collect();
        let m = compute(&tr, &cfg(), &ticks, None);
        close(&m.free_track_rms_m, 0.002, 1e-12);
        // ‖p − p_r‖ = ‖(0.002, −0.003, −0.004)‖ over the contact phase.
        let e = (0.002f64.powi(2) + 0.003f64.powi(2) + 0.004f64.powi(2)).sqrt();
        close(&m.imp_track_rms_m, e, 1e-12);
        close(&m.imp_track_max_m, e, 1e-12);
        // The steady window starts 0.2 s after onset: all 10.2 N.
        close(&m.force_err_rms_n, 0.2, 1e-9);
        // One hold of 1000 samples, last 200 at 10.2 N.
        close(&m.force_ss_err_n, 0.2, 1e-9);
        close(&m.force_overshoot_pct, 50.0, 1e-9);
        // In band (±0.5 N) from sample 1050 on.
        close(&m.force_settle_s, 0.05, 1e-9);
        close(&m.impact_peak_n, 15.0, 0.0);
        // 100 of 1100 planned samples without contact.
        close(&m.contact_loss_frac, 100.0 / 1100.0, 1e-12);
        close(&m.dish_peak_force_n, 3.5, 0.0);
        close(&m.dish_disp_max_m, 2999e-6, 1e-15);
        // ‖p − p_d‖ = 2 mm > 1 mm band all run long.
        is_nan_with(&m.pos_converge_s, "does not stay");
        // Planned contact with a desired force: 1.0..2.0 s; in the 0.5 N band from 1.05 s.
        close(&m.force_converge_s, 1.05, 1e-9);
        close(&m.ctrl_tick_p50_us, 50.5, 1e-12);
        close(&m.ctrl_tick_p99_us, 99.01, 1e-9);
        assert!(!m.diverged);
        assert!(m.diverge_reason.is_empty());
        assert!(m.diverge_t_s.is_nan());
        // f_int_true is zero in this trace: the relative residual is undefined.
        is_nan_with(&m.imp_resid_rel, "F_int is zero");
    }

    #[test]
    fn holds_and_undershoot() {
        // Two holds in one contact run: 10 N (1000 samples) then 20 N (1000 samples).
        let n = 2000;
        let mut tr = blank(n);
        for i in 0..n {
            let (fd, f) = if i < 1000 { (10.0, 9.0) } else { (20.0, 19.0) };
            tr.f_des_n[i] = fd;
            // The last 20 % of the second hold sits at 21 N.
            tr.contact_normal_n[i] = if i >= 1800 { 21.0 } else { f };
            tr.planned_contact[i] = true;
        }
        let m = compute(&tr, &cfg(), &[], None);
        // Last 200 of hold 1: −1 N; last 200 of hold 2: +1 N.
        close(&m.force_ss_err_n, 0.0, 1e-12);
        // Peak ratio: (21 − 20)/20 = 5 %.
        close(&m.force_overshoot_pct, 5.0, 1e-9);
        // Band max(1 N, 0.5 N) at 20 N: in band from sample 1000 (19 N) on.
        close(&m.force_settle_s, 1.0, 1e-9);
        // Contact from the first sample: free phase empty, impact peak at 9 N.
        close(&m.impact_peak_n, 9.0, 0.0);
        close(&m.contact_loss_frac, 0.0, 0.0);

        let mut tr2 = tr.clone();
        for f in &mut tr2.contact_normal_n {
            *f = 5.0;
        }
        let m2 = compute(&tr2, &cfg(), &[], None);
        // Never reaches F_des: negative overshoot, no settling.
        close(&m2.force_overshoot_pct, -50.0, 1e-9);
        is_nan_with(&m2.force_settle_s, "did not settle");
        is_nan_with(&m2.force_converge_s, "does not stay");
    }

    #[test]
    fn impact_peak_over_several_onsets() {
        let n = 3000;
        let mut tr = blank(n);
        // Onset at 0.5 s peaking at 8 N at 0.55 s, onset at 1.5 s peaking at 12 N at
        // 1.6 s (inside the 0.1 s window) and 30 N at 1.7 s (outside).
        for i in 500..1000 {
            tr.contact_normal_n[i] = if i == 550 { 8.0 } else { 4.0 };
        }
        for i in 1500..2500 {
            tr.contact_normal_n[i] = match i {
                1600 => 12.0,
                1700 => 30.0,
                _ => 4.0,
            };
        }
        let m = compute(&tr, &cfg(), &[], None);
        close(&m.impact_peak_n, 12.0, 0.0);
        close(&m.free_track_rms_m, 0.0, 0.0);
        // p = p_d = 0 from the start.
        close(&m.pos_converge_s, 0.0, 0.0);
    }

    #[test]
    fn nan_cases() {
        // Free motion only: no contact, no desired force, no planned contact.
        let mut tr = blank(500);
        for i in 0..500 {
            tr.p_m[i].x = if i < 300 { 0.01 } else { 0.0005 };
        }
        tr.dish_force_n.clear();
        let m = compute(&tr, &cfg(), &[], None);
        close(
            &m.free_track_rms_m,
            (0.6 * 1e-4 + 0.4 * 0.0005f64.powi(2)).sqrt(),
            1e-12,
        );
        close(&m.pos_converge_s, 0.3, 1e-12);
        for x in [
            &m.imp_track_rms_m,
            &m.imp_track_max_m,
            &m.imp_resid_rms_n,
            &m.imp_resid_rel,
            &m.imp_resid_rel_steady,
            &m.imp_resid_impact_rms_n,
            &m.impact_settle_s,
            &m.impact_peak_n,
        ] {
            is_nan_with(x, "no contact phase");
        }
        for x in [
            &m.force_err_rms_n,
            &m.force_ss_err_n,
            &m.force_overshoot_pct,
            &m.force_settle_s,
            &m.force_converge_s,
        ] {
            is_nan_with(x, "no desired force");
        }
        is_nan_with(&m.contact_loss_frac, "no planned contact");
        is_nan_with(&m.dish_peak_force_n, "not recorded");
        close(&m.dish_disp_max_m, 0.0, 0.0);
        is_nan_with(&m.ctrl_tick_p50_us, "no controller tick");
        is_nan_with(&m.ctrl_tick_p99_us, "no controller tick");

        // A field of the wrong length.
        let mut tr2 = pulse_trace();
        tr2.p_r_m.pop();
        let m2 = compute(&tr2, &cfg(), &[], None);
        is_nan_with(&m2.imp_track_rms_m, "p_r_m has 2999 samples");

        // Empty trace; divergence is still reported.
        let m3 = compute(
            &Trace::default(),
            &cfg(),
            &[3.0],
            Some((0.25, "NaN in qacc".to_owned())),
        );
        for (name, v, note) in m3.to_rows() {
            match name {
                "ctrl_tick_p50_us" | "ctrl_tick_p99_us" => assert_eq!(v, 3.0),
                "diverged" => assert_eq!(v, 1.0),
                "diverge_reason" => {
                    assert_eq!(v, 0.25);
                    assert_eq!(note.as_deref(), Some("NaN in qacc"));
                }
                _ => {
                    assert!(v.is_nan(), "{name}");
                    assert_eq!(note.as_deref(), Some("empty trace"), "{name}");
                }
            }
        }

        // Non-finite samples give NaN with a reason, never a silent number.
        let mut tr4 = pulse_trace();
        tr4.p_m[1500].x = f64::NAN;
        let m4 = compute(&tr4, &cfg(), &[], None);
        is_nan_with(&m4.imp_track_rms_m, "non-finite");
        is_nan_with(&m4.imp_track_max_m, "non-finite");
    }

    #[test]
    fn steady_window_skips_each_onset() {
        // Two contact runs of 0.5 s; the first 0.2 s of each reads 30 N, the rest 10 N.
        let n = 2000;
        let mut tr = blank(n);
        for r in [200..700, 1200..1700] {
            let s = r.start;
            for i in r {
                tr.contact_normal_n[i] = if i < s + 200 { 30.0 } else { 10.0 };
                tr.f_des_n[i] = 10.0;
            }
        }
        let m = compute(&tr, &cfg(), &[], None);
        close(&m.force_err_rms_n, 0.0, 1e-12);
        // No planned contact recorded as true: the whole run is one settling segment,
        // judged from the first onset (0.2 s) to the final in-band stretch (1.4 s).
        close(&m.force_settle_s, 1.2, 1e-9);
    }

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
