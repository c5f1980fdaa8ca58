//! The analytic plant of the Z-width check: a mass `m` with physical damping `b` behind
//! a sampled-data virtual wall of stiffness `K` and damping `B`, sampled with period `T`
//! and held by a zero-order hold (Colgate and Schenkel, 1997; Brown and Colgate, 1995).
//!
//! The wall force is computed at the sampling instants `t_k = kT` from the sampled
//! position with a backward-difference velocity and held until the next sample:
//! `F_k = −K x_k − B (x_k − x_{k−1})/T`. The device is passive, seen from the operator
//! who moves it, iff `b > KT/2 + |B|`.
//!
//! Passivity is a statement about *every* motion, so the check imposes the motion on the
//! port (the operator's hand sets `x(t)`) and measures the operator's force
//! `F_h = m ẍ + b ẋ − F_wall`. Between samples everything is known in closed form; the
//! trace is sampled `substeps` times per period at the midpoints `t = (j + ½)T/substeps`,
//! so that the trapezoidal rule of the metrics integrates the held force exactly across
//! each jump. The trace is laid out as a run of the robot would be: the device is the
//! "robot", the operator the environment (`F_int = −F_h`, the force the device exerts on
//! the hand), `x_d = 0`, and the target impedance is the wall itself with the device mass
//! (`M_d = m`, `K_d = K`, `x_r = x`), so that `port_energy_min_j` is the dissipation of
//! `b` minus the energy the sampled wall generated.
//!
//! Two motions are the worst cases of the theory: for `B ≥ 0` a velocity that reverses
//! every period (the Nyquist frequency, where the backward difference turns the wall
//! damping into an energy source), for `B < 0` a velocity of one sign; both at constant
//! speed within each period (the Cauchy–Schwarz bound `(∫v)² ≤ T∫v²` is then tight),
//! with short cosine ramps where the velocity changes.

use nalgebra::{Vector3, Vector6};

use crate::metrics::MetricsConfig;
use crate::record::Trace;

/// A mass behind a sampled-data virtual wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualWall {
    /// Device mass `m`, kg.
    pub mass_kg: f64,
    /// Physical damping of the device `b`, N·s/m.
    pub damping_n_s_m: f64,
    /// Wall stiffness `K`, N/m.
    pub wall_stiffness_n_m: f64,
    /// Wall damping `B` (backward-difference velocity), N·s/m.
    pub wall_damping_n_s_m: f64,
    /// Sampling period `T`, s.
    pub period_s: f64,
}

/// The motion the operator imposes on the port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// Speed constant within each period, direction reversed every period (the worst
    /// case for `B ≥ 0`).
    Alternating,
    /// Speed constant, one direction (the worst case for `B < 0`).
    OneWay,
}

/// Fraction of a period over which the imposed velocity ramps where it changes.
pub const RAMP_FRAC: f64 = 0.1;

impl VirtualWall {
    /// The closed-form passivity boundary: the smallest physical damping for which the
    /// device is passive, `KT/2 + |B|`, N·s/m.
    #[must_use]
    pub fn critical_damping_n_s_m(&self) -> f64 {
        0.5 * self.wall_stiffness_n_m * self.period_s + self.wall_damping_n_s_m.abs()
    }

    /// The target impedance of the trace of [`VirtualWall::impose`]: `M_d = m`,
    /// `B_d = B`, `K_d = K` on the z axis only.
    #[must_use]
    pub fn metrics_config(&self) -> MetricsConfig {
        let mut cfg = MetricsConfig::new(
            Vector3::repeat(self.mass_kg),
            Vector3::repeat(self.wall_damping_n_s_m),
            Vector3::repeat(self.wall_stiffness_n_m),
        );
        cfg.active = [false, false, true];
        cfg
    }

    /// Imposed velocity at time `t`, m/s: `speed` times ±1 per period, cosine ramps of
    /// `RAMP_FRAC·T` centred on each change (and from rest at t = 0).
    fn velocity(&self, motion: Motion, speed_m_s: f64, t: f64) -> (f64, f64) {
        let tp = self.period_s;
        let w = RAMP_FRAC * tp;
        let sign = |k: i64| -> f64 {
            match motion {
                Motion::Alternating if k % 2 == 1 => -1.0,
                _ => 1.0,
            }
        };
        let level = |k: i64| if k < 0 { 0.0 } else { sign(k) };
        // nearest period boundary and the levels on either side of it
        let kb = (t / tp).round() as i64;
        let tb = kb as f64 * tp;
        let (before, after) = (level(kb - 1), level(kb));
        let (lo, hi) = if kb == 0 {
            (0.0, w)
        } else {
            (-0.5 * w, 0.5 * w)
        };
        let s = t - tb;
        if s < lo || s > hi || before == after {
            let k = (t / tp).floor() as i64;
            return (speed_m_s * level(k), 0.0);
        }
        // raised-cosine blend from `before` to `after` over [lo, hi]
        let u = (s - lo) / (hi - lo);
        let blend = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
        let dblend = 0.5 * std::f64::consts::PI * (std::f64::consts::PI * u).sin() / (hi - lo);
        (
            speed_m_s * (before + (after - before) * blend),
            speed_m_s * (after - before) * dblend,
        )
    }

    /// Imposes `motion` at `speed_m_s` for `periods` sampling periods and records the
    /// port as a [`Trace`] of `substeps` samples per period (see the module docs).
    ///
    /// # Panics
    /// If `substeps` is zero.
    #[must_use]
    pub fn impose(&self, motion: Motion, speed_m_s: f64, periods: usize, substeps: usize) -> Trace {
        assert!(substeps > 0, "substeps must be positive");
        let tp = self.period_s;
        let h = tp / substeps as f64;
        // position: integrate the velocity on a grid 8× finer than the trace (Simpson)
        let fine = 8;
        let hf = h / fine as f64;
        let n = periods * substeps;
        let mut tr = Trace::default();
        let mut x = 0.0;
        let mut t_prev = 0.0;
        // wall state: last sample and the held force
        let (mut x_prev_sample, mut f_wall) = (0.0, 0.0);
        let mut next_sample = 0usize;
        for j in 0..n {
            let t = (j as f64 + 0.5) * h;
            // advance x from t_prev to t, taking every wall sample instant on the way
            loop {
                let ts = next_sample as f64 * tp;
                let seg_end = if ts <= t { ts } else { t };
                x += self.integrate(motion, speed_m_s, t_prev, seg_end, hf);
                t_prev = seg_end;
                if ts <= t {
                    // sample x_k at t_k and hold the new wall force
                    let xk = x;
                    f_wall = -self.wall_stiffness_n_m * xk
                        - self.wall_damping_n_s_m * (xk - x_prev_sample) / tp;
                    x_prev_sample = xk;
                    next_sample += 1;
                } else {
                    break;
                }
            }
            let (v, a) = self.velocity(motion, speed_m_s, t);
            let f_h = self.mass_kg * a + self.damping_n_s_m * v - f_wall;
            let p = Vector3::new(0.0, 0.0, x);
            tr.t_s.push(t);
            tr.p_m.push(p);
            tr.p_r_m.push(p);
            tr.v_m_s.push(Vector3::new(0.0, 0.0, v));
            tr.a_m_s2.push(Vector3::new(0.0, 0.0, a));
            tr.p_d_m.push(Vector3::zeros());
            tr.v_d_m_s.push(Vector3::zeros());
            tr.a_d_m_s2.push(Vector3::zeros());
            tr.rot_err_rad.push(Vector3::zeros());
            let mut w = Vector6::zeros();
            w[2] = -f_h;
            tr.f_int_true.push(w);
            tr.f_int_meas.push(w);
            tr.ft_true.push(Vector6::zeros());
            tr.ft_meas.push(Vector6::zeros());
            tr.contact_normal_n.push(0.0);
            tr.f_des_n.push(f64::NAN);
            tr.dish_force_n.push(0.0);
            tr.dish_disp_m.push(0.0);
            tr.q_rad.push(&[]);
            tr.tau_nm.push(&[]);
            tr.planned_contact.push(false);
        }
        tr
    }

    /// ∫ v dt from `a` to `b` by composite Simpson on steps of about `h`.
    fn integrate(&self, motion: Motion, speed: f64, a: f64, b: f64, h: f64) -> f64 {
        if b <= a {
            return 0.0;
        }
        let m = (((b - a) / h).ceil() as usize).max(1);
        let hh = (b - a) / m as f64;
        let v = |t: f64| self.velocity(motion, speed, t).0;
        (0..m)
            .map(|i| {
                let t0 = a + i as f64 * hh;
                hh / 6.0 * (v(t0) + 4.0 * v(t0 + 0.5 * hh) + v(t0 + hh))
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics;
    use crate::zwidth::Class;

    /// A haptic-scale device: K = 1e4 N/m, T = 1 ms (KT/2 = 5 N·s/m), m = 0.1 kg.
    fn wall(b: f64, big_b: f64, period_s: f64) -> VirtualWall {
        VirtualWall {
            mass_kg: 0.1,
            damping_n_s_m: b,
            wall_stiffness_n_m: 1.0e4,
            wall_damping_n_s_m: big_b,
            period_s,
        }
    }

    /// `port_energy_min_j` of a wall under a motion, through the metrics and the
    /// classifier, J.
    fn classify(w: &VirtualWall, motion: Motion) -> (f64, Class) {
        let tr = w.impose(motion, 0.5, 400, 100);
        let m = metrics::compute(&tr, &w.metrics_config(), &[], None);
        (m.port_energy_min_j.value, Class::of(&m))
    }

    #[test]
    fn position_and_held_force_in_closed_form() {
        let (v, tp) = (0.5, 1e-3);
        let w = VirtualWall {
            mass_kg: 1.0,
            ..wall(1.0, 2.0, tp)
        };
        let tr = w.impose(Motion::OneWay, v, 3, 20);
        // the raised-cosine ramp from rest loses exactly v·(ramp width)/2 of travel
        let x_at = |t: f64| v * (t - 0.5 * RAMP_FRAC * tp);
        let j = 29; // t = 1.475 T: inside period 1, at constant speed
        let t = tr.t_s[j];
        assert!((t - 1.475 * tp).abs() < 1e-15);
        assert!(
            (tr.p_m[j].z - x_at(t)).abs() < 1e-12,
            "{} vs {}",
            tr.p_m[j].z,
            x_at(t)
        );
        assert_eq!(tr.v_m_s[j].z, v);
        // held force of sample k = 1: −K x_1 − B (x_1 − x_0)/T, with x_0 = 0
        let x1 = x_at(tp);
        let f_wall = -1.0e4 * x1 - 2.0 * x1 / tp;
        let f_h = 1.0 * v - f_wall;
        assert!(
            (tr.f_int_true[j][2] + f_h).abs() < 1e-9,
            "{}",
            tr.f_int_true[j][2]
        );
    }

    #[test]
    fn classifier_reproduces_the_colgate_schenkel_boundary() {
        for big_b in [0.0, 3.0, -3.0] {
            for period in [1e-3, 2e-3] {
                let base = wall(0.0, big_b, period);
                let b_crit = base.critical_damping_n_s_m();
                // the worst motion of the theory for this sign of B
                let worst = if big_b >= 0.0 {
                    Motion::Alternating
                } else {
                    Motion::OneWay
                };
                let below = VirtualWall {
                    damping_n_s_m: 0.9 * b_crit,
                    ..base
                };
                let (e, c) = classify(&below, worst);
                assert_eq!(
                    c.passive,
                    Some(false),
                    "B = {big_b}, T = {period}: b = 0.9·b* must not be passive (E_min {e} J)"
                );
                let above = VirtualWall {
                    damping_n_s_m: 1.1 * b_crit,
                    ..base
                };
                for motion in [Motion::Alternating, Motion::OneWay] {
                    let (e, c) = classify(&above, motion);
                    assert_eq!(
                        c.passive,
                        Some(true),
                        "B = {big_b}, T = {period}, {motion:?}: b = 1.1·b* must be passive \
                         (E_min {e} J)"
                    );
                    // exact E ≥ 0; what is left is the trapezoidal error of ∫ m ẍ ẋ dt
                    // over the velocity ramps (≈ 6e-5 J measured), ≪ the 1e-3 J tolerance
                    assert!(e > -2e-4, "{e}");
                }
            }
        }
    }

    #[test]
    fn a_longer_period_needs_more_physical_damping() {
        // b between the boundaries of T = 1 ms (b* = 5) and T = 2 ms (b* = 10)
        let (_, fast) = classify(&wall(7.5, 0.0, 1e-3), Motion::Alternating);
        let (e, slow) = classify(&wall(7.5, 0.0, 2e-3), Motion::Alternating);
        assert_eq!(fast.passive, Some(true));
        assert_eq!(slow.passive, Some(false), "E_min {e} J");
    }
}
