//! The two figures of the stability and passivity map (Z-width): `contact_chatter` and
//! `port_energy_min_j`.
//!
//! # `port_energy_min_j`: what is integrated and what is subtracted
//! The environment pushes the tool with `−F_int` (the contract's `F_int` is the force the
//! robot exerts on the environment), so the power it delivers *into the robot* through
//! the contact port is `P = −F_int·ẋ`. Two corrections make this the loop's own
//! energy balance:
//!
//! - **The planned motion is a source.** The trajectory `x_d` is imposed by the plan, and
//!   its work `−F_int·ẋ_d` is not the loop's. The port velocity is therefore taken
//!   relative to the desired motion, `ė = ẋ − ẋ_d`; where `x_d` is at rest (the press and
//!   hold of a Z-width run) this is the contract's `∫ −F_int·ẋ dt` exactly.
//! - **The target impedance stores energy.** A robot that renders the target
//!   `M_d ë + B_d ė + K_d e = −F_int` (e = x − x_d, eq. 1 with x_r = x) holds
//!   `H = ½ ėᵀ M_d ė + ½ eᵀ K_d e` (task frame, active axes) of the energy it received
//!   and dissipates the rest, `∫ ėᵀ B_d ė dt`.
//!
//! So `E(t) = ∫₀ᵗ −F_int·(ẋ − ẋ_d) dt − (H(t) − H(0))`, with H evaluated on the actual
//! tool motion (ground truth), is the dissipation of the rendered impedance: ≥ 0 at every
//! t for a loop that renders a passive target, and negative when the loop gives out
//! energy it was never given (negative damping, a sampled or delayed force feedback that
//! pumps energy, a chattering contact).
//!
//! What it cannot tell apart: a robot *softer* than its target (a compliance in series,
//! e.g. elastic joints or a soft position loop, deflecting by δ under the force F) stores
//! less than H says and reads up to about `−½·F·δ` without generating anything; a robot
//! stiffer than its target reads the other way. The contract's −1e-3 J tolerance is
//! that of a 10 N press with δ = 0.2 mm. The inner loop's lag behind a fast reference
//! (the impact) does not count against it: H is the energy of the tool's motion, not of
//! the filter state x_r. Translation only (the rotational port is not counted);
//! trapezoidal integration over the samples.

use nalgebra::Vector3;

use super::phases::{field, Phases};
use super::{Metric, MetricsConfig};
use crate::record::Trace;

/// `contact_chatter`: standard deviation over mean of the normal force over the steady
/// window (dimensionless; 0 is a quiet contact). Where the trace records the planned
/// contact, the window is also limited to it: the unloading of a planned retract is not
/// chatter.
pub(super) fn contact_chatter(trace: &Trace, ph: &Phases) -> Metric {
    let planned = (trace.planned_contact.len() == ph.n).then_some(&trace.planned_contact);
    let f: Vec<f64> = (0..ph.n)
        .filter(|&i| ph.steady[i] && planned.map_or(true, |p| p[i]))
        .map(|i| ph.f_n[i])
        .collect();
    if f.is_empty() {
        return Metric::nan(if ph.runs.is_empty() {
            "no contact phase"
        } else {
            "no steady window: no contact lasted the skipped onset time"
        });
    }
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    let var = f.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / f.len() as f64;
    Metric::new(var.sqrt() / mean)
}

/// `port_energy_min_j`: the minimum over the run of the loop's port energy `E(t)` (see
/// the module docs), J; 0 at the first sample, so the minimum is ≤ 0.
pub(super) fn port_energy_min(trace: &Trace, cfg: &MetricsConfig, n: usize) -> Metric {
    match port_energy(trace, cfg, n) {
        Ok(e) => Metric::new(e.into_iter().fold(0.0, f64::min)),
        Err(reason) => Metric::nan(reason),
    }
}

/// The port energy `E(t_k)` of every sample of a trace, J (the series whose minimum is
/// `port_energy_min_j`).
///
/// # Errors
/// A missing or short trace field, fewer than two samples (the reason as text).
pub fn port_energy(trace: &Trace, cfg: &MetricsConfig, n: usize) -> Result<Vec<f64>, String> {
    if n < 2 || trace.t_s.len() != n {
        return Err("the port energy needs at least two samples".to_owned());
    }
    let t = &trace.t_s[..];
    let p_d = field("p_d_m", &trace.p_d_m, n)?;
    let v_d = field("v_d_m_s", &trace.v_d_m_s, n)?;
    let p = field("p_m", &trace.p_m, n)?;
    let v = field("v_m_s", &trace.v_m_s, n)?;
    let w = field("f_int_true", &trace.f_int_true, n)?;
    let to_task = cfg.task_rot.inverse();
    let mask = Vector3::from_fn(|k, _| if cfg.active[k] { 1.0 } else { 0.0 });
    // deviation e = x − x_d of the tool and its rate, task frame, active axes
    let e: Vec<Vector3<f64>> = (0..n)
        .map(|i| (to_task * (p[i] - p_d[i])).component_mul(&mask))
        .collect();
    let e_dot: Vec<Vector3<f64>> = (0..n)
        .map(|i| (to_task * (v[i] - v_d[i])).component_mul(&mask))
        .collect();
    let stored = |i: usize| {
        0.5 * (e_dot[i].dot(&cfg.m_d.component_mul(&e_dot[i]))
            + e[i].dot(&cfg.k_d.component_mul(&e[i])))
    };
    let power = |i: usize| -w[i].fixed_rows::<3>(0).dot(&(v[i] - v_d[i]));
    let h0 = stored(0);
    let mut out = Vec::with_capacity(n);
    let mut work = 0.0;
    out.push(0.0);
    for i in 1..n {
        work += 0.5 * (power(i - 1) + power(i)) * (t[i] - t[i - 1]);
        out.push(work - (stored(i) - h0));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{compute, MetricsConfig};
    use crate::zwidth::Class;
    use nalgebra::{Vector3, Vector6};

    const M_D: f64 = 2.0;
    const K_D: f64 = 1000.0;
    const K_E: f64 = 1.0e4;
    const X_D: f64 = -0.01;

    /// A 1-D press along z onto a table spring `K_E` at z = 0, the target impedance
    /// `M_D ë + b_d ė + K_D e = F_env` (e = x_r − x_d, x_d = X_D held) integrated with RK4
    /// at 10 kHz and sampled at 1 kHz. The tool is `x = x_r + F_env/k_series` (a massless
    /// series compliance between the reference and the tool; `k_series = ∞`: the loop
    /// renders the target exactly).
    fn press(b_d: f64, k_series: f64, t_end: f64) -> (Trace, MetricsConfig) {
        // tool position and table force for a reference x_r (algebraic: x = x_r + F/k_s)
        let tool = |x_r: f64| -> (f64, f64) {
            if x_r >= 0.0 {
                (x_r, 0.0)
            } else {
                let x = x_r / (1.0 + K_E / k_series);
                (x, -K_E * x)
            }
        };
        let acc = |x_r: f64, v_r: f64| (tool(x_r).1 - b_d * v_r - K_D * (x_r - X_D)) / M_D;
        let (h, sub) = (1e-4, 10);
        let (mut x, mut v) = (0.0_f64, 0.0_f64);
        let mut tr = Trace::default();
        let n = (t_end / (h * sub as f64)).round() as usize;
        for k in 0..n {
            let (xt, f) = tool(x);
            // tool velocity: x = x_r·c in contact
            let c = if x >= 0.0 {
                1.0
            } else {
                1.0 / (1.0 + K_E / k_series)
            };
            let z = |s: f64| Vector3::new(0.0, 0.0, s);
            tr.t_s.push(k as f64 * h * sub as f64);
            tr.p_d_m.push(z(X_D));
            tr.v_d_m_s.push(Vector3::zeros());
            tr.p_r_m.push(z(x));
            tr.p_m.push(z(xt));
            tr.v_m_s.push(z(v * c));
            let mut w = Vector6::zeros();
            w[2] = -f; // the robot pushes the table down
            tr.f_int_true.push(w);
            tr.contact_normal_n.push(f);
            tr.planned_contact.push(true);
            for _ in 0..sub {
                let k1 = (v, acc(x, v));
                let k2 = (
                    v + 0.5 * h * k1.1,
                    acc(x + 0.5 * h * k1.0, v + 0.5 * h * k1.1),
                );
                let k3 = (
                    v + 0.5 * h * k2.1,
                    acc(x + 0.5 * h * k2.0, v + 0.5 * h * k2.1),
                );
                let k4 = (v + h * k3.1, acc(x + h * k3.0, v + h * k3.1));
                x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            }
        }
        let mut cfg = MetricsConfig::new(
            Vector3::repeat(M_D),
            Vector3::repeat(b_d),
            Vector3::repeat(K_D),
        );
        cfg.active = [false, false, true];
        (tr, cfg)
    }

    fn energy_min(tr: &Trace, cfg: &MetricsConfig) -> f64 {
        port_energy_min(tr, cfg, tr.len()).value
    }

    #[test]
    fn ideal_passive_impedance_has_non_negative_port_energy() {
        for b_d in [0.0, 20.0, 300.0] {
            let (tr, cfg) = press(b_d, f64::INFINITY, 2.0);
            let e = energy_min(&tr, &cfg);
            // trapezoidal error at 1 kHz of an exchange of ~0.05 J: ≪ the 1e-3 J tolerance
            assert!(e > -1e-4, "B_d = {b_d}: {e} J");
            // the balance closes: E(t_end) is the dissipation ∫ B_d ė² dt ≥ 0
            let series = port_energy(&tr, &cfg, tr.len()).unwrap();
            let e_end = *series.last().unwrap();
            if b_d == 0.0 {
                // the tool touches z = 0 at the top of each swing: the kink of the
                // contact law sampled at 1 kHz leaves ~2e-4 J of quadrature error
                assert!(e_end.abs() < 5e-4, "lossless: {e_end} J");
            } else {
                assert!(e_end > 1e-3, "B_d = {b_d} dissipates: {e_end} J");
            }
        }
    }

    #[test]
    fn negative_damping_generates_energy() {
        let (tr, cfg) = press(-5.0, f64::INFINITY, 2.0);
        let e = energy_min(&tr, &cfg);
        assert!(e < -1e-2, "{e} J");
        let m = compute(&tr, &cfg, &[], None);
        assert_eq!(Class::of(&m).passive, Some(false));
        let (tr, cfg) = press(20.0, f64::INFINITY, 2.0);
        assert_eq!(
            Class::of(&compute(&tr, &cfg, &[], None)).passive,
            Some(true)
        );
    }

    #[test]
    fn chatter_is_relative_spread_of_the_steady_force() {
        let (mut tr, cfg) = press(300.0, f64::INFINITY, 1.0);
        let quiet = compute(&tr, &cfg, &[], None).contact_chatter.value;
        assert!(quiet < 0.01, "{quiet}");
        // a ±50 % square ripple on the force of the steady window: std/mean = 0.5
        let mean = 9.0;
        for (k, f) in tr.contact_normal_n.iter_mut().enumerate() {
            *f = mean * (1.0 + if k % 2 == 0 { 0.5 } else { -0.5 });
        }
        let m = compute(&tr, &cfg, &[], None);
        assert!(
            (m.contact_chatter.value - 0.5).abs() < 1e-3,
            "{:?}",
            m.contact_chatter
        );
        assert!(!Class::of(&m).stable);
        // no steady window: NaN with a reason
        let short = Trace {
            contact_normal_n: vec![1.0; 50],
            t_s: (0..50).map(|k| k as f64 * 1e-3).collect(),
            ..Trace::default()
        };
        let m = compute(&short, &cfg, &[], None);
        assert!(m.contact_chatter.value.is_nan());
        assert!(m
            .contact_chatter
            .reason
            .as_deref()
            .unwrap()
            .contains("steady"));
    }
}
