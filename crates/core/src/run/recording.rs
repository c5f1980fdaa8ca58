//! What a run records tick by tick (the trace, streamed or kept; the final
//! window; the frequency response's samples; the tick times and profile) and
//! the figures it turns into when the run ends.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use implab_scenario::plan::excitation::Excitation;
use implab_scenario::{RawScenario, Scenario};
use implab_sim::SleepStats;
use nalgebra::{Rotation3, Vector3, Vector6};

use super::error::RunError;
use super::result::{LoopProfile, RunOptions, RunResult};
use crate::metrics::{self, Metric, Metrics, MetricsConfig};
use crate::output::OutputError;
use crate::record::{Trace, TraceSink, TraceWriter};

/// The streaming metrics of a bounded run, with the acceleration they need
/// and the tick times' statistics.
type Stream = (
    metrics::streaming::Stream,
    metrics::streaming::CentralDifference,
    metrics::streaming::TickStats,
);

/// A started sink of [`RunOptions::sinks`] and the file it writes.
type Sink = (Box<dyn TraceSink>, PathBuf);

/// Everything a run records.
pub(super) struct Recording {
    /// The trace: every tick, or (bounded) the current tick only.
    pub(super) trace: Trace,
    tick_times_us: Vec<f64>,
    late: Option<metrics::late::LateWindow>,
    stream: Option<Stream>,
    /// The excitation window the frequency response analyses, s.
    frf_window: Option<(f64, f64)>,
    /// Its samples (a bounded run keeps only these).
    window: Trace,
    writer: Option<TraceWriter>,
    /// The other files every tick goes to ([`RunOptions::sinks`]), each
    /// with its path.
    sinks: Vec<Sink>,
    /// Where the time went, with [`RunOptions::profile`].
    pub(super) profile: Option<LoopProfile>,
    ticks: usize,
    end_s: f64,
    /// Divergence time and reason, if the run diverged.
    pub(super) divergence: Option<(f64, String)>,
    cfg: MetricsConfig,
    period_s: f64,
    bounded: bool,
    /// The next tick's time is not the controller's own (an observer left
    /// the caches cold, [`super::TickObserver::disturbs_next_tick`]): it is
    /// left out of the tick percentiles.
    pub(super) cold: bool,
}

/// One tick's end, as the recording needs it after the plant stepped.
pub(super) struct TickEnd<const N: usize> {
    /// The time of the tick, s.
    pub(super) t_s: f64,
    /// The torques applied (or commanded, if the step diverged), N·m.
    pub(super) tau_nm: [f64; N],
    /// The late window's sample of the tick (the torque filled here).
    pub(super) late: metrics::late::LateSample,
}

impl Recording {
    /// The recording of a run of `n_ticks` ticks judged in the task frame
    /// `frame0`, analysing `excitation`'s window.
    ///
    /// # Errors
    /// The streamed trace or the metrics' spill file cannot be created.
    pub(super) fn new(
        sc: &Scenario,
        opts: &RunOptions,
        n_ticks: usize,
        frame0: Rotation3<f64>,
        excitation: Option<&Excitation>,
    ) -> Result<Self, RunError> {
        let r = &sc.raw;
        let period_s = r.sim.control_period_s;
        let cfg = metrics_config(r, frame0);
        // the final window's figures, over the window before the planned last tick
        let late = r.metrics.late_window_s.map(|w| {
            metrics::late::LateWindow::new(w, n_ticks.saturating_sub(1) as f64 * period_s)
        });
        let stream = if opts.bounded {
            let st = metrics::streaming::Stream::new(&cfg).map_err(RunError::Spill)?;
            Some((
                st,
                metrics::streaming::CentralDifference::new(period_s),
                metrics::streaming::TickStats::default(),
            ))
        } else {
            None
        };
        let writer = match &opts.trace_csv {
            Some(p) => {
                if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
                }
                Some(
                    TraceWriter::create(p)
                        .map_err(OutputError::io("creating the trace beside", p))?,
                )
            }
            None => None,
        };
        let sinks = start_sinks(sc, opts)?;
        Ok(Recording {
            // nothing is reserved up front: a long scenario grows its buffers as it goes
            trace: Trace::default(),
            tick_times_us: Vec::new(),
            late,
            stream,
            frf_window: excitation.map(crate::frf::window_s),
            window: Trace::default(),
            writer,
            sinks,
            profile: opts.profile.then(LoopProfile::default),
            ticks: 0,
            end_s: 0.0,
            divergence: None,
            cfg,
            period_s,
            bounded: opts.bounded,
            cold: false,
        })
    }

    /// The control period, s.
    pub(super) fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Records the wall time of one controller update.
    pub(super) fn tick_time(&mut self, d: Duration) {
        let us = d.as_secs_f64() * 1e6;
        match self.stream.as_mut() {
            _ if std::mem::take(&mut self.cold) => {}
            Some((_, _, stats)) => stats.push(d),
            None => self.tick_times_us.push(us),
        }
        if let Some(p) = self.profile.as_mut() {
            p.controller_us += us;
        }
    }

    /// Adds time spent recording (with a profile), from `since`.
    pub(super) fn recorded(&mut self, since: Option<Instant>) {
        if let (Some(p), Some(t0)) = (self.profile.as_mut(), since) {
            p.recording_us += t0.elapsed().as_secs_f64() * 1e6;
        }
    }

    /// The start of a profiled stretch (none without a profile).
    pub(super) fn clock(&self) -> Option<Instant> {
        self.profile.is_some().then(Instant::now)
    }

    /// Ends a tick whose truth is in the trace already: its torques, the late
    /// window, the streamed CSV, the streaming metrics and the frequency
    /// response's window (a bounded trace then holds nothing again).
    ///
    /// # Errors
    /// Writing the streamed trace.
    pub(super) fn end_tick<const N: usize>(&mut self, end: TickEnd<N>) -> Result<(), RunError> {
        let since = self.clock();
        let TickEnd {
            t_s,
            tau_nm,
            mut late,
        } = end;
        let trace = &mut self.trace;
        trace.tau_nm.push(&tau_nm);
        if let Some(lw) = self.late.as_mut() {
            late.tau_abs_max_nm = tau_nm.iter().fold(0.0, |m, v| m.max(v.abs()));
            lw.push(&late);
        }
        if let Some(w) = self.writer.as_mut() {
            w.push(trace, trace.len() - 1)
                .map_err(|source| RunError::Trace {
                    path: w.partial_path().to_owned(),
                    source,
                })?;
        }
        for (s, path) in &mut self.sinks {
            s.push(trace, trace.len() - 1)
                .map_err(|source| RunError::Sink {
                    path: path.clone(),
                    source,
                })?;
        }
        self.ticks += 1;
        self.end_s = t_s;
        if let Some((st, cd, _)) = self.stream.as_mut() {
            // the trace holds this one tick only
            if let Some(s) = cd.push(sample(trace, 0)) {
                st.push(&s);
            }
            if let Some((lo, hi)) = self.frf_window {
                if (lo..=hi).contains(&t_s) {
                    keep_window_sample(&mut self.window, trace, 0);
                }
            }
            trace.clear();
        }
        if let Some(p) = self.profile.as_mut() {
            p.ticks += 1;
        }
        self.recorded(since);
        Ok(())
    }

    /// The figures of the whole run: the contract's metrics (the TDC margin
    /// and the final window included), the frequency response.
    ///
    /// # Errors
    /// Finishing the streamed trace.
    pub(super) fn finish(
        mut self,
        opts: &RunOptions,
        finish: Finish,
    ) -> Result<RunResult, RunError> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|source| RunError::Trace {
                path: opts.trace_csv.clone().unwrap_or_default(),
                source,
            })?;
        }
        let mut streamed = Vec::new();
        for (s, path) in std::mem::take(&mut self.sinks) {
            s.finish().map_err(|source| RunError::Sink {
                path: path.clone(),
                source,
            })?;
            streamed.push(path);
        }
        let divergence = self.divergence.clone();
        let mut metrics = match self.stream.take() {
            Some((mut st, mut cd, stats)) => {
                if let Some(s) = cd.finish() {
                    st.push(&s);
                }
                let mut m = st.finish(divergence.clone());
                (m.ctrl_tick_p50_us, m.ctrl_tick_p99_us) = stats.percentiles();
                if self.window.is_empty() && self.ticks > 0 {
                    // a run that ended before the window: the analysis says where
                    self.window.t_s.push(self.end_s);
                    self.window.p_m.push(Vector3::zeros());
                    self.window.p_d_m.push(Vector3::zeros());
                    self.window.f_int_true.push(Vector6::zeros());
                }
                m
            }
            None => {
                self.trace.a_m_s2 = central_difference(&self.trace.v_m_s, self.period_s);
                metrics::compute(
                    &self.trace,
                    &self.cfg,
                    &self.tick_times_us,
                    divergence.clone(),
                )
            }
        };
        metrics.tdc_stability_margin_min = finish.tdc_margin;
        metrics.late = self.late.map(|l| l.finish(&metrics.force_converge_s));
        if finish.turning {
            not_in_a_turning_frame(&mut metrics);
        }
        let analysed = if self.bounded {
            &self.window
        } else {
            &self.trace
        };
        let prediction = finish
            .prediction
            .unwrap_or_else(|| Err("no excitation".to_owned()));
        let model = prediction.as_ref().map_err(String::as_str);
        let frf = finish.excitation.and_then(|ex| {
            crate::frf::apply(analysed, &ex, &self.cfg, self.period_s, model, &mut metrics)
        });
        Ok(RunResult {
            trace: self.trace,
            metrics,
            tick_times_us: self.tick_times_us,
            divergence,
            wall_s: finish.wall_s,
            metrics_config: self.cfg,
            sleep: finish.sleep,
            profile: self.profile,
            trace_csv: opts.trace_csv.clone(),
            frf,
            ticks: self.ticks,
            end_s: self.end_s,
            code_version: opts.code_version.clone(),
            streamed,
        })
    }
}

/// The sinks of [`RunOptions::sinks`], started (their folders created), each
/// with the file it writes.
fn start_sinks(sc: &Scenario, opts: &RunOptions) -> Result<Vec<Sink>, RunError> {
    opts.sinks
        .iter()
        .map(|s| {
            if let Some(dir) = s.path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
            }
            let sink = s
                .maker
                .start(sc, &s.path)
                .map_err(|source| RunError::Sink {
                    path: s.path.clone(),
                    source,
                })?;
            Ok((sink, s.path.clone()))
        })
        .collect()
}

/// What the end of a run gives its figures beside the recording.
pub(super) struct Finish {
    /// TDC's stability margin along the path.
    pub(super) tdc_margin: Metric,
    /// The linear loop the frequency response is predicted from, or why there
    /// is none (none: no excitation).
    pub(super) prediction: Option<Result<crate::frf::predict::LoopModel, String>>,
    /// Whether the task frame turned with the path.
    pub(super) turning: bool,
    /// The virtual hand's force, with `[excitation]`.
    pub(super) excitation: Option<Excitation>,
    /// How much the dinnerware slept.
    pub(super) sleep: Option<SleepStats>,
    /// Wall time of the loop, s.
    pub(super) wall_s: f64,
}

/// The figures that need one fixed task frame (the contract's residual,
/// identification and port energy act on its axes), NaN with the reason.
fn not_in_a_turning_frame(metrics: &mut Metrics) {
    let why = "not defined while the task frame turns with the path (a radial circle): \
               the figure needs one fixed task frame";
    for m in [
        &mut metrics.imp_resid_rms_n,
        &mut metrics.imp_resid_rel,
        &mut metrics.imp_resid_rel_steady,
        &mut metrics.imp_resid_impact_rms_n,
        &mut metrics.k_id_rel_err,
        &mut metrics.b_id_rel_err,
        &mut metrics.m_id_rel_err,
        &mut metrics.port_energy_min_j,
    ] {
        *m = Metric::nan(why);
    }
}

/// The target impedance (`[impedance]`: M_d, B_d as written or from the
/// damping ratio, K_d, the compliant axes), the task frame `task_rot` and
/// the bands (`[metrics]`) the metrics judge a run of `r` against.
#[must_use]
pub fn metrics_config(r: &RawScenario, task_rot: Rotation3<f64>) -> MetricsConfig {
    let imp = &r.impedance;
    let mut cfg = MetricsConfig::new(
        Vector3::from(imp.mass_kg),
        Vector3::from(imp.damping()),
        Vector3::from(imp.stiffness_n_m),
    );
    cfg.active = imp.active;
    cfg.task_rot = task_rot;
    cfg.pos_band_m = r.metrics.pos_band_m;
    cfg.force_band_n = r.metrics.force_band_n;
    cfg
}

/// Sample `k` of a trace as the streaming metrics take it (its acceleration
/// is filled by [`metrics::streaming::CentralDifference`]).
fn sample(tr: &Trace, k: usize) -> metrics::streaming::Sample {
    metrics::streaming::Sample {
        t_s: tr.t_s[k],
        p_d_m: tr.p_d_m[k],
        v_d_m_s: tr.v_d_m_s[k],
        a_d_m_s2: tr.a_d_m_s2[k],
        p_r_m: tr.p_r_m[k],
        p_m: tr.p_m[k],
        v_m_s: tr.v_m_s[k],
        a_m_s2: Vector3::zeros(),
        f_int_true: tr.f_int_true[k],
        contact_normal_n: tr.contact_normal_n[k],
        f_des_n: tr.f_des_n[k],
        dish_force_n: tr.dish_force_n[k],
        dish_disp_m: tr.dish_disp_m[k],
        planned_contact: tr.planned_contact[k],
    }
}

/// Appends what the frequency response reads of sample `k` (time, position,
/// desired position, true wrench) to `window`.
fn keep_window_sample(window: &mut Trace, tr: &Trace, k: usize) {
    window.t_s.push(tr.t_s[k]);
    window.p_m.push(tr.p_m[k]);
    window.p_d_m.push(tr.p_d_m[k]);
    window.f_int_true.push(tr.f_int_true[k]);
}

/// Central differences (one-sided at the ends) of a sampled vector signal.
fn central_difference(v: &[Vector3<f64>], dt: f64) -> Vec<Vector3<f64>> {
    let n = v.len();
    (0..n)
        .map(|k| match (k, n) {
            (_, 0 | 1) => Vector3::zeros(),
            (0, _) => (v[1] - v[0]) / dt,
            (k, n) if k == n - 1 => (v[k] - v[k - 1]) / dt,
            (k, _) => (v[k + 1] - v[k - 1]) / (2.0 * dt),
        })
        .collect()
}
