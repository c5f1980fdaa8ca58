//! Where a view's camera looks from (shared by the renderer and the
//! compositor).

use implab_mujoco::{BodyId, CameraId, SiteId};

/// Where the camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// A free camera orbiting a point (MuJoCo's `mjCAMERA_FREE`).
    Free {
        /// The point looked at, world frame, m.
        lookat_m: [f64; 3],
        /// Distance from the point, m.
        distance_m: f64,
        /// Azimuth about the world z axis, deg.
        azimuth_deg: f64,
        /// Elevation, deg (negative: looking down).
        elevation_deg: f64,
    },
    /// A free camera whose look-at point follows a body's subtree centre of
    /// mass (MuJoCo's `mjCAMERA_TRACKING`, which moves the point a fraction
    /// of the way each frame). The point starts at the centre of mass of the
    /// first frame, so every still of one state is the same and a video
    /// starts without a pan.
    Tracking {
        /// The body followed.
        body: BodyId,
        /// Distance from the point, m.
        distance_m: f64,
        /// Azimuth, deg.
        azimuth_deg: f64,
        /// Elevation, deg.
        elevation_deg: f64,
    },
    /// A free camera aimed at a site every frame, exactly (a close-up of the
    /// tool point that keeps the contact in the middle of the view).
    Follow {
        /// The site looked at.
        site: SiteId,
        /// Distance from it, m.
        distance_m: f64,
        /// Azimuth, deg.
        azimuth_deg: f64,
        /// Elevation, deg.
        elevation_deg: f64,
    },
    /// A camera defined in the MJCF (`<camera>`), `mjCAMERA_FIXED`.
    Fixed(CameraId),
}
