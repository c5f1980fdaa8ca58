//! The reference implementation of the figures: [`compute`] reads a whole [`Trace`]
//! and returns every figure of the contract; the phases ([`Phases`]) and one function
//! per figure (or pair of figures) follow the definitions of [`super`].

use std::ops::Range;

use nalgebra::Vector3;

use super::phases::{field, Phases};
use super::{
    all_nan, stability, Metric, Metrics, MetricsConfig, NOT_IDENTIFIABLE, NOT_TDC, NO_EXCITATION,
    SETTLE_BAND_FRAC, SETTLE_BAND_MIN_N, TIME_EPS_S,
};
use crate::record::Trace;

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
        z_distortion_db: Metric::nan(NO_EXCITATION),
        z_linearity_err_db: Metric::nan(NO_EXCITATION),
        z_linearity_err_deg: Metric::nan(NO_EXCITATION),
        z_active_band_hz: Metric::nan(NO_EXCITATION),
        z_re_min_n_s_m: Metric::nan(NO_EXCITATION),
        z_condition_max: Metric::nan(NO_EXCITATION),
        z_rel_err_max: Metric::nan(NO_EXCITATION),
        z_periods_needed: Metric::nan(NO_EXCITATION),
        z_pred_err_db_max: Metric::nan(NO_EXCITATION),
        z_pred_err_deg_max: Metric::nan(NO_EXCITATION),
        id_fit_residual_rel: Metric::nan(NO_EXCITATION),
        id_band_lo_hz: Metric::nan(NO_EXCITATION),
        id_band_hi_hz: Metric::nan(NO_EXCITATION),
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
        late: None,
        loops: super::LoopNames::default(),
    }
}

pub(super) fn split(r: Result<(f64, f64), String>) -> (Metric, Metric) {
    match r {
        Ok((a, b)) => (Metric::new(a), Metric::new(b)),
        Err(e) => (Metric::nan(e.clone()), Metric::nan(e)),
    }
}

/// RMS of the values; `None` when there is none.
pub(super) fn rms(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, c), v| (s + v * v, c + 1));
    (count > 0).then(|| (sum / count as f64).sqrt())
}

pub(super) fn free_track(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let p = field("p_m", &trace.p_m, ph.n)?;
    let p_d = field("p_d_m", &trace.p_d_m, ph.n)?;
    rms((0..ph.free_end).map(|i| (p[i] - p_d[i]).norm()))
        .ok_or_else(|| "no free phase: in contact from the first sample".to_owned())
}

pub(super) fn imp_track(trace: &Trace, ph: &Phases) -> Result<(f64, f64), String> {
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
pub(super) struct TaskErrors {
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
pub(super) fn active_mask(cfg: &MetricsConfig) -> Vector3<f64> {
    Vector3::from_fn(|k, _| if cfg.active[k] { 1.0 } else { 0.0 })
}

impl TaskErrors {
    /// The errors of a run with contact and an active impedance axis, and the
    /// mask of those axes (the residual figures' common start).
    fn on_active_axes(
        trace: &Trace,
        cfg: &MetricsConfig,
        ph: &Phases,
    ) -> Result<(Self, Vector3<f64>), String> {
        ph.require_contact()?;
        if !cfg.active.iter().any(|&a| a) {
            return Err("no active impedance axis".to_owned());
        }
        Ok((Self::new(trace, cfg, ph)?, active_mask(cfg)))
    }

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

pub(super) fn imp_resid(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> (Metric, Metric) {
    let r = (|| -> Result<(f64, f64), String> {
        let (e, mask) = TaskErrors::on_active_axes(trace, cfg, ph)?;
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
pub(super) fn imp_resid_split(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> (Metric, Metric) {
    let r = (|| {
        let (e, mask) = TaskErrors::on_active_axes(trace, cfg, ph)?;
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
pub(super) fn impact_settle(ph: &Phases) -> Result<f64, String> {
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

pub(super) fn f_des<'a>(trace: &'a Trace, ph: &Phases) -> Result<&'a [f64], String> {
    let f = field("f_des_n", &trace.f_des_n, ph.n)?;
    if f.iter().any(|v| v.is_finite()) {
        Ok(f)
    } else {
        Err("no desired force".to_owned())
    }
}

pub(super) fn force_err_rms(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let fd = f_des(trace, ph)?;
    ph.require_contact()?;
    rms((0..ph.n)
        .filter(|&i| ph.steady[i] && fd[i].is_finite())
        .map(|i| ph.f_n[i] - fd[i]))
    .ok_or_else(|| "no steady contact sample with a desired force".to_owned())
}

pub(super) fn force_ss_err(trace: &Trace, ph: &Phases) -> Result<f64, String> {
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

pub(super) fn force_overshoot(trace: &Trace, ph: &Phases) -> Result<f64, String> {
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
pub(super) fn planned<'a>(trace: &'a Trace, ph: &Phases) -> Option<&'a [bool]> {
    field("planned_contact", &trace.planned_contact, ph.n)
        .ok()
        .filter(|pc| pc.iter().any(|&p| p))
}

/// Segments over which the settling is judged: the runs of planned contact when the
/// trace records some, else the whole run.
pub(super) fn planned_segments(trace: &Trace, ph: &Phases) -> Vec<Range<usize>> {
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
pub(super) fn final_in_band(idx: &[usize], in_band: impl Fn(usize) -> bool) -> Option<usize> {
    match idx.iter().rposition(|&i| !in_band(i)) {
        None => Some(idx[0]),
        Some(k) if k + 1 < idx.len() => Some(idx[k + 1]),
        Some(_) => None,
    }
}

pub(super) fn force_settle(trace: &Trace, ph: &Phases) -> Result<f64, String> {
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

pub(super) fn impact_peak(cfg: &MetricsConfig, ph: &Phases) -> Result<f64, String> {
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

pub(super) fn contact_loss(trace: &Trace, ph: &Phases) -> Result<f64, String> {
    let pc = field("planned_contact", &trace.planned_contact, ph.n)?;
    let planned = pc.iter().filter(|&&p| p).count();
    if planned == 0 {
        return Err("no planned contact".to_owned());
    }
    let lost = (0..ph.n).filter(|&i| pc[i] && !ph.contact[i]).count();
    Ok(lost as f64 / planned as f64)
}

pub(super) fn max_finite(name: &str, v: &[f64], n: usize) -> Result<f64, String> {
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

pub(super) fn pos_converge(trace: &Trace, cfg: &MetricsConfig, ph: &Phases) -> Result<f64, String> {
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

pub(super) fn force_converge(
    trace: &Trace,
    cfg: &MetricsConfig,
    ph: &Phases,
) -> Result<f64, String> {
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
pub(super) fn percentile(sorted: &[f64], q: f64) -> f64 {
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
pub(super) mod tests {
    use super::*;
    use crate::metrics::{differences, streaming};
    use nalgebra::Rotation3;
    use nalgebra::{Vector3, Vector6};

    const DT: f64 = 1e-3;

    /// [`super::compute`], checked against the streaming path bit for bit on
    /// every trace that records every field the figures read (so each test
    /// of this module tests both).
    pub(crate) fn compute(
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
        let mut zj = crate::record::JointSeries::default();
        (0..n).for_each(|_| zj.push(&[0.0; 6]));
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
            q_rad: zj.clone(),
            tau_nm: zj,
            planned_contact: vec![false; n],
        }
    }

    pub(crate) fn cfg() -> MetricsConfig {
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
        // identification needs a known excitation (crate::frf), whatever the trace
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
    pub(crate) fn pulse_trace() -> Trace {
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
}
