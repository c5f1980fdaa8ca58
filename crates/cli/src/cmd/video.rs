//! `implab video compose`: several runs' videos side by side; and the
//! video of a `[cases]` run, one tile per case.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use implab_scenario::Scenario;

use crate::args::VideoCommand;

/// Runs an `implab video` command.
pub(super) fn video(command: VideoCommand, code: &str) -> anyhow::Result<ExitCode> {
    match command {
        VideoCommand::Compose { inputs, out, title } => {
            let title = title.unwrap_or_else(|| {
                out.file_stem()
                    .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
            });
            let (w, h) = implab_video::compose(&inputs, &out, &title, code)?;
            let (cols, rows) = implab_video::grid(inputs.len());
            eprintln!(
                "implab: {} videos side by side ({cols}×{rows} tiles of {w}×{h} px) in {}",
                inputs.len(),
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The cases' videos of a filmed `[cases]` run side by side in
/// `<dir>/cases.mp4`; says why not where it cannot (no ffmpeg, a case
/// without its MP4), which fails nothing: each case's video is written.
pub(super) fn compose_cases(sc: &Scenario, dir: &Path, cases: &[(String, Scenario)], code: &str) {
    let inputs: Vec<PathBuf> = cases.iter().map(|(l, _)| dir.join(l)).collect();
    let out = dir.join("cases.mp4");
    let labels: Vec<&str> = cases.iter().map(|(l, _)| l.as_str()).collect();
    let title = format!("{}: {}", sc.raw.name, labels.join(" | "));
    match implab_video::compose(&inputs, &out, &title, code) {
        Ok(_) => eprintln!(
            "implab: the {} cases side by side ({}) in {}",
            cases.len(),
            labels.join(", "),
            out.display()
        ),
        Err(e) => eprintln!("implab: no {}: {e}", out.display()),
    }
}
