//! Collisions: the tool's geoms must not collide with the environment's
//! surface bodies, whose force on the tool is implab's surface law, not
//! MuJoCo's rigid contact.
//!
//! The rules are MuJoCo 2.2's: with contacts enabled, the geoms of an
//! explicit `<pair>` are always tested; otherwise two geoms are tested when
//! their bodies are not welded together, not a body and its parent (unless
//! `filterparent` is disabled or either is welded to the world), their bodies
//! are not an `<exclude>`d pair, and `(contype₁ & conaffinity₂) ≠ 0` or
//! `(contype₂ & conaffinity₁) ≠ 0`.

use implab_mujoco::{BodyId, GeomId, Model};
use implab_sim::{EnvKind, Scene};

use super::{CheckLine, Subject};

/// Why MuJoCo would test two geoms for contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Collides {
    /// An explicit `<contact><pair>`.
    Pair,
    /// Their contact bits match (and nothing filters them).
    Bits,
}

/// Whether MuJoCo 2.2 tests geoms `a` and `b` for contact, and why.
#[must_use]
pub fn collides(m: &Model, a: GeomId, b: GeomId) -> Option<Collides> {
    if m.contacts_disabled() {
        return None;
    }
    if m.contact_pairs()
        .iter()
        .any(|&p| p == (a, b) || p == (b, a))
    {
        return Some(Collides::Pair);
    }
    let (ba, bb) = (m.geom_body(a), m.geom_body(b));
    let (wa, wb) = (m.body_weld(ba), m.body_weld(bb));
    if wa == wb {
        return None;
    }
    let parent_weld = |w: BodyId| m.body_weld(m.body_parent(w));
    if m.filters_parent()
        && wa.index() != 0
        && wb.index() != 0
        && (wa == parent_weld(wb) || wb == parent_weld(wa))
    {
        return None;
    }
    if m.contact_exclusions()
        .iter()
        .any(|&e| e == (ba, bb) || e == (bb, ba))
    {
        return None;
    }
    let (ty, af) = (m.geom_contype(), m.geom_conaffinity());
    let (i, j) = (a.index(), b.index());
    ((ty[i] & af[j]) != 0 || (ty[j] & af[i]) != 0).then_some(Collides::Bits)
}

/// The environment's surface body, whose geoms the tool must not collide
/// with: the table, or the drawn ring.
fn surface_body(m: &Model, env: EnvKind) -> Option<(BodyId, &'static str)> {
    match env {
        EnvKind::Table => m.body("table").ok().map(|b| (b, "table")),
        EnvKind::Ring => m.body("ring").ok().map(|b| (b, "ring")),
        EnvKind::FreeSpace => None,
    }
}

/// The lowest contact bit none of `affinities` has (the tool's `contype`
/// that misses them all), if any.
fn free_bit(affinities: impl Iterator<Item = i32>) -> Option<i32> {
    let used = affinities.fold(0, |a, b| a | b);
    (0..31).map(|k| 1 << k).find(|bit| used & bit == 0)
}

/// `pad collisions`: every geom of the tool (the pad first) against every
/// geom of the surface body and the bodies below it.
pub fn pad_collisions(s: &Subject<'_>, scene: Option<&Scene>, lines: &mut Vec<CheckLine>) {
    const CHECK: &str = "pad collisions";
    let m = &*s.model;
    let Some(scene) = scene else {
        lines.push(CheckLine::skip(CHECK, "needs the names (above)".into()));
        return;
    };
    let Some((surface, what)) = surface_body(m, s.env) else {
        lines.push(CheckLine::skip(
            CHECK,
            format!("the {} has no surface body", s.env),
        ));
        return;
    };
    let mut tool: Vec<GeomId> = m
        .geoms()
        .filter(|&g| m.body_in_subtree(m.geom_body(g), scene.tool))
        .collect();
    // the pad first: it is the geom that meets the surface
    tool.sort_by_key(|&g| Some(g) != scene.pad);
    let env: Vec<GeomId> = m
        .geoms()
        .filter(|&g| m.body_in_subtree(m.geom_body(g), surface))
        .collect();
    let name = |g: GeomId| m.geom_name(g).unwrap_or_else(|| format!("#{}", g.index()));
    let body = |g: GeomId| m.body_name(m.geom_body(g)).unwrap_or_default();
    let (ty, af) = (m.geom_contype(), m.geom_conaffinity());
    for &a in &tool {
        for &b in &env {
            let Some(why) = collides(m, a, b) else {
                continue;
            };
            let bits =
                |g: GeomId| format!("contype {}, conaffinity {}", ty[g.index()], af[g.index()]);
            let fix = match why {
                Collides::Pair => format!(
                    "an explicit <contact><pair geom1=\"{}\" geom2=\"{}\"/> makes them collide: \
                     remove it",
                    name(a),
                    name(b)
                ),
                Collides::Bits => {
                    let bit = free_bit(env.iter().map(|g| af[g.index()]));
                    format!(
                        "give the tool's geoms contact bits that miss the {what}'s, \
                         (contype & conaffinity of the other) = 0 both ways{} — or exclude \
                         the bodies: <contact><exclude body1=\"{}\" body2=\"{}\"/></contact>",
                        bit.map(|b| format!(
                            ", e.g. contype=\"{b}\" conaffinity=\"0\" on `{}` (the {what}'s \
                             conaffinity has no bit {b})",
                            name(a)
                        ))
                        .unwrap_or_default(),
                        body(a),
                        body(b)
                    )
                }
            };
            lines.push(CheckLine::fail(
                CHECK,
                format!(
                    "the tool's geom `{}` (body `{}`, {}) collides with the {what}'s `{}` \
                     (body `{}`, {}): MuJoCo's rigid contact, not implab's surface law, would \
                     carry the press; {fix}",
                    name(a),
                    body(a),
                    bits(a),
                    name(b),
                    body(b),
                    bits(b)
                ),
            ));
            return;
        }
    }
    lines.push(CheckLine::ok(
        CHECK,
        format!(
            "{} geoms of the tool against {} of the {what}: none collide (contact bits, \
             welded and parent bodies, exclusions and pairs as MuJoCo 2.2 applies them)",
            tool.len(),
            env.len()
        ),
    ));
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    /// A pad resting 1 mm deep in a table top, on a body of its own (a joint:
    /// not welded to its parent `arm`), with the pad's and the table's
    /// attributes `pad`, `top`, and the model's extra `tail`.
    fn model(pad: &str, top: &str, tail: &str) -> Model {
        let xml = format!(
            r#"<mujoco>
              <worldbody>
                <body name="table" pos="0 0 0">
                  <geom name="top" type="box" size="0.5 0.5 0.02" pos="0 0 -0.02" {top}/>
                </body>
                <body name="arm" pos="0 0 0.5">
                  <joint name="j" type="slide" axis="0 0 1"/>
                  <geom name="link" type="capsule" size="0.02 0.1" {pad}/>
                  <body name="tool" pos="0 0 -0.496">
                    <joint name="k" type="slide" axis="1 0 0"/>
                    <geom name="pad" type="box" size="0.03 0.03 0.005" {pad}/>
                  </body>
                </body>
              </worldbody>
              {tail}
            </mujoco>"#
        );
        Model::from_xml_str("pad.xml", &xml).unwrap()
    }

    /// Whether MuJoCo itself finds a contact between the pad and the top.
    fn mujoco_contact(m: Model) -> bool {
        let m = Arc::new(m);
        let (pad, top) = (m.geom("pad").unwrap(), m.geom("top").unwrap());
        let mut d = implab_mujoco::Data::new(m.clone()).unwrap();
        d.forward();
        let found = d
            .contacts()
            .any(|c| (c.geom1, c.geom2) == (pad, top) || (c.geom1, c.geom2) == (top, pad));
        found
    }

    #[test]
    fn the_rules_predict_mujocos_own_contacts() {
        let cases = [
            ("", "", "", true),
            (
                r#"contype="2" conaffinity="0""#,
                r#"contype="1" conaffinity="1""#,
                "",
                false,
            ),
            (
                r#"contype="2" conaffinity="0""#,
                r#"contype="1" conaffinity="3""#,
                "",
                true,
            ),
            (
                "",
                "",
                r#"<contact><exclude body1="tool" body2="table"/></contact>"#,
                false,
            ),
            (
                r#"contype="0" conaffinity="0""#,
                r#"contype="0" conaffinity="0""#,
                r#"<contact><pair geom1="pad" geom2="top"/></contact>"#,
                true,
            ),
            (
                "",
                "",
                r#"<option><flag contact="disable"/></option>"#,
                false,
            ),
        ];
        for (pad, top, tail, expected) in cases {
            let m = model(pad, top, tail);
            let (a, b) = (m.geom("pad").unwrap(), m.geom("top").unwrap());
            let predicted = collides(&m, a, b).is_some();
            assert_eq!(predicted, expected, "{pad} | {top} | {tail}");
            assert_eq!(
                mujoco_contact(m),
                expected,
                "MuJoCo: {pad} | {top} | {tail}"
            );
        }
    }

    #[test]
    fn a_body_and_its_parent_do_not_collide_unless_the_filter_is_off() {
        for (tail, expected) in [
            ("", false),
            (r#"<option><flag filterparent="disable"/></option>"#, true),
        ] {
            let m = model("", "", tail);
            let (pad, link) = (m.geom("pad").unwrap(), m.geom("link").unwrap());
            assert_eq!(collides(&m, pad, link).is_some(), expected, "{tail}");
        }
    }

    #[test]
    fn a_free_bit_misses_every_affinity() {
        assert_eq!(free_bit([1, 3].into_iter()), Some(4));
        assert_eq!(free_bit([0].into_iter()), Some(1));
    }
}
