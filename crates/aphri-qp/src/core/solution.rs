//! The result of a solve: inputs, status, multipliers and the active set.

use nalgebra::DVector;

use crate::Status;

/// Which side of a bound or row is active.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Active {
    /// Strictly between its bounds (or not in the working set).
    #[default]
    Inactive,
    /// At its lower bound.
    Lower,
    /// At its upper bound.
    Upper,
    /// Lower equals upper: fixed.
    Equal,
}

/// Output of [`crate::InputSolver::solve`], allocated once and reused.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Inputs, length `n`.
    pub u: DVector<f64>,
    /// How the solve ended.
    pub status: Status,
    /// Iterations taken (working-set changes, interior-point or ADMM iterations).
    pub iterations: usize,
    /// Objective `1/2 u'Pu + f'u` at `u`.
    pub objective: f64,
    /// Signed box multipliers (`> 0` at an upper bound, `< 0` at a lower one), length `n`.
    pub y_box: DVector<f64>,
    /// Signed row multipliers, length = row capacity; entries past `m` are zero.
    pub y_rows: DVector<f64>,
    /// Active side of each box bound, length `n`.
    pub box_active: Vec<Active>,
    /// Active side of each row, length = row capacity.
    pub rows_active: Vec<Active>,
    /// The solver ignored the general rows (PSFL does, by definition).
    pub rows_ignored: bool,
}

impl Solution {
    /// A zeroed solution for `n` variables and up to `row_capacity` rows.
    pub fn new(n: usize, row_capacity: usize) -> Self {
        Self {
            u: DVector::zeros(n),
            status: Status::Unsolved,
            iterations: 0,
            objective: 0.0,
            y_box: DVector::zeros(n),
            y_rows: DVector::zeros(row_capacity),
            box_active: vec![Active::Inactive; n],
            rows_active: vec![Active::Inactive; row_capacity],
            rows_ignored: false,
        }
    }

    /// Sets `box_active` and `rows_active` from `u` for solvers that do not
    /// keep a working set (interior-point, ADMM): a side is active when `u`
    /// (or `A u`) is within `tol * (1 + |bound|)` of it; `lower == upper` is
    /// [`Active::Equal`].
    pub fn classify_active(&mut self, qp: &crate::InputQp, tol: f64) {
        let side = |x: f64, l: f64, h: f64| {
            if l == h {
                Active::Equal
            } else if h - x <= tol * (1.0 + h.abs()) {
                Active::Upper
            } else if x - l <= tol * (1.0 + l.abs()) {
                Active::Lower
            } else {
                Active::Inactive
            }
        };
        let (lo, hi) = (qp.lower(), qp.upper());
        for j in 0..qp.n() {
            self.box_active[j] = side(self.u[j], lo[j], hi[j]);
        }
        let a = qp.a();
        let (lo_a, hi_a) = (qp.lower_a(), qp.upper_a());
        for (i, r) in self.rows_active.iter_mut().enumerate() {
            *r = if i < qp.m() {
                let ax = (0..qp.n()).map(|j| a[(i, j)] * self.u[j]).sum::<f64>();
                side(ax, lo_a[i], hi_a[i])
            } else {
                Active::Inactive
            };
        }
    }

    /// Number of active box bounds.
    pub fn active_bounds(&self) -> usize {
        self.box_active
            .iter()
            .filter(|a| **a != Active::Inactive)
            .count()
    }
}
