//! What a check of a model reads that a simulation does not: the kinds of
//! joints, sensors and geoms, what each is attached to, the collision filters
//! (contact exclusions, explicit pairs, the parent filter), and, of a state,
//! the joint axes and the bodies' inertial frames in the world.

use crate::compat;
use crate::data::Data;
use crate::model::{ActuatorId, BodyId, GeomId, JointId, Model, SensorId, SiteId};

/// The kind of a MuJoCo joint (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// A free joint (6 coordinates).
    Free,
    /// A ball joint (a quaternion).
    Ball,
    /// A slide joint: translation along its axis, m.
    Slide,
    /// A hinge joint: rotation about its axis, rad.
    Hinge,
}

impl std::fmt::Display for JointType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            JointType::Free => "free",
            JointType::Ball => "ball",
            JointType::Slide => "slide",
            JointType::Hinge => "hinge",
        })
    }
}

/// The MJCF element name of each sensor type MuJoCo 2.2 has, by its
/// `mjtSensor` value (looked up by constant: the values differ between
/// engines).
const SENSOR_NAMES: [(compat::sensor::Type, &str); 37] = [
    (compat::sensor::mjSENS_TOUCH, "touch"),
    (compat::sensor::mjSENS_ACCELEROMETER, "accelerometer"),
    (compat::sensor::mjSENS_VELOCIMETER, "velocimeter"),
    (compat::sensor::mjSENS_GYRO, "gyro"),
    (compat::sensor::mjSENS_FORCE, "force"),
    (compat::sensor::mjSENS_TORQUE, "torque"),
    (compat::sensor::mjSENS_MAGNETOMETER, "magnetometer"),
    (compat::sensor::mjSENS_RANGEFINDER, "rangefinder"),
    (compat::sensor::mjSENS_JOINTPOS, "jointpos"),
    (compat::sensor::mjSENS_JOINTVEL, "jointvel"),
    (compat::sensor::mjSENS_TENDONPOS, "tendonpos"),
    (compat::sensor::mjSENS_TENDONVEL, "tendonvel"),
    (compat::sensor::mjSENS_ACTUATORPOS, "actuatorpos"),
    (compat::sensor::mjSENS_ACTUATORVEL, "actuatorvel"),
    (compat::sensor::mjSENS_ACTUATORFRC, "actuatorfrc"),
    (compat::sensor::mjSENS_BALLQUAT, "ballquat"),
    (compat::sensor::mjSENS_BALLANGVEL, "ballangvel"),
    (compat::sensor::mjSENS_JOINTLIMITPOS, "jointlimitpos"),
    (compat::sensor::mjSENS_JOINTLIMITVEL, "jointlimitvel"),
    (compat::sensor::mjSENS_JOINTLIMITFRC, "jointlimitfrc"),
    (compat::sensor::mjSENS_TENDONLIMITPOS, "tendonlimitpos"),
    (compat::sensor::mjSENS_TENDONLIMITVEL, "tendonlimitvel"),
    (compat::sensor::mjSENS_TENDONLIMITFRC, "tendonlimitfrc"),
    (compat::sensor::mjSENS_FRAMEPOS, "framepos"),
    (compat::sensor::mjSENS_FRAMEQUAT, "framequat"),
    (compat::sensor::mjSENS_FRAMEXAXIS, "framexaxis"),
    (compat::sensor::mjSENS_FRAMEYAXIS, "frameyaxis"),
    (compat::sensor::mjSENS_FRAMEZAXIS, "framezaxis"),
    (compat::sensor::mjSENS_FRAMELINVEL, "framelinvel"),
    (compat::sensor::mjSENS_FRAMEANGVEL, "frameangvel"),
    (compat::sensor::mjSENS_FRAMELINACC, "framelinacc"),
    (compat::sensor::mjSENS_FRAMEANGACC, "frameangacc"),
    (compat::sensor::mjSENS_SUBTREECOM, "subtreecom"),
    (compat::sensor::mjSENS_SUBTREELINVEL, "subtreelinvel"),
    (compat::sensor::mjSENS_SUBTREEANGMOM, "subtreeangmom"),
    (compat::sensor::mjSENS_CLOCK, "clock"),
    (compat::sensor::mjSENS_USER, "user"),
];

/// The MJCF `type` of each geom type, in `mjtGeom` order.
const GEOM_NAMES: [&str; 8] = [
    "plane",
    "hfield",
    "sphere",
    "capsule",
    "ellipsoid",
    "cylinder",
    "box",
    "mesh",
];

impl Model {
    /// The kind of a joint.
    #[must_use]
    pub fn jnt_type(&self, j: JointId) -> JointType {
        match self.ints(self.raw().jnt_type, self.njnt())[j.0] as u32 {
            compat::joint::mjJNT_FREE => JointType::Free,
            compat::joint::mjJNT_BALL => JointType::Ball,
            compat::joint::mjJNT_SLIDE => JointType::Slide,
            _ => JointType::Hinge,
        }
    }

    /// Every joint of a body, in the order MuJoCo applies them.
    pub fn body_joints(&self, b: BodyId) -> impl Iterator<Item = JointId> {
        let n = self.nbody();
        let num = self.ints(self.raw().body_jntnum, n)[b.0].max(0) as usize;
        let adr = self.ints(self.raw().body_jntadr, n)[b.0].max(0) as usize;
        (adr..adr + num).map(JointId)
    }

    /// The name of a site.
    #[must_use]
    pub fn site_name(&self, s: SiteId) -> Option<String> {
        self.id2name(compat::obj::mjOBJ_SITE, s.0)
    }

    /// All sites.
    pub fn sites(&self) -> impl Iterator<Item = SiteId> {
        (0..self.nsite()).map(SiteId)
    }

    /// The name of an actuator.
    #[must_use]
    pub fn actuator_name(&self, a: ActuatorId) -> Option<String> {
        self.id2name(compat::obj::mjOBJ_ACTUATOR, a.0)
    }

    /// The name of keyframe `k` (`0..nkey`).
    #[must_use]
    pub fn key_name(&self, k: usize) -> Option<String> {
        self.id2name(compat::obj::mjOBJ_KEY, k)
    }

    /// The name of a sensor.
    #[must_use]
    pub fn sensor_name(&self, s: SensorId) -> Option<String> {
        self.id2name(compat::obj::mjOBJ_SENSOR, s.0)
    }

    /// All sensors.
    pub fn sensors(&self) -> impl Iterator<Item = SensorId> {
        (0..self.nsensor()).map(SensorId)
    }

    /// A sensor's type as its MJCF element is named (`force`, `torque`,
    /// `framepos`, …).
    #[must_use]
    pub fn sensor_type_name(&self, s: SensorId) -> &'static str {
        let t = self.ints(self.raw().sensor_type, self.nsensor())[s.0];
        SENSOR_NAMES
            .iter()
            .find(|&&(ty, _)| i64::from(ty) == i64::from(t))
            .map_or("unknown", |&(_, name)| name)
    }

    /// The site a sensor is attached to, if it is attached to a site.
    #[must_use]
    pub fn sensor_site(&self, s: SensorId) -> Option<SiteId> {
        let n = self.nsensor();
        let obj = self.ints(self.raw().sensor_objtype, n)[s.0];
        let id = self.ints(self.raw().sensor_objid, n)[s.0];
        (obj == compat::obj::mjOBJ_SITE as i32 && id >= 0).then_some(SiteId(id as usize))
    }

    /// A geom's type as its MJCF `type` attribute names it (`box`,
    /// `cylinder`, …).
    #[must_use]
    pub fn geom_type_name(&self, g: GeomId) -> &'static str {
        let t = self.ints(self.raw().geom_type, self.ngeom())[g.0];
        usize::try_from(t)
            .ok()
            .and_then(|t| GEOM_NAMES.get(t))
            .copied()
            .unwrap_or("unknown")
    }

    /// The body pairs of `<contact><exclude>`: never in contact.
    #[must_use]
    pub fn contact_exclusions(&self) -> Vec<(BodyId, BodyId)> {
        let n = self.raw().nexclude.max(0) as usize;
        self.ints(self.raw().exclude_signature, n)
            .iter()
            // (body1 + o) << 16 | (body2 + o), o per engine (compat)
            .map(|&s| {
                let o = crate::compat::EXCLUDE_SIGNATURE_OFFSET;
                (
                    BodyId(((s >> 16) - o).max(0) as usize),
                    BodyId(((s & 0xFFFF) - o).max(0) as usize),
                )
            })
            .collect()
    }

    /// The geom pairs of `<contact><pair>`: tested whatever their contact bits.
    #[must_use]
    pub fn contact_pairs(&self) -> Vec<(GeomId, GeomId)> {
        let n = self.npair();
        let a = self.ints(self.raw().pair_geom1, n);
        let b = self.ints(self.raw().pair_geom2, n);
        a.iter()
            .zip(b)
            .map(|(&a, &b)| (GeomId(a as usize), GeomId(b as usize)))
            .collect()
    }

    /// Whether MuJoCo leaves out the contacts between a body and its parent
    /// (`<flag filterparent="enable">`, the default).
    #[must_use]
    pub fn filters_parent(&self) -> bool {
        self.raw().opt.disableflags & compat::disable::mjDSBL_FILTERPARENT as i32 == 0
    }
}

impl Data {
    /// A joint's axis in the world frame (`xaxis`, unit vector).
    #[must_use]
    pub fn xaxis(&self, j: JointId) -> [f64; 3] {
        let v = self.reals(self.raw().xaxis, 3 * self.model().njnt());
        [v[3 * j.0], v[3 * j.0 + 1], v[3 * j.0 + 2]]
    }

    /// The orientation of a body's principal inertia axes in the world frame
    /// (`ximat`), row-major 3×3 rotation.
    #[must_use]
    pub fn ximat(&self, b: BodyId) -> [f64; 9] {
        let v = self.reals(self.raw().ximat, 9 * self.model().nbody());
        v[9 * b.0..9 * b.0 + 9].try_into().expect("9 values")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<mujoco>
      <option><flag filterparent="disable"/></option>
      <worldbody>
        <body name="a">
          <joint name="j" type="slide" axis="0 0 1"/>
          <geom name="ga" type="box" size="0.1 0.1 0.1"/>
          <site name="s"/>
          <body name="b" pos="0 0 1">
            <joint name="h" type="hinge" axis="1 0 0"/>
            <geom name="gb" type="cylinder" size="0.1 0.1"/>
          </body>
        </body>
      </worldbody>
      <contact>
        <exclude body1="a" body2="b"/>
        <pair geom1="ga" geom2="gb"/>
      </contact>
      <sensor>
        <torque name="t" site="s"/>
        <framepos name="p" objtype="site" objname="s"/>
      </sensor>
    </mujoco>"#;

    #[test]
    fn kinds_attachments_and_filters_are_read() {
        let m = Model::from_xml_str("inspect.xml", XML).unwrap();
        let (j, h) = (m.joint("j").unwrap(), m.joint("h").unwrap());
        assert_eq!(m.jnt_type(j), JointType::Slide);
        assert_eq!(m.jnt_type(h), JointType::Hinge);
        assert_eq!(
            m.body_joints(m.body("b").unwrap()).collect::<Vec<_>>(),
            vec![h]
        );
        let (t, p) = (m.sensor("t").unwrap(), m.sensor("p").unwrap());
        assert_eq!(m.sensor_type_name(t), "torque");
        assert_eq!(m.sensor_type_name(p), "framepos");
        assert_eq!(m.sensor_site(t), Some(m.site("s").unwrap()));
        assert_eq!(m.sensor_name(p).as_deref(), Some("p"));
        assert_eq!(m.geom_type_name(m.geom("gb").unwrap()), "cylinder");
        let (a, b) = (m.body("a").unwrap(), m.body("b").unwrap());
        assert_eq!(m.contact_exclusions(), vec![(a, b)]);
        assert_eq!(
            m.contact_pairs(),
            vec![(m.geom("ga").unwrap(), m.geom("gb").unwrap())]
        );
        assert!(!m.filters_parent());
        let mut d = Data::new(std::sync::Arc::new(m)).unwrap();
        d.kinematics();
        assert_eq!(d.xaxis(h), [1.0, 0.0, 0.0]);
        assert_eq!(d.ximat(b)[8], 1.0);
    }
}
