//! Every time and window of a scenario against the run it belongs to.
//!
//! A run lasts the sum of its task's segments and ticks at `0, L, 2L, …` up
//! to that end, the last tick included. Times are compared with half a
//! control period of tolerance ([`TICK_TOLERANCE`]), so the run's last tick
//! (2.2 s, where the segments sum to 2.1999999999999997 s) is inside it;
//! anything later than that is refused before the run starts, naming its
//! key, instead of giving NaN or silently clamped figures.

use crate::error::Invalid;
use crate::number::num;
use crate::raw::RawScenario;

/// The tolerance of a time comparison, in control periods: a time within
/// half a period of a tick is that tick.
pub const TICK_TOLERANCE: f64 = 0.5;

/// The run's length, s: the sum of the task's segments.
#[must_use]
pub fn run_end_s(r: &RawScenario) -> f64 {
    crate::limits::segments(r).iter().map(|s| s.1).sum()
}

/// Whether the time `t_s` lies in a run ending at `end_s` with control
/// period `period_s`: from 0 to the last tick, with half a period of
/// tolerance at the end.
#[must_use]
pub fn in_run(t_s: f64, end_s: f64, period_s: f64) -> bool {
    let tol = TICK_TOLERANCE * period_s;
    t_s.is_finite() && t_s >= 0.0 && t_s <= end_s + tol
}

/// The message of a time after the run.
fn after_the_run(key: &str, what: &str, t_s: f64, end_s: f64) -> Invalid {
    (
        key.to_string(),
        format!(
            "{what} {} s lies outside the run, which lasts {} s (its last tick included); \
             move it into the run or lengthen the task",
            num(t_s),
            num(end_s)
        ),
    )
}

/// One time of the run: `t_s` in `[0, end]` (with the tick tolerance).
fn time(key: &str, what: &str, t_s: f64, end_s: f64, period_s: f64) -> Result<(), Invalid> {
    if in_run(t_s, end_s, period_s) {
        Ok(())
    } else {
        Err(after_the_run(key, what, t_s, end_s))
    }
}

/// Every time and window of `r` inside its run: the excitation's start and
/// end, the final metrics window, each sensor re-zero, the circle's contact
/// step, the video's first and last frame.
///
/// # Errors
/// `(key, message)` of the first time outside the run.
pub fn check(r: &RawScenario) -> Result<(), Invalid> {
    let end = run_end_s(r);
    let period = r.sim.control_period_s;
    if let Some(ex) = &r.excitation {
        time(
            "excitation.start_s",
            "the excitation's start",
            ex.start_s,
            end,
            period,
        )?;
        time(
            "excitation.duration_s",
            "the excitation's end (start_s + duration_s)",
            ex.start_s + ex.duration_s,
            end,
            period,
        )?;
    }
    if let Some(w) = r.metrics.late_window_s {
        time(
            "metrics.late_window_s",
            "the final window of",
            w,
            end,
            period,
        )?;
    }
    for (i, &t) in r.sensor.rezero_at_s.iter().enumerate() {
        time(
            &format!("sensor.rezero_at_s[{i}]"),
            "the re-zero at",
            t,
            end,
            period,
        )?;
    }
    if let Some(c) = &r.circle {
        if r.task.section() == "circle" {
            time(
                "circle.contact_from_s",
                "the contact step at",
                c.contact_from_s,
                end,
                period,
            )?;
        }
    }
    if let Some(v) = &r.video {
        time(
            "video.start_s",
            "the first frame at",
            v.start_s,
            end,
            period,
        )?;
        if let Some(e) = v.end_s {
            time("video.end_s", "the last frame at", e, end, period)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_tick_is_in_the_run_and_the_next_is_not() {
        // 2.2 s of segments may sum to a hair below or above 2.2 s
        for end in [2.2 - 4e-16, 2.2, 2.2 + 4e-16] {
            for period in [1e-4, 1e-3, 2e-2] {
                assert!(in_run(2.2, end, period), "{end} {period}");
                assert!(!in_run(2.2 + period, end, period), "{end} {period}");
            }
        }
        let end = 2.2;
        for period in [1e-4, 1e-3, 2e-2] {
            assert!(in_run(2.2, end, period), "{period}");
            assert!(in_run(0.0, end, period));
            assert!(!in_run(2.2 + period, end, period), "{period}");
            assert!(!in_run(-period, end, period));
        }
        assert!(!in_run(f64::NAN, end, 1e-3));
        assert!(!in_run(f64::INFINITY, end, 1e-3));
    }
}
