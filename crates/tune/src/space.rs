//! Each inner loop's free parameters, the box the search moves in, and the
//! scenario keys a point of it sets.
//!
//! Every loop is reduced to a few physical parameters by one rule per loop,
//! all scaled from what the controller knows: `D`, the diagonal of its own
//! joint-space inertia `M̂(q_w)` at the working pose `q_w` (the URDF's links
//! with the `[nominal]` armature; the pose the excitation acts at).
//!
//! | loop | parameters | keys set |
//! |---|---|---|
//! | `tdc`, `tdc_pid` | α, ωn, ζ | M̄ = α·D; K1 = 2ζωn, K2 = ωn² on every task and posture row |
//! | `joint_pid` | ωn, ζ, β | K_p = D·ωn², K_d = 2ζ·D·ωn, K_I = K_p·ωn/β |
//! | `joint_pd` | ωn, ζ | K_p = D·ωn², K_d = 2ζ·D·ωn |
//! | `fuzzy_pd` | ωn, ζ, s | K_p, K_d as `joint_pd`; universes e = s·0.01 rad, ė = s·0.01·ωn rad/s |
//! | `dbic` | ωn, v_s | K1 = 2ωn, K2 = ωn² on the rigid axes and posture rows; the URDF's friction in the model with slip speed v_s (or no friction model: ωn only) |
//!
//! A point of the search is a vector in the unit cube; each coordinate maps
//! to its parameter linearly or logarithmically between stated bounds.

use implab_scenario::InnerLoopKind;

/// One free parameter: its name (with its unit), its bounds and scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Name with its unit, as reports show it (`omega_n_rad_s`).
    pub name: &'static str,
    /// Lower bound, in the parameter's unit.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Logarithmic scale (the bounds are then positive).
    pub log: bool,
}

impl Param {
    /// The parameter's value at the unit coordinate `u` ∈ [0, 1].
    #[must_use]
    pub fn at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }
}

const ALPHA: Param = Param {
    name: "m_bar_scale",
    lo: 0.02,
    hi: 1.5,
    log: true,
};
const OMEGA: Param = Param {
    name: "omega_n_rad_s",
    lo: 5.0,
    hi: 600.0,
    log: true,
};
const ZETA: Param = Param {
    name: "zeta",
    lo: 0.4,
    hi: 2.0,
    log: false,
};
const BETA: Param = Param {
    name: "integral_ratio",
    lo: 2.0,
    hi: 100.0,
    log: true,
};
const FUZZY_SCALE: Param = Param {
    name: "fuzzy_universe_scale",
    lo: 0.1,
    hi: 10.0,
    log: true,
};
const SLIP: Param = Param {
    name: "friction_slip_rad_s",
    lo: 1e-3,
    hi: 0.2,
    log: true,
};

/// The free parameters of a loop (`dbic_friction`: whether DB-IC's model may
/// hold the URDF's friction).
#[must_use]
pub fn params(kind: InnerLoopKind, dbic_friction: bool) -> Vec<Param> {
    match kind {
        InnerLoopKind::Tdc | InnerLoopKind::TdcPid => vec![ALPHA, OMEGA, ZETA],
        InnerLoopKind::JointPid => vec![OMEGA, ZETA, BETA],
        InnerLoopKind::JointPd => vec![OMEGA, ZETA],
        InnerLoopKind::FuzzyPd => vec![OMEGA, ZETA, FUZZY_SCALE],
        InnerLoopKind::Dbic if dbic_friction => vec![OMEGA, SLIP],
        InnerLoopKind::Dbic => vec![OMEGA],
    }
}

/// The parameters' values at a point `u` of the unit cube.
#[must_use]
pub fn values(params: &[Param], u: &[f64]) -> Vec<f64> {
    params.iter().zip(u).map(|(p, &u)| p.at(u)).collect()
}

/// The scenario keys (dotted, as a case sets them) a loop's parameter values
/// `v` set, from the controller's joint-inertia diagonal `d` (kg·m²).
#[must_use]
pub fn keys(kind: InnerLoopKind, v: &[f64], d: &[f64]) -> Vec<(String, toml::Value)> {
    let arr = |x: &[f64]| toml::Value::Array(x.iter().map(|&v| toml::Value::Float(v)).collect());
    let num = toml::Value::Float;
    let by_d = |f: &dyn Fn(f64) -> f64| arr(&d.iter().map(|&m| f(m)).collect::<Vec<_>>());
    let k = |s: &str, v: toml::Value| (s.to_string(), v);
    match kind {
        InnerLoopKind::Tdc | InnerLoopKind::TdcPid => {
            let (alpha, wn, zeta) = (v[0], v[1], v[2]);
            vec![
                k("tdc.m_bar", by_d(&|m| alpha * m)),
                k("tdc.k1", arr(&[2.0 * zeta * wn; 6])),
                k("tdc.k2", arr(&[wn * wn; 6])),
                k("tdc.posture_k1", num(2.0 * zeta * wn)),
                k("tdc.posture_k2", num(wn * wn)),
            ]
        }
        InnerLoopKind::JointPid | InnerLoopKind::JointPd | InnerLoopKind::FuzzyPd => {
            let (wn, zeta) = (v[0], v[1]);
            let mut out = vec![
                k("joint.kp_nm_rad", by_d(&|m| m * wn * wn)),
                k("joint.kd_nm_s_rad", by_d(&|m| 2.0 * zeta * m * wn)),
            ];
            match kind {
                InnerLoopKind::JointPid => {
                    let beta = v[2];
                    out.push(k("joint.ki_nm_rad_s", by_d(&|m| m * wn * wn * wn / beta)));
                }
                InnerLoopKind::FuzzyPd => {
                    let s = v[2];
                    out.push(k("joint.fuzzy_e_range_rad", num(s * 0.01)));
                    out.push(k("joint.fuzzy_ed_range_rad_s", num(s * 0.01 * wn)));
                }
                _ => {}
            }
            out
        }
        InnerLoopKind::Dbic => {
            let wn = v[0];
            let mut out = vec![
                k("dbic.k1", arr(&[2.0 * wn; 6])),
                k("dbic.k2", arr(&[wn * wn; 6])),
                k("dbic.posture_k1", num(2.0 * wn)),
                k("dbic.posture_k2", num(wn * wn)),
            ];
            if let Some(&slip) = v.get(1) {
                out.push(k("nominal.friction", toml::Value::String("urdf".into())));
                out.push(k("nominal.friction_slip_rad_s", num(slip)));
            }
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_cube_maps_onto_the_bounds() {
        for p in [ALPHA, OMEGA, ZETA, BETA, FUZZY_SCALE, SLIP] {
            assert!((p.at(0.0) - p.lo).abs() < 1e-12 * p.lo.abs().max(1.0));
            assert!((p.at(1.0) - p.hi).abs() < 1e-9 * p.hi);
            assert!(p.at(0.5) > p.lo && p.at(0.5) < p.hi);
        }
        // log: the middle is the geometric mean
        assert!((OMEGA.at(0.5) - (OMEGA.lo * OMEGA.hi).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn the_rules_give_the_gains_they_state() {
        let d = [8.0, 10.0];
        let kv = keys(InnerLoopKind::JointPid, &[20.0, 1.0, 10.0], &d);
        let get = |k: &str| kv.iter().find(|(n, _)| n == k).unwrap().1.clone();
        let first = |v: toml::Value| v.as_array().unwrap()[0].as_float().unwrap();
        assert_eq!(first(get("joint.kp_nm_rad")), 8.0 * 400.0);
        assert_eq!(first(get("joint.kd_nm_s_rad")), 2.0 * 8.0 * 20.0);
        assert_eq!(first(get("joint.ki_nm_rad_s")), 8.0 * 400.0 * 20.0 / 10.0);
        let kv = keys(InnerLoopKind::Tdc, &[0.5, 100.0, 1.0], &d);
        let get = |k: &str| kv.iter().find(|(n, _)| n == k).unwrap().1.clone();
        assert_eq!(first(get("tdc.m_bar")), 4.0);
        assert_eq!(first(get("tdc.k2")), 1e4);
        assert_eq!(params(InnerLoopKind::Dbic, false).len(), 1);
        assert!(keys(InnerLoopKind::Dbic, &[40.0], &d)
            .iter()
            .all(|(k, _)| !k.starts_with("nominal")));
    }
}
