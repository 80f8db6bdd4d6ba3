//! Recording of a run, one row per recorded control step: in memory
//! (allocated once, for experiments) and as CSV with a header naming every
//! column with its unit, `name[unit]`.

use std::io::Write;
use std::path::Path;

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
}

impl Default for RecordSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            every: 1,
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

/// The columns of a model with `n_a` joints, `n_p` rotors: their names with units.
pub fn columns(n_a: usize, n_p: usize) -> Vec<String> {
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
    push("solve_time[ns]".into());
    c
}

/// Rows of `f64`, allocated once for the whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    names: Vec<String>,
    data: Vec<f64>,
    capacity: usize,
}

impl Recording {
    /// Room for `rows` rows of the given columns.
    pub fn new(names: Vec<String>, rows: usize) -> Self {
        Self {
            data: Vec::with_capacity(rows * names.len()),
            names,
            capacity: rows,
        }
    }

    /// Column names with units.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows recorded.
    pub fn len(&self) -> usize {
        self.data.len() / self.names.len().max(1)
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Appends a row filled by `fill` (which must write every entry of the
    /// slice it gets). Returns false, recording nothing, when the rows
    /// allocated at construction are used up (never in a run sized for its
    /// duration).
    pub fn push_with(&mut self, fill: impl FnOnce(&mut [f64])) -> bool {
        if self.len() >= self.capacity {
            return false;
        }
        let start = self.data.len();
        self.data.resize(start + self.names.len(), f64::NAN);
        fill(&mut self.data[start..]);
        true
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

    /// Writes CSV: the header, then every row (shortest round-trip
    /// representation of each number).
    pub fn write_csv(&self, mut out: impl Write) -> std::io::Result<()> {
        writeln!(out, "{}", self.names.join(","))?;
        let mut line = String::new();
        for i in 0..self.len() {
            line.clear();
            for (k, v) in self.row(i).iter().enumerate() {
                if k > 0 {
                    line.push(',');
                }
                line.push_str(&format!("{v:?}"));
            }
            writeln!(out, "{line}")?;
        }
        Ok(())
    }

    /// Writes CSV to a file.
    pub fn write_csv_file(&self, path: &Path) -> Result<(), SimError> {
        let io = |e: std::io::Error| SimError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(file);
        self.write_csv(&mut w).map_err(io)?;
        w.flush().map_err(io)
    }
}
