//! `implab robot check`: a robot's two models and its names checked before
//! anything runs; `implab robot new`: a template robot to start from.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{bail, Context};
use implab_core::robot;

use super::load;
use crate::args::RobotCommand;
use crate::Loops;
use crate::EXIT_ERROR;
use implab_core::run::{InnerLoopFactory, OuterLoopFactory};

/// The template robot's files (`assets/template/`): name and text.
const TEMPLATE: [(&str, &str); 6] = [
    (
        "arm.xml",
        include_str!("../../../../assets/template/arm.xml"),
    ),
    (
        "scene_table.xml",
        include_str!("../../../../assets/template/scene_table.xml"),
    ),
    (
        "arm.urdf",
        include_str!("../../../../assets/template/arm.urdf"),
    ),
    (
        "robot.toml",
        include_str!("../../../../assets/template/robot.toml"),
    ),
    (
        "press_and_hold.toml",
        include_str!("../../../../assets/template/press_and_hold.toml"),
    ),
    (
        "README.md",
        include_str!("../../../../assets/template/README.md"),
    ),
];

/// Runs `implab robot …` (a scenario may name the user's loops of `loops`).
pub(super) fn robot<I, O>(action: RobotCommand, loops: &Loops<I, O>) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory,
    O: OuterLoopFactory,
{
    match action {
        RobotCommand::Check { file } => check(&file, loops),
        RobotCommand::New { name, dir } => new(&name, &dir),
    }
}

/// Checks a robot description or a scenario's robot; exit 2 on a mismatch.
fn check<I, O>(file: &Path, loops: &Loops<I, O>) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory,
    O: OuterLoopFactory,
{
    let text = implab_scenario::document::read_text(file)?;
    let doc: toml::Table =
        toml::from_str(&text).map_err(|e| implab_scenario::error::toml_error(file, &text, &e))?;
    let report = if robot::is_description(&doc) {
        robot::check_description(file)?
    } else {
        robot::check_scenario(&load(file, loops)?)?
    };
    println!("implab robot check {}", file.display());
    print!("{report}");
    let failed = report.failures().count();
    if failed == 0 {
        println!("all {} checks passed", report.lines.len());
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "implab: {failed} of {} checks failed: the robot's files do not describe one robot \
             as its names say (every run of it is refused until they do)",
            report.lines.len()
        );
        Ok(ExitCode::from(EXIT_ERROR))
    }
}

/// Writes the template robot as `<dir>/<name>/`.
fn new(name: &str, dir: &Path) -> anyhow::Result<ExitCode> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        bail!("`{name}`: a robot's name is a plain name (letters, digits, _ and -), its folder");
    }
    let folder = dir.join(name);
    if folder.exists() {
        bail!(
            "{} exists: `implab robot new` writes a new folder only",
            folder.display()
        );
    }
    std::fs::create_dir_all(&folder).with_context(|| format!("creating {}", folder.display()))?;
    for (file, text) in TEMPLATE {
        let text = text
            .replace("model=\"template", &format!("model=\"{name}"))
            .replace("robot name=\"template\"", &format!("robot name=\"{name}\""))
            .replace("template_press_and_hold", &format!("{name}_press_and_hold"));
        let path = folder.join(file);
        implab_core::output::write_bytes(&path, &text)?;
    }
    println!(
        "implab: wrote the robot `{name}` to {}: check it with `implab robot check {}`, run it \
         with `implab run {}`",
        folder.display(),
        folder.join("robot.toml").display(),
        folder.join("press_and_hold.toml").display()
    );
    Ok(ExitCode::SUCCESS)
}
