//! Every model in `assets/` compiles with no MuJoCo warning and steps 1 s
//! without one (the Menagerie model test), with the robot held by
//! gravity compensation from the simulator and the rest left free.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use implab_mujoco::{handlers, total_warnings, Data, Model};

fn models() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut out = Vec::new();
    for dir in std::fs::read_dir(&root).unwrap() {
        let dir = dir.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "xml") {
                out.push(f);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_model_compiles_and_steps_one_second_without_warning() {
    let files = models();
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("doosan_m1013/scene_table.xml")),
        "the M1013 table scene is among {files:?}"
    );
    for file in files {
        let model =
            Arc::new(Model::from_xml(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display())));
        let mut data = Data::new(model.clone()).unwrap();
        if let Ok(home) = model.key("home") {
            data.reset_keyframe(home);
        }
        handlers::take_warnings();
        let steps = (1.0 / model.timestep()).round() as usize;
        for _ in 0..steps {
            data.step1();
            // hold every actuated joint against gravity and Coriolis
            let bias = data.qfrc_bias().to_vec();
            let nu = model.nu();
            data.ctrl_mut()[..nu].copy_from_slice(&bias[..nu]);
            data.step2();
        }
        let counts = data.warning_counts();
        assert_eq!(
            total_warnings(&counts),
            0,
            "{}: warnings {counts:?} {:?}",
            file.display(),
            handlers::take_warnings()
        );
        assert!(data.check_finite().is_ok(), "{}", file.display());
    }
}

#[test]
fn every_model_folder_has_a_readme() {
    for file in models() {
        let readme = file.parent().unwrap().join("README.md");
        assert!(
            readme.is_file(),
            "{} has no README.md beside it",
            file.display()
        );
    }
}
