//! Recording of a run, one row per recorded control step: in memory
//! ([`Recording`], allocated once and bounded whatever the duration) and
//! streamed as CSV ([`CsvLog`]) with a header naming every column with its
//! unit, `name[unit]`.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// `[record]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordSettings {
    /// Record at all. Default `true`.
    pub enabled: bool,
    /// Record every `every`-th control step (the first always). Default 1.
    pub every: usize,
    /// Add the column `solve_time[ns]`, the inner loop's wall time, which
    /// differs from run to run. Default `false`: the same scenario gives
    /// the same rows, byte for byte.
    pub solve_times: bool,
}

impl Default for RecordSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            every: 1,
            solve_times: false,
        }
    }
}

impl RecordSettings {
    /// Checks `every >= 1`.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.every == 0 {
            return Err(SimError::invalid("every", "must be at least 1, got 0"));
        }
        Ok(())
    }
}

/// Codes of the `qp_status[code]` column (the inner solve's status).
pub const STATUS_CODES: [(&str, f64); 6] = [
    ("unsolved", 0.0),
    ("optimal", 1.0),
    ("clipped", 2.0),
    ("iteration-limit", 3.0),
    ("infeasible", 4.0),
    ("numerical-failure", 5.0),
];

/// The code of a status.
pub fn status_code(status: aphri_qp::Status) -> f64 {
    use aphri_qp::Status::*;
    match status {
        Unsolved => 0.0,
        Optimal => 1.0,
        Clipped => 2.0,
        IterationLimit => 3.0,
        Infeasible => 4.0,
        NumericalFailure => 5.0,
    }
}

/// The columns of a model with `n_a` joints, `n_p` rotors, their names with
/// units; `solve_time[ns]` last when `solve_times`.
pub fn columns(n_a: usize, n_p: usize, solve_times: bool) -> Vec<String> {
    let mut c = Vec::new();
    let mut push = |name: String| c.push(name);
    push("t[s]".into());
    for a in ["x", "y", "z"] {
        push(format!("p_b_{a}[m]"));
    }
    for a in ["w", "x", "y", "z"] {
        push(format!("quat_b_{a}[1]"));
    }
    for k in 1..=n_a {
        push(format!("q_a_{k}[rad]"));
    }
    for a in ["x", "y", "z"] {
        push(format!("v_b_{a}[m/s]"));
    }
    for a in ["x", "y", "z"] {
        push(format!("omega_b_{a}[rad/s]"));
    }
    for k in 1..=n_a {
        push(format!("dq_a_{k}[rad/s]"));
    }
    // EE poses (position; orientation as a unit quaternion, its sign kept
    // continuous along the run: a rotation vector jumps at an angle of pi,
    // where the bundled EE frame sits) and twists.
    for who in ["ee", "desired", "reference"] {
        for a in ["x", "y", "z"] {
            push(format!("{who}_{a}[m]"));
        }
        for a in ["w", "x", "y", "z"] {
            push(format!("{who}_q{a}[1]"));
        }
        for a in ["x", "y", "z"] {
            push(format!("{who}_v{a}[m/s]"));
        }
        for a in ["x", "y", "z"] {
            push(format!("{who}_w{a}[rad/s]"));
        }
    }
    for a in ["x", "y", "z"] {
        push(format!("e_p{a}[m]"));
    }
    for a in ["x", "y", "z"] {
        push(format!("e_r{a}[rad]"));
    }
    push("sq_error[1]".into());
    push("tilt[deg]".into());
    for who in ["u", "applied"] {
        for k in 1..=n_p {
            push(format!("{who}_{k}[N]"));
        }
        for k in 1..=n_a {
            push(format!("{who}_{}[N m]", n_p + k));
        }
    }
    for k in 1..=n_p {
        push(format!("w_{k}[rev/s]"));
    }
    for k in 1..=n_p + n_a {
        push(format!("sat_{k}[1]"));
    }
    for who in ["w_h", "w_meas"] {
        for a in ["fx", "fy", "fz"] {
            push(format!("{who}_{a}[N]"));
        }
        for a in ["tx", "ty", "tz"] {
            push(format!("{who}_{a}[N m]"));
        }
    }
    push("stiffness[N/m]".into());
    push("signed_distance[m]".into());
    push("injected_power[W]".into());
    push("qp_status[code]".into());
    push("iterations[1]".into());
    push("shortcut[1]".into());
    push("fallback[1]".into());
    if solve_times {
        push("solve_time[ns]".into());
    }
    c
}

/// Rows of `f64` in memory, allocated once: every row offered up to the
/// capacity; past it (a run longer than the capacity), every other row is
/// dropped and only every second row offered from then on is kept, so that
/// the rows span the whole run at a uniform stride with bounded memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    names: Vec<String>,
    data: Vec<f64>,
    capacity: usize,
    /// Rows offered per row kept (1 until the capacity is first reached).
    stride: usize,
    /// Rows offered so far.
    offered: usize,
}

impl Recording {
    /// Room for `rows` rows of the given columns (at least 2).
    pub fn new(names: Vec<String>, rows: usize) -> Self {
        let rows = rows.max(2);
        Self {
            data: Vec::with_capacity(rows * names.len()),
            names,
            capacity: rows,
            stride: 1,
            offered: 0,
        }
    }

    /// Column names with units.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows kept.
    pub fn len(&self) -> usize {
        self.data.len() / self.names.len().max(1)
    }

    /// Whether no row was kept.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The most rows it keeps.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Rows offered per row kept: 1 while every row fits, then 2, 4, ...
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Offers a row (as wide as [`Recording::names`]); returns whether it
    /// was kept. Allocates nothing.
    pub fn push(&mut self, row: &[f64]) -> bool {
        let k = self.offered;
        self.offered += 1;
        if !k.is_multiple_of(self.stride) {
            return false;
        }
        if self.len() == self.capacity {
            self.halve();
            if !k.is_multiple_of(self.stride) {
                return false;
            }
        }
        let w = self.names.len();
        self.data.extend(
            row.iter()
                .copied()
                .chain(std::iter::repeat(f64::NAN))
                .take(w),
        );
        true
    }

    /// Keeps rows 0, 2, 4, ... and doubles the stride.
    fn halve(&mut self) {
        let w = self.names.len();
        let rows = self.len();
        for i in (0..rows).step_by(2) {
            self.data.copy_within(i * w..(i + 1) * w, (i / 2) * w);
        }
        self.data.truncate(rows.div_ceil(2) * w);
        self.stride *= 2;
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.names.len();
        &self.data[i * w..(i + 1) * w]
    }

    /// Index of the column named `name` (with its unit, `"ee_x[m]"`).
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The values of column `name` in row order.
    pub fn column(&self, name: &str) -> Option<impl Iterator<Item = f64> + '_> {
        let c = self.column_index(name)?;
        let w = self.names.len();
        Some(self.data.iter().skip(c).step_by(w).copied())
    }

    /// Writes CSV: the header, then every row kept (as [`CsvLog`] does).
    pub fn write_csv(&self, mut out: impl Write) -> std::io::Result<()> {
        writeln!(out, "{}", self.names.join(","))?;
        for i in 0..self.len() {
            write_row(&mut out, self.row(i), self.names.len())?;
        }
        out.flush()
    }
}

/// Writes one CSV line of `width` numbers (`row`'s; missing ones left
/// empty), each in its shortest round-trip form. Allocates nothing.
///
/// Its own writer, not the `csv` crate's that writes every other CSV of the
/// project: the same dialect (comma, `\n`; a number never needs quoting),
/// but the crate, fed each number formatted into a reused buffer (no
/// allocation either), cost `aphri simulate` of a 30 s hover (30 000 rows
/// of 119 columns) 10 % more user time and 8 % more CPU time (medians of
/// the ratios of 8 interleaved pairs; 0.681 s of user time against 0.616 s).
fn write_row(out: &mut impl Write, row: &[f64], width: usize) -> std::io::Result<()> {
    for k in 0..width {
        if k > 0 {
            out.write_all(b",")?;
        }
        if let Some(v) = row.get(k) {
            write!(out, "{v:?}")?;
        }
    }
    out.write_all(b"\n")
}

/// Size of the buffer between a [`CsvLog`] and its file, bytes.
pub const CSV_BUFFER: usize = 1 << 16;

/// A CSV log written row by row as the run goes, through a buffer of
/// [`CSV_BUFFER`] bytes: bounded memory whatever the run's length. Each
/// number is written in its shortest round-trip form; writing a row
/// allocates nothing. The first write error is kept (and nothing more is
/// written) until [`CsvLog::finish`] returns it.
pub struct CsvLog {
    out: BufWriter<Box<dyn Write + Send>>,
    path: PathBuf,
    width: usize,
    rows: usize,
    error: Option<std::io::Error>,
}

impl std::fmt::Debug for CsvLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvLog")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .field("error", &self.error)
            .finish_non_exhaustive()
    }
}

impl CsvLog {
    /// A log into `out` (named `path` in messages) with the header `names`.
    pub fn new(
        out: Box<dyn Write + Send>,
        path: PathBuf,
        names: &[String],
    ) -> Result<Self, SimError> {
        let mut log = Self {
            out: BufWriter::with_capacity(CSV_BUFFER, out),
            path,
            width: names.len(),
            rows: 0,
            error: None,
        };
        let header = writeln!(log.out, "{}", names.join(","));
        header.map_err(|e| log.io(e))?;
        Ok(log)
    }

    /// A log into the file `path` (created, or truncated).
    pub fn create(path: &Path, names: &[String]) -> Result<Self, SimError> {
        let file = std::fs::File::create(path).map_err(|e| SimError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::new(Box::new(file), path.to_path_buf(), names)
    }

    fn io(&self, e: std::io::Error) -> SimError {
        SimError::Io {
            path: self.path.clone(),
            reason: e.to_string(),
        }
    }

    /// Appends a row (as wide as the header; missing entries are left
    /// empty). Allocates nothing.
    pub fn write_row(&mut self, row: &[f64]) {
        if self.error.is_some() {
            return;
        }
        match write_row(&mut self.out, row, self.width) {
            Ok(()) => self.rows += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The first write error, if any.
    pub fn error(&self) -> Option<SimError> {
        self.error
            .as_ref()
            .map(|e| self.io(std::io::Error::new(e.kind(), e.to_string())))
    }

    /// Flushes the log; returns the rows written, or the first write error.
    pub fn finish(mut self) -> Result<usize, SimError> {
        if let Some(e) = self.error.take() {
            return Err(self.io(e));
        }
        self.out.flush().map_err(|e| self.io(e))?;
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that takes `room` bytes, then fails.
    struct Full {
        room: usize,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.room == 0 {
                return Err(std::io::Error::other("no space left"));
            }
            let n = buf.len().min(self.room);
            self.room -= n;
            Ok(n)
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_log_keeps_its_first_write_error_and_names_its_file() {
        let names = vec!["t[s]".to_owned(), "x[m]".to_owned()];
        let mut log = CsvLog::new(Box::new(Full { room: 100 }), "log.csv".into(), &names).unwrap();
        // More than the buffer: the writer fails while the rows go out.
        for k in 0..CSV_BUFFER {
            log.write_row(&[k as f64, 0.5]);
        }
        let e = log.error().expect("the error is kept").to_string();
        assert!(e.starts_with("log.csv: no space left"), "{e}");
        assert!(log.rows() < CSV_BUFFER);
        let e = log.finish().unwrap_err().to_string();
        assert!(e.contains("log.csv") && e.contains("no space left"), "{e}");
    }

    #[test]
    fn a_recording_past_its_capacity_keeps_a_uniform_subset() {
        let mut rec = Recording::new(vec!["k[1]".to_owned()], 4);
        for k in 0..13 {
            rec.push(&[k as f64]);
        }
        let kept: Vec<f64> = rec.column("k[1]").unwrap().collect();
        assert_eq!(kept, [0.0, 4.0, 8.0, 12.0]);
        assert_eq!((rec.stride(), rec.capacity()), (4, 4));
    }
}
