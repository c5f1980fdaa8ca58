//! Sleeping dinnerware: a dish at rest that nothing robot-side can reach
//! within the next control period takes no part in the physics.
//!
//! MuJoCo 2.2.2 has no sleeping and solves one monolithic constraint system,
//! so resting dishes cost most of every step although the tool rarely comes
//! near them. [`Plant`](crate::Plant) puts them to sleep itself:
//!
//! - **Falling asleep.** A dish whose linear speed stays below
//!   [`SleepParams::lin_speed_m_s`] and angular speed below
//!   [`SleepParams::ang_speed_rad_s`] for [`SleepParams::rest_time_s`] sleeps
//!   once its bounding sphere is farther than twice the reach distance (below)
//!   from every robot, tool and awake-dish geom. A sleeping dish's geoms
//!   collide with nothing (their contact bits are zeroed in the run's own
//!   model copy) and its free joint is pinned: its pose is restored and its
//!   velocity zeroed after every physics step, so it neither drifts nor falls.
//! - **Waking.** Before every control tick the bounding sphere of each robot
//!   and tool geom (`geom_rbound` about `geom_xpos`) is tested against each
//!   sleeping dish's sphere. The reach distance is `v_max · 2L + margin`, where
//!   `v_max = Σ_i |q̇_i| · R_i` bounds the speed of every point of every robot
//!   geom (`R_i`: the farthest robot geom surface from joint `i`'s anchor);
//!   an awake dish reaches `(|v| + |ω| r) · 2L + margin`. A dish within reach
//!   wakes before any contact can form (MuJoCo's contacts start at zero
//!   distance); resetting the plant or setting its state wakes every dish.
//! - **Skipping the test.** While every dish sleeps, a full test leaves a
//!   distance: the smallest robot–dish gap less the margin. Each later tick
//!   uses up `V · 2L` of it, `V = Σ_i |q̇_i| · R̄_i` with `R̄_i` the farthest
//!   any robot point can be from joint `i`'s anchor in any configuration (a
//!   bound at least the per-geom one above, for a serial chain of hinges);
//!   the test is skipped while what is used, with this tick's reach, stays
//!   below what was left, since it would then wake nothing. The decisions are
//!   those of a test on every tick ([`SleepParams::test_every_tick`]; a test
//!   holds the two runs equal bit for bit).
//! - **Robot-only stepping.** While every dish sleeps, the plant steps a
//!   second model compiled from the same scene without the dish bodies (the
//!   robot's dynamics do not couple to contact-free free bodies), with the
//!   same edits; collision detection is switched off there when no robot geom
//!   can touch anything else. The robot state is copied across on sleep and
//!   wake, so the robot sees one continuous trajectory.
//!
//! Every decision depends on the state alone: a run with sleeping is as
//! deterministic as one without.

use std::path::Path;

use implab_mujoco::{BodyId, Data, GeomId, JointId, Model};
use nalgebra::Vector3;

use crate::scene::{GeomRole, Scene};
use crate::SimError;

/// When dishes fall asleep and how early they wake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SleepParams {
    /// Speed of the dish's body origin below which it counts as at rest, m/s.
    pub lin_speed_m_s: f64,
    /// Angular speed below which it counts as at rest, rad/s.
    pub ang_speed_rad_s: f64,
    /// How long a dish must stay at rest before it may sleep, s.
    pub rest_time_s: f64,
    /// Safety distance added to every reach test, m.
    pub margin_m: f64,
    /// Run the full distance test on every control tick, instead of only
    /// when the distance left by the last one may have been used up (the
    /// same decisions, slower; for checking that claim).
    pub test_every_tick: bool,
}

impl Default for SleepParams {
    fn default() -> Self {
        SleepParams {
            lin_speed_m_s: 2e-4,
            ang_speed_rad_s: 2e-3,
            rest_time_s: 0.1,
            margin_m: 0.01,
            test_every_tick: false,
        }
    }
}

/// How much of the dinnerware sleeps, and how much of the run it slept.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SleepStats {
    /// Dishes asleep now.
    pub asleep: usize,
    /// Whether the robot-only model is stepped now.
    pub robot_only: bool,
    /// Control ticks stepped on the robot-only model so far.
    pub robot_only_ticks: u64,
    /// Control ticks so far.
    pub ticks: u64,
    /// Times a dish woke up.
    pub wakes: u64,
    /// Control ticks whose distance test was skipped, the last full test
    /// having left enough distance (see [`SleepParams::test_every_tick`]).
    pub skipped_tests: u64,
}

/// The sleep state of one dish.
#[derive(Debug, Clone)]
pub(crate) struct DishSleep {
    pub body: BodyId,
    pub qpos_adr: usize,
    pub dof_adr: usize,
    /// The dish's geoms with their contact bits as built.
    pub geoms: Vec<(GeomId, i32, i32)>,
    /// The dish's geoms as solids for the distance test.
    pub shapes: Vec<Solid>,
    pub asleep: bool,
    pub rest_s: f64,
    pub pinned: [f64; 7],
}

/// Everything the plant needs to put dishes to sleep.
pub(crate) struct Sleeper {
    pub params: SleepParams,
    pub dishes: Vec<DishSleep>,
    /// Robot and tool geoms as swept spheres, each with the robot joints that
    /// move it (bit i: joint i).
    pub robot_geoms: Vec<(Shape, u32)>,
    /// Robot joints and their DOF addresses (for the speed bound).
    pub joints: Vec<(JointId, usize)>,
    /// The robot-only state, if the scene allows one.
    pub lite: Option<Data>,
    pub in_lite: bool,
    pub stats: SleepStats,
    /// Whether the robot geoms hang off one serial chain of the robot joints
    /// (joint i+1 rides on joint i; a geom moves with joints 0..=last), so
    /// that [`Sleeper::levers`] bound the speed of every robot point.
    serial: bool,
    /// Per robot joint, the farthest any robot point can be from the joint's
    /// anchor in any configuration, m (computed at the first test).
    levers: Option<Vec<f64>>,
    /// While every dish sleeps: the distance the last full test left, m
    /// (the smallest robot–dish gap less the margin), and how much of it the
    /// robot's motion may have used since.
    budget: Option<Budget>,
}

/// The distance a full sleep test left for the robot to move before the next.
#[derive(Debug, Clone, Copy)]
struct Budget {
    /// The smallest robot–dish gap lower bound less the margin, m.
    left_m: f64,
    /// The bound on the distance moved since (each tick's speed bound times
    /// the reach horizon), m.
    used_m: f64,
}

impl Sleeper {
    /// The sleep machinery for a scene; `lite` is the robot-only model with
    /// the same edits as `full` (checked here), if there is one.
    pub fn new(
        full: &Model,
        scene: &Scene,
        params: SleepParams,
        lite: Option<Model>,
    ) -> Result<Self, SimError> {
        let mut dishes = Vec::new();
        let dish_adr = scene.table().map_or(&[][..], |t| &t.dish_qpos_adr);
        for (&b, &qpos_adr) in scene.dishes().iter().zip(dish_adr) {
            let j = full.body_joint(b).ok_or_else(|| SimError::Scene {
                message: "a dinnerware body without a free joint".into(),
            })?;
            let geoms = full
                .geoms()
                .filter(|&g| full.body_in_subtree(full.geom_body(g), b))
                .map(|g| {
                    (
                        g,
                        full.geom_contype()[g.index()],
                        full.geom_conaffinity()[g.index()],
                    )
                })
                .collect();
            let shapes = full
                .geoms()
                .filter(|&g| full.body_in_subtree(full.geom_body(g), b))
                .map(|g| Solid::of(full, g))
                .collect();
            dishes.push(DishSleep {
                body: b,
                qpos_adr,
                dof_adr: full.jnt_dofadr(j),
                geoms,
                shapes,
                asleep: false,
                rest_s: 0.0,
                pinned: [0.0; 7],
            });
        }
        let robot_geoms: Vec<(Shape, u32)> = full
            .geoms()
            .filter(|g| matches!(scene.geom_role[g.index()], GeomRole::Robot | GeomRole::Tool))
            .map(|g| {
                let mask = scene
                    .joints
                    .iter()
                    .enumerate()
                    .filter(|(_, &j)| full.body_in_subtree(full.geom_body(g), full.jnt_body(j)))
                    .fold(0u32, |m, (i, _)| m | (1 << i));
                (Shape::of(full, g), mask)
            })
            .collect();
        let joints: Vec<(JointId, usize)> = scene
            .joints
            .iter()
            .zip(&scene.dof_adr)
            .map(|(&j, &d)| (j, d))
            .collect();
        let chain = joints
            .windows(2)
            .all(|w| full.body_in_subtree(full.jnt_body(w[1].0), full.jnt_body(w[0].0)));
        // each geom moves with the joints 0..=last, a contiguous run of bits
        let contiguous = robot_geoms.iter().all(|(_, m)| m & m.wrapping_add(1) == 0);
        let serial = chain && contiguous && joints.len() <= 32;
        let lite = match lite {
            Some(mut m) => {
                prepare_robot_only(full, &mut m, scene)?;
                Some(Data::new(std::sync::Arc::new(m))?)
            }
            None => None,
        };
        Ok(Sleeper {
            params,
            dishes,
            robot_geoms,
            joints,
            lite,
            in_lite: false,
            stats: SleepStats::default(),
            serial,
            levers: None,
            budget: None,
        })
    }

    /// Whether this control tick's sleep test may be skipped: every dish
    /// sleeps, the robot-only model is stepped, and the distance the last full
    /// test left is not used up by the robot's motion since plus its reach
    /// in the coming period. That full test found every robot point farther
    /// than `left + margin` from every dish; since then each point moved at
    /// most `Σ_ticks V · horizon` (`V` = [`Sleeper::speed_bound`], at least
    /// the per-geom bound of [`robot_capsules`], with the same horizon as
    /// the full test); so while `used + V · horizon < left`, the full test
    /// would find every gap above its reach `v · horizon + margin` and wake
    /// nothing: skipping it changes no decision. Counts the tick.
    pub fn skip_test(&mut self, horizon_s: f64) -> bool {
        let ok = self.in_lite && self.all_asleep() && !self.params.test_every_tick;
        let (Some(b), Some(levers), Some(lite), true) = (
            self.budget.as_mut(),
            self.levers.as_ref(),
            self.lite.as_ref(),
            ok,
        ) else {
            self.budget = None;
            return false;
        };
        let used = b.used_m + speed_bound(levers, &self.joints, lite.qvel()) * horizon_s;
        // a NaN speed bound (a diverging state) runs the full test
        if used.is_nan() || used >= b.left_m {
            self.budget = None;
            return false;
        }
        b.used_m = used;
        self.stats.skipped_tests += 1;
        self.stats.ticks += 1;
        self.stats.robot_only_ticks += 1;
        true
    }

    /// After a full sleep test in state `full` (dishes) with the robot's
    /// `capsules` of this tick: while every dish sleeps and the robot-only
    /// model is stepped, the distance left for the next ticks to skip it
    /// ([`Sleeper::skip_test`]); else none.
    pub fn arm_budget(&mut self, full: &Data, capsules: &[(Capsule, f64)], horizon_s: f64) {
        self.budget = None;
        if !(self.serial && self.in_lite && self.all_asleep()) || self.params.test_every_tick {
            return;
        }
        let Some(lite) = self.lite.as_ref() else {
            return;
        };
        // from the full state, whose kinematics are those of a forward pass
        // (the robot-only state may just have been copied in, without one);
        // the levers do not depend on the configuration
        if self.levers.is_none() {
            self.levers = Some(levers(full, &self.robot_geoms, &self.joints));
        }
        let Some(levers) = self.levers.as_ref() else {
            return;
        };
        let mut gap = f64::INFINITY;
        for d in &self.dishes {
            for solid in &d.shapes {
                for (cap, _) in capsules {
                    gap = gap.min(solid.gap(full, cap, 0.0));
                }
            }
        }
        let left_m = gap - self.params.margin_m;
        if left_m.is_finite() && left_m > 0.0 {
            self.budget = Some(Budget {
                left_m,
                used_m: speed_bound(levers, &self.joints, lite.qvel()) * horizon_s,
            });
        }
    }

    /// Whether every dish sleeps.
    pub fn all_asleep(&self) -> bool {
        !self.dishes.is_empty() && self.dishes.iter().all(|d| d.asleep)
    }

    /// The robot-only state, while it is the one stepped.
    pub fn stepped_lite(&self) -> Option<&Data> {
        self.lite.as_ref().filter(|_| self.in_lite)
    }

    /// [`Sleeper::stepped_lite`], mutable.
    pub fn stepped_lite_mut(&mut self) -> Option<&mut Data> {
        self.lite.as_mut().filter(|_| self.in_lite)
    }
}

/// A bounding sphere: centre (world, m) and radius (m).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sphere {
    pub c: Vector3<f64>,
    pub r: f64,
}

/// The bounding sphere of a dish from its geoms' spheres, about its body origin.
pub(crate) fn dish_sphere(d: &Data, dish: &DishSleep) -> Sphere {
    let c = Vector3::from(d.xpos(dish.body));
    let rb = d.model().geom_rbound();
    let r = dish
        .geoms
        .iter()
        .map(|&(g, _, _)| (Vector3::from(d.geom_xpos(g)) - c).norm() + rb[g.index()])
        .fold(0.0, f64::max);
    Sphere { c, r }
}

/// A geom as a swept sphere in its own frame: a segment of half-length
/// `half` along local axis `axis`, radius `r` (see
/// [`Model::geom_swept_sphere`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shape {
    pub g: GeomId,
    pub axis: usize,
    pub half: f64,
    pub r: f64,
}

impl Shape {
    fn of(m: &Model, g: GeomId) -> Self {
        let (axis, half, r) = m.geom_swept_sphere(g);
        Shape { g, axis, half, r }
    }

    /// The shape in the world frame of a state.
    pub fn capsule(&self, d: &Data) -> Capsule {
        let c = Vector3::from(d.geom_xpos(self.g));
        let m = d.geom_xmat(self.g);
        let a = Vector3::new(m[self.axis], m[3 + self.axis], m[6 + self.axis]) * self.half;
        Capsule {
            p0: c - a,
            p1: c + a,
            r: self.r,
        }
    }
}

/// A dish geom as a convex solid whose distance to a point is exact: a
/// cylinder or a box by its own shape, anything else by its swept sphere.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Solid {
    /// A solid cylinder of radius `r` and half-height `h` along local z, m.
    Cylinder { g: GeomId, r: f64, h: f64 },
    /// A box of half-sizes `half`, m.
    Box { g: GeomId, half: [f64; 3] },
    /// Any other geom, by its swept sphere.
    Swept(Shape),
}

impl Solid {
    fn of(m: &Model, g: GeomId) -> Self {
        let size = m.geom_size(g);
        match m.geom_swept_sphere(g) {
            // a capsule or sphere is exact as a swept sphere
            _ if m.geom_is_cylinder(g) => Solid::Cylinder {
                g,
                r: size[0],
                h: size[1],
            },
            _ if m.geom_is_box(g) => Solid::Box { g, half: size },
            (axis, half, r) => Solid::Swept(Shape { g, axis, half, r }),
        }
    }

    fn geom(&self) -> GeomId {
        match *self {
            Solid::Cylinder { g, .. } | Solid::Box { g, .. } => g,
            Solid::Swept(s) => s.g,
        }
    }

    /// A lower bound on the gap between this solid (in state `d`) and a
    /// capsule, m: its bounding sphere first, then, if that is within
    /// `within`, the exact distance to the capsule's segment minimised along
    /// it (distance to a convex solid is convex along a line) less the
    /// search's tolerance.
    pub fn gap(&self, d: &Data, cap: &Capsule, within: f64) -> f64 {
        let g = self.geom();
        let c = Vector3::from(d.geom_xpos(g));
        let rb = d.model().geom_rbound()[g.index()];
        let coarse = segment_distance(&c, &c, &cap.p0, &cap.p1) - rb - cap.r;
        if coarse > within {
            return coarse;
        }
        let m = d.geom_xmat(g);
        let rot = nalgebra::Matrix3::from_row_slice(&m);
        let local = |p: &Vector3<f64>| rot.transpose() * (p - c);
        let dist = |p: &Vector3<f64>| -> f64 {
            let q = local(p);
            match *self {
                Solid::Cylinder { r, h, .. } => {
                    let rho = (q.x * q.x + q.y * q.y).sqrt();
                    let (dr, dz) = ((rho - r).max(0.0), (q.z.abs() - h).max(0.0));
                    (dr * dr + dz * dz).sqrt()
                }
                Solid::Box { half, .. } => {
                    let e = Vector3::new(
                        (q.x.abs() - half[0]).max(0.0),
                        (q.y.abs() - half[1]).max(0.0),
                        (q.z.abs() - half[2]).max(0.0),
                    );
                    e.norm()
                }
                Solid::Swept(s) => {
                    let mut a = Vector3::zeros();
                    a[s.axis] = s.half;
                    (segment_distance(&q, &q, &(-a), &a) - s.r).max(0.0)
                }
            }
        };
        let seg = cap.p1 - cap.p0;
        let (t, tol) = minimise_convex(|t| dist(&(cap.p0 + seg * t)), seg.norm());
        dist(&(cap.p0 + seg * t)) - tol - cap.r
    }
}

/// The minimiser on [0, 1] of a convex function of a point moving along a
/// segment of length `len` (so the function is 1-Lipschitz in `t · len`), by
/// golden-section search; returns it and a bound on how much the minimum
/// found exceeds the true one, m.
fn minimise_convex(f: impl Fn(f64) -> f64, len: f64) -> (f64, f64) {
    const INV_PHI: f64 = 0.618_033_988_749_895;
    const ITERS: usize = 24;
    let (mut a, mut b) = (0.0f64, 1.0f64);
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..ITERS {
        if f1 <= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - INV_PHI * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + INV_PHI * (b - a);
            f2 = f(x2);
        }
    }
    // the true minimiser lies in [a, b]; a 1-Lipschitz function is at most
    // (b − a)·len above its minimum anywhere there
    (0.5 * (a + b), (b - a) * len)
}

/// A swept sphere in the world frame: every point within `r` of the segment
/// `p0`–`p1`, m.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Capsule {
    pub p0: Vector3<f64>,
    pub p1: Vector3<f64>,
    pub r: f64,
}

/// Distance between the segments `p0`–`p1` and `q0`–`q1`, m (closest points
/// by clamped parameters, after Ericson, *Real-Time Collision Detection* 5.1.9).
pub(crate) fn segment_distance(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    const EPS: f64 = 1e-18;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

/// The robot's geoms as world capsules, each with a bound on the speed of any
/// of its points, m/s: `Σ_i |q̇_i| · R_i` over the joints that move it, `R_i`
/// the farthest point of the capsule from joint `i`'s anchor (each joint
/// contributes at most its rate times its lever arm).
pub(crate) fn robot_capsules(
    d: &Data,
    geoms: &[(Shape, u32)],
    joints: &[(JointId, usize)],
    out: &mut Vec<(Capsule, f64)>,
) {
    out.clear();
    let qvel = d.qvel();
    for (shape, mask) in geoms {
        let cap = shape.capsule(d);
        let v: f64 = joints
            .iter()
            .enumerate()
            .filter(|(i, _)| mask & (1 << i) != 0)
            .map(|(_, &(j, dof))| {
                let a = Vector3::from(d.xanchor(j));
                let lever = (cap.p0 - a).norm().max((cap.p1 - a).norm()) + cap.r;
                qvel[dof].abs() * lever
            })
            .sum();
        out.push((cap, v));
    }
}

/// Per robot joint `i`, a bound on the distance of any robot point moved by
/// it from its anchor, in every configuration, m: along a serial chain the
/// distance between consecutive hinge anchors is fixed (each anchor is fixed
/// in the body between them), and so is that of a geom from the anchor of
/// the last joint that moves it; the triangle inequality sums them. Read
/// from any state `d` after a forward pass (a micrometre added for rounding).
fn levers(d: &Data, geoms: &[(Shape, u32)], joints: &[(JointId, usize)]) -> Vec<f64> {
    let anchor = |i: usize| Vector3::from(d.xanchor(joints[i].0));
    // from joint i's anchor to joint last's, along the chain
    let along = |i: usize, last: usize| -> f64 {
        (i..last).map(|j| (anchor(j + 1) - anchor(j)).norm()).sum()
    };
    let mut out = vec![0.0; joints.len()];
    for (shape, mask) in geoms {
        if *mask == 0 {
            continue;
        }
        let last = (31 - mask.leading_zeros()) as usize;
        let cap = shape.capsule(d);
        let a = anchor(last);
        let reach = (cap.p0 - a).norm().max((cap.p1 - a).norm()) + cap.r;
        for (i, lever) in out.iter_mut().enumerate().take(last + 1) {
            *lever = f64::max(*lever, along(i, last) + reach + 1e-6);
        }
    }
    out
}

/// `Σ_i |q̇_i| · R_i`: a bound on the speed of every robot point, m/s
/// (`R_i` from [`levers`]).
fn speed_bound(levers: &[f64], joints: &[(JointId, usize)], qvel: &[f64]) -> f64 {
    levers
        .iter()
        .zip(joints)
        .map(|(r, &(_, dof))| qvel[dof].abs() * r)
        .sum()
}

/// Compiles the scene at `path` without its dinnerware bodies (`dish_*`) and
/// keyframes: the robot-only model that the plant steps while every dish
/// sleeps. Includes are resolved against the scene's folder.
///
/// # Errors
/// [`SimError::Scene`] if the file cannot be read or holds no dinnerware;
/// [`SimError::Model`] if the stripped scene does not compile.
pub fn robot_only_model(path: &Path) -> Result<Model, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Scene {
        message: format!("reading {}: {e}", path.display()),
    })?;
    let dir = path
        .parent()
        .map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        })
        .unwrap_or(Path::new("."));
    let dir = std::fs::canonicalize(dir).map_err(|e| SimError::Scene {
        message: format!("resolving {}: {e}", dir.display()),
    })?;
    let xml = strip_dishes(&text, &dir).ok_or_else(|| SimError::Scene {
        message: format!(
            "{}: cannot build the robot-only scene (no `dish_` body, or an unbalanced <body>)",
            path.display()
        ),
    })?;
    Ok(Model::from_xml_str("robot_only.xml", &xml)?)
}

/// The scene text without `<body name="dish_…">…</body>` elements and
/// `<keyframe>` sections, with relative `file="…"` attributes made absolute
/// against `dir`. None if there is no dish body or the nesting is broken.
fn strip_dishes(text: &str, dir: &Path) -> Option<String> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    let mut found = false;
    loop {
        let dish = rest.find("<body name=\"dish_");
        let key = rest.find("<keyframe");
        let (start, is_key) = match (dish, key) {
            (Some(a), Some(b)) if b < a => (b, true),
            (Some(a), _) => (a, false),
            (None, Some(b)) => (b, true),
            (None, None) => break,
        };
        out.push_str(&rest[..start]);
        rest = &rest[start..];
        if is_key {
            let end = rest.find("</keyframe>")? + "</keyframe>".len();
            rest = &rest[end..];
            continue;
        }
        // skip the body element with everything nested in it
        let mut depth = 0usize;
        let mut i = 0;
        loop {
            let open = rest[i..].find("<body").map(|k| k + i);
            let close = rest[i..].find("</body>").map(|k| k + i);
            match (open, close) {
                (Some(o), c) if c.map_or(true, |c| o < c) => {
                    let tag_end = rest[o..].find('>')? + o;
                    i = tag_end + 1;
                    if !rest[..tag_end].ends_with('/') {
                        depth += 1;
                    } else if depth == 0 {
                        break;
                    }
                }
                (_, Some(c)) => {
                    depth = depth.checked_sub(1)?;
                    i = c + "</body>".len();
                    if depth == 0 {
                        break;
                    }
                }
                _ => return None,
            }
        }
        rest = &rest[i..];
        found = true;
    }
    out.push_str(rest);
    if !found {
        return None;
    }
    // relative file references resolve against the scene's folder
    let mut fixed = String::with_capacity(out.len());
    let mut rest = out.as_str();
    while let Some(k) = rest.find("file=\"") {
        let v0 = k + "file=\"".len();
        fixed.push_str(&rest[..v0]);
        let v1 = rest[v0..].find('"')? + v0;
        let value = &rest[v0..v1];
        if Path::new(value).is_absolute() {
            fixed.push_str(value);
        } else {
            fixed.push_str(&dir.join(value).to_string_lossy());
        }
        rest = &rest[v1..];
    }
    fixed.push_str(rest);
    Some(fixed)
}

/// Readies a robot-only model ([`robot_only_model`], with the same edits as
/// `full`) for stepping in place of `full` while every dish sleeps: checks
/// that it is the full model's prefix (same ids for every robot body, joint,
/// DOF, geom, actuator and sensor, the same parameters), so states copy
/// across index by index, and switches its collision detection off when no
/// robot geom can touch anything in it. Returns whether it did.
///
/// # Errors
/// [`SimError::Scene`] naming what does not match.
pub fn prepare_robot_only(full: &Model, lite: &mut Model, scene: &Scene) -> Result<bool, SimError> {
    let mut dishes = Vec::new();
    let dish_adr = scene.table().map_or(&[][..], |t| &t.dish_qpos_adr);
    for (&b, &qpos_adr) in scene.dishes().iter().zip(dish_adr) {
        let dof_adr = full.body_joint(b).map_or(0, |j| full.jnt_dofadr(j));
        let geoms = full
            .geoms()
            .filter(|&g| full.body_in_subtree(full.geom_body(g), b))
            .map(|g| (g, 0, 0))
            .collect();
        dishes.push(DishSleep {
            body: b,
            qpos_adr,
            dof_adr,
            geoms,
            shapes: Vec::new(),
            asleep: false,
            rest_s: 0.0,
            pinned: [0.0; 7],
        });
    }
    check_robot_only(full, lite, &dishes)?;
    let off = !robot_can_touch(lite, scene);
    lite.set_contacts_disabled(off);
    Ok(off)
}

/// See [`prepare_robot_only`].
fn check_robot_only(full: &Model, lite: &Model, dishes: &[DishSleep]) -> Result<(), SimError> {
    let bad = |what: &str| SimError::Scene {
        message: format!("the robot-only model does not match the scene: {what}"),
    };
    let n = dishes.len();
    if lite.nq() + 7 * n != full.nq()
        || lite.nv() + 6 * n != full.nv()
        || lite.njnt() + n != full.njnt()
    {
        return Err(bad("coordinate counts"));
    }
    if dishes
        .iter()
        .any(|d| d.qpos_adr < lite.nq() || d.dof_adr < lite.nv() || d.body.index() < lite.nbody())
    {
        return Err(bad("the dinnerware does not come last"));
    }
    if dishes
        .iter()
        .flat_map(|d| &d.geoms)
        .any(|(g, _, _)| g.index() < lite.ngeom())
    {
        return Err(bad("dinnerware geoms do not come last"));
    }
    if lite.nu() != full.nu() || lite.na() != full.na() || lite.nsensordata() != full.nsensordata()
    {
        return Err(bad("actuators or sensors"));
    }
    for b in lite.bodies() {
        if lite.body_name(b) != full.body_name(b) || lite.body_pos(b) != full.body_pos(b) {
            return Err(bad("body names or poses"));
        }
    }
    for g in lite.geoms() {
        if lite.geom_name(g) != full.geom_name(g) {
            return Err(bad("geom names"));
        }
    }
    for j in lite.joints() {
        if lite.joint_name(j) != full.joint_name(j) {
            return Err(bad("joint names"));
        }
    }
    let nv = lite.nv();
    if lite.body_masses() != &full.body_masses()[..lite.nbody()]
        || lite.dof_armature() != &full.dof_armature()[..nv]
        || lite.dof_damping() != &full.dof_damping()[..nv]
        || lite.dof_frictionloss() != &full.dof_frictionloss()[..nv]
        || lite.timestep() != full.timestep()
        || lite.gravity() != full.gravity()
    {
        return Err(bad(
            "masses, armature, damping, friction, timestep or gravity differ (apply the same edits)",
        ));
    }
    Ok(())
}

/// Whether a robot geom could collide with anything in the robot-only model
/// (explicit pairs, or contact bits matching a geom of another body that is
/// not welded to the same rigid group).
fn robot_can_touch(m: &Model, scene: &Scene) -> bool {
    if m.npair() > 0 {
        return true;
    }
    let (ct, ca) = (m.geom_contype(), m.geom_conaffinity());
    for g1 in m.geoms() {
        if !matches!(
            scene.geom_role[g1.index()],
            GeomRole::Robot | GeomRole::Tool
        ) {
            continue;
        }
        for g2 in m.geoms() {
            if g2 == g1 {
                continue;
            }
            let (i, k) = (g1.index(), g2.index());
            let (w1, w2) = (m.body_weld(m.geom_body(g1)), m.body_weld(m.geom_body(g2)));
            if w1 == w2 {
                continue;
            }
            if (ct[i] & ca[k]) != 0 || (ct[k] & ca[i]) != 0 {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_removes_nested_dish_bodies_and_keyframes_only() {
        let text = r#"<mujoco><include file="a.xml"/><worldbody>
<body name="table"><geom/></body>
<body name="dish_a"><freejoint/><body name="inner"><geom/></body><geom/></body>
<body name="keep"/>
<body name="dish_b"><geom/></body><body name="dish_c"/></worldbody><keyframe><key qpos="1"/></keyframe></mujoco>"#;
        let out = strip_dishes(text, Path::new("/scene")).unwrap();
        assert!(!out.contains("dish_"), "{out}");
        assert!(!out.contains("inner"), "{out}");
        assert!(!out.contains("keyframe"), "{out}");
        assert!(out.contains("<body name=\"table\"><geom/></body>"), "{out}");
        assert!(out.contains("<body name=\"keep\"/>"), "{out}");
        assert!(out.contains("file=\"/scene/a.xml\""), "{out}");
        assert!(out.ends_with("</worldbody></mujoco>"), "{out}");
        assert!(strip_dishes("<mujoco/>", Path::new("/")).is_none());
        assert!(strip_dishes("<body name=\"dish_a\"><body>", Path::new("/")).is_none());
    }
}

#[cfg(test)]
mod segment_tests {
    use super::*;

    #[test]
    fn segment_distance_of_parallel_crossing_and_point_cases() {
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        // parallel, offset by 1 in y
        let d = segment_distance(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(0., 1., 0.),
            &v(1., 1., 0.),
        );
        assert!((d - 1.0).abs() < 1e-12);
        // crossing at right angles, 2 apart in z
        let d = segment_distance(
            &v(-1., 0., 0.),
            &v(1., 0., 0.),
            &v(0., -1., 2.),
            &v(0., 1., 2.),
        );
        assert!((d - 2.0).abs() < 1e-12);
        // end to end along a line
        let d = segment_distance(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(3., 0., 0.),
            &v(4., 0., 0.),
        );
        assert!((d - 2.0).abs() < 1e-12);
        // a point against a segment
        let d = segment_distance(
            &v(0.5, 3., 0.),
            &v(0.5, 3., 0.),
            &v(0., 0., 0.),
            &v(1., 0., 0.),
        );
        assert!((d - 3.0).abs() < 1e-12);
    }
}

#[cfg(test)]
mod solid_tests {
    use super::*;

    #[test]
    fn convex_minimum_is_found_within_its_stated_tolerance() {
        for target in [0.0, 0.2, 0.77, 1.0] {
            let (t, tol) = minimise_convex(|t: f64| (t - target).abs() * 0.5, 0.5);
            assert!(
                (t - target).abs() * 0.5 <= tol + 1e-15,
                "{t} {target} {tol}"
            );
            assert!(tol < 1e-4);
        }
    }
}
