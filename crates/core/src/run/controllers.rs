//! The controllers of a run: the built-in inner and outer loops a scenario
//! names, and the factories through which a user's own loops take their place.

use implab_control::joint::IkParams;
use implab_control::{
    Chain, DbIc, DbIcParams, FuzzyImpedanceParams, FuzzyImpedanceRegulator, FuzzyPd, FuzzyPdParams,
    ImpedanceOuterLoop, ImpedanceParams, InnerLoop, JointPd, JointPid, JointPidParams,
    NominalModel, OuterLoop, Payload, TaskRows, Tdc, TdcParams, TdcPid,
};
use nalgebra::{SVector, Vector3, Vector6};

use super::dispatch::with_joints;
use super::error::{invalid_key, RunError};
use crate::metrics::LoopNames;
use implab_scenario::registry::RegistryError;
use implab_scenario::{
    FrictionModel, InnerLoopSpec, LoopSettings, OuterLoopSpec, Registry, Role, Scenario,
    SettingsSection, UserLoop,
};

/// Half-width of the fuzzy impedance regulator's position-error universe, m.
const FUZZY_E_RANGE_M: f64 = 0.005;
/// Half-width of its error-rate universe, m/s.
const FUZZY_ED_RANGE_M_S: f64 = 0.05;

/// A per-joint array of a validated scenario (one value per joint, or none:
/// zeros, as for an armature or a gain the chosen loop does not use).
fn per_joint<const N: usize>(v: &[f64]) -> SVector<f64, N> {
    if v.is_empty() {
        SVector::zeros()
    } else {
        SVector::from_column_slice(v)
    }
}

/// The controller's joint-space inertia `M̂(q)` (the URDF's links with the
/// scenario's `[nominal]` armature, mass scale and payload) at the joint
/// positions `q_rad`, as rows (kg·m²; kg for prismatic joints): what a
/// tuning rule may scale M̄ or joint gains from, knowing only what the
/// controller knows.
///
/// # Errors
/// The URDF does not give the chain; `q_rad` is not one value per joint.
pub fn nominal_inertia(sc: &Scenario, q_rad: &[f64]) -> Result<Vec<Vec<f64>>, RunError> {
    fn of<const N: usize>(sc: &Scenario, q_rad: &[f64]) -> Result<Vec<Vec<f64>>, RunError> {
        let rb = &sc.raw.robot;
        let chain = Chain::<N>::from_urdf_file(&sc.urdf_path, &rb.base, &rb.tool_point).map_err(
            |source| RunError::Urdf {
                what: "",
                path: sc.urdf_path.clone(),
                source,
            },
        )?;
        if q_rad.len() != N {
            return Err(RunError::Joints(q_rad.len()));
        }
        let m = nominal_model(sc, &chain)?.mass_matrix(&SVector::from_column_slice(q_rad));
        Ok((0..N)
            .map(|i| (0..N).map(|j| m[(i, j)]).collect())
            .collect())
    }
    with_joints!(sc.raw.robot.n_joints(), of(sc, q_rad))
}

/// The controller's nominal dynamic model from the URDF chain.
pub(crate) fn nominal_model<const N: usize>(
    sc: &Scenario,
    chain: &Chain<N>,
) -> Result<NominalModel<N>, RunError> {
    let n = &sc.raw.nominal;
    let model = NominalModel::from_chain(chain)
        .with_armature(per_joint(&n.armature_kg_m2))?
        .with_mass_scale(n.mass_scale)?
        .with_payload(Payload::point(n.payload_kg, Vector3::zeros()))?;
    Ok(match n.friction {
        FrictionModel::None => model,
        FrictionModel::Urdf => {
            let robot =
                implab_control::read_urdf(&sc.urdf_path).map_err(|source| RunError::Urdf {
                    what: "the joint friction of ",
                    path: sc.urdf_path.clone(),
                    source,
                })?;
            let (viscous, coulomb) = implab_control::urdf_joint_friction(chain, &robot);
            model
                .with_viscous_friction(viscous)?
                .with_coulomb_friction(
                    coulomb,
                    n.friction_slip_rad_s
                        .unwrap_or(implab_control::dynamics::DEFAULT_COULOMB_SLIP),
                )?
        }
    })
}

/// The inner loop a scenario names, behind one interface.
///
/// TDC starts from the nominal model's gravity torque at the start pose (its
/// first time-delay estimate has no past command to use; the controller's own
/// model stands in for it).
fn inner_loop<const N: usize>(
    ctx: &ControllerContext<'_, N>,
) -> Result<Box<dyn InnerLoop<N>>, RunError> {
    let ControllerContext {
        scenario: sc,
        chain,
        task_rows: rows,
        period_s: period,
        q0_rad: q0,
    } = *ctx;
    let spec = sc.raw.inner_loop().map_err(invalid_key(sc))?;
    // per Cartesian axis (x … rz), and for the posture rows → per task row
    let tdc_params = |r: &implab_scenario::TdcSection| {
        TdcParams::new(
            SVector::from_column_slice(&r.m_bar),
            rows.pick(&r.k1, r.posture_k1),
            rows.pick(&r.k2, r.posture_k2),
            period,
        )
    };
    let joint_gains = |j: &implab_scenario::JointSection| {
        (
            per_joint(&j.kp_nm_rad),
            per_joint(&j.ki_nm_rad_s),
            per_joint(&j.kd_nm_s_rad),
        )
    };
    let ik = IkParams::default();
    let tau0 = nominal_model(sc, chain)?.gravity(&q0);
    Ok(match spec {
        InnerLoopSpec::Tdc(r) => Box::new(Tdc::new(tdc_params(r), rows)?.with_initial_torque(tau0)),
        InnerLoopSpec::TdcPid(r) => {
            Box::new(TdcPid::new(tdc_params(r), rows)?.with_initial_torque(tau0))
        }
        InnerLoopSpec::JointPid(j) => {
            let (kp, ki, kd) = joint_gains(j);
            Box::new(
                JointPid::new(JointPidParams::new(kp, ki, kd, period), rows, ik)?
                    .with_gravity_compensation(nominal_model(sc, chain)?),
            )
        }
        InnerLoopSpec::JointPd(j) => {
            let (kp, _, kd) = joint_gains(j);
            Box::new(
                JointPd::new(kp, kd, rows, ik)?
                    .with_gravity_compensation(nominal_model(sc, chain)?),
            )
        }
        InnerLoopSpec::FuzzyPd(j) => {
            let (kp, _, kd) = joint_gains(j);
            Box::new(
                FuzzyPd::new(
                    FuzzyPdParams::new(
                        kp,
                        kd,
                        SVector::repeat(j.fuzzy_e_range_rad),
                        SVector::repeat(j.fuzzy_ed_range_rad_s),
                    ),
                    rows,
                    ik,
                )?
                .with_gravity_compensation(nominal_model(sc, chain)?),
            )
        }
        InnerLoopSpec::User(name) => return Err(not_here(sc, "inner", name).into()),
        InnerLoopSpec::Dbic(imp, gains) => {
            // the target impedance of the scenario on the compliant axes; elsewhere
            // the error dynamics of `[dbic]` (ë + K1 ė + K2 e = F/M)
            let rot = implab_scenario::DBIC_ROT_INERTIA_KG_M2;
            let m = Vector6::new(
                imp.mass_kg[0],
                imp.mass_kg[1],
                imp.mass_kg[2],
                rot,
                rot,
                rot,
            );
            let (mut b, mut k) = ([0.0; 6], [0.0; 6]);
            for i in 0..6 {
                let compliant = i < 3 && imp.active[i];
                b[i] = if compliant {
                    imp.damping()[i]
                } else {
                    m[i] * gains.k1[i]
                };
                k[i] = if compliant {
                    imp.stiffness_n_m[i]
                } else {
                    m[i] * gains.k2[i]
                };
            }
            // the posture rows: ë + K1 ė + K2 e = 0 at unit mass (no force acts there)
            let m: [f64; 6] = m.into();
            Box::new(DbIc::new(
                DbIcParams::new(
                    rows.pick(&m, 1.0),
                    rows.pick(&b, gains.posture_k1),
                    rows.pick(&k, gains.posture_k2),
                ),
                rows,
                nominal_model(sc, chain)?,
            )?)
        }
    })
}

/// The outer loop `controller.outer` names with `[impedance]` (and
/// `controller.fuzzy_impedance`), at rest.
fn outer_loop<const N: usize>(
    ctx: &ControllerContext<'_, N>,
) -> Result<Box<dyn OuterLoop>, RunError> {
    let sc = ctx.scenario;
    let spec = sc.raw.outer_loop().map_err(invalid_key(sc))?;
    if let OuterLoopSpec::User { name, .. } = &spec {
        return Err(not_here(sc, "outer", name).into());
    }
    let imp = &sc.raw.impedance;
    let mut params = ImpedanceParams::new(
        stack(&imp.mass_kg.into(), &imp.rot_inertia_kg_m2.into()),
        stack(&imp.damping().into(), &imp.rot_damping_nm_s_rad.into()),
        stack(&imp.stiffness_n_m.into(), &imp.rot_stiffness_nm_rad.into()),
    );
    let (a, ra) = (imp.active, imp.rot_active);
    params.active = [a[0], a[1], a[2], ra[0], ra[1], ra[2]];
    let mut outer = ImpedanceOuterLoop::new(params, ctx.period_s)?;
    if let OuterLoopSpec::ForceTracking { .. } = spec {
        // the desired force acts along the planned normal, the task frame's z
        outer = outer.with_force_tracking();
    }
    if spec.fuzzy() {
        outer = outer.with_regulator(FuzzyImpedanceRegulator::new(
            FuzzyImpedanceParams::new(
                params,
                Vector6::repeat(FUZZY_E_RANGE_M),
                Vector6::repeat(FUZZY_ED_RANGE_M_S),
            ),
            ctx.period_s,
        )?);
    }
    Ok(Box::new(outer))
}

/// The error of a scenario that names a user's loop this program lacks.
fn not_here(sc: &Scenario, role: &str, name: &str) -> implab_scenario::ScenarioError {
    super::error::invalid(
        sc,
        format!(
            "`controller.{role}`: `{name}` is a user's {role} loop, and this program has none \
             of that name (a loop of your own runs from your program's `main_with`)"
        ),
    )
}

/// What a user's inner or outer loop is built from, once per run, before
/// the first tick, for a robot of `N` joints.
#[derive(Debug, Clone, Copy)]
pub struct ControllerContext<'a, const N: usize> {
    /// The scenario being run (its `[controller]`, `[joint]`, … sections are
    /// the user's to read or ignore).
    pub scenario: &'a Scenario,
    /// The controller's kinematic and inertial model from the scenario's URDF,
    /// base link to tool point; the same chain every `update` receives.
    pub chain: &'a Chain<N>,
    /// The task coordinates the loop regulates, one per joint: rows of a
    /// twist `[v; ω]` (0–5: x, y, z, rx, ry, rz, base frame;
    /// `robot.task_axes`), then the posture rows of a redundant arm
    /// (`robot.posture_joints`); the target's velocities and accelerations
    /// are on these rows.
    pub task_rows: TaskRows<N>,
    /// Control period L, s.
    pub period_s: f64,
    /// Joint positions at the start, from the encoders, rad.
    pub q0_rad: SVector<f64, N>,
}

impl<const N: usize> ControllerContext<'_, N> {
    /// The settings of a user's loop, read from its section of the scenario
    /// (`[clik]` for a type whose [`LoopSettings::SECTION`] is `"clik"`; a
    /// section the scenario leaves out gives the type's defaults). The
    /// scenario was checked against the same type when it was read, with
    /// the loop registered ([`registry`]).
    ///
    /// # Errors
    /// A section that does not fit the type (the scenario was read without
    /// the loop registered), naming the file and key.
    pub fn settings<T: LoopSettings>(&self) -> Result<T, RunError> {
        let sc = self.scenario;
        let empty = toml::Table::new();
        let table = sc.raw.user.get(T::SECTION).map_or(&empty, |s| &s.table);
        let value: T = implab_scenario::registry::settings_from(table).map_err(|(k, m)| {
            let key = if k.is_empty() {
                T::SECTION.to_string()
            } else {
                format!("{}.{k}", T::SECTION)
            };
            implab_scenario::key_error(&sc.path, &sc.text, &key, m)
        })?;
        Ok(value)
    }
}

/// Builds a user's inner loop for one run (see [`run_with_inner_loop`]),
/// for whatever joint count the scenario's robot has.
///
/// A run builds it where the scenario names it (`controller.inner =
/// "<name>"`) or names no inner loop at all; a scenario (or a case, or a
/// sweep's run) that names a built-in loop runs that one, so that one sweep
/// can compare the user's loop with the built-in ones.
pub trait InnerLoopFactory {
    /// The loop's name: what `controller.inner` names it by, and what every
    /// output of its runs calls it (the scenario copy, `metrics.csv`, the
    /// sweep summary, the plots' legends, a sweep's fingerprint). A plain
    /// name (a letter, then letters, digits, `_`, `-`) that no built-in loop
    /// has. ([`Builtin`] answers `builtin`: it builds the loop the scenario
    /// names, which outputs call by its key.)
    fn name(&self) -> &str;

    /// The loop's own settings section, if it takes one
    /// ([`SettingsSection::of`]); its values reach `build` through
    /// [`ControllerContext::settings`].
    fn settings(&self) -> Option<SettingsSection> {
        None
    }

    /// The inner loop of one run.
    ///
    /// # Errors
    /// Whatever stops the loop from being built; the run reports it. The
    /// control crate's errors convert with `?`; another error goes in
    /// [`RunError::user`].
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError>;

    /// Whether this factory builds the loop `controller.inner` names
    /// (only [`Builtin`] says so; keep the default `false`): only for that
    /// loop does the run sample the TDC stability margin and give DB-IC x_d
    /// as its target.
    fn is_builtin(&self) -> bool {
        false
    }
}

/// Builds a user's outer loop for one run (see [`run_with_outer_loop`]),
/// for whatever joint count the scenario's robot has; where it runs, as
/// [`InnerLoopFactory`] (`controller.outer`).
pub trait OuterLoopFactory {
    /// The loop's name (`controller.outer = "<name>"`), as
    /// [`InnerLoopFactory::name`].
    fn name(&self) -> &str;

    /// The loop's own settings section, if it takes one.
    fn settings(&self) -> Option<SettingsSection> {
        None
    }

    /// The outer loop of one run.
    ///
    /// # Errors
    /// As [`InnerLoopFactory::build`].
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError>;

    /// Whether this factory builds the loop `controller.outer` names (only
    /// [`Builtin`] says so; keep the default `false`): a user's outer loop
    /// cannot run over `dbic`, which takes x_d and no outer loop.
    fn is_builtin(&self) -> bool {
        false
    }
}

/// The inner loop `controller.inner` and the outer loop `controller.outer`
/// name (what `run`, `sweep` and `check` build when no user loop is given).
#[derive(Debug, Clone, Copy, Default)]
pub struct Builtin;

impl InnerLoopFactory for Builtin {
    fn name(&self) -> &str {
        "builtin"
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError> {
        inner_loop(ctx)
    }

    fn is_builtin(&self) -> bool {
        true
    }
}

impl OuterLoopFactory for Builtin {
    fn name(&self) -> &str {
        "builtin"
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError> {
        outer_loop(ctx)
    }

    fn is_builtin(&self) -> bool {
        true
    }
}

/// The user loops of `inner` and `outer` ([`Builtin`] brings none), for
/// reading scenarios that name them ([`Scenario::load_with`]).
///
/// # Errors
/// A name or settings section that cannot be registered (a built-in
/// loop's name, a built-in section's, one used twice).
pub fn registry<I: InnerLoopFactory, O: OuterLoopFactory>(
    inner: &I,
    outer: &O,
) -> Result<Registry, RegistryError> {
    let mut r = Registry::new();
    if !inner.is_builtin() {
        r.register(UserLoop {
            role: Role::Inner,
            name: inner.name().to_string(),
            settings: inner.settings(),
        })?;
    }
    if !outer.is_builtin() {
        r.register(UserLoop {
            role: Role::Outer,
            name: outer.name().to_string(),
            settings: outer.settings(),
        })?;
    }
    Ok(r)
}

/// The names of the loops a run of `sc` builds with the factories `inner`
/// and `outer`: a user's loop by its name where it runs, else the key of
/// the built-in loop the scenario names.
#[must_use]
pub fn loop_names<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    inner: &I,
    outer: &O,
) -> LoopNames {
    let c = &sc.raw.controller;
    LoopNames {
        inner: if runs_user(sc, Role::Inner, inner.is_builtin(), inner.name()) {
            inner.name().to_string()
        } else {
            c.inner.key().to_string()
        },
        outer: if runs_user(sc, Role::Outer, outer.is_builtin(), outer.name()) {
            outer.name().to_string()
        } else {
            c.outer.key().to_string()
        },
    }
}

/// The user's loops a run of `sc` runs with the factories `inner` and
/// `outer`, in words (`inner clik`, `inner clik, outer admittance`); none
/// when it runs only built-in loops.
#[must_use]
pub fn user_loops<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    inner: &I,
    outer: &O,
) -> Option<String> {
    let mut parts = Vec::new();
    if runs_user(sc, Role::Inner, inner.is_builtin(), inner.name()) {
        parts.push(format!("inner {}", inner.name()));
    }
    if runs_user(sc, Role::Outer, outer.is_builtin(), outer.name()) {
        parts.push(format!("outer {}", outer.name()));
    }
    (!parts.is_empty()).then(|| parts.join(", "))
}

/// Whether a run of `sc` builds the user's loop of `role` named `name`
/// (`builtin`: the factory is [`Builtin`]): where the scenario names it, or
/// names no loop of that role.
pub(crate) fn runs_user(sc: &Scenario, role: Role, builtin: bool, name: &str) -> bool {
    if builtin {
        return false;
    }
    let key = &role.key()["controller.".len()..];
    match sc
        .doc
        .get("controller")
        .and_then(|c| c.get(key))
        .and_then(toml::Value::as_str)
    {
        None => true,
        Some(written) => written == name,
    }
}

pub(crate) fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}
