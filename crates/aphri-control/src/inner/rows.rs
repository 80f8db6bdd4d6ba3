//! [`RowWriter`]: appends general rows `lower <= row . u <= upper` to a
//! stage's row block from a start row, as many as fit; the joint-limit and
//! tilt-guard rows are written through it.

use nalgebra::{DMatrix, DVector};

/// The stage's own writers of general rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RowSource {
    /// The joint-limit rows (`formulation.joint_limits`).
    JointLimits,
    /// The tilt guard's rows (`formulation.tilt_guard`).
    TiltGuard,
}

/// The rows of a stage's block from row `start` on.
#[derive(Debug)]
pub(super) struct RowWriter<'a> {
    rows: &'a mut DMatrix<f64>,
    lower: &'a mut DVector<f64>,
    upper: &'a mut DVector<f64>,
    next: usize,
    written: usize,
}

impl<'a> RowWriter<'a> {
    /// A writer into `rows`, `lower`, `upper` from row `start`.
    pub(super) fn new(
        rows: &'a mut DMatrix<f64>,
        lower: &'a mut DVector<f64>,
        upper: &'a mut DVector<f64>,
        start: usize,
    ) -> Self {
        Self {
            rows,
            lower,
            upper,
            next: start,
            written: 0,
        }
    }

    /// Whether no further row fits.
    pub(super) fn is_full(&self) -> bool {
        self.next >= self.rows.nrows()
    }

    /// Writes the next row, its entry `c` from `coefficient(c)`, with its
    /// bounds; the caller checks [`RowWriter::is_full`] first.
    pub(super) fn push(&mut self, coefficient: impl Fn(usize) -> f64, lower: f64, upper: f64) {
        let i = self.next;
        for c in 0..self.rows.ncols() {
            self.rows[(i, c)] = coefficient(c);
        }
        self.lower[i] = lower;
        self.upper[i] = upper;
        self.next += 1;
        self.written += 1;
    }

    /// How many rows were written.
    pub(super) fn written(&self) -> usize {
        self.written
    }
}
