//! The M1013's robot names for the simulation crate's tests, read from the
//! robot description the scenarios use (`assets/doosan_m1013/robot.toml`).

use std::path::{Path, PathBuf};

use implab_sim::RobotNames;

/// The asset folder of the M1013.
#[allow(dead_code)]
pub fn m1013_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013")
}

/// The names of `[robot]` in the M1013's description file.
#[allow(dead_code)]
pub fn m1013_names() -> RobotNames {
    names_from(&m1013_dir().join("robot.toml"))
}

/// The names of the `[robot]` table of a robot description file.
pub fn names_from(path: &Path) -> RobotNames {
    let text = std::fs::read_to_string(path).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let r = doc["robot"].as_table().unwrap();
    let s = |k: &str| r[k].as_str().unwrap().to_string();
    let list = |k: &str| {
        r[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect()
    };
    RobotNames {
        joints: list("joints"),
        actuators: list("actuators"),
        base: s("base"),
        flange: s("flange"),
        sensor_site: s("sensor_site"),
        force_sensor: s("force_sensor"),
        torque_sensor: s("torque_sensor"),
        tool_body: s("tool_body"),
        tool_pad: r
            .get("tool_pad")
            .and_then(|v| v.as_str())
            .map(str::to_string),
        tool_point: s("tool_point"),
        keyframe: s("keyframe"),
    }
}

/// A list of numbers from the M1013's description file, `[section] key`.
#[allow(dead_code)]
pub fn m1013_numbers(section: &str, key: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(m1013_dir().join("robot.toml")).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    doc[section][key]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect()
}
