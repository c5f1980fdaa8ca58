//! Signal-model tests of the emulated AFT200 (issue 4, §3 "Checks"): noise
//! statistics, quantisation, latency, sample-and-hold, saturation, drift,
//! re-zeroing, the user low-pass and determinism.

use implab_sim::{Aft200, Aft200Config, Wrench};

/// Control period of the default loop, s.
const DT_S: f64 = 1e-3;

fn t(k: usize) -> f64 {
    k as f64 * DT_S
}

/// A preset with only the noise left on.
fn noise_only(mut c: Aft200Config) -> Aft200Config {
    c.drift_per_min = Wrench::zeros();
    c.bias = Wrench::zeros();
    c
}

/// Runs a 1 kHz loop of `n` ticks on a constant true wrench.
fn run_const(s: &mut Aft200, n: usize, w: &Wrench) -> Vec<Wrench> {
    (0..n).map(|k| s.measure(t(k), w).wrench).collect()
}

fn mean_std(xs: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = xs.clone().count() as f64;
    let mean = xs.clone().sum::<f64>() / n;
    let var = xs.map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn noise_sigma_and_mean_match_per_axis_over_1e5_samples() {
    for (name, cfg) in [
        ("datasheet", Aft200Config::datasheet()),
        ("measured", Aft200Config::measured()),
        (
            "measured, unquantised",
            Aft200Config {
                quant_step: None,
                ..Aft200Config::measured()
            },
        ),
    ] {
        let cfg = noise_only(cfg.with_seed(12_345));
        let sigma = cfg.noise_sigma;
        let mut s = Aft200::new(cfg);
        let n = 100_000;
        let out = run_const(&mut s, n, &Wrench::zeros());
        for i in 0..6 {
            let (mean, std) = mean_std(out.iter().map(|w| w[i]));
            let rel = std / sigma[i] - 1.0;
            eprintln!(
                "{name} axis {i}: σ {std:.5} (set {}), mean {mean:+.5}",
                sigma[i]
            );
            assert!(rel.abs() < 0.05, "{name} axis {i}: σ {std} vs {}", sigma[i]);
            // 5 standard errors of the mean
            assert!(
                mean.abs() < 5.0 * sigma[i] / (n as f64).sqrt(),
                "{name} axis {i}: mean {mean}"
            );
        }
        // white and independent across axes
        let (m0, s0) = mean_std(out.iter().map(|w| w[2]));
        let lag1 = out
            .windows(2)
            .map(|p| (p[0][2] - m0) * (p[1][2] - m0))
            .sum::<f64>()
            / ((n - 2) as f64 * s0 * s0);
        assert!(lag1.abs() < 0.02, "{name}: lag-1 autocorrelation {lag1}");
        for (a, b) in [(0, 1), (2, 3), (1, 5)] {
            let (ma, sa) = mean_std(out.iter().map(|w| w[a]));
            let (mb, sb) = mean_std(out.iter().map(|w| w[b]));
            let r = out.iter().map(|w| (w[a] - ma) * (w[b] - mb)).sum::<f64>()
                / ((n - 1) as f64 * sa * sb);
            assert!(r.abs() < 0.02, "{name}: axes {a}, {b} correlate {r}");
        }
    }
}

#[test]
fn outputs_are_exact_multiples_of_the_quantisation_step() {
    for step in [Aft200Config::can_step(), Aft200Config::stated_resolution()] {
        let cfg = Aft200Config {
            quant_step: Some(step),
            ..Aft200Config::measured().with_seed(3)
        };
        let mut s = Aft200::new(cfg);
        let w = Wrench::new(1.234_567, -7.654_321, 12.345, 0.123_45, -0.543_21, 0.011);
        for k in 0..20_000 {
            let y = s.measure(t(k), &w).wrench;
            for i in 0..6 {
                let m = (y[i] / step[i]).round();
                assert_eq!(y[i], m * step[i], "axis {i}: {} not on the grid", y[i]);
            }
        }
    }
    // rounding to the nearest level, noise off
    let mut s = Aft200::new(Aft200Config {
        quant_step: Some(Aft200Config::stated_resolution()),
        ..Aft200Config::ideal()
    });
    let y = s
        .measure(0.0, &Wrench::new(0.2, 0.23, -0.07, 0.008, -0.0224, 0.0))
        .wrench;
    let expect = [0.15, 0.3, -0.0, 0.015, -0.015, 0.0];
    for i in 0..6 {
        assert!((y[i] - expect[i]).abs() < 1e-15, "axis {i}: {}", y[i]);
    }
    let mut s = Aft200::new(Aft200Config {
        quant_step: Some(Aft200Config::can_step()),
        ..Aft200Config::ideal()
    });
    let y = s.measure(0.0, &Wrench::from_element(0.123_4)).wrench;
    assert!((y[0] - 0.12).abs() < 1e-15 && (y[3] - 0.124).abs() < 1e-15);
}

#[test]
fn latency_shifts_a_step_by_exactly_n_samples() {
    for rate_hz in [1000.0, 500.0, 250.0, 100.0] {
        let ticks_per_sample = (1000.0 / rate_hz) as usize;
        for n in [0usize, 1, 3, 7] {
            let mut s = Aft200::new(Aft200Config {
                rate_hz,
                latency_samples: n,
                ..Aft200Config::ideal()
            });
            let step_sample = 5;
            let step_tick = step_sample * ticks_per_sample;
            let first_tick_seen = (0..200)
                .map(|k| {
                    let v = if k >= step_tick { 1.0 } else { 0.0 };
                    s.measure(t(k), &Wrench::from_element(v)).wrench[0]
                })
                .position(|y| y == 1.0)
                .expect("the step shows");
            assert_eq!(
                first_tick_seen,
                (step_sample + n) * ticks_per_sample,
                "{rate_hz} Hz, {n} samples"
            );
        }
    }
}

#[test]
fn output_is_sampled_and_held_at_the_output_rate() {
    // a ramp w(t) = t: the output is the ramp at the newest sample instant
    for rate_hz in [100.0, 200.0, 250.0, 300.0, 500.0, 1000.0] {
        let mut s = Aft200::new(Aft200Config {
            rate_hz,
            ..Aft200Config::ideal()
        });
        let mut changes = 0;
        let mut last = f64::NAN;
        for k in 0..1000 {
            let y = s.measure(t(k), &Wrench::from_element(t(k))).wrench[0];
            let newest = (t(k) * rate_hz + 1e-6).floor() / rate_hz;
            assert!(
                (y - newest).abs() < 1e-12,
                "{rate_hz} Hz at {} s: {y} vs {newest}",
                t(k)
            );
            if y != last {
                changes += 1;
                last = y;
            }
        }
        assert_eq!(
            changes, rate_hz as usize,
            "{rate_hz} Hz: one sample per period"
        );
    }
}

#[test]
fn the_noise_depends_on_sensor_samples_not_on_calls() {
    // a 250 Hz sensor read at 1 kHz and read every 4 ms gives the same samples
    let cfg = Aft200Config {
        rate_hz: 250.0,
        ..Aft200Config::measured().with_seed(99)
    };
    let (mut fast, mut slow) = (Aft200::new(cfg.clone()), Aft200::new(cfg));
    let w = Wrench::new(3.0, 0.0, -20.0, 0.1, 0.0, 0.0);
    for k in 0..4000 {
        let y = fast.measure(t(k), &w);
        if k % 4 == 0 {
            assert_eq!(slow.measure(t(k), &w), y, "tick {k}");
        }
    }
}

#[test]
fn saturation_clips_to_the_range_and_flags_overload() {
    let cfg = noise_only(Aft200Config {
        noise_sigma: Wrench::zeros(),
        latency_samples: 2,
        ..Aft200Config::datasheet()
    });
    let r = Aft200Config::assumed_rated_range();
    let mut s = Aft200::new(cfg);
    let within = Wrench::new(199.0, -199.0, 150.0, 9.9, -9.9, 0.0);
    let beyond = Wrench::new(250.0, -300.0, 0.0, 12.0, 0.0, -10.5);
    let inputs = [within, within, beyond, within, within, within, within];
    let out: Vec<_> = inputs
        .iter()
        .enumerate()
        .map(|(k, w)| s.measure(t(k), w))
        .collect();
    for (k, o) in out.iter().enumerate() {
        let overloaded = k == 4; // the overloaded sample, two samples late
        assert_eq!(o.overload, overloaded, "tick {k}");
        let expect = if overloaded {
            Wrench::new(r[0], -r[1], 0.0, r[3], 0.0, -r[5])
        } else {
            within
        };
        assert!((o.wrench - expect).amax() < 1e-9, "tick {k}: {}", o.wrench);
    }
    // with noise, the range still bounds every output
    let mut s = Aft200::new(Aft200Config::datasheet().with_seed(5));
    let mut overloads = 0;
    for k in 0..10_000 {
        let o = s.measure(t(k), &Wrench::new(199.5, 0.0, -199.5, 9.98, 0.0, 0.0));
        assert!(o.wrench[0] <= r[0] && o.wrench[2] >= -r[2] && o.wrench[3] <= r[3]);
        if o.overload {
            overloads += 1;
            // a clipped axis sits at the range (quantisation may also round a
            // value just inside the range onto it, without overload)
            assert!(o.wrench[0] == r[0] || o.wrench[2] == -r[2] || o.wrench[3] == r[3]);
        }
    }
    // P(Fx > 200 N or Fz < −200 N or Tx > 10 N·m) ≈ 0.37 per sample here
    assert!((3300..4100).contains(&overloads), "{overloads} overloads");
}

#[test]
fn drift_slope_is_recovered_over_ten_minutes() {
    let cfg = Aft200Config::measured().with_seed(2024);
    let drift = cfg.drift_per_min;
    let mut s = Aft200::new(cfg);
    let n = 600_000; // 10 min at 1 kHz
    let (mut st, mut stt) = (0.0, 0.0);
    let mut sy = [0.0; 3];
    let mut sty = [0.0; 3];
    for k in 0..n {
        let y = s.measure(t(k), &Wrench::zeros()).wrench;
        let tm = t(k) / 60.0;
        st += tm;
        stt += tm * tm;
        for i in 0..3 {
            sy[i] += y[i];
            sty[i] += tm * y[i];
        }
    }
    let nf = n as f64;
    for i in 0..3 {
        let slope = (nf * sty[i] - st * sy[i]) / (nf * stt - st * st);
        let intercept = (sy[i] - slope * st) / nf;
        // the standard error of the Fz slope is about 1e-4 N/min
        assert!(
            (slope - drift[i]).abs() < 5e-4,
            "axis {i}: slope {slope} N/min vs {}",
            drift[i]
        );
        assert!(intercept.abs() < 0.01, "axis {i}: intercept {intercept} N");
    }
}

#[test]
fn rezero_reads_zero_then_tracks_changes() {
    // bias and drift, noise off: exact figures
    let mut cfg = noise_only(Aft200Config {
        noise_sigma: Wrench::zeros(),
        ..Aft200Config::measured()
    });
    cfg.bias = Wrench::new(1.5, -0.8, 3.0, 0.05, -0.02, 0.01);
    let bias = cfg.bias;
    cfg.drift_per_min = Wrench::new(0.0, 0.0, -0.6, 0.0, 0.0, 0.0); // −0.01 N/s
    let mut s = Aft200::new(cfg);
    let load = Wrench::new(0.0, 0.0, 10.0, 0.2, 0.0, 0.0);
    let y = s.measure(0.0, &load).wrench;
    assert!((y - (load + bias)).amax() < 0.006, "power-on: {y}");
    let mut k = 0;
    while k < 1000 {
        s.measure(t(k), &load);
        k += 1;
    }
    let t_zero = t(k - 1);
    s.rezero(t_zero);
    let y = s.measure(t(k), &load).wrench;
    assert!(y.amax() < 0.011, "right after rezero: {y}");
    // one more second: the drift (−0.6 N/min) shows, and a load change
    let load2 = load + Wrench::new(2.0, 0.0, -5.0, 0.0, 0.1, 0.0);
    let k_end = k + 1000;
    let mut y = Wrench::zeros();
    while k <= k_end {
        y = s.measure(t(k), &load2).wrench;
        k += 1;
    }
    let expect = Wrench::new(
        2.0,
        0.0,
        -5.0 - 0.6 * (t(k_end) - t_zero) / 60.0,
        0.0,
        0.1,
        0.0,
    );
    assert!((y - expect).amax() < 0.006, "{y} vs {expect}");

    // with the measured noise the mean after a rezero is ~0
    let mut cfg = Aft200Config::measured().with_seed(8);
    cfg.bias = bias;
    let mut s = Aft200::new(cfg);
    s.measure(0.0, &load);
    s.rezero(0.0);
    let n = 20_000;
    let out: Vec<Wrench> = (1..=n).map(|k| s.measure(t(k), &load).wrench).collect();
    let mean_t_min = (1..=n).map(t).sum::<f64>() / n as f64 / 60.0;
    for i in 0..6 {
        let (mean, _) = mean_std(out.iter().map(|w| w[i]));
        // only the drift since the rezero remains (−0.0033 N on average on Fz)
        let expect = s.config().drift_per_min[i] * mean_t_min;
        let tol = 5.0 * s.config().noise_sigma[i] / (n as f64).sqrt();
        assert!(
            (mean - expect).abs() < tol,
            "axis {i}: mean {mean} vs {expect}"
        );
    }
}

#[test]
fn lowpass_has_the_first_order_step_response_at_the_output_rate() {
    for (rate_hz, fc) in [(1000.0, 10.0), (200.0, 5.0), (500.0, 50.0)] {
        let mut s = Aft200::new(Aft200Config {
            rate_hz,
            lowpass_cutoff_hz: Some(fc),
            ..Aft200Config::ideal()
        });
        let ticks_per_sample = (1000.0 / rate_hz) as usize;
        s.measure(0.0, &Wrench::zeros());
        // the step enters with sample 1 (tick ticks_per_sample)
        for k in 1..2000 {
            let y = s.measure(t(k), &Wrench::from_element(1.0)).wrench[0];
            let samples = (k / ticks_per_sample) as f64; // samples since the step, inclusive
            let expect = 1.0 - (-2.0 * std::f64::consts::PI * fc * samples / rate_hz).exp();
            assert!(
                (y - expect).abs() < 1e-12,
                "{rate_hz} Hz, {fc} Hz, tick {k}: {y} vs {expect}"
            );
        }
    }
}

#[test]
fn same_seed_is_bit_identical_and_seeds_differ() {
    let w = Wrench::new(1.0, -2.0, -15.0, 0.1, 0.2, -0.05);
    let cfg = Aft200Config {
        latency_samples: 2,
        lowpass_cutoff_hz: Some(80.0),
        ..Aft200Config::measured().with_seed(77)
    };
    let mut a = Aft200::new(cfg.clone());
    let mut b = Aft200::new(cfg.clone());
    let mut c = Aft200::new(cfg.clone().with_seed(78));
    let ra = run_const(&mut a, 10_000, &w);
    let rb = run_const(&mut b, 10_000, &w);
    let rc = run_const(&mut c, 10_000, &w);
    let bits = |r: &[Wrench]| {
        r.iter()
            .flat_map(|x| x.iter().map(|v| v.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&ra), bits(&rb));
    let same = ra.iter().zip(&rc).filter(|(x, y)| x == y).count();
    assert!(same < 10, "different seeds gave {same} equal readings");
    // a reset repeats the run; a clone continues the same stream
    a.reset();
    assert_eq!(bits(&run_const(&mut a, 10_000, &w)), bits(&ra));
    let mut d = b.clone();
    assert_eq!(
        bits(&run_const(&mut d, 100, &w)),
        bits(&run_const(&mut b, 100, &w))
    );
    // sensors on different threads agree with the single-threaded run
    let threaded: Vec<Vec<u64>> = (0..4)
        .map(|_| {
            let cfg = cfg.clone();
            std::thread::spawn(move || {
                let mut s = Aft200::new(cfg);
                bits(&run_const(&mut s, 10_000, &w))
            })
        })
        .collect::<Vec<_>>()
        .into_iter()
        .map(|h| h.join().unwrap())
        .collect();
    for r in threaded {
        assert_eq!(r, bits(&ra));
    }
}

#[test]
fn ideal_is_the_default_and_passes_the_truth() {
    assert_eq!(Aft200Config::default(), Aft200Config::ideal());
    let mut s = Aft200::new(Aft200Config::default());
    for k in 0..100 {
        let w = Wrench::new(k as f64, -0.3, 1e-7, 2.0, 0.0, -1e3);
        let o = s.measure(t(k), &w);
        assert_eq!(o.wrench, w);
        assert!(!o.overload);
    }
}
