//! The typed settings of a scenario: every mode, loop and preset a scenario
//! names by a string is one of these enums once the file is read.
//!
//! Each variant has exactly two spellings: [`key`](InnerLoopKind::key), the value
//! written in a scenario file (and in a sweep's CSV, so that it can be read
//! back), and [`label`](InnerLoopKind::label) (also its `Display`), the one name
//! every figure, legend and summary shows. An unknown value in a file is
//! refused by serde naming the key and listing the accepted values.

use std::fmt;

/// What every setting enum offers: its variants, each with its file spelling
/// and its display label (the scenario schema names a setting's values
/// through this, [`crate::schema`]).
pub trait Setting: Copy + Eq + fmt::Debug + Send + Sync + 'static {
    /// Every variant, in the order the documentation lists them.
    fn all() -> &'static [Self];
    /// The spelling in a scenario file (and in a sweep's CSV).
    fn key(self) -> &'static str;
    /// The name figures, legends and summaries show.
    fn label(self) -> &'static str;
}

/// The display label of the variant of `T` spelt `key`, if any.
#[must_use]
pub fn label_in<T: Setting>(key: &str) -> Option<&'static str> {
    T::all().iter().find(|v| v.key() == key).map(|v| v.label())
}

/// The accepted spellings of `T`, comma-separated (for error messages).
#[must_use]
pub fn keys_of<T: Setting>() -> String {
    T::all()
        .iter()
        .map(|v| v.key())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Defines a setting enum with its file spelling, its display label, the list of
/// every variant and parsing from the file spelling.
macro_rules! setting {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$vmeta:meta])* $var:ident = ($key:literal, $label:literal), )+
        }
    ) => {
        $(#[$meta])*
        #[derive(
            Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord,
            serde::Serialize,
        )]
        pub enum $name {
            $( $(#[$vmeta])* #[serde(rename = $key)] $var, )+
        }

        impl $name {
            /// Every variant, in the order the documentation lists them.
            pub const ALL: &'static [$name] = &[$($name::$var),+];

            /// The spelling in a scenario file (and in a sweep's CSV).
            #[must_use]
            pub const fn key(self) -> &'static str {
                match self { $($name::$var => $key),+ }
            }

            /// The name figures, legends and summaries show.
            #[must_use]
            pub const fn label(self) -> &'static str {
                match self { $($name::$var => $label),+ }
            }

            /// The variant a scenario spelling names, if any.
            #[must_use]
            pub fn from_key(key: &str) -> Option<Self> {
                Self::ALL.iter().copied().find(|v| v.key() == key)
            }

            /// The accepted spellings, comma-separated (for error messages).
            #[must_use]
            pub fn keys() -> String {
                Self::ALL.iter().map(|v| v.key()).collect::<Vec<_>>().join(", ")
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.label())
            }
        }

        impl Setting for $name {
            fn all() -> &'static [Self] {
                Self::ALL
            }
            fn key(self) -> &'static str {
                $name::key(self)
            }
            fn label(self) -> &'static str {
                $name::label(self)
            }
        }

        // by hand, so that a number, a bool or a table where the name goes is
        // refused listing the accepted names (serde's derive says "invalid
        // type: unit variant, expected string only")
        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct Names;
                impl serde::de::Visitor<'_> for Names {
                    type Value = $name;
                    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                        write!(f, "one of {} (a quoted name)", $name::keys())
                    }
                    fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<$name, E> {
                        $name::from_key(s).ok_or_else(|| {
                            E::custom(format!(
                                "unknown value `{s}`; expected one of {}",
                                $name::keys()
                            ))
                        })
                    }
                }
                d.deserialize_any(Names)
            }
        }

        impl std::str::FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                Self::from_key(s)
                    .ok_or_else(|| format!("unknown value `{s}`; one of {}", Self::keys()))
            }
        }
    };
}

setting! {
    /// `controller.inner`: the inner loop that turns the reference into joint torques.
    pub enum InnerLoopKind {
        /// Time-delay control, eq. (6) (section `[tdc]`).
        Tdc = ("tdc", "TDC"),
        /// TDC with the incremental (PID-like) form, eq. (7) (section `[tdc]`).
        TdcPid = ("tdc_pid", "TDC-PID"),
        /// Joint PID with nominal gravity compensation: the commercial baseline
        /// (section `[joint]`).
        JointPid = ("joint_pid", "joint PID"),
        /// Joint PD with nominal gravity compensation (section `[joint]`).
        JointPd = ("joint_pd", "joint PD"),
        /// Fuzzy self-tuning joint PD, paper 001 (section `[joint]`).
        FuzzyPd = ("fuzzy_pd", "fuzzy PD"),
        /// Dynamics-based impedance control from the nominal model; it realises the
        /// `[impedance]` itself and replaces the outer loop (section `[dbic]`).
        Dbic = ("dbic", "DB-IC"),
    }
}

setting! {
    /// `nominal.friction`: the joint friction the controller's dynamic model
    /// holds (and DB-IC compensates).
    pub enum FrictionModel {
        /// No friction in the model.
        None = ("none", "no friction model"),
        /// The URDF's `<dynamics damping friction>`: viscous and Coulomb
        /// friction, the Coulomb part smoothed as `tanh(q̇/v_s)`.
        Urdf = ("urdf", "URDF friction"),
    }
}

setting! {
    /// `controller.outer`: the outer loop that turns x_d and the sensed force into x_r.
    pub enum OuterLoopKind {
        /// Eq. (1): the target impedance driven by the interaction force.
        Impedance = ("impedance", "impedance"),
        /// The impedance driven by F_int − F_des on the compliant axes (paper 001).
        ForceTracking = ("force_tracking", "force tracking"),
    }
}

setting! {
    /// `sensor.mode`: what the force/torque sensor measures.
    pub enum SensorMode {
        /// Contact forces only.
        Contacts = ("contacts", "contacts"),
        /// Also the tool's gravity and inertial load, as a real sensor.
        Physical = ("physical", "physical"),
    }
}

setting! {
    /// `sensor.preset`: the AFT200 settings a sensor section starts from.
    pub enum SensorPreset {
        /// No non-ideality.
        Ideal = ("ideal", "ideal"),
        /// The datasheet's noise (σ 0.4 N / 0.025 N·m).
        Datasheet = ("datasheet", "datasheet"),
        /// The measured noise and drift.
        Measured = ("measured", "measured"),
    }
}

setting! {
    /// `sensor.quantisation`: the step the transmitted wrench is rounded to.
    pub enum Quantisation {
        /// The CAN frame's step (0.01 N, 0.002 N·m).
        Can = ("can", "CAN step"),
        /// The stated resolution (0.15 N, 0.015 N·m).
        Resolution = ("resolution", "stated resolution"),
        /// No rounding.
        None = ("none", "none"),
    }
}

setting! {
    /// `task`: what the tool is asked to do (each with its own section).
    pub enum TaskKind {
        /// Approach, press, wipe a line on the planned table, hold, retract
        /// (section `[trajectory]`).
        PressAndWipe = ("press_and_wipe", "press and wipe"),
        /// Approach, press one point of the planned table, retract (section
        /// `[press_and_hold]`).
        PressAndHold = ("press_and_hold", "press and hold"),
        /// A horizontal circle with a desired contact force from a given time
        /// on (section `[circle]`).
        Circle = ("circle", "circle"),
        /// Minimum-jerk moves through a list of poses with durations (section
        /// `[waypoints]`).
        Waypoints = ("waypoints", "waypoints"),
    }
}

impl TaskKind {
    /// The section that holds the task's geometry and timing.
    #[must_use]
    pub const fn section(self) -> &'static str {
        match self {
            TaskKind::PressAndWipe => "trajectory",
            TaskKind::PressAndHold => "press_and_hold",
            TaskKind::Circle => "circle",
            TaskKind::Waypoints => "waypoints",
        }
    }
}

setting! {
    /// `environment`: what the tool can touch besides MuJoCo's own contacts.
    pub enum EnvironmentKind {
        /// The compliant table top and its dinnerware (section `[table]`).
        Table = ("table", "table"),
        /// The compliant inner wall of a ring (section `[ring]`).
        Ring = ("ring", "ring"),
        /// Nothing: free space.
        FreeSpace = ("free_space", "free space"),
    }
}

setting! {
    /// `circle.contact`: where a circle's planned contact normal points.
    pub enum CircleContact {
        /// Along the circle's radius: the tool presses outward on a wall around
        /// the circle (a ring), and the task frame turns with the path.
        Radial = ("radial", "radial"),
        /// Along the circle's axis (base z): the tool presses down on a
        /// horizontal surface below the circle.
        Axial = ("axial", "axial"),
    }
}

setting! {
    /// `excitation.signal`: the virtual hand's signal family.
    pub enum Signal {
        /// Schroeder-phased multisine on exact DFT bins.
        Multisine = ("multisine", "multisine"),
        /// Logarithmic chirp, analysed with Welch's method.
        Chirp = ("chirp", "chirp"),
    }
}

setting! {
    /// `excitation.design`: which DFT bins a multisine excites (see
    /// [`crate::plan::excitation`]).
    pub enum Design {
        /// Odd bins, with the middle one of every three left unexcited (and every even bin).
        Odd = ("odd", "odd"),
        /// Log-spaced bins over the band.
        Log = ("log", "log"),
    }
}

setting! {
    /// `excitation.axis`, `perturbation.axis`: a translation axis of the task frame.
    pub enum TranslationAxis {
        /// The task frame's x.
        X = ("x", "x"),
        /// The task frame's y.
        Y = ("y", "y"),
        /// The task frame's z (the surface normal of a press).
        Z = ("z", "z"),
    }
}

impl TranslationAxis {
    /// The axis' index in the task frame (x 0, y 1, z 2).
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            TranslationAxis::X => 0,
            TranslationAxis::Y => 1,
            TranslationAxis::Z => 2,
        }
    }
}

setting! {
    /// `video.background`: what the film shows behind the scene.
    pub enum Background {
        /// The scene's own sky.
        Scene = ("scene", "scene"),
        /// Plain white.
        White = ("white", "white"),
        /// No background (stills only: an MP4 has no transparency).
        Transparent = ("transparent", "transparent"),
    }
}

setting! {
    /// `waypoints.frame`: the frame the waypoints' poses are written in.
    pub enum WaypointFrame {
        /// The robot's base frame.
        Base = ("base", "base"),
        /// The planned table's surface frame (z its outward normal); the task
        /// frame is then that of the table.
        Table = ("table", "planned table"),
    }
}
impl SensorPreset {
    /// The AFT200 settings of this preset.
    #[must_use]
    pub fn config(self) -> implab_sim::Aft200Config {
        use implab_sim::Aft200Config;
        match self {
            SensorPreset::Ideal => Aft200Config::ideal(),
            SensorPreset::Datasheet => Aft200Config::datasheet(),
            SensorPreset::Measured => Aft200Config::measured(),
        }
    }
}

impl Quantisation {
    /// The quantisation step of this choice (none: no rounding).
    #[must_use]
    pub fn step(self) -> Option<implab_sim::Wrench> {
        use implab_sim::Aft200Config;
        match self {
            Quantisation::Can => Some(Aft200Config::can_step()),
            Quantisation::Resolution => Some(Aft200Config::stated_resolution()),
            Quantisation::None => None,
        }
    }
}

/// `controller.inner` or `controller.outer` as written: one of the built-in
/// loops (`K`: [`InnerLoopKind`] or [`OuterLoopKind`]) or a user's loop by
/// the name its factory registers (see [`crate::registry`]).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LoopChoice<K> {
    /// A built-in loop.
    Builtin(K),
    /// A user's loop, by its registered name.
    User(String),
}

/// `controller.inner`: a built-in inner loop or a user's.
pub type InnerLoopChoice = LoopChoice<InnerLoopKind>;
/// `controller.outer`: a built-in outer loop or a user's.
pub type OuterLoopChoice = LoopChoice<OuterLoopKind>;

impl<K: Setting> LoopChoice<K> {
    /// The spelling in a scenario file: the built-in loop's key or the user
    /// loop's name.
    #[must_use]
    pub fn key(&self) -> &str {
        match self {
            LoopChoice::Builtin(k) => k.key(),
            LoopChoice::User(n) => n,
        }
    }

    /// The name figures and legends show: the built-in loop's label, or the
    /// user loop's name.
    #[must_use]
    pub fn label(&self) -> &str {
        match self {
            LoopChoice::Builtin(k) => k.label(),
            LoopChoice::User(n) => n,
        }
    }

    /// The built-in loop, if it is one.
    #[must_use]
    pub fn builtin(&self) -> Option<K> {
        match self {
            LoopChoice::Builtin(k) => Some(*k),
            LoopChoice::User(_) => None,
        }
    }

    /// The user loop's name, if it is one.
    #[must_use]
    pub fn user(&self) -> Option<&str> {
        match self {
            LoopChoice::Builtin(_) => None,
            LoopChoice::User(n) => Some(n),
        }
    }

    /// A written value: the built-in loop it spells, else a user's loop of
    /// that name (whether one is registered is checked with the scenario,
    /// [`crate::registry::Registry`]).
    #[must_use]
    pub fn from_text(text: &str) -> Self {
        K::all().iter().find(|k| k.key() == text).map_or_else(
            || LoopChoice::User(text.to_owned()),
            |&k| LoopChoice::Builtin(k),
        )
    }
}

impl<K> From<K> for LoopChoice<K> {
    fn from(k: K) -> Self {
        LoopChoice::Builtin(k)
    }
}

impl<K: PartialEq> PartialEq<K> for LoopChoice<K> {
    fn eq(&self, other: &K) -> bool {
        matches!(self, LoopChoice::Builtin(k) if k == other)
    }
}

impl<K: Setting> fmt::Display for LoopChoice<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

impl<K: Setting> serde::Serialize for LoopChoice<K> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.key())
    }
}

impl<'de, K: Setting> serde::Deserialize<'de> for LoopChoice<K> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Ok(LoopChoice::from_text(&text))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_and_labels_are_distinct() {
        for &v in InnerLoopKind::ALL {
            assert_eq!(InnerLoopKind::from_key(v.key()), Some(v));
            assert_eq!(v.to_string(), v.label());
        }
        let mut labels: Vec<_> = InnerLoopKind::ALL.iter().map(|v| v.label()).collect();
        labels.sort_unstable();
        labels.dedup();
        assert_eq!(labels.len(), InnerLoopKind::ALL.len());
    }

    #[test]
    fn an_unknown_spelling_lists_the_accepted_ones() {
        let e = "tdcc".parse::<InnerLoopKind>().unwrap_err();
        assert!(
            e.contains("tdcc") && e.contains("tdc, tdc_pid, joint_pid"),
            "{e}"
        );
    }

    #[test]
    fn serde_reads_the_file_spelling() {
        #[derive(serde::Deserialize)]
        struct S {
            inner: InnerLoopKind,
        }
        let s: S = toml::from_str("inner = \"fuzzy_pd\"").unwrap();
        assert_eq!(s.inner, InnerLoopKind::FuzzyPd);
        let e = toml::from_str::<S>("inner = \"pid\"")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("pid") && e.contains("dbic"), "{e}");
    }

    /// Every setting enum, given a number, a bool, an array or a table in
    /// place of its name, and a misspelled name: the message lists every
    /// accepted name (never serde's "unit variant").
    #[test]
    fn every_enum_given_a_non_name_lists_its_names() {
        fn check<T: serde::de::DeserializeOwned + std::fmt::Debug>(keys: &str) {
            #[derive(serde::Deserialize, Debug)]
            #[allow(dead_code)]
            struct S<T> {
                v: T,
            }
            for bad in [
                "5",
                "-1",
                "2.5",
                "true",
                "[1]",
                "{ a = 1 }",
                "\"nope\"",
                "\"\"",
            ] {
                let e = toml::from_str::<S<T>>(&format!("v = {bad}"))
                    .unwrap_err()
                    .to_string();
                assert!(e.contains(keys), "{bad}: {e}");
                assert!(!e.contains("unit variant"), "{bad}: {e}");
            }
        }
        check::<InnerLoopKind>(&InnerLoopKind::keys());
        check::<FrictionModel>(&FrictionModel::keys());
        check::<OuterLoopKind>(&OuterLoopKind::keys());
        check::<SensorMode>(&SensorMode::keys());
        check::<SensorPreset>(&SensorPreset::keys());
        check::<Quantisation>(&Quantisation::keys());
        check::<TaskKind>(&TaskKind::keys());
        check::<EnvironmentKind>(&EnvironmentKind::keys());
        check::<CircleContact>(&CircleContact::keys());
        check::<WaypointFrame>(&WaypointFrame::keys());
        check::<Signal>(&Signal::keys());
        check::<Design>(&Design::keys());
        check::<TranslationAxis>(&TranslationAxis::keys());
        check::<Background>(&Background::keys());
    }

    /// The class, from the file: a scenario whose excitation signal, design or
    /// axis, perturbation axis or video background is a number is refused at
    /// that key's line, listing the accepted names.
    #[test]
    fn a_number_for_a_named_setting_is_refused_listing_the_names() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let file = dir.join("impedance_response.toml");
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, keys) in [
            ("signal = \"multisine\"", Signal::keys()),
            ("axis = \"z\"", TranslationAxis::keys()),
        ] {
            assert!(text.contains(line), "{line}");
            let bad = text.replacen(line, &format!("{} = 5", line.split(' ').next().unwrap()), 1);
            let e = crate::Scenario::parse(&file, &bad).unwrap_err().to_string();
            assert!(
                e.contains(&keys) && e.contains("excitation."),
                "{line}: {e}"
            );
        }
        let bad = text.replacen("[excitation]\n", "[excitation]\ndesign = 5\n", 1);
        let e = crate::Scenario::parse(&file, &bad).unwrap_err().to_string();
        assert!(
            e.contains(&Design::keys()) && e.contains("excitation.design"),
            "{e}"
        );
    }
}
