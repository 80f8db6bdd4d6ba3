//! The kernels' one error type.

use thiserror::Error;

/// A kernel refused its arguments (sizes) or its matrix (numerics).
///
/// Sixteen bytes (it was forty): the details of a size error (rare, a
/// caller's bug) are boxed by a cold constructor, the numerical failures
/// (part of normal operation: a fallback on an indefinite matrix) are held
/// inline with a 32-bit index. (A kernel's `Result<(), LinalgError>` still
/// comes back through memory, the layout being no scalar pair; the cost per
/// call is a store and a compare.)
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LinalgError {
    /// A slice is shorter than its dimensions need.
    #[error("{0}")]
    Size(Box<SizeError>),
    /// A leading dimension is smaller than the rows it must hold.
    #[error("{0}")]
    LeadingDimension(Box<LeadingDimensionError>),
    /// An index (of a gathered variable, a deleted position, a start) is out
    /// of its range.
    #[error("{0}")]
    Index(Box<IndexError>),
    /// The matrix is not numerically positive definite.
    #[error("not positive definite: pivot {index} is {pivot}")]
    NotPositiveDefinite {
        /// Index of the failing pivot.
        index: u32,
        /// Its value before the square root.
        pivot: f64,
    },
    /// The matrix is singular to working precision (a zero or non-finite
    /// pivot, or a non-finite solution).
    #[error("singular matrix: pivot {index}")]
    Singular {
        /// Index of the failing pivot (the dimension if the solution is not
        /// finite).
        index: u32,
    },
}

/// The details of [`LinalgError::Size`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("{what}: needs {need} entries, has {got}")]
pub struct SizeError {
    /// Which argument.
    pub what: &'static str,
    /// Entries the dimensions need.
    pub need: usize,
    /// Entries given.
    pub got: usize,
}

/// The details of [`LinalgError::LeadingDimension`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("{what}: leading dimension {ld} is less than {rows} rows")]
pub struct LeadingDimensionError {
    /// Which argument.
    pub what: &'static str,
    /// The leading dimension given.
    pub ld: usize,
    /// Rows it must hold.
    pub rows: usize,
}

/// The details of [`LinalgError::Index`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("{what}: index {index} is not below {bound}")]
pub struct IndexError {
    /// Which argument.
    pub what: &'static str,
    /// The offending index.
    pub index: usize,
    /// The exclusive bound it must stay below.
    pub bound: usize,
}

// Cold constructors: the checks on the hot paths stay a compare and a branch.
impl LinalgError {
    /// The size error of argument `what`.
    #[cold]
    #[inline(never)]
    pub fn size(what: &'static str, need: usize, got: usize) -> Self {
        Self::Size(Box::new(SizeError { what, need, got }))
    }

    #[cold]
    #[inline(never)]
    pub(crate) fn leading_dimension(what: &'static str, ld: usize, rows: usize) -> Self {
        Self::LeadingDimension(Box::new(LeadingDimensionError { what, ld, rows }))
    }

    #[cold]
    #[inline(never)]
    pub(crate) fn index(what: &'static str, index: usize, bound: usize) -> Self {
        Self::Index(Box::new(IndexError { what, index, bound }))
    }

    /// [`LinalgError::NotPositiveDefinite`] at pivot `index` (saturated to
    /// 32 bits).
    #[inline]
    pub(crate) fn not_positive_definite(index: usize, pivot: f64) -> Self {
        Self::NotPositiveDefinite {
            index: u32::try_from(index).unwrap_or(u32::MAX),
            pivot,
        }
    }

    /// [`LinalgError::Singular`] at pivot `index` (saturated to 32 bits).
    #[inline]
    pub(crate) fn singular(index: usize) -> Self {
        Self::Singular {
            index: u32::try_from(index).unwrap_or(u32::MAX),
        }
    }
}

// The point of the layout above.
const _: () = assert!(std::mem::size_of::<Result<(), LinalgError>>() == 16);
