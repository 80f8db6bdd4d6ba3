//! Errors of problem construction and solver set-up.

use thiserror::Error;

/// Bad problem data or a solver used with a problem it was not set up for.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum QpError {
    /// A matrix or vector has the wrong size.
    #[error("{what}: expected {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected size, as text ("9", "9 x 9").
        expected: String,
        /// Given size.
        got: String,
    },
    /// An entry is NaN or infinite where a finite number is required.
    #[error("{what}[{index}] is not finite ({value})")]
    NotFinite {
        /// Which argument.
        what: &'static str,
        /// Flat index (column-major for matrices).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A lower bound exceeds its upper bound, or a bound is NaN or excludes every value.
    #[error("{what}: bound {index} is invalid (lower {lower}, upper {upper})")]
    Bounds {
        /// Which bounds ("box" or "rows").
        what: &'static str,
        /// Index of the bound.
        index: usize,
        /// Lower value.
        lower: f64,
        /// Upper value.
        upper: f64,
    },
    /// `P` is not symmetric.
    #[error("P is not symmetric: P[{row}][{col}] = {a} but P[{col}][{row}] = {b}")]
    NotSymmetric {
        /// Row of the first entry.
        row: usize,
        /// Column of the first entry.
        col: usize,
        /// `P[row][col]`.
        a: f64,
        /// `P[col][row]`.
        b: f64,
    },
    /// More general rows than the problem was created for.
    #[error("{m} rows exceed the row capacity {capacity}")]
    RowCapacity {
        /// Rows given.
        m: usize,
        /// Capacity.
        capacity: usize,
    },
    /// A solver back end refused the problem at set-up.
    #[error("{solver}: {reason}")]
    Backend {
        /// Solver name.
        solver: &'static str,
        /// What it said.
        reason: String,
    },
    /// A solver setting is out of range.
    #[error("{solver} settings: {field} {reason}")]
    Setting {
        /// Solver name.
        solver: &'static str,
        /// The setting.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// No solver of that name exists.
    #[error("unknown solver {name:?} (registered: {registered})")]
    UnknownSolver {
        /// The name given.
        name: String,
        /// The names that exist, comma-separated.
        registered: String,
    },
    /// A solver cannot be registered under that name.
    #[error("solver name {name:?}: {reason}")]
    SolverName {
        /// The name given.
        name: String,
        /// Why not.
        reason: &'static str,
    },
    /// A user's settings section cannot be read.
    #[error("settings section {section:?}: {reason}")]
    Section {
        /// The section (the solver's name).
        section: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The solver exists but is not compiled in (e.g. `osqp` without the cargo feature `osqp`).
    #[error("solver {solver} is unavailable: {reason}")]
    Unavailable {
        /// Solver name.
        solver: &'static str,
        /// Why, and how to enable it.
        reason: &'static str,
    },
    /// A dense kernel refused its buffers (an internal inconsistency of a
    /// solver's workspace, never a property of the problem).
    #[error("dense kernel: {0}")]
    Linalg(#[from] aphri_linalg::LinalgError),
    /// A regularization weight is negative or not finite.
    #[error("regularization weight {lambda} must be finite and non-negative")]
    Regularization {
        /// The weight given.
        lambda: f64,
    },
}

impl QpError {
    /// A [`QpError::Dimension`] for a size given as a count. Out of line and
    /// cold, so that the size checks on the solvers' hot paths stay a few
    /// compares.
    #[cold]
    #[inline(never)]
    pub(crate) fn dimension(what: &'static str, expected: usize, got: usize) -> Self {
        QpError::Dimension {
            what,
            expected: expected.to_string(),
            got: got.to_string(),
        }
    }
}
