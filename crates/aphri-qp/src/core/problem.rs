//! The inner-loop problem of eq. (9), with optional general rows.

use nalgebra::{DMatrix, DMatrixView, DVector};

use crate::QpError;

/// `min 1/2 u'Pu + f'u` subject to `lower <= u <= upper` and
/// `lower_a <= A u <= upper_a` (eq. 9 plus general rows).
///
/// The problem owns its buffers: it is created once with a size and a row
/// capacity, then refreshed in place at every control step by the `set_*`
/// methods, which validate what they are given and never allocate. Box bounds
/// and row bounds may be infinite on one side; everything else must be finite.
#[derive(Debug, Clone)]
pub struct InputQp {
    p: DMatrix<f64>,
    /// Where `set_quadratic` validates a new `P` before swapping it in, so
    /// that a refused `P` leaves the problem unchanged.
    p_next: DMatrix<f64>,
    f: DVector<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
    a: DMatrix<f64>,
    lower_a: DVector<f64>,
    upper_a: DVector<f64>,
    m: usize,
}

/// Relative tolerance of the symmetry check on `P`.
const SYMMETRY_TOL: f64 = 1e-10;

impl InputQp {
    /// A box-only problem from its data; validated.
    pub fn new(
        p: DMatrix<f64>,
        f: DVector<f64>,
        lower: DVector<f64>,
        upper: DVector<f64>,
    ) -> Result<Self, QpError> {
        let n = f.len();
        let mut qp = Self::with_capacity(n, 0);
        qp.set_objective(p.as_view(), f.as_slice())?;
        qp.set_bounds(lower.as_slice(), upper.as_slice())?;
        Ok(qp)
    }

    /// Adds general rows `lower_a <= A u <= upper_a` (row capacity = rows of `A`); validated.
    pub fn with_rows(
        self,
        a: DMatrix<f64>,
        lower_a: DVector<f64>,
        upper_a: DVector<f64>,
    ) -> Result<Self, QpError> {
        let mut qp = Self {
            a: DMatrix::zeros(a.nrows(), self.n()),
            lower_a: DVector::zeros(a.nrows()),
            upper_a: DVector::zeros(a.nrows()),
            m: 0,
            ..self
        };
        qp.set_rows(a.as_view(), lower_a.as_slice(), upper_a.as_slice())?;
        Ok(qp)
    }

    /// A zero problem (`P = 0`, `f = 0`, unbounded box, no rows) with `n`
    /// variables and room for `row_capacity` rows, to be filled by the setters.
    pub fn with_capacity(n: usize, row_capacity: usize) -> Self {
        Self {
            p: DMatrix::zeros(n, n),
            p_next: DMatrix::zeros(n, n),
            f: DVector::zeros(n),
            lower: DVector::from_element(n, f64::NEG_INFINITY),
            upper: DVector::from_element(n, f64::INFINITY),
            a: DMatrix::zeros(row_capacity, n),
            lower_a: DVector::zeros(row_capacity),
            upper_a: DVector::zeros(row_capacity),
            m: 0,
        }
    }

    /// Number of variables `n`.
    pub fn n(&self) -> usize {
        self.f.len()
    }

    /// Number of general rows in use `m`.
    pub fn m(&self) -> usize {
        self.m
    }

    /// Maximum number of general rows.
    pub fn row_capacity(&self) -> usize {
        self.a.nrows()
    }

    /// The Hessian `P`, `n x n`.
    pub fn p(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// The linear term `f`.
    pub fn f(&self) -> &DVector<f64> {
        &self.f
    }

    /// Lower box bound.
    pub fn lower(&self) -> &DVector<f64> {
        &self.lower
    }

    /// Upper box bound.
    pub fn upper(&self) -> &DVector<f64> {
        &self.upper
    }

    /// The rows in use, `m x n`.
    pub fn a(&self) -> DMatrixView<'_, f64> {
        self.a.rows(0, self.m)
    }

    /// The whole row buffer, column-major with leading dimension
    /// `row_capacity` (rows `0..m` in use), for allocation- and
    /// bounds-check-free copies by the solvers.
    pub(crate) fn a_storage(&self) -> &[f64] {
        self.a.as_slice()
    }

    /// Lower row bounds in use, length `m`.
    pub fn lower_a(&self) -> &[f64] {
        &self.lower_a.as_slice()[..self.m]
    }

    /// Upper row bounds in use, length `m`.
    pub fn upper_a(&self) -> &[f64] {
        &self.upper_a.as_slice()[..self.m]
    }

    /// Replaces `P` and `f`. `P` must be symmetric and finite, `f` finite.
    pub fn set_objective(&mut self, p: DMatrixView<'_, f64>, f: &[f64]) -> Result<(), QpError> {
        self.set_quadratic(p)?;
        self.set_linear(f)
    }

    /// Replaces `P` only (symmetric, finite).
    pub fn set_quadratic(&mut self, p: DMatrixView<'_, f64>) -> Result<(), QpError> {
        let n = self.n();
        if p.nrows() != n || p.ncols() != n {
            return Err(QpError::Dimension {
                what: "P",
                expected: format!("{n} x {n}"),
                got: format!("{} x {}", p.nrows(), p.ncols()),
            });
        }
        // Column by column: each column of the view is a contiguous slice.
        for (col, dst) in self
            .p_next
            .as_mut_slice()
            .chunks_exact_mut(n.max(1))
            .enumerate()
        {
            dst.copy_from_slice(p.column(col).as_slice());
        }
        check_square(self.p_next.as_slice(), n)?;
        std::mem::swap(&mut self.p, &mut self.p_next);
        Ok(())
    }

    /// Replaces `P` only from its `n x n` entries in column-major order
    /// (symmetric, finite): one copy, for callers that hold `P` in a
    /// contiguous buffer.
    pub fn set_quadratic_columns(&mut self, p: &[f64]) -> Result<(), QpError> {
        let n = self.n();
        check_len("P (entries)", n * n, p.len())?;
        self.p_next.as_mut_slice().copy_from_slice(p);
        check_square(self.p_next.as_slice(), n)?;
        std::mem::swap(&mut self.p, &mut self.p_next);
        Ok(())
    }

    /// Replaces `f` only (finite).
    pub fn set_linear(&mut self, f: &[f64]) -> Result<(), QpError> {
        check_len("f", self.n(), f.len())?;
        check_finite("f", f.iter())?;
        self.f.as_mut_slice().copy_from_slice(f);
        Ok(())
    }

    /// Replaces the box bounds; `lower <= upper`, not NaN, `lower < inf`, `upper > -inf`.
    pub fn set_bounds(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), QpError> {
        check_len("lower", self.n(), lower.len())?;
        check_len("upper", self.n(), upper.len())?;
        check_bounds("box", lower, upper)?;
        self.lower.as_mut_slice().copy_from_slice(lower);
        self.upper.as_mut_slice().copy_from_slice(upper);
        Ok(())
    }

    /// Replaces the general rows with `m <= row_capacity` rows of `a`.
    pub fn set_rows(
        &mut self,
        a: DMatrixView<'_, f64>,
        lower_a: &[f64],
        upper_a: &[f64],
    ) -> Result<(), QpError> {
        let m = a.nrows();
        if m > self.row_capacity() {
            return Err(QpError::RowCapacity {
                m,
                capacity: self.row_capacity(),
            });
        }
        if a.ncols() != self.n() {
            return Err(QpError::Dimension {
                what: "A",
                expected: format!("{m} x {}", self.n()),
                got: format!("{} x {}", a.nrows(), a.ncols()),
            });
        }
        check_len("lower_a", m, lower_a.len())?;
        check_len("upper_a", m, upper_a.len())?;
        check_finite("A", a.iter())?;
        check_bounds("rows", lower_a, upper_a)?;
        self.a.rows_mut(0, m).copy_from(&a);
        self.lower_a.as_mut_slice()[..m].copy_from_slice(lower_a);
        self.upper_a.as_mut_slice()[..m].copy_from_slice(upper_a);
        self.m = m;
        Ok(())
    }

    /// Removes every general row (the capacity stays).
    pub fn clear_rows(&mut self) {
        self.m = 0;
    }

    /// Adds the regularization `lambda/2 ||u - u_ref||^2` to the objective
    /// (the project's one convention for a regularization weight, shared by
    /// the formulations' `regularization`), in place and without allocating:
    /// `P <- P + lambda I`, `f <- f - lambda u_ref` (the constant
    /// `lambda/2 ||u_ref||^2` is dropped). With `n_p > 6`
    /// propellers `P = B'B` is only semidefinite; any `lambda > 0` makes it
    /// definite and selects, among the inputs that give the same
    /// acceleration, the one closest to `u_ref` (e.g. hover thrusts).
    /// Call it after the `set_*` methods of each step.
    pub fn add_regularization(&mut self, lambda: f64, u_ref: &[f64]) -> Result<(), QpError> {
        if !(lambda >= 0.0 && lambda.is_finite()) {
            return Err(QpError::Regularization { lambda });
        }
        check_len("u_ref", self.n(), u_ref.len())?;
        check_finite("u_ref", u_ref.iter())?;
        for (i, &r) in u_ref.iter().enumerate() {
            self.p[(i, i)] += lambda;
            self.f[i] -= lambda * r;
        }
        Ok(())
    }

    /// Objective value `1/2 u'Pu + f'u` at `u`.
    pub fn objective(&self, u: &DVector<f64>) -> f64 {
        0.5 * u.dot(&(&self.p * u)) + self.f.dot(u)
    }
}

impl PartialEq for InputQp {
    /// Equal problems: same `P`, `f`, box, rows in use and row capacity.
    fn eq(&self, other: &Self) -> bool {
        self.p == other.p
            && self.f == other.f
            && self.lower == other.lower
            && self.upper == other.upper
            && self.m == other.m
            && self.row_capacity() == other.row_capacity()
            && self.a() == other.a()
            && self.lower_a() == other.lower_a()
            && self.upper_a() == other.upper_a()
    }
}

/// Checks a column-major `n x n` matrix: finite entries, then symmetric to
/// [`SYMMETRY_TOL`] relative to its largest entry (at least 1).
fn check_square(p: &[f64], n: usize) -> Result<(), QpError> {
    // Branch-free finiteness and scale, so the pass vectorizes.
    let (finite, scale) = p.iter().fold((true, 1.0_f64), |(ok, s), v| {
        (ok & v.is_finite(), s.max(v.abs()))
    });
    if !finite {
        check_finite("P", p.iter())?;
    }
    let tol = SYMMETRY_TOL * scale;
    // The inner-loop sizes get a branch-free pass with the size fixed (no
    // bounds checks); the location is searched for only on failure.
    macro_rules! sized {
        ($($k:literal)*) => {
            match n {
                $($k => asymmetry_sized::<$k>(p),)*
                _ => tol + 1.0,
            }
        };
    }
    if sized!(6 7 8 9 10 11 12) <= tol {
        return Ok(());
    }
    for col in 0..n {
        for row in (col + 1)..n {
            let (a, b) = (p[col * n + row], p[row * n + col]);
            if (a - b).abs() > tol {
                return Err(QpError::NotSymmetric { row, col, a, b });
            }
        }
    }
    Ok(())
}

/// `max |P_ij - P_ji|` for a finite column-major `N x N` matrix.
fn asymmetry_sized<const N: usize>(p: &[f64]) -> f64 {
    let p = &p[..N * N];
    let mut worst = 0.0_f64;
    for col in 0..N {
        for row in (col + 1)..N {
            worst = worst.max((p[col * N + row] - p[row * N + col]).abs());
        }
    }
    worst
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), QpError> {
    if expected == got {
        Ok(())
    } else {
        Err(QpError::dimension(what, expected, got))
    }
}

fn check_finite<'a>(
    what: &'static str,
    values: impl Iterator<Item = &'a f64>,
) -> Result<(), QpError> {
    for (index, &value) in values.enumerate() {
        if !value.is_finite() {
            return Err(QpError::NotFinite { what, index, value });
        }
    }
    Ok(())
}

fn check_bounds(what: &'static str, lower: &[f64], upper: &[f64]) -> Result<(), QpError> {
    for (index, (&lower, &upper)) in lower.iter().zip(upper).enumerate() {
        let valid = lower <= upper && lower < f64::INFINITY && upper > f64::NEG_INFINITY;
        if !valid {
            return Err(QpError::Bounds {
                what,
                index,
                lower,
                upper,
            });
        }
    }
    Ok(())
}
