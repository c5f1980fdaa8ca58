//! The emulated AIDIN AFT200-D80 six-axis force/torque sensor.
//!
//! # Sign convention (used everywhere in implab)
//! A reading is the wrench **exerted on the tool by everything beyond the
//! sensor** (contacts with the table, the dinnerware, …), taken about the
//! sensing origin and expressed in the sensor frame (site `ft_sensor`, axes
//! parallel to the flange: z points out of the flange, away from the robot).
//! Pressing the tool straight down onto a table with a force F therefore reads
//! `Fz = −F` when the tool points down: the table pushes the tool back toward
//! the robot, along −z of the sensor.
//!
//! The interaction force of eq. (1) of the first paper, `F_int`, is the force
//! the robot exerts on the environment, in the base frame: `F_int = −R_s·f`,
//! with the moment moved to the tool point ([`f_int_at_point`]).
//!
//! [`Aft200`] turns the true wrench into the reading the controller gets. Its
//! pipeline is `true wrench → sample-and-hold at the output rate → latency in
//! whole samples`; noise, bias, drift, quantisation and saturation are later
//! stages of the same pipeline ([`Aft200Config`] carries their settings).

use nalgebra::{Matrix3, Vector3, Vector6};

/// A wrench: force (N) in rows 0–2, moment (N·m) in rows 3–5, in the frame
/// and about the point its context states.
pub type Wrench = Vector6<f64>;

/// Settings of the emulated sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Aft200Config {
    /// Output rate, Hz (the AFT200 offers 100–1000 Hz; 1000 Hz default).
    pub rate_hz: f64,
    /// Latency, whole output samples (0: the newest sample is delivered).
    pub latency_samples: usize,
}

impl Default for Aft200Config {
    fn default() -> Self {
        Aft200Config {
            rate_hz: 1000.0,
            latency_samples: 0,
        }
    }
}

/// One reading delivered to the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtReading {
    /// The wrench as the sensor reports it, sensor frame, N and N·m.
    pub wrench: Wrench,
    /// Whether any axis exceeded the rated range (saturated reading).
    pub overload: bool,
}

/// The emulated AFT200: a deterministic signal model from the true wrench to
/// the reading.
#[derive(Debug, Clone)]
pub struct Aft200 {
    config: Aft200Config,
    /// Ring buffer of output samples, newest at `head`.
    history: Vec<Wrench>,
    head: usize,
    next_sample_s: f64,
    primed: bool,
}

impl Aft200 {
    /// A sensor with the given settings.
    ///
    /// # Panics
    /// If the rate is not positive and finite.
    #[must_use]
    pub fn new(config: Aft200Config) -> Self {
        assert!(
            config.rate_hz.is_finite() && config.rate_hz > 0.0,
            "sensor rate must be positive"
        );
        let history = vec![Wrench::zeros(); config.latency_samples + 1];
        Aft200 {
            config,
            history,
            head: 0,
            next_sample_s: 0.0,
            primed: false,
        }
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &Aft200Config {
        &self.config
    }

    /// Restarts the sensor (power-on).
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|w| *w = Wrench::zeros());
        self.head = 0;
        self.next_sample_s = 0.0;
        self.primed = false;
    }

    /// Feeds the true wrench at time `t_s` and returns the current reading.
    /// Between output samples the last sample is held.
    pub fn measure(&mut self, t_s: f64, true_wrench: &Wrench) -> FtReading {
        let period = 1.0 / self.config.rate_hz;
        // a small tolerance keeps a 1 kHz sensor on a 1 kHz loop sampling every tick
        if !self.primed || t_s + 1e-9 >= self.next_sample_s {
            let n = self.history.len();
            self.head = (self.head + 1) % n;
            self.history[self.head] = *true_wrench;
            if !self.primed {
                self.history.iter_mut().for_each(|w| *w = *true_wrench);
                self.primed = true;
                self.next_sample_s = t_s;
            }
            while self.next_sample_s <= t_s + 1e-9 {
                self.next_sample_s += period;
            }
        }
        let n = self.history.len();
        let delayed = self.history[(self.head + n - self.config.latency_samples) % n];
        FtReading {
            wrench: delayed,
            overload: false,
        }
    }
}

/// Converts a sensor-frame reading into `F_int` at a point, in the base frame:
/// the force the robot exerts on the environment and its moment about `point`.
///
/// `r_sensor` is the sensor frame's rotation in the base frame, `origin` the
/// sensing origin and `point` the tool point, both in the base frame, m.
#[must_use]
pub fn f_int_at_point(
    reading: &Wrench,
    r_sensor: &Matrix3<f64>,
    origin: &Vector3<f64>,
    point: &Vector3<f64>,
) -> Wrench {
    let f_on_tool = r_sensor * reading.fixed_rows::<3>(0);
    let m_on_tool_origin = r_sensor * reading.fixed_rows::<3>(3);
    // moment of the same force about the tool point
    let m_on_tool_point = m_on_tool_origin + (origin - point).cross(&f_on_tool);
    let mut w = Wrench::zeros();
    w.fixed_rows_mut::<3>(0).copy_from(&(-f_on_tool));
    w.fixed_rows_mut::<3>(3).copy_from(&(-m_on_tool_point));
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(v: f64) -> Wrench {
        Wrench::from_element(v)
    }

    #[test]
    fn ideal_sensor_passes_the_true_wrench() {
        let mut s = Aft200::new(Aft200Config::default());
        for k in 0..10 {
            let t = k as f64 * 1e-3;
            assert_eq!(s.measure(t, &w(k as f64)).wrench, w(k as f64));
        }
    }

    #[test]
    fn latency_shifts_by_whole_samples() {
        let mut s = Aft200::new(Aft200Config {
            latency_samples: 3,
            ..Aft200Config::default()
        });
        let out: Vec<f64> = (0..8)
            .map(|k| {
                s.measure(k as f64 * 1e-3, &w(if k >= 2 { 1.0 } else { 0.0 }))
                    .wrench[0]
            })
            .collect();
        assert_eq!(out, vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    }

    #[test]
    fn lower_rate_holds_samples() {
        let mut s = Aft200::new(Aft200Config {
            rate_hz: 250.0,
            ..Aft200Config::default()
        });
        let out: Vec<f64> = (0..9)
            .map(|k| s.measure(k as f64 * 1e-3, &w(k as f64)).wrench[0])
            .collect();
        assert_eq!(out, vec![0.0, 0.0, 0.0, 0.0, 4.0, 4.0, 4.0, 4.0, 8.0]);
    }

    #[test]
    fn f_int_is_opposite_the_push_on_the_tool_and_moves_the_moment() {
        // tool pointing down: sensor z = −base z
        let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        // the table pushes the tool up with 10 N: in the sensor frame that is −z
        let reading = Wrench::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.0);
        let origin = Vector3::new(0.5, 0.0, 0.3);
        let tcp = Vector3::new(0.5, 0.0, 0.25);
        let f = f_int_at_point(&reading, &r, &origin, &tcp);
        assert!((f[2] + 10.0).abs() < 1e-12, "robot pushes the table down");
        assert!(
            f.fixed_rows::<3>(3).norm() < 1e-12,
            "force through both points"
        );
        // a lateral force at the tcp gives a moment about the sensor but none at the tcp
        let f_tool = Vector3::new(2.0, 0.0, 0.0);
        let m_origin = (tcp - origin).cross(&f_tool);
        let mut reading = Wrench::zeros();
        reading
            .fixed_rows_mut::<3>(0)
            .copy_from(&(r.transpose() * f_tool));
        reading
            .fixed_rows_mut::<3>(3)
            .copy_from(&(r.transpose() * m_origin));
        let f = f_int_at_point(&reading, &r, &origin, &tcp);
        assert!(f.fixed_rows::<3>(3).norm() < 1e-12);
        assert!((f[0] + 2.0).abs() < 1e-12);
    }
}
