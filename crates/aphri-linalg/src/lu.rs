//! Gaussian elimination with partial pivoting, for the small square
//! systems of the control loop (the feedback-linearization shortcut).

use crate::{LinalgError, axpy, check_len};

/// Solves `A x = b` in place for the column-major `n x n` matrix `a`
/// (overwritten by the elimination; `n` is `b.len()`) and `b` (overwritten
/// by `x`), by Gaussian elimination with partial (row) pivoting. Fails with
/// [`LinalgError::Singular`], `b` then unspecified, if a pivot is zero or
/// not finite or the solution is not finite (`A` singular to working
/// precision).
#[inline]
pub fn solve_in_place(a: &mut [f64], b: &mut [f64]) -> Result<(), LinalgError> {
    let n = b.len();
    check_len("a", a.len(), n.saturating_mul(n))?;
    with_size!(n, solve_sized(a, b), solve_any(a, b, n))
}

fn solve_sized<const N: usize>(a: &mut [f64], b: &mut [f64]) -> Result<(), LinalgError> {
    solve_any(&mut a[..N * N], &mut b[..N], N)
}

#[inline(always)]
fn solve_any(a: &mut [f64], b: &mut [f64], n: usize) -> Result<(), LinalgError> {
    let (a, b) = (&mut a[..n * n], &mut b[..n]);
    for k in 0..n {
        // Pivot: the entry of largest magnitude in column k, rows k..n.
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in (k + 1)..n {
            let v = a[k * n + i].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best < f64::INFINITY) {
            return Err(LinalgError::singular(k));
        }
        if p != k {
            for j in k..n {
                a.swap(j * n + k, j * n + p);
            }
            b.swap(k, p);
        }
        let (left, right) = a.split_at_mut((k + 1) * n);
        let col_k = &mut left[k * n..];
        let inv = 1.0 / col_k[k];
        for x in &mut col_k[k + 1..] {
            *x *= inv;
        }
        let col_k = &col_k[k + 1..];
        // Zero entries (input maps are sparse: the joint columns of G are
        // unit vectors) skip their updates, which would subtract exact zeros.
        let bk = b[k];
        if bk != 0.0 {
            axpy(-bk, col_k, &mut b[k + 1..]);
        }
        for col_j in right.chunks_exact_mut(n) {
            let akj = col_j[k];
            if akj != 0.0 {
                axpy(-akj, col_k, &mut col_j[k + 1..]);
            }
        }
    }
    // Back substitution with U (upper triangle, column by column).
    for k in (0..n).rev() {
        let xk = b[k] / a[k * n + k];
        b[k] = xk;
        if xk != 0.0 {
            axpy(-xk, &a[k * n..k * n + k], &mut b[..k]);
        }
    }
    if b.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(LinalgError::singular(n))
    }
}
