//! `frf.csv`: the bins of a run's frequency response, written and read back.

use std::path::Path;

use super::Frf;

/// Header of `frf.csv`. Phases are wrapped to (−180°, 180°]; a missing prediction or
/// linearity window is `NaN`.
pub const CSV_HEADER: &str = "f_hz,z_mag_n_m,z_phase_deg,z_d_mag_n_m,z_d_phase_deg,mag_err_db,\
phase_err_deg,coherence,z_hand_mag_n_m,z_hand_phase_deg,z_rel_err,z_pred_mag_n_m,\
z_pred_phase_deg,z_lin_mag_n_m,z_lin_phase_deg";
/// The number of columns of `frf.csv`.
pub const CSV_COLUMNS: usize = 15;

/// The columns a reader needs; the later ones are optional (an `frf.csv` written before
/// them reads with NaN there).
const REQUIRED: [&str; 6] = [
    "f_hz",
    "z_mag_n_m",
    "z_phase_deg",
    "z_d_mag_n_m",
    "z_d_phase_deg",
    "coherence",
];
const OPTIONAL: [&str; 5] = [
    "z_pred_mag_n_m",
    "z_pred_phase_deg",
    "z_lin_mag_n_m",
    "z_lin_phase_deg",
    "z_rel_err",
];

/// One row of a `frf.csv` read back (for plots).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CsvRow {
    /// Frequency, Hz.
    pub f_hz: f64,
    /// |Z|, N/m.
    pub z_mag: f64,
    /// ∠Z, degrees (wrapped).
    pub z_phase_deg: f64,
    /// |Z_d|, N/m.
    pub z_d_mag: f64,
    /// ∠Z_d, degrees.
    pub z_d_phase_deg: f64,
    /// Magnitude-squared coherence.
    pub coherence: f64,
    /// |Z_pred|, N/m (NaN without a prediction).
    pub z_pred_mag: f64,
    /// ∠Z_pred, degrees (NaN without a prediction).
    pub z_pred_phase_deg: f64,
    /// |Z| of the linearity window, N/m (NaN without one).
    pub z_lin_mag: f64,
    /// ∠Z of the linearity window, degrees (NaN without one).
    pub z_lin_phase_deg: f64,
    /// Relative standard error of Z (NaN when not stated).
    pub rel_err: f64,
}

impl CsvRow {
    /// The row of `frf.csv`'s numbers `v` (columns [`CSV_HEADER`]).
    #[must_use]
    pub fn from_values(v: &[f64; CSV_COLUMNS]) -> Self {
        CsvRow {
            f_hz: v[0],
            z_mag: v[1],
            z_phase_deg: v[2],
            z_d_mag: v[3],
            z_d_phase_deg: v[4],
            coherence: v[7],
            rel_err: v[10],
            z_pred_mag: v[11],
            z_pred_phase_deg: v[12],
            z_lin_mag: v[13],
            z_lin_phase_deg: v[14],
        }
    }
}

impl Frf {
    /// The numbers of `frf.csv`'s rows, one array per bin in the order of
    /// [`CSV_HEADER`] (what the CSV and the Parquet table hold).
    #[must_use]
    pub fn csv_values(&self) -> Vec<[f64; CSV_COLUMNS]> {
        let polar = |z: Option<nalgebra::Complex<f64>>| {
            z.map_or([f64::NAN; 2], |z| [z.norm(), z.arg().to_degrees()])
        };
        self.bins
            .iter()
            .map(|b| {
                let [pm, pp] = polar(b.z_pred);
                let [lm, lp] = polar(b.z_lin);
                [
                    b.f_hz,
                    b.z.norm(),
                    b.z.arg().to_degrees(),
                    b.z_d.norm(),
                    b.z_d.arg().to_degrees(),
                    b.mag_err_db(),
                    b.phase_err_deg(),
                    b.coherence,
                    b.z_hand.norm(),
                    b.z_hand.arg().to_degrees(),
                    b.rel_err,
                    pm,
                    pp,
                    lm,
                    lp,
                ]
            })
            .collect()
    }

    /// The bins as CSV, columns [`CSV_HEADER`].
    #[must_use]
    pub fn to_csv_string(&self) -> String {
        let header = CSV_HEADER.split(',').map(String::from).collect();
        let rows = self
            .csv_values()
            .into_iter()
            .map(|row| row.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>());
        crate::record::csv_text(std::iter::once(header).chain(rows))
    }

    /// Writes [`Frf::to_csv_string`] to `path`.
    ///
    /// # Errors
    /// I/O errors.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_csv_string())
    }

    /// The bins as [`CsvRow`]s (what [`read_csv`] gives back from the file).
    #[must_use]
    pub fn rows(&self) -> Vec<CsvRow> {
        let polar = |z: Option<nalgebra::Complex<f64>>| {
            z.map_or((f64::NAN, f64::NAN), |z| (z.norm(), z.arg().to_degrees()))
        };
        self.bins
            .iter()
            .map(|b| {
                let (z_pred_mag, z_pred_phase_deg) = polar(b.z_pred);
                let (z_lin_mag, z_lin_phase_deg) = polar(b.z_lin);
                CsvRow {
                    f_hz: b.f_hz,
                    z_mag: b.z.norm(),
                    z_phase_deg: b.z.arg().to_degrees(),
                    z_d_mag: b.z_d.norm(),
                    z_d_phase_deg: b.z_d.arg().to_degrees(),
                    coherence: b.coherence,
                    z_pred_mag,
                    z_pred_phase_deg,
                    z_lin_mag,
                    z_lin_phase_deg,
                    rel_err: b.rel_err,
                }
            })
            .collect()
    }
}

/// Reads `frf.csv` back (for plots), by its column names.
///
/// # Errors
/// I/O errors, a missing column and malformed rows, as text naming the file.
pub fn read_csv(path: &Path) -> Result<Vec<CsvRow>, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let header = rdr
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .clone();
    let col = |name: &str| header.iter().position(|h| h == name);
    let required = REQUIRED
        .iter()
        .map(|n| {
            col(n).ok_or_else(|| format!("{}: not an frf.csv (no column {n})", path.display()))
        })
        .collect::<Result<Vec<usize>, String>>()?;
    let optional: Vec<Option<usize>> = OPTIONAL.iter().map(|n| col(n)).collect();
    rdr.records()
        .map(|rec| {
            let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
            let line = rec.position().map_or(0, csv::Position::line);
            let get = |i: usize| -> Result<f64, String> {
                rec.get(i)
                    .ok_or_else(|| format!("{}:{line}: missing field {}", path.display(), i + 1))?
                    .parse::<f64>()
                    .map_err(|e| format!("{}:{line}: {e}", path.display()))
            };
            let opt = |k: usize| optional[k].map_or(Ok(f64::NAN), get);
            Ok(CsvRow {
                f_hz: get(required[0])?,
                z_mag: get(required[1])?,
                z_phase_deg: get(required[2])?,
                z_d_mag: get(required[3])?,
                z_d_phase_deg: get(required[4])?,
                coherence: get(required[5])?,
                z_pred_mag: opt(0)?,
                z_pred_phase_deg: opt(1)?,
                z_lin_mag: opt(2)?,
                z_lin_phase_deg: opt(3)?,
                rel_err: opt(4)?,
            })
        })
        .collect()
}
