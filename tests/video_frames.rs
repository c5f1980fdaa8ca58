//! Frames looked at as pictures, at small sizes: the table's force on the
//! pad is a visible arrow in a close-up, a tracking camera's first still of
//! a state equals its twentieth, the default framing shows the tool large,
//! several views and the force panel make one frame, slow motion takes more
//! frames, and the MP4 carries its metadata; several runs compose into one
//! video side by side.

mod common;

use std::path::Path;
use std::process::Command;

use common::{implab, implab_on, short_scenario_text, temp_dir};
use implab::mujoco::Data;
use implab::run::{self, TickObserver, World};
use implab::scenario::Scenario;
use implab::video::{Shot, ARROW_RGB};
use implab_render::{Frame, Renderer};

fn scenario(dir: &Path, video: &str) -> Scenario {
    let p = dir.join("scenario.toml");
    std::fs::write(&p, format!("{}\n[video]\n{video}", short_scenario_text())).unwrap();
    Scenario::load(&p).unwrap()
}

/// Grabs the composed frame at the first tick at or after `at_s`.
struct Grab {
    renderer: Renderer,
    shot: Shot,
    at_s: f64,
    frame: Option<Frame>,
}

impl TickObserver for Grab {
    fn tick(&mut self, t: f64, s: &Data, f: f64) -> Result<(), implab::BoxError> {
        self.shot.observe(t, f);
        if self.frame.is_none() && t + 1e-9 >= self.at_s {
            let layout = self.shot.layout(t, f, true);
            let shot = &self.shot;
            self.frame = Some(self.renderer.compose(s, &layout, &|d| shot.arrows(d))?);
        }
        Ok(())
    }
}

/// The frame of `video` at `at_s` of the short press (contact from 1.5 s to 2.0 s).
fn frame_at(dir: &Path, video: &str, at_s: f64) -> Frame {
    let sc = scenario(dir, video);
    let world = World::load(&sc).unwrap();
    let (renderer, shot) = Shot::new(&sc, &world, None).unwrap();
    let mut grab = Grab {
        renderer,
        shot,
        at_s,
        frame: None,
    };
    run::run_observed(&sc, world, Some(&mut grab)).unwrap();
    grab.frame.expect("the run reached the time")
}

/// Pixels of exactly the arrow's colour, and their bounding box (x0, y0, x1, y1).
fn arrow_pixels(f: &Frame) -> (usize, Option<(usize, usize, usize, usize)>) {
    let mut n = 0;
    let mut bbox: Option<(usize, usize, usize, usize)> = None;
    for y in 0..f.height {
        for x in 0..f.width {
            if f.pixel(x, y)[..3] == ARROW_RGB {
                n += 1;
                bbox = Some(match bbox {
                    None => (x, y, x, y),
                    Some((a, b, c, d)) => (a.min(x), b.min(y), c.max(x), d.max(y)),
                });
            }
        }
    }
    (n, bbox)
}

#[test]
fn the_surface_force_is_a_visible_arrow_up_from_the_pad_in_a_close_up() {
    let dir = temp_dir("frames-arrow");
    let video = "camera = \"closeup\"\nwidth_px = 160\nheight_px = 120\noverlay = false\n\
                 labels = false\n";
    let on = frame_at(&dir, &format!("{video}surface_force = true\n"), 1.9);
    let off = frame_at(&dir, video, 1.9);
    let (n_on, bbox) = arrow_pixels(&on);
    let (n_off, _) = arrow_pixels(&off);
    assert_eq!(n_off, 0, "no arrow colour without surface_force");
    // a shaft 3 px wide and a head, pointing up from the pad (the close-up
    // looks at the pad's face, the middle of the view)
    assert!(n_on >= 60, "only {n_on} arrow pixels in a 160×120 close-up");
    let (x0, y0, x1, y1) = bbox.unwrap();
    assert!(
        y1 - y0 > 2 * (x1 - x0) && y1 - y0 >= 15,
        "not an upright arrow: {bbox:?}"
    );
    assert!(
        (60..=100).contains(&((x0 + x1) / 2)) && (45..=75).contains(&y1),
        "the arrow does not start at the pad in the middle of the view: {bbox:?}"
    );
    let changed = on
        .rgba
        .chunks_exact(4)
        .zip(off.rgba.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert!(changed >= n_on, "{changed} pixels changed");
}

#[test]
fn a_tracking_cameras_first_still_of_a_state_equals_its_twentieth() {
    let dir = temp_dir("frames-tracking");
    let sc = scenario(
        &dir,
        "camera = \"tracking\"\nwidth_px = 96\nheight_px = 72\n",
    );
    let world = World::load(&sc).unwrap();
    let mut data = Data::new(world.model.clone()).unwrap();
    world.scene.reset(&mut data, &world.spec);
    data.forward();
    let (mut r, cam) = implab::video::renderer(&sc, &world, None).unwrap();
    let first = r.render(&data, &cam, None).unwrap();
    let mut last = first.clone();
    for _ in 1..20 {
        last = r.render(&data, &cam, None).unwrap();
    }
    assert!(
        first == last,
        "the tracking camera moved between stills of one state"
    );
    // and a renderer of its own draws the same first still
    let (mut again, cam) = implab::video::renderer(&sc, &world, None).unwrap();
    assert!(again.render(&data, &cam, None).unwrap() == first);
}

#[test]
fn the_default_framing_shows_the_tool_large() {
    let dir = temp_dir("frames-framing");
    // the default camera, and the same with the tool's geoms see-through
    let sc = scenario(
        &dir,
        "width_px = 640\nheight_px = 360\noverlay = false\nlabels = false\n",
    );
    let world = World::load(&sc).unwrap();
    let mut data = Data::new(world.model.clone()).unwrap();
    world.scene.reset(&mut data, &world.spec);
    data.forward();
    let (mut r, cam) = implab::video::renderer(&sc, &world, None).unwrap();
    let with = r.render(&data, &cam, None).unwrap();
    let mut model = (*world.model).clone();
    let tool = world.scene.tool;
    let geoms: Vec<usize> = model
        .geoms()
        .filter(|&g| model.geom_body(g) == tool)
        .map(|g| g.index())
        .collect();
    for g in geoms {
        model.geom_rgba_mut()[4 * g + 3] = 0.0;
    }
    let model = std::sync::Arc::new(model);
    let mut bare = Data::new(model.clone()).unwrap();
    bare.copy_from(&data);
    let mut r2 = Renderer::new(model, r.options().clone()).unwrap();
    let without = r2.render(&bare, &cam, None).unwrap();
    let (mut x0, mut x1) = (usize::MAX, 0);
    for y in 0..with.height {
        for x in 0..with.width {
            let (a, b) = (with.pixel(x, y), without.pixel(x, y));
            if a.iter().zip(b.iter()).any(|(p, q)| p.abs_diff(*q) > 24) {
                x0 = x0.min(x);
                x1 = x1.max(x);
            }
        }
    }
    let across = x1.saturating_sub(x0) + 1;
    eprintln!("the tool (sensor's tool side, adapter, pad) is {across} px across at 640×360");
    assert!(across >= 25, "the tool is only {across} px across");
}

#[test]
fn two_views_and_the_force_panel_make_one_frame() {
    let dir = temp_dir("frames-paper");
    let f = frame_at(
        &dir,
        "views = [\"free\", \"closeup\"]\nwidth_px = 128\nheight_px = 96\nforce_plot = true\n\
         plot_height_px = 96\nsurface_force = true\n",
        1.9,
    );
    assert_eq!((f.width, f.height), (256, 192));
    // the arrow in both views
    let left = (0..96).flat_map(|y| (0..128).map(move |x| (x, y)));
    let right = (0..96).flat_map(|y| (128..256).map(move |x| (x, y)));
    let count = |it: &mut dyn Iterator<Item = (usize, usize)>| {
        it.filter(|&(x, y)| f.pixel(x, y)[..3] == ARROW_RGB).count()
    };
    assert!(count(&mut left.into_iter()) > 0 && count(&mut right.into_iter()) > 0);
    // the panel: dark, with the trace's colour in it
    let panel: Vec<[u8; 4]> = (96..192)
        .flat_map(|y| (0..256).map(move |x| (x, y)))
        .map(|(x, y)| f.pixel(x, y))
        .collect();
    let dark = panel
        .iter()
        .filter(|p| p[0] < 60 && p[1] < 60 && p[2] < 70)
        .count();
    assert!(dark > panel.len() / 2, "the panel is not a dark pane");
    let blue = panel
        .iter()
        .filter(|p| p[2] > 200 && p[0] < 140 && p[1] > 120)
        .count();
    assert!(blue > 20, "no force trace in the panel ({blue} px)");
}

fn ffprobe_present() -> bool {
    ["ffmpeg", "ffprobe"].iter().all(|p| {
        Command::new(p)
            .arg("-version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

fn probe(file: &Path, entries: &str) -> String {
    let out = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-show_entries",
            entries,
            "-of",
            "default=noprint_wrappers=1",
        ])
        .arg(file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn slow_motion_takes_more_frames_and_the_mp4_names_its_code() {
    let dir = temp_dir("frames-slow");
    let p = dir.join("scenario.toml");
    // 0.5 to 1.5 s at 10 frames per second of video, half speed: 21 frames
    std::fs::write(
        &p,
        format!(
            "{}\n[video]\nwidth_px = 64\nheight_px = 48\nfps = 10\nstart_s = 0.5\nend_s = 1.5\n\
             playback_speed = 0.5\ntitle = \"a title\"\n",
            short_scenario_text()
        ),
    )
    .unwrap();
    let out = implab_on("run", &p, &dir.join("out"), &["--video"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !ffprobe_present() {
        assert!(stderr.contains("21 frames"), "{stderr}");
        return;
    }
    let mp4 = dir.join("out/video.mp4");
    let frames = probe(&mp4, "stream=nb_frames,r_frame_rate");
    assert!(
        frames.contains("nb_frames=21") && frames.contains("r_frame_rate=10/1"),
        "{frames}"
    );
    let tags = probe(&mp4, "format_tags");
    let code = String::from_utf8_lossy(&implab(&["-V"]).stdout)
        .trim()
        .trim_start_matches("implab ")
        .to_owned();
    assert!(tags.contains("TAG:title=a title"), "{tags}");
    assert!(
        tags.contains(&format!("TAG:implab_code_version={code}")),
        "{code}: {tags}"
    );
    assert!(
        tags.contains("TAG:implab_controller=TDC + impedance"),
        "{tags}"
    );
}

#[test]
fn several_runs_compose_into_one_video_side_by_side() {
    if !ffprobe_present() {
        eprintln!("skipped: no ffmpeg/ffprobe (CI installs them)");
        return;
    }
    let dir = temp_dir("frames-compose");
    let mut runs = Vec::new();
    for (k, inner) in ["tdc", "tdc_pid"].iter().enumerate() {
        let p = dir.join(format!("s{k}.toml"));
        std::fs::write(
            &p,
            format!(
                "{}\n[controller]\ninner = \"{inner}\"\n\n[video]\nwidth_px = 64\nheight_px = 48\n\
                 fps = 5\nend_s = 1.0\n",
                short_scenario_text()
            ),
        )
        .unwrap();
        let out = dir.join(format!("run{k}"));
        let o = implab_on("run", &p, &out, &["--video"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        runs.push(out.to_str().unwrap().to_owned());
    }
    let both = dir.join("both.mp4");
    let o = implab(&[
        "video",
        "compose",
        &runs[0],
        &runs[1],
        "--out",
        both.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = probe(&both, "stream=width,height");
    assert!(s.contains("width=128") && s.contains("height=48"), "{s}");
    let one = implab(&[
        "video",
        "compose",
        &runs[0],
        "--out",
        both.to_str().unwrap(),
    ]);
    assert_eq!(
        one.status.code(),
        Some(2),
        "one video is nothing to compose"
    );
}
