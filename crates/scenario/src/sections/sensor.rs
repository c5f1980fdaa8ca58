//! `[sensor]`: the emulated AFT200.

use serde::{Deserialize, Serialize};

use crate::error::Invalid;
use crate::kinds::{Quantisation, SensorMode, SensorPreset};

/// `[sensor]`: the emulated AFT200. Start from a preset, then override.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// `ideal` (no non-ideality), `datasheet` (σ 0.4 N / 0.025 N·m) or
    /// `measured` (σ 0.125 / 0.17 / 0.24 N, drift −0.02 N/min on Fz); both
    /// AFT200 presets quantise at the CAN step and saturate at the assumed
    /// ±200 N / ±10 N·m.
    #[serde(default = "default_preset")]
    pub preset: SensorPreset,
    /// What the sensor measures: `contacts` (contact forces only) or
    /// `physical` (also the tool's gravity and inertial load, as a real sensor).
    #[serde(default = "default_mode")]
    pub mode: SensorMode,
    /// Output rate, Hz (100–1000).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Latency, whole output samples.
    #[serde(default)]
    pub latency_samples: usize,
    /// Factor on the preset's noise σ.
    #[serde(default = "unit")]
    pub noise_scale: f64,
    /// Power-on bias per axis (Fx, Fy, Fz in N; Tx, Ty, Tz in N·m).
    pub bias: Option<[f64; 6]>,
    /// Drift per axis, N/min and N·m/min (replaces the preset's).
    pub drift_per_min: Option<[f64; 6]>,
    /// Quantisation: `can` (0.01 N, 0.002 N·m), `resolution` (0.15 N,
    /// 0.015 N·m) or `none` (default: the preset's).
    pub quantisation: Option<Quantisation>,
    /// First-order low-pass cut-off the controller's driver applies, Hz.
    pub lowpass_cutoff_hz: Option<f64>,
    /// Times at which the controller re-zeroes the sensor (bias command), s.
    #[serde(default)]
    pub rezero_at_s: Vec<f64>,
}

fn default_rate() -> f64 {
    1000.0
}

fn default_preset() -> SensorPreset {
    SensorPreset::Ideal
}

fn default_mode() -> SensorMode {
    SensorMode::Contacts
}

pub(crate) fn unit() -> f64 {
    1.0
}

impl Default for SensorSection {
    fn default() -> Self {
        SensorSection {
            preset: default_preset(),
            mode: default_mode(),
            rate_hz: default_rate(),
            latency_samples: 0,
            noise_scale: 1.0,
            bias: None,
            drift_per_min: None,
            quantisation: None,
            lowpass_cutoff_hz: None,
            rezero_at_s: Vec::new(),
        }
    }
}

impl SensorSection {
    /// The sensor settings of this section, with the run's seed.
    ///
    /// # Errors
    /// `(key, message)` for a bad value.
    pub fn config(&self, seed: u64) -> Result<implab_sim::Aft200Config, Invalid> {
        use implab_sim::Wrench;
        let mut c = self.preset.config();
        c.rate_hz = self.rate_hz;
        c.latency_samples = self.latency_samples;
        c.noise_sigma *= self.noise_scale;
        if let Some(b) = self.bias {
            c.bias = Wrench::from_row_slice(&b);
        }
        if let Some(d) = self.drift_per_min {
            c.drift_per_min = Wrench::from_row_slice(&d);
        }
        if let Some(q) = self.quantisation {
            c.quant_step = q.step();
        }
        c.lowpass_cutoff_hz = self.lowpass_cutoff_hz;
        c.seed = seed;
        c.validate()
            .map_err(|e| (format!("sensor.{}", e.field), e.message))?;
        Ok(c)
    }
}
