//! The safe wrapper on small inline models: loading, errors, names, stepping,
//! contacts and the global handlers.

use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use implab_mujoco::{handlers, Data, MjError, Model};

const BOX_ON_FLOOR: &str = r#"
<mujoco>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="box" pos="0 0 0.05">
      <freejoint name="box_free"/>
      <geom name="box_geom" type="box" size="0.05 0.05 0.05" mass="2"/>
      <site name="top" pos="0 0 0.05"/>
    </body>
  </worldbody>
  <sensor><force name="f" site="top"/></sensor>
</mujoco>"#;

fn box_model() -> Arc<Model> {
    Arc::new(Model::from_xml_str("box.xml", BOX_ON_FLOOR).expect("box model compiles"))
}

#[test]
fn the_linked_library_is_the_engine_of_the_headers() {
    implab_mujoco::check_version().expect("linked MuJoCo matches the headers");
    let e = implab_mujoco::engine();
    assert_eq!(e.version, e.header_version);
    assert_eq!(implab_mujoco::version_string(), e.version);
    let v2 = e.version.starts_with("2.2.");
    assert!(v2 || e.version.starts_with("4."), "{e:?}");
    assert_eq!(e.native_sleep, !v2, "{e:?}");
}

#[test]
fn the_dense_inertia_of_a_free_box_is_its_mass_and_inertia_tensor() {
    let m = box_model();
    let mut d = Data::new(m).unwrap();
    d.forward();
    let mut full = Vec::new();
    d.full_inertia_into(&mut full);
    assert_eq!(full.len(), 36);
    // a 2 kg cube of side 0.1 m: I = m·(0.1² + 0.1²)/12 about each axis
    let i = 2.0 * (0.01 + 0.01) / 12.0;
    let diag = [2.0, 2.0, 2.0, i, i, i];
    for r in 0..6 {
        for c in 0..6 {
            let want = if r == c { diag[r] } else { 0.0 };
            assert!(
                (full[6 * r + c] - want).abs() < 1e-12,
                "M[{r}][{c}] = {}",
                full[6 * r + c]
            );
        }
    }
}

#[test]
fn native_sleep_switches_on_where_the_engine_has_it() {
    let mut m = (*box_model()).clone();
    assert!(!m.native_sleep());
    m.set_native_sleep(false).unwrap();
    match m.set_native_sleep(true) {
        Ok(()) => {
            assert!(implab_mujoco::engine().native_sleep);
            assert!(m.native_sleep());
            // the resting box falls asleep: its tree leaves the pipeline and stops
            let mut d = Data::new(Arc::new(m)).unwrap();
            d.step();
            assert_eq!(d.awake_trees(), Some(1));
            for _ in 0..3000 {
                d.step();
            }
            assert_eq!(d.awake_trees(), Some(0));
            assert!(d.qvel().iter().all(|v| *v == 0.0), "{:?}", d.qvel());
        }
        Err(e) => {
            assert!(!implab_mujoco::engine().native_sleep);
            assert!(matches!(e, MjError::Unsupported { .. }), "{e}");
            assert!(!m.native_sleep());
            assert_eq!(Data::new(Arc::new(m)).unwrap().awake_trees(), None);
        }
    }
}

#[test]
fn the_step_timer_counts_steps_once_profiling_is_on() {
    use implab_mujoco::profile::{self, Timer};
    let mut d = Data::new(box_model()).unwrap();
    profile::enable();
    d.reset_timers();
    for _ in 0..10 {
        d.step();
    }
    profile::disable();
    let (us, n) = d.timer(Timer::Step);
    assert_eq!(n, 10);
    assert!(us > 0.0);
    assert!(d.timer(Timer::PosCollision).1 >= 10);
}

#[test]
fn load_error_names_the_file_and_the_problem() {
    let err = Model::from_xml_str(
        "broken.xml",
        "<mujoco><worldbody><body><geom type=\"nonsense\"/></body></worldbody></mujoco>",
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, MjError::Load { .. }), "{text}");
    assert!(text.contains("broken.xml"), "{text}");
    assert!(
        text.to_lowercase().contains("nonsense") || text.contains("type"),
        "{text}"
    );

    let missing = Model::from_xml("/nonexistent/dir/scene.xml").unwrap_err();
    assert!(
        missing.to_string().contains("/nonexistent/dir/scene.xml"),
        "{missing}"
    );
}

#[test]
fn names_resolve_to_typed_ids_and_unknown_names_are_errors() {
    let m = box_model();
    let b = m.body("box").unwrap();
    assert_eq!(m.body_name(b).as_deref(), Some("box"));
    let g = m.geom("box_geom").unwrap();
    assert_eq!(m.geom_body(g), b);
    assert!(m.body_in_subtree(b, b));
    let err = m.site("nope").unwrap_err();
    assert_eq!(err.to_string(), "the model has no site named `nope`");
}

#[test]
fn resting_box_contact_force_equals_its_weight_and_points_up() {
    let m = box_model();
    let mut d = Data::new(m.clone()).unwrap();
    for _ in 0..2000 {
        d.step();
    }
    d.forward();
    let box_geom = m.geom("box_geom").unwrap();
    let mut up_on_box = [0.0; 3];
    for c in d.contacts() {
        let f = d.contact_force(c.index);
        // force on geom2 along the frame axes, on geom1 opposite
        let sign = if c.geom2 == box_geom { 1.0 } else { -1.0 };
        for (k, up) in up_on_box.iter_mut().enumerate() {
            *up += sign * (f[0] * c.frame[k] + f[1] * c.frame[3 + k] + f[2] * c.frame[6 + k]);
        }
    }
    let weight = 2.0 * 9.81;
    assert!(
        (up_on_box[2] - weight).abs() < 1e-3 * weight,
        "{up_on_box:?}"
    );
    assert!(up_on_box[0].abs() < 1e-6 && up_on_box[1].abs() < 1e-6);
    // the force sensor at the top site carries nothing above it
    let s = m.sensor("f").unwrap();
    assert!(
        d.sensor(s).iter().all(|v| v.abs() < 1e-6),
        "{:?}",
        d.sensor(s)
    );
}

#[test]
fn step_split_equals_step() {
    let m = box_model();
    let mut a = Data::new(m.clone()).unwrap();
    let mut b = Data::new(m).unwrap();
    for _ in 0..500 {
        a.step();
        b.step1();
        b.step2();
    }
    for (x, y) in a.qpos().iter().zip(b.qpos()) {
        assert_eq!(x.to_bits(), y.to_bits());
    }
}

#[test]
fn model_edits_on_a_copy_leave_the_original() {
    let m = box_model();
    let mut copy = (*m).clone();
    let b = copy.body("box").unwrap();
    copy.scale_body_mass(b, 2.0);
    assert!((copy.body_mass(b) - 4.0).abs() < 1e-12);
    assert!((m.body_mass(b) - 2.0).abs() < 1e-12);
}

#[test]
fn bad_state_raises_a_warning_counter_and_a_reported_warning() {
    let m = box_model();
    let mut d = Data::new(m).unwrap();
    handlers::take_warnings();
    d.qvel_mut()[0] = f64::NAN;
    d.step();
    let counts = d.warning_counts();
    assert!(implab_mujoco::total_warnings(&counts) > 0, "{counts:?}");
    let reported = handlers::take_warnings();
    assert!(!reported.is_empty(), "the warning reached the handler");
    assert!(!std::path::Path::new("MUJOCO_LOG.TXT").exists());
}

/// Run by `fatal_error_ends_the_process_without_waiting_for_stdin` in a child process.
#[test]
#[ignore = "helper: raises a MuJoCo fatal error on purpose"]
fn raise_fatal_error() {
    let _ = box_model();
    // SAFETY: the handler installed by the model load aborts the process.
    unsafe { implab_mujoco::sys::mju_error(c"deliberate test error".as_ptr()) };
}

#[test]
fn fatal_error_is_a_panic_that_leaves_the_library_usable() {
    let _ = box_model();
    let caught = std::panic::catch_unwind(|| {
        // SAFETY: the installed handler panics instead of returning or exiting.
        unsafe { implab_mujoco::sys::mju_error(c"deliberate test error".as_ptr()) };
    })
    .unwrap_err();
    let fatal = caught
        .downcast_ref::<handlers::MjFatal>()
        .expect("an MjFatal payload");
    assert_eq!(fatal.0, "deliberate test error");
    // a fresh model and state still work
    let m = box_model();
    let mut d = Data::new(m).unwrap();
    for _ in 0..10 {
        d.step();
    }
    assert!(d.check_finite().is_ok());
}

#[test]
fn fatal_error_ends_the_process_without_waiting_for_stdin() {
    let exe = std::env::current_exe().unwrap();
    let start = Instant::now();
    let mut child = Command::new(exe)
        .args(["--ignored", "--exact", "raise_fatal_error", "--nocapture"])
        .stdin(Stdio::piped()) // held open: a handler that waits on stdin would hang
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(20) {
            child.kill().unwrap();
            panic!("a MuJoCo fatal error left the process waiting");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("MuJoCo fatal error: deliberate test error"),
        "{stderr}"
    );
}
