//! Bare `mj_step` rate of a scene on the engine this build links.
//!
//! ```text
//! cargo run --release -p implab-mujoco --example step_rate -- SCENE.xml [STEPS] [--sleep]
//! ```
//!
//! Loads the scene, resets it to its first keyframe (if it has one), holds
//! every actuator at the bias force of that state (`ctrl = qfrc_bias` of the
//! actuated degrees of freedom, so an arm of motors stays where it is), lets
//! it settle for 2000 steps and then times `STEPS` steps (default 20000).
//! `--sleep` switches the engine's own sleeping on (MuJoCo 4.x). Prints one
//! line of JSON: engine version, steps per second, contacts at the end.

use std::sync::Arc;
use std::time::Instant;

use implab_mujoco::{Data, Model};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sleep = args.iter().any(|a| a == "--sleep");
    let mut pos = args.iter().filter(|a| !a.starts_with("--"));
    let scene = pos
        .next()
        .ok_or("usage: step_rate SCENE.xml [STEPS] [--sleep]")?;
    let steps: usize = pos.next().map_or(Ok(20_000), |s| s.parse())?;

    let mut model = Model::from_xml(scene)?;
    if sleep {
        model.set_native_sleep(true)?;
    }
    let model = Arc::new(model);
    let mut d = Data::new(model.clone())?;
    if let Some(key) = model.keys().next() {
        d.reset_keyframe(key);
    }
    d.forward();
    let bias = d.qfrc_bias().to_vec();
    for a in model.actuators() {
        if let Some(j) = model.actuator_joint(a) {
            d.ctrl_mut()[a.index()] = bias[model.jnt_dofadr(j)];
        }
    }
    for _ in 0..2000 {
        d.step();
    }
    let start = Instant::now();
    for _ in 0..steps {
        d.step();
    }
    let wall_s = start.elapsed().as_secs_f64();
    println!(
        "{{\"engine\": \"{}\", \"scene\": \"{scene}\", \"sleep\": {}, \"steps\": {steps}, \
         \"wall_s\": {wall_s:.6}, \"steps_per_s\": {:.1}, \"ncon\": {}, \"awake_trees\": {}}}",
        implab_mujoco::engine().version,
        model.native_sleep(),
        steps as f64 / wall_s,
        d.ncon(),
        d.awake_trees()
            .map_or_else(|| "null".to_string(), |n| n.to_string()),
    );
    Ok(())
}
