//! Recorded QP sequences: JSON lines, one object per problem.
//!
//! ```text
//! {"P": [[p11, p12, ...], [p21, ...], ...], "f": [...], "lower": [...], "upper": [...]}
//! {"P": ..., "f": ..., "lower": ..., "upper": ..., "A": [[...], ...], "lower_A": [...], "upper_A": [...]}
//! ```
//!
//! `P` and `A` are arrays of rows. The keys `A`, `lower_A`, `upper_A` appear
//! together, only when there are rows. Infinite bounds are written as `null`:
//! `null` in `lower`/`lower_A` is `-inf`, in `upper`/`upper_A` it is `+inf`
//! (JSON has no infinity; this is also what serde_json writes for it). The
//! reader also accepts the strings `"inf"`, `"+inf"`, `"-inf"`, `"infinity"`,
//! `"-infinity"` (any case) in bounds. Numbers elsewhere must be finite.
//! Blank lines are skipped and unknown keys are ignored (room for metadata
//! such as a time stamp). Errors name the line (from 1) and the key.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use serde_json::Value;
use thiserror::Error;

use crate::{InputQp, QpError};

/// Errors of reading or writing recorded QP sequences.
#[derive(Debug, Error)]
pub enum RecordError {
    /// The file could not be opened, read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        reason: String,
    },
    /// A line is not a JSON object.
    #[error("line {line}: not a JSON object: {reason}")]
    Json {
        /// Line number, from 1.
        line: usize,
        /// What the parser said.
        reason: String,
    },
    /// A required key is absent.
    #[error("line {line}: missing key {key:?}")]
    MissingKey {
        /// Line number, from 1.
        line: usize,
        /// The key.
        key: &'static str,
    },
    /// A key holds a value of the wrong shape or type.
    #[error("line {line}: key {key:?}: {reason}")]
    BadValue {
        /// Line number, from 1.
        line: usize,
        /// The key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The values are well formed but not a valid problem.
    #[error("line {line}: {source}")]
    Problem {
        /// Line number, from 1.
        line: usize,
        /// The validation error.
        #[source]
        source: QpError,
    },
    /// The file holds no problem.
    #[error("{path}: no QP in the file")]
    Empty {
        /// The file.
        path: String,
    },
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Record<'a> {
    P: Vec<Vec<f64>>,
    f: &'a [f64],
    lower: &'a [f64],
    upper: &'a [f64],
    #[serde(skip_serializing_if = "Option::is_none")]
    A: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lower_A: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    upper_A: Option<&'a [f64]>,
}

/// One problem as a JSON line (without the newline).
pub fn to_json_line(qp: &InputQp) -> String {
    let n = qp.n();
    let p = qp.p();
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| p[(i, j)]).collect())
        .collect();
    let has_rows = qp.m() > 0;
    let a = qp.a();
    let record = Record {
        P: rows,
        f: qp.f().as_slice(),
        lower: qp.lower().as_slice(),
        upper: qp.upper().as_slice(),
        A: has_rows.then(|| {
            (0..qp.m())
                .map(|i| (0..n).map(|j| a[(i, j)]).collect())
                .collect()
        }),
        lower_A: has_rows.then(|| qp.lower_a()),
        upper_A: has_rows.then(|| qp.upper_a()),
    };
    // Serializing plain numbers and arrays cannot fail.
    serde_json::to_string(&record).unwrap_or_default()
}

/// Writes every problem of a closed-loop run, one JSON line each. It
/// allocates (it is meant for logging, off the hot path); call
/// [`QpRecorder::flush`] or drop it at the end.
#[derive(Debug)]
pub struct QpRecorder<W: Write> {
    out: W,
    path: String,
    count: usize,
}

impl QpRecorder<BufWriter<File>> {
    /// Creates (truncates) `path`.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|e| io_error(path, e))?;
        Ok(Self {
            out: BufWriter::new(file),
            path: path.display().to_string(),
            count: 0,
        })
    }
}

impl<W: Write> QpRecorder<W> {
    /// Records into any writer.
    pub fn new(out: W) -> Self {
        Self {
            out,
            path: "<writer>".to_string(),
            count: 0,
        }
    }

    /// Appends `qp` as one line.
    pub fn record(&mut self, qp: &InputQp) -> Result<(), RecordError> {
        let line = to_json_line(qp);
        writeln!(self.out, "{line}").map_err(|e| RecordError::Io {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        self.count += 1;
        Ok(())
    }

    /// Problems recorded so far.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Flushes the writer.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.out.flush().map_err(|e| RecordError::Io {
            path: self.path.clone(),
            reason: e.to_string(),
        })
    }

    /// The writer, flushed.
    pub fn into_inner(mut self) -> Result<W, RecordError> {
        self.flush()?;
        Ok(self.out)
    }
}

fn io_error(path: &Path, e: std::io::Error) -> RecordError {
    RecordError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Which infinity `null` stands for in a bound array.
#[derive(Clone, Copy)]
enum Side {
    None,
    Lower,
    Upper,
}

fn number(v: &Value, side: Side) -> Option<f64> {
    match (v, side) {
        (Value::Number(x), _) => x.as_f64(),
        (Value::Null, Side::Lower) => Some(f64::NEG_INFINITY),
        (Value::Null, Side::Upper) => Some(f64::INFINITY),
        (Value::String(s), Side::Lower | Side::Upper) => match s.to_ascii_lowercase().as_str() {
            "inf" | "+inf" | "infinity" | "+infinity" => Some(f64::INFINITY),
            "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
            _ => None,
        },
        _ => None,
    }
}

fn vector(
    obj: &Value,
    line: usize,
    key: &'static str,
    side: Side,
) -> Result<Vec<f64>, RecordError> {
    let v = obj.get(key).ok_or(RecordError::MissingKey { line, key })?;
    let arr = v.as_array().ok_or_else(|| RecordError::BadValue {
        line,
        key,
        reason: "expected an array of numbers".to_string(),
    })?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| {
            number(x, side).ok_or_else(|| RecordError::BadValue {
                line,
                key,
                reason: format!("entry {i} is not a number: {x}"),
            })
        })
        .collect()
}

fn matrix(
    obj: &Value,
    line: usize,
    key: &'static str,
    cols: usize,
) -> Result<(usize, Vec<f64>), RecordError> {
    let v = obj.get(key).ok_or(RecordError::MissingKey { line, key })?;
    let bad = |reason: String| RecordError::BadValue { line, key, reason };
    let rows = v
        .as_array()
        .ok_or_else(|| bad("expected an array of rows".to_string()))?;
    let mut data = Vec::with_capacity(rows.len() * cols);
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| bad(format!("row {i} is not an array")))?;
        if row.len() != cols {
            return Err(bad(format!(
                "row {i} has {} entries, expected {cols}",
                row.len()
            )));
        }
        for (j, x) in row.iter().enumerate() {
            data.push(
                number(x, Side::None)
                    .ok_or_else(|| bad(format!("entry [{i}][{j}] is not a finite number: {x}")))?,
            );
        }
    }
    Ok((rows.len(), data))
}

/// Parses one JSON line (`line` is its number, from 1, for errors).
pub fn parse_line(text: &str, line: usize) -> Result<InputQp, RecordError> {
    let obj: Value = serde_json::from_str(text).map_err(|e| RecordError::Json {
        line,
        reason: e.to_string(),
    })?;
    if !obj.is_object() {
        return Err(RecordError::Json {
            line,
            reason: "expected an object".to_string(),
        });
    }
    let f = vector(&obj, line, "f", Side::None)?;
    let n = f.len();
    let (p_rows, p) = matrix(&obj, line, "P", n)?;
    if p_rows != n {
        return Err(RecordError::BadValue {
            line,
            key: "P",
            reason: format!("{p_rows} rows, expected {n} (the length of f)"),
        });
    }
    let lower = vector(&obj, line, "lower", Side::Lower)?;
    let upper = vector(&obj, line, "upper", Side::Upper)?;
    let problem = |source| RecordError::Problem { line, source };
    let qp = InputQp::new(
        DMatrix::from_row_slice(n, n, &p),
        DVector::from_vec(f),
        DVector::from_vec(lower),
        DVector::from_vec(upper),
    )
    .map_err(problem)?;
    let has = |k: &str| obj.get(k).is_some();
    if !(has("A") || has("lower_A") || has("upper_A")) {
        return Ok(qp);
    }
    let (m, a) = matrix(&obj, line, "A", n)?;
    let lower_a = vector(&obj, line, "lower_A", Side::Lower)?;
    let upper_a = vector(&obj, line, "upper_A", Side::Upper)?;
    qp.with_rows(
        DMatrix::from_row_slice(m, n, &a),
        DVector::from_vec(lower_a),
        DVector::from_vec(upper_a),
    )
    .map_err(problem)
}

/// Reads every problem from JSON lines.
pub fn read_sequence_from(reader: impl BufRead) -> Result<Vec<InputQp>, RecordError> {
    let mut out = Vec::new();
    for (i, text) in reader.lines().enumerate() {
        let text = text.map_err(|e| RecordError::Io {
            path: "<reader>".to_string(),
            reason: e.to_string(),
        })?;
        if text.trim().is_empty() {
            continue;
        }
        out.push(parse_line(&text, i + 1)?);
    }
    Ok(out)
}

/// Reads every problem of the file at `path` (an error if there is none).
pub fn read_sequence(path: impl AsRef<Path>) -> Result<Vec<InputQp>, RecordError> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|e| io_error(path, e))?;
    let seq = read_sequence_from(BufReader::new(file)).map_err(|e| match e {
        RecordError::Io { reason, .. } => RecordError::Io {
            path: path.display().to_string(),
            reason,
        },
        other => other,
    })?;
    if seq.is_empty() {
        return Err(RecordError::Empty {
            path: path.display().to_string(),
        });
    }
    Ok(seq)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn round_trip_with_infinite_bounds_and_rows() {
        let qp = InputQp::new(
            DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]),
            DVector::from_vec(vec![0.1, -1.0 / 3.0]),
            DVector::from_vec(vec![f64::NEG_INFINITY, -1.0]),
            DVector::from_vec(vec![1.0, f64::INFINITY]),
        )
        .unwrap()
        .with_rows(
            DMatrix::from_row_slice(1, 2, &[1.0, 2.0]),
            DVector::from_vec(vec![f64::NEG_INFINITY]),
            DVector::from_vec(vec![3.0]),
        )
        .unwrap();
        let line = to_json_line(&qp);
        assert!(line.contains("\"lower\":[null,-1.0]"), "{line}");
        let back = parse_line(&line, 1).unwrap();
        assert_eq!(back, qp);
        let mut rec = QpRecorder::new(Vec::new());
        rec.record(&qp).unwrap();
        rec.record(&back).unwrap();
        assert_eq!(rec.count(), 2);
        let bytes = rec.into_inner().unwrap();
        let seq = read_sequence_from(bytes.as_slice()).unwrap();
        assert_eq!(seq, vec![qp.clone(), qp]);
    }

    #[test]
    fn errors_name_the_line_and_the_key() {
        let text = "\n{\"P\": [[1]], \"f\": [0], \"lower\": [0], \"upper\": [1]}\n{\"P\": [[1]], \"f\": [0], \"lower\": [0]}\n";
        match read_sequence_from(text.as_bytes()) {
            Err(RecordError::MissingKey {
                line: 3,
                key: "upper",
            }) => {}
            other => panic!("{other:?}"),
        }
        let bad = r#"{"P": [[1, 2]], "f": [0], "lower": [0], "upper": [1]}"#;
        assert!(matches!(
            parse_line(bad, 4),
            Err(RecordError::BadValue {
                line: 4,
                key: "P",
                ..
            })
        ));
        let bad = r#"{"P": [[1]], "f": [null], "lower": [0], "upper": [1]}"#;
        assert!(matches!(
            parse_line(bad, 1),
            Err(RecordError::BadValue { key: "f", .. })
        ));
        let bad = r#"{"P": [[1]], "f": [0], "lower": ["-inf"], "upper": ["inf"], "A": [[1]], "lower_A": [0]}"#;
        assert!(matches!(
            parse_line(bad, 2),
            Err(RecordError::MissingKey {
                line: 2,
                key: "upper_A"
            })
        ));
        let bad = r#"{"P": [[1]], "f": [0], "lower": [2], "upper": [1]}"#;
        assert!(matches!(
            parse_line(bad, 9),
            Err(RecordError::Problem {
                line: 9,
                source: QpError::Bounds { .. }
            })
        ));
        assert!(matches!(
            parse_line("[1]", 1),
            Err(RecordError::Json { line: 1, .. })
        ));
        assert!(matches!(
            parse_line("{", 5),
            Err(RecordError::Json { line: 5, .. })
        ));
    }
}
