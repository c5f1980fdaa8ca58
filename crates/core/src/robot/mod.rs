//! The robot check: a robot's MJCF (what MuJoCo simulates) and URDF (what
//! the controller believes) proven to describe the same arm, and every name
//! of its `[robot]` section proven to be the kind of thing it claims to be,
//! before anything runs.
//!
//! One line per check, each to a stated tolerance (the constants below),
//! naming the first joint, link, sensor or geom that differs and by how much:
//! - [`names`]: every name is in both files and of the right kind (a name of
//!   another kind is named with the kind it is; the `force`/`torque` sensors
//!   on the sensing site, the flange the body the last joint moves with the
//!   tool mounted below it, the tool pad a box of the tool with the tool
//!   point at the centre of its face, the joints the URDF's and the MJCF's
//!   movable joints from the base to the tool point, in order);
//! - [`joints`]: joint types, axes (world frame, at the zero pose) and limits;
//! - [`kinematics`]: the base frame, and the flange, the sensing frame and the
//!   tool point over [`POSES`] seeded random poses within the joint limits;
//! - [`inertia`]: mass, centre of mass and inertia of every moving body the
//!   controller models (a URDF link with the links fixed to it against the
//!   MJCF bodies its joint moves, with the bodies welded to them), and the
//!   gravity torques at the same poses;
//! - [`collision`]: the tool's geoms against the environment's surface bodies,
//!   by MuJoCo 2.2's own rules (contact bits, same or parent body, exclusions,
//!   explicit pairs);
//! - [`start`]: the start pose within both files' limits, the task axes
//!   movable there, and (for a scenario) every planned pose within reach.
//!
//! [`check_description`] checks a robot description (`robot.toml`),
//! [`check_scenario`] a scenario's robot and task; [`ensure_fit`] runs the
//! same checks before every run, once per distinct model files and names in
//! a process, and refuses a robot that fails them.

pub mod collision;
pub mod inertia;
pub mod joints;
pub mod kinematics;
pub mod names;
pub mod start;

/// The URDF parser whose [`urdf_rs::Robot`] a [`Subject`] holds.
pub use urdf_rs;

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use implab_control::Chain;
use implab_mujoco::{Data, Model};
use implab_scenario::{RobotSection, Scenario, ScenarioError};
use implab_sim::{EnvKind, Scene};
use nalgebra::SVector;

/// Frame positions (forward kinematics, joint anchors, the base frame), m.
pub const POS_TOL_M: f64 = 1e-5;
/// Frame orientations and joint axes, rad.
pub const ROT_TOL_RAD: f64 = 1e-5;
/// Joint limits, rad (m for a slide joint).
pub const LIMIT_TOL: f64 = 1e-5;
/// Body masses, relative.
pub const MASS_TOL_REL: f64 = 1e-4;
/// Centres of mass, m.
pub const COM_TOL_M: f64 = 1e-5;
/// Inertia tensors about the centre of mass, relative to the body's largest
/// principal moment (MuJoCo keeps a `fullinertia` as principal moments and
/// axes from an iterative eigen-solver: a few 1e-8 relative).
pub const INERTIA_TOL_REL: f64 = 1e-4;
/// Inertia tensors, absolute floor for nearly massless bodies, kg·m².
pub const INERTIA_TOL_KG_M2: f64 = 1e-9;
/// Gravity torques, relative to the largest gravity torque over the poses.
pub const GRAVITY_TOL_REL: f64 = 1e-4;
/// Gravity torques, absolute floor, N·m (N).
pub const GRAVITY_TOL_NM: f64 = 1e-6;
/// Random poses of the forward-kinematics and gravity checks.
pub const POSES: usize = 200;
/// The seed of the random poses.
pub const SEED: u64 = 23;
/// Largest condition number of the task Jacobian at the start pose: where the
/// controllers switch to their damped inverse
/// ([`implab_control::tdc::DEFAULT_COND_MAX`]).
pub const COND_MAX: f64 = implab_control::tdc::DEFAULT_COND_MAX;

/// The outcome of one check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Passed, to its tolerance.
    Ok,
    /// Failed: the line says where and by how much.
    Fail,
    /// Not run: a check it needs failed, or it does not apply.
    Skip,
}

/// One line of a robot check.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckLine {
    /// The check's name (`joint axes`, `fk tool point`, `pad collisions`, …).
    pub check: &'static str,
    /// Its outcome.
    pub status: Status,
    /// What was measured, against what tolerance; where it failed, the first
    /// joint, link, sensor or geom that differs and by how much.
    pub detail: String,
}

impl CheckLine {
    /// A passed check.
    #[must_use]
    pub fn ok(check: &'static str, detail: String) -> Self {
        Self {
            check,
            status: Status::Ok,
            detail,
        }
    }
    /// A failed check.
    #[must_use]
    pub fn fail(check: &'static str, detail: String) -> Self {
        Self {
            check,
            status: Status::Fail,
            detail,
        }
    }
    /// A check not run, and why.
    #[must_use]
    pub fn skip(check: &'static str, detail: String) -> Self {
        Self {
            check,
            status: Status::Skip,
            detail,
        }
    }
    /// Passed or failed by `ok`.
    #[must_use]
    pub fn judged(check: &'static str, ok: bool, detail: String) -> Self {
        if ok {
            Self::ok(check, detail)
        } else {
            Self::fail(check, detail)
        }
    }
}

/// The report of a robot check: one line per check.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// The checks, in the order they ran.
    pub lines: Vec<CheckLine>,
}

impl Report {
    /// Whether no check failed.
    #[must_use]
    pub fn passed(&self) -> bool {
        self.failures().next().is_none()
    }

    /// The failed checks.
    pub fn failures(&self) -> impl Iterator<Item = &CheckLine> {
        self.lines.iter().filter(|l| l.status == Status::Fail)
    }

    /// The line of a check, by name.
    #[must_use]
    pub fn line(&self, check: &str) -> Option<&CheckLine> {
        self.lines.iter().find(|l| l.check == check)
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for l in &self.lines {
            let s = match l.status {
                Status::Ok => "ok",
                Status::Fail => "FAIL",
                Status::Skip => "skip",
            };
            writeln!(f, "{s:<5} {:<15} {}", l.check, l.detail)?;
        }
        Ok(())
    }
}

/// What a check works on: the robot's names and its two models.
pub struct Subject<'a> {
    /// The `[robot]` section.
    pub robot: &'a RobotSection,
    /// The MJCF, as loaded from its file (no scenario edits).
    pub model: Arc<Model>,
    /// The MJCF file.
    pub mjcf: &'a Path,
    /// The URDF file.
    pub urdf_path: &'a Path,
    /// The URDF, parsed.
    pub urdf: urdf_rs::Robot,
    /// The environment the robot works in.
    pub env: EnvKind,
}

impl Subject<'_> {
    /// The MJCF file's name, for messages.
    fn mjcf_name(&self) -> String {
        file_name(self.mjcf)
    }
    /// The URDF file's name, for messages.
    fn urdf_name(&self) -> String {
        file_name(self.urdf_path)
    }
}

/// A file's name without its folder.
fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
}

/// Why a robot could not be checked at all.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotCheckError {
    /// The robot description or scenario file is bad (it names the key).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The MJCF does not load (MuJoCo's message names the file).
    #[error(transparent)]
    Model(#[from] implab_mujoco::MjError),
    /// The URDF does not parse.
    #[error("{}: {message}", path.display())]
    Urdf {
        /// The URDF.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
}

/// A robot description (`robot.toml`): its `[robot]` section and its MJCF
/// and URDF files, resolved against the description's folder.
///
/// # Errors
/// [`ScenarioError`] naming the file and key: unreadable, not TOML, no
/// `[robot]`, a key of the wrong type or missing.
pub fn read_description(path: &Path) -> Result<(RobotSection, PathBuf, PathBuf), ScenarioError> {
    let text = implab_scenario::document::read_text(path)?;
    let doc: toml::Table =
        toml::from_str(&text).map_err(|e| implab_scenario::error::toml_error(path, &text, &e))?;
    let robot = doc
        .get("robot")
        .and_then(toml::Value::as_table)
        .ok_or_else(|| ScenarioError {
            path: path.to_path_buf(),
            line: None,
            message: "a robot description needs a [robot] section".into(),
        })?;
    let mut wrapped = toml::Table::new();
    wrapped.insert("robot".into(), toml::Value::Table(robot.clone()));
    #[derive(serde::Deserialize)]
    struct Wrapped {
        robot: RobotSection,
    }
    let w: Wrapped = implab_scenario::deserialize_doc(&wrapped)
        .map_err(|(k, m)| implab_scenario::key_error(path, &text, &k, m))?;
    let (mjcf, urdf) =
        implab_scenario::document::model_files(path, &text, &w.robot.mjcf, &w.robot.urdf)?;
    Ok((w.robot, mjcf, urdf))
}

/// Whether a TOML file is a robot description rather than a scenario: it
/// holds only the sections a description may give
/// ([`implab_scenario::document::DESCRIPTION_SECTIONS`]) and names no
/// description of its own.
#[must_use]
pub fn is_description(doc: &toml::Table) -> bool {
    let sections = implab_scenario::document::DESCRIPTION_SECTIONS;
    doc.keys().all(|k| sections.contains(&k.as_str()))
        && doc
            .get("robot")
            .and_then(toml::Value::as_table)
            .is_some_and(|r| !r.contains_key("description"))
}

/// The environment a robot description's scene holds: a `table` body makes
/// it a table, a `ring` body a ring, else free space.
#[must_use]
pub fn scene_environment(model: &Model) -> EnvKind {
    if model.body("table").is_ok() {
        EnvKind::Table
    } else if model.body("ring").is_ok() {
        EnvKind::Ring
    } else {
        EnvKind::FreeSpace
    }
}

/// Checks a robot description: every check but the task's reach (a
/// description has no task).
///
/// # Errors
/// [`RobotCheckError`] if the description, the MJCF or the URDF cannot be
/// read at all (a mismatch is a failed line of the report, not an error).
pub fn check_description(path: &Path) -> Result<Report, RobotCheckError> {
    let (robot, mjcf, urdf) = read_description(path)?;
    let model = Arc::new(Model::from_xml(&mjcf)?);
    let env = scene_environment(&model);
    let s = subject(&robot, model, &mjcf, &urdf, env)?;
    Ok(check(&s))
}

/// Checks a scenario's robot (as [`check_description`]) and then the reach
/// of its task's planned poses from its start pose.
///
/// # Errors
/// As [`check_description`].
pub fn check_scenario(sc: &Scenario) -> Result<Report, RobotCheckError> {
    let model = Arc::new(Model::from_xml(&sc.scene_path)?);
    let mut report = check_loaded(sc, model)?;
    let line = if report.passed() {
        start::task_reach(sc)
    } else {
        CheckLine::skip("task reach", "needs the checks above".into())
    };
    report.lines.push(line);
    Ok(report)
}

/// The checks of a scenario's robot on its scene as loaded from its file.
fn check_loaded(sc: &Scenario, model: Arc<Model>) -> Result<Report, RobotCheckError> {
    let env = env_of(sc);
    let s = subject(&sc.raw.robot, model, &sc.scene_path, &sc.urdf_path, env)?;
    Ok(check(&s))
}

/// The environment a scenario names.
fn env_of(sc: &Scenario) -> EnvKind {
    match sc.raw.environment {
        implab_scenario::EnvironmentKind::Table => EnvKind::Table,
        implab_scenario::EnvironmentKind::Ring => EnvKind::Ring,
        implab_scenario::EnvironmentKind::FreeSpace => EnvKind::FreeSpace,
    }
}

/// The subject of a check, with its URDF parsed.
fn subject<'a>(
    robot: &'a RobotSection,
    model: Arc<Model>,
    mjcf: &'a Path,
    urdf_path: &'a Path,
    env: EnvKind,
) -> Result<Subject<'a>, RobotCheckError> {
    let urdf = urdf_rs::read_file(urdf_path).map_err(|e| RobotCheckError::Urdf {
        path: urdf_path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(Subject {
        robot,
        model,
        mjcf,
        urdf_path,
        urdf,
        env,
    })
}

/// Every check of a robot (not the task's reach), in order; a check whose
/// inputs failed is skipped.
#[must_use]
pub fn check(s: &Subject<'_>) -> Report {
    let mut lines = Vec::new();
    let scene = names::mjcf_names(s, &mut lines);
    let urdf_ok = names::urdf_names(s, &mut lines);
    names::sensors_and_tool(s, &mut lines);
    collision::pad_collisions(s, scene.as_ref(), &mut lines);
    match (&scene, urdf_ok) {
        (Some(scene), true) => {
            let n = scene.joints.len();
            let arm = match n {
                2 => arm_checks::<2>(s, scene),
                3 => arm_checks::<3>(s, scene),
                4 => arm_checks::<4>(s, scene),
                5 => arm_checks::<5>(s, scene),
                6 => arm_checks::<6>(s, scene),
                7 => arm_checks::<7>(s, scene),
                _ => vec![CheckLine::fail(
                    "joint order",
                    format!("{n} joints: implab drives 2 to 7"),
                )],
            };
            lines.extend(arm);
        }
        _ => {
            for c in ARM_CHECKS {
                lines.push(CheckLine::skip(
                    c,
                    "needs every name in both files (above)".into(),
                ));
            }
        }
    }
    Report { lines }
}

/// The checks that compare the two models joint by joint.
const ARM_CHECKS: [&str; 11] = [
    "joint order",
    "joint types",
    "joint axes",
    "joint limits",
    "base frame",
    "fk flange",
    "fk sensor",
    "fk tool point",
    "inertials",
    "gravity",
    "start pose",
];

/// The URDF chains of an `N`-joint arm: base to tool point, to the sensing
/// frame and to the flange.
pub struct Chains<const N: usize> {
    /// Base link to the tool point.
    pub tool: Chain<N>,
    /// Base link to the sensing frame.
    pub sensor: Chain<N>,
    /// Base link to the flange.
    pub flange: Chain<N>,
}

/// The comparisons of an `N`-joint arm, joint by joint and pose by pose.
fn arm_checks<const N: usize>(s: &Subject<'_>, scene: &Scene) -> Vec<CheckLine> {
    let r = s.robot;
    let chain = |tip: &str| Chain::<N>::from_robot(&s.urdf, &r.base, tip);
    let chains = match (
        chain(&r.tool_point),
        chain(&r.sensor_site),
        chain(&r.flange),
    ) {
        (Ok(tool), Ok(sensor), Ok(flange)) => Chains {
            tool,
            sensor,
            flange,
        },
        (a, b, c) => {
            let e = [a.err(), b.err(), c.err()].into_iter().flatten().next();
            let mut lines = vec![CheckLine::fail(
                "joint order",
                format!(
                    "{}: the controller's chains do not build: {}",
                    s.urdf_name(),
                    e.map(|e| e.to_string()).unwrap_or_default()
                ),
            )];
            for c in &ARM_CHECKS[1..] {
                lines.push(CheckLine::skip(c, "needs the chains".into()));
            }
            return lines;
        }
    };
    let mut lines = vec![joints::order(s, scene)];
    lines.push(joints::types(s, scene, &chains.tool));
    lines.push(joints::axes(s, scene, &chains.tool));
    lines.push(joints::limits(s, scene, &chains.tool));
    lines.extend(kinematics::frames(s, scene, &chains));
    lines.extend(inertia::bodies_and_gravity(s, scene, &chains.tool));
    lines.push(start::start_pose(s, scene, &chains.tool));
    lines
}

/// `n` seeded random poses inside the URDF's joint limits (a joint without
/// finite limits over one turn), rad (m).
#[must_use]
pub fn random_poses<const N: usize>(chain: &Chain<N>, n: usize) -> Vec<SVector<f64, N>> {
    let mut rng = implab_sim::rng::Rng::new(SEED);
    let limits = chain.joint_limits();
    (0..n)
        .map(|_| {
            SVector::from_fn(|i, _| {
                let l = limits[i];
                let (lo, hi) = if l.lower.is_finite() && l.upper.is_finite() {
                    (l.lower, l.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                lo + (hi - lo) * rng.unit()
            })
        })
        .collect()
}

/// A state of the MJCF with the robot's joints at `q` (everything else at
/// the model's reference) and its kinematics computed.
pub(crate) fn pose<const N: usize>(data: &mut Data, scene: &Scene, q: &SVector<f64, N>) {
    data.reset();
    for (i, &a) in scene.qpos_adr.iter().enumerate() {
        data.qpos_mut()[a] = q[i];
    }
    data.kinematics();
}

/// Runs the robot check of a scenario's robot before its run, once per
/// distinct model files (their paths and contents, with the MJCF's includes)
/// and `[robot]` section in this process; `base` is the scene as loaded from
/// its file.
///
/// # Errors
/// A [`ScenarioError`] naming the scenario and every failed check (and that
/// `implab robot check` prints the whole report).
pub fn ensure_fit(sc: &Scenario, base: &Model) -> Result<(), ScenarioError> {
    static CHECKED: OnceLock<Mutex<HashMap<u64, Result<(), String>>>> = OnceLock::new();
    let key = fit_key(sc);
    let cache = CHECKED.get_or_init(|| Mutex::new(HashMap::new()));
    let known = cache.lock().ok().and_then(|c| c.get(&key).cloned());
    let verdict = match known {
        Some(v) => v,
        None => {
            let v = match check_loaded(sc, Arc::new(base.clone())) {
                Ok(report) if report.passed() => Ok(()),
                Ok(report) => Err(report
                    .failures()
                    .map(|l| format!("\n  FAIL {:<15} {}", l.check, l.detail))
                    .collect::<String>()),
                Err(e) => Err(format!("\n  {e}")),
            };
            if let Ok(mut c) = cache.lock() {
                c.insert(key, v.clone());
            }
            v
        }
    };
    verdict.map_err(|failed| ScenarioError {
        path: sc.path.clone(),
        line: None,
        message: format!(
            "the robot fails its checks: its MJCF and URDF must describe one arm and its \
             names be what they claim (`implab robot check {}` prints every check):{failed}",
            sc.path.display()
        ),
    })
}

/// The cache key of a scenario's robot check: the `[robot]` section, the
/// environment, and the model files' paths and contents (the MJCF with every
/// file it includes).
fn fit_key(sc: &Scenario) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{:?}", sc.raw.robot).hash(&mut h);
    env_of(sc).to_string().hash(&mut h);
    sc.urdf_path.hash(&mut h);
    std::fs::read(&sc.urdf_path).ok().hash(&mut h);
    let mut files = vec![sc.scene_path.clone()];
    let mut seen = std::collections::BTreeSet::new();
    while let Some(f) = files.pop() {
        if !seen.insert(f.clone()) {
            continue;
        }
        f.hash(&mut h);
        let text = std::fs::read_to_string(&f).ok();
        text.hash(&mut h);
        let dir = f.parent().map(Path::to_path_buf).unwrap_or_default();
        for inc in text.iter().flat_map(|t| includes(t)) {
            files.push(dir.join(inc));
        }
    }
    h.finish()
}

/// The files an MJCF text includes (`<include file="…"/>`).
fn includes(text: &str) -> Vec<String> {
    text.split("<include")
        .skip(1)
        .filter_map(|rest| {
            let rest = &rest[rest.find("file")?..];
            let q = rest.find(['"', '\''])?;
            let quote = rest[q..].chars().next()?;
            let body = &rest[q + 1..];
            Some(body[..body.find(quote)?].to_string())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn includes_are_found_in_either_quote() {
        let t = r#"<mujoco><include file="a.xml"/> <include  file='b/c.xml' /></mujoco>"#;
        assert_eq!(includes(t), vec!["a.xml".to_string(), "b/c.xml".into()]);
    }

    #[test]
    fn a_description_holds_only_description_sections() {
        let d: toml::Table = toml::from_str("[robot]\nmjcf = \"a\"\n[joint]\n").unwrap();
        assert!(is_description(&d));
        let s: toml::Table = toml::from_str("task = \"press_and_hold\"\n[robot]\n").unwrap();
        assert!(!is_description(&s));
        let s: toml::Table = toml::from_str("[robot]\ndescription = \"r.toml\"\n").unwrap();
        assert!(!is_description(&s));
    }
}
