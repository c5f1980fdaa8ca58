//! Reading the time-series CSV of a run back into a [`Trace`]: the inverse of
//! [`crate::record::write_csv`].
//!
//! Columns are found by the names of [`crate::record::header`], in any order (extra
//! columns are ignored); the number of joints is the number of `q{i}_rad` columns. The
//! values come back to the precision they were printed with (9 significant digits for
//! positions, velocities and joint angles, 7 for wrenches, forces and torques, 1 µs for
//! time). `NaN`, `inf` and `-inf` read as such; an empty cell reads as NaN.
//!
//! The CSV does not hold the accelerations: [`Trace::a_d_m_s2`] and [`Trace::a_m_s2`] are
//! rebuilt as [`derivative`]s of the recorded velocities, so every field of the trace has
//! one entry per row.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use nalgebra::{Vector3, Vector6};

use super::{header, Trace};

/// Why a trace CSV could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceCsvError {
    /// The file could not be opened.
    #[error("cannot open {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The CSV itself is malformed (unequal row lengths, bad UTF-8, I/O error).
    #[error("{path}: {source}")]
    Csv {
        /// The file, or `<reader>` when reading from a stream.
        path: PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
    /// A column of [`crate::record::header`] is missing.
    #[error("{path}: no column `{column}`")]
    MissingColumn {
        /// The file, or `<reader>`.
        path: PathBuf,
        /// The missing column.
        column: String,
    },
    /// A cell is not a number (or, for `planned_contact`, not 0 or 1).
    #[error("{path}: line {line}, column `{column}`: cannot read `{value}`")]
    BadValue {
        /// The file, or `<reader>`.
        path: PathBuf,
        /// 1-based line number in the file (the header is line 1).
        line: u64,
        /// The column.
        column: String,
        /// The cell text.
        value: String,
    },
}

/// Reads a trace CSV file written by [`crate::record::write_csv_file`].
///
/// # Errors
/// [`TraceCsvError`] naming the file, and the line and column of a bad cell.
pub fn read_csv_file(path: &Path) -> Result<Trace, TraceCsvError> {
    let f = std::fs::File::open(path).map_err(|source| TraceCsvError::Open {
        path: path.to_owned(),
        source,
    })?;
    read_from(std::io::BufReader::new(f), path)
}

/// Reads a trace CSV file keeping every `stride`-th row (the first, then one in
/// `stride`; at most about `max_rows` rows), for plots of a long run in
/// bounded memory. Returns the trace and the stride (1: every row).
///
/// # Errors
/// As [`read_csv_file`].
pub fn read_csv_file_decimated(
    path: &Path,
    max_rows: usize,
) -> Result<(Trace, usize), TraceCsvError> {
    let open = || {
        std::fs::File::open(path).map_err(|source| TraceCsvError::Open {
            path: path.to_owned(),
            source,
        })
    };
    // one pass to count the rows (each ends with a newline), one to read
    let mut rows = 0usize;
    let mut r = std::io::BufReader::with_capacity(1 << 16, open()?);
    loop {
        let buf = std::io::BufRead::fill_buf(&mut r).map_err(|source| TraceCsvError::Open {
            path: path.to_owned(),
            source,
        })?;
        if buf.is_empty() {
            break;
        }
        rows += buf.iter().filter(|&&b| b == b'\n').count();
        let k = buf.len();
        std::io::BufRead::consume(&mut r, k);
    }
    let stride = rows.saturating_sub(1).div_ceil(max_rows.max(1)).max(1);
    let tr = read_every(std::io::BufReader::new(open()?), path, stride)?;
    Ok((tr, stride))
}

/// Reads a trace CSV written by [`crate::record::write_csv`] from a stream.
///
/// # Errors
/// [`TraceCsvError`] (with the path `<reader>`).
pub fn read_csv(input: impl Read) -> Result<Trace, TraceCsvError> {
    read_from(input, Path::new("<reader>"))
}

/// Parses one cell as `f64`: Rust's float syntax (which takes `NaN`, `inf`, `-inf`), an
/// empty cell as NaN.
fn parse_f64(s: &str) -> Option<f64> {
    let s = s.trim();
    if s.is_empty() {
        return Some(f64::NAN);
    }
    s.parse().ok()
}

fn read_from(input: impl Read, path: &Path) -> Result<Trace, TraceCsvError> {
    read_every(input, path, 1)
}

fn read_every(input: impl Read, path: &Path, stride: usize) -> Result<Trace, TraceCsvError> {
    let csv_err = |source| TraceCsvError::Csv {
        path: path.to_owned(),
        source,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(input);
    let names: Vec<String> = rdr
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(str::to_owned)
        .collect();
    let by_name: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let n_joints = (1..)
        .take_while(|i| by_name.contains_key(format!("q{i}_rad").as_str()))
        .count();
    // Column index of every name of the header, in the header's order.
    let want = header(n_joints);
    let idx: Vec<usize> = want
        .iter()
        .map(|c| {
            by_name
                .get(c.as_str())
                .copied()
                .ok_or_else(|| TraceCsvError::MissingColumn {
                    path: path.to_owned(),
                    column: c.clone(),
                })
        })
        .collect::<Result<_, _>>()?;

    let mut tr = Trace::default();
    let mut vals = vec![0.0; want.len()];
    let pc = want
        .iter()
        .position(|c| c == "planned_contact")
        .expect("record::header has planned_contact");
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(csv_err)?;
        if row % stride != 0 {
            continue;
        }
        let line = rec.position().map_or(0, |p| p.line());
        for (k, &i) in idx.iter().enumerate() {
            let cell = rec.get(i).unwrap_or("");
            let bad = || TraceCsvError::BadValue {
                path: path.to_owned(),
                line,
                column: want[k].clone(),
                value: cell.to_owned(),
            };
            vals[k] = if k == pc {
                match cell {
                    "0" | "false" => 0.0,
                    "1" | "true" => 1.0,
                    _ => return Err(bad()),
                }
            } else {
                parse_f64(cell).ok_or_else(bad)?
            };
        }
        push_row(&mut tr, &vals, n_joints);
    }
    tr.a_d_m_s2 = derivative(&tr.t_s, &tr.v_d_m_s);
    tr.a_m_s2 = derivative(&tr.t_s, &tr.v_m_s);
    Ok(tr)
}

/// Appends one row, `v` in the order of [`crate::record::header`]
/// (`planned_contact` nonzero for true): the inverse of
/// [`crate::record::row_values`]. The accelerations are left to the caller
/// ([`derivative`] of the velocities once every row is in).
pub fn push_row(tr: &mut Trace, v: &[f64], n_joints: usize) {
    let v3 = |k: usize| Vector3::new(v[k], v[k + 1], v[k + 2]);
    let v6 = |k: usize| Vector6::from_column_slice(&v[k..k + 6]);
    tr.t_s.push(v[0]);
    tr.p_m.push(v3(1));
    tr.p_d_m.push(v3(4));
    tr.p_r_m.push(v3(7));
    tr.v_m_s.push(v3(10));
    tr.v_d_m_s.push(v3(13));
    tr.rot_err_rad.push(v3(16));
    tr.f_int_true.push(v6(19));
    tr.f_int_meas.push(v6(25));
    tr.ft_true.push(v6(31));
    tr.ft_meas.push(v6(37));
    tr.contact_normal_n.push(v[43]);
    tr.f_des_n.push(v[44]);
    tr.dish_force_n.push(v[45]);
    tr.dish_disp_m.push(v[46]);
    tr.planned_contact.push(v[47] != 0.0);
    tr.q_rad.push(&v[48..48 + n_joints]);
    tr.tau_nm.push(&v[48 + n_joints..48 + 2 * n_joints]);
}

/// Time derivative of a sampled vector signal: central differences over the two
/// neighbours (one-sided at the ends, zero for fewer than two samples), with the actual
/// sample times, so an uneven step is fine. A step of zero or a non-finite time gives NaN.
#[must_use]
pub fn derivative(t: &[f64], v: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let n = v.len().min(t.len());
    let diff = |a: usize, b: usize| {
        let dt = t[b] - t[a];
        if dt.is_finite() && dt != 0.0 {
            (v[b] - v[a]) / dt
        } else {
            Vector3::repeat(f64::NAN)
        }
    };
    (0..n)
        .map(|k| match k {
            _ if n < 2 => Vector3::zeros(),
            0 => diff(0, 1),
            k if k == n - 1 => diff(k - 1, k),
            k => diff(k - 1, k + 1),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::write_csv;
    use super::*;

    /// A short trace with distinct values in every field, some non-finite.
    fn synthetic(n: usize, n_joints: usize) -> Trace {
        let mut tr = Trace::default();
        for i in 0..n {
            let t = i as f64 * 1e-3;
            let s = |k: f64| (k * t + 0.1 * k).sin() * 10f64.powi((k as i32 % 7) - 4);
            let v3 = |k: f64| Vector3::new(s(k), s(k + 1.0), s(k + 2.0));
            let v6 = |k: f64| Vector6::from_fn(|r, _| s(k + r as f64) * 100.0);
            tr.t_s.push(t);
            tr.p_m.push(v3(1.0));
            tr.p_d_m.push(v3(4.0));
            tr.p_r_m.push(v3(7.0));
            tr.v_m_s.push(v3(10.0));
            tr.v_d_m_s.push(v3(13.0));
            tr.a_d_m_s2.push(Vector3::zeros());
            tr.a_m_s2.push(Vector3::zeros());
            tr.rot_err_rad.push(v3(16.0));
            tr.f_int_true.push(v6(19.0));
            tr.f_int_meas.push(v6(25.0));
            tr.ft_true.push(v6(31.0));
            tr.ft_meas.push(v6(37.0));
            tr.contact_normal_n.push(s(43.0).abs() * 50.0);
            tr.f_des_n.push(if i % 3 == 0 { f64::NAN } else { 10.0 });
            tr.dish_force_n.push(s(45.0));
            tr.dish_disp_m.push(s(46.0) * 1e-3);
            tr.planned_contact.push(i % 2 == 0);
            let q: Vec<f64> = (0..n_joints).map(|j| s(50.0 + j as f64)).collect();
            tr.q_rad.push(&q);
            let tau: Vec<f64> = (0..n_joints).map(|j| -s(60.0 + j as f64) * 30.0).collect();
            tr.tau_nm.push(&tau);
        }
        tr.ft_meas[2][2] = f64::INFINITY;
        tr.f_int_meas[3][0] = f64::NEG_INFINITY;
        tr
    }

    /// Equal to within the relative precision of the printed digits (NaN equals NaN).
    fn same(a: f64, b: f64, rel: f64, what: &str) {
        if a.is_nan() || b.is_nan() {
            assert!(a.is_nan() && b.is_nan(), "{what}: {a} vs {b}");
        } else if a.is_infinite() || b.is_infinite() {
            assert_eq!(a, b, "{what}");
        } else {
            assert!(
                (a - b).abs() <= rel * a.abs().max(1e-300),
                "{what}: {a} vs {b}"
            );
        }
    }

    fn check_v3(a: &[Vector3<f64>], b: &[Vector3<f64>], rel: f64, what: &str) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (x, y) in a.iter().zip(b) {
            for k in 0..3 {
                same(x[k], y[k], rel, what);
            }
        }
    }

    fn check_v6(a: &[Vector6<f64>], b: &[Vector6<f64>], rel: f64, what: &str) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (x, y) in a.iter().zip(b) {
            for k in 0..6 {
                same(x[k], y[k], rel, what);
            }
        }
    }

    #[test]
    fn round_trip_to_printed_precision() {
        let tr = synthetic(200, 6);
        let mut buf = Vec::new();
        write_csv(&tr, &mut buf).unwrap();
        let back = read_csv(buf.as_slice()).unwrap();
        assert_eq!(back.len(), tr.len());
        // {:.9e}: 10 significant digits; {:.6e}: 7.
        let (p9, p6) = (1e-9, 1e-6);
        for (a, b) in tr.t_s.iter().zip(&back.t_s) {
            assert!((a - b).abs() <= 5e-7, "t {a} vs {b}");
        }
        check_v3(&tr.p_m, &back.p_m, p9, "p");
        check_v3(&tr.p_d_m, &back.p_d_m, p9, "p_d");
        check_v3(&tr.p_r_m, &back.p_r_m, p9, "p_r");
        check_v3(&tr.v_m_s, &back.v_m_s, p9, "v");
        check_v3(&tr.v_d_m_s, &back.v_d_m_s, p9, "v_d");
        check_v3(&tr.rot_err_rad, &back.rot_err_rad, p9, "rot_err");
        check_v6(&tr.f_int_true, &back.f_int_true, p6, "f_int_true");
        check_v6(&tr.f_int_meas, &back.f_int_meas, p6, "f_int_meas");
        check_v6(&tr.ft_true, &back.ft_true, p6, "ft_true");
        check_v6(&tr.ft_meas, &back.ft_meas, p6, "ft_meas");
        for (name, a, b) in [
            ("contact", &tr.contact_normal_n, &back.contact_normal_n),
            ("f_des", &tr.f_des_n, &back.f_des_n),
            ("dish_force", &tr.dish_force_n, &back.dish_force_n),
            ("dish_disp", &tr.dish_disp_m, &back.dish_disp_m),
        ] {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(b.iter()) {
                same(*x, *y, p6, name);
            }
        }
        assert_eq!(tr.planned_contact, back.planned_contact);
        for (a, b) in tr.q_rad.iter().zip(back.q_rad.iter()) {
            assert_eq!(a.len(), 6);
            assert_eq!(b.len(), 6);
            a.iter().zip(b).for_each(|(x, y)| same(*x, *y, p9, "q"));
        }
        for (a, b) in tr.tau_nm.iter().zip(back.tau_nm.iter()) {
            assert_eq!(b.len(), 6);
            a.iter().zip(b).for_each(|(x, y)| same(*x, *y, p6, "tau"));
        }
        // The accelerations are rebuilt from the velocities, one per row.
        assert_eq!(back.a_m_s2.len(), back.len());
        assert_eq!(back.a_d_m_s2.len(), back.len());
        let want = (back.v_m_s[6] - back.v_m_s[4]) / (back.t_s[6] - back.t_s[4]);
        assert!((back.a_m_s2[5] - want).norm() <= 1e-9 * want.norm().max(1.0));
        // Writing the read-back trace again gives the same text.
        let mut again = Vec::new();
        write_csv(&back, &mut again).unwrap();
        assert_eq!(
            String::from_utf8(buf).unwrap(),
            String::from_utf8(again).unwrap()
        );
    }

    #[test]
    fn round_trip_without_joints_and_empty() {
        let tr = synthetic(5, 0);
        let mut buf = Vec::new();
        write_csv(&tr, &mut buf).unwrap();
        let back = read_csv(buf.as_slice()).unwrap();
        assert_eq!(back.len(), 5);
        assert!(back.q_rad.iter().all(<[f64]>::is_empty));
        let mut buf = Vec::new();
        write_csv(&Trace::default(), &mut buf).unwrap();
        let back = read_csv(buf.as_slice()).unwrap();
        assert!(back.is_empty());
    }

    #[test]
    fn file_round_trip_and_errors() {
        let dir = std::env::temp_dir().join(format!("implab-trace-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("trace.csv");
        crate::record::write_csv_file(&synthetic(20, 6), &p).unwrap();
        assert_eq!(read_csv_file(&p).unwrap().len(), 20);

        let text = std::fs::read_to_string(&p).unwrap();
        // A bad number names its line and column.
        let bad = text.replacen("\n0.001000,", "\noops,", 1);
        let e = read_csv(bad.as_bytes()).unwrap_err();
        assert!(
            matches!(&e, TraceCsvError::BadValue { line: 3, column, value, .. }
                if column == "t_s" && value == "oops"),
            "{e}"
        );
        // A missing column is named.
        let cut = text.replacen("f_des_n", "f_desired", 1);
        let e = read_csv(cut.as_bytes()).unwrap_err();
        assert!(
            matches!(&e, TraceCsvError::MissingColumn { column, .. } if column == "f_des_n"),
            "{e}"
        );
        let e = read_csv_file(&dir.join("none.csv")).unwrap_err();
        assert!(matches!(e, TraceCsvError::Open { .. }), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn derivative_of_a_ramp() {
        let t = [0.0, 0.1, 0.3, 0.6];
        let v: Vec<Vector3<f64>> = t.iter().map(|&t| Vector3::new(2.0 * t, -t, 0.0)).collect();
        for a in derivative(&t, &v) {
            assert!((a - Vector3::new(2.0, -1.0, 0.0)).norm() < 1e-12);
        }
        assert_eq!(derivative(&t[..1], &v[..1]), vec![Vector3::zeros()]);
        assert!(derivative(&[0.0, 0.0], &v[..2])[0].x.is_nan());
    }
}
