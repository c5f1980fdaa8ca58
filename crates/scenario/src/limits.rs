//! The documented limits of a scenario: the physical range of every numeric
//! field, the timing sanity rules, the cost a run may take without being
//! asked, and the bounded number formatting used in messages and outputs.
//!
//! Three layers keep a hostile number from turning into a hang, an abort or
//! silent nonsense:
//!
//! 1. [`ceiling`]: every number in a scenario document (outside `seed`,
//!    `[sweep]` and `[expect]`) is finite and at most [`MAX_ABS`] in
//!    magnitude, whatever key it sits in, so a key added later is covered too;
//! 2. [`check`]: each field's own physical range ([`RANGES`] and the timing
//!    rules), naming the key and, for arrays, the element;
//! 3. [`Cost`]: ticks and physics steps counted with checked arithmetic before
//!    a run starts; above [`BUDGET_STEPS`] or [`BUDGET_TICKS`] a run needs
//!    `--yes`, and nothing beyond [`MAX_DURATION_S`] is accepted at all.

use crate::error::Invalid;
use crate::number::num;
use crate::raw::RawScenario;

/// Largest magnitude any number of a scenario may have (outside `seed`,
/// `[sweep]`, `[expect]`): no physical quantity of the testbed comes near it.
pub const MAX_ABS: f64 = 1e12;

/// Longest trajectory segment and longest run, s (one day).
pub const MAX_DURATION_S: f64 = 86_400.0;

/// Physics timestep range, s: below 10 µs a run of seconds costs hours; above
/// 10 ms the M1013's joint loop is not resolved.
pub const TIMESTEP_S: (f64, f64) = (1e-5, 1e-2);

/// Control period range, s: 10 kHz to 50 Hz (the M1013 controller runs at 1 kHz).
pub const CONTROL_PERIOD_S: (f64, f64) = (1e-4, 2e-2);

/// Fewest control periods a trajectory segment of non-zero duration may
/// last: a shorter one cannot be followed, only jumped.
pub const MIN_PERIODS_PER_SEGMENT: f64 = 10.0;

/// Physics steps a run may take without `--yes`: about 11 minutes at the
/// 33 µs per step measured for the default scenario.
pub const BUDGET_STEPS: u64 = 20_000_000;

/// Control ticks a run may take without `--yes`: the in-memory trace holds
/// about 0.6 KiB per tick, so about 1.2 GiB.
pub const BUDGET_TICKS: u64 = 2_000_000;

/// Most runs a sweep may expand to, even with `--yes` (each run's
/// description is held in memory before the first run starts).
pub const MAX_SWEEP_RUNS: u64 = 1_000_000;

/// Largest scenario file read, bytes.
pub const MAX_SCENARIO_BYTES: u64 = 16 * 1024 * 1024;

/// Most worker threads of a sweep.
pub const MAX_JOBS: usize = 1024;

/// The physical range of one numeric field: `(key, low, high, unit)`, both
/// ends included (whether 0 itself is allowed is the sign rule's business).
pub type Range = (&'static str, f64, f64, &'static str);

/// The physical range of every numeric scenario field (each element of an
/// array field). Sign rules (positive, non-negative) are checked by
/// [`crate::validate`] first; these are the magnitudes.
pub const RANGES: &[Range] = &[
    ("robot.start_q_rad", -7.0, 7.0, "rad"),
    ("robot.posture_q_rad", -7.0, 7.0, "rad"),
    ("robot.gear_ratio", 0.0, 1e4, ""),
    ("robot.encoder_noise_rad", 0.0, 1.0, "rad"),
    ("robot.encoder_jitter_s", 0.0, 1e-3, "s"),
    ("robot.encoder_velocity_lowpass_hz", 0.0, 1e5, "Hz"),
    ("table.position_m", -3.0, 3.0, "m"),
    ("table.rpy_rad", -7.0, 7.0, "rad"),
    ("table.stiffness_n_m", 0.0, 1e9, "N/m"),
    ("table.damping_n_s_m", 0.0, 1e7, "N·s/m"),
    ("table.friction", 0.0, 10.0, ""),
    ("table.slip_speed_m_s", 0.0, 10.0, "m/s"),
    ("plan.table_position_m", -3.0, 3.0, "m"),
    ("plan.table_rpy_rad", -7.0, 7.0, "rad"),
    ("trajectory.approach_height_m", 0.0, 2.0, "m"),
    ("trajectory.press_depth_m", 0.0, 0.5, "m"),
    ("trajectory.wipe_start_m", -3.0, 3.0, "m"),
    ("trajectory.wipe_end_m", -3.0, 3.0, "m"),
    ("press_and_hold.approach_height_m", 0.0, 2.0, "m"),
    ("press_and_hold.press_depth_m", 0.0, 0.5, "m"),
    ("press_and_hold.point_m", -3.0, 3.0, "m"),
    ("ring.centre_m", -3.0, 3.0, "m"),
    ("ring.radius_m", 0.0, 3.0, "m"),
    ("ring.half_height_m", 0.0, 3.0, "m"),
    ("ring.stiffness_n_m", 0.0, 1e9, "N/m"),
    ("ring.damping_n_s_m", 0.0, 1e7, "N·s/m"),
    ("ring.friction", 0.0, 10.0, ""),
    ("ring.slip_speed_m_s", 0.0, 10.0, "m/s"),
    ("circle.centre_m", -3.0, 3.0, "m"),
    ("circle.radius_m", 0.0, 3.0, "m"),
    ("circle.omega_rad_s", -1e3, 1e3, "rad/s"),
    ("circle.start_offset_m", -3.0, 3.0, "m"),
    ("circle.rpy_rad", -7.0, 7.0, "rad"),
    ("metrics.pos_band_m", 0.0, 10.0, "m"),
    ("metrics.force_band_n", 0.0, 1e4, "N"),
    ("impedance.mass_kg", 0.0, 1e4, "kg"),
    ("impedance.damping_n_s_m", 0.0, 1e7, "N·s/m"),
    ("impedance.damping_ratio", 0.0, 100.0, "1"),
    ("impedance.damping_ratio_env_stiffness_n_m", 0.0, 1e9, "N/m"),
    ("impedance.stiffness_n_m", 0.0, 1e9, "N/m"),
    ("impedance.rot_inertia_kg_m2", 0.0, 1e3, "kg·m²"),
    ("impedance.rot_damping_nm_s_rad", 0.0, 1e6, "N·m·s/rad"),
    ("impedance.rot_stiffness_nm_rad", 0.0, 1e7, "N·m/rad"),
    ("tdc.m_bar", 0.0, 1e4, "kg·m²"),
    ("tdc.k1", 0.0, 1e6, "1/s"),
    ("tdc.k2", 0.0, 1e12, "1/s²"),
    ("dbic.k1", 0.0, 1e6, "1/s"),
    ("dbic.k2", 0.0, 1e12, "1/s²"),
    ("tdc.posture_k1", 0.0, 1e6, "1/s"),
    ("tdc.posture_k2", 0.0, 1e12, "1/s²"),
    ("dbic.posture_k1", 0.0, 1e6, "1/s"),
    ("dbic.posture_k2", 0.0, 1e12, "1/s²"),
    ("controller.f_des_n", 0.0, 1e4, "N"),
    ("controller.tool_mass_kg", 0.0, 100.0, "kg"),
    ("controller.tool_com_m", -1.0, 1.0, "m"),
    ("joint.kp_nm_rad", 0.0, 1e8, "N·m/rad"),
    ("joint.ki_nm_rad_s", 0.0, 1e9, "N·m/(rad·s)"),
    ("joint.kd_nm_s_rad", 0.0, 1e6, "N·m·s/rad"),
    ("joint.fuzzy_e_range_rad", 0.0, 10.0, "rad"),
    ("joint.fuzzy_ed_range_rad_s", 0.0, 100.0, "rad/s"),
    ("nominal.armature_kg_m2", 0.0, 100.0, "kg·m²"),
    ("nominal.mass_scale", 0.01, 100.0, ""),
    ("nominal.payload_kg", 0.0, 100.0, "kg"),
    ("nominal.friction_slip_rad_s", 0.0, 10.0, "rad/s"),
    ("world.payload_kg", 0.0, 100.0, "kg"),
    ("world.link_mass_scale", 0.01, 100.0, ""),
    ("world.armature_scale", 0.0, 100.0, ""),
    ("world.joint_frictionloss_nm", 0.0, 1e3, "N·m"),
    ("world.joint_damping_nm_s_rad", 0.0, 1e4, "N·m·s/rad"),
    ("sensor.noise_scale", 0.0, 1e3, ""),
    ("tune.free_table_drop_m", 0.0, 3.0, "m"),
    ("tune.contact_stiffness_n_m", 0.0, 1e9, "N/m"),
    ("tune.stiffest_table_n_m", 0.0, 1e9, "N/m"),
    ("tune.torque_noise_max_frac", 0.0, 1.0, ""),
    ("tune.payload_kg", 0.0, 100.0, "kg"),
    ("tune.link_mass_scale", 0.01, 100.0, ""),
    ("sensor.lowpass_cutoff_hz", 0.0, 1e4, "Hz"),
];

/// Bias and drift of the sensor: at most ten times the assumed rated range
/// (±200 N, ±10 N·m) per axis (forces, then torques), N and N·m (per minute
/// for the drift).
pub const SENSOR_OFFSET: (f64, f64) = (2e3, 1e2);

fn out_of_range(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Invalid {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    (
        key.to_string(),
        format!(
            "{} is outside its physical range [{}, {}]{unit}",
            num(v),
            num(lo),
            num(hi)
        ),
    )
}

/// `v` within `[lo, hi]` (and finite).
///
/// # Errors
/// `(key, message)` naming the value and the range.
pub fn within(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), Invalid> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(out_of_range(key, v, lo, hi, unit))
    }
}

/// Every element of `v` within `[lo, hi]`; the key names the element.
fn all_within(key: &str, v: &[f64], lo: f64, hi: f64, unit: &str) -> Result<(), Invalid> {
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && (lo..=hi).contains(&x)) {
            let key = if v.len() > 1 {
                format!("{key}[{i}]")
            } else {
                key.to_string()
            };
            return Err(out_of_range(&key, x, lo, hi, unit));
        }
    }
    Ok(())
}

/// The values `f` reads of an optional section (none without it).
fn of<T>(section: &Option<T>, f: impl FnOnce(&T) -> Vec<f64>) -> Vec<f64> {
    section.as_ref().map(f).unwrap_or_default()
}

/// The values of a numeric field of a parsed scenario, by its dotted key.
fn values(r: &RawScenario, key: &str) -> Vec<f64> {
    let (i, c, j, n, w) = (&r.impedance, &r.controller, &r.joint, &r.nominal, &r.world);
    let opt = |v: Option<f64>| v.into_iter().collect::<Vec<_>>();
    match key {
        "robot.start_q_rad" => r.robot.start_q_rad.clone().unwrap_or_default(),
        "robot.posture_q_rad" => r.robot.posture_q_rad.clone().unwrap_or_default(),
        "robot.gear_ratio" => r.robot.gear_ratio.clone(),
        "robot.encoder_noise_rad" => vec![r.robot.encoder_noise_rad],
        "robot.encoder_jitter_s" => vec![r.robot.encoder_jitter_s],
        "robot.encoder_velocity_lowpass_hz" => opt(r.robot.encoder_velocity_lowpass_hz),
        "table.position_m" => of(&r.table, |t| t.position_m.to_vec()),
        "table.rpy_rad" => of(&r.table, |t| t.rpy_rad.to_vec()),
        "table.stiffness_n_m" => of(&r.table, |t| vec![t.stiffness_n_m]),
        "table.damping_n_s_m" => of(&r.table, |t| vec![t.damping_n_s_m]),
        "table.friction" => of(&r.table, |t| vec![t.friction]),
        "table.slip_speed_m_s" => of(&r.table, |t| vec![t.slip_speed_m_s]),
        "plan.table_position_m" => r.plan.table_position_m.map(Vec::from).unwrap_or_default(),
        "plan.table_rpy_rad" => r.plan.table_rpy_rad.map(Vec::from).unwrap_or_default(),
        "trajectory.approach_height_m" => of(&r.trajectory, |t| vec![t.approach_height_m]),
        "trajectory.press_depth_m" => of(&r.trajectory, |t| vec![t.press_depth_m]),
        "trajectory.wipe_start_m" => of(&r.trajectory, |t| t.wipe_start_m.to_vec()),
        "trajectory.wipe_end_m" => of(&r.trajectory, |t| t.wipe_end_m.to_vec()),
        "press_and_hold.approach_height_m" => of(&r.press_and_hold, |t| vec![t.approach_height_m]),
        "press_and_hold.press_depth_m" => of(&r.press_and_hold, |t| vec![t.press_depth_m]),
        "press_and_hold.point_m" => of(&r.press_and_hold, |t| t.point_m.to_vec()),
        "ring.centre_m" => of(&r.ring, |g| g.centre_m.to_vec()),
        "ring.radius_m" => of(&r.ring, |g| vec![g.radius_m]),
        "ring.half_height_m" => of(&r.ring, |g| vec![g.half_height_m]),
        "ring.stiffness_n_m" => of(&r.ring, |g| vec![g.stiffness_n_m]),
        "ring.damping_n_s_m" => of(&r.ring, |g| vec![g.damping_n_s_m]),
        "ring.friction" => of(&r.ring, |g| vec![g.friction]),
        "ring.slip_speed_m_s" => of(&r.ring, |g| vec![g.slip_speed_m_s]),
        "circle.centre_m" => of(&r.circle, |c| c.centre_m.to_vec()),
        "circle.radius_m" => of(&r.circle, |c| vec![c.radius_m]),
        "circle.omega_rad_s" => of(&r.circle, |c| vec![c.omega_rad_s]),
        "circle.start_offset_m" => of(&r.circle, |c| {
            c.start_offset_m.map(Vec::from).unwrap_or_default()
        }),
        "circle.rpy_rad" => of(&r.circle, |c| c.rpy_rad.map(Vec::from).unwrap_or_default()),
        "metrics.pos_band_m" => vec![r.metrics.pos_band_m],
        "metrics.force_band_n" => vec![r.metrics.force_band_n],
        "impedance.mass_kg" => i.mass_kg.to_vec(),
        "impedance.damping_n_s_m" => i.damping_n_s_m.map(Vec::from).unwrap_or_default(),
        "impedance.damping_ratio" => i.damping_ratio.map(Vec::from).unwrap_or_default(),
        "impedance.damping_ratio_env_stiffness_n_m" => opt(i.damping_ratio_env_stiffness_n_m),
        "impedance.stiffness_n_m" => i.stiffness_n_m.to_vec(),
        "impedance.rot_inertia_kg_m2" => i.rot_inertia_kg_m2.to_vec(),
        "impedance.rot_damping_nm_s_rad" => i.rot_damping_nm_s_rad.to_vec(),
        "impedance.rot_stiffness_nm_rad" => i.rot_stiffness_nm_rad.to_vec(),
        "tdc.m_bar" => of(&r.tdc, |t| t.m_bar.clone()),
        "tdc.k1" => of(&r.tdc, |t| t.k1.to_vec()),
        "tdc.k2" => of(&r.tdc, |t| t.k2.to_vec()),
        "dbic.k1" => r.dbic.k1.to_vec(),
        "dbic.k2" => r.dbic.k2.to_vec(),
        "tdc.posture_k1" => of(&r.tdc, |t| vec![t.posture_k1]),
        "tdc.posture_k2" => of(&r.tdc, |t| vec![t.posture_k2]),
        "dbic.posture_k1" => vec![r.dbic.posture_k1],
        "dbic.posture_k2" => vec![r.dbic.posture_k2],
        "controller.f_des_n" => vec![c.f_des_n],
        "controller.tool_mass_kg" => opt(c.tool_mass_kg),
        "controller.tool_com_m" => c.tool_com_m.map(Vec::from).unwrap_or_default(),
        "joint.kp_nm_rad" => j.kp_nm_rad.to_vec(),
        "joint.ki_nm_rad_s" => j.ki_nm_rad_s.to_vec(),
        "joint.kd_nm_s_rad" => j.kd_nm_s_rad.to_vec(),
        "joint.fuzzy_e_range_rad" => vec![j.fuzzy_e_range_rad],
        "joint.fuzzy_ed_range_rad_s" => vec![j.fuzzy_ed_range_rad_s],
        "nominal.armature_kg_m2" => n.armature_kg_m2.to_vec(),
        "nominal.mass_scale" => vec![n.mass_scale],
        "nominal.payload_kg" => vec![n.payload_kg],
        "nominal.friction_slip_rad_s" => opt(n.friction_slip_rad_s),
        "world.payload_kg" => vec![w.payload_kg],
        "world.link_mass_scale" => opt(w.link_mass_scale),
        "world.armature_scale" => opt(w.armature_scale),
        "world.joint_frictionloss_nm" => w.joint_frictionloss_nm.clone().unwrap_or_default(),
        "world.joint_damping_nm_s_rad" => w.joint_damping_nm_s_rad.clone().unwrap_or_default(),
        "sensor.noise_scale" => vec![r.sensor.noise_scale],
        "tune.free_table_drop_m" => of(&r.tune, |t| vec![t.free_table_drop_m]),
        "tune.contact_stiffness_n_m" => of(&r.tune, |t| vec![t.contact_stiffness_n_m]),
        "tune.stiffest_table_n_m" => of(&r.tune, |t| vec![t.stiffest_table_n_m]),
        "tune.torque_noise_max_frac" => of(&r.tune, |t| vec![t.torque_noise_max_frac]),
        "tune.payload_kg" => of(&r.tune, |t| t.payload_kg.clone()),
        "tune.link_mass_scale" => of(&r.tune, |t| t.link_mass_scale.clone()),
        "sensor.lowpass_cutoff_hz" => opt(r.sensor.lowpass_cutoff_hz),
        _ => Vec::new(),
    }
}

/// The durations of the task's segments, by key, in the order they run.
#[must_use]
pub fn segments(r: &RawScenario) -> Vec<(String, f64)> {
    use crate::TaskSpec;
    let section = r.task.section();
    let keyed = |v: &[(&str, f64)]| -> Vec<(String, f64)> {
        v.iter()
            .map(|&(k, d)| (format!("{section}.{k}"), d))
            .collect()
    };
    match r.task_spec() {
        Ok(TaskSpec::PressAndWipe(t)) => keyed(&[
            ("approach_s", t.approach_s),
            ("descend_s", t.descend_s),
            ("press_s", t.press_s),
            ("wipe_s", t.wipe_s),
            ("hold_s", t.hold_s),
            ("retract_s", t.retract_s),
        ]),
        Ok(TaskSpec::PressAndHold(t)) => keyed(&[
            ("approach_s", t.approach_s),
            ("descend_s", t.descend_s),
            ("press_s", t.press_s),
            ("retract_s", t.retract_s),
        ]),
        Ok(TaskSpec::Circle(c)) => {
            keyed(&[("lead_in_s", c.lead_in_s), ("duration_s", c.duration_s)])
        }
        Ok(TaskSpec::Waypoints(w)) => w
            .point
            .iter()
            .enumerate()
            .map(|(i, p)| (format!("{section}.point[{i}].duration_s"), p.duration_s))
            .collect(),
        Err(_) => Vec::new(),
    }
}

/// The key that holds the task's last segment (where a too-long run is
/// blamed, and what `implab bench` lengthens).
#[must_use]
pub fn last_segment_key(r: &RawScenario) -> Option<String> {
    segments(r).pop().map(|s| s.0)
}

/// The physical range of every numeric field and the timing rules: the
/// timestep and control period in their ranges, every segment at most
/// [`MAX_DURATION_S`] and (unless zero) at least
/// [`MIN_PERIODS_PER_SEGMENT`] control periods, the whole run at most
/// [`MAX_DURATION_S`], every re-zero time within the run.
///
/// # Errors
/// `(key, message)` of the first value out of its range.
pub fn check(r: &RawScenario) -> Result<(), Invalid> {
    let (dt, period) = (r.sim.timestep_s, r.sim.control_period_s);
    within("sim.timestep_s", dt, TIMESTEP_S.0, TIMESTEP_S.1, "s")?;
    within(
        "sim.control_period_s",
        period,
        CONTROL_PERIOD_S.0,
        CONTROL_PERIOD_S.1,
        "s",
    )?;
    let mut total = 0.0;
    for (key, d) in segments(r) {
        let key = key.as_str();
        within(key, d, 0.0, MAX_DURATION_S, "s")?;
        if d > 0.0 && d < MIN_PERIODS_PER_SEGMENT * period {
            return Err((
                key.into(),
                format!(
                    "{} s is shorter than {MIN_PERIODS_PER_SEGMENT} control periods \
                     ({} s each): the controller could not follow it",
                    num(d),
                    num(period)
                ),
            ));
        }
        total += d;
    }
    if total > MAX_DURATION_S {
        return Err((
            last_segment_key(r).unwrap_or_else(|| "task".into()),
            format!(
                "the trajectory lasts {} s in all, more than the {} s a run may last",
                num(total),
                num(MAX_DURATION_S)
            ),
        ));
    }
    for &(key, lo, hi, unit) in RANGES {
        all_within(key, &values(r, key), lo, hi, unit)?;
    }
    for (name, xy) in &r.world.dish_xy_m {
        all_within(&format!("world.dish_xy_m.{name}"), xy, -3.0, 3.0, "m")?;
    }
    let s = &r.sensor;
    for (key, v) in [
        ("sensor.bias", &s.bias),
        ("sensor.drift_per_min", &s.drift_per_min),
    ] {
        if let Some(v) = v {
            all_within(key, &v[..3], -SENSOR_OFFSET.0, SENSOR_OFFSET.0, "N")?;
            for (i, &x) in v[3..].iter().enumerate() {
                within(
                    &format!("{key}[{}]", i + 3),
                    x,
                    -SENSOR_OFFSET.1,
                    SENSOR_OFFSET.1,
                    "N·m",
                )?;
            }
        }
    }
    // the re-zero times against the run: crate::windows, with the tick tolerance
    Ok(())
}

/// Every number of a scenario document outside `seed`, `[sweep]` and
/// `[expect]` is finite and at most [`MAX_ABS`] in magnitude.
///
/// # Errors
/// `(key, message)` with the dotted key and element of the first offender.
pub fn ceiling(doc: &toml::Table) -> Result<(), Invalid> {
    fn walk(key: &str, v: &toml::Value) -> Result<(), Invalid> {
        let x = match v {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            toml::Value::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    walk(&format!("{key}[{i}]"), e)?;
                }
                return Ok(());
            }
            toml::Value::Table(t) => {
                for (k, e) in t {
                    walk(&format!("{key}.{k}"), e)?;
                }
                return Ok(());
            }
            _ => return Ok(()),
        };
        if x.is_finite() && x.abs() <= MAX_ABS {
            Ok(())
        } else {
            Err((
                key.to_string(),
                format!(
                    "{} is not a physical value of this testbed (every number is finite \
                     and at most {} in magnitude)",
                    num(x),
                    num(MAX_ABS)
                ),
            ))
        }
    }
    for (k, v) in doc {
        if !["seed", "sweep", "expect"].contains(&k.as_str()) {
            walk(k, v)?;
        }
    }
    Ok(())
}

/// What a run costs, counted before it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Cost {
    /// Control ticks (trace rows).
    pub ticks: u64,
    /// Physics steps.
    pub steps: u64,
}

impl Cost {
    /// Whether the run fits the budget that needs no `--yes`.
    #[must_use]
    pub fn within_budget(&self) -> bool {
        self.ticks <= BUDGET_TICKS && self.steps <= BUDGET_STEPS
    }

    /// The larger of two costs, field by field.
    #[must_use]
    pub fn max(self, o: Cost) -> Cost {
        Cost {
            ticks: self.ticks.max(o.ticks),
            steps: self.steps.max(o.steps),
        }
    }

    /// "12000 control ticks, 24000 physics steps".
    #[must_use]
    pub fn describe(&self) -> String {
        format!(
            "{} control ticks and {} physics steps (without --yes at most {BUDGET_TICKS} \
             and {BUDGET_STEPS})",
            self.ticks, self.steps
        )
    }
}

/// Control ticks of a run of `duration_s` at `period_s`: the ticks at
/// `0, L, 2L, …` up to the end, counted with checked arithmetic.
///
/// # Errors
/// A message when the count is not finite or does not fit (e.g. 1e308 s).
pub fn ticks(duration_s: f64, period_s: f64) -> Result<usize, String> {
    let n = (duration_s / period_s).round();
    if !(n.is_finite() && n >= 0.0 && n < 2f64.powi(52)) {
        return Err(format!(
            "a run of {} s at a control period of {} s has no countable number of ticks",
            num(duration_s),
            num(period_s)
        ));
    }
    usize::try_from(n as u64)
        .ok()
        .and_then(|n| n.checked_add(1))
        .ok_or_else(|| format!("{n:e} ticks do not fit this machine's address space"))
}

/// The cost of a validated scenario.
///
/// # Errors
/// `(key, message)` if the tick or step count overflows.
pub fn cost(r: &RawScenario) -> Result<Cost, Invalid> {
    let duration: f64 = segments(r).iter().map(|s| s.1).sum();
    let ticks =
        ticks(duration, r.sim.control_period_s).map_err(|m| ("trajectory".to_string(), m))? as u64;
    let substeps = implab_sim::substeps(r.sim.control_period_s, r.sim.timestep_s)
        .map_err(|e| ("sim.control_period_s".to_string(), e.to_string()))?
        as u64;
    let steps = ticks.checked_mul(substeps).ok_or_else(|| {
        (
            "sim.timestep_s".to_string(),
            "the physics step count overflows".to_string(),
        )
    })?;
    Ok(Cost { ticks, steps })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_a_bounded_length() {
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(-1.7e308), "-1.7e308");
        assert_eq!(num(400.0), "400");
        assert_eq!(num(0.001), "0.001");
        assert_eq!(num(1e-9), "1e-9");
        assert_eq!(num(f64::NAN), "NaN");
        assert!(num(f64::MAX).len() < 30);
        assert!(num(f64::MIN_POSITIVE).len() < 30);
    }

    #[test]
    fn huge_durations_do_not_wrap_to_zero_ticks() {
        assert!(ticks(1e308, 1e-3).is_err());
        assert!(ticks(f64::INFINITY, 1e-3).is_err());
        assert!(ticks(f64::NAN, 1e-3).is_err());
        assert_eq!(ticks(10.0, 1e-3).unwrap(), 10_001);
        assert_eq!(ticks(0.0, 1e-3).unwrap(), 1);
    }

    #[test]
    fn the_ceiling_names_the_element() {
        let doc: toml::Table =
            toml::from_str("seed = 9223372036854775807\n[sensor]\nbias = [0.0, 1.7e308]\n")
                .unwrap();
        let (key, msg) = ceiling(&doc).unwrap_err();
        assert_eq!(key, "sensor.bias[1]");
        assert!(msg.contains("1.7e308"), "{msg}");
        let doc: toml::Table = toml::from_str("[a]\nb = nan\n").unwrap();
        assert_eq!(ceiling(&doc).unwrap_err().0, "a.b");
        let doc: toml::Table = toml::from_str("[sweep]\nmax_runs = 99999999999999\n").unwrap();
        assert!(ceiling(&doc).is_ok());
    }

    #[test]
    fn every_range_names_a_field() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let load = |f: &str| crate::Scenario::load(&dir.join(f)).unwrap().raw;
        let raw = load("press_and_wipe.toml");
        // the ring and the circle of the SCARA's; a press-and-hold of its own
        let scara = load("scara_fuzzy_vs_pd.toml");
        let text = std::fs::read_to_string(dir.join("press_and_wipe.toml")).unwrap();
        let (head, rest) = text.split_once("[trajectory]\n").unwrap();
        let (_, tail) = rest.split_once("\n\n").unwrap();
        let hold_text = format!(
            "task = \"press_and_hold\"\n{head}[press_and_hold]\napproach_height_m = 0.05\n\
             press_depth_m = 0.01\npoint_m = [0.0, 0.0]\napproach_s = 1.0\ndescend_s = 1.0\n\
             press_s = 1.0\nretract_s = 1.0\n\n{tail}"
        );
        let hold = crate::Scenario::parse(&dir.join("press_and_wipe.toml"), &hold_text)
            .unwrap()
            .raw;
        for sc in [&scara, &hold] {
            check(sc).unwrap();
        }
        for &(key, lo, hi, _) in RANGES {
            assert!(lo < hi, "{key}");
            // optional fields may be absent; every other field has values
            let optional = [
                "robot.start_q_rad",
                "robot.posture_q_rad",
                "robot.gear_ratio",
                "robot.encoder_velocity_lowpass_hz",
                "impedance.damping_n_s_m",
                "impedance.damping_ratio",
                "impedance.damping_ratio_env_stiffness_n_m",
                "plan.table_position_m",
                "plan.table_rpy_rad",
                "world.link_mass_scale",
                "world.armature_scale",
                "world.joint_frictionloss_nm",
                "world.joint_damping_nm_s_rad",
                "sensor.lowpass_cutoff_hz",
                "controller.tool_mass_kg",
                "nominal.friction_slip_rad_s",
                "tune.free_table_drop_m",
                "tune.contact_stiffness_n_m",
                "tune.stiffest_table_n_m",
                "tune.torque_noise_max_frac",
                "tune.payload_kg",
                "tune.link_mass_scale",
                "controller.tool_com_m",
                "circle.rpy_rad",
            ];
            let read = [&raw, &scara, &hold]
                .iter()
                .any(|r| !values(r, key).is_empty());
            assert!(optional.contains(&key) || read, "{key} reads no value");
        }
        check(&raw).unwrap();
    }
}
