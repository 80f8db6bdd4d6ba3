//! What the solvers' `solve` methods share besides the problem and the
//! solution: the size checks of their arguments, the objective value, the
//! finiteness check of a result and the reading of a factorization's
//! outcome.

use aphri_linalg::{LinalgError, dot};

use crate::{InputQp, QpError, Solution};

/// Checks that `qp` and `sol` fit a solver set up for `n` variables and
/// `row_capacity` rows; `what` names the solver's `n` in the error
/// (`"active-set: n"`).
#[inline]
pub(crate) fn check_sizes(
    what: &'static str,
    n: usize,
    row_capacity: usize,
    qp: &InputQp,
    sol: &Solution,
) -> Result<(), QpError> {
    if qp.n() != n {
        return Err(QpError::dimension(what, n, qp.n()));
    }
    if qp.m() > row_capacity {
        return Err(QpError::RowCapacity {
            m: qp.m(),
            capacity: row_capacity,
        });
    }
    check_solution(sol, n, qp.m())
}

/// `1/2 u'Pu + f'u` with `P` column-major.
pub(crate) fn objective(p: &[f64], f: &[f64], u: &[f64]) -> f64 {
    let n = u.len();
    let mut quad = 0.0;
    for (j, &uj) in u.iter().enumerate() {
        quad += uj * dot(&p[j * n..j * n + n], u);
    }
    0.5 * quad + dot(f, u)
}

/// Checks that `sol` was made by `Solution::new(n, capacity)` with room for `m` rows.
pub(crate) fn check_solution(sol: &Solution, n: usize, m: usize) -> Result<(), QpError> {
    if sol.u.len() != n || sol.y_box.len() != n || sol.box_active.len() != n {
        return Err(QpError::dimension("solution: n", n, sol.u.len()));
    }
    if sol.y_rows.len() < m || sol.rows_active.len() != sol.y_rows.len() {
        return Err(row_capacity_error(m, sol.y_rows.len()));
    }
    Ok(())
}

/// The error of a solution with too little room for the rows (out of line,
/// as [`QpError::dimension`]).
#[cold]
#[inline(never)]
fn row_capacity_error(m: usize, got: usize) -> QpError {
    QpError::Dimension {
        what: "solution: row capacity",
        expected: format!(">= {m}"),
        got: got.to_string(),
    }
}

/// True when `u` and every multiplier are finite.
pub(crate) fn all_finite(sol: &Solution) -> bool {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    sol.objective.is_finite()
        && finite(sol.u.as_slice())
        && finite(sol.y_box.as_slice())
        && finite(sol.y_rows.as_slice())
}

/// A kernel's result as "positive definite or not": `Ok(false)` for
/// [`LinalgError::NotPositiveDefinite`] (a property of the data, which the
/// solvers report in their status), every other error passed on.
#[inline]
pub(crate) fn definite(r: Result<(), LinalgError>) -> Result<bool, LinalgError> {
    match r {
        Ok(()) => Ok(true),
        Err(LinalgError::NotPositiveDefinite { .. }) => Ok(false),
        Err(e) => Err(e),
    }
}
