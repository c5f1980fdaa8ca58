//! The phases of a run (contact, steady window, free phase) and the checked
//! trace fields every figure reads.

use std::ops::Range;

use super::{MetricsConfig, TIME_EPS_S};
use crate::record::Trace;

/// A trace field checked to hold one entry per sample.
pub(super) fn field<'a, T>(name: &str, v: &'a [T], n: usize) -> Result<&'a [T], String> {
    if v.len() == n {
        Ok(v)
    } else {
        Err(format!(
            "trace field {name} has {} samples, expected {n}",
            v.len()
        ))
    }
}

/// The phases of a run (see the module docs).
pub(super) struct Phases<'a> {
    pub(super) n: usize,
    pub(super) t: &'a [f64],
    pub(super) f_n: &'a [f64],
    pub(super) contact: Vec<bool>,
    /// Contact runs; each `start` is a contact onset.
    pub(super) runs: Vec<Range<usize>>,
    pub(super) steady: Vec<bool>,
    /// End (exclusive) of the free phase.
    pub(super) free_end: usize,
}

impl<'a> Phases<'a> {
    pub(super) fn new(trace: &'a Trace, cfg: &MetricsConfig) -> Result<Self, String> {
        let n = trace.len();
        if n == 0 {
            return Err("empty trace".to_owned());
        }
        let t = &trace.t_s[..];
        let f_n = field("contact_normal_n", &trace.contact_normal_n, n)?;
        let contact: Vec<bool> = f_n.iter().map(|&f| f > cfg.contact_threshold_n).collect();
        let mut runs = Vec::new();
        let mut i = 0;
        while i < n {
            if contact[i] {
                let start = i;
                while i < n && contact[i] {
                    i += 1;
                }
                runs.push(start..i);
            } else {
                i += 1;
            }
        }
        let mut steady = vec![false; n];
        for r in &runs {
            let t_on = t[r.start];
            for k in r.clone() {
                steady[k] = t[k] - t_on >= cfg.steady_skip_s - TIME_EPS_S;
            }
        }
        let free_end = runs.first().map_or(n, |r| r.start);
        Ok(Self {
            n,
            t,
            f_n,
            contact,
            runs,
            steady,
            free_end,
        })
    }

    pub(super) fn contact_idx(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.n).filter(|&i| self.contact[i])
    }

    pub(super) fn require_contact(&self) -> Result<(), String> {
        if self.runs.is_empty() {
            Err("no contact phase".to_owned())
        } else {
            Ok(())
        }
    }
}
