//! `[perturbation]`: short force pulses from the virtual hand (the known force
//! on the tool beyond the sensor that `[excitation]` also uses), to judge the
//! closed loop's stability by the decay of its response.
//!
//! ```toml
//! [perturbation]
//! axis = "z"           # task-frame axis (planned table frame) the pulses push along
//! force_n = -8.0       # peak of each pulse along +axis, N (here: into the table)
//! width_s = 0.01       # half-sine pulse length, s
//! at_s = [0.45, 1.2]   # pulse starts, s (e.g. one in free space, one while pressing)
//! window_s = 0.35      # response watched after each start, s
//! before_s = 0.05      # quiet window before each pulse, s
//! decay_to = 0.01      # the response's tail falls below this fraction of its peak,
//! min_decay_per_s = 1 # or decays at least this fast, 1/s
//! ```
//!
//! Each pulse is `f(t) = force_n·sin(π (t − t_k)/width_s)` for
//! `t_k ≤ t < t_k + width_s`, zero elsewhere; its impulse is `2·force_n·width_s/π`.
//! The analysis of the response is `implab_core::zwidth::response`: a point is run
//! with and without the pulses, and the difference is the loop's response.

use nalgebra::{Rotation3, Vector3};

use crate::error::Invalid;
use crate::number::num;
use crate::rules::positive;
use crate::sections::PerturbationSection;

/// A validated `[perturbation]`, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    /// Task axis index (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// Unit direction of the force in the base frame.
    pub direction: Vector3<f64>,
    /// Peak force along `direction`, N.
    pub force_n: f64,
    /// Pulse length, s.
    pub width_s: f64,
    /// Pulse starts, s, increasing.
    pub at_s: Vec<f64>,
    /// Response window after each start, s.
    pub window_s: f64,
    /// Quiet window before each pulse, s.
    pub before_s: f64,
    /// Fraction of the response's peak the envelope must fall below.
    pub decay_to: f64,
    /// Smallest decay rate of a response still above `decay_to`, 1/s.
    pub min_decay_per_s: f64,
}

impl PerturbationSection {
    /// Checks the section against the control period `period_s` (s) and the
    /// run's planned duration `duration_s` (s); the error names the key.
    ///
    /// # Errors
    /// `(key, message)` of the first bad value.
    pub fn validate(&self, period_s: f64, duration_s: f64) -> Result<(), Invalid> {
        self.build(period_s, duration_s, Rotation3::identity())
            .map(|_| ())
    }

    /// The pulses for a control period `period_s` (s), a run of `duration_s`
    /// (s) and a task frame `task_rot`.
    ///
    /// # Errors
    /// `(key, message)` of the first bad value.
    pub fn build(
        &self,
        period_s: f64,
        duration_s: f64,
        task_rot: Rotation3<f64>,
    ) -> Result<Perturbation, Invalid> {
        let key = |k: &str| format!("perturbation.{k}");
        let axis = self.axis.index();
        if !(self.force_n.is_finite() && self.force_n != 0.0) {
            return Err((
                key("force_n"),
                format!("must be a non-zero number, got {}", num(self.force_n)),
            ));
        }
        positive(&key("width_s"), self.width_s)?;
        if self.width_s < 2.0 * period_s - 1e-12 {
            return Err((
                key("width_s"),
                format!(
                    "a pulse of {} s is shorter than two control periods ({} s): the loop \
                     would not see its shape",
                    num(self.width_s),
                    num(period_s)
                ),
            ));
        }
        positive(&key("window_s"), self.window_s)?;
        if self.window_s < 4.0 * self.width_s {
            return Err((
                key("window_s"),
                format!(
                    "the response window ({} s) must be at least four pulse widths ({} s)",
                    num(self.window_s),
                    num(4.0 * self.width_s)
                ),
            ));
        }
        positive(&key("before_s"), self.before_s)?;
        positive(&key("min_decay_per_s"), self.min_decay_per_s)?;
        if !(self.decay_to > 0.0 && self.decay_to < 1.0) {
            return Err((
                key("decay_to"),
                format!("must lie in (0, 1), got {}", num(self.decay_to)),
            ));
        }
        if self.at_s.is_empty() {
            return Err((key("at_s"), "at least one pulse".into()));
        }
        let mut last_end = 0.0;
        for (i, &t) in self.at_s.iter().enumerate() {
            if !t.is_finite() || t < last_end + self.before_s - 1e-12 {
                return Err((
                    key("at_s"),
                    format!(
                        "pulse {i} at {} s: each pulse needs its quiet window of before_s = \
                         {} s after the start or the previous pulse's window",
                        num(t),
                        num(self.before_s)
                    ),
                ));
            }
            last_end = t + self.window_s;
        }
        if last_end > duration_s + 1e-9 {
            return Err((
                key("at_s"),
                format!(
                    "the last pulse's window ends at {} s, after the run's {} s",
                    num(last_end),
                    num(duration_s)
                ),
            ));
        }
        Ok(Perturbation {
            axis,
            direction: task_rot * Vector3::ith(axis, 1.0),
            force_n: self.force_n,
            width_s: self.width_s,
            at_s: self.at_s.clone(),
            window_s: self.window_s,
            before_s: self.before_s,
            decay_to: self.decay_to,
            min_decay_per_s: self.min_decay_per_s,
        })
    }
}

impl Perturbation {
    /// The force along the axis at `t_s` (s), N.
    #[must_use]
    pub fn force_n(&self, t_s: f64) -> f64 {
        self.at_s
            .iter()
            .find(|&&t0| (t0..t0 + self.width_s).contains(&t_s))
            .map_or(0.0, |&t0| {
                self.force_n * (std::f64::consts::PI * (t_s - t0) / self.width_s).sin()
            })
    }

    /// The force vector in the base frame at `t_s`, N.
    #[must_use]
    pub fn force_vec_n(&self, t_s: f64) -> Vector3<f64> {
        self.direction * self.force_n(t_s)
    }

    /// The impulse of one pulse, N·s.
    #[must_use]
    pub fn impulse_n_s(&self) -> f64 {
        2.0 * self.force_n * self.width_s / std::f64::consts::PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> PerturbationSection {
        PerturbationSection {
            axis: crate::TranslationAxis::Z,
            force_n: -8.0,
            width_s: 0.01,
            at_s: vec![0.45, 1.2],
            window_s: 0.35,
            before_s: 0.05,
            decay_to: 0.01,
            min_decay_per_s: 1.0,
        }
    }

    #[test]
    fn half_sine_pulses_with_their_impulse() {
        let p = section().build(0.001, 2.0, Rotation3::identity()).unwrap();
        assert_eq!(p.force_n(0.44), 0.0);
        assert!((p.force_n(0.455) + 8.0).abs() < 1e-12);
        assert_eq!(p.force_n(0.46), 0.0);
        assert!((p.force_n(1.2025) + 8.0 * (0.25 * std::f64::consts::PI).sin()).abs() < 1e-12);
        // the midpoint rule over the pulse integrates to the impulse 2·F·w/π
        let h = 1e-6;
        let sum: f64 = (0..10_000)
            .map(|i| p.force_n(0.45 + (i as f64 + 0.5) * h) * h)
            .sum();
        assert!((sum - p.impulse_n_s()).abs() < 1e-9, "{sum}");
        let r = Rotation3::from_euler_angles(0.2, 0.0, 0.0);
        let p = section().build(0.001, 2.0, r).unwrap();
        assert!((p.direction - r * Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn bad_sections_name_their_key() {
        let bad = |f: fn(&mut PerturbationSection), key: &str| {
            let mut s = section();
            f(&mut s);
            assert_eq!(s.validate(0.001, 2.0).unwrap_err().0, key);
        };
        bad(|s| s.force_n = 0.0, "perturbation.force_n");
        bad(|s| s.width_s = 0.001, "perturbation.width_s");
        bad(|s| s.window_s = 0.02, "perturbation.window_s");
        bad(|s| s.decay_to = 1.0, "perturbation.decay_to");
        bad(|s| s.min_decay_per_s = 0.0, "perturbation.min_decay_per_s");
        bad(|s| s.at_s = vec![], "perturbation.at_s");
        bad(|s| s.at_s = vec![0.45, 0.6], "perturbation.at_s");
        bad(|s| s.at_s = vec![0.01], "perturbation.at_s");
        bad(|s| s.at_s = vec![1.8], "perturbation.at_s");
        section().validate(0.001, 2.0).unwrap();
    }
}
