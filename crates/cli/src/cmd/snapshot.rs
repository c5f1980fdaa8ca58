//! `implab snapshot`: stills of a scenario's scene at given simulated times.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use implab_core::run::{self, InnerLoopFactory, OuterLoopFactory, RunOptions, World};
use implab_video::Snapshots;

use super::{cost_of, load, within_budget};
use crate::{Loops, EXIT_FAILED};

/// Runs `scenario` and writes a still at each time of `at` (s, comma-separated).
pub(super) fn snapshot<I, O>(
    scenario: &Path,
    at: &str,
    out: Option<PathBuf>,
    background: Option<&str>,
    overlay: bool,
    size_px: (Option<usize>, Option<usize>),
    loops: &Loops<I, O>,
) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let times = implab_video::parse_times(at)?;
    let background = background
        .map(|b| {
            implab_video::parse_background(b).with_context(|| {
                format!("--background: unknown `{b}`; one of scene, white, transparent")
            })
        })
        .transpose()?;
    let mut sc = load(scenario, loops)?;
    within_budget(scenario, cost_of(&sc)?, false)?;
    if size_px.0.is_some() || size_px.1.is_some() {
        let mut v = sc.raw.video.clone().unwrap_or_default();
        v.width_px = size_px.0.unwrap_or(v.width_px);
        v.height_px = size_px.1.unwrap_or(v.height_px);
        v.validate().map_err(|(k, m)| {
            anyhow::anyhow!(
                "--{}: {m}",
                k.trim_start_matches("video.").replace('_', "-")
            )
        })?;
        sc.raw.video = Some(v);
    }
    let dir = out.unwrap_or_else(|| sc.raw.output_dir.clone());
    let world = World::load(&sc)?;
    let mut shots = Snapshots::new(&sc, &world, &times, background, overlay, &dir)?;
    let (mut inner, mut outer) = (loops.inner.clone(), loops.outer.clone());
    let result = run::run_in_with_loops(
        &sc,
        world,
        &RunOptions::default(),
        Some(&mut shots),
        &mut inner,
        &mut outer,
    )?;
    for p in &shots.written {
        eprintln!("implab: wrote {}", p.display());
    }
    if !shots.missing().is_empty() {
        let (t, why) = result.divergence.clone().unwrap_or_default();
        eprintln!(
            "implab: no still at {:?} s: the run diverged at t = {t:.4} s: {why}",
            shots.missing()
        );
        return Ok(ExitCode::from(EXIT_FAILED));
    }
    Ok(ExitCode::SUCCESS)
}
