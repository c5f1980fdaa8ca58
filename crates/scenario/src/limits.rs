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
//! 2. each field's own physical range and sign rule, from its description
//!    ([`crate::schema::FIELDS`]), and [`check`]: the timing rules, naming
//!    the key and, for arrays, the element;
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

/// The timing rules (each value's own range is its description's,
/// [`crate::schema::FIELDS`]): every segment (unless zero) at least
/// [`MIN_PERIODS_PER_SEGMENT`] control periods, the whole run at most
/// [`MAX_DURATION_S`], every re-zero time within the run.
///
/// # Errors
/// `(key, message)` of the first value out of its range.
pub fn check(r: &RawScenario) -> Result<(), Invalid> {
    let period = r.sim.control_period_s;
    let mut total = 0.0;
    for (key, d) in segments(r) {
        let key = key.as_str();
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
        // not a number out of every range (its own range is the schema's)
        assert!(ceiling(&doc).is_ok());
    }
}
