//! The cluster scripts: `deploy/slurm/test_scripts.sh` runs sweep.sbatch,
//! merge.sbatch and submit.sh without Slurm, with fake implab and sbatch
//! commands (an IMPLAB command of several words, an Apptainer-style one,
//! options passed through to `implab sweep`, logs appended per task).

mod common;

#[test]
fn the_slurm_scripts_take_a_command_of_several_words_and_pass_options_on() {
    let script = common::root().join("deploy/slurm/test_scripts.sh");
    let out = std::process::Command::new("bash")
        .arg(&script)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(text.contains("PASS: the Slurm scripts"), "{text}");
    assert!(!text.contains("FAIL"), "{text}");
}
