//! The per-run figures computed sample by sample, in memory that does not grow
//! with the run's duration.
//!
//! [`Stream`] folds each control tick into running sums, maxima and
//! convergence trackers in the order [`super::compute`] visits the samples, so
//! its figures are the same numbers bit for bit. The few figures that need a
//! second look at a stretch of samples (the settling of the normal force
//! about a contact run's own steady mean, the last 20 % of a hold, the
//! variance about the steady-window mean) read that stretch back from a
//! spill file: four `f64` per tick (time, normal force, desired force, a
//! flag) in an unlinked temporary file, so nothing is left behind when the
//! process dies.
//!
//! [`TickStats`] keeps the controller tick times as counts per distinct value,
//! so their percentiles are exact without keeping every tick.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::os::unix::fs::FileExt;

use nalgebra::{Rotation3, Vector3, Vector6};

use super::{
    Metric, Metrics, MetricsConfig, NOT_IDENTIFIABLE, NOT_TDC, NO_EXCITATION, SETTLE_BAND_FRAC,
    SETTLE_BAND_MIN_N, TIME_EPS_S,
};

/// One control tick of a run, as the metrics need it (fields as in
/// [`crate::record::Trace`], base frame, SI units).
#[derive(Debug, Clone, Copy, Default)]
pub struct Sample {
    /// Simulation time, s.
    pub t_s: f64,
    /// Desired tool-point position, m.
    pub p_d_m: Vector3<f64>,
    /// Desired tool-point velocity, m/s.
    pub v_d_m_s: Vector3<f64>,
    /// Desired tool-point acceleration, m/s².
    pub a_d_m_s2: Vector3<f64>,
    /// Impedance reference position, m.
    pub p_r_m: Vector3<f64>,
    /// True tool-point position, m.
    pub p_m: Vector3<f64>,
    /// True tool-point velocity, m/s.
    pub v_m_s: Vector3<f64>,
    /// True tool-point acceleration, m/s² (filled by [`CentralDifference`] in a run).
    pub a_m_s2: Vector3<f64>,
    /// True interaction wrench at the tool point, N and N·m.
    pub f_int_true: Vector6<f64>,
    /// True normal contact force, N.
    pub contact_normal_n: f64,
    /// Desired normal force, N (NaN where none).
    pub f_des_n: f64,
    /// Largest robot–dinnerware contact force, N.
    pub dish_force_n: f64,
    /// Largest dinnerware displacement, m.
    pub dish_disp_m: f64,
    /// Whether the plan expects contact.
    pub planned_contact: bool,
}

/// Fills each sample's true acceleration with the central difference of the
/// true velocity (one-sided at the ends), as the in-memory trace does: a
/// sample leaves one tick after it arrived.
#[derive(Debug)]
pub struct CentralDifference {
    dt_s: f64,
    pending: Option<Sample>,
    before: Option<Vector3<f64>>,
}

impl CentralDifference {
    /// For samples `dt_s` (s) apart.
    #[must_use]
    pub fn new(dt_s: f64) -> Self {
        Self {
            dt_s,
            pending: None,
            before: None,
        }
    }

    /// Takes the next sample; returns the previous one with its acceleration.
    pub fn push(&mut self, s: Sample) -> Option<Sample> {
        let out = self.pending.take().map(|mut p| {
            p.a_m_s2 = match self.before {
                None => (s.v_m_s - p.v_m_s) / self.dt_s,
                Some(b) => (s.v_m_s - b) / (2.0 * self.dt_s),
            };
            self.before = Some(p.v_m_s);
            p
        });
        self.pending = Some(s);
        out
    }

    /// The last sample, with its one-sided difference (zero for a single sample).
    pub fn finish(&mut self) -> Option<Sample> {
        self.pending.take().map(|mut p| {
            p.a_m_s2 = match self.before {
                None => Vector3::zeros(),
                Some(b) => (p.v_m_s - b) / self.dt_s,
            };
            p
        })
    }
}

/// The phase thresholds of a [`MetricsConfig`], copied out of it.
#[derive(Debug, Clone, Copy)]
struct Thresholds {
    contact_threshold_n: f64,
    steady_skip_s: f64,
    impact_window_s: f64,
    pos_band_m: f64,
    force_band_n: f64,
}

impl MetricsConfig {
    fn clone_thresholds(&self) -> Thresholds {
        Thresholds {
            contact_threshold_n: self.contact_threshold_n,
            steady_skip_s: self.steady_skip_s,
            impact_window_s: self.impact_window_s,
            pos_band_m: self.pos_band_m,
            force_band_n: self.force_band_n,
        }
    }
}

/// The start of a float sum as `Iterator::sum` starts it (so sums built
/// sample by sample match the reference's `.sum()` bit for bit).
fn sum_start() -> f64 {
    std::iter::empty::<f64>().sum()
}

/// Sum of squares and count, as the reference's `rms` folds them.
#[derive(Debug, Default, Clone, Copy)]
struct Rms {
    sum: f64,
    count: usize,
}

impl Rms {
    fn push(&mut self, v: f64) {
        self.sum += v * v;
        self.count += 1;
    }

    fn value(&self) -> Option<f64> {
        (self.count > 0).then(|| (self.sum / self.count as f64).sqrt())
    }
}

/// The first sample of the final in-band stretch of a sequence (the
/// reference's `final_in_band`): `None` while the last one is out of band.
#[derive(Debug, Default, Clone, Copy)]
struct FinalBand {
    seen: bool,
    start_t: Option<f64>,
}

impl FinalBand {
    fn push(&mut self, in_band: bool, t: f64) {
        if !in_band {
            self.start_t = None;
        } else if self.start_t.is_none() {
            self.start_t = Some(t);
        }
        self.seen = true;
    }
}

/// `force_settle_s` over one segmentation of the run (runs of planned
/// contact, or the whole run).
#[derive(Debug, Default, Clone)]
struct Settle {
    in_seg: bool,
    onset_t: Option<f64>,
    band: FinalBand,
    worst: Option<f64>,
    err: Option<String>,
}

impl Settle {
    fn push(&mut self, in_seg: bool, contact: bool, s: &Sample) {
        if self.in_seg && !in_seg {
            self.close();
        }
        self.in_seg = in_seg;
        if !in_seg {
            return;
        }
        if contact && self.onset_t.is_none() {
            self.onset_t = Some(s.t_s);
        }
        if contact && s.f_des_n.is_finite() {
            let band = (s.f_des_n.abs() * SETTLE_BAND_FRAC).max(SETTLE_BAND_MIN_N);
            self.band
                .push((s.contact_normal_n - s.f_des_n).abs() <= band, s.t_s);
        }
    }

    fn close(&mut self) {
        if let (Some(onset), true) = (self.onset_t, self.band.seen) {
            match self.band.start_t {
                Some(t) => {
                    let d = t - onset;
                    self.worst = Some(self.worst.map_or(d, |w: f64| w.max(d)));
                }
                None => {
                    self.err.get_or_insert_with(|| {
                        format!("F_n did not settle after the contact onset at t = {onset:.3} s")
                    });
                }
            }
        }
        self.onset_t = None;
        self.band = FinalBand::default();
        self.in_seg = false;
    }

    fn result(mut self) -> Result<f64, String> {
        self.close();
        if let Some(e) = self.err {
            return Err(e);
        }
        self.worst
            .ok_or_else(|| "no planned contact with contact and a desired force".to_owned())
    }
}

/// Bytes of one spilled record: time, normal force, desired force, flags.
const RECORD: usize = 32;
/// Flag of a record: a steady, planned contact sample (`contact_chatter`).
const CHATTER: u64 = 1;

/// The spilled samples: written through a buffer, read back by index.
struct Spill {
    w: BufWriter<File>,
    n: usize,
}

/// One spilled record.
#[derive(Debug, Clone, Copy)]
struct Rec {
    t: f64,
    f_n: f64,
    f_des: f64,
    flags: u64,
}

impl Spill {
    fn create() -> std::io::Result<Self> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let path = std::env::temp_dir().join(format!(
            "implab-metrics-{}-{}.bin",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&path)?;
        // unlinked at once: the open file is all there is, gone with the process
        std::fs::remove_file(&path)?;
        Ok(Self {
            w: BufWriter::with_capacity(1 << 16, f),
            n: 0,
        })
    }

    fn push(&mut self, r: Rec) -> std::io::Result<()> {
        let mut b = [0u8; RECORD];
        b[0..8].copy_from_slice(&r.t.to_le_bytes());
        b[8..16].copy_from_slice(&r.f_n.to_le_bytes());
        b[16..24].copy_from_slice(&r.f_des.to_le_bytes());
        b[24..32].copy_from_slice(&r.flags.to_le_bytes());
        self.w.write_all(&b)?;
        self.n += 1;
        Ok(())
    }

    /// Calls `f` on records `from..to` in order.
    fn read(&mut self, from: usize, to: usize, mut f: impl FnMut(Rec)) -> std::io::Result<()> {
        self.w.flush()?;
        const CHUNK: usize = 4096;
        let mut buf = vec![0u8; CHUNK * RECORD];
        let mut i = from;
        while i < to {
            let k = (to - i).min(CHUNK);
            let bytes = &mut buf[..k * RECORD];
            self.w.get_ref().read_exact_at(bytes, (i * RECORD) as u64)?;
            for b in bytes.chunks_exact(RECORD) {
                let x = |o: usize| {
                    let mut a = [0u8; 8];
                    a.copy_from_slice(&b[o..o + 8]);
                    a
                };
                f(Rec {
                    t: f64::from_le_bytes(x(0)),
                    f_n: f64::from_le_bytes(x(8)),
                    f_des: f64::from_le_bytes(x(16)),
                    flags: u64::from_le_bytes(x(24)),
                });
            }
            i += k;
        }
        Ok(())
    }
}

/// The figures of a run folded sample by sample (see the module docs).
pub struct Stream {
    cfg: MetricsConfig,
    to_task: Rotation3<f64>,
    mask: Vector3<f64>,
    spill: Spill,
    io_err: Option<String>,
    n: usize,
    t0: f64,
    // phases
    contact_prev: bool,
    runs: usize,
    run_start: usize,
    run_t_on: f64,
    run_steady: (f64, usize),
    // figures
    free: Rms,
    imp: Rms,
    imp_max: f64,
    imp_nan: bool,
    resid: Rms,
    f_contact: Rms,
    resid_steady: Rms,
    f_steady: Rms,
    resid_impact: Rms,
    impact_settle: Option<f64>,
    any_fd: bool,
    force_err: Rms,
    hold: Option<(usize, f64)>,
    ss: (f64, usize),
    overshoot: Option<f64>,
    settle_planned: Settle,
    settle_whole: Settle,
    any_planned: bool,
    impact_peak: f64,
    planned_n: usize,
    lost_n: usize,
    chatter: (f64, usize),
    energy_prev: Option<(f64, f64)>,
    energy_h0: f64,
    energy_work: f64,
    energy_min: f64,
    dish_force: Option<f64>,
    dish_disp: Option<f64>,
    pos_conv: FinalBand,
    fconv_planned: FinalBand,
    fconv_all: FinalBand,
}

impl Stream {
    /// A stream for the target impedance and thresholds of `cfg`.
    ///
    /// # Errors
    /// The spill file cannot be created in the temporary folder.
    pub fn new(cfg: &MetricsConfig) -> std::io::Result<Self> {
        Ok(Self {
            cfg: cfg.clone(),
            to_task: cfg.task_rot.inverse(),
            mask: super::compute::active_mask(cfg),
            spill: Spill::create()?,
            io_err: None,
            n: 0,
            t0: 0.0,
            contact_prev: false,
            runs: 0,
            run_start: 0,
            run_t_on: 0.0,
            run_steady: (sum_start(), 0),
            free: Rms::default(),
            imp: Rms::default(),
            imp_max: f64::NEG_INFINITY,
            imp_nan: false,
            resid: Rms::default(),
            f_contact: Rms::default(),
            resid_steady: Rms::default(),
            f_steady: Rms::default(),
            resid_impact: Rms::default(),
            impact_settle: None,
            any_fd: false,
            force_err: Rms::default(),
            hold: None,
            ss: (0.0, 0),
            overshoot: None,
            settle_planned: Settle::default(),
            settle_whole: Settle::default(),
            any_planned: false,
            impact_peak: f64::NEG_INFINITY,
            planned_n: 0,
            lost_n: 0,
            chatter: (sum_start(), 0),
            energy_prev: None,
            energy_h0: 0.0,
            energy_work: 0.0,
            energy_min: 0.0,
            dish_force: None,
            dish_disp: None,
            pos_conv: FinalBand::default(),
            fconv_planned: FinalBand::default(),
            fconv_all: FinalBand::default(),
        })
    }

    /// Number of samples so far.
    #[must_use]
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether no sample arrived yet.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    fn io(&mut self, r: std::io::Result<()>) {
        if let Err(e) = r {
            self.io_err
                .get_or_insert_with(|| format!("the metrics' spill file failed: {e}"));
        }
    }

    /// Folds in the next sample (its acceleration already filled).
    pub fn push(&mut self, s: &Sample) {
        let i = self.n;
        let cfg = self.cfg.clone_thresholds();
        if i == 0 {
            self.t0 = s.t_s;
        }
        let contact = s.contact_normal_n > cfg.contact_threshold_n;
        if contact && !self.contact_prev {
            self.runs += 1;
            self.run_start = i;
            self.run_t_on = s.t_s;
            self.run_steady = (sum_start(), 0);
        }
        if !contact && self.contact_prev {
            self.close_run(i);
        }
        if !contact && self.runs == 0 {
            self.free.push((s.p_m - s.p_d_m).norm());
        }
        let steady = contact && s.t_s - self.run_t_on >= cfg.steady_skip_s - TIME_EPS_S;
        if contact {
            let e = (s.p_m - s.p_r_m).norm();
            self.imp_nan |= e.is_nan();
            self.imp_max = self.imp_max.max(e);
            self.imp.push(e);
            let tf = |x: Vector3<f64>| self.to_task * x;
            let (dx, dv, da) = (
                tf(s.p_d_m - s.p_m),
                tf(s.v_d_m_s - s.v_m_s),
                tf(s.a_d_m_s2 - s.a_m_s2),
            );
            let f = tf(s.f_int_true.fixed_rows::<3>(0).into_owned());
            let c = &self.cfg;
            let r =
                (c.m_d.component_mul(&da) + c.b_d.component_mul(&dv) + c.k_d.component_mul(&dx)
                    - f)
                    .component_mul(&self.mask)
                    .norm();
            let fm = f.component_mul(&self.mask).norm();
            self.resid.push(r);
            self.f_contact.push(fm);
            if steady {
                self.resid_steady.push(r);
                self.f_steady.push(fm);
                self.run_steady.0 += s.contact_normal_n;
                self.run_steady.1 += 1;
            } else {
                self.resid_impact.push(r);
            }
        }
        let fd = s.f_des_n;
        self.any_fd |= fd.is_finite();
        if steady && fd.is_finite() {
            self.force_err.push(s.contact_normal_n - fd);
        }
        // holds: runs of contact with one finite desired force
        if let Some((start, v)) = self.hold {
            if !(contact && fd == v) {
                self.close_hold(start, i);
            }
        }
        if self.hold.is_none() && contact && fd.is_finite() {
            self.hold = Some((i, fd));
        }
        if contact && fd.is_finite() && fd != 0.0 {
            let v = (s.contact_normal_n - fd) / fd.abs() * 100.0;
            self.overshoot = Some(self.overshoot.map_or(v, |m| m.max(v)));
        }
        self.any_planned |= s.planned_contact;
        self.settle_planned.push(s.planned_contact, contact, s);
        self.settle_whole.push(true, contact, s);
        if self.runs > 0 && s.t_s - self.run_t_on <= cfg.impact_window_s + TIME_EPS_S {
            self.impact_peak = self.impact_peak.max(s.contact_normal_n);
        }
        if s.planned_contact {
            self.planned_n += 1;
            if !contact {
                self.lost_n += 1;
            }
        }
        let chatter = steady && s.planned_contact;
        if chatter {
            self.chatter.0 += s.contact_normal_n;
            self.chatter.1 += 1;
        }
        self.energy(s);
        for (m, x) in [
            (&mut self.dish_force, s.dish_force_n),
            (&mut self.dish_disp, s.dish_disp_m),
        ] {
            if x.is_finite() {
                *m = Some(m.map_or(x, |v| v.max(x)));
            }
        }
        self.pos_conv
            .push((s.p_m - s.p_d_m).norm() <= cfg.pos_band_m, s.t_s);
        if fd.is_finite() {
            let ok = (s.contact_normal_n - fd).abs() <= cfg.force_band_n;
            self.fconv_all.push(ok, s.t_s);
            if s.planned_contact {
                self.fconv_planned.push(ok, s.t_s);
            }
        }
        let r = self.spill.push(Rec {
            t: s.t_s,
            f_n: s.contact_normal_n,
            f_des: fd,
            flags: if chatter { CHATTER } else { 0 },
        });
        self.io(r);
        self.contact_prev = contact;
        self.n += 1;
    }

    /// The port energy of [`super::stability::port_energy`], sample by sample.
    fn energy(&mut self, s: &Sample) {
        let cfg = &self.cfg;
        let e = (self.to_task * (s.p_m - s.p_d_m)).component_mul(&self.mask);
        let e_dot = (self.to_task * (s.v_m_s - s.v_d_m_s)).component_mul(&self.mask);
        let stored =
            0.5 * (e_dot.dot(&cfg.m_d.component_mul(&e_dot)) + e.dot(&cfg.k_d.component_mul(&e)));
        let power = -s.f_int_true.fixed_rows::<3>(0).dot(&(s.v_m_s - s.v_d_m_s));
        match self.energy_prev {
            None => self.energy_h0 = stored,
            Some((p_prev, t_prev)) => {
                self.energy_work += 0.5 * (p_prev + power) * (s.t_s - t_prev);
                self.energy_min = self
                    .energy_min
                    .min(self.energy_work - (stored - self.energy_h0));
            }
        }
        self.energy_prev = Some((power, s.t_s));
    }

    /// A contact run `run_start..end` ended: its settling about its own steady mean.
    fn close_run(&mut self, end: usize) {
        let (sum, count) = self.run_steady;
        if count == 0 {
            return;
        }
        let mean = sum / count as f64;
        let band = (SETTLE_BAND_FRAC * mean.abs()).max(SETTLE_BAND_MIN_N);
        let mut fb = FinalBand::default();
        let mut last_t = f64::NAN;
        let r = self.spill.read(self.run_start, end, |r| {
            fb.push((r.f_n - mean).abs() <= band, r.t);
            last_t = r.t;
        });
        self.io(r);
        let dt = fb.start_t.unwrap_or(last_t) - self.run_t_on;
        self.impact_settle = Some(self.impact_settle.map_or(dt, |w: f64| w.max(dt)));
    }

    /// A hold `start..end` ended: the mean error over its last 20 %.
    fn close_hold(&mut self, start: usize, end: usize) {
        let len = end - start;
        let tail = ((len as f64 * 0.2).ceil() as usize).clamp(1, len);
        let mut part = sum_start();
        let r = self
            .spill
            .read(end - tail, end, |r| part += r.f_n - r.f_des);
        self.io(r);
        self.ss.0 += part;
        self.ss.1 += tail;
        self.hold = None;
    }

    /// The figures of the samples pushed (the tick-time and identification
    /// figures are NaN here: [`TickStats`] and [`crate::frf`] fill them).
    #[must_use]
    pub fn finish(mut self, divergence: Option<(f64, String)>) -> Metrics {
        let n = self.n;
        if self.contact_prev {
            self.close_run(n);
        }
        if let Some((start, _)) = self.hold {
            self.close_hold(start, n);
        }
        let contact_chatter = self.chatter_figure();
        let (diverged, diverge_t_s, diverge_reason) = match divergence {
            Some((t, r)) => (true, t, r),
            None => (false, f64::NAN, String::new()),
        };
        let no_tick = Metric::nan("no controller tick timings");
        if n == 0 || self.io_err.is_some() {
            let nan = Metric::nan(self.io_err.clone().unwrap_or_else(|| "empty trace".into()));
            return super::all_nan(
                nan,
                (no_tick.clone(), no_tick),
                (diverged, diverge_t_s, diverge_reason),
            );
        }
        let contact = self.runs > 0;
        let need_contact = |r: Result<f64, String>| -> Metric {
            if contact {
                r.into()
            } else {
                Metric::nan("no contact phase")
            }
        };
        let [imp_resid_rms_n, imp_resid_rel, imp_resid_rel_steady, imp_resid_impact_rms_n] =
            self.resid_figures(contact);
        let (imp_track_rms_m, imp_track_max_m) = if contact {
            let max = if self.imp_nan { f64::NAN } else { self.imp_max };
            (
                Metric::new(self.imp.value().unwrap_or(f64::NAN)),
                Metric::new(max),
            )
        } else {
            (
                Metric::nan("no contact phase"),
                Metric::nan("no contact phase"),
            )
        };
        let [force_err_rms_n, force_ss_err_n, force_overshoot_pct, force_settle_s, force_converge_s] =
            self.force_figures(contact);
        let pos_converge_s: Metric = self
            .pos_conv
            .start_t
            .map(|t| t - self.t0)
            .ok_or_else(|| {
                format!(
                    "‖p − p_d‖ does not stay within {} m at the end of the run",
                    self.cfg.pos_band_m
                )
            })
            .into();
        let port_energy_min_j = if n < 2 {
            Metric::nan("the port energy needs at least two samples")
        } else {
            Metric::new(self.energy_min)
        };
        let dish = |m: Option<f64>, name: &str| -> Metric {
            m.ok_or_else(|| format!("trace field {name} has no finite sample"))
                .into()
        };
        Metrics {
            free_track_rms_m: self
                .free
                .value()
                .ok_or_else(|| "no free phase: in contact from the first sample".to_owned())
                .into(),
            imp_track_rms_m,
            imp_track_max_m,
            imp_resid_rms_n,
            imp_resid_rel,
            imp_resid_rel_steady,
            imp_resid_impact_rms_n,
            impact_settle_s: need_contact(
                self.impact_settle
                    .ok_or_else(|| "no contact run lasts beyond steady_skip_s".to_owned()),
            ),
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
            force_err_rms_n,
            force_ss_err_n,
            force_overshoot_pct,
            force_settle_s,
            impact_peak_n: need_contact(Ok(self.impact_peak)),
            contact_loss_frac: if self.planned_n == 0 {
                Metric::nan("no planned contact")
            } else {
                Metric::new(self.lost_n as f64 / self.planned_n as f64)
            },
            contact_chatter,
            port_energy_min_j,
            dish_peak_force_n: dish(self.dish_force, "dish_force_n"),
            dish_disp_max_m: dish(self.dish_disp, "dish_disp_m"),
            pos_converge_s,
            force_converge_s,
            ctrl_tick_p50_us: no_tick.clone(),
            ctrl_tick_p99_us: no_tick,
            diverged,
            diverge_t_s,
            diverge_reason,
            late: None,
            loops: super::LoopNames::default(),
        }
    }

    /// `contact_chatter`: the normal force's standard deviation over its mean
    /// on the steady window, read back from the spill file.
    fn chatter_figure(&mut self) -> Metric {
        let mut chatter_var = sum_start();
        let (c_sum, c_n) = self.chatter;
        let c_mean = c_sum / c_n as f64;
        if c_n > 0 {
            let r = self.spill.read(0, self.n, |r| {
                if r.flags & CHATTER != 0 {
                    chatter_var += (r.f_n - c_mean) * (r.f_n - c_mean);
                }
            });
            self.io(r);
        }
        if c_n == 0 {
            Metric::nan(if self.runs > 0 {
                "no steady window: no contact lasted the skipped onset time"
            } else {
                "no contact phase"
            })
        } else {
            Metric::new((chatter_var / c_n as f64).sqrt() / c_mean)
        }
    }

    /// `imp_resid_rms_n`, `imp_resid_rel`, `imp_resid_rel_steady`,
    /// `imp_resid_impact_rms_n`.
    fn resid_figures(&self, contact: bool) -> [Metric; 4] {
        let active = self.cfg.active.iter().any(|&a| a);
        let resid_err = if !contact {
            Some("no contact phase")
        } else if !active {
            Some("no active impedance axis")
        } else {
            None
        };
        if let Some(e) = resid_err {
            return [
                Metric::nan(e),
                Metric::nan(e),
                Metric::nan(e),
                Metric::nan(e),
            ];
        }
        let rr = self.resid.value().unwrap_or(f64::NAN);
        let fr = self.f_contact.value().unwrap_or(f64::NAN);
        let rel = if fr == 0.0 {
            Metric::nan("F_int is zero on the active axes over the contact phase")
        } else {
            Metric::new(rr / fr)
        };
        let steady = if self.resid_steady.count == 0 {
            Metric::nan("no steady window (every contact run is shorter than steady_skip_s)")
        } else {
            let num = self.resid_steady.value().unwrap_or(f64::NAN);
            let den = self.f_steady.value().unwrap_or(f64::NAN);
            if den == 0.0 {
                Metric::nan("F_int is zero on the active axes over the steady window")
            } else {
                Metric::new(num / den)
            }
        };
        let impact = self
            .resid_impact
            .value()
            .map_or_else(|| Metric::nan("no impact window"), Metric::new);
        [Metric::new(rr), rel, steady, impact]
    }

    /// `force_err_rms_n`, `force_ss_err_n`, `force_overshoot_pct`,
    /// `force_settle_s`, `force_converge_s`: "no desired force" first, then
    /// the contact they need.
    fn force_figures(&self, contact: bool) -> [Metric; 5] {
        let with_fd = |r: Result<f64, String>| -> Metric {
            if !self.any_fd {
                Metric::nan("no desired force")
            } else if contact {
                r.into()
            } else {
                Metric::nan("no contact phase")
            }
        };
        let force_err_rms_n = with_fd(
            self.force_err
                .value()
                .ok_or_else(|| "no steady contact sample with a desired force".to_owned()),
        );
        let force_ss_err_n = with_fd(if self.ss.1 == 0 {
            Err("no contact sample with a desired force".to_owned())
        } else {
            Ok(self.ss.0 / self.ss.1 as f64)
        });
        let force_overshoot_pct = with_fd(
            self.overshoot
                .ok_or_else(|| "no contact sample with a non-zero desired force".to_owned()),
        );
        let settle = if self.any_planned {
            self.settle_planned.clone()
        } else {
            self.settle_whole.clone()
        };
        let force_settle_s = with_fd(settle.result());
        let fconv = if self.any_planned {
            self.fconv_planned
        } else {
            self.fconv_all
        };
        let force_converge_s: Metric = if !self.any_fd {
            Metric::nan("no desired force")
        } else if !fconv.seen {
            Metric::nan("no planned contact with a desired force")
        } else {
            fconv
                .start_t
                .map(|t| t - self.t0)
                .ok_or_else(|| {
                    format!(
                        "|F_n − F_des| does not stay within {} N at the end of the run",
                        self.cfg.force_band_n
                    )
                })
                .into()
        };
        [
            force_err_rms_n,
            force_ss_err_n,
            force_overshoot_pct,
            force_settle_s,
            force_converge_s,
        ]
    }
}

/// Controller tick times as counts per whole nanosecond (the clock's
/// resolution): a fixed table up to [`TickStats::DENSE_NS`], a map of the
/// rarer longer ones, so the percentiles are exact and the memory does not
/// grow with the number of ticks.
#[derive(Debug, Clone)]
pub struct TickStats {
    dense: Vec<u32>,
    sparse: BTreeMap<u128, u64>,
    n: u64,
}

impl Default for TickStats {
    fn default() -> Self {
        Self {
            dense: vec![0; Self::DENSE_NS],
            sparse: BTreeMap::new(),
            n: 0,
        }
    }
}

/// A tick time as the loop reports it, µs.
fn tick_us(ns: u128) -> f64 {
    let d = std::time::Duration::new(
        u64::try_from(ns / 1_000_000_000).unwrap_or(u64::MAX),
        (ns % 1_000_000_000) as u32,
    );
    d.as_secs_f64() * 1e6
}

impl TickStats {
    /// Tick times below this many ns are counted in the fixed table.
    pub const DENSE_NS: usize = 200_000;

    /// Adds one controller tick's wall time (its value in µs is
    /// `d.as_secs_f64() * 1e6`, as the loop reports it).
    pub fn push(&mut self, d: std::time::Duration) {
        let ns = d.as_nanos();
        match self
            .dense
            .get_mut(usize::try_from(ns).unwrap_or(usize::MAX))
        {
            Some(c) if *c < u32::MAX => *c += 1,
            _ => *self.sparse.entry(ns).or_insert(0) += 1,
        }
        self.n += 1;
    }

    /// The value of rank `r` (0-based) in sorted order, µs.
    fn at(&self, r: u64) -> f64 {
        let mut seen = 0;
        let dense = self
            .dense
            .iter()
            .enumerate()
            .map(|(ns, &c)| (ns as u128, u64::from(c)));
        for (ns, c) in dense.chain(self.sparse.iter().map(|(&k, &c)| (k, c))) {
            seen += c;
            if r < seen {
                return tick_us(ns);
            }
        }
        f64::NAN
    }

    /// `ctrl_tick_p50_us` and `ctrl_tick_p99_us`, as [`super::compute`] gives them.
    #[must_use]
    pub fn percentiles(&self) -> (Metric, Metric) {
        if self.n == 0 {
            let m = Metric::nan("no controller tick timings");
            return (m.clone(), m);
        }
        let q = |q: f64| {
            let pos = q * (self.n - 1) as f64;
            let (lo, hi) = (pos.floor(), pos.ceil());
            let (a, b) = (self.at(lo as u64), self.at(hi as u64));
            Metric::new(a + (b - a) * (pos - lo))
        };
        (q(0.5), q(0.99))
    }
}

/// Every figure of an in-memory trace through the streaming path (for the
/// tests that hold it to [`super::compute`]).
#[cfg(test)]
pub(crate) fn compute_streaming(
    trace: &crate::record::Trace,
    cfg: &MetricsConfig,
    ticks: &[f64],
    divergence: Option<(f64, String)>,
) -> Metrics {
    let mut st = Stream::new(cfg).expect("spill file");
    for i in 0..trace.len() {
        let v6 = |v: &[Vector6<f64>]| v.get(i).copied().unwrap_or_else(Vector6::zeros);
        let v3 = |v: &[Vector3<f64>]| v.get(i).copied().unwrap_or_else(Vector3::zeros);
        st.push(&Sample {
            t_s: trace.t_s[i],
            p_d_m: v3(&trace.p_d_m),
            v_d_m_s: v3(&trace.v_d_m_s),
            a_d_m_s2: v3(&trace.a_d_m_s2),
            p_r_m: v3(&trace.p_r_m),
            p_m: v3(&trace.p_m),
            v_m_s: v3(&trace.v_m_s),
            a_m_s2: v3(&trace.a_m_s2),
            f_int_true: v6(&trace.f_int_true),
            contact_normal_n: trace.contact_normal_n[i],
            f_des_n: trace.f_des_n.get(i).copied().unwrap_or(f64::NAN),
            dish_force_n: trace.dish_force_n.get(i).copied().unwrap_or(f64::NAN),
            dish_disp_m: trace.dish_disp_m.get(i).copied().unwrap_or(f64::NAN),
            planned_contact: trace.planned_contact.get(i).copied().unwrap_or(false),
        });
    }
    let mut m = st.finish(divergence);
    (m.ctrl_tick_p50_us, m.ctrl_tick_p99_us) = super::compute::tick_percentiles(ticks);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The percentiles from the counts are those of the sorted tick times.
    #[test]
    fn tick_percentiles_are_exact() {
        let mut st = TickStats::default();
        let mut us = Vec::new();
        let mut x: u64 = 12_345;
        for k in 0..5000u64 {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            // mostly 1–30 µs, one in a hundred up to 5 ms (the sparse map)
            let ns = if k % 100 == 0 {
                150_000 + (x >> 40) % 5_000_000
            } else {
                1000 + (x >> 40) % 29_000
            };
            let d = std::time::Duration::from_nanos(ns);
            st.push(d);
            us.push(d.as_secs_f64() * 1e6);
        }
        let (p50, p99) = st.percentiles();
        let (r50, r99) = super::super::compute::tick_percentiles(&us);
        assert_eq!(p50.value.to_bits(), r50.value.to_bits());
        assert_eq!(p99.value.to_bits(), r99.value.to_bits());
        assert!(TickStats::default().percentiles().0.value.is_nan());
    }
}
