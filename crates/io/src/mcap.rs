//! A run as one MCAP recording (`run.mcap`) that Foxglove and PlotJuggler
//! open as it is, without ROS: every control tick's record on named topics,
//! each message JSON (`json` message encoding) described by a JSON Schema
//! (`jsonschema` schema encoding), time-stamped in simulated time (the log
//! time is the tick's `t_s` in ns; every message also carries it as
//! `timestamp`, `{sec, nsec}`, the Foxglove convention).
//!
//! JSON rather than ROS 2 messages: both viewers read JSON with its schema
//! with no message definitions installed, the fields keep implab's names
//! and units (each schema states them), and a NaN (no desired force) is a
//! `null` rather than a number that looks like a measurement.
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/wrench/interaction/true` | `implab.Wrench` | F_int from the contact forces, at the tool point, base frame |
//! | `/wrench/interaction/measured` | `implab.Wrench` | F_int as the controller computed it from the sensor |
//! | `/wrench/sensor/true` | `implab.Wrench` | the ideal sensor's reading, sensor frame |
//! | `/wrench/sensor/measured` | `implab.Wrench` | the AFT200 reading the controller got, sensor frame |
//! | `/tool/state` | `implab.ToolState` | the true tool point: position, velocity, orientation error |
//! | `/tool/reference` | `implab.ToolReference` | desired position and velocity, the impedance reference x_r |
//! | `/joints` | `implab.JointState` | joint positions (encoders) and commanded torques |
//! | `/force/normal` | `implab.NormalForce` | true normal force, desired force, dish force and displacement |
//! | `/camera/image` | `foxglove.CompressedImage` | the film's frames as PNG (with `--video`) |
//!
//! The recording is written under a temporary name and renamed into place
//! when the run ends; chunks of 1 MiB are written as they fill, so memory
//! does not grow with the run.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use implab_core::record::{Trace, TraceSink, TraceSinkMaker};
use implab_core::BoxError;
use implab_scenario::Scenario;
use nalgebra::{Vector3, Vector6};
use serde_json::{json, Value};

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum McapError {
    /// Creating or renaming the file.
    #[error("{action} {}", path.display())]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The MCAP writer's error.
    #[error("{}: {source}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Its error.
        source: mcap::McapError,
    },
    /// A frame that cannot be encoded as PNG.
    #[error("{}: encoding a frame as PNG: {source}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: png::EncodingError,
    },
}

/// The topics of a recording, with their schema names, in the order of the
/// module's table (the image topic last).
pub const TOPICS: [(&str, &str); 9] = [
    ("/wrench/interaction/true", "implab.Wrench"),
    ("/wrench/interaction/measured", "implab.Wrench"),
    ("/wrench/sensor/true", "implab.Wrench"),
    ("/wrench/sensor/measured", "implab.Wrench"),
    ("/tool/state", "implab.ToolState"),
    ("/tool/reference", "implab.ToolReference"),
    ("/joints", "implab.JointState"),
    ("/force/normal", "implab.NormalForce"),
    ("/camera/image", "foxglove.CompressedImage"),
];

/// The image topic's index in [`TOPICS`].
const IMAGE: usize = 8;

/// A JSON Schema `number` (or `null` where the value may be undefined) with
/// its unit.
fn number(unit: &str, what: &str) -> Value {
    json!({"type": "number", "description": format!("{what}, {unit}")})
}

fn nullable(unit: &str, what: &str) -> Value {
    json!({"type": ["number", "null"], "description": format!("{what}, {unit} (null: none)")})
}

fn vector3(unit: &str, what: &str) -> Value {
    json!({
        "type": "object",
        "description": format!("{what}, {unit}"),
        "properties": {"x": number(unit, "x"), "y": number(unit, "y"), "z": number(unit, "z")},
        "required": ["x", "y", "z"]
    })
}

fn timestamp() -> Value {
    json!({
        "type": "object",
        "description": "simulated time of the control tick",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        },
        "required": ["sec", "nsec"]
    })
}

/// The JSON Schema of schema `name`.
fn schema_of(name: &str) -> Value {
    let object = |title: &str, props: Value| {
        let required: Vec<String> = props
            .as_object()
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default();
        json!({
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": title,
            "type": "object",
            "properties": props,
            "required": required
        })
    };
    match name {
        "implab.Wrench" => object(
            name,
            json!({
                "timestamp": timestamp(),
                "frame_id": {"type": "string", "description": "base (at the tool point) or sensor"},
                "force": vector3("N", "force"),
                "torque": vector3("N·m", "moment")
            }),
        ),
        "implab.ToolState" => object(
            name,
            json!({
                "timestamp": timestamp(),
                "frame_id": {"type": "string"},
                "position": vector3("m", "true tool-point position p"),
                "velocity": vector3("m/s", "true tool-point velocity"),
                "rotation_error": vector3("rad", "orientation error log(R_d Rᵀ) as a rotation vector")
            }),
        ),
        "implab.ToolReference" => object(
            name,
            json!({
                "timestamp": timestamp(),
                "frame_id": {"type": "string"},
                "desired_position": vector3("m", "desired tool-point position p_d"),
                "desired_velocity": vector3("m/s", "desired tool-point velocity"),
                "reference_position": vector3("m", "impedance reference p_r of the outer loop"),
                "planned_contact": {"type": "boolean"}
            }),
        ),
        "implab.JointState" => object(
            name,
            json!({
                "timestamp": timestamp(),
                "name": {"type": "array", "items": {"type": "string"}},
                "position": {"type": "array", "items": number("rad", "joint position")},
                "effort": {"type": "array", "items": number("N·m", "commanded joint torque")}
            }),
        ),
        "implab.NormalForce" => object(
            name,
            json!({
                "timestamp": timestamp(),
                "normal_n": number("N", "true normal contact force on the table"),
                "desired_n": nullable("N", "desired normal force"),
                "dish_force_n": number("N", "largest robot–dish contact force"),
                "dish_disp_m": number("m", "largest dish displacement")
            }),
        ),
        _ => object(
            "foxglove.CompressedImage",
            json!({
                "timestamp": timestamp(),
                "frame_id": {"type": "string"},
                "data": {"type": "string", "contentEncoding": "base64"},
                "format": {"type": "string", "description": "png"}
            }),
        ),
    }
}

/// Seconds and nanoseconds of a simulated time, and the time in ns.
fn stamp(t_s: f64) -> (Value, u64) {
    let ns = (t_s.max(0.0) * 1e9).round() as u64;
    (
        json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000}),
        ns,
    )
}

fn v3(v: &Vector3<f64>) -> Value {
    json!({"x": num(v[0]), "y": num(v[1]), "z": num(v[2])})
}

/// A number, `null` when not finite (JSON has no NaN).
fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn wrench(ts: &Value, frame: &str, w: &Vector6<f64>) -> Value {
    json!({
        "timestamp": ts,
        "frame_id": frame,
        "force": {"x": num(w[0]), "y": num(w[1]), "z": num(w[2])},
        "torque": {"x": num(w[3]), "y": num(w[4]), "z": num(w[5])}
    })
}

/// An MCAP recording being written.
pub struct Recording {
    writer: Option<mcap::Writer<BufWriter<std::fs::File>>>,
    channels: Vec<u16>,
    sequence: Vec<u32>,
    dest: PathBuf,
    tmp: PathBuf,
    buf: Vec<u8>,
}

impl Recording {
    /// Starts a recording of `sc` at `dest` (under its temporary name), with
    /// the scenario's text and the code's version as metadata `implab`.
    ///
    /// # Errors
    /// The file cannot be created.
    pub fn create(dest: &Path, sc: Option<&Scenario>) -> Result<Self, McapError> {
        let tmp = implab_core::output::temp_path(dest);
        let mcap_err = |source| McapError::Mcap {
            path: dest.to_owned(),
            source,
        };
        let f = std::fs::File::create(&tmp).map_err(|source| McapError::Io {
            action: "creating",
            path: tmp.clone(),
            source,
        })?;
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(format!("implab {}", crate::code_version()))
            .create(BufWriter::with_capacity(1 << 16, f))
            .map_err(mcap_err)?;
        let mut schemas: BTreeMap<&str, u16> = BTreeMap::new();
        let mut channels = Vec::new();
        for (topic, schema) in TOPICS {
            let id = match schemas.get(schema) {
                Some(&id) => id,
                None => {
                    let text = schema_of(schema).to_string();
                    let id = w
                        .add_schema(schema, "jsonschema", text.as_bytes())
                        .map_err(mcap_err)?;
                    schemas.insert(schema, id);
                    id
                }
            };
            channels.push(
                w.add_channel(id, topic, "json", &BTreeMap::new())
                    .map_err(mcap_err)?,
            );
        }
        let mut meta = BTreeMap::new();
        meta.insert("implab.version".to_string(), crate::code_version());
        if let Some(sc) = sc {
            meta.insert("implab.scenario".into(), sc.text.clone());
            meta.insert("implab.scenario_file".into(), sc.path.display().to_string());
        }
        w.write_metadata(&mcap::records::Metadata {
            name: "implab".into(),
            metadata: meta,
        })
        .map_err(mcap_err)?;
        Ok(Recording {
            writer: Some(w),
            sequence: vec![0; channels.len()],
            channels,
            dest: dest.to_owned(),
            tmp,
            buf: Vec::new(),
        })
    }

    /// Writes `msg` on topic `k` at `ns`.
    fn write(&mut self, k: usize, ns: u64, msg: &Value) -> Result<(), McapError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).expect("a JSON value serialises");
        self.write_bytes(k, ns)
    }

    fn write_bytes(&mut self, k: usize, ns: u64) -> Result<(), McapError> {
        let w = self.writer.as_mut().expect("open until finished");
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[k],
            sequence: self.sequence[k],
            log_time: ns,
            publish_time: ns,
        };
        self.sequence[k] += 1;
        w.write_to_known_channel(&header, &self.buf)
            .map_err(|source| McapError::Mcap {
                path: self.dest.clone(),
                source,
            })
    }

    /// Writes tick `k` of `trace` on every topic but the image's.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn push_tick(&mut self, tr: &Trace, k: usize) -> Result<(), McapError> {
        let (ts, ns) = stamp(tr.t_s[k]);
        let wrenches = [
            ("base", &tr.f_int_true[k]),
            ("base", &tr.f_int_meas[k]),
            ("sensor", &tr.ft_true[k]),
            ("sensor", &tr.ft_meas[k]),
        ];
        for (i, (frame, w)) in wrenches.into_iter().enumerate() {
            self.write(i, ns, &wrench(&ts, frame, w))?;
        }
        self.write(
            4,
            ns,
            &json!({
                "timestamp": ts,
                "frame_id": "base",
                "position": v3(&tr.p_m[k]),
                "velocity": v3(&tr.v_m_s[k]),
                "rotation_error": v3(&tr.rot_err_rad[k])
            }),
        )?;
        self.write(
            5,
            ns,
            &json!({
                "timestamp": ts,
                "frame_id": "base",
                "desired_position": v3(&tr.p_d_m[k]),
                "desired_velocity": v3(&tr.v_d_m_s[k]),
                "reference_position": v3(&tr.p_r_m[k]),
                "planned_contact": tr.planned_contact[k]
            }),
        )?;
        let q = &tr.q_rad[k];
        let names: Vec<String> = (1..=q.len()).map(|i| format!("q{i}")).collect();
        let tau: Vec<Value> = tr.tau_nm[k].iter().map(|&x| num(x)).collect();
        self.write(
            6,
            ns,
            &json!({
                "timestamp": ts,
                "name": names,
                "position": q.iter().map(|&x| num(x)).collect::<Vec<_>>(),
                "effort": tau
            }),
        )?;
        self.write(
            7,
            ns,
            &json!({
                "timestamp": ts,
                "normal_n": num(tr.contact_normal_n[k]),
                "desired_n": num(tr.f_des_n[k]),
                "dish_force_n": num(tr.dish_force_n[k]),
                "dish_disp_m": num(tr.dish_disp_m[k])
            }),
        )
    }

    /// Writes a frame (`width` × `height` RGBA pixels, top row first) at
    /// simulated time `t_s` as a PNG on `/camera/image`.
    ///
    /// # Errors
    /// The frame cannot be encoded or the file written.
    pub fn push_image(
        &mut self,
        t_s: f64,
        width: usize,
        height: usize,
        rgba: &[u8],
    ) -> Result<(), McapError> {
        let png_err = |source| McapError::Png {
            path: self.dest.clone(),
            source,
        };
        let mut png_bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut png_bytes, width as u32, height as u32);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Fast);
            let mut w = enc.write_header().map_err(png_err)?;
            w.write_image_data(rgba).map_err(png_err)?;
        }
        let (ts, ns) = stamp(t_s);
        let msg = json!({
            "timestamp": ts,
            "frame_id": "camera",
            "data": base64(&png_bytes),
            "format": "png"
        });
        self.write(IMAGE, ns, &msg)
    }

    /// Writes the summary and renames the file into place; the messages
    /// written per topic.
    ///
    /// # Errors
    /// The file cannot be completed or renamed.
    pub fn finish(mut self) -> Result<Vec<u32>, McapError> {
        if let Some(mut w) = self.writer.take() {
            w.finish().map_err(|source| McapError::Mcap {
                path: self.dest.clone(),
                source,
            })?;
        }
        std::fs::rename(&self.tmp, &self.dest).map_err(|source| McapError::Io {
            action: "writing",
            path: self.dest.clone(),
            source,
        })?;
        self.tmp = PathBuf::new();
        Ok(self.sequence.clone())
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        // unfinished (a failed run): no recording under the real name
        if !self.tmp.as_os_str().is_empty() {
            drop(self.writer.take());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Standard base64 (RFC 4648, with padding), as JSON carries bytes.
fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(char::from(ABC[(n >> (18 - 6 * i)) as usize & 63]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// `implab run --mcap`: starts a run's [`Recording`] (a
/// [`TraceSinkMaker`] for [`implab_core::run::RunOptions::sinks`]) and takes
/// the film's frames for it ([`Mcap::push_image`]) while the run goes.
#[derive(Clone, Default)]
pub struct Mcap {
    shared: Arc<Mutex<Option<Recording>>>,
}

impl std::fmt::Debug for Mcap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mcap").finish_non_exhaustive()
    }
}

impl Mcap {
    /// A recorder with no recording started yet.
    #[must_use]
    pub fn new() -> Self {
        Mcap::default()
    }

    /// Writes a frame on the image topic of the recording the run started
    /// (none started or finished: the frame is dropped).
    ///
    /// # Errors
    /// As [`Recording::push_image`].
    pub fn push_image(
        &self,
        t_s: f64,
        width: usize,
        height: usize,
        rgba: &[u8],
    ) -> Result<(), BoxError> {
        let mut slot = self
            .shared
            .lock()
            .map_err(|_| "the recording's lock is poisoned")?;
        if let Some(r) = slot.as_mut() {
            r.push_image(t_s, width, height, rgba)?;
        }
        Ok(())
    }
}

/// The run's side of an [`Mcap`]: its ticks into the shared recording.
struct McapSink {
    shared: Arc<Mutex<Option<Recording>>>,
}

impl TraceSink for McapSink {
    fn push(&mut self, trace: &Trace, k: usize) -> Result<(), BoxError> {
        let mut slot = self
            .shared
            .lock()
            .map_err(|_| "the recording's lock is poisoned")?;
        if let Some(r) = slot.as_mut() {
            r.push_tick(trace, k)?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), BoxError> {
        let rec = self
            .shared
            .lock()
            .map_err(|_| "the recording's lock is poisoned")?
            .take();
        if let Some(r) = rec {
            r.finish()?;
        }
        Ok(())
    }
}

impl TraceSinkMaker for Mcap {
    fn start(&self, sc: &Scenario, path: &Path) -> Result<Box<dyn TraceSink>, BoxError> {
        let rec = Recording::create(path, Some(sc))?;
        *self
            .shared
            .lock()
            .map_err(|_| "the recording's lock is poisoned")? = Some(rec);
        Ok(Box::new(McapSink {
            shared: self.shared.clone(),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_is_rfc_4648() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(&[0xff, 0xfe]), "//4=");
    }

    #[test]
    fn every_schema_is_an_object_with_a_timestamp() {
        for (_, name) in TOPICS {
            let s = schema_of(name);
            assert_eq!(s["type"], "object", "{name}");
            assert!(s["properties"]["timestamp"].is_object(), "{name}");
        }
    }
}
