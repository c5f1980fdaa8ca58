//! Several runs in one video (`implab video compose`, and a `[cases]` run
//! filmed): their MP4s side by side, each scaled to the first one's size,
//! in a row (up to three) or a grid, through ffmpeg's `xstack`. A video
//! that ends first keeps its last frame until the longest ends. Each run's
//! own labels (controller, phase, time) are in its frames already.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::encode::{ffmpeg_available, ffmpeg_program, metadata_args};
use super::VideoError;
use implab_core::output::OutputError;

/// Most videos in one composition.
pub const MAX_INPUTS: usize = 16;

/// The ffprobe program: `$IMPLAB_FFPROBE` if set, else `ffprobe` on the `PATH`.
#[must_use]
pub fn ffprobe_program() -> String {
    std::env::var("IMPLAB_FFPROBE").unwrap_or_else(|_| "ffprobe".into())
}

/// The MP4 of an input: a file, or a run folder's `video.mp4`.
fn video_of(input: &Path) -> Result<PathBuf, VideoError> {
    let file = if input.is_dir() {
        input.join("video.mp4")
    } else {
        input.to_path_buf()
    };
    if file.is_file() {
        Ok(file)
    } else {
        Err(VideoError::Compose(format!(
            "{}: no video (film the run with `implab run <scenario> --video` or \
             `implab sweep … --video-runs`)",
            file.display()
        )))
    }
}

/// Width and height of a video's first stream, px.
fn size_of(file: &Path) -> Result<(usize, usize), VideoError> {
    let program = ffprobe_program();
    let out = Command::new(&program)
        .args(["-v", "error", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=width,height", "-of", "csv=p=0"])
        .arg(file)
        .output()
        .map_err(|source| VideoError::Start {
            program: program.clone(),
            source,
        })?;
    let text = String::from_utf8_lossy(&out.stdout);
    let mut it = text.trim().split(',').map(|v| v.trim().parse::<usize>());
    match (out.status.success(), it.next(), it.next()) {
        (true, Some(Ok(w)), Some(Ok(h))) if w > 0 && h > 0 => Ok((w, h)),
        _ => Err(VideoError::Compose(format!(
            "{}: not a video ffprobe reads ({})",
            file.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ))),
    }
}

/// Columns and rows of a grid of `n` tiles: one row up to three, else as square as it goes.
#[must_use]
pub fn grid(n: usize) -> (usize, usize) {
    if n <= 3 {
        return (n.max(1), 1);
    }
    let cols = (n as f64).sqrt().ceil() as usize;
    (cols, n.div_ceil(cols))
}

/// ffmpeg's filter graph: every input scaled to `w`×`h`, stacked by `xstack`.
fn filter(n: usize, (w, h): (usize, usize)) -> String {
    let (cols, _) = grid(n);
    let mut f: String = (0..n)
        .map(|i| format!("[{i}:v]scale={w}:{h},setsar=1[v{i}];"))
        .collect();
    let inputs: String = (0..n).map(|i| format!("[v{i}]")).collect();
    let layout: Vec<String> = (0..n)
        .map(|i| format!("{}_{}", (i % cols) * w, (i / cols) * h))
        .collect();
    f.push_str(&format!(
        "{inputs}xstack=inputs={n}:layout={}:fill=black[out]",
        layout.join("|")
    ));
    f
}

/// Writes the videos of `inputs` (run folders or MP4 files) side by side
/// into `out` (MP4, through a partial file renamed at the end), with
/// `title` and the code version in its metadata. Returns the tiles' size.
///
/// # Errors
/// No ffmpeg, fewer than two or more than [`MAX_INPUTS`] inputs, an input
/// without a video, or ffmpeg failing (its messages quoted).
pub fn compose(
    inputs: &[PathBuf],
    out: &Path,
    title: &str,
    code_version: &str,
) -> Result<(usize, usize), VideoError> {
    if !(2..=MAX_INPUTS).contains(&inputs.len()) {
        return Err(VideoError::Compose(format!(
            "give 2 to {MAX_INPUTS} videos or run folders to put side by side, got {}",
            inputs.len()
        )));
    }
    let program = ffmpeg_program();
    if !ffmpeg_available(&program) {
        return Err(VideoError::Compose(
            "composing videos needs ffmpeg (`apt-get install ffmpeg`)".into(),
        ));
    }
    let files = inputs
        .iter()
        .map(|p| video_of(p))
        .collect::<Result<Vec<_>, _>>()?;
    let size = size_of(&files[0])?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
    }
    let partial = out.with_extension("partial.mp4");
    let sources: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let metadata = [
        ("title".to_owned(), title.to_owned()),
        (
            "comment".to_owned(),
            format!(
                "implab {}; side by side: {}",
                implab_core::provenance::or_unknown(code_version),
                sources.join(", ")
            ),
        ),
        (
            "implab_code_version".to_owned(),
            implab_core::provenance::or_unknown(code_version).to_owned(),
        ),
    ];
    let mut cmd = Command::new(&program);
    cmd.args(["-y", "-loglevel", "error"]);
    for f in &files {
        cmd.arg("-i").arg(f);
    }
    let output = cmd
        .args([
            "-filter_complex",
            &filter(files.len(), size),
            "-map",
            "[out]",
        ])
        .args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "20"])
        .args(metadata_args(&metadata))
        .args(["-movflags", "+faststart+use_metadata_tags", "-f", "mp4"])
        .arg(&partial)
        .output()
        .map_err(|source| VideoError::Start {
            program: program.clone(),
            source,
        })?;
    if !output.status.success() {
        let _ = std::fs::remove_file(&partial);
        return Err(VideoError::Compose(format!(
            "ffmpeg could not compose {} ({}): {}",
            out.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    std::fs::rename(&partial, out).map_err(OutputError::io("writing", out))?;
    Ok(size)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_and_layouts() {
        assert_eq!(grid(2), (2, 1));
        assert_eq!(grid(3), (3, 1));
        assert_eq!(grid(4), (2, 2));
        assert_eq!(grid(5), (3, 2));
        assert_eq!(
            filter(4, (10, 6)),
            "[0:v]scale=10:6,setsar=1[v0];[1:v]scale=10:6,setsar=1[v1];\
             [2:v]scale=10:6,setsar=1[v2];[3:v]scale=10:6,setsar=1[v3];\
             [v0][v1][v2][v3]xstack=inputs=4:layout=0_0|10_0|0_6|10_6:fill=black[out]"
        );
    }
}
