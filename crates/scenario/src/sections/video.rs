//! The `[video]` section of a scenario.

use serde::{Deserialize, Serialize};

use crate::error::Invalid;

/// `[video]`: how `implab run --video`, `implab snapshot` and
/// `implab sweep --video-runs` film the run. Every key has a default, so
/// `--video` works on a scenario without the section.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VideoSection {
    /// `free` (orbit `lookat_m` at `distance_m`, `azimuth_deg`,
    /// `elevation_deg`), `tracking` (the same orbit around the tracked body,
    /// which it follows) or the name of a `<camera>` of the scene MJCF.
    #[serde(default = "default_camera")]
    pub camera: String,
    /// The point the free camera looks at, world frame (robot base), m.
    #[serde(default = "default_lookat")]
    pub lookat_m: [f64; 3],
    /// Camera distance from the look-at point, m.
    #[serde(default = "default_distance")]
    pub distance_m: f64,
    /// Camera azimuth about the world z axis, deg.
    #[serde(default = "default_azimuth")]
    pub azimuth_deg: f64,
    /// Camera elevation, deg (negative: looking down).
    #[serde(default = "default_elevation")]
    pub elevation_deg: f64,
    /// The body a `tracking` camera follows (default: the body of the tool point).
    pub track_body: Option<String>,
    /// Image width, px (even, for H.264 in yuv420p; at most the scene's `offwidth`).
    #[serde(default = "default_width")]
    pub width_px: usize,
    /// Image height, px (even; at most the scene's `offheight`).
    #[serde(default = "default_height")]
    pub height_px: usize,
    /// Frame rate, frames per second of simulated time (at most the control rate).
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// Simulated time of the first frame, s.
    #[serde(default)]
    pub start_s: f64,
    /// Simulated time after which no frame is taken, s (default: the end of the run).
    pub end_s: Option<f64>,
    /// Draw MuJoCo's contact points (the tool and robot against the dinnerware).
    #[serde(default)]
    pub contact_points: bool,
    /// Draw MuJoCo's contact forces (scaled by the scene's `<visual><map force/>`, m/N).
    #[serde(default)]
    pub contact_forces: bool,
    /// Draw the table surface force on the tool pad (implab's spring–damper,
    /// not a MuJoCo contact) as an arrow, with the contact-force scale.
    #[serde(default)]
    pub surface_force: bool,
    /// Print the simulated time and the true normal force in the top-left corner.
    #[serde(default = "yes")]
    pub overlay: bool,
    /// `scene` (the scene's sky) or `white`.
    #[serde(default = "default_background")]
    pub background: String,
}

fn default_camera() -> String {
    "free".into()
}
fn default_lookat() -> [f64; 3] {
    [0.6, 0.05, 0.1]
}
fn default_distance() -> f64 {
    2.4
}
fn default_azimuth() -> f64 {
    120.0
}
fn default_elevation() -> f64 {
    -25.0
}
fn default_width() -> usize {
    640
}
fn default_height() -> usize {
    480
}
fn default_fps() -> f64 {
    30.0
}
fn yes() -> bool {
    true
}
fn default_background() -> String {
    "scene".into()
}

impl Default for VideoSection {
    fn default() -> Self {
        VideoSection {
            camera: default_camera(),
            lookat_m: default_lookat(),
            distance_m: default_distance(),
            azimuth_deg: default_azimuth(),
            elevation_deg: default_elevation(),
            track_body: None,
            width_px: default_width(),
            height_px: default_height(),
            fps: default_fps(),
            start_s: 0.0,
            end_s: None,
            contact_points: false,
            contact_forces: false,
            surface_force: false,
            overlay: true,
            background: default_background(),
        }
    }
}

impl VideoSection {
    /// Checks what the section's description does not (each value's sign
    /// and range: [`crate::schema::FIELDS`]): a camera named, even image
    /// sizes, the last frame after the first, a background an MP4 can have.
    ///
    /// # Errors
    /// `(key, message)` of the first bad value.
    pub fn validate(&self) -> Result<(), Invalid> {
        let v = self;
        if v.camera.trim().is_empty() {
            return Err((
                "video.camera".into(),
                "give free, tracking or a camera name of the scene".into(),
            ));
        }
        for (key, px) in [
            ("video.width_px", v.width_px),
            ("video.height_px", v.height_px),
        ] {
            if px % 2 != 0 {
                return Err((
                    key.into(),
                    format!("must be an even number of pixels (H.264 in yuv420p), got {px}"),
                ));
            }
        }
        if let Some(end) = v.end_s {
            if !(end.is_finite() && end > v.start_s) {
                return Err((
                    "video.end_s".into(),
                    format!("must be after start_s = {} s, got {end}", v.start_s),
                ));
            }
        }
        match v.background.as_str() {
            "scene" | "white" => {}
            "transparent" => {
                return Err((
                    "video.background".into(),
                    "an MP4 has no transparency: scene or white (`implab snapshot --background \
                 transparent` makes transparent stills)"
                        .into(),
                ))
            }
            other => {
                return Err((
                    "video.background".into(),
                    format!("unknown background `{other}`; one of scene, white"),
                ))
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_their_key() {
        VideoSection::default().validate().unwrap();
        let bad = |f: fn(&mut VideoSection)| {
            let mut v = VideoSection::default();
            f(&mut v);
            v.validate().unwrap_err().0
        };
        // the values' signs and ranges: the schema's tests
        assert_eq!(bad(|v| v.width_px = 641), "video.width_px");
        assert_eq!(bad(|v| v.end_s = Some(0.0)), "video.end_s");
        assert_eq!(
            bad(|v| v.background = "transparent".into()),
            "video.background"
        );
    }
}
