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
    command: Vec<String>,
    take: String,
    compare: String,
}

fn figures() -> Vec<Figure> {
    let path = root().join("docs/figures.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let list = doc["figure"].as_array().expect("[[figure]] entries");
    list.iter()
        .map(|f| {
            let s = |k: &str| f[k].as_str().unwrap_or_else(|| panic!("{k}")).to_string();
            Figure {
                file: root().join(s("file")),
                command: f["command"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|a| a.as_str().unwrap().to_string())
                    .collect(),
                take: s("take"),
                compare: s("compare"),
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
    let far = diffs.chunks(4).filter(|p| p.iter().any(|&d| d > 32)).count() as f64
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
    let write = std::env::var_os("IMPLAB_FIGURES_WRITE").is_some();
    let mut wrong = Vec::new();
    for (i, f) in figures().iter().enumerate() {
        let out = temp_dir(&format!("figure-{i}"));
        let args: Vec<String> = f
            .command
            .iter()
            .map(|a| a.replace("{out}", out.to_str().unwrap()))
            .collect();
        let o = Command::new(env!("CARGO_BIN_EXE_implab"))
            .args(&args)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "implab {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr)
        );
        let made = out.join(&f.take);
        if write {
            std::fs::copy(&made, &f.file).unwrap();
            eprintln!("wrote {}", f.file.display());
        } else if let Some(why) = difference(&f.file, &made, &f.compare) {
            wrong.push(format!(
                "{} is not what `implab {}` makes today: {why} (scripts/figures.sh remakes it)",
                f.file.display(),
                f.command.join(" ")
            ));
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn every_figure_the_docs_show_has_its_command() {
    let listed: Vec<PathBuf> = figures().into_iter().map(|f| f.file).collect();
    let mut docs = vec![root().join("README.md")];
    if let Ok(rd) = std::fs::read_dir(root().join("docs/src")) {
        docs.extend(rd.filter_map(Result::ok).map(|e| e.path()));
    }
    for doc in docs.iter().filter(|p| p.extension().is_some_and(|e| e == "md")) {
        let text = std::fs::read_to_string(doc).unwrap();
        for target in text.split("](").skip(1).filter_map(|s| s.split(')').next()) {
            if !(target.ends_with(".png") || target.ends_with(".gif") || target.ends_with(".svg")) {
                continue;
            }
            let file = doc.parent().unwrap().join(target);
            let file = file.canonicalize().unwrap_or(file);
            assert!(
                listed.iter().any(|l| l.canonicalize().is_ok_and(|l| l == file)),
                "{} shows {target}, which docs/figures.toml does not make",
                doc.display()
            );
        }
    }
}
