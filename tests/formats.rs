//! Parquet beside the CSV and MCAP recordings, through the command line:
//! every Parquet column is its CSV column (the trace's printed the CSV's way
//! gives the CSV's text byte for byte; the other tables' floats are the bits
//! the CSV's shortest round-trip digits denote), every file carries its
//! units, scenario and code version, a Parquet-only folder is plotted,
//! resumed and merged like a CSV one, and `run --mcap` writes a recording
//! the `mcap` reader opens with every topic, schema and message.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use arrow_array::{Array, Float64Array, RecordBatch, StringArray};
use common::{implab_on, short_scenario_text, temp_dir};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// The short press-and-hold with a multisine while it presses: every table
/// of a run, `frf` included, in a few seconds.
fn excited_text() -> String {
    short_scenario_text().replace("press_s = 0.5", "press_s = 4.5")
        + "\n[excitation]\nsignal = \"multisine\"\nband_hz = [2.0, 30.0]\namplitude_n = 4.0\n\
           axis = \"z\"\nstart_s = 2.0\nduration_s = 3.0\nsettle_periods = 1\nlines = 10\n"
}

/// Every record batch of a Parquet file, and its schema's field metadata.
fn batches(path: &Path) -> (Vec<RecordBatch>, arrow_schema::SchemaRef) {
    let f = std::fs::File::open(path).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let schema = b.schema().clone();
    let batches = b.build().unwrap().map(Result::unwrap).collect();
    (batches, schema)
}

/// Column `name` of a file's batches as floats.
fn floats(batches: &[RecordBatch], name: &str) -> Vec<f64> {
    batches
        .iter()
        .flat_map(|b| {
            let a = b
                .column_by_name(name)
                .unwrap_or_else(|| panic!("no {name}"));
            let a = a.as_any().downcast_ref::<Float64Array>().unwrap();
            (0..a.len()).map(|i| a.value(i)).collect::<Vec<_>>()
        })
        .collect()
}

/// The CSV's cell parsed as the CSV reader parses it (NaN, inf).
fn csv_f64(cell: &str) -> f64 {
    cell.parse()
        .unwrap_or_else(|_| panic!("`{cell}` is not a number"))
}

/// Bit for bit, NaN equal to NaN.
fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (h, rows)
}

#[test]
fn every_parquet_table_of_a_run_is_its_csv_bit_for_bit() {
    let dir = temp_dir("formats-run");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, excited_text()).unwrap();
    let out = dir.join("out");
    let o = implab_on("run", &file, &out, &["--format", "both", "--mcap"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["trace", "metrics", "frf"] {
        assert!(out.join(format!("{f}.csv")).is_file(), "{f}.csv");
        assert!(out.join(format!("{f}.parquet")).is_file(), "{f}.parquet");
    }
    // no temporary file stays behind
    let hidden: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");

    // the trace: full precision; printed the CSV's way it is the CSV, byte for byte
    let csv_text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let back = implab_io::parquet::read_trace(&out.join("trace.parquet")).unwrap();
    let mut printed = Vec::new();
    implab::record::write_csv(&back, &mut printed).unwrap();
    assert_eq!(String::from_utf8(printed).unwrap(), csv_text);
    let (header, rows) = csv_rows(&out.join("trace.csv"));
    let (b, schema) = batches(&out.join("trace.parquet"));
    assert_eq!(
        schema
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect::<Vec<_>>(),
        header
    );
    assert_eq!(
        b.iter().map(RecordBatch::num_rows).sum::<usize>(),
        rows.len()
    );
    for (c, name) in header.iter().enumerate() {
        let field = schema.field(c);
        if name == "planned_contact" {
            assert_eq!(field.data_type(), &arrow_schema::DataType::Boolean);
            continue;
        }
        let unit = field.metadata().get("unit").map(String::as_str);
        assert_eq!(unit, implab_io::units::unit_of(name), "{name}");
        assert!(unit.is_some(), "{name} has a unit");
        // the printed digits are the Parquet value rounded: within half a last digit
        let pq = floats(&b, name);
        for (row, v) in rows.iter().zip(&pq) {
            let x = csv_f64(&row[c]);
            let tol = if name == "t_s" {
                5e-7
            } else {
                5e-7 * x.abs().max(1e-300)
            };
            assert!(
                (x - v).abs() <= tol || same_bits(x, *v),
                "{name}: {x} vs {v}"
            );
        }
    }
    let kv: BTreeMap<String, String> =
        implab_io::parquet::key_value_metadata(&out.join("trace.parquet"))
            .unwrap()
            .into_iter()
            .collect();
    assert_eq!(kv["implab.table"], "trace");
    assert_eq!(kv["implab.scenario"], excited_text());
    assert!(kv["implab.version"].starts_with(env!("CARGO_PKG_VERSION")));

    // metrics and frf: shortest round-trip digits, so the very bits
    let (_, rows) = csv_rows(&out.join("metrics.csv"));
    let (b, _) = batches(&out.join("metrics.parquet"));
    let values = floats(&b, "value");
    let names: Vec<String> = b
        .iter()
        .flat_map(|b| {
            let a = b.column_by_name("metric").unwrap();
            let a = a.as_any().downcast_ref::<StringArray>().unwrap();
            (0..a.len())
                .map(|i| a.value(i).to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(rows.len(), values.len());
    for ((row, v), n) in rows.iter().zip(&values).zip(&names) {
        assert_eq!(&row[0], n);
        // the loops' rows name a loop in the note and hold no number: empty in
        // the CSV, NaN in the Parquet table
        if implab::metrics::LOOP_ROWS.contains(&n.as_str()) {
            assert!(row[1].is_empty() && v.is_nan() && !row[2].is_empty(), "{n}");
            continue;
        }
        assert!(same_bits(csv_f64(&row[1]), *v), "{n}: {} vs {v:?}", row[1]);
    }
    // the code version: the last row of both, and every file's metadata
    let code = &rows.last().unwrap()[2];
    assert_eq!(names.last().unwrap(), "code_version");
    let notes = b.last().unwrap().column_by_name("note").unwrap();
    let notes = notes.as_any().downcast_ref::<StringArray>().unwrap();
    assert_eq!(notes.value(notes.len() - 1), code);
    assert_eq!(&kv["implab.version"], code);
    let (header, rows) = csv_rows(&out.join("frf.csv"));
    let (b, _) = batches(&out.join("frf.parquet"));
    assert!(!rows.is_empty(), "the excited run has bins");
    for (c, name) in header.iter().enumerate() {
        let pq = floats(&b, name);
        assert_eq!(pq.len(), rows.len());
        for (row, v) in rows.iter().zip(&pq) {
            assert!(
                same_bits(csv_f64(&row[c]), *v),
                "{name}: {} vs {v:?}",
                row[c]
            );
        }
    }

    // the recording: every topic, its schema, one message a tick (no frames without --video)
    let ticks = rows_of(&out.join("trace.csv"));
    let counts = check_mcap(&out.join("run.mcap"));
    for (topic, _) in implab_io::mcap::TOPICS {
        let want = if topic == "/camera/image" { 0 } else { ticks };
        assert_eq!(counts.get(topic).copied().unwrap_or(0), want, "{topic}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn rows_of(csv_path: &Path) -> usize {
    csv_rows(csv_path).1.len()
}

/// Reads a recording with the `mcap` crate: every channel has its topic,
/// a JSON schema and JSON messages that parse; the messages per topic.
fn check_mcap(path: &Path) -> BTreeMap<String, usize> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let topics: BTreeMap<&str, &str> = implab_io::mcap::TOPICS.into_iter().collect();
    assert_eq!(summary.channels.len(), topics.len());
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("a schema");
        assert_eq!(topics[ch.topic.as_str()], schema.name, "{}", ch.topic);
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(ch.message_encoding, "json");
        let s: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(s["type"], "object");
    }
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut last: BTreeMap<String, u64> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let ts = &v["timestamp"];
        let ns = ts["sec"].as_u64().unwrap() * 1_000_000_000 + ts["nsec"].as_u64().unwrap();
        assert_eq!(ns, m.log_time, "{}", m.channel.topic);
        // simulated time, in order on each topic
        let prev = last.insert(m.channel.topic.clone(), m.log_time);
        assert!(prev.map_or(true, |p| p < m.log_time), "{}", m.channel.topic);
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
    }
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count as usize, counts.values().sum::<usize>());
    counts
}

#[test]
fn a_recording_with_a_film_carries_its_frames_as_png() {
    let dir = temp_dir("formats-mcap-video");
    let file = dir.join("scenario.toml");
    std::fs::write(
        &file,
        short_scenario_text()
            + "\n[video]\nwidth_px = 96\nheight_px = 72\nfps = 10\nstart_s = 0.5\nend_s = 1.5\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = implab_on("run", &file, &out, &["--mcap", "--video"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let counts = check_mcap(&out.join("run.mcap"));
    assert_eq!(counts["/camera/image"], 11, "frames at 0.5, 0.6, …, 1.5 s");
    assert_eq!(counts["/joints"], rows_of(&out.join("trace.csv")));
    // a frame is a PNG of the film's size
    let bytes = std::fs::read(out.join("run.mcap")).unwrap();
    let img = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .find(|m| m.channel.topic == "/camera/image")
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&img.data).unwrap();
    assert_eq!(v["format"], "png");
    let data = base64_decode(v["data"].as_str().unwrap());
    let decoder = png::Decoder::new(std::io::Cursor::new(data));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (96, 72));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        _ => 63,
    };
    let bytes: Vec<u8> = s.bytes().filter(|&c| c != b'=').collect();
    let mut out = Vec::new();
    for chunk in bytes.chunks(4) {
        let n = chunk
            .iter()
            .enumerate()
            .fold(0u32, |n, (i, &c)| n | (u32::from(val(c)) << (18 - 6 * i)));
        for i in 0..chunk.len().saturating_sub(1) {
            out.push((n >> (16 - 8 * i)) as u8);
        }
    }
    out
}

/// A sweep of three seeds of the short scenario.
fn sweep_file(dir: &Path) -> std::path::PathBuf {
    let file = dir.join("sweep.toml");
    std::fs::write(&file, short_scenario_text() + "\n[sweep]\nseeds = 3\n").unwrap();
    file
}

#[test]
fn a_parquet_summary_is_the_csv_summary_and_merges_and_plots_like_it() {
    let dir = temp_dir("formats-sweep");
    let file = sweep_file(&dir);
    let both = dir.join("both");
    let o = implab_on("sweep", &file, &both, &["--format", "both", "--jobs", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv_text = std::fs::read_to_string(both.join("summary.csv")).unwrap();
    let pq = both.join("summary.parquet");
    // read back as text: the CSV's, cell for cell
    assert_eq!(
        implab_io::parquet::table::table_csv_text(&pq).unwrap(),
        csv_text
    );
    // typed: the seed an integer, the metrics floats with their bits and units
    let (b, schema) = batches(&pq);
    let (header, rows) = csv_rows(&both.join("summary.csv"));
    assert!(schema
        .field_with_name("seed")
        .unwrap()
        .data_type()
        .is_integer());
    assert_eq!(
        schema.field_with_name("status").unwrap().data_type(),
        &arrow_schema::DataType::Utf8
    );
    for name in implab::sweep::summary_metrics(false) {
        let field = schema.field_with_name(name).unwrap();
        assert_eq!(
            field.data_type(),
            &arrow_schema::DataType::Float64,
            "{name}"
        );
        assert_eq!(
            field.metadata().get("unit").map(String::as_str),
            implab_io::units::unit_of(name)
        );
        let c = header.iter().position(|h| h == name).unwrap();
        for (row, v) in rows.iter().zip(floats(&b, name)) {
            assert!(same_bits(csv_f64(&row[c]), v), "{name}");
        }
    }
    let kv: BTreeMap<String, String> = implab_io::parquet::key_value_metadata(&pq)
        .unwrap()
        .into_iter()
        .collect();
    assert_eq!(kv["implab.table"], "summary");
    assert_eq!(
        kv["implab.scenario"],
        std::fs::read_to_string(&file).unwrap()
    );

    // shards written in Parquet alone merge into the single-machine CSV, byte for byte
    let sharded = dir.join("sharded");
    for k in 0..2 {
        let shard = format!("{k}/2");
        let o = implab_on(
            "sweep",
            &file,
            &sharded,
            &["--format", "parquet", "--shard", &shard],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let sd = sharded.join(format!("shard_{k}_of_2"));
        assert!(sd.join("summary.parquet").is_file());
        assert!(!sd.join("summary.csv").exists());
    }
    let o = common::implab(&["merge", sharded.to_str().unwrap(), "--format", "both"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(sharded.join("summary.csv")).unwrap(),
        csv_text
    );
    assert_eq!(
        implab_io::parquet::table::table_csv_text(&sharded.join("summary.parquet")).unwrap(),
        csv_text
    );

    // a sweep in Parquet alone: resumed as finished, and plotted
    let only = dir.join("only");
    for extra in [&[][..], &["--resume"][..]] {
        let mut args = vec!["--format", "parquet"];
        args.extend_from_slice(extra);
        let o = implab_on("sweep", &file, &only, &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = common::implab(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        only.to_str().unwrap(),
        "--format",
        "parquet",
        "--resume",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("3 resumed"), "{err}");
    assert_eq!(
        implab_io::parquet::table::table_csv_text(&only.join("summary.parquet")).unwrap(),
        csv_text
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_in_parquet_alone_is_plotted_from_its_parquet_trace() {
    let dir = temp_dir("formats-plot");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, short_scenario_text()).unwrap();
    let out = dir.join("out");
    let o = implab_on("run", &file, &out, &["--format", "parquet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["trace", "metrics"] {
        assert!(out.join(format!("{f}.parquet")).is_file());
        assert!(!out.join(format!("{f}.csv")).exists(), "{f}.csv");
    }
    // the run's own figures were drawn from the streamed Parquet trace
    assert!(out.join("force.png").is_file());
    std::fs::remove_file(out.join("force.png")).unwrap();
    let o = common::implab(&["plot", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("force.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}
