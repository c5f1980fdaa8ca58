//! Every whole-number count and size of a scenario, bounded before the run.
//!
//! A count sizes a buffer or a loop (`[excitation] lines` allocates one
//! line each and sums them every tick; `[sensor] latency_samples` a delay
//! line), so an absurd one is an allocation failure or an hour of work, not
//! a figure. Each has an upper bound here, checked with the key named,
//! before anything is allocated. Counts bounded elsewhere: `[sweep]` seeds,
//! samples and steps ([`crate::limits::MAX_SWEEP_RUNS`]), `[tune]`
//! evaluations, `[video]` pixel sizes (their own sections' rules).

use crate::error::Invalid;
use crate::raw::RawScenario;

/// One count's bound: `(key, most, why)`.
pub type CountBound = (&'static str, u64, &'static str);

/// The bound of every count this module checks.
pub const COUNT_BOUNDS: &[CountBound] = &[
    (
        "excitation.lines",
        4096,
        "excited lines (each is summed at every tick)",
    ),
    (
        "excitation.settle_periods",
        1000,
        "settling periods before the analysed ones",
    ),
    (
        "sensor.latency_samples",
        10_000,
        "output samples of latency (10 s at 1 kHz)",
    ),
    (
        "robot.encoder_counts_per_turn",
        1 << 32,
        "counts per motor turn (a 32-bit encoder)",
    ),
];

/// The values of a count of `r` by key (none where the section is absent).
fn values(r: &RawScenario, key: &str) -> Vec<u64> {
    let ex = r.excitation.as_ref();
    match key {
        "excitation.lines" => ex.map(|e| e.lines as u64).into_iter().collect(),
        "excitation.settle_periods" => ex.map(|e| e.settle_periods as u64).into_iter().collect(),
        "sensor.latency_samples" => vec![r.sensor.latency_samples as u64],
        "robot.encoder_counts_per_turn" => r.robot.encoder_counts_per_turn.clone(),
        _ => Vec::new(),
    }
}

/// Every count of [`COUNT_BOUNDS`] within its bound.
///
/// # Errors
/// `(key, message)` naming the count, the bound and what it counts.
pub fn check(r: &RawScenario) -> Result<(), Invalid> {
    for &(key, most, what) in COUNT_BOUNDS {
        let v = values(r, key);
        for (i, &n) in v.iter().enumerate() {
            if n > most {
                let key = if v.len() > 1 {
                    format!("{key}[{i}]")
                } else {
                    key.to_string()
                };
                return Err((key, format!("{n} {what}: at most {most}")));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every count of the table is read from a scenario that has it.
    #[test]
    fn every_bound_names_a_count_of_the_schema() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let all: Vec<RawScenario> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .filter_map(|p| crate::Scenario::load(&p).ok().map(|s| s.raw))
            .collect();
        for &(key, most, _) in COUNT_BOUNDS {
            assert!(most > 0, "{key}");
            assert!(
                all.iter().any(|r| !values(r, key).is_empty()),
                "{key} reads no value in any shipped scenario"
            );
        }
    }
}
