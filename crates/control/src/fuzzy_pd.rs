//! Fuzzy self-tuning joint PD, the inner loop of paper 001 (§4.2).
//!
//! Per joint `i`, with `e = q_r − q` and `ė = q̇_r − q̇` (joint reference from
//! the IK of `x_r`, see [`crate::joint`]):
//!
//! ```text
//! ê = clamp(e / E, −1, 1),   ê̇ = clamp(ė / Ė, −1, 1)         (scaling, E in rad, Ė in rad/s)
//! ΔKp = ΔKp_max · FIS_Kp(ê, ê̇),   ΔKd = ΔKd_max · FIS_Kd(ê, ê̇)   (FIS outputs in [−1, 1])
//! Kp = Kp0 + ΔKp,   Kd = Kd0 + ΔKd
//! τ = Kp e + Kd ė  [+ g̃(q)]                                    (eq. 7 with tuned gains)
//! ```
//!
//! Both FIS are [`Fis2`]: seven values per variable, uniform partitions
//! (triangles inside, shoulders at the ends), min/max inference,
//! weighted-average defuzzification (configurable). `ΔKp_max ≤ Kp0` and
//! `ΔKd_max ≤ Kd0` are enforced, so the gains stay ≥ 0: the outputs are
//! bounded, `Kp ∈ [Kp0 − ΔKp_max, Kp0 + ΔKp_max]`.
//!
//! # The rule tables and why
//! The paper states three tuning principles but does not print Tables 1–2;
//! its translated text also lost the gain symbols. Read with the classic
//! fuzzy-PID literature it follows (the wording is that of the standard
//! self-tuning rules), they are:
//! 1. `|e|` large: `Kp` large for a fast response, `Kd` small (a large
//!    derivative action at the start slows the response and kicks).
//! 2. `|e|` medium: `Kp` smaller to limit the overshoot; `Kd` moderate — it
//!    matters most here, so it grows with `|ė|` (a fast approach is braked).
//! 3. `|e|` small: `Kp` large again for stiffness and steady accuracy; `Kd`
//!    "appropriate" to avoid chatter at the equilibrium: larger when `|ė|`
//!    is small, smaller when `|ė|` is large.
//!
//! The rules only speak of magnitudes, so the tables are designed on
//! `(|e|, |ė|)` levels Z (ZO), S (NS/PS), M (NM/PM), B (NB/PB) and mirrored
//! to the signed 7×7 tables (each row/column pair `X`, `−X` identical):
//!
//! ```text
//! ΔKp        |ė|: Z   S   M   B          ΔKd        |ė|: Z   S   M   B
//! |e| B          PB  PB  PB  PM          |e| B          NB  NB  NB  NM
//! |e| M          ZO  NS  NS  NM          |e| M          NS  ZO  PS  PS
//! |e| S          PM  PM  PM  PS          |e| S          PM  PS  ZO  NS
//! |e| Z          PB  PM  PM  PS          |e| Z          PM  PS  ZO  NS
//! ```
//!
//! - ΔKp row B is principle 1 (slightly less when already moving fast: the
//!   error is being removed anyway); row M is principle 2, the reduction
//!   growing with `|ė|` (overshoot risk), none when the joint is slow (`|ė|`
//!   Z: a reduction would only slow it); rows S and Z are principle 3, with
//!   the stiffest gain at rest on target (Z, Z) and less when moving fast.
//! - ΔKd row B is principle 1; row M principle 2 (braking grows with `|ė|`);
//!   rows S and Z principle 3 (large `Kd` at small `|ė|`, small at large `|ė|`).
//!
//! With the uniform partitions, `Kp(e)·e` stays monotone in `e` (so the
//! tuned "spring" has a unique equilibrium under a constant load) if
//! `ΔKp_max ≤ 0.4·Kp0`: between the S peak (PM, +⅔) and the M peak (NS, −⅓)
//! the gain falls by `ΔKp_max` over `⅓` of the universe, so
//! `d(Kp e)/de ≥ Kp0 − ⅓ΔKp_max − ⅔·3ΔKp_max`.
//!
//! The full tables are [`FUZZY_PD_KP_RULES`] and [`FUZZY_PD_KD_RULES`]
//! (rows `e`, columns `ė`, `NB … PB`).

use nalgebra::SVector;

use crate::dynamics::NominalModel;
use crate::error::{check_non_negative, check_positive, ControlError};
use crate::fuzzy::{normalise, Defuzzifier, Fis2, RuleTable, Term};
use crate::joint::{joint_space_loop, DlsIk, IkParams, JointLoopOutput, JointReference};
use crate::task::TaskRows;
use crate::traits::JointMeasurement;

use Term::{NB, NM, NS, PB, PM, PS, ZO};

/// ΔKp rules (rows `e` = `NB … PB`, columns `ė` = `NB … PB`); see the [module docs](self).
pub const FUZZY_PD_KP_RULES: RuleTable = RuleTable::new([
    [PM, PB, PB, PB, PB, PB, PM],
    [NM, NS, NS, ZO, NS, NS, NM],
    [PS, PM, PM, PM, PM, PM, PS],
    [PS, PM, PM, PB, PM, PM, PS],
    [PS, PM, PM, PM, PM, PM, PS],
    [NM, NS, NS, ZO, NS, NS, NM],
    [PM, PB, PB, PB, PB, PB, PM],
]);

/// ΔKd rules (rows `e` = `NB … PB`, columns `ė` = `NB … PB`); see the [module docs](self).
pub const FUZZY_PD_KD_RULES: RuleTable = RuleTable::new([
    [NM, NB, NB, NB, NB, NB, NM],
    [PS, PS, ZO, NS, ZO, PS, PS],
    [NS, ZO, PS, PM, PS, ZO, NS],
    [NS, ZO, PS, PM, PS, ZO, NS],
    [NS, ZO, PS, PM, PS, ZO, NS],
    [PS, PS, ZO, NS, ZO, PS, PS],
    [NM, NB, NB, NB, NB, NB, NM],
]);

/// Parameters of [`FuzzyPd`], per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyPdParams<const N: usize> {
    /// Base proportional gains `Kp0` (N·m/rad; N/m), > 0.
    pub kp0: SVector<f64, N>,
    /// Base derivative gains `Kd0` (N·m·s/rad; N·s/m), > 0.
    pub kd0: SVector<f64, N>,
    /// Half-width `E` of the position-error universe (rad; m), > 0: `ê = e/E`.
    pub e_range: SVector<f64, N>,
    /// Half-width `Ė` of the velocity-error universe (rad/s; m/s), > 0.
    pub ed_range: SVector<f64, N>,
    /// Largest gain change `ΔKp_max` (N·m/rad; N/m), in `[0, Kp0]`.
    pub dkp_max: SVector<f64, N>,
    /// Largest gain change `ΔKd_max` (N·m·s/rad; N·s/m), in `[0, Kd0]`.
    pub dkd_max: SVector<f64, N>,
    /// Defuzzification of both FIS.
    pub defuzzifier: Defuzzifier,
}

impl<const N: usize> FuzzyPdParams<N> {
    /// Parameters with `ΔKp_max = 0.3·Kp0`, `ΔKd_max = 0.5·Kd0` and
    /// weighted-average defuzzification.
    #[must_use]
    pub fn new(
        kp0: SVector<f64, N>,
        kd0: SVector<f64, N>,
        e_range: SVector<f64, N>,
        ed_range: SVector<f64, N>,
    ) -> Self {
        Self {
            kp0,
            kd0,
            e_range,
            ed_range,
            dkp_max: kp0 * 0.3,
            dkd_max: kd0 * 0.5,
            defuzzifier: Defuzzifier::WeightedAverage,
        }
    }

    /// Check the ranges documented on the fields.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first offending entry.
    pub fn validate(&self) -> Result<(), ControlError> {
        for i in 0..N {
            check_positive(format!("kp0[{i}]"), self.kp0[i])?;
            check_positive(format!("kd0[{i}]"), self.kd0[i])?;
            check_positive(format!("e_range[{i}]"), self.e_range[i])?;
            check_positive(format!("ed_range[{i}]"), self.ed_range[i])?;
            check_non_negative(format!("dkp_max[{i}]"), self.dkp_max[i])?;
            check_non_negative(format!("dkd_max[{i}]"), self.dkd_max[i])?;
            if self.dkp_max[i] > self.kp0[i] {
                return Err(ControlError::invalid(
                    format!("dkp_max[{i}]"),
                    self.dkp_max[i],
                    "must be <= kp0 so that Kp stays >= 0",
                ));
            }
            if self.dkd_max[i] > self.kd0[i] {
                return Err(ControlError::invalid(
                    format!("dkd_max[{i}]"),
                    self.dkd_max[i],
                    "must be <= kd0 so that Kd stays >= 0",
                ));
            }
        }
        Ok(())
    }
}

/// Fuzzy self-tuning joint PD (see the [module docs](self)); implements [`InnerLoop`](crate::InnerLoop).
#[derive(Debug, Clone)]
pub struct FuzzyPd<const N: usize> {
    params: FuzzyPdParams<N>,
    fis_kp: Fis2,
    fis_kd: Fis2,
    ik: DlsIk<N>,
    gravity: Option<NominalModel<N>>,
}

impl<const N: usize> FuzzyPd<N> {
    /// Forget the IK warm start.
    pub fn reset(&mut self) {
        self.ik.reset();
    }

    /// A fuzzy PD with the designed tables, IK on task rows `rows`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for invalid parameters or IK settings.
    pub fn new(
        params: FuzzyPdParams<N>,
        rows: impl Into<TaskRows<N>>,
        ik: IkParams,
    ) -> Result<Self, ControlError> {
        Self::with_rules(params, rows, ik, FUZZY_PD_KP_RULES, FUZZY_PD_KD_RULES)
    }

    /// As [`new`](Self::new) with user rule tables for ΔKp and ΔKd.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for invalid parameters or IK settings.
    pub fn with_rules(
        params: FuzzyPdParams<N>,
        rows: impl Into<TaskRows<N>>,
        ik: IkParams,
        kp_rules: RuleTable,
        kd_rules: RuleTable,
    ) -> Result<Self, ControlError> {
        params.validate()?;
        let mut fis_kp = Fis2::new(kp_rules);
        let mut fis_kd = Fis2::new(kd_rules);
        fis_kp.defuzzifier = params.defuzzifier;
        fis_kd.defuzzifier = params.defuzzifier;
        Ok(Self {
            params,
            fis_kp,
            fis_kd,
            ik: DlsIk::new(ik, rows)?,
            gravity: None,
        })
    }

    /// Add gravity compensation `g̃(q)` from a nominal model.
    #[must_use]
    pub fn with_gravity_compensation(mut self, model: NominalModel<N>) -> Self {
        self.gravity = Some(model);
        self
    }

    /// Parameters.
    #[must_use]
    pub fn params(&self) -> &FuzzyPdParams<N> {
        &self.params
    }

    /// The tuned gains `(Kp, Kd)` for joint errors `e` (rad; m) and `ė` (rad/s; m/s).
    #[must_use]
    pub fn gains(
        &self,
        e: &SVector<f64, N>,
        e_dot: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let p = &self.params;
        let (fp, fd) = (&self.fis_kp, &self.fis_kd);
        // both systems fuzzify the same inputs: once, when their partitions agree
        let shared = fp.in1 == fd.in1 && fp.in2 == fd.in2;
        let mut kp = p.kp0;
        let mut kd = p.kd0;
        for i in 0..N {
            let x1 = normalise(e[i], p.e_range[i]);
            let x2 = normalise(e_dot[i], p.ed_range[i]);
            let (a, b) = (fp.in1.active(x1), fp.in2.active(x2));
            kp[i] += p.dkp_max[i] * fp.infer_of(a, b);
            kd[i] += p.dkd_max[i]
                * if shared {
                    fd.infer_of(a, b)
                } else {
                    fd.infer(x1, x2)
                };
        }
        (kp, kd)
    }

    /// The joint law for a joint reference, with the gravity torque `g`
    /// (N·m; N) of the gravity model at `meas.q_rad`, if it has one.
    fn law(
        &mut self,
        meas: &JointMeasurement<N>,
        reference: &JointReference<N>,
        g: Option<&SVector<f64, N>>,
    ) -> JointLoopOutput<N> {
        let e_q = reference.q_rad - meas.q_rad;
        let e_qd = reference.qd_rad_s - meas.qd_rad_s;
        let (kp, kd) = self.gains(&e_q, &e_qd);
        let mut tau = kp.component_mul(&e_q) + kd.component_mul(&e_qd);
        if let Some(g) = g {
            tau += g;
        }
        JointLoopOutput {
            tau_nm: tau,
            e_q,
            e_qd,
            kp,
            kd,
            reference: *reference,
        }
    }
}

joint_space_loop!(FuzzyPd, "fuzzy_pd");

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector1;

    #[test]
    fn tables_are_magnitude_symmetric() {
        for t in [FUZZY_PD_KP_RULES, FUZZY_PD_KD_RULES] {
            for i in 0..7 {
                for j in 0..7 {
                    let c = t.table()[i][j];
                    assert_eq!(c, t.table()[6 - i][j]);
                    assert_eq!(c, t.table()[i][6 - j]);
                }
            }
        }
    }

    fn one() -> FuzzyPd<1> {
        let p = FuzzyPdParams::new(
            Vector1::new(100.0),
            Vector1::new(10.0),
            Vector1::new(0.1),
            Vector1::new(1.0),
        );
        FuzzyPd::new(p, [0], IkParams::default()).unwrap()
    }

    #[test]
    fn gains_follow_the_principles_by_hand() {
        let f = one();
        let g = |e: f64, ed: f64| f.gains(&Vector1::new(e), &Vector1::new(ed));
        // At rest on target: (ZO, ZO) → ΔKp PB (+30), ΔKd PM (+⅔·5).
        let (kp, kd) = g(0.0, 0.0);
        assert_relative_eq!(kp[0], 130.0, epsilon = 1e-12);
        assert_relative_eq!(kd[0], 10.0 + 5.0 * 2.0 / 3.0, epsilon = 1e-12);
        // Large error, at rest: (PB, ZO) → ΔKp PB, ΔKd NB: Kd = 5.
        let (kp, kd) = g(0.5, 0.0);
        assert_relative_eq!(kp[0], 130.0, epsilon = 1e-12);
        assert_relative_eq!(kd[0], 5.0, epsilon = 1e-12);
        // Medium error (⅔ → PM), fast (ė = −1 → NB): ΔKp NM (−⅔·30), ΔKd PS.
        let (kp, kd) = g(2.0 / 30.0, -1.0);
        assert_relative_eq!(kp[0], 80.0, epsilon = 1e-9);
        assert_relative_eq!(kd[0], 10.0 + 5.0 / 3.0, epsilon = 1e-9);
        // Halfway between ZO and PS in e (ê = 1/6), ė = 0:
        // (ZO,ZO)→PB .5, (PS,ZO)→PM .5 → ΔKp = 30·(1 + ⅔)/2 = 25.
        let (kp, kd) = g(1.0 / 60.0, 0.0);
        assert_relative_eq!(kp[0], 125.0, epsilon = 1e-9);
        // ΔKd: both PM → ⅔·5.
        assert_relative_eq!(kd[0], 10.0 + 5.0 * 2.0 / 3.0, epsilon = 1e-9);
    }

    #[test]
    fn gains_are_bounded_and_spring_is_monotone() {
        let f = one();
        let mut last = f64::NEG_INFINITY;
        for k in -2000..=2000 {
            let e = f64::from(k) * 1e-4; // ±0.2 rad, beyond the universe
            for ed in [-3.0, -0.5, 0.0, 0.2, 3.0] {
                let (kp, kd) = f.gains(&Vector1::new(e), &Vector1::new(ed));
                assert!((70.0..=130.0).contains(&kp[0]) && (5.0..=15.0).contains(&kd[0]));
            }
            let (kp, _) = f.gains(&Vector1::new(e), &Vector1::new(0.0));
            let spring = kp[0] * e;
            assert!(spring >= last, "Kp(e)·e not monotone at e = {e}");
            last = spring;
        }
        let mut bad = *f.params();
        bad.dkp_max[0] = 101.0;
        assert!(FuzzyPd::new(bad, [0], IkParams::default()).is_err());
    }
}
