//! What a run records and how it is kept: the [`Trace`] in memory ([`trace`]), written
//! as the time-series CSV of the run (this module: the column [`header`], the whole-trace
//! [`write_csv`] and the streaming [`TraceWriter`] the loop appends to every tick) and
//! read back into a [`Trace`] ([`read`]).
//!
//! The CSV has one row per control tick, SI units in every column name, base frame
//! unless the column says `sensor`.

use std::io::Write;
use std::path::Path;

pub mod read;
pub mod sink;
pub mod trace;

pub use read::{
    derivative, push_row, read_csv, read_csv_file, read_csv_file_decimated, TraceCsvError,
};
pub use sink::{SinkTo, TraceSink, TraceSinkMaker};
pub use trace::{JointSeries, Trace};

const AXES: [&str; 3] = ["x", "y", "z"];
const WRENCH: [&str; 6] = ["fx_n", "fy_n", "fz_n", "mx_nm", "my_nm", "mz_nm"];

/// The column names, in order.
#[must_use]
pub fn header(n_joints: usize) -> Vec<String> {
    let mut h = vec!["t_s".to_string()];
    for (prefix, unit) in [
        ("p", "m"),
        ("p_d", "m"),
        ("p_r", "m"),
        ("v", "m_s"),
        ("v_d", "m_s"),
        ("rot_err", "rad"),
    ] {
        h.extend(AXES.iter().map(|a| format!("{prefix}_{a}_{unit}")));
    }
    for prefix in [
        "f_int_true",
        "f_int_meas",
        "ft_sensor_true",
        "ft_sensor_meas",
    ] {
        h.extend(WRENCH.iter().map(|w| format!("{prefix}_{w}")));
    }
    h.extend(
        [
            "contact_normal_n",
            "f_des_n",
            "dish_force_n",
            "dish_disp_m",
            "planned_contact",
        ]
        .map(String::from),
    );
    h.extend((1..=n_joints).map(|i| format!("q{i}_rad")));
    h.extend((1..=n_joints).map(|i| format!("tau{i}_nm")));
    h
}

/// CSV text of `rows` (RFC 4180 quoting, `\n` line ends), each row a record of
/// fields; the text the outputs' small tables (`metrics.csv`, `frf.csv`, a
/// sweep's summary rows) are made of.
#[must_use]
pub fn csv_text<R, F>(rows: impl IntoIterator<Item = R>) -> String
where
    R: IntoIterator<Item = F>,
    F: AsRef<str>,
{
    let mut w = csv::WriterBuilder::new()
        .flexible(true)
        .from_writer(Vec::new());
    for row in rows {
        for f in row {
            w.write_field(f.as_ref())
                .expect("writing to memory cannot fail");
        }
        w.write_record(None::<&[u8]>)
            .expect("writing to memory cannot fail");
    }
    let bytes = w.into_inner().expect("writing to memory cannot fail");
    String::from_utf8(bytes).expect("the fields are UTF-8")
}

/// One CSV line of `fields` with its newline, as [`csv_text`] writes it.
#[must_use]
pub fn csv_line<F: AsRef<str>>(fields: impl IntoIterator<Item = F>) -> String {
    csv_text([fields])
}

/// Writes the trace as CSV.
///
/// # Errors
/// Any I/O error.
pub fn write_csv(trace: &Trace, out: impl Write) -> csv::Result<()> {
    let n_joints = trace.q_rad.joints();
    let mut w = csv::Writer::from_writer(out);
    w.write_record(header(n_joints))?;
    let mut cells = Cells::default();
    for k in 0..trace.len() {
        write_row(&mut w, &mut cells, trace, k)?;
    }
    w.flush()?;
    Ok(())
}

/// Numbers written as CSV fields, each formatted into one reused buffer: a
/// row costs no allocation (the trace is written once per control tick).
#[derive(Debug, Default)]
pub(crate) struct Cells {
    buf: Vec<u8>,
}

impl Cells {
    /// Writes `args` (e.g. `format_args!("{x:.6e}")`) as the next field of `w`'s record.
    pub(crate) fn put<W: Write>(
        &mut self,
        w: &mut csv::Writer<W>,
        args: std::fmt::Arguments<'_>,
    ) -> csv::Result<()> {
        self.buf.clear();
        self.buf.write_fmt(args)?;
        w.write_field(&self.buf)
    }

    /// Ends `w`'s record.
    pub(crate) fn end<W: Write>(w: &mut csv::Writer<W>) -> csv::Result<()> {
        w.write_record(None::<&[u8]>)
    }
}

/// Sample `k`'s motion vectors in the order of [`header`]: tool position,
/// desired and reference position (m), velocity and desired velocity (m/s),
/// rotation error (rad), base frame.
fn motion(trace: &Trace, k: usize) -> [&nalgebra::Vector3<f64>; 6] {
    [
        &trace.p_m[k],
        &trace.p_d_m[k],
        &trace.p_r_m[k],
        &trace.v_m_s[k],
        &trace.v_d_m_s[k],
        &trace.rot_err_rad[k],
    ]
}

/// Sample `k`'s wrenches in the order of [`header`]: F_int true and
/// measured (base frame), the sensor's true and measured reading (sensor
/// frame); N and N·m.
fn wrenches(trace: &Trace, k: usize) -> [&nalgebra::Vector6<f64>; 4] {
    [
        &trace.f_int_true[k],
        &trace.f_int_meas[k],
        &trace.ft_true[k],
        &trace.ft_meas[k],
    ]
}

/// Sample `k`'s normal force, desired normal force (N), dish force (N) and
/// dish displacement (m).
fn forces(trace: &Trace, k: usize) -> [f64; 4] {
    [
        trace.contact_normal_n[k],
        trace.f_des_n[k],
        trace.dish_force_n[k],
        trace.dish_disp_m[k],
    ]
}

/// Writes sample `k` of a trace as one CSV record.
fn write_row<W: Write>(
    w: &mut csv::Writer<W>,
    cells: &mut Cells,
    trace: &Trace,
    k: usize,
) -> csv::Result<()> {
    cells.put(w, format_args!("{:.6}", trace.t_s[k]))?;
    for v in motion(trace, k) {
        for x in v.iter() {
            cells.put(w, format_args!("{x:.9e}"))?;
        }
    }
    for v in wrenches(trace, k) {
        for x in v.iter() {
            cells.put(w, format_args!("{x:.6e}"))?;
        }
    }
    for x in forces(trace, k) {
        cells.put(w, format_args!("{x:.6e}"))?;
    }
    cells.put(w, format_args!("{}", u8::from(trace.planned_contact[k])))?;
    for x in &trace.q_rad[k] {
        cells.put(w, format_args!("{x:.9e}"))?;
    }
    for x in &trace.tau_nm[k] {
        cells.put(w, format_args!("{x:.6e}"))?;
    }
    Cells::end(w)
}

/// Sample `k` of a trace as the numbers of its CSV row, in the order of
/// [`header`], at full precision (`planned_contact` as 0 or 1), into `out`
/// (cleared first): what another format writes, unrounded.
pub fn row_values(trace: &Trace, k: usize, out: &mut Vec<f64>) {
    out.clear();
    out.push(trace.t_s[k]);
    for v in motion(trace, k) {
        out.extend(v.iter());
    }
    for v in wrenches(trace, k) {
        out.extend(v.iter());
    }
    out.extend(forces(trace, k));
    out.push(f64::from(u8::from(trace.planned_contact[k])));
    out.extend(&trace.q_rad[k]);
    out.extend(&trace.tau_nm[k]);
}

/// A trace CSV written row by row while the run goes, through a buffered
/// writer into `<name>.partial` beside the destination, renamed to the
/// destination by [`TraceWriter::finish`]: a run that dies leaves the rows it
/// had written in the partial file and never a truncated `trace.csv`.
pub struct TraceWriter {
    w: csv::Writer<std::io::BufWriter<std::fs::File>>,
    tmp: std::path::PathBuf,
    dest: std::path::PathBuf,
    cells: Cells,
    header_written: bool,
}

impl TraceWriter {
    /// Opens the partial file for `dest`.
    ///
    /// # Errors
    /// The file cannot be created (the caller adds the path).
    pub fn create(dest: &Path) -> std::io::Result<Self> {
        let mut name = dest.file_name().unwrap_or_default().to_os_string();
        name.push(".partial");
        let tmp = dest.with_file_name(name);
        let f = std::fs::File::create(&tmp)?;
        Ok(TraceWriter {
            w: csv::Writer::from_writer(std::io::BufWriter::with_capacity(1 << 16, f)),
            tmp,
            dest: dest.to_path_buf(),
            cells: Cells::default(),
            header_written: false,
        })
    }

    /// Appends sample `k` of the trace (the header first, with the number of
    /// joints of that sample).
    ///
    /// # Errors
    /// Any I/O error.
    pub fn push(&mut self, trace: &Trace, k: usize) -> csv::Result<()> {
        if !self.header_written {
            self.w.write_record(header(trace.q_rad.joints()))?;
            self.header_written = true;
        }
        write_row(&mut self.w, &mut self.cells, trace, k)
    }

    /// Flushes and renames the partial file to its destination.
    ///
    /// # Errors
    /// Any I/O error.
    pub fn finish(mut self) -> csv::Result<()> {
        if !self.header_written {
            self.w.write_record(header(0))?;
        }
        self.w.flush()?;
        std::fs::rename(&self.tmp, &self.dest)?;
        Ok(())
    }

    /// Where the rows go until [`TraceWriter::finish`].
    #[must_use]
    pub fn partial_path(&self) -> &Path {
        &self.tmp
    }
}

/// Writes the trace as CSV to a file.
///
/// # Errors
/// Any I/O error, naming nothing: the caller adds the path.
pub fn write_csv_file(trace: &Trace, path: &Path) -> csv::Result<()> {
    let f = std::fs::File::create(path)?;
    write_csv(trace, std::io::BufWriter::new(f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_lines_quote_only_what_needs_it() {
        // the quoting the summaries were written with before the csv crate wrote them
        assert_eq!(csv_line(["run_00001", "1", "ok", ""]), "run_00001,1,ok,\n");
        assert_eq!(
            csv_line(["a,b", "say \"hi\"", "two\nlines", "1e-7"]),
            "\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\",1e-7\n"
        );
        assert_eq!(csv_text([["x", "y"], ["1", "2"]]), "x,y\n1,2\n");
    }

    #[test]
    fn a_streamed_trace_is_the_written_one() {
        let mut tr = Trace::default();
        for k in 0..3 {
            let x = k as f64 * 0.1 + 1e-10;
            tr.t_s.push(k as f64 * 1e-3);
            for v in [
                &mut tr.p_m,
                &mut tr.p_d_m,
                &mut tr.p_r_m,
                &mut tr.v_m_s,
                &mut tr.v_d_m_s,
                &mut tr.rot_err_rad,
            ] {
                v.push(nalgebra::Vector3::repeat(x));
            }
            for v in [
                &mut tr.f_int_true,
                &mut tr.f_int_meas,
                &mut tr.ft_true,
                &mut tr.ft_meas,
            ] {
                v.push(nalgebra::Vector6::repeat(-x));
            }
            tr.a_d_m_s2.push(nalgebra::Vector3::zeros());
            tr.contact_normal_n.push(x);
            tr.f_des_n.push(f64::NAN);
            tr.dish_force_n.push(0.0);
            tr.dish_disp_m.push(x);
            tr.planned_contact.push(k == 1);
            tr.q_rad.push(&[x; 2]);
            tr.tau_nm.push(&[-x; 2]);
        }
        let mut whole = Vec::new();
        write_csv(&tr, &mut whole).unwrap();
        let text = String::from_utf8(whole).unwrap();
        let row: Vec<&str> = text.lines().nth(2).unwrap().split(',').collect();
        assert_eq!(row.len(), header(2).len());
        assert_eq!(row[0], "0.001000");
        assert_eq!(row[1], "1.000000001e-1");
        assert_eq!(row[19], "-1.000000e-1");
        assert_eq!(row[44], "NaN");
        assert_eq!(row[47], "1");

        let dest = std::env::temp_dir().join(format!("implab-record-{}.csv", std::process::id()));
        let mut w = TraceWriter::create(&dest).unwrap();
        for k in 0..tr.len() {
            w.push(&tr, k).unwrap();
        }
        w.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), text);
        std::fs::remove_file(dest).unwrap();
    }
}
