//! Loading a scenario file: parse, merge, validate, and every case too.

use std::path::Path;

use crate::document::*;
use crate::error::{key_error, toml_error, ScenarioError};
use crate::registry::Registry;

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::parse(path, &read_text(path)?)
    }

    /// [`Scenario::load`] for a program with user loops ([`Registry`]).
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn load_with(path: &Path, registry: &Registry) -> Result<Self, ScenarioError> {
        Self::parse_with(path, &read_text(path)?, registry)
    }

    /// Parses and validates scenario text; `path` names it in errors and
    /// anchors its relative paths.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ScenarioError> {
        Self::parse_with(path, text, &Registry::new())
    }

    /// [`Scenario::parse`] for a program with user loops: the scenario may
    /// name them and hold their sections; one that names no loop of a role
    /// gets the registered one ([`Registry::name_defaults`]).
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn parse_with(path: &Path, text: &str, registry: &Registry) -> Result<Self, ScenarioError> {
        let mut doc: toml::Table = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
        crate::include::merge_includes(path, text, &mut doc)?;
        merge_description(path, text, &mut doc)?;
        registry.name_defaults(&mut doc);
        let raw = check_doc_with(&doc, registry)
            .map_err(|(key, msg)| key_error(path, text, &key, msg))?;
        crate::settings::check_written(&crate::settings::written_keys(text), &raw)
            .map_err(|(key, msg)| key_error(path, text, &key, msg))?;
        let (scene_path, urdf_path) = model_files(path, text, &raw.robot.mjcf, &raw.robot.urdf)?;
        let sc = Scenario {
            path: path.to_path_buf(),
            text: text.to_string(),
            doc,
            raw,
            scene_path,
            urdf_path,
            registry: registry.clone(),
        };
        // every case is a scenario of its own: refused here, by name
        sc.cases()?;
        Ok(sc)
    }

    /// Reads the scenario a run wrote into its folder (`<run>/scenario.toml`)
    /// back, typed: whatever loops it names and sections they read are taken
    /// as written ([`Registry::lenient`]: it was checked when it ran), and
    /// its model files need not exist any more (a folder copied elsewhere).
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn load_record(path: &Path) -> Result<Self, ScenarioError> {
        let text = read_text(path)?;
        let doc: toml::Table = toml::from_str(&text).map_err(|e| toml_error(path, &text, &e))?;
        let registry = Registry::lenient();
        let raw = check_doc_with(&doc, &registry)
            .map_err(|(key, msg)| key_error(path, &text, &key, msg))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Ok(Scenario {
            path: path.to_path_buf(),
            scene_path: dir.join(&raw.robot.mjcf),
            urdf_path: dir.join(&raw.robot.urdf),
            text,
            doc,
            raw,
            registry,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::*;

    const GOOD: &str = include_str!("../../../scenarios/press_and_wipe.toml");
    /// The tuned values the default scenario includes (they would set the
    /// loops' sections over a test's own).
    const TUNED: &str = "include = \"../assets/doosan_m1013/tuned.toml\"\n";

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/test.toml");
        Scenario::parse(&path, text)
    }

    #[test]
    fn default_scenario_parses() {
        parse(GOOD).unwrap();
    }

    #[test]
    fn the_robot_description_gives_defaults_the_scenario_overrides() {
        let sc = parse(GOOD).unwrap();
        let r = &sc.raw;
        // from assets/doosan_m1013/robot.toml, paths relative to the scenario
        assert_eq!(r.robot.n_joints(), 6);
        assert_eq!(r.robot.tool_point, "tcp");
        assert_eq!(
            r.robot.mjcf,
            Path::new("../assets/doosan_m1013/scene_table.xml")
        );
        assert_eq!(r.joint.kp_nm_rad.len(), 6);
        assert_eq!(r.nominal.armature_kg_m2[0], 4.956);
        assert!(sc.doc["robot"].get("description").is_none());
        // a key of the scenario wins over the description's
        let text = GOOD.replace("[robot]\n", "[robot]\ntool_point = \"tool_tip\"\n")
            + "\n[nominal]\narmature_kg_m2 = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n";
        let sc = parse(&text).unwrap();
        assert_eq!(sc.raw.robot.tool_point, "tool_tip");
        assert_eq!(sc.raw.nominal.armature_kg_m2, vec![1.0; 6]);
        assert_eq!(sc.raw.robot.keyframe, "home");
    }

    #[test]
    fn a_bad_robot_description_is_named() {
        let missing = GOOD.replace("doosan_m1013/robot.toml", "doosan_m1013/nothing.toml");
        let err = parse(&missing).unwrap_err();
        assert!(err.message.contains("`robot.description`"), "{err}");
        assert!(err.line.is_some());
        // a description may not set the plan or the table
        let dir = std::env::temp_dir().join(format!("implab-desc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let desc = dir.join("robot.toml");
        std::fs::write(
            &desc,
            "[robot]\njoints = [\"a\", \"b\"]\n[table]\nfriction = 1.0\n",
        )
        .unwrap();
        let text = GOOD.replace(
            "../assets/doosan_m1013/robot.toml",
            &desc.display().to_string(),
        );
        let err = parse(&text).unwrap_err();
        assert_eq!(err.path, desc);
        assert!(err.message.contains("`table`"), "{err}");
        // without a description every robot key must be given
        let text = GOOD.replace("description = \"../assets/doosan_m1013/robot.toml\"\n", "");
        let err = parse(&text).unwrap_err();
        assert!(
            err.message.contains("robot") && err.message.contains("missing"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_value_the_toml_parser_refuses_names_its_key() {
        let text = format!("{GOOD}\n[sweep]\nseeds = 18446744073709551615\n");
        let err = parse(&text).unwrap_err();
        assert!(err.message.contains("`sweep.seeds`"), "{err}");
        assert_eq!(err.line, Some(text.lines().count()));
        let text = GOOD.replace("seed = 1\n", "seed = 99999999999999999999\n");
        assert!(parse(&text).unwrap_err().message.contains("`seed`"));
    }

    #[test]
    fn unknown_key_names_file_line_and_key() {
        let text = GOOD.replace("[table]\n", "[table]\nstifness = 3\n");
        let err = parse(&text).unwrap_err();
        let line = text
            .lines()
            .position(|l| l.starts_with("stifness"))
            .unwrap()
            + 1;
        assert_eq!(err.line, Some(line), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("test.toml") && msg.contains("stifness"),
            "{msg}"
        );
    }

    #[test]
    fn bad_value_names_its_line() {
        let text = GOOD.replace("stiffness_n_m = 1.0e5", "stiffness_n_m = -5.0");
        let err = parse(&text).unwrap_err();
        let line = text.lines().position(|l| l.contains("-5.0")).unwrap() + 1;
        assert_eq!(err.line, Some(line), "{err}");
        assert!(err.message.contains("table.stiffness_n_m"), "{err}");
    }

    #[test]
    fn a_pipe_is_refused_before_it_is_opened() {
        let p = std::env::temp_dir().join(format!("implab-fifo-{}", std::process::id()));
        let _ = std::fs::remove_file(&p);
        let made = std::process::Command::new("mkfifo").arg(&p).status();
        if made.is_ok_and(|s| s.success()) {
            let e = Scenario::load(&p).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
            std::fs::remove_file(&p).unwrap();
        }
    }

    #[test]
    fn wrong_type_is_an_error() {
        let text = GOOD.replace("seed = 1", "seed = \"one\"");
        let err = parse(&text).unwrap_err();
        assert!(err.line.is_some(), "{err}");
    }

    #[test]
    fn a_misspelled_setting_names_file_line_key_and_the_accepted_values() {
        // (text replaced, the line that replaces it, the bad line, a value it lists)
        for (good, prefix, bad, accepted) in [
            ("[tdc]\n", "[controller]\n", "inner = \"tdcc\"", "tdc_pid"),
            (
                "[tdc]\n",
                "[controller]\n",
                "outer = \"force\"",
                "force_tracking",
            ),
            (
                "[sensor]\n",
                "[sensor]\n",
                "quantisation = \"coarse\"",
                "resolution",
            ),
            ("mode = \"physical\"\n", "", "mode = \"physic\"", "contacts"),
        ] {
            let mut with = format!("{prefix}{bad}\n");
            if good == "[tdc]\n" {
                with.push_str(good);
            }
            let text = GOOD.replacen(good, &with, 1);
            assert_ne!(text, GOOD, "{bad}");
            let err = parse(&text).unwrap_err();
            let line = text.lines().position(|l| l == bad).unwrap() + 1;
            assert_eq!(err.line, Some(line), "{err}");
            let msg = err.to_string();
            let field = bad.split(' ').next().unwrap();
            assert!(
                msg.contains("test.toml") && msg.contains(field) && msg.contains(accepted),
                "{msg}"
            );
        }
    }

    /// The `[tdc]` section of the default scenario.
    const TDC: &str = "[tdc]
m_bar = [1.0, 1.0, 0.5, 0.1, 0.1, 0.1]
k1 = [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
k2 = [400.0, 400.0, 400.0, 400.0, 400.0, 400.0]
";

    #[test]
    fn only_the_chosen_inner_loop_needs_its_section() {
        assert!(GOOD.contains(TDC) && GOOD.contains(TUNED));
        let no_tdc = GOOD.replace(TDC, "").replace(TUNED, "");
        // tdc without [tdc]: refused at controller.inner
        let err = parse(&no_tdc).unwrap_err();
        assert!(err.message.contains("[tdc]"), "{err}");
        for inner in InnerLoopKind::ALL {
            let text = no_tdc.replace(
                "[sensor]\n",
                &format!("[controller]\ninner = \"{}\"\n[sensor]\n", inner.key()),
            );
            let parsed = parse(&text);
            match inner {
                InnerLoopKind::Tdc | InnerLoopKind::TdcPid => {
                    assert!(parsed
                        .unwrap_err()
                        .message
                        .contains("needs a [tdc] section"));
                }
                InnerLoopKind::JointPid
                | InnerLoopKind::JointPd
                | InnerLoopKind::FuzzyPd
                | InnerLoopKind::Dbic => {
                    let sc = parsed.unwrap();
                    assert_eq!(sc.raw.controller.inner, *inner);
                    assert!(sc.raw.tdc.is_none());
                }
            }
        }
    }

    #[test]
    fn only_the_chosen_outer_loop_takes_its_parameters() {
        let with =
            |ctl: &str| GOOD.replace("[sensor]\n", &format!("[controller]\n{ctl}\n[sensor]\n"));
        // force tracking carries its desired force
        let sc = parse(&with("outer = \"force_tracking\"\nf_des_n = 10.0")).unwrap();
        assert_eq!(
            sc.raw.outer_loop().unwrap(),
            OuterLoopSpec::ForceTracking {
                f_des_n: 10.0,
                fuzzy: false
            }
        );
        let sc = parse(&with("fuzzy_impedance = true")).unwrap();
        assert_eq!(
            sc.raw.outer_loop().unwrap(),
            OuterLoopSpec::Impedance { fuzzy: true }
        );
        assert_eq!(sc.raw.outer_loop().unwrap().f_des_n(), None);
        // a desired force the impedance loop would ignore: refused by line and key
        let text = with("f_des_n = 10.0");
        let err = parse(&text).unwrap_err();
        let line = text.lines().position(|l| l.starts_with("f_des_n")).unwrap() + 1;
        assert_eq!(err.line, Some(line), "{err}");
        assert!(
            err.message.contains("controller.f_des_n") && err.message.contains("force_tracking"),
            "{err}"
        );
        parse(&with("f_des_n = 0.0")).unwrap();
        // dbic takes no outer loop
        let err = parse(&with("inner = \"dbic\"\nouter = \"force_tracking\"")).unwrap_err();
        assert!(err.message.contains("controller.outer"), "{err}");
    }

    #[test]
    fn a_case_or_run_that_switches_the_outer_loop_drops_its_desired_force() {
        let ft = GOOD.replace(
            "[sensor]\n",
            "[controller]\nouter = \"force_tracking\"\nf_des_n = 10.0\n[sensor]\n",
        );
        let (head, _) = ft.split_once("[expect]").unwrap_or((&ft, ""));
        // a case switching to impedance runs without the force; one that sets
        // the force itself with impedance is refused
        let cases = format!(
            "{head}\n[cases.imp]\n\"controller.outer\" = \"impedance\"\n\
             [cases.ft]\n\"controller.f_des_n\" = 5.0\n"
        );
        let sc = parse(&cases).unwrap();
        let got: Vec<_> = sc
            .cases()
            .unwrap()
            .into_iter()
            .map(|(l, c)| (l, c.raw.outer_loop().unwrap()))
            .collect();
        assert_eq!(
            got,
            [
                (
                    "ft".to_string(),
                    OuterLoopSpec::ForceTracking {
                        f_des_n: 5.0,
                        fuzzy: false
                    }
                ),
                ("imp".to_string(), OuterLoopSpec::Impedance { fuzzy: false }),
            ]
        );
        let bad = format!(
            "{head}\n[cases.imp]\n\"controller.outer\" = \"impedance\"\n\
             \"controller.f_des_n\" = 5.0\n"
        );
        let err = parse(&bad).unwrap_err();
        assert!(err.message.contains("controller.f_des_n"), "{err}");
    }

    #[test]
    fn dbic_rigid_axes_take_their_own_gains() {
        let text = GOOD.replace(TUNED, "").replace(
            "[sensor]\n",
            "[controller]\ninner = \"dbic\"\n[dbic]\nk1 = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]\n[sensor]\n",
        );
        let sc = parse(&text).unwrap();
        let InnerLoopSpec::Dbic(_, g) = sc.raw.inner_loop().unwrap() else {
            panic!("not dbic")
        };
        assert_eq!(g.k1, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(g.k2, [400.0; 6]);
        assert_eq!(sc.raw.tdc.as_ref().unwrap().k1, [40.0; 6]);
    }

    #[test]
    fn control_period_not_a_multiple_is_an_error() {
        let text = GOOD.replace("control_period_s = 0.001", "control_period_s = 0.0012");
        let err = parse(&text).unwrap_err();
        assert!(err.message.contains("sim.control_period_s"), "{err}");
    }
}
