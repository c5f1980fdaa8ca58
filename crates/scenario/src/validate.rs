//! Checks every value of a parsed scenario, naming the key of the first bad one.

use crate::error::Invalid;
use crate::kinds::*;
use crate::number::num;
use crate::raw::RawScenario;
use crate::sections::*;
use crate::spec::TaskSpec;

/// Checks every value of a parsed scenario; the error names the key.
///
/// # Errors
/// `(key, message)` of the first bad value.
pub fn validate(r: &RawScenario) -> Result<(), Invalid> {
    // each in its own range first, so that the multiple rule blames the right key
    crate::schema::check_keys(r, &["sim.timestep_s", "sim.control_period_s"])?;
    implab_sim::substeps(r.sim.control_period_s, r.sim.timestep_s)
        .map_err(|e| ("sim.control_period_s".to_string(), e.to_string()))?;
    // counts before anything sized by them is built (the excitation's lines)
    crate::schema::check_counts(r)?;
    validate_robot(r)?;
    validate_environment(r)?;
    validate_task(r)?;
    // every number against its description: sign rule and physical range
    crate::schema::check_fields(r)?;
    let i = &r.impedance;
    match (i.damping_n_s_m, i.damping_ratio) {
        (Some(_), Some(_)) => {
            return Err((
                "impedance.damping_ratio".into(),
                "give either damping_n_s_m or damping_ratio, not both".into(),
            ))
        }
        (None, None) => {
            return Err((
                "impedance".into(),
                "missing damping: give damping_n_s_m or damping_ratio".into(),
            ))
        }
        (Some(_), None) if i.damping_ratio_env_stiffness_n_m.is_some() => {
            return Err((
                "impedance.damping_ratio_env_stiffness_n_m".into(),
                "only with damping_ratio".into(),
            ))
        }
        _ => {}
    }
    r.inner_loop()?;
    r.outer_loop()?;
    if r.nominal.friction_slip_rad_s.is_some() && r.nominal.friction != FrictionModel::Urdf {
        return Err((
            "nominal.friction_slip_rad_s".into(),
            "a slip speed belongs to a friction model: set `nominal.friction = \"urdf\"`".into(),
        ));
    }
    if let Some(sw) = &r.sweep {
        let user: Vec<String> = r.user.values().flat_map(|s| s.keys.clone()).collect();
        validate_sweep(sw, &user)?;
    }
    if let Some(t) = &r.tune {
        validate_tune(r, t)?;
    }
    if let Some(ex) = &r.excitation {
        ex.validate(r.sim.control_period_s)?;
    }
    if let Some(p) = &r.perturbation {
        let duration: f64 = crate::limits::segments(r).iter().map(|s| s.1).sum();
        p.validate(r.sim.control_period_s, duration)?;
    }
    if let Some(z) = &r.zwidth {
        z.validate(r.perturbation.is_some())?;
    }
    // with cases, each case's own `[expect.<case>]` is checked in its scenario
    if let (Some(e), None) = (&r.expect, &r.cases) {
        crate::expect::parse(e)?;
    }
    if let Some(v) = &r.video {
        v.validate()?;
    }
    r.sensor.config(r.seed)?;
    crate::limits::check(r)?;
    crate::windows::check(r)?;
    Ok(())
}

/// The environment's section is the one its kind names (its values:
/// [`crate::schema::check_fields`]).
fn validate_environment(r: &RawScenario) -> Result<(), Invalid> {
    // the chosen environment's section, and no other
    r.environment_spec()?;
    let planned = r.plan.table_position_m.is_some() || r.plan.table_rpy_rad.is_some();
    if planned && r.environment != EnvironmentKind::Table {
        return Err((
            "plan".into(),
            format!(
                "[plan] is the believed table, but the environment is `{}`",
                r.environment.key()
            ),
        ));
    }
    Ok(())
}

/// The task's section is the one its kind names, with a sound geometry
/// (its values: [`crate::schema::check_fields`]; the segments' timing:
/// [`crate::limits::check`]).
fn validate_task(r: &RawScenario) -> Result<(), Invalid> {
    let needs_table = |what: &str| -> Result<(), Invalid> {
        if r.environment == EnvironmentKind::Table {
            Ok(())
        } else {
            Err((
                "task".into(),
                format!(
                    "{what} is planned on the table, but the environment is `{}`",
                    r.environment.key()
                ),
            ))
        }
    };
    match r.task_spec()? {
        TaskSpec::PressAndWipe(_) => needs_table("`press_and_wipe`")?,
        TaskSpec::PressAndHold(_) => needs_table("`press_and_hold`")?,
        TaskSpec::Circle(c) => {
            if c.start_offset_m.is_none() && c.lead_in_s == 0.0 {
                return Err((
                    "circle.lead_in_s".into(),
                    "the robot must get onto the circle: give `circle.start_offset_m` (start \
                     beside its first point) or a positive `circle.lead_in_s` (move there)"
                        .into(),
                ));
            }
            if c.contact == CircleContact::Radial && r.impedance.rot_active.iter().any(|&a| a) {
                return Err((
                    "impedance.rot_active".into(),
                    "a radial circle's task frame turns with the path; compliant rotations \
                     are not defined in a turning frame"
                        .into(),
                ));
            }
        }
        TaskSpec::Waypoints(w) => {
            if w.frame == WaypointFrame::Table {
                needs_table("`waypoints.frame = \"table\"`")?;
            }
            if w.point.is_empty() {
                return Err((
                    "waypoints.point".into(),
                    "needs at least one `[[waypoints.point]]`".into(),
                ));
            }
        }
    }
    Ok(())
}

/// Most joints a scenario's robot may have: six Cartesian task axes and one
/// posture row (`robot.posture_joints`) for a redundant arm.
pub const MAX_TASK_JOINTS: usize = 7;

/// The `[robot]` section and every per-joint array against the joint count.
fn validate_robot(r: &RawScenario) -> Result<(), Invalid> {
    let rb = &r.robot;
    let n = rb.n_joints();
    if !(implab_sim::MIN_JOINTS..=MAX_TASK_JOINTS).contains(&n) {
        return Err((
            "robot.joints".into(),
            format!(
                "{n} joints; implab drives {} to {MAX_TASK_JOINTS}",
                implab_sim::MIN_JOINTS
            ),
        ));
    }
    let len = |key: &str, got: usize| joint_count(n, key, got);
    len("robot.actuators", rb.actuators.len())?;
    let rows = rb.task_axes.len() + rb.posture_joints.len();
    if rows != n {
        return Err((
            "robot.task_axes".into(),
            format!(
                "{} task axes and {} posture joints (`robot.posture_joints`) make {rows} task \
                 coordinates; the robot has {n} joints (`robot.joints`): one per joint",
                rb.task_axes.len(),
                rb.posture_joints.len()
            ),
        ));
    }
    for p in &rb.posture_joints {
        if !rb.joints.contains(p) {
            return Err((
                "robot.posture_joints".into(),
                format!("`{p}` is not one of `robot.joints`"),
            ));
        }
    }
    if let Some(q) = &rb.posture_q_rad {
        if q.len() != rb.posture_joints.len() {
            return Err((
                "robot.posture_q_rad".into(),
                format!(
                    "has {} elements; `robot.posture_joints` names {}",
                    q.len(),
                    rb.posture_joints.len()
                ),
            ));
        }
    }
    for (i, a) in rb.task_axes.iter().enumerate() {
        if rb.task_axes[..i].contains(a) {
            return Err((
                "robot.task_axes".into(),
                format!("names the axis `{a:?}` twice").to_lowercase(),
            ));
        }
    }
    for (key, names) in [
        ("robot.joints", &rb.joints),
        ("robot.actuators", &rb.actuators),
        ("robot.posture_joints", &rb.posture_joints),
    ] {
        for (i, a) in names.iter().enumerate() {
            if names[..i].contains(a) {
                return Err((key.into(), format!("names `{a}` twice")));
            }
        }
    }
    if let Some(q) = &rb.start_q_rad {
        len("robot.start_q_rad", q.len())?;
    }
    validate_encoders(r)?;
    validate_joint_arrays(r)
}

/// `key` has `got` elements: one per joint of the robot's `n`.
fn joint_count(n: usize, key: &str, got: usize) -> Result<(), Invalid> {
    if got == n {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("has {got} elements; the robot has {n} joints (`robot.joints`)"),
        ))
    }
}

/// The per-joint arrays of the loops' and the world's sections: one value
/// per joint, and the gains the chosen loop needs.
fn validate_joint_arrays(r: &RawScenario) -> Result<(), Invalid> {
    let n = r.robot.n_joints();
    let len = |key: &str, got: usize| joint_count(n, key, got);
    if let Some(t) = &r.tdc {
        len("tdc.m_bar", t.m_bar.len())?;
    }
    if !r.nominal.armature_kg_m2.is_empty() {
        len("nominal.armature_kg_m2", r.nominal.armature_kg_m2.len())?;
    }
    let j = &r.joint;
    let joint_loop = matches!(
        r.controller.inner.builtin(),
        Some(InnerLoopKind::JointPid | InnerLoopKind::JointPd | InnerLoopKind::FuzzyPd)
    );
    for (key, v, needed) in [
        ("joint.kp_nm_rad", &j.kp_nm_rad, joint_loop),
        (
            "joint.ki_nm_rad_s",
            &j.ki_nm_rad_s,
            r.controller.inner == InnerLoopKind::JointPid,
        ),
        ("joint.kd_nm_s_rad", &j.kd_nm_s_rad, joint_loop),
    ] {
        if needed && v.is_empty() {
            return Err((
                key.into(),
                format!(
                    "`{}` needs joint gains, one per joint (here or in the robot description)",
                    r.controller.inner.key()
                ),
            ));
        }
        if !v.is_empty() {
            len(key, v.len())?;
        }
    }
    let w = &r.world;
    for (key, v) in [
        ("world.joint_frictionloss_nm", &w.joint_frictionloss_nm),
        ("world.joint_damping_nm_s_rad", &w.joint_damping_nm_s_rad),
        ("world.joint_stiffness_nm_rad", &w.joint_stiffness_nm_rad),
        (
            "world.joint_elastic_damping_nm_s_rad",
            &w.joint_elastic_damping_nm_s_rad,
        ),
    ] {
        if let Some(v) = v {
            len(key, v.len())?;
        }
    }
    if w.joint_elastic && w.joint_stiffness_nm_rad.is_none() {
        return Err((
            "world.joint_stiffness_nm_rad".into(),
            "elastic joints need their drive stiffness, one per joint (here or in the robot \
             description)"
                .into(),
        ));
    }
    Ok(())
}

/// The joint encoders: one count and one gear ratio per joint (or none), a
/// sound noise, jitter and low-pass (the sim's own rules, naming the key).
fn validate_encoders(r: &RawScenario) -> Result<(), Invalid> {
    let rb = &r.robot;
    let n = rb.n_joints();
    for (key, got) in [
        (
            "robot.encoder_counts_per_turn",
            rb.encoder_counts_per_turn.len(),
        ),
        ("robot.gear_ratio", rb.gear_ratio.len()),
    ] {
        if got != 0 && got != n {
            return Err((
                key.into(),
                format!("has {got} elements; the robot has {n} joints (`robot.joints`)"),
            ));
        }
    }
    // their signs and ranges first: their descriptions
    crate::schema::check_keys(
        r,
        &[
            "robot.gear_ratio",
            "robot.encoder_noise_rad",
            "robot.encoder_jitter_s",
            "robot.encoder_velocity_lowpass_hz",
        ],
    )?;
    let period = r.sim.control_period_s;
    for c in rb.encoders().iter().flatten() {
        c.validate().map_err(|e| {
            let field = e.field.split('[').next().unwrap_or(&e.field);
            let key = match field {
                "gear_ratio" => "robot.gear_ratio",
                "noise_std_rad" => "robot.encoder_noise_rad",
                "lowpass_cutoff_hz" | "velocity" => "robot.encoder_velocity_lowpass_hz",
                _ => "robot.encoder_jitter_s",
            };
            (key.to_string(), e.message)
        })?;
        // a reading is taken within its control period (3σ of jitter at most a tenth of it)
        let most = implab_sim::encoder::MAX_JITTER_PERIODS * period
            / implab_sim::encoder::JITTER_CLIP_SIGMAS;
        if c.jitter_std_s > most {
            return Err((
                "robot.encoder_jitter_s".into(),
                format!(
                    "{} s: at most {} s at this control period ({} s): a reading's time may \
                     move by 3σ, at most a tenth of a period",
                    num(c.jitter_std_s),
                    num(most),
                    num(period)
                ),
            ));
        }
    }
    Ok(())
}

/// `[tune]`: a press at a table with an excitation, sound constraints and
/// budget.
fn validate_tune(r: &RawScenario, t: &TuneSection) -> Result<(), Invalid> {
    if r.environment != EnvironmentKind::Table
        || !matches!(r.task, TaskKind::PressAndWipe | TaskKind::PressAndHold)
    {
        return Err((
            "tune".into(),
            "the tuner runs a press at a table (`task = \"press_and_hold\"` or              `\"press_and_wipe\"`, `environment = \"table\"`)"
                .into(),
        ));
    }
    if r.excitation.is_none() {
        return Err((
            "tune".into(),
            "the tuner measures the rendered impedance: give an [excitation] along the task normal"
                .into(),
        ));
    }
    if t.loops.is_empty() {
        return Err(("tune.loops".into(), "names no inner loop to tune".into()));
    }
    // the values' signs and ranges: their descriptions ([`crate::schema`])
    if !(4..=10_000).contains(&t.evaluations) {
        return Err((
            "tune.evaluations".into(),
            format!("{} candidates: between 4 and 10000", t.evaluations),
        ));
    }
    Ok(())
}

/// Whether two dotted keys name the same value or one lies inside the other
/// (`tdc.k1` and `tdc.k1[2]`).
fn overlapping(a: &str, b: &str) -> bool {
    let inside =
        |a: &str, b: &str| a == b || (a.starts_with(b) && a[b.len()..].starts_with(['.', '[']));
    inside(a, b) || inside(b, a)
}

/// The sweep's axes: counts within bounds, every key one the description
/// lets a sweep vary ([`crate::schema::sweepable`], or one of `user_keys`,
/// the keys of the user loops' sections), once, and every axis' values.
fn validate_sweep(sw: &SweepSection, user_keys: &[String]) -> Result<(), Invalid> {
    let max = crate::limits::MAX_SWEEP_RUNS;
    for (key, n) in [("sweep.seeds", sw.seeds), ("sweep.samples", sw.samples)] {
        if n == 0 || n as u64 > max {
            return Err((key.into(), format!("must be between 1 and {max}, got {n}")));
        }
    }
    let keys: Vec<(&str, &str)> = sw
        .grid
        .iter()
        .flat_map(|g| std::iter::once(&g.key).chain(&g.link))
        .map(|k| ("sweep.grid", k.as_str()))
        .chain(sw.random.iter().map(|a| ("sweep.random", a.key.as_str())))
        .collect();
    for (i, &(section, key)) in keys.iter().enumerate() {
        if let Err(why) = crate::schema::sweepable(key, user_keys) {
            return Err((section.into(), format!("`{key}` cannot be swept: {why}")));
        }
        if let Some(&(other_section, other)) = keys[..i].iter().find(|(_, k)| overlapping(k, key)) {
            return Err((
                section.into(),
                format!(
                    "`{key}` is swept twice (also by a {other_section} axis on `{other}`); \
                     one axis per key"
                ),
            ));
        }
    }
    for g in &sw.grid {
        if g.steps.is_some_and(|n| n as u64 > max) {
            return Err((
                "sweep.grid".into(),
                format!("`{}`: at most {max} steps", g.key),
            ));
        }
        let ranged = g.from.is_some() || g.to.is_some() || g.steps.is_some();
        match (&g.values, ranged) {
            (Some(v), false) if !v.is_empty() => {}
            (Some(_), false) => {
                return Err(("sweep.grid".into(), format!("`{}` has no values", g.key)))
            }
            (None, true) => {
                let (Some(a), Some(b), Some(n)) = (g.from, g.to, g.steps) else {
                    return Err((
                        "sweep.grid".into(),
                        format!("`{}`: a range needs from, to and steps", g.key),
                    ));
                };
                if n < 2 || !a.is_finite() || !b.is_finite() {
                    return Err((
                        "sweep.grid".into(),
                        format!("`{}`: steps ≥ 2 and finite bounds", g.key),
                    ));
                }
                if g.spacing == Spacing::Log && (a <= 0.0 || b <= 0.0) {
                    return Err((
                        "sweep.grid".into(),
                        format!("`{}`: log spacing needs positive bounds", g.key),
                    ));
                }
            }
            _ => {
                return Err((
                    "sweep.grid".into(),
                    format!("`{}`: give either values or from/to/steps", g.key),
                ))
            }
        }
    }
    for a in &sw.random {
        let foreign = match a.distribution {
            Distribution::Uniform => [("mean", a.mean), ("std", a.std)],
            Distribution::Normal => [("low", a.low), ("high", a.high)],
        };
        if let Some((name, _)) = foreign.iter().find(|(_, v)| v.is_some()) {
            return Err((
                "sweep.random".into(),
                format!(
                    "`{}`: `{name}` does not belong to a {} draw (uniform takes low and high, \
                     normal takes mean and std)",
                    a.key,
                    if a.distribution == Distribution::Uniform {
                        "uniform"
                    } else {
                        "normal"
                    }
                ),
            ));
        }
        let ok = match a.distribution {
            Distribution::Uniform => {
                matches!((a.low, a.high), (Some(l), Some(h)) if l.is_finite() && h.is_finite() && l <= h)
            }
            Distribution::Normal => {
                matches!((a.mean, a.std), (Some(m), Some(s)) if m.is_finite() && s.is_finite() && s >= 0.0)
            }
        };
        if !ok {
            return Err((
                "sweep.random".into(),
                format!(
                    "`{}`: uniform needs low ≤ high, normal needs mean and std ≥ 0",
                    a.key
                ),
            ));
        }
    }
    Ok(())
}
