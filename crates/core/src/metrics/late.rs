//! Tracking figures over a run's final window (`[metrics] late_window_s`),
//! the way paper 001 compares its controllers once the force step has
//! settled: the path error, its part in the contact's tangent plane and
//! along the pressing direction, and the force held; plus the run's peaks.
//!
//! Fed one sample per control tick ([`LateWindow::push`]) with bounded state:
//! sums over the window that starts `late_window_s` before the run's planned
//! end, so memory does not grow with the run's duration.

use nalgebra::{Rotation3, Vector3};

use super::Metric;

pub use implab_scenario::contract::LATE_NAMES;

/// The figures of the final window and the run's peaks.
#[derive(Debug, Clone, PartialEq)]
pub struct LateFigures {
    /// `force_converge_s` counted from the first tick of planned contact
    /// (the force step) instead of the run's start, s.
    pub force_converge_after_step_s: Metric,
    /// RMS of ‖p − p_d‖ over the whole run, m.
    pub pos_err_rms_m: Metric,
    /// RMS of ‖p − p_d‖ over the final window, m.
    pub pos_err_rms_late_m: Metric,
    /// Max of ‖p − p_d‖ over the final window, m.
    pub pos_err_max_late_m: Metric,
    /// RMS over the final window of the tracking error `p_d − p` in the
    /// contact's tangent plane (the task frame's x–y plane), m.
    pub tang_err_rms_late_m: Metric,
    /// Mean over the final window of `n·(p_d − p)`, n the direction the tool
    /// presses (−z of the task frame), m: for a surface at the planned place,
    /// `−F_des/k_e` is the indentation.
    pub normal_err_mean_late_m: Metric,
    /// RMS of (F_n − F_des) over the final window where a desired force is
    /// defined, N.
    pub force_err_rms_late_n: Metric,
    /// Mean of the true normal force F_n over the final window, N.
    pub force_mean_late_n: Metric,
    /// Largest true normal force of the run, N.
    pub force_peak_n: Metric,
    /// Largest |τ| commanded to any joint, N·m.
    pub tau_max_nm: Metric,
}

impl LateFigures {
    /// The figures as `(name, value, note)`, in [`LATE_NAMES`] order.
    #[must_use]
    pub fn to_rows(&self) -> Vec<(&'static str, f64, Option<String>)> {
        [
            &self.force_converge_after_step_s,
            &self.pos_err_rms_m,
            &self.pos_err_rms_late_m,
            &self.pos_err_max_late_m,
            &self.tang_err_rms_late_m,
            &self.normal_err_mean_late_m,
            &self.force_err_rms_late_n,
            &self.force_mean_late_n,
            &self.force_peak_n,
            &self.tau_max_nm,
        ]
        .into_iter()
        .zip(LATE_NAMES)
        .map(|(m, n)| (n, m.value, m.reason.clone()))
        .collect()
    }
}

/// One tick of what the window reads (ground truth and the plan).
#[derive(Debug, Clone, Copy)]
pub struct LateSample {
    /// Time, s.
    pub t_s: f64,
    /// True tool point, base frame, m.
    pub p_m: Vector3<f64>,
    /// Desired tool point, base frame, m.
    pub p_d_m: Vector3<f64>,
    /// The task frame (z: the planned surface's outward normal).
    pub task_frame: Rotation3<f64>,
    /// True normal force, N.
    pub f_n: f64,
    /// Desired normal force, N (NaN where none is defined).
    pub f_des_n: f64,
    /// Whether contact is planned at this tick.
    pub planned_contact: bool,
    /// Largest |τ| of the torques commanded this tick, N·m.
    pub tau_abs_max_nm: f64,
}

/// Running sums of the whole run and of its final window.
#[derive(Debug, Clone)]
pub struct LateWindow {
    /// The window starts here, s.
    t_lo_s: f64,
    n_all: usize,
    sq_all: f64,
    n: usize,
    sq_pos: f64,
    max_pos: f64,
    sq_tang: f64,
    sum_normal: f64,
    n_force: usize,
    sq_force: f64,
    sum_f: f64,
    f_peak: f64,
    tau_max: f64,
    first_planned_s: Option<f64>,
}

/// Tolerance on the window's edge, s (absorbs the rounding of `t = k·dt`).
const EDGE_S: f64 = 1e-9;

impl LateWindow {
    /// A window of `window_s` (s) before the run's planned last tick `t_end_s` (s).
    #[must_use]
    pub fn new(window_s: f64, t_end_s: f64) -> Self {
        LateWindow {
            t_lo_s: t_end_s - window_s - EDGE_S,
            n_all: 0,
            sq_all: 0.0,
            n: 0,
            sq_pos: 0.0,
            max_pos: f64::NEG_INFINITY,
            sq_tang: 0.0,
            sum_normal: 0.0,
            n_force: 0,
            sq_force: 0.0,
            sum_f: 0.0,
            f_peak: f64::NEG_INFINITY,
            tau_max: f64::NEG_INFINITY,
            first_planned_s: None,
        }
    }

    /// Adds one tick.
    pub fn push(&mut self, s: &LateSample) {
        let e = s.p_d_m - s.p_m;
        let dist = e.norm();
        self.n_all += 1;
        self.sq_all += dist * dist;
        self.f_peak = self.f_peak.max(s.f_n);
        self.tau_max = self.tau_max.max(s.tau_abs_max_nm);
        if s.planned_contact && self.first_planned_s.is_none() {
            self.first_planned_s = Some(s.t_s);
        }
        if s.t_s < self.t_lo_s {
            return;
        }
        let local = s.task_frame.inverse() * e;
        self.n += 1;
        self.sq_pos += dist * dist;
        self.max_pos = self.max_pos.max(dist);
        self.sq_tang += local.x * local.x + local.y * local.y;
        self.sum_normal -= local.z;
        self.sum_f += s.f_n;
        if s.f_des_n.is_finite() {
            self.n_force += 1;
            self.sq_force += (s.f_n - s.f_des_n).powi(2);
        }
    }

    /// The figures, with `force_converge` the run's `force_converge_s`.
    #[must_use]
    pub fn finish(&self, force_converge: &Metric) -> LateFigures {
        let why = "the run ended before its final window (it diverged or ran no tick)";
        let of = |n: usize, v: f64| {
            if n > 0 {
                Metric::new(v)
            } else {
                Metric::nan(why)
            }
        };
        let n = self.n as f64;
        LateFigures {
            force_converge_after_step_s: match (self.first_planned_s, force_converge.is_finite()) {
                (Some(t0), true) => Metric::new((force_converge.value - t0).max(0.0)),
                (None, _) => Metric::nan("no contact is planned"),
                (_, false) => force_converge.clone(),
            },
            pos_err_rms_m: of(self.n_all, (self.sq_all / self.n_all as f64).sqrt()),
            pos_err_rms_late_m: of(self.n, (self.sq_pos / n).sqrt()),
            pos_err_max_late_m: of(self.n, self.max_pos),
            tang_err_rms_late_m: of(self.n, (self.sq_tang / n).sqrt()),
            normal_err_mean_late_m: of(self.n, self.sum_normal / n),
            force_err_rms_late_n: if self.n_force > 0 {
                Metric::new((self.sq_force / self.n_force as f64).sqrt())
            } else if self.n > 0 {
                Metric::nan("no desired force in the final window")
            } else {
                Metric::nan(why)
            },
            force_mean_late_n: of(self.n, self.sum_f / n),
            force_peak_n: of(self.n_all, self.f_peak),
            tau_max_nm: of(self.n_all, self.tau_max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample(t: f64, e: Vector3<f64>, f_n: f64) -> LateSample {
        LateSample {
            t_s: t,
            p_m: Vector3::new(1.0, 2.0, 3.0),
            p_d_m: Vector3::new(1.0, 2.0, 3.0) + e,
            task_frame: Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            f_n,
            f_des_n: if t >= 1.0 { 4.0 } else { f64::NAN },
            planned_contact: t >= 1.0,
            tau_abs_max_nm: t,
        }
    }

    #[test]
    fn the_window_holds_the_last_seconds_and_splits_the_error() {
        // 0 … 3 s at 1 ms, window 1 s: the last 1001 ticks
        let mut w = LateWindow::new(1.0, 3.0);
        for k in 0..=3000 {
            let t = f64::from(k) * 1e-3;
            // before the window a large error; in it 3 mm tangential, 4 mm along the
            // task frame's z, which here points down (frame turned by π about x)
            let e = if t < 2.0 - 1e-9 {
                Vector3::new(0.1, 0.0, 0.0)
            } else {
                Vector3::new(0.003, 0.0, -0.004)
            };
            w.push(&sample(t, e, if t < 2.0 { 0.0 } else { 4.5 }));
        }
        let conv = Metric::new(2.5);
        let f = w.finish(&conv);
        assert_relative_eq!(f.pos_err_rms_late_m.value, 0.005, epsilon = 1e-12);
        assert_relative_eq!(f.pos_err_max_late_m.value, 0.005, epsilon = 1e-12);
        assert_relative_eq!(f.tang_err_rms_late_m.value, 0.003, epsilon = 1e-12);
        // n = −z_task = +z (base): n·(p_d − p) = −0.004
        assert_relative_eq!(f.normal_err_mean_late_m.value, -0.004, epsilon = 1e-12);
        assert_relative_eq!(f.force_err_rms_late_n.value, 0.5, epsilon = 1e-12);
        assert_relative_eq!(f.force_mean_late_n.value, 4.5, epsilon = 1e-12);
        assert_relative_eq!(f.force_converge_after_step_s.value, 1.5, epsilon = 1e-9);
        assert_relative_eq!(f.tau_max_nm.value, 3.0, epsilon = 1e-12);
        assert!(f.pos_err_rms_m.value > 0.05);
    }

    #[test]
    fn a_run_that_ends_early_has_no_window() {
        let mut w = LateWindow::new(1.0, 10.0);
        w.push(&sample(0.0, Vector3::zeros(), 0.0));
        let f = w.finish(&Metric::nan("never"));
        assert!(f.pos_err_rms_late_m.value.is_nan());
        assert!(f.pos_err_rms_late_m.reason.is_some());
        assert_relative_eq!(f.pos_err_rms_m.value, 0.0);
        assert_eq!(f.to_rows().len(), LATE_NAMES.len());
    }
}
