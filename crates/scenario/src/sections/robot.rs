//! `[robot]`: the arm, its model files, the names in them, its task axes.

use std::path::PathBuf;

use implab_control::{TaskRow, TaskRows};
use serde::{Deserialize, Serialize};

/// `[robot]`: the arm, its model files and the names in them. Every key may
/// come from the robot description file that `description` names (a
/// robot's `robot.toml` beside its models); a key given here wins.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// The robot description file the other keys default from, relative to
    /// the scenario file (already merged in when the scenario is parsed).
    pub description: Option<PathBuf>,
    /// The MJCF MuJoCo simulates (the robot in its scene), relative to the
    /// scenario file (or to the description file that gives it).
    pub mjcf: PathBuf,
    /// The URDF the controller believes, relative as `mjcf`.
    pub urdf: PathBuf,
    /// Joints the controller drives, base to flange: 2 to 7 (the MJCF's
    /// joints and the URDF's movable joints of the same names).
    pub joints: Vec<String>,
    /// The MJCF's torque actuators (`<motor>`), one per joint, same order.
    pub actuators: Vec<String>,
    /// The root body of the MJCF robot and root link of the URDF.
    pub base: String,
    /// The last arm body (MJCF) that carries the force/torque sensor.
    pub flange: String,
    /// The MJCF site and the URDF link of the sensing frame.
    pub sensor_site: String,
    /// The MJCF `<force>` sensor at the sensing site.
    pub force_sensor: String,
    /// The MJCF `<torque>` sensor at the sensing site.
    pub torque_sensor: String,
    /// The first body (MJCF) and link (URDF) beyond the sensor: the tool.
    pub tool_body: String,
    /// The tool's contact pad, an MJCF box geom: required at a table, where
    /// the table surface acts on it (elsewhere the environment acts on the
    /// tool point).
    pub tool_pad: Option<String>,
    /// The MJCF site and the URDF link of the tool point.
    pub tool_point: String,
    /// The MJCF keyframe the run starts from.
    pub keyframe: String,
    /// The Cartesian axes the controller regulates, from `x`, `y`, `z` (m)
    /// and `rx`, `ry`, `rz` (rad), base frame; with `posture_joints`, one
    /// task coordinate per joint (the task Jacobian is square).
    pub task_axes: Vec<TaskAxis>,
    /// The redundancy of an arm with more joints than task axes: these joints
    /// (names from `joints`) are held at their posture, one task coordinate
    /// each (`implab_control::task`: task augmentation with joint
    /// coordinates). Default none.
    #[serde(default)]
    pub posture_joints: Vec<String>,
    /// The posture of `posture_joints`, rad, one per posture joint (default:
    /// their start positions).
    pub posture_q_rad: Option<Vec<f64>>,
    /// Start joint positions, rad (default: the keyframe's).
    pub start_q_rad: Option<Vec<f64>>,
    /// Encoder counts per motor turn, one per joint; 0 (or none given) is an
    /// ideal encoder: the true joint position and velocity.
    #[serde(default)]
    pub encoder_counts_per_turn: Vec<u64>,
    /// Gear ratio, motor turns per joint turn, one per joint (default 1): the
    /// joint-side encoder step is 2π/(counts · gear) rad.
    #[serde(default)]
    pub gear_ratio: Vec<f64>,
    /// White position noise of every encoder reading, joint side, rad (default 0).
    #[serde(default)]
    pub encoder_noise_rad: f64,
    /// Standard deviation of the encoders' sample-time jitter, s (default 0):
    /// a reading is of the state at t + δ.
    #[serde(default)]
    pub encoder_jitter_s: f64,
    /// Cut-off of a first-order low-pass on the drive's velocity estimate (the
    /// backward difference of the readings), Hz (default none).
    pub encoder_velocity_lowpass_hz: Option<f64>,
}

/// One Cartesian task axis: a translation (m) or a rotation (rad) about a
/// base-frame axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskAxis {
    /// Translation along x.
    X,
    /// Translation along y.
    Y,
    /// Translation along z.
    Z,
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
}

impl crate::kinds::Setting for TaskAxis {
    fn all() -> &'static [Self] {
        &[
            TaskAxis::X,
            TaskAxis::Y,
            TaskAxis::Z,
            TaskAxis::Rx,
            TaskAxis::Ry,
            TaskAxis::Rz,
        ]
    }
    fn key(self) -> &'static str {
        ["x", "y", "z", "rx", "ry", "rz"][self.row()]
    }
    fn label(self) -> &'static str {
        self.key()
    }
}

impl TaskAxis {
    /// The axis' row in a twist or wrench `[linear; angular]`.
    #[must_use]
    pub fn row(self) -> usize {
        self as usize
    }
}

impl RobotSection {
    /// The joint encoders (validated: one count and gear per joint, or none):
    /// `None` when every encoder is ideal (the true joint state, as before
    /// encoders existed), else one configuration per joint.
    #[must_use]
    pub fn encoders(&self) -> Option<Vec<implab_sim::EncoderConfig>> {
        use implab_sim::{EncoderConfig, VelocityEstimate};
        let n = self.n_joints();
        let configs: Vec<EncoderConfig> = (0..n)
            .map(|i| EncoderConfig {
                counts_per_motor_turn: self.encoder_counts_per_turn.get(i).copied().unwrap_or(0),
                gear_ratio: self.gear_ratio.get(i).copied().unwrap_or(1.0),
                noise_std_rad: self.encoder_noise_rad,
                jitter_std_s: self.encoder_jitter_s,
                velocity: match self.encoder_velocity_lowpass_hz {
                    Some(f) => VelocityEstimate::Difference {
                        lowpass_cutoff_hz: Some(f),
                    },
                    None => VelocityEstimate::Auto,
                },
            })
            .collect();
        (!configs.iter().all(EncoderConfig::is_ideal)).then_some(configs)
    }

    /// The names the simulation resolves in the MJCF.
    #[must_use]
    pub fn names(&self) -> implab_sim::RobotNames {
        implab_sim::RobotNames {
            joints: self.joints.clone(),
            actuators: self.actuators.clone(),
            base: self.base.clone(),
            flange: self.flange.clone(),
            sensor_site: self.sensor_site.clone(),
            force_sensor: self.force_sensor.clone(),
            torque_sensor: self.torque_sensor.clone(),
            tool_body: self.tool_body.clone(),
            tool_pad: self.tool_pad.clone(),
            tool_point: self.tool_point.clone(),
            keyframe: self.keyframe.clone(),
        }
    }

    /// Number of joints.
    #[must_use]
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// The task rows: the Cartesian `task_axes`, then the `posture_joints`
    /// held at `posture_q_rad` (default: their positions in `q_start_rad`, rad).
    ///
    /// # Panics
    /// If `N` is not the joint count (validation checked the lengths agree
    /// and the posture joints are among the joints).
    #[must_use]
    pub fn task_rows<const N: usize>(&self, q_start_rad: &[f64; N]) -> TaskRows<N> {
        let na = self.task_axes.len();
        TaskRows::from(std::array::from_fn(|i| {
            if i < na {
                return TaskRow::Cartesian(self.task_axes[i].row());
            }
            let k = i - na;
            let joint = self
                .joints
                .iter()
                .position(|j| *j == self.posture_joints[k])
                .expect("validated: a posture joint is one of the joints");
            let q_rad = self
                .posture_q_rad
                .as_ref()
                .map_or(q_start_rad[joint], |p| p[k]);
            TaskRow::Posture { joint, q_rad }
        }))
    }
}
