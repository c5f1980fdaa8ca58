//! Names: every name of `[robot]` in both files, and each the kind of thing
//! it claims to be.

use implab_mujoco::{BodyId, Model, SensorId};
use implab_sim::{EnvKind, Scene};

use super::{CheckLine, Subject};

/// A list of names for a message: at most 12, then how many more.
fn listed(names: impl Iterator<Item = String>) -> String {
    let all: Vec<String> = names.collect();
    if all.is_empty() {
        return "none".into();
    }
    let mut s = all.iter().take(12).cloned().collect::<Vec<_>>().join(", ");
    if all.len() > 12 {
        s.push_str(&format!(" and {} more", all.len() - 12));
    }
    s
}

/// The kinds of MuJoCo object a name is in a model (`site`, `sensor`, …):
/// MuJoCo keeps one namespace per kind, so a name may be several.
#[must_use]
pub fn kinds_of(m: &Model, name: &str) -> Vec<&'static str> {
    [
        ("joint", m.joint(name).is_ok()),
        ("actuator", m.actuator(name).is_ok()),
        ("body", m.body(name).is_ok()),
        ("site", m.site(name).is_ok()),
        ("sensor", m.sensor(name).is_ok()),
        ("geom", m.geom(name).is_ok()),
        ("keyframe", m.key(name).is_ok()),
        ("camera", m.camera(name).is_ok()),
    ]
    .into_iter()
    .filter_map(|(k, found)| found.then_some(k))
    .collect()
}

/// Every named object of one kind the MJCF must hold, with its key: a name
/// that is not of that kind is named with the kinds it is.
fn missing_in_mjcf(s: &Subject<'_>) -> Vec<String> {
    let (m, r) = (&*s.model, s.robot);
    let mut wrong = Vec::new();
    let mut need = |key: String, kind: &str, name: &str, found: bool, have: String| {
        if !found {
            let is = kinds_of(m, name);
            let is = if is.is_empty() {
                String::new()
            } else {
                format!(" (`{name}` is a {} there)", is.join(" and a "))
            };
            wrong.push(format!(
                "`robot.{key}` = `{name}`: {} has no {kind} of that name{is} (its {kind}s: \
                 {have})",
                s.mjcf_name()
            ));
        }
    };
    let joints = || listed(m.joints().filter_map(|j| m.joint_name(j)));
    let bodies = || listed(m.bodies().skip(1).filter_map(|b| m.body_name(b)));
    let sites = || listed(m.sites().filter_map(|x| m.site_name(x)));
    let sensors = || listed(m.sensors().filter_map(|x| m.sensor_name(x)));
    for (i, j) in r.joints.iter().enumerate() {
        need(
            format!("joints[{i}]"),
            "joint",
            j,
            m.joint(j).is_ok(),
            joints(),
        );
    }
    for (i, a) in r.actuators.iter().enumerate() {
        let ok = m.actuator(a).is_ok();
        let actuators = listed(m.actuators().filter_map(|x| m.actuator_name(x)));
        need(format!("actuators[{i}]"), "actuator", a, ok, actuators);
    }
    for (key, name) in [
        ("base", &r.base),
        ("flange", &r.flange),
        ("tool_body", &r.tool_body),
    ] {
        need(key.into(), "body", name, m.body(name).is_ok(), bodies());
    }
    for (key, name) in [
        ("sensor_site", &r.sensor_site),
        ("tool_point", &r.tool_point),
    ] {
        need(key.into(), "site", name, m.site(name).is_ok(), sites());
    }
    for (key, name) in [
        ("force_sensor", &r.force_sensor),
        ("torque_sensor", &r.torque_sensor),
    ] {
        need(
            key.into(),
            "sensor",
            name,
            m.sensor(name).is_ok(),
            sensors(),
        );
    }
    if let Some(p) = &r.tool_pad {
        let geoms = || listed(m.geoms().filter_map(|g| m.geom_name(g)));
        need("tool_pad".into(), "geom", p, m.geom(p).is_ok(), geoms());
    }
    let key_ok = m.key(&r.keyframe).is_ok();
    let keys = listed((0..m.nkey()).filter_map(|k| m.key_name(k)));
    need("keyframe".into(), "keyframe", &r.keyframe, key_ok, keys);
    wrong
}

/// `mjcf names`: every name of `[robot]` in the MJCF, and the scene it
/// resolves to (each actuator on its joint, the tool below the flange below
/// the base, the environment's own names); the scene, if it resolves.
pub fn mjcf_names(s: &Subject<'_>, lines: &mut Vec<CheckLine>) -> Option<Scene> {
    const CHECK: &str = "mjcf names";
    let missing = missing_in_mjcf(s);
    if !missing.is_empty() {
        lines.push(CheckLine::fail(CHECK, missing.join("; ")));
        return None;
    }
    match Scene::resolve(&s.model, &s.robot.names(), s.env) {
        Ok(scene) => {
            lines.push(CheckLine::ok(
                CHECK,
                format!(
                    "{}: {} joints with their actuators, base, flange, sensing site, sensors, \
                     tool, tool point, keyframe{}, the {} environment",
                    s.mjcf_name(),
                    scene.joints.len(),
                    if scene.pad.is_some() { ", pad" } else { "" },
                    s.env
                ),
            ));
            Some(scene)
        }
        Err(e) => {
            lines.push(CheckLine::fail(CHECK, format!("{}: {e}", s.mjcf_name())));
            None
        }
    }
}

/// The movable joints of the URDF on the path from `base` down to `tip`,
/// base first; `None` if `tip` is not below `base`.
fn urdf_path_joints(urdf: &urdf_rs::Robot, base: &str, tip: &str) -> Option<Vec<String>> {
    let mut names = Vec::new();
    let mut link = tip.to_string();
    while link != base {
        let j = urdf.joints.iter().find(|j| j.child.link == link)?;
        if names.len() > urdf.joints.len() {
            return None;
        }
        if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
            names.push(j.name.clone());
        }
        link.clone_from(&j.parent.link);
    }
    names.reverse();
    Some(names)
}

/// `urdf names`: the base, flange, sensing frame, tool and tool point are
/// URDF links, every joint of `robot.joints` a movable URDF joint, and the
/// movable joints from the base to the tool point exactly `robot.joints`, in
/// order. Whether it passed.
pub fn urdf_names(s: &Subject<'_>, lines: &mut Vec<CheckLine>) -> bool {
    const CHECK: &str = "urdf names";
    let (u, r) = (&s.urdf, s.robot);
    let mut wrong = Vec::new();
    for (key, name) in [
        ("base", &r.base),
        ("flange", &r.flange),
        ("sensor_site", &r.sensor_site),
        ("tool_body", &r.tool_body),
        ("tool_point", &r.tool_point),
    ] {
        if !u.links.iter().any(|l| &l.name == name) {
            wrong.push(format!(
                "`robot.{key}` = `{name}`: {} has no link of that name",
                s.urdf_name()
            ));
        }
    }
    let path = urdf_path_joints(u, &r.base, &r.tool_point);
    let movable = || {
        path.as_ref()
            .map_or_else(|| "none".into(), |p| listed(p.iter().cloned()))
    };
    for (i, j) in r.joints.iter().enumerate() {
        match u.joints.iter().find(|x| &x.name == j) {
            None => wrong.push(format!(
                "`robot.joints[{i}]` = `{j}`: {} has no joint of that name (its movable joints \
                 from `{}` to `{}`: {})",
                s.urdf_name(),
                r.base,
                r.tool_point,
                movable()
            )),
            Some(x) if matches!(x.joint_type, urdf_rs::JointType::Fixed) => wrong.push(format!(
                "`robot.joints[{i}]` = `{j}` is a fixed joint in {}",
                s.urdf_name()
            )),
            Some(_) => {}
        }
    }
    if wrong.is_empty() {
        match &path {
            None => wrong.push(format!(
                "{}: the tool point `{}` is not below the base `{}`",
                s.urdf_name(),
                r.tool_point,
                r.base
            )),
            Some(p) if p != &r.joints => wrong.push(format!(
                "{}: the movable joints from `{}` to `{}` are {}, `robot.joints` names {}",
                s.urdf_name(),
                r.base,
                r.tool_point,
                listed(p.iter().cloned()),
                listed(r.joints.iter().cloned())
            )),
            Some(_) => {}
        }
    }
    let ok = wrong.is_empty();
    lines.push(CheckLine::judged(
        CHECK,
        ok,
        if ok {
            format!(
                "{}: links {}, {}, {}, {}, {}; movable joints from the base to the tool point: {}",
                s.urdf_name(),
                r.base,
                r.flange,
                r.sensor_site,
                r.tool_body,
                r.tool_point,
                listed(r.joints.iter().cloned())
            )
        } else {
            wrong.join("; ")
        },
    ));
    ok
}

/// The sensors of the model of a type, with their sites, for messages.
fn sensors_of(m: &Model, ty: &str) -> String {
    listed(
        m.sensors()
            .filter(|&x| m.sensor_type_name(x) == ty)
            .map(|x| {
                let site = m.sensor_site(x).and_then(|st| m.site_name(st));
                format!(
                    "`{}` on site `{}`",
                    m.sensor_name(x).unwrap_or_default(),
                    site.unwrap_or_default()
                )
            }),
    )
}

/// One of the F/T sensors: of type `ty` and on the sensing site.
fn sensor_line(s: &Subject<'_>, key: &'static str, check: &'static str, ty: &str) -> CheckLine {
    let (m, r) = (&*s.model, s.robot);
    let name = if key == "force_sensor" {
        &r.force_sensor
    } else {
        &r.torque_sensor
    };
    let (Ok(id), Ok(site)) = (m.sensor(name), m.site(&r.sensor_site)) else {
        return CheckLine::skip(check, "a name is missing (above)".into());
    };
    let found = m.sensor_type_name(id);
    let other = if key == "force_sensor" {
        &r.torque_sensor
    } else {
        &r.force_sensor
    };
    let swapped = m
        .sensor(other)
        .ok()
        .map(|o: SensorId| m.sensor_type_name(o))
        == Some(ty);
    if found != ty {
        return CheckLine::fail(
            check,
            format!(
                "`robot.{key}` = `{name}` is a `{found}` sensor, not a `{ty}` sensor{} \
                 (the model's {ty} sensors: {})",
                if swapped && found != "unknown" {
                    " (are `force_sensor` and `torque_sensor` swapped?)"
                } else {
                    ""
                },
                sensors_of(m, ty)
            ),
        );
    }
    match m.sensor_site(id) {
        Some(at) if at == site => CheckLine::ok(
            check,
            format!(
                "`{name}`: a `{ty}` sensor on the sensing site `{}`",
                r.sensor_site
            ),
        ),
        at => CheckLine::fail(
            check,
            format!(
                "`robot.{key}` = `{name}` is on site `{}`, not on the sensing site `{}` \
                 (`robot.sensor_site`)",
                at.and_then(|x| m.site_name(x)).unwrap_or_default(),
                r.sensor_site
            ),
        ),
    }
}

/// Whether body `b` is the tool body or below it.
fn on_tool(m: &Model, b: BodyId, tool: BodyId) -> bool {
    m.body_in_subtree(b, tool)
}

/// The F/T sensors, the sensing site, the tool point and the pad: each what
/// it claims to be (`force sensor`, `torque sensor`, `sensor site`, `tool
/// point`, `tool pad`).
pub fn sensors_and_tool(s: &Subject<'_>, lines: &mut Vec<CheckLine>) {
    let (m, r) = (&*s.model, s.robot);
    lines.push(sensor_line(s, "force_sensor", "force sensor", "force"));
    lines.push(sensor_line(s, "torque_sensor", "torque sensor", "torque"));
    let Ok(tool) = m.body(&r.tool_body) else {
        for c in ["sensor site", "flange", "tool point", "tool pad"] {
            lines.push(CheckLine::skip(c, "no tool body (above)".into()));
        }
        return;
    };
    let body_name = |b: BodyId| m.body_name(b).unwrap_or_default();
    lines.push(match m.site(&r.sensor_site) {
        Err(_) => CheckLine::skip("sensor site", "missing (above)".into()),
        Ok(site) if m.site_body(site) == tool => CheckLine::ok(
            "sensor site",
            format!(
                "`{}` on the tool body `{}`: the sensors weigh the tool against the robot side \
                 `{}`",
                r.sensor_site,
                r.tool_body,
                body_name(m.body_parent(tool))
            ),
        ),
        Ok(site) => CheckLine::fail(
            "sensor site",
            format!(
                "the sensing site `{}` is on body `{}`: MuJoCo's force and torque sensors \
                 measure what a site's body receives from its parent, so the site belongs on \
                 the tool body `{}` (`robot.tool_body`)",
                r.sensor_site,
                body_name(m.site_body(site)),
                r.tool_body
            ),
        ),
    });
    lines.push(flange_line(s, tool));
    lines.push(match m.site(&r.tool_point) {
        Err(_) => CheckLine::skip("tool point", "missing (above)".into()),
        Ok(tcp) => {
            let b = m.site_body(tcp);
            CheckLine::judged(
                "tool point",
                on_tool(m, b, tool),
                format!(
                    "`{}` on body `{}`{}",
                    r.tool_point,
                    body_name(b),
                    if on_tool(m, b, tool) {
                        String::new()
                    } else {
                        format!(", not on the tool `{}` or below it", r.tool_body)
                    }
                ),
            )
        }
    });
    lines.push(pad_line(s, tool));
}

/// `flange`: the body the tool is mounted on: the tool body is it or below
/// it with no joint between them, and the arm's last joint is the last
/// joint that moves it.
fn flange_line(s: &Subject<'_>, tool: BodyId) -> CheckLine {
    const CHECK: &str = "flange";
    let (m, r) = (&*s.model, s.robot);
    let Ok(flange) = m.body(&r.flange) else {
        return CheckLine::skip(CHECK, "missing (above)".into());
    };
    let name = |b: BodyId| m.body_name(b).unwrap_or_default();
    let joint_names =
        |b: BodyId| -> Vec<String> { m.body_joints(b).filter_map(|j| m.joint_name(j)).collect() };
    if tool == flange || !m.body_in_subtree(tool, flange) {
        return CheckLine::fail(
            CHECK,
            format!(
                "`robot.flange` = `{}`: the tool `{}` is not mounted on it (not a body below it)",
                r.flange, r.tool_body
            ),
        );
    }
    let mut b = tool;
    while b != flange {
        let j = joint_names(b);
        if !j.is_empty() {
            return CheckLine::fail(
                CHECK,
                format!(
                    "`robot.flange` = `{}`: joint `{}` of body `{}` lies between it and the tool \
                     `{}`: the flange is the last body the arm's joints move",
                    r.flange,
                    j.join("`, `"),
                    name(b),
                    r.tool_body
                ),
            );
        }
        b = m.body_parent(b);
    }
    let mut at = flange;
    while at.index() != 0 && m.body_joints(at).next().is_none() {
        at = m.body_parent(at);
    }
    let last = joint_names(at).pop();
    match (last, r.joints.last()) {
        (Some(j), Some(want)) if &j == want => CheckLine::ok(
            CHECK,
            format!(
                "`{}`: moved last by `{j}`, the tool `{}` mounted on it",
                r.flange, r.tool_body
            ),
        ),
        (found, want) => CheckLine::fail(
            CHECK,
            format!(
                "`robot.flange` = `{}` is moved last by {}, not by the arm's last joint `{}`",
                r.flange,
                found.map_or_else(|| "no joint".into(), |j| format!("`{j}`")),
                want.cloned().unwrap_or_default()
            ),
        ),
    }
}

/// Where the tool point is off the centre of every face of the pad (a box
/// of half-sizes `h`, m): the plan presses the tool point to the surface and
/// the surface law acts on the pad, so the two must meet. `None` if it is at
/// the centre of a face, to [`super::POS_TOL_M`].
fn tool_point_off_pad(s: &Subject<'_>, g: implab_mujoco::GeomId, h: [f64; 3]) -> Option<String> {
    let m = &*s.model;
    let tcp = m.site(&s.robot.tool_point).ok()?;
    let mut data = implab_mujoco::Data::new(s.model.clone()).ok()?;
    data.reset();
    data.kinematics();
    let pad = super::kinematics::isometry(data.geom_xpos(g), data.geom_xmat(g));
    let p = pad.inverse_transform_point(&data.site_xpos(tcp).into());
    // the face whose normal axis the tool point lies farthest along
    let k = (0..3)
        .max_by(|&a, &b| (p[a].abs() / h[a]).total_cmp(&(p[b].abs() / h[b])))
        .unwrap_or(2);
    let mut face = nalgebra::Vector3::zeros();
    face[k] = h[k].copysign(p[k]);
    let d = (p.coords - face).norm();
    (d > super::POS_TOL_M).then(|| {
        format!(
            "{:.3} mm from the centre of its nearest face (the tool point `{}` at ({:.2}, {:.2}, \
             {:.2}) mm in the pad's frame): the plan presses the tool point to the surface, the \
             surface law acts on the pad's face, so the tool point belongs at the face's centre",
            d * 1e3,
            s.robot.tool_point,
            p.x * 1e3,
            p.y * 1e3,
            p.z * 1e3
        )
    })
}

/// `tool pad`: a box geom of the tool (required at a table), the tool point
/// at the centre of its face.
fn pad_line(s: &Subject<'_>, tool: BodyId) -> CheckLine {
    const CHECK: &str = "tool pad";
    let (m, r) = (&*s.model, s.robot);
    let Some(name) = &r.tool_pad else {
        return match s.env {
            EnvKind::Table => CheckLine::fail(
                CHECK,
                "a table scene needs the tool's contact pad (`robot.tool_pad`, a box geom of \
                 the tool)"
                    .into(),
            ),
            _ => CheckLine::skip(CHECK, format!("none: the {} acts on the tool point", s.env)),
        };
    };
    let Ok(g) = m.geom(name) else {
        return CheckLine::skip(CHECK, "missing (above)".into());
    };
    let b = m.geom_body(g);
    let ty = m.geom_type_name(g);
    let body = m.body_name(b).unwrap_or_default();
    let mut wrong = Vec::new();
    if ty != "box" {
        wrong.push(format!("a `{ty}`, not a `box`"));
    }
    if !on_tool(m, b, tool) {
        wrong.push(format!(
            "on body `{body}`, not on the tool `{}` or below it (the robot's links are not \
             the tool)",
            r.tool_body
        ));
    }
    let h = m.geom_size(g);
    if wrong.is_empty() {
        if let Some(off) = tool_point_off_pad(s, g, h) {
            wrong.push(off);
        }
    }
    if wrong.is_empty() {
        CheckLine::ok(
            CHECK,
            format!(
                "`{name}`: a box of the tool (body `{body}`), {:.4} × {:.4} × {:.4} m",
                2.0 * h[0],
                2.0 * h[1],
                2.0 * h[2]
            ),
        )
    } else {
        CheckLine::fail(
            CHECK,
            format!("`robot.tool_pad` = `{name}` is {}", wrong.join(" and ")),
        )
    }
}
