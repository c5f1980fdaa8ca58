//! Writing frames: an MP4 through Debian's `ffmpeg` (H.264, yuv420p, raw RGB
//! piped to its stdin), or PNG frames and the command that makes the MP4.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use super::VideoError;
use implab_core::output::OutputError;
use implab_render::Frame;

/// The ffmpeg program: `$IMPLAB_FFMPEG` if set, else `ffmpeg` on the `PATH`.
#[must_use]
pub fn ffmpeg_program() -> String {
    std::env::var("IMPLAB_FFMPEG").unwrap_or_else(|_| "ffmpeg".into())
}

/// Whether the ffmpeg program runs.
pub(crate) fn ffmpeg_available(program: &str) -> bool {
    Command::new(program)
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// ffmpeg's `-metadata key=value` arguments.
pub(crate) fn metadata_args(metadata: &[(String, String)]) -> Vec<String> {
    metadata
        .iter()
        .flat_map(|(k, v)| ["-metadata".to_owned(), format!("{k}={v}")])
        .collect()
}

/// What a recording wrote.
#[derive(Debug, Clone, PartialEq)]
pub enum VideoOutput {
    /// An MP4 file (H.264, yuv420p).
    Mp4 {
        /// The file.
        path: PathBuf,
        /// Frames in it.
        frames: usize,
    },
    /// PNG frames `frame_00000.png`, … (ffmpeg was not found).
    Frames {
        /// The folder holding them.
        dir: PathBuf,
        /// Number of frames.
        frames: usize,
        /// The command that turns them into the MP4.
        command: String,
    },
}

impl VideoOutput {
    /// A line for the user: what was written, and how to get the MP4 if it is missing.
    #[must_use]
    pub fn message(&self) -> String {
        match self {
            VideoOutput::Mp4 { path, frames } => {
                format!("video: {frames} frames in {}", path.display())
            }
            VideoOutput::Frames {
                dir,
                frames,
                command,
            } => format!(
                "video: ffmpeg was not found, so the {frames} frames are PNG files in {}; \
                 install it (`apt-get install ffmpeg`) and make the MP4 with:\n  {command}",
                dir.display()
            ),
        }
    }
}

/// Where the frames go.
pub enum VideoSink {
    /// ffmpeg encoding an MP4 from raw RGB on its stdin.
    Ffmpeg {
        /// The running encoder.
        child: Child,
        /// Its stdin.
        stdin: Option<ChildStdin>,
        /// The file being written (renamed into `path` when ffmpeg succeeds).
        partial: PathBuf,
        /// The final file.
        path: PathBuf,
        /// ffmpeg's messages.
        log: PathBuf,
        /// Frame size, px.
        size: (usize, usize),
        /// Frames written.
        frames: usize,
    },
    /// PNG files.
    Pngs {
        /// The folder.
        dir: PathBuf,
        /// The run folder (for the suggested ffmpeg command).
        out: PathBuf,
        /// Frame rate, frames/s.
        fps: f64,
        /// Frames written.
        frames: usize,
    },
}

impl VideoSink {
    /// Starts ffmpeg writing `dir/video.mp4` at `fps`, or, without ffmpeg,
    /// a `dir/frames/` folder.
    ///
    /// # Errors
    /// ffmpeg does not start, or the folder cannot be made.
    pub fn start(dir: &Path, width: usize, height: usize, fps: f64) -> Result<Self, VideoError> {
        Self::start_with(dir, width, height, fps, &[])
    }

    /// [`VideoSink::start`] with metadata of the MP4 (`title`, `comment`,
    /// and keys of implab's own, kept by `-movflags use_metadata_tags`).
    ///
    /// # Errors
    /// As [`VideoSink::start`].
    pub fn start_with(
        dir: &Path,
        width: usize,
        height: usize,
        fps: f64,
        metadata: &[(String, String)],
    ) -> Result<Self, VideoError> {
        let program = ffmpeg_program();
        if !ffmpeg_available(&program) {
            let frames = dir.join("frames");
            std::fs::create_dir_all(&frames).map_err(OutputError::io("creating", &frames))?;
            return Ok(VideoSink::Pngs {
                dir: frames,
                out: dir.to_path_buf(),
                fps,
                frames: 0,
            });
        }
        let path = dir.join("video.mp4");
        let partial = dir.join("video.partial.mp4");
        let log = dir.join("video.ffmpeg.log");
        let log_file = std::fs::File::create(&log).map_err(OutputError::io("creating", &log))?;
        let mut child = Command::new(&program)
            .args([
                "-y",
                "-loglevel",
                "error",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
            ])
            .args(["-s", &format!("{width}x{height}"), "-r", &format!("{fps}")])
            .args([
                "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "20",
            ])
            .args(metadata_args(metadata))
            .args([
                "-preset",
                "medium",
                "-movflags",
                "+faststart+use_metadata_tags",
                "-f",
                "mp4",
            ])
            .arg(&partial)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::from(log_file))
            .spawn()
            .map_err(|source| VideoError::Start {
                program: program.clone(),
                source,
            })?;
        let stdin = child.stdin.take();
        Ok(VideoSink::Ffmpeg {
            child,
            stdin,
            partial,
            path,
            log,
            size: (width, height),
            frames: 0,
        })
    }

    /// Writes one frame.
    ///
    /// # Errors
    /// A frame of the wrong size, ffmpeg gone, or a PNG that cannot be written.
    pub fn push(&mut self, frame: &Frame) -> Result<(), VideoError> {
        match self {
            VideoSink::Ffmpeg {
                stdin,
                size,
                frames,
                log,
                ..
            } => {
                if (frame.width, frame.height) != *size {
                    return Err(VideoError::FrameSize {
                        got: (frame.width, frame.height),
                        want: *size,
                    });
                }
                let pipe = stdin.as_mut().ok_or(VideoError::Closed)?;
                pipe.write_all(&frame.rgb())
                    .map_err(|source| VideoError::Pipe {
                        log: log.clone(),
                        source,
                    })?;
                *frames += 1;
            }
            VideoSink::Pngs { dir, frames, .. } => {
                frame.write_png(&dir.join(format!("frame_{:05}.png", *frames)))?;
                *frames += 1;
            }
        }
        Ok(())
    }

    /// Closes the video: waits for ffmpeg and moves the MP4 in place.
    ///
    /// # Errors
    /// No frame was recorded, or ffmpeg failed (its messages are quoted).
    pub fn finish(self) -> Result<VideoOutput, VideoError> {
        match self {
            VideoSink::Ffmpeg {
                mut child,
                stdin,
                partial,
                path,
                log,
                frames,
                ..
            } => {
                drop(stdin);
                let status = child.wait().map_err(VideoError::Wait)?;
                let messages = std::fs::read_to_string(&log).unwrap_or_default();
                if !status.success() || frames == 0 {
                    let _ = std::fs::remove_file(&partial);
                    return Err(VideoError::Ffmpeg {
                        path,
                        status,
                        frames,
                        messages: messages.trim().to_owned(),
                    });
                }
                std::fs::rename(&partial, &path).map_err(OutputError::io("writing", &path))?;
                let _ = std::fs::remove_file(&log);
                Ok(VideoOutput::Mp4 { path, frames })
            }
            VideoSink::Pngs {
                dir,
                out,
                fps,
                frames,
            } => {
                if frames == 0 {
                    return Err(VideoError::NoFrame);
                }
                let command = format!(
                    "ffmpeg -framerate {fps} -i {}/frame_%05d.png -c:v libx264 -pix_fmt yuv420p {}",
                    dir.display(),
                    out.join("video.mp4").display()
                );
                Ok(VideoOutput::Frames {
                    dir,
                    frames,
                    command,
                })
            }
        }
    }
}
