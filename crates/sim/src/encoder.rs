//! Joint encoders: what a real arm's drives report of the joint positions and
//! velocities, per joint, at every control tick.
//!
//! # Signal pipeline of [`Encoders`]
//! Per joint `i` and reading `k` (one per control tick, at time `t_k`), from
//! the true state of the encoder's shaft (the joint for a rigid joint, the
//! motor reflected through the gear for an elastic one, [`crate::elastic`]),
//! angle `x(t)` (rad at the joint) and speed `ẋ(t)` (rad/s), in this order:
//!
//! 1. **Sample-time jitter** (optional): the reading is of the state at
//!    `t_k + δ_k`, `δ_k = σ_t·clamp(n₁, −3, 3)` ([`JITTER_CLIP_SIGMAS`]), `n₁`
//!    a standard normal, taken to first order: `x = x(t_k) + ẋ(t_k)·δ_k`. The
//!    neglected term is `½ẍδ²`: 4.5·10⁻¹⁰ rad at `ẍ` = 100 rad/s² and
//!    `|δ| = 3 µs`, three orders below the step of a 2¹⁸-count encoder behind a
//!    100:1 gear (2.4·10⁻⁷ rad). The clipped normal's standard deviation is
//!    0.9975·σ_t.
//! 2. **White position noise** (optional): `x += σ_q·n₂`, `n₂` a standard
//!    normal independent of `n₁` (rad at the joint). It acts before the count,
//!    as interpolation noise of the scale does, so a quantised reading stays on
//!    its grid.
//! 3. **Quantisation** (`counts_per_motor_turn > 0`): the count is taken on the
//!    motor side, so one count is `Δ = 2π/(counts_per_motor_turn·gear_ratio)`
//!    rad at the joint. The count is `c = round(x/Δ)` (to the nearest count,
//!    halves away from zero: a counter whose edges sit at `(c + ½)·Δ`, so that
//!    `x = 0` reads count 0 and the error is zero-mean), and the reading is
//!    exactly `c·Δ`.
//! 4. **Velocity** ([`VelocityEstimate`]): with a non-ideal encoder the drive's
//!    estimate from the readings alone, the backward difference
//!    `v_k = (y_k − y_{k−1})/(m·L)` over the `m` whole control periods `L`
//!    since the previous reading (m = 1 in a running loop), optionally
//!    low-passed, `v̄_k = v̄_{k−1} + α·(v_k − v̄_{k−1})`,
//!    `α = 1 − exp(−2π·f_c·L)` (default: no filter). The first reading after a
//!    (re)start ([`Encoders::restart`], [`Encoders::resync`]) has no
//!    predecessor: its velocity is **0** (and the filter starts at 0), as in a
//!    drive that has just started counting. With an ideal encoder the
//!    simulator's velocity is passed on by default.
//!
//! An ideal encoder (no counts, no noise, no jitter: [`EncoderConfig::ideal`])
//! with the true velocity passes the state through bit for bit. A reading is
//! taken once per control period: a second call at the same time (within half
//! a period) returns the held reading of a non-ideal joint without a new draw.
//!
//! Every joint has its own noise stream (xoshiro256++ seeded through
//! SplitMix64 from the encoders' seed, [`crate::rng`]), and every reading of a
//! joint with noise or jitter draws one pair of normals from it whichever of
//! the two is on: the same seed gives the same readings on every platform,
//! whatever the sensor, the controller or the other joints' settings. Nothing
//! allocates after [`Encoders::new`].
//!
//! # What the readings do to a backward-difference acceleration
//! When the reading error `e_k = y_k − x(t_k)` is white with variance `s²`
//! (the arm moves by a step or more per period, or the noise is at least half
//! a step), `s² = Δ²/12 + σ_q² + ẋ²σ_t²` ([`EncoderConfig::white_error_std_rad`]),
//! the velocity estimate's error has RMS `√2·s/L` and the acceleration of a
//! second difference, `(y_k − 2y_{k−1} + y_{k−2})/L²`, has RMS `√6·s/L²`:
//! for quantisation alone `Δ/(√2·L²)`. At an exactly constant speed of `m + f`
//! counts per period (`m` whole, `0 ≤ f < 1`) the error is not white: the
//! count's increment alternates between `m` and `m + 1`, the acceleration is
//! `0` or `±Δ/L²`, and its RMS is `Δ/L²·√(2·min(f, 1 − f))` (from 0 at a whole
//! number of counts per period to `Δ/L²` at a half; its mean over `f` is the
//! white figure). A time-delay controller multiplies that acceleration by its
//! `M̄` into torque. A shaft truly at rest without noise reads one constant
//! count: no error at all.

use crate::rng::{Rng, SplitMix64};

/// The jitter `δ` is clipped to this many standard deviations.
pub const JITTER_CLIP_SIGMAS: f64 = 3.0;

/// The largest clipped jitter (`JITTER_CLIP_SIGMAS·jitter_std_s`) accepted, as
/// a fraction of the control period: a reading stays well inside its tick.
pub const MAX_JITTER_PERIODS: f64 = 0.1;

/// Where a joint's velocity comes from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum VelocityEstimate {
    /// [`VelocityEstimate::True`] for an ideal encoder
    /// ([`EncoderConfig::is_ideal`]), the unfiltered backward difference
    /// otherwise. The default.
    #[default]
    Auto,
    /// The simulator's joint velocity (of the encoder's shaft), rad/s. Only an
    /// ideal encoder may use it ([`EncoderConfig::validate`]).
    True,
    /// The backward difference of successive readings over the control
    /// period, rad/s, optionally low-passed.
    Difference {
        /// Cut-off of the first-order low-pass of the difference, Hz (`None`:
        /// no filter).
        lowpass_cutoff_hz: Option<f64>,
    },
}

/// The settings of one joint's encoder ([module documentation](self) for the
/// pipeline). [`Default`] is [`EncoderConfig::ideal`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderConfig {
    /// Encoder counts per motor turn (after any interpolation); 0: no
    /// quantisation.
    pub counts_per_motor_turn: u64,
    /// Gear ratio between the motor and the joint (motor turns per joint turn),
    /// > 0; only the step uses it.
    pub gear_ratio: f64,
    /// Standard deviation of the white position noise, rad at the joint, ≥ 0.
    pub noise_std_rad: f64,
    /// Standard deviation of the sample-time jitter, s, ≥ 0; clipped at
    /// [`JITTER_CLIP_SIGMAS`], the bound at most [`MAX_JITTER_PERIODS`] of the
    /// control period.
    pub jitter_std_s: f64,
    /// Where the velocity comes from.
    pub velocity: VelocityEstimate,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self::ideal()
    }
}

/// A setting of an [`EncoderConfig`] out of its valid range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct EncoderConfigError {
    /// The field, with the joint index (from 0) where the settings are per
    /// joint, e.g. `gear_ratio[3]`.
    pub field: String,
    /// What is wrong, with the offending value.
    pub message: String,
}

impl EncoderConfigError {
    fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error on joint `i` (`gear_ratio` becomes `gear_ratio[i]`).
    fn on_joint(self, i: usize) -> Self {
        Self {
            field: format!("{}[{i}]", self.field),
            message: format!("joint {}: {}", i + 1, self.message),
        }
    }
}

impl EncoderConfig {
    /// The ideal encoder: no quantisation, noise or jitter, the true velocity
    /// (gear ratio 1, unused). This is [`Default`].
    #[must_use]
    pub fn ideal() -> Self {
        EncoderConfig {
            counts_per_motor_turn: 0,
            gear_ratio: 1.0,
            noise_std_rad: 0.0,
            jitter_std_s: 0.0,
            velocity: VelocityEstimate::Auto,
        }
    }

    /// A quantising encoder of `counts_per_motor_turn` counts behind a gear of
    /// `gear_ratio`, without noise or jitter, velocity by backward difference.
    #[must_use]
    pub fn quantised(counts_per_motor_turn: u64, gear_ratio: f64) -> Self {
        EncoderConfig {
            counts_per_motor_turn,
            gear_ratio,
            ..Self::ideal()
        }
    }

    /// Whether the encoder reads the true position: no counts, no noise, no
    /// jitter.
    #[must_use]
    pub fn is_ideal(&self) -> bool {
        self.counts_per_motor_turn == 0 && self.noise_std_rad == 0.0 && self.jitter_std_s == 0.0
    }

    /// One count at the joint, `2π/(counts_per_motor_turn·gear_ratio)` rad
    /// (`None` without quantisation).
    #[must_use]
    pub fn step_rad(&self) -> Option<f64> {
        (self.counts_per_motor_turn > 0)
            .then(|| std::f64::consts::TAU / (self.counts_per_motor_turn as f64 * self.gear_ratio))
    }

    /// Whether the velocity is the simulator's ([`VelocityEstimate::Auto`]
    /// resolved).
    #[must_use]
    pub fn passes_true_velocity(&self) -> bool {
        match self.velocity {
            VelocityEstimate::Auto => self.is_ideal(),
            VelocityEstimate::True => true,
            VelocityEstimate::Difference { .. } => false,
        }
    }

    /// The cut-off of the velocity low-pass, Hz, if any.
    #[must_use]
    pub fn lowpass_cutoff_hz(&self) -> Option<f64> {
        match self.velocity {
            VelocityEstimate::Difference { lowpass_cutoff_hz } => lowpass_cutoff_hz,
            _ => None,
        }
    }

    /// Standard deviation of the reading's error, rad, under the white-error
    /// model of the [module documentation](self): `√(Δ²/12 + σ_q² + ẋ²σ_t²)`
    /// at the shaft speed `speed_rad_s` (rad/s). Valid when the quantisation
    /// error is white (a step or more of motion per period, or noise of half a
    /// step or more); a shaft at rest without noise has no error. The jitter
    /// term uses σ_t itself (the clipping at 3σ lowers it by 0.25 %).
    #[must_use]
    pub fn white_error_std_rad(&self, speed_rad_s: f64) -> f64 {
        let q = self.step_rad().map_or(0.0, |d| d * d / 12.0);
        let j = speed_rad_s * self.jitter_std_s;
        (q + self.noise_std_rad * self.noise_std_rad + j * j).sqrt()
    }

    /// Checks every setting: `gear_ratio` finite and > 0, `noise_std_rad` and
    /// `jitter_std_s` finite and ≥ 0, a low-pass cut-off finite and > 0, and
    /// [`VelocityEstimate::True`] only on an ideal encoder (the controller may
    /// not see the simulator's velocity through a real encoder).
    ///
    /// # Errors
    /// The first offending setting, named by its field.
    pub fn validate(&self) -> Result<(), EncoderConfigError> {
        if !(self.gear_ratio.is_finite() && self.gear_ratio > 0.0) {
            return Err(EncoderConfigError::new(
                "gear_ratio",
                format!("must be finite and > 0, got {:?}", self.gear_ratio),
            ));
        }
        for (field, v) in [
            ("noise_std_rad", self.noise_std_rad),
            ("jitter_std_s", self.jitter_std_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EncoderConfigError::new(
                    field,
                    format!("must be finite and >= 0, got {v:?}"),
                ));
            }
        }
        match self.velocity {
            VelocityEstimate::True if !self.is_ideal() => {
                return Err(EncoderConfigError::new(
                    "velocity",
                    "the true velocity needs an ideal encoder (no counts, noise or jitter); \
                     a real drive differences its readings",
                ));
            }
            VelocityEstimate::Difference {
                lowpass_cutoff_hz: Some(fc),
            } if !(fc.is_finite() && fc > 0.0) => {
                return Err(EncoderConfigError::new(
                    "lowpass_cutoff_hz",
                    format!("must be finite and > 0, got {fc:?}"),
                ));
            }
            _ => {}
        }
        Ok(())
    }
}

/// One reading of every joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderReading<const N: usize> {
    /// Time of the reading (the control tick), s.
    pub t_s: f64,
    /// Joint positions as read, rad at the joint.
    pub q_rad: [f64; N],
    /// Joint velocities (the drive's estimate, or the true ones where
    /// [`EncoderConfig::passes_true_velocity`]), rad/s.
    pub qd_rad_s: [f64; N],
    /// The count of a quantising joint (`q_rad = counts·Δ`); 0 for a joint
    /// without quantisation.
    pub counts: [i64; N],
}

/// The encoders of an `N`-joint arm: a deterministic model from the true
/// joint (or motor) state to the readings (pipeline in the [module
/// documentation](self)).
#[derive(Debug, Clone)]
pub struct Encoders<const N: usize> {
    configs: [EncoderConfig; N],
    /// Δ per joint, rad (0: no quantisation).
    step_rad: [f64; N],
    /// Joints whose reading is the true state (ideal, true velocity).
    pass_through: [bool; N],
    /// Joints with noise or jitter (they draw a pair of normals per reading).
    random: [bool; N],
    /// `α` of the velocity low-pass per joint, if any.
    alpha: [Option<f64>; N],
    period_s: f64,
    seed: u64,
    rng: [Rng; N],
    /// Whether `last` holds a reading to difference against.
    primed: bool,
    last: EncoderReading<N>,
}

impl<const N: usize> Encoders<N> {
    /// The encoders of `configs` (one per joint) on a loop of control period
    /// `control_period_s` (s), their noise streams seeded from `seed`.
    ///
    /// # Errors
    /// The first invalid setting ([`EncoderConfig::validate`], the field named
    /// with its joint index), `encoders` if `configs` does not hold `N`
    /// entries, `control_period_s` if the period is not finite and > 0, and
    /// `jitter_std_s[i]` if the clipped jitter exceeds
    /// [`MAX_JITTER_PERIODS`] of the period.
    pub fn new(
        configs: &[EncoderConfig],
        control_period_s: f64,
        seed: u64,
    ) -> Result<Self, EncoderConfigError> {
        let configs: [EncoderConfig; N] = configs.try_into().map_err(|_| {
            EncoderConfigError::new(
                "encoders",
                format!("{} encoders for {N} joints", configs.len()),
            )
        })?;
        if !(control_period_s.is_finite() && control_period_s > 0.0) {
            return Err(EncoderConfigError::new(
                "control_period_s",
                format!("must be finite and > 0, got {control_period_s:?}"),
            ));
        }
        for (i, c) in configs.iter().enumerate() {
            c.validate().map_err(|e| e.on_joint(i))?;
            let bound = JITTER_CLIP_SIGMAS * c.jitter_std_s;
            if bound > MAX_JITTER_PERIODS * control_period_s {
                return Err(EncoderConfigError::new(
                    "jitter_std_s",
                    format!(
                        "{JITTER_CLIP_SIGMAS}·σ = {bound:?} s must be at most \
                         {MAX_JITTER_PERIODS} of the control period {control_period_s:?} s"
                    ),
                )
                .on_joint(i));
            }
        }
        let alpha = configs.map(|c| {
            c.lowpass_cutoff_hz()
                .map(|fc| -(-std::f64::consts::TAU * fc * control_period_s).exp_m1())
        });
        let mut e = Encoders {
            configs,
            step_rad: configs.map(|c| c.step_rad().unwrap_or(0.0)),
            pass_through: configs.map(|c| c.is_ideal() && c.passes_true_velocity()),
            random: configs.map(|c| c.noise_std_rad > 0.0 || c.jitter_std_s > 0.0),
            alpha,
            period_s: control_period_s,
            seed,
            rng: std::array::from_fn(|_| Rng::new(0)),
            primed: false,
            last: EncoderReading {
                t_s: 0.0,
                q_rad: [0.0; N],
                qd_rad_s: [0.0; N],
                counts: [0; N],
            },
        };
        e.restart();
        Ok(e)
    }

    /// The settings, per joint.
    #[must_use]
    pub fn configs(&self) -> &[EncoderConfig; N] {
        &self.configs
    }

    /// One count at the joint per joint, rad (`None`: no quantisation).
    #[must_use]
    pub fn step_rad(&self) -> [Option<f64>; N] {
        self.step_rad.map(|s| (s > 0.0).then_some(s))
    }

    /// The control period the velocity is differenced over, s.
    #[must_use]
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The seed of the noise streams.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The last reading (before the first: zeros at t = 0).
    #[must_use]
    pub fn last(&self) -> &EncoderReading<N> {
        &self.last
    }

    /// Power-on: the noise streams restart from the seed (a restarted encoder
    /// repeats its readings exactly) and the next reading starts a new
    /// velocity estimate ([`Encoders::resync`]).
    pub fn restart(&mut self) {
        let mut sm = SplitMix64(self.seed);
        for r in &mut self.rng {
            *r = Rng::new(sm.next_u64());
        }
        self.resync();
    }

    /// Forgets the previous reading (the shaft was moved by other means than
    /// time: a new state was set): the next reading's velocity is 0 and a
    /// low-pass starts from 0. The noise streams continue.
    pub fn resync(&mut self) {
        self.primed = false;
    }

    /// Reads the shaft state at time `t_s` (s): angles `x_rad` (rad at the
    /// joint) and speeds `xd_rad_s` (rad/s), the true ones; returns the
    /// reading the controller may see.
    pub fn read(&mut self, t_s: f64, x_rad: &[f64; N], xd_rad_s: &[f64; N]) -> EncoderReading<N> {
        let since = t_s - self.last.t_s;
        if self.primed && since.abs() < 0.5 * self.period_s {
            // the same tick: the held reading (ideal joints pass the state on)
            for i in (0..N).filter(|&i| self.pass_through[i]) {
                self.last.q_rad[i] = x_rad[i];
                self.last.qd_rad_s[i] = xd_rad_s[i];
            }
            return self.last;
        }
        // a clock that ran backwards (a reset) starts a new estimate
        let primed = self.primed && since > 0.0;
        let dt = (since / self.period_s).round().max(1.0) * self.period_s;
        let mut out = self.last;
        out.t_s = t_s;
        for i in 0..N {
            if self.pass_through[i] {
                out.q_rad[i] = x_rad[i];
                out.qd_rad_s[i] = xd_rad_s[i];
                continue;
            }
            let c = &self.configs[i];
            let mut x = x_rad[i];
            if self.random[i] {
                let (a, b) = self.rng[i].normal_pair();
                if c.jitter_std_s > 0.0 {
                    let delta = c.jitter_std_s * a.clamp(-JITTER_CLIP_SIGMAS, JITTER_CLIP_SIGMAS);
                    x += xd_rad_s[i] * delta;
                }
                if c.noise_std_rad > 0.0 {
                    x += c.noise_std_rad * b;
                }
            }
            let step = self.step_rad[i];
            if step > 0.0 {
                let count = (x / step).round();
                out.counts[i] = count as i64;
                x = count * step;
            }
            out.q_rad[i] = x;
            out.qd_rad_s[i] = if c.passes_true_velocity() {
                xd_rad_s[i]
            } else if primed {
                let v = (x - self.last.q_rad[i]) / dt;
                match self.alpha[i] {
                    Some(a) => self.last.qd_rad_s[i] + a * (v - self.last.qd_rad_s[i]),
                    None => v,
                }
            } else {
                0.0
            };
        }
        self.last = out;
        self.primed = true;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: f64 = 1e-3;

    #[test]
    fn ideal_passes_the_state_bit_for_bit() {
        let mut e = Encoders::<3>::new(&[EncoderConfig::ideal(); 3], L, 1).unwrap();
        for k in 0..100 {
            let x = [k as f64 * 0.123_456_789, -1e-300, f64::MIN_POSITIVE];
            let v = [1.0 / 3.0, -7.7, 1e300];
            let r = e.read(k as f64 * L, &x, &v);
            assert_eq!(r.q_rad.map(f64::to_bits), x.map(f64::to_bits));
            assert_eq!(r.qd_rad_s.map(f64::to_bits), v.map(f64::to_bits));
        }
        assert_eq!(EncoderConfig::default(), EncoderConfig::ideal());
    }

    #[test]
    fn rounds_to_the_nearest_count_and_differences_the_readings() {
        let c = EncoderConfig::quantised(1000, 2.0);
        let d = std::f64::consts::TAU / 2000.0;
        assert_eq!(c.step_rad(), Some(d));
        let mut e = Encoders::<1>::new(&[c], L, 0).unwrap();
        let r = e.read(0.0, &[0.49 * d], &[5.0]);
        assert_eq!((r.counts[0], r.q_rad[0], r.qd_rad_s[0]), (0, 0.0, 0.0));
        let r = e.read(L, &[2.51 * d], &[5.0]);
        assert_eq!((r.counts[0], r.q_rad[0]), (3, 3.0 * d));
        assert_eq!(r.qd_rad_s[0], 3.0 * d / L);
        let r = e.read(2.0 * L, &[-1.5 * d], &[5.0]);
        assert_eq!(r.counts[0], -2, "halves away from zero");
        // a repeated call in the same tick holds the reading
        let again = e.read(2.0 * L + 1e-9, &[100.0 * d], &[0.0]);
        assert_eq!(again, r);
        // two periods since the last reading: the difference over both
        let r = e.read(4.0 * L, &[0.0], &[0.0]);
        assert_eq!(r.qd_rad_s[0], 2.0 * d / (2.0 * L));
        e.resync();
        assert_eq!(e.read(5.0 * L, &[10.0 * d], &[0.0]).qd_rad_s[0], 0.0);
    }

    #[test]
    fn lowpass_of_a_velocity_step_is_first_order() {
        let fc = 50.0;
        let c = EncoderConfig {
            velocity: VelocityEstimate::Difference {
                lowpass_cutoff_hz: Some(fc),
            },
            ..EncoderConfig::ideal()
        };
        let mut e = Encoders::<1>::new(&[c], L, 0).unwrap();
        let v = 0.2;
        for k in 0..200 {
            let r = e.read(k as f64 * L, &[v * k as f64 * L], &[v]);
            // the difference is v from the second reading on
            let expect = v * (1.0 - (-std::f64::consts::TAU * fc * L * k as f64).exp());
            assert!(
                (r.qd_rad_s[0] - expect).abs() < 1e-12,
                "{k}: {}",
                r.qd_rad_s[0]
            );
        }
    }

    #[test]
    fn validate_names_the_field_and_joint() {
        let bad = |c: EncoderConfig| c.validate().unwrap_err().field;
        let q = EncoderConfig::quantised(262_144, 100.0);
        assert_eq!(
            bad(EncoderConfig {
                gear_ratio: 0.0,
                ..q
            }),
            "gear_ratio"
        );
        assert_eq!(
            bad(EncoderConfig {
                noise_std_rad: -1e-9,
                ..q
            }),
            "noise_std_rad"
        );
        assert_eq!(
            bad(EncoderConfig {
                jitter_std_s: f64::NAN,
                ..q
            }),
            "jitter_std_s"
        );
        assert_eq!(
            bad(EncoderConfig {
                velocity: VelocityEstimate::True,
                ..q
            }),
            "velocity"
        );
        assert_eq!(
            bad(EncoderConfig {
                velocity: VelocityEstimate::Difference {
                    lowpass_cutoff_hz: Some(0.0)
                },
                ..q
            }),
            "lowpass_cutoff_hz"
        );
        let mut set = [q; 3];
        set[2].gear_ratio = -80.0;
        let e = Encoders::<3>::new(&set, L, 0).unwrap_err();
        assert_eq!(e.field, "gear_ratio[2]");
        assert!(e.to_string().starts_with("gear_ratio[2]: joint 3: "), "{e}");
        let e = Encoders::<3>::new(&[q; 2], L, 0).unwrap_err();
        assert_eq!(e.field, "encoders");
        set[2].gear_ratio = 80.0;
        set[1].jitter_std_s = 40e-6; // 3σ = 120 µs > 100 µs
        assert_eq!(
            Encoders::<3>::new(&set, L, 0).unwrap_err().field,
            "jitter_std_s[1]"
        );
        set[1].jitter_std_s = 30e-6;
        Encoders::<3>::new(&set, L, 0).unwrap();
        assert_eq!(
            Encoders::<3>::new(&set, 0.0, 0).unwrap_err().field,
            "control_period_s"
        );
        // an ideal encoder may pass the true velocity, or difference
        EncoderConfig {
            velocity: VelocityEstimate::True,
            ..EncoderConfig::ideal()
        }
        .validate()
        .unwrap();
    }
}
