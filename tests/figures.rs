//! Every committed figure of the README and the book is what its command in
//! `docs/figures.toml` makes today. With `IMPLAB_FIGURES_WRITE=1`
//! (`scripts/figures.sh`) the figures are written instead of compared.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{root, temp_dir};

/// One entry of `docs/figures.toml`.
struct Figure {
    file: PathBuf,
    /// implab's arguments (empty with `shell`).
    command: Vec<String>,
    /// A shell command run from the repository root instead.
    shell: Option<String>,
    take: String,
    compare: String,
    /// Compared by the test (else only remade by `scripts/figures.sh`).
    ci: bool,
}

fn figures() -> Vec<Figure> {
    let path = root().join("docs/figures.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let list = doc["figure"].as_array().expect("[[figure]] entries");
    list.iter()
        .map(|f| {
            let s = |k: &str| f[k].as_str().unwrap_or_else(|| panic!("{k}")).to_string();
            let ci = f.get("ci").and_then(toml::Value::as_bool).unwrap_or(true);
            assert!(
                ci || f.get("why").and_then(toml::Value::as_str).is_some(),
                "{}: ci = false needs its reason in `why`",
                s("file")
            );
            Figure {
                file: root().join(s("file")),
                command: f
                    .get("command")
                    .and_then(toml::Value::as_array)
                    .map(|a| a.iter().map(|a| a.as_str().unwrap().to_string()).collect())
                    .unwrap_or_default(),
                shell: f
                    .get("shell")
                    .and_then(toml::Value::as_str)
                    .map(String::from),
                take: s("take"),
                compare: s("compare"),
                ci,
            }
        })
        .collect()
}

/// RGBA8 pixels of a PNG with its size.
fn pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    // to RGBA whatever the colour type
    let rgba = match info.color_type {
        png::ColorType::Rgba => buf,
        png::ColorType::Rgb => buf
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        png::ColorType::Grayscale => buf.iter().flat_map(|&g| [g, g, g, 255]).collect(),
        png::ColorType::GrayscaleAlpha => buf
            .chunks(2)
            .flat_map(|p| [p[0], p[0], p[0], p[1]])
            .collect(),
        png::ColorType::Indexed => unreachable!("expanded by normalize_to_color8"),
    };
    (info.width, info.height, rgba)
}

/// Why `made` is not the committed `file` under `compare`, if it is not.
fn difference(file: &Path, made: &Path, compare: &str) -> Option<String> {
    let (w0, h0, a) = pixels(file);
    let (w1, h1, b) = pixels(made);
    if (w0, h0) != (w1, h1) {
        return Some(format!("{w1}×{h1} px made, {w0}×{h0} px committed"));
    }
    let diffs: Vec<u8> = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).collect();
    let mean = diffs.iter().map(|&d| f64::from(d)).sum::<f64>() / diffs.len() as f64;
    let far = diffs
        .chunks(4)
        .filter(|p| p.iter().any(|&d| d > 32))
        .count() as f64
        / f64::from(w0 * h0);
    match compare {
        "exact" if diffs.iter().any(|&d| d > 0) => Some(format!(
            "pixels differ (mean {mean:.3} levels, {:.3} % more than 32 apart)",
            100.0 * far
        )),
        "rendered" if mean > 0.5 || far > 0.005 => Some(format!(
            "mean difference {mean:.3} levels (at most 0.5), {:.3} % of pixels more than 32 apart (at most 0.5 %)",
            100.0 * far
        )),
        "exact" | "rendered" => None,
        other => panic!("compare = {other:?}: exact or rendered"),
    }
}

#[test]
fn committed_figures_are_what_their_commands_make() {
    // `IMPLAB_FIGURES_WRITE=1` writes every figure, `=ci` the ones CI checks
    let write = std::env::var("IMPLAB_FIGURES_WRITE").ok();
    let only_ci = write.as_deref() == Some("ci");
    let write = write.is_some();
    let mut wrong = Vec::new();
    for (i, f) in figures().iter().enumerate() {
        if !f.ci && (!write || only_ci) {
            continue;
        }
        let out = temp_dir(&format!("figure-{i}"));
        let o = out.to_str().unwrap();
        let (what, output) = match &f.shell {
            Some(sh) => {
                let sh = sh.replace("{out}", o);
                let run = Command::new("sh")
                    .args(["-c", &sh])
                    .current_dir(root())
                    .output();
                (sh, run.unwrap())
            }
            None => {
                let args: Vec<String> = f.command.iter().map(|a| a.replace("{out}", o)).collect();
                let run = Command::new(env!("CARGO_BIN_EXE_implab"))
                    .args(&args)
                    .current_dir(root())
                    .output();
                (format!("implab {}", args.join(" ")), run.unwrap())
            }
        };
        assert!(
            output.status.success(),
            "{what}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        let made = out.join(&f.take);
        if write {
            std::fs::copy(&made, &f.file).unwrap();
            eprintln!("wrote {}", f.file.display());
        } else if let Some(why) = difference(&f.file, &made, &f.compare) {
            wrong.push(format!(
                "{} is not what `{what}` makes today: {why} (scripts/figures.sh remakes it)",
                f.file.display()
            ));
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn every_figure_the_docs_show_has_its_command() {
    let listed: Vec<PathBuf> = figures().into_iter().map(|f| f.file).collect();
    for doc in &common::markdown_documents() {
        let text = std::fs::read_to_string(doc).unwrap();
        for target in text.split("](").skip(1).filter_map(|s| s.split(')').next()) {
            if !(target.ends_with(".png") || target.ends_with(".gif") || target.ends_with(".svg")) {
                continue;
            }
            let file = doc.parent().unwrap().join(target);
            let file = file.canonicalize().unwrap_or(file);
            assert!(
                listed
                    .iter()
                    .any(|l| l.canonicalize().is_ok_and(|l| l == file)),
                "{} shows {target}, which docs/figures.toml does not make",
                doc.display()
            );
        }
    }
}
