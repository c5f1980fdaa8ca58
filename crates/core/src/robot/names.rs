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

/// Every named object of one kind the MJCF must hold, with its key.
fn missing_in_mjcf(s: &Subject<'_>) -> Vec<String> {
    let (m, r) = (&*s.model, s.robot);
    let mut wrong = Vec::new();
    let mut need = |key: String, kind: &str, name: &str, found: bool, have: String| {
        if !found {
            wrong.push(format!(
                "`robot.{key}` = `{name}`: {} has no {kind} of that name (its {kind}s: {have})",
                s.mjcf_name()
            ));
        }
    };
    let joints = || listed(m.joints().filter_map(|j| m.joint_name(j)));
    let bodies = || listed(m.bodies().skip(1).filter_map(|b| m.body_name(b)));
    let sites = || listed(m.sites().filter_map(|x| m.site_name(x)));
    let sensors = || listed(m.sensors().filter_map(|x| m.sensor_name(x)));
    for (i, j) in r.joints.iter().enumerate() {
        need(format!("joints[{i}]"), "joint", j, m.joint(j).is_ok(), joints());
    }
    for (i, a) in r.actuators.iter().enumerate() {
        let ok = m.actuator(a).is_ok();
        need(format!("actuators[{i}]"), "actuator", a, ok, "—".into());
    }
    for (key, name) in [
        ("base", &r.base),
        ("flange", &r.flange),
        ("tool_body", &r.tool_body),
    ] {
        need(key.into(), "body", name, m.body(name).is_ok(), bodies());
    }
    for (key, name) in [("sensor_site", &r.sensor_site), ("tool_point", &r.tool_point)] {
        need(key.into(), "site", name, m.site(name).is_ok(), sites());
    }
    for (key, name) in [
        ("force_sensor", &r.force_sensor),
        ("torque_sensor", &r.torque_sensor),
    ] {
        need(key.into(), "sensor", name, m.sensor(name).is_ok(), sensors());
    }
    if let Some(p) = &r.tool_pad {
        let geoms = || listed(m.geoms().filter_map(|g| m.geom_name(g)));
        need("tool_pad".into(), "geom", p, m.geom(p).is_ok(), geoms());
    }
    let key_ok = m.key(&r.keyframe).is_ok();
    need("keyframe".into(), "keyframe", &r.keyframe, key_ok, "—".into());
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
    listed(m.sensors().filter(|&x| m.sensor_type_name(x) == ty).map(|x| {
        let site = m.sensor_site(x).and_then(|st| m.site_name(st));
        format!(
            "`{}` on site `{}`",
            m.sensor_name(x).unwrap_or_default(),
            site.unwrap_or_default()
        )
    }))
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
    let swapped = m.sensor(other).ok().map(|o: SensorId| m.sensor_type_name(o)) == Some(ty);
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
            format!("`{name}`: a `{ty}` sensor on the sensing site `{}`", r.sensor_site),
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
        for c in ["sensor site", "tool point", "tool pad"] {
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

/// `tool pad`: a box geom of the tool (required at a table).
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
            _ => CheckLine::skip(
                CHECK,
                format!("none: the {} acts on the tool point", s.env),
            ),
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
    if wrong.is_empty() {
        let h = m.geom_size(g);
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
