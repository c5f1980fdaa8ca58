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
    /// which it follows), `closeup` (the tool point from `closeup_distance_m`,
    /// followed), `wide` (the whole scene) or the name of a `<camera>` of the
    /// scene MJCF.
    #[serde(default = "default_camera")]
    pub camera: String,
    /// The point the free camera looks at, world frame (robot base), m
    /// (default: where the tool point is at the run's start).
    pub lookat_m: Option<[f64; 3]>,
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
    pub background: crate::Background,
    /// Several camera views side by side, each `width_px` × `height_px`
    /// (names as for `camera`; empty: the one view of `camera`).
    #[serde(default)]
    pub views: Vec<String>,
    /// Distance of the `closeup` camera from the tool point, m.
    #[serde(default = "default_closeup")]
    pub closeup_distance_m: f64,
    /// Simulated seconds per second of video (0.25: four times slower than
    /// real time); `fps` frames per second of video are taken.
    #[serde(default = "one")]
    pub playback_speed: f64,
    /// A panel under the views plotting the true normal force over the
    /// filmed time (with `controller.f_des_n` when force tracking), drawn as
    /// the video goes, with a cursor at the frame's time.
    #[serde(default)]
    pub force_plot: bool,
    /// The force panel's height, px (even; default: two thirds of `height_px`).
    pub plot_height_px: Option<usize>,
    /// Print the controller and the task's phase in the top-right corner.
    #[serde(default = "yes")]
    pub labels: bool,
    /// The controller's label (default: the inner and outer loops' names).
    pub label: Option<String>,
    /// The video's title in its metadata (default: the scenario's `name`).
    pub title: Option<String>,
}

fn default_camera() -> String {
    "free".into()
}
fn default_distance() -> f64 {
    1.2
}
fn default_closeup() -> f64 {
    0.35
}
fn one() -> f64 {
    1.0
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
fn default_background() -> crate::Background {
    crate::Background::Scene
}

impl Default for VideoSection {
    fn default() -> Self {
        VideoSection {
            camera: default_camera(),
            lookat_m: None,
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
            views: Vec::new(),
            closeup_distance_m: default_closeup(),
            playback_speed: 1.0,
            force_plot: false,
            plot_height_px: None,
            labels: true,
            label: None,
            title: None,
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
        v.validate_composition()?;
        if v.background == crate::Background::Transparent {
            return Err((
                "video.background".into(),
                "an MP4 has no transparency: scene or white (`implab snapshot --background \
                 transparent` makes transparent stills)"
                    .into(),
            ));
        }
        Ok(())
    }
}

impl VideoSection {
    /// The names of the camera views of a frame, left to right.
    #[must_use]
    pub fn view_names(&self) -> Vec<&str> {
        if self.views.is_empty() {
            vec![self.camera.as_str()]
        } else {
            self.views.iter().map(String::as_str).collect()
        }
    }

    /// The force panel's height, px (0 without the panel).
    #[must_use]
    pub fn plot_height(&self) -> usize {
        match (self.force_plot, self.plot_height_px) {
            (false, _) => 0,
            (true, Some(h)) => h,
            (true, None) => (self.height_px / 3 * 2).max(MIN_PLOT_PX),
        }
    }

    /// The size of a whole frame (views side by side, the panel under them), px.
    #[must_use]
    pub fn frame_size(&self) -> (usize, usize) {
        (
            self.width_px * self.view_names().len(),
            self.height_px + self.plot_height(),
        )
    }

    /// The keys of several views, slow motion and the force panel.
    fn validate_composition(&self) -> Result<(), Invalid> {
        let v = self;
        if v.views.len() > MAX_VIEWS {
            return Err((
                "video.views".into(),
                format!("at most {MAX_VIEWS} views, got {}", v.views.len()),
            ));
        }
        if let Some(i) = v.views.iter().position(|n| n.trim().is_empty()) {
            return Err((
                format!("video.views[{i}]"),
                "give free, tracking, closeup, wide or a camera name of the scene".into(),
            ));
        }
        // the close-up distance and the playback speed: their descriptions
        // ([`crate::schema::FIELDS`])
        if let Some(h) = v.plot_height_px {
            if !(MIN_PLOT_PX..=4096).contains(&h) || h % 2 != 0 {
                return Err((
                    "video.plot_height_px".into(),
                    format!("must be an even number of pixels from {MIN_PLOT_PX} to 4096, got {h}"),
                ));
            }
        }
        for (key, text) in [("video.label", &v.label), ("video.title", &v.title)] {
            if text
                .as_ref()
                .is_some_and(|t| t.contains('\0') || t.len() > 200)
            {
                return Err((key.into(), "at most 200 characters, without NUL".into()));
            }
        }
        Ok(())
    }
}

/// Most camera views of one frame.
pub const MAX_VIEWS: usize = 4;

/// The force panel's least height, px.
pub const MIN_PLOT_PX: usize = 96;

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
            bad(|v| v.background = crate::Background::Transparent),
            "video.background"
        );
        assert_eq!(bad(|v| v.plot_height_px = Some(97)), "video.plot_height_px");
        assert_eq!(bad(|v| v.views = vec![" ".into()]), "video.views[0]");
        assert_eq!(bad(|v| v.views = vec!["free".into(); 5]), "video.views");
        assert_eq!(bad(|v| v.label = Some("a\0b".into())), "video.label");
    }

    #[test]
    fn a_frame_holds_its_views_side_by_side_and_the_panel_under_them() {
        let mut v = VideoSection::default();
        assert_eq!(v.frame_size(), (640, 480));
        v.views = vec!["free".into(), "closeup".into()];
        v.force_plot = true;
        assert_eq!(v.view_names(), ["free", "closeup"]);
        assert_eq!(v.frame_size(), (1280, 480 + 320));
        v.height_px = 100;
        assert_eq!(v.plot_height(), MIN_PLOT_PX);
        v.plot_height_px = Some(200);
        assert_eq!(v.frame_size(), (1280, 300));
    }
}
