//! Replay of a recorded wrench from a CSV file.
//!
//! The file: CSV (read by the `csv` crate: fields may be quoted), an
//! optional header line `t,fx,fy,fz,tx,ty,tz` (spaces around the commas
//! allowed), then one row of 7 finite numbers per sample, `t` (s) strictly
//! increasing, force (N) and torque (N m) in the world frame; at least one
//! row. Parsing is strict: a blank line, a wrong column count, a field that
//! is not a number or not finite, or a time that does not increase is an
//! error naming its line.
//!
//! Between samples the wrench is interpolated linearly; before the first
//! and after the last sample it is zero. Lookups move a cursor from the
//! previous one, O(1) amortized when `t` moves forward in small steps.

use std::path::{Path, PathBuf};

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

use super::{BuildContext, EeState, HumanInput, finite_number};
use crate::error::SimError;

/// The header line's column names.
pub const HEADER: [&str; 7] = ["t", "fx", "fy", "fz", "tx", "ty", "tz"];

/// `kind = "replay"`.
///
/// ```toml
/// kind = "replay"
/// file = "push.csv"    # relative to the scenario file's directory
/// scale = 1.0          # default 1
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplaySettings {
    /// The CSV file, relative to the scenario file's directory (or absolute).
    pub file: PathBuf,
    /// Factor on every wrench of the file (finite). Default 1.
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

impl ReplaySettings {
    /// Checks the values that do not need the file.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.file.as_os_str().is_empty() {
            return Err(SimError::invalid("file", "must not be empty"));
        }
        finite_number("scale", self.scale)
    }
}

/// A loaded recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    times: Vec<f64>,
    wrenches: Vec<Vector6<f64>>,
    /// Index of the sample that starts the last segment looked up.
    cursor: usize,
}

impl Replay {
    /// Validates the settings and reads `ctx.base_dir / file`.
    pub fn new(settings: &ReplaySettings, ctx: &BuildContext) -> Result<Self, SimError> {
        settings.validate()?;
        Self::from_file(&ctx.base_dir.join(&settings.file), settings.scale)
    }

    /// Reads and parses a CSV file; a missing or unreadable file is
    /// [`SimError::Io`].
    pub fn from_file(path: &Path, scale: f64) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::parse(&text, path, scale)
    }

    /// Parses CSV text; `path` names the file in errors
    /// ([`SimError::Csv`] with the 1-based line).
    pub fn parse(text: &str, path: &Path, scale: f64) -> Result<Self, SimError> {
        let error = |line: usize, reason: String| SimError::Csv {
            path: path.to_path_buf(),
            line,
            reason,
        };
        if !scale.is_finite() {
            return Err(SimError::invalid(
                "scale",
                format!("must be finite, got {scale}"),
            ));
        }
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        // The `csv` crate skips blank lines: find the first one here.
        let blank = text
            .lines()
            .position(|l| l.trim().is_empty())
            .map(|i| i + 1);
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let mut times = Vec::new();
        let mut wrenches = Vec::new();
        let mut last_line = 0;
        let mut record = csv::StringRecord::new();
        loop {
            let more = reader.read_record(&mut record).map_err(|e| {
                let line = e.position().map_or(last_line + 1, |p| p.line() as usize);
                error(line, e.to_string())
            })?;
            if !more {
                break;
            }
            let number = record
                .position()
                .map_or(last_line + 1, |p| p.line() as usize);
            if let Some(b) = blank.filter(|&b| b < number) {
                return Err(error(b, "empty line".into()));
            }
            last_line = number;
            let fields: Vec<&str> = record.iter().collect();
            if number == 1 && fields == HEADER {
                continue;
            }
            if fields.len() != HEADER.len() {
                return Err(error(
                    number,
                    format!(
                        "expected 7 columns (t,fx,fy,fz,tx,ty,tz), found {}",
                        fields.len()
                    ),
                ));
            }
            let mut row = [0.0; 7];
            for (j, (field, value)) in fields.iter().zip(&mut row).enumerate() {
                *value = field.parse::<f64>().map_err(|_| {
                    let hint = if number == 1 {
                        "; a header must be exactly `t,fx,fy,fz,tx,ty,tz`"
                    } else {
                        ""
                    };
                    error(
                        number,
                        format!(
                            "column {} (`{}`): `{field}` is not a number{hint}",
                            j + 1,
                            HEADER[j]
                        ),
                    )
                })?;
                if !value.is_finite() {
                    return Err(error(
                        number,
                        format!(
                            "column {} (`{}`): `{field}` is not finite",
                            j + 1,
                            HEADER[j]
                        ),
                    ));
                }
            }
            if let Some(&previous) = times.last()
                && row[0] <= previous
            {
                return Err(error(
                    number,
                    format!(
                        "t = {} does not increase (previous row: t = {previous})",
                        row[0]
                    ),
                ));
            }
            times.push(row[0]);
            wrenches.push(Vector6::from_column_slice(&row[1..]) * scale);
        }
        if let Some(b) = blank {
            return Err(error(b, "empty line".into()));
        }
        if times.is_empty() {
            return Err(error(
                last_line + 1,
                "no data rows: at least one row t,fx,fy,fz,tx,ty,tz is needed".into(),
            ));
        }
        Ok(Self {
            times,
            wrenches,
            cursor: 0,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Always false: a recording has at least one sample.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The time span `(first, last)` of the samples, s.
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }
}

impl HumanInput for Replay {
    fn wrench(&mut self, t: f64, _ee: &EeState) -> Vector6<f64> {
        if t.is_nan() {
            return Vector6::repeat(f64::NAN);
        }
        let (first, last) = self.span();
        if t < first || t > last {
            return Vector6::zeros();
        }
        let n = self.times.len();
        let mut i = self.cursor.min(n - 1);
        if self.times[i] > t {
            // Backwards (a restart): search; `t >= first` keeps i >= 0.
            i = self.times.partition_point(|&s| s <= t) - 1;
        }
        while i + 1 < n && self.times[i + 1] <= t {
            i += 1;
        }
        self.cursor = i;
        if i + 1 == n {
            return self.wrenches[i];
        }
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let u = (t - t0) / (t1 - t0);
        // Exact at both samples, and no overflow of a difference.
        self.wrenches[i] * (1.0 - u) + self.wrenches[i + 1] * u
    }
}
