//! The joint encoders ([`implab_sim::encoder`]) checked from recorded
//! readings, as the AFT200 is in `ft_signal.rs`: the quantisation step, the
//! noise and jitter statistics, the backward-difference velocity, determinism,
//! the motor side of elastic joints, and the ideal encoder's bit-identical
//! pass-through, on the M1013 (262 144 counts per motor turn, gear ratios 100,
//! 100, 100, 80, 80, 80: the M1013 fact sheet §5) and on the bare model.

use std::f64::consts::TAU;
use std::sync::Arc;

use implab_mujoco::Model;
use implab_sim::{
    Aft200Config, EncoderConfig, Encoders, EnvKind, EnvSpec, Observation, Plant, Scene,
    SurfaceParams, TablePose, TableSpec, VelocityEstimate,
};
use nalgebra::Vector3;

mod common;

/// The M1013's joints.
const NJ: usize = 6;

/// Control period, s.
const L: f64 = 1e-3;

/// The M1013's encoder counts per motor turn.
const COUNTS: u64 = 262_144;

/// The M1013's gear ratios.
const GEARS: [f64; NJ] = [100.0, 100.0, 100.0, 80.0, 80.0, 80.0];

fn m1013_encoders() -> [EncoderConfig; NJ] {
    GEARS.map(|g| EncoderConfig::quantised(COUNTS, g))
}

/// One count at the joint behind gear `g`, rad.
fn step(g: f64) -> f64 {
    TAU / (COUNTS as f64 * g)
}

/// The M1013 over a table far below the tool (free motion), with elastic
/// joints (the description's drive stiffness, 100 N·m·s/rad structural
/// damping) or rigid ones.
fn plant(elastic: bool, sensor: Aft200Config) -> Plant<NJ> {
    let mut model = Model::from_xml(common::m1013_dir().join("scene_table.xml")).unwrap();
    let scene = Scene::resolve(&model, &common::m1013_names(), EnvKind::Table).unwrap();
    let spec = EnvSpec::Table(TableSpec {
        table: TablePose {
            position_m: Vector3::new(0.75, 0.0, -0.5),
            rpy_rad: Vector3::zeros(),
        },
        surface: SurfaceParams::default(),
    });
    scene.apply(&mut model, &spec).unwrap();
    let params = elastic.then(|| {
        let k = common::m1013_numbers("world", "joint_stiffness_nm_rad");
        scene
            .make_joints_elastic(&mut model, &k, &[100.0; NJ])
            .unwrap()
    });
    let mut p = Plant::new(Arc::new(model), scene, spec, L, sensor).unwrap();
    if let Some(e) = params {
        p.set_joint_elasticity(e).unwrap();
    }
    p
}

/// Runs `ticks` control ticks of the description's joint PD on the
/// observation (plus the simulator's gravity torque, ground truth a test may
/// use) around the first reading plus `amp_rad·sin(2π·0.5 Hz·t)` on every
/// joint, calling `each` after every observation.
fn drive(
    p: &mut Plant<NJ>,
    ticks: usize,
    amp_rad: f64,
    mut each: impl FnMut(&Plant<NJ>, &Observation<NJ>),
) {
    let kp = common::m1013_numbers("joint", "kp_nm_rad");
    let kd = common::m1013_numbers("joint", "kd_nm_s_rad");
    let mut obs = p.observe();
    let q0 = obs.q_rad;
    for _ in 0..ticks {
        each(p, &obs);
        let s = amp_rad * (TAU * 0.5 * obs.t_s).sin();
        let bias = p.data().qfrc_bias();
        let tau: [f64; NJ] = std::array::from_fn(|i| {
            bias[p.scene().dof_adr[i]] + kp[i] * (q0[i] + s - obs.q_rad[i])
                - kd[i] * obs.qd_rad_s[i]
        });
        p.actuate(&tau).unwrap();
        obs = p.observe();
    }
}

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

fn lag1(xs: &[f64]) -> f64 {
    let (m, s) = mean_std(xs);
    xs.windows(2).map(|p| (p[0] - m) * (p[1] - m)).sum::<f64>() / ((xs.len() - 2) as f64 * s * s)
}

fn bits(o: &Observation<NJ>) -> Vec<u64> {
    o.q_rad
        .iter()
        .chain(&o.qd_rad_s)
        .chain(o.ft.wrench.iter())
        .chain(std::iter::once(&o.t_s))
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn ideal_encoders_observe_exactly_what_the_plant_without_them_does() {
    for elastic in [false, true] {
        let mut old = plant(elastic, Aft200Config::default());
        let mut new = plant(elastic, Aft200Config::default());
        new.set_encoders(&[EncoderConfig::ideal(); NJ], 99).unwrap();
        let mut trace_old = Vec::new();
        drive(&mut old, 1500, 0.05, |p, o| {
            // the old path: the true state of the encoder's shaft
            let (q, qd) = match p.motor_state() {
                Some(m) => m,
                None => p.joint_state(),
            };
            assert_eq!(o.q_rad.map(f64::to_bits), q.map(f64::to_bits));
            assert_eq!(o.qd_rad_s.map(f64::to_bits), qd.map(f64::to_bits));
            trace_old.push(bits(o));
        });
        let mut trace_new = Vec::new();
        drive(&mut new, 1500, 0.05, |_, o| trace_new.push(bits(o)));
        assert_eq!(trace_old, trace_new, "elastic: {elastic}");
        assert_eq!(
            old.joint_state().0.map(f64::to_bits),
            new.joint_state().0.map(f64::to_bits)
        );
        // the arm moved: the comparison was not of a still state
        let (first, last) = (&trace_old[0], &trace_old[trace_old.len() - 1]);
        assert!(f64::from_bits(first[0]) != f64::from_bits(last[0]));
    }
}

#[test]
fn m1013_readings_are_whole_counts_on_every_joint() {
    let mut p = plant(false, Aft200Config::default());
    let noise = 0.3;
    let jitter_s = 1e-6;
    let cfg = m1013_encoders().map(|c| EncoderConfig {
        noise_std_rad: noise * c.step_rad().unwrap(),
        jitter_std_s: jitter_s,
        ..c
    });
    p.set_encoders(&cfg, 11).unwrap();
    let period = p.encoders().unwrap().period_s();
    let mut trace: Vec<([f64; NJ], [f64; NJ], [i64; NJ])> = Vec::new();
    let mut worst_err = [0.0_f64; NJ];
    drive(&mut p, 3000, 0.05, |p, o| {
        let e = p.encoders().unwrap().last();
        let (q_true, qd_true) = p.joint_state();
        for i in 0..NJ {
            let d = step(GEARS[i]);
            let c = (o.q_rad[i] / d).round();
            assert!(
                (o.q_rad[i] - c * d).abs() <= 1e-12 * o.q_rad[i].abs(),
                "joint {i}: {} is not a whole count of {d}",
                o.q_rad[i]
            );
            assert_eq!(c as i64, e.counts[i]);
            assert_eq!(o.q_rad[i], e.counts[i] as f64 * d);
            // within half a count, the noise and the jitter of the truth
            let err = (o.q_rad[i] - q_true[i]).abs();
            let bound = 0.5 * d + 6.0 * noise * d + 3.0 * jitter_s * qd_true[i].abs();
            assert!(err <= bound, "joint {i}: error {err} beyond {bound}");
            worst_err[i] = worst_err[i].max(err / d);
        }
        trace.push((o.q_rad, o.qd_rad_s, e.counts));
    });
    eprintln!("largest reading error per joint, counts: {worst_err:.2?}");
    for (i, &g) in GEARS.iter().enumerate() {
        let d = step(g);
        let mut smallest = i64::MAX;
        for w in trace.windows(2) {
            // the controller's velocity is the difference of its readings
            let v = (w[1].0[i] - w[0].0[i]) / period;
            assert_eq!(w[1].1[i], v, "joint {i}");
            let dc = (w[1].2[i] - w[0].2[i]).abs();
            if dc > 0 {
                smallest = smallest.min(dc);
                let dq = (w[1].0[i] - w[0].0[i]).abs();
                assert!((dq / dc as f64 - d).abs() <= 1e-8 * d, "joint {i}");
            }
        }
        assert_eq!(smallest, 1, "joint {i}: the finest change is one count");
    }
    // the first tick's velocity is 0: no earlier reading
    p.reset();
    assert_eq!(p.observe().qd_rad_s, [0.0; NJ]);
    // a state set at the same instant is read afresh, not held
    let (q, _) = p.joint_state();
    let moved = q.map(|x| x + 0.1);
    p.set_robot_state(&moved, &[0.0; NJ]);
    let o = p.observe();
    for i in 0..NJ {
        assert!(
            (o.q_rad[i] - moved[i]).abs() < 4.0 * step(GEARS[i]),
            "joint {i}"
        );
    }
    assert_eq!(o.qd_rad_s, [0.0; NJ]);
}

#[test]
fn a_slow_ramp_steps_by_one_configured_count() {
    let cfg = m1013_encoders();
    let mut e = Encoders::<NJ>::new(&cfg, L, 1).unwrap();
    let d: [f64; NJ] = GEARS.map(step);
    // about 4.2 ticks per count
    let v: [f64; NJ] = std::array::from_fn(|i| 0.237 * d[i] / L);
    let x0: [f64; NJ] = std::array::from_fn(|i| 0.7 - 0.3 * i as f64);
    let n = 20_000;
    let mut readings = Vec::with_capacity(n);
    let mut err = vec![Vec::new(); NJ];
    for k in 0..n {
        let t = k as f64 * L;
        let x: [f64; NJ] = std::array::from_fn(|i| x0[i] + v[i] * t);
        let r = e.read(t, &x, &v);
        for (i, e) in err.iter_mut().enumerate() {
            e.push((r.q_rad[i] - x[i]) / d[i]);
        }
        readings.push(r);
    }
    for i in 0..NJ {
        let mut changes = 0;
        for w in readings.windows(2) {
            let dc = w[1].counts[i] - w[0].counts[i];
            assert!(dc == 0 || dc == 1, "joint {i}: jumped {dc} counts");
            if dc == 1 {
                changes += 1;
                let dq = w[1].q_rad[i] - w[0].q_rad[i];
                assert!((dq - d[i]).abs() <= 1e-8 * d[i], "joint {i}: step {dq}");
            }
        }
        let expect = v[i] * (n - 1) as f64 * L / d[i];
        assert!((f64::from(changes) - expect).abs() <= 1.0, "joint {i}");
        // the step seen over the whole ramp
        let (first, last) = (&readings[0], &readings[n - 1]);
        let seen = (last.q_rad[i] - first.q_rad[i]) / f64::from(changes);
        assert!(
            (seen / d[i] - 1.0).abs() < 1e-10,
            "joint {i}: {seen} vs {}",
            d[i]
        );
        // rounding to the nearest count: within half a count, zero-mean
        let worst = err[i].iter().fold(0.0_f64, |a, e| a.max(e.abs()));
        assert!(worst <= 0.5 + 1e-6, "joint {i}: {worst} counts");
        let (mean, std) = mean_std(&err[i]);
        assert!(mean.abs() < 0.01, "joint {i}: mean error {mean} counts");
        // the uniform error of a step: σ = Δ/√12
        assert!((std * 12f64.sqrt() - 1.0).abs() < 0.01, "joint {i}: {std}");
    }
}

#[test]
fn noise_std_and_mean_at_rest_match_the_setting() {
    let n = 20_000;
    let x0: [f64; NJ] = std::array::from_fn(|i| 0.3 + 0.41 * i as f64);
    let d: [f64; NJ] = GEARS.map(step);
    // unquantised: the reading error is the noise itself
    let sigma: [f64; NJ] = std::array::from_fn(|i| (i + 1) as f64 * 1e-7);
    let cfg: [EncoderConfig; NJ] = std::array::from_fn(|i| EncoderConfig {
        noise_std_rad: sigma[i],
        ..EncoderConfig::ideal()
    });
    // quantised with half a count of noise: σ² + Δ²/12 (Sheppard)
    let dithered = m1013_encoders().map(|c| EncoderConfig {
        noise_std_rad: 0.5 * c.step_rad().unwrap(),
        ..c
    });
    for (name, cfg, expect) in [
        ("unquantised", cfg, sigma),
        (
            "quantised",
            dithered,
            std::array::from_fn(|i| d[i] * (0.25_f64 + 1.0 / 12.0).sqrt()),
        ),
    ] {
        let mut e = Encoders::<NJ>::new(&cfg, L, 2024).unwrap();
        let mut err = vec![Vec::new(); NJ];
        for k in 0..n {
            let r = e.read(k as f64 * L, &x0, &[0.0; NJ]);
            for (i, e) in err.iter_mut().enumerate() {
                e.push(r.q_rad[i] - x0[i]);
            }
        }
        for i in 0..NJ {
            let (mean, std) = mean_std(&err[i]);
            eprintln!(
                "{name} joint {i}: σ {std:.4e} (expected {:.4e}), mean {mean:+.2e}",
                expect[i]
            );
            // the standard error of σ is σ/√(2n) = 0.5 %
            assert!((std / expect[i] - 1.0).abs() < 0.03, "{name} joint {i}");
            assert!(
                mean.abs() < 5.0 * expect[i] / (n as f64).sqrt(),
                "{name} joint {i}: mean {mean}"
            );
            assert!(lag1(&err[i]).abs() < 0.04, "{name} joint {i}: not white");
            assert!(
                (e.configs()[i].white_error_std_rad(0.0) / expect[i] - 1.0).abs() < 1e-12,
                "{name} joint {i}"
            );
        }
        if name == "quantised" {
            // the quantisation shows: the spread is not the noise's alone
            let (_, std) = mean_std(&err[0]);
            assert!(std / (0.5 * d[0]) > 1.1);
        }
    }
}

#[test]
fn noise_on_the_held_m1013_is_the_setting_plus_the_quantisation() {
    // the arm held still by the simulator's gravity torque; one count of noise
    let mut p = plant(false, Aft200Config::default());
    let cfg = m1013_encoders().map(|c| EncoderConfig {
        noise_std_rad: c.step_rad().unwrap(),
        ..c
    });
    p.set_encoders(&cfg, 5).unwrap();
    let n = 10_000;
    let mut err = vec![Vec::new(); NJ];
    let mut obs = p.observe();
    for _ in 0..n {
        let (q, qd) = p.joint_state();
        assert!(qd.iter().all(|v| v.abs() < 1e-6), "the arm moves: {qd:?}");
        for (i, e) in err.iter_mut().enumerate() {
            e.push(obs.q_rad[i] - q[i]);
        }
        let bias = p.data().qfrc_bias();
        let tau: [f64; NJ] = std::array::from_fn(|i| bias[p.scene().dof_adr[i]]);
        p.actuate(&tau).unwrap();
        obs = p.observe();
    }
    for i in 0..NJ {
        let d = step(GEARS[i]);
        let expect = d * (1.0_f64 + 1.0 / 12.0).sqrt();
        let (mean, std) = mean_std(&err[i]);
        assert!((std / expect - 1.0).abs() < 0.04, "joint {i}: σ {std}");
        assert!(mean.abs() < 5.0 * expect / (n as f64).sqrt(), "joint {i}");
    }
}

#[test]
fn jitter_reads_the_state_at_a_shifted_time() {
    let sigma_s = 2e-6;
    let cfg = [EncoderConfig {
        jitter_std_s: sigma_s,
        ..EncoderConfig::ideal()
    }; NJ];
    let v: [f64; NJ] =
        std::array::from_fn(|i| 0.1 * (i + 1) as f64 * if i % 2 == 0 { 1.0 } else { -1.0 });
    let mut e = Encoders::<NJ>::new(&cfg, L, 31).unwrap();
    let n = 20_000;
    let mut delta = vec![Vec::new(); NJ];
    for k in 0..n {
        let t = k as f64 * L;
        let x: [f64; NJ] = std::array::from_fn(|i| 0.2 + v[i] * t);
        let r = e.read(t, &x, &v);
        for (i, dl) in delta.iter_mut().enumerate() {
            dl.push((r.q_rad[i] - x[i]) / v[i]);
        }
    }
    // the std of a standard normal clipped at ±3: √(1 + 16·Q(3) − 6·φ(3))
    let q3 = 1.349_898e-3;
    let phi3 = (-4.5_f64).exp() / TAU.sqrt();
    let clipped = (1.0 + 16.0 * q3 - 6.0 * phi3).sqrt();
    assert!((clipped - 0.9975).abs() < 1e-4);
    for (i, delta) in delta.iter().enumerate() {
        let (mean, std) = mean_std(delta);
        assert!(
            (std / (clipped * sigma_s) - 1.0).abs() < 0.03,
            "joint {i}: δ σ {std}"
        );
        assert!(mean.abs() < 5.0 * sigma_s / (n as f64).sqrt(), "joint {i}");
        assert!(lag1(delta).abs() < 0.04, "joint {i}");
        // clipped at 3σ (rounding of x(t) aside), P(|z| > 3) = 0.27 %: ~54 samples
        let worst = delta.iter().fold(0.0_f64, |a, d| a.max(d.abs()));
        assert!(worst <= 3.0 * sigma_s * (1.0 + 1e-6), "joint {i}: {worst}");
        let at_bound = delta
            .iter()
            .filter(|d| d.abs() > 3.0 * sigma_s * (1.0 - 1e-6))
            .count();
        assert!(
            (20..110).contains(&at_bound),
            "joint {i}: {at_bound} clipped"
        );
    }
    // at rest the jitter changes nothing
    let x = [0.5; NJ];
    for k in 0..100 {
        assert_eq!(e.read((n + k) as f64 * L, &x, &[0.0; NJ]).q_rad, x);
    }
}

#[test]
fn difference_velocity_moves_in_quanta_of_a_count_per_period() {
    let d: [f64; NJ] = GEARS.map(step);
    let x0: [f64; NJ] = std::array::from_fn(|i| -0.9 + 0.37 * i as f64);
    let n = 20_000;
    // at rest with half a count of noise (a dither)
    let cfg = m1013_encoders().map(|c| EncoderConfig {
        noise_std_rad: 0.5 * c.step_rad().unwrap(),
        ..c
    });
    let mut e = Encoders::<NJ>::new(&cfg, L, 77).unwrap();
    let trace: Vec<_> = (0..n)
        .map(|k| e.read(k as f64 * L, &x0, &[0.0; NJ]))
        .collect();
    assert_eq!(trace[0].qd_rad_s, [0.0; NJ], "no earlier reading");
    for i in 0..NJ {
        let r: Vec<f64> = trace.iter().map(|r| r.q_rad[i]).collect();
        let v: Vec<f64> = trace[1..].iter().map(|r| r.qd_rad_s[i]).collect();
        for &vk in &v {
            let m = vk * L / d[i];
            assert!((m - m.round()).abs() < 1e-6, "joint {i}: {m} quanta");
        }
        let (_, s_r) = mean_std(&r);
        let (mv, s_v) = mean_std(&v);
        // white readings: σ_v = √2·σ_r/L, lag-1 correlation −½
        assert!(
            (s_v / (2f64.sqrt() * s_r / L) - 1.0).abs() < 0.04,
            "joint {i}"
        );
        assert!(mv.abs() < 5.0 * s_v / (n as f64).sqrt(), "joint {i}");
        assert!((lag1(&v) + 0.5).abs() < 0.03, "joint {i}: {}", lag1(&v));
        // the TDC-like acceleration of a second difference: √6·σ_r/L²
        let a: Vec<f64> = v.windows(2).map(|w| (w[1] - w[0]) / L).collect();
        let rms = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        let predicted = 6f64.sqrt() * cfg[i].white_error_std_rad(0.0) / (L * L);
        assert!((rms / predicted - 1.0).abs() < 0.04, "joint {i}: {rms}");
        eprintln!(
            "joint {i}: velocity quantum {:.3e} rad/s, σ_v {s_v:.3e} rad/s, \
             acceleration RMS {rms:.3} rad/s² (predicted {predicted:.3})",
            d[i] / L
        );
    }
    // no noise, at rest: no velocity and no acceleration at all
    let mut e = Encoders::<NJ>::new(&m1013_encoders(), L, 0).unwrap();
    for k in 0..1000 {
        assert_eq!(e.read(k as f64 * L, &x0, &[0.0; NJ]).qd_rad_s, [0.0; NJ]);
    }
    // a constant 3.37 counts per period: the estimate is 3 or 4 quanta, its mean the speed
    let v0: [f64; NJ] = std::array::from_fn(|i| 3.37 * d[i] / L);
    let mut e = Encoders::<NJ>::new(&m1013_encoders(), L, 0).unwrap();
    let trace: Vec<_> = (0..n)
        .map(|k| {
            let t = k as f64 * L;
            e.read(t, &std::array::from_fn(|i| x0[i] + v0[i] * t), &v0)
        })
        .collect();
    for i in 0..NJ {
        let v: Vec<f64> = trace[1..].iter().map(|r| r.qd_rad_s[i]).collect();
        let mut seen = [0usize; 2];
        for &vk in &v {
            let m = (vk * L / d[i]).round();
            assert!(m == 3.0 || m == 4.0, "joint {i}: {m} quanta");
            seen[(m - 3.0) as usize] += 1;
        }
        assert!(seen[0] > n / 2 && seen[1] > n / 4, "joint {i}: {seen:?}");
        let (mv, _) = mean_std(&v);
        assert!(
            (mv - v0[i]).abs() <= 1.01 * d[i] / ((n - 1) as f64 * L),
            "joint {i}"
        );
        // the acceleration is 0 or one count per period², its RMS Δ/L²·√(2·0.37)
        let a: Vec<f64> = v.windows(2).map(|w| (w[1] - w[0]) / L).collect();
        let rms = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        let predicted = d[i] / (L * L) * (2.0_f64 * 0.37).sqrt();
        assert!((rms / predicted - 1.0).abs() < 0.01, "joint {i}: {rms}");
    }
}

#[test]
fn same_seed_same_readings_and_seeds_differ() {
    let cfg = m1013_encoders().map(|c| EncoderConfig {
        noise_std_rad: 5.0 * c.step_rad().unwrap(),
        jitter_std_s: 1e-6,
        ..c
    });
    let record = |p: &mut Plant<NJ>| {
        let mut r = Vec::new();
        drive(p, 1000, 0.05, |_, o| r.push(o.q_rad.map(f64::to_bits)));
        r
    };
    let run = |seed: u64, sensor: Aft200Config| {
        let mut p = plant(false, sensor);
        p.set_encoders(&cfg, seed).unwrap();
        let first = record(&mut p);
        p.reset();
        (first, record(&mut p))
    };
    let (a, a_again) = run(7, Aft200Config::default());
    assert_eq!(a, a_again, "a reset repeats the readings");
    // the same readings whatever the force sensor does
    let (b, _) = run(7, Aft200Config::measured().with_seed(3));
    assert_eq!(a, b);
    let (c, _) = run(8, Aft200Config::default());
    let equal = a
        .iter()
        .zip(&c)
        .map(|(x, y)| x.iter().zip(y).filter(|(p, q)| p == q).count())
        .sum::<usize>();
    // two independent readings five counts wide agree ~6 % of the time
    assert!(
        equal < a.len() * NJ * 15 / 100,
        "{equal} of {} readings",
        a.len() * NJ
    );

    // one joint's stream does not depend on another joint's settings, and
    // jitter at rest leaves a joint's noise draws as they were
    let x = [0.1; NJ];
    let mut plain = cfg.map(|c| EncoderConfig {
        jitter_std_s: 0.0,
        ..c
    });
    let mut e1 = Encoders::<NJ>::new(&plain, L, 42).unwrap();
    plain[2].noise_std_rad *= 3.0;
    let mut e2 = Encoders::<NJ>::new(&plain, L, 42).unwrap();
    let mut e3 = Encoders::<NJ>::new(&cfg, L, 42).unwrap();
    for k in 0..2000 {
        let t = k as f64 * L;
        let (r1, r2, r3) = (
            e1.read(t, &x, &[0.0; NJ]),
            e2.read(t, &x, &[0.0; NJ]),
            e3.read(t, &x, &[0.0; NJ]),
        );
        for i in [0, 1, 3, 4, 5] {
            assert_eq!(r1.q_rad[i], r2.q_rad[i], "joint {i}");
        }
        assert_eq!(r1.q_rad, r3.q_rad);
    }
}

#[test]
fn elastic_joints_read_the_quantised_motor_angle() {
    let mut p = plant(true, Aft200Config::default());
    p.set_encoders(&m1013_encoders(), 0).unwrap();
    let period = p.encoders().unwrap().period_s();
    let mut off_link = [0usize; NJ];
    let mut last: Option<[f64; NJ]> = None;
    drive(&mut p, 1500, 0.05, |p, o| {
        let (theta, _) = p.motor_state().unwrap();
        let (q_link, _) = p.joint_state();
        for i in 0..NJ {
            let d = step(GEARS[i]);
            assert_eq!(o.q_rad[i], (theta[i] / d).round() * d, "joint {i}");
            assert!((o.q_rad[i] - theta[i]).abs() <= 0.5 * d * (1.0 + 1e-9));
            if (o.q_rad[i] / d).round() != (q_link[i] / d).round() {
                off_link[i] += 1;
            }
        }
        if let Some(prev) = last {
            for (i, p) in prev.iter().enumerate() {
                assert_eq!(o.qd_rad_s[i], (o.q_rad[i] - p) / period);
            }
        }
        last = Some(o.q_rad);
    });
    // the gravity-loaded shoulder and elbow wind their springs by many counts
    eprintln!("ticks where the motor count is not the link's: {off_link:?}");
    assert!(off_link[1] > 1400 && off_link[2] > 1400, "{off_link:?}");
    // motors moved at the same instant are read afresh
    let (theta, omega) = p.motor_state().unwrap();
    let moved = theta.map(|x| x - 0.02);
    p.set_motor_state(&moved, &omega);
    let o = p.observe();
    for i in 0..NJ {
        assert!((o.q_rad[i] - moved[i]).abs() <= 0.5 * step(GEARS[i]) * (1.0 + 1e-9));
    }
    assert_eq!(o.qd_rad_s, [0.0; NJ]);
}

#[test]
fn the_plant_refuses_bad_encoders_by_field() {
    let mut p = plant(false, Aft200Config::default());
    let mut cfg = m1013_encoders();
    cfg[4].velocity = VelocityEstimate::True;
    let e = p.set_encoders(&cfg, 0).unwrap_err().to_string();
    assert!(e.contains("velocity[4]"), "{e}");
    let e = p.set_encoders(&cfg[..5], 0).unwrap_err().to_string();
    assert!(e.contains("5 encoders for 6 joints"), "{e}");
    // 3 × 40 µs is beyond a tenth of the 1 ms period
    let mut cfg = m1013_encoders();
    cfg[0].jitter_std_s = 40e-6;
    let e = p.set_encoders(&cfg, 0).unwrap_err().to_string();
    assert!(e.contains("jitter_std_s[0]"), "{e}");
    assert!(p.encoders().is_none());
}
