//! The user's own loops a scenario may name, and their settings sections.
//!
//! A program that brings its own inner or outer loop registers it by name
//! ([`Registry::register`]); a scenario read with that registry may then
//! name it (`controller.inner = "clik"`), and names it by default when it
//! names no loop of that role itself. A loop may take a section of its own
//! (`[clik]`, a [`LoopSettings`] type): the scenario accepts the section,
//! deserialises it into the loop's type with the same file, line and key
//! errors as the built-in sections, and a sweep may vary its keys like any
//! other (`key = "clik.gain"`).

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::Invalid;
use crate::kinds::{InnerLoopKind, LoopChoice, OuterLoopKind, Setting};
pub use crate::raw::UserSection;

/// The settings of a user's loop: the section it is read from, deserialised
/// with serde (use `#[serde(deny_unknown_fields)]` to refuse a misspelt key,
/// `#[serde(default)]` for keys a scenario may leave out).
pub trait LoopSettings: DeserializeOwned + Serialize + 'static {
    /// The section's name (`"clik"` for `[clik]`): a plain name that no
    /// built-in section has.
    const SECTION: &'static str;

    /// Checks the values beyond their types.
    ///
    /// # Errors
    /// `(key, message)` with the key inside the section (`"gain"`), which
    /// the error names with the section (`clik.gain`) and its line.
    fn validate(&self) -> Result<(), Invalid> {
        Ok(())
    }
}

/// How a user's settings section is read: its name and its type's reader.
#[derive(Clone, Copy)]
pub struct SettingsSection {
    /// The section's name.
    pub name: &'static str,
    read: fn(&toml::Table) -> Result<Vec<String>, Invalid>,
}

impl fmt::Debug for SettingsSection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SettingsSection")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl SettingsSection {
    /// The section of the settings type `T`.
    #[must_use]
    pub fn of<T: LoopSettings>() -> Self {
        SettingsSection {
            name: T::SECTION,
            read: read_section::<T>,
        }
    }

    /// Reads a section as written into its type, checks it, and lists its
    /// leaf keys (the defaults filled in), dotted with the section's name.
    ///
    /// # Errors
    /// `(key, message)` with the full dotted key (`clik.gain`).
    pub fn read(&self, table: &toml::Table) -> Result<Vec<String>, Invalid> {
        let keys = (self.read)(table).map_err(|(k, m)| (self.dotted(&k), m))?;
        Ok(keys.iter().map(|k| self.dotted(k)).collect())
    }

    fn dotted(&self, key: &str) -> String {
        if key.is_empty() {
            self.name.to_string()
        } else {
            format!("{}.{key}", self.name)
        }
    }
}

/// A section read into `T` (checked), and its leaf keys within the section.
fn read_section<T: LoopSettings>(table: &toml::Table) -> Result<Vec<String>, Invalid> {
    let value: T = settings_from(table)?;
    value.validate()?;
    let back = toml::Value::try_from(&value)
        .map_err(|e| (String::new(), format!("cannot be written back: {e}")))?;
    let mut keys = Vec::new();
    leaves("", &back, &mut keys);
    Ok(keys)
}

/// A user's section deserialised into its settings type, with the key
/// (inside the section) of the first value that does not fit.
///
/// # Errors
/// `(key, message)`, the key relative to the section.
pub fn settings_from<T: DeserializeOwned>(table: &toml::Table) -> Result<T, Invalid> {
    crate::deserialize::deserialize_doc(table)
}

/// The leaf keys of a value: its tables' keys, dotted; arrays are leaves.
fn leaves(at: &str, v: &toml::Value, out: &mut Vec<String>) {
    match v.as_table() {
        Some(t) => {
            for (k, x) in t {
                let key = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                leaves(&key, x, out);
            }
        }
        None => out.push(at.to_string()),
    }
}

/// Which loop a user's loop takes the place of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The inner loop (`controller.inner`).
    Inner,
    /// The outer loop (`controller.outer`).
    Outer,
}

impl Role {
    /// The key that names the loop of this role.
    #[must_use]
    pub fn key(self) -> &'static str {
        match self {
            Role::Inner => "controller.inner",
            Role::Outer => "controller.outer",
        }
    }

    fn word(self) -> &'static str {
        match self {
            Role::Inner => "inner",
            Role::Outer => "outer",
        }
    }

    fn builtin_keys(self) -> String {
        match self {
            Role::Inner => crate::kinds::keys_of::<InnerLoopKind>(),
            Role::Outer => crate::kinds::keys_of::<OuterLoopKind>(),
        }
    }

    fn is_builtin(self, name: &str) -> bool {
        match self {
            Role::Inner => InnerLoopKind::all().iter().any(|k| k.key() == name),
            Role::Outer => OuterLoopKind::all().iter().any(|k| k.key() == name),
        }
    }
}

/// A user's loop as a scenario knows it.
#[derive(Debug, Clone)]
pub struct UserLoop {
    /// Which loop it replaces.
    pub role: Role,
    /// Its name (`controller.inner = "<name>"`).
    pub name: String,
    /// Its settings section, if it takes one.
    pub settings: Option<SettingsSection>,
}

/// Why a loop cannot be registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct RegistryError(pub String);

/// The user loops a scenario may name (none: only the built-in ones).
#[derive(Debug, Clone, Default)]
pub struct Registry {
    loops: Arc<Vec<UserLoop>>,
    lenient: bool,
}

/// A plain name: letters, digits, `_` and `-`, starting with a letter.
fn plain(name: &str) -> bool {
    name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

impl Registry {
    /// The built-in loops only.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// What reading a run's own copy of its scenario needs: any loop name
    /// is taken as a user's, any section no built-in key names as a user's
    /// section (kept as written, unchecked): the copy was checked when it ran.
    #[must_use]
    pub fn lenient() -> Self {
        Registry {
            loops: Arc::default(),
            lenient: true,
        }
    }

    /// Whether this is [`Registry::lenient`].
    #[must_use]
    pub fn is_lenient(&self) -> bool {
        self.lenient
    }

    /// Adds a user's loop.
    ///
    /// # Errors
    /// A name that is not plain, that a built-in loop has, or that is
    /// registered already; a settings section named like a built-in
    /// section or another loop's.
    pub fn register(&mut self, l: UserLoop) -> Result<(), RegistryError> {
        let fail = |m: String| Err(RegistryError(m));
        if !plain(&l.name) {
            return fail(format!(
                "a loop's name is a plain name (a letter, then letters, digits, _ and -), \
                 got `{}`",
                l.name
            ));
        }
        if l.role.is_builtin(&l.name) {
            return fail(format!(
                "`{}` is the name of a built-in {} loop ({}): give yours a name of its own",
                l.name,
                l.role.word(),
                l.role.builtin_keys()
            ));
        }
        if self.find(l.role, &l.name).is_some() {
            return fail(format!(
                "two {} loops are named `{}`",
                l.role.word(),
                l.name
            ));
        }
        if let Some(s) = &l.settings {
            if !plain(s.name) || crate::schema::sections().contains(&s.name) {
                return fail(format!(
                    "loop `{}`: its settings section `[{}]` must be a plain name that no \
                     built-in section has",
                    l.name, s.name
                ));
            }
            if self.section(s.name).is_some() {
                return fail(format!(
                    "loop `{}`: another loop reads the section `[{}]` already",
                    l.name, s.name
                ));
            }
        }
        Arc::make_mut(&mut self.loops).push(l);
        Ok(())
    }

    /// The registered loops, in the order they were registered.
    #[must_use]
    pub fn loops(&self) -> &[UserLoop] {
        &self.loops
    }

    /// The user's loop of this role and name.
    #[must_use]
    pub fn find(&self, role: Role, name: &str) -> Option<&UserLoop> {
        self.loops.iter().find(|l| l.role == role && l.name == name)
    }

    /// The loop a scenario that names no loop of this role gets: the first
    /// registered one (none: the built-in default).
    #[must_use]
    pub fn default_loop(&self, role: Role) -> Option<&UserLoop> {
        self.loops.iter().find(|l| l.role == role)
    }

    fn section(&self, name: &str) -> Option<&SettingsSection> {
        self.loops
            .iter()
            .filter_map(|l| l.settings.as_ref())
            .find(|s| s.name == name)
    }

    /// Names the registered default loops in a document that names no loop
    /// of their role (`controller.inner = "<name>"`), so that every output of
    /// the run (its scenario copy, a sweep's fingerprint) says which ran.
    pub fn name_defaults(&self, doc: &mut toml::Table) {
        for role in [Role::Inner, Role::Outer] {
            let Some(l) = self.default_loop(role) else {
                continue;
            };
            let ctl = doc
                .entry("controller")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let Some(ctl) = ctl.as_table_mut() {
                let key = &role.key()["controller.".len()..];
                ctl.entry(key)
                    .or_insert_with(|| toml::Value::String(l.name.clone()));
            }
        }
    }

    /// Splits the user sections off a document: the document without them
    /// and each read by its loop's settings type.
    ///
    /// # Errors
    /// `(key, message)` of the first bad value of a user section.
    pub fn split(
        &self,
        doc: &toml::Table,
    ) -> Result<(toml::Table, BTreeMap<String, UserSection>), Invalid> {
        let builtin = crate::schema::sections();
        let mut rest = toml::Table::new();
        let mut user = BTreeMap::new();
        for (k, v) in doc {
            let section = self.section(k);
            let foreign = self.lenient && !builtin.contains(&k.as_str());
            match (section, v.as_table()) {
                (Some(s), Some(t)) => {
                    let keys = s.read(t)?;
                    user.insert(
                        k.clone(),
                        UserSection {
                            table: t.clone(),
                            keys,
                        },
                    );
                }
                (Some(_), None) => return Err((k.clone(), "must be a table ([section])".into())),
                (None, Some(t)) if foreign => {
                    // unchecked: its keys are the ones written
                    let mut keys = Vec::new();
                    leaves(k, v, &mut keys);
                    user.insert(
                        k.clone(),
                        UserSection {
                            table: t.clone(),
                            keys,
                        },
                    );
                }
                _ => {
                    rest.insert(k.clone(), v.clone());
                }
            }
        }
        // a registered section the file leaves out: its type's defaults
        for s in self.loops.iter().filter_map(|l| l.settings.as_ref()) {
            if !user.contains_key(s.name) {
                let table = toml::Table::new();
                let keys = s.read(&table)?;
                user.insert(s.name.to_string(), UserSection { table, keys });
            }
        }
        Ok((rest, user))
    }

    /// Checks that a loop the scenario names is built in or registered.
    ///
    /// # Errors
    /// `(controller.inner | controller.outer, message)` listing the loops
    /// it may name.
    pub fn check_choice<K: Setting>(&self, role: Role, c: &LoopChoice<K>) -> Result<(), Invalid> {
        let LoopChoice::User(name) = c else {
            return Ok(());
        };
        if self.lenient || self.find(role, name).is_some() {
            return Ok(());
        }
        let users: Vec<&str> = self
            .loops
            .iter()
            .filter(|l| l.role == role)
            .map(|l| l.name.as_str())
            .collect();
        let theirs = if users.is_empty() {
            " (a loop of your own is known to the program that registers it: \
             `implab::cli::main_with`)"
                .to_string()
        } else {
            format!(", or this program's {}", users.join(", "))
        };
        Err((
            role.key().into(),
            format!(
                "unknown {} loop `{name}`; one of {}{theirs}",
                role.word(),
                role.builtin_keys()
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, serde::Serialize)]
    #[serde(deny_unknown_fields)]
    struct Clik {
        #[serde(default = "two")]
        gain: f64,
        limits: Option<[f64; 2]>,
    }

    fn two() -> f64 {
        2.0
    }

    impl LoopSettings for Clik {
        const SECTION: &'static str = "clik";
        fn validate(&self) -> Result<(), Invalid> {
            if self.gain > 0.0 {
                Ok(())
            } else {
                Err(("gain".into(), "must be positive".into()))
            }
        }
    }

    fn clik() -> UserLoop {
        UserLoop {
            role: Role::Inner,
            name: "clik".into(),
            settings: Some(SettingsSection::of::<Clik>()),
        }
    }

    #[test]
    fn names_and_sections_are_checked_when_registered() {
        let mut r = Registry::new();
        r.register(clik()).unwrap();
        assert!(r
            .register(clik())
            .unwrap_err()
            .0
            .contains("two inner loops"));
        let named = |name: &str| UserLoop {
            role: Role::Inner,
            name: name.into(),
            settings: None,
        };
        assert!(r.register(named("tdc")).unwrap_err().0.contains("built-in"));
        assert!(r
            .register(named("a b"))
            .unwrap_err()
            .0
            .contains("plain name"));
        let mut other = clik();
        other.name = "other".into();
        assert!(r.register(other).unwrap_err().0.contains("[clik]"));
    }

    #[test]
    fn a_section_is_read_into_its_type_naming_its_keys() {
        let mut r = Registry::new();
        r.register(clik()).unwrap();
        let doc: toml::Table = toml::from_str("name = \"x\"\n[clik]\ngain = 3.0\n").unwrap();
        let (rest, user) = r.split(&doc).unwrap();
        assert!(rest.contains_key("name") && !rest.contains_key("clik"));
        assert_eq!(user["clik"].keys, ["clik.gain"]);
        let bad = |text: &str| r.split(&toml::from_str(text).unwrap()).unwrap_err();
        assert_eq!(bad("[clik]\ngian = 3.0\n").0, "clik.gian");
        assert_eq!(bad("[clik]\ngain = \"x\"\n").0, "clik.gain");
        assert_eq!(bad("[clik]\ngain = -1.0\n").0, "clik.gain");
        assert_eq!(bad("[clik]\nlimits = [1.0]\n").0, "clik.limits");
        // left out: its defaults
        let (_, user) = r.split(&toml::Table::new()).unwrap();
        assert!(user["clik"].table.is_empty());
    }

    #[test]
    fn a_loop_name_is_checked_against_the_registered_ones() {
        let mut r = Registry::new();
        let c = LoopChoice::<InnerLoopKind>::from_text("clik");
        let e = r.check_choice(Role::Inner, &c).unwrap_err();
        assert_eq!(e.0, "controller.inner");
        assert!(
            e.1.contains("tdc_pid") && e.1.contains("main_with"),
            "{}",
            e.1
        );
        r.register(clik()).unwrap();
        r.check_choice(Role::Inner, &c).unwrap();
        assert!(Registry::lenient().check_choice(Role::Outer, &c).is_ok());
        let mut doc = toml::Table::new();
        r.name_defaults(&mut doc);
        assert_eq!(doc["controller"]["inner"].as_str(), Some("clik"));
        assert!(doc["controller"].get("outer").is_none());
    }
}
