//! The kernels' one error type.

use thiserror::Error;

/// A kernel refused its arguments (sizes) or its matrix (numerics).
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum LinalgError {
    /// A slice is shorter than its dimensions need.
    #[error("{what}: needs {need} entries, has {got}")]
    Size {
        /// Which argument.
        what: &'static str,
        /// Entries the dimensions need.
        need: usize,
        /// Entries given.
        got: usize,
    },
    /// A leading dimension is smaller than the rows it must hold.
    #[error("{what}: leading dimension {ld} is less than {rows} rows")]
    LeadingDimension {
        /// Which argument.
        what: &'static str,
        /// The leading dimension given.
        ld: usize,
        /// Rows it must hold.
        rows: usize,
    },
    /// An index (of a gathered variable, a deleted position, a start) is out
    /// of its range.
    #[error("{what}: index {index} is not below {bound}")]
    Index {
        /// Which argument.
        what: &'static str,
        /// The offending index.
        index: usize,
        /// The exclusive bound it must stay below.
        bound: usize,
    },
    /// The matrix is not numerically positive definite.
    #[error("not positive definite: pivot {index} is {pivot}")]
    NotPositiveDefinite {
        /// Index of the failing pivot.
        index: usize,
        /// Its value before the square root.
        pivot: f64,
    },
    /// The matrix is singular to working precision (a zero or non-finite
    /// pivot, or a non-finite solution).
    #[error("singular matrix: pivot {index}")]
    Singular {
        /// Index of the failing pivot (the dimension if the solution is not
        /// finite).
        index: usize,
    },
}

// Cold constructors: the checks on the hot paths stay a compare and a branch.
impl LinalgError {
    #[cold]
    #[inline(never)]
    pub(crate) fn size(what: &'static str, need: usize, got: usize) -> Self {
        Self::Size { what, need, got }
    }

    #[cold]
    #[inline(never)]
    pub(crate) fn leading_dimension(what: &'static str, ld: usize, rows: usize) -> Self {
        Self::LeadingDimension { what, ld, rows }
    }

    #[cold]
    #[inline(never)]
    pub(crate) fn index(what: &'static str, index: usize, bound: usize) -> Self {
        Self::Index { what, index, bound }
    }
}
