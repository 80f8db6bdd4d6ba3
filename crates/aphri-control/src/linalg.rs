//! Small dense kernels on preallocated nalgebra buffers: an in-place Cholesky
//! factorization and its solves. They never allocate.

use nalgebra::{DMatrix, DVector, Dim, Matrix, RawStorage, RawStorageMut};

/// `A` is not (numerically) positive definite: pivot `index` was `pivot`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    /// Index of the failing pivot.
    pub index: usize,
    /// Its value before the square root.
    pub pivot: f64,
}

/// Overwrites the lower triangle of the square matrix `a` with its Cholesky
/// factor `L` (`A = L L'`); the strict upper triangle is left untouched.
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), NotPositiveDefinite> {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    let data = a.as_mut_slice();
    for j in 0..n {
        // Column j of L: a[j.., j] -= L[j.., 0..j] * L[j, 0..j]'.
        for k in 0..j {
            let ljk = data[k * n + j];
            if ljk != 0.0 {
                let (left, right) = data.split_at_mut(j * n);
                let col_k = &left[k * n + j..k * n + n];
                let col_j = &mut right[j..n];
                for (x, &l) in col_j.iter_mut().zip(col_k) {
                    *x -= l * ljk;
                }
            }
        }
        let pivot = data[j * n + j];
        if pivot.is_nan() || pivot <= 0.0 || pivot == f64::INFINITY {
            return Err(NotPositiveDefinite { index: j, pivot });
        }
        let d = pivot.sqrt();
        let inv = 1.0 / d;
        data[j * n + j] = d;
        for x in &mut data[j * n + j + 1..j * n + n] {
            *x *= inv;
        }
    }
    Ok(())
}

/// Solves `L L' x = b` in place for a vector `b`, with `L` from [`cholesky_in_place`].
pub fn cholesky_solve_vector(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    solve_column(l, b.as_mut_slice());
}

/// Solves `L L' X = B` in place, column by column.
pub fn cholesky_solve_matrix(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let n = l.nrows();
    for col in b.as_mut_slice().chunks_exact_mut(n) {
        solve_column(l, col);
    }
}

fn solve_column(l: &DMatrix<f64>, x: &mut [f64]) {
    let n = l.nrows();
    let data = l.as_slice();
    // Forward: L y = b (column-oriented).
    for j in 0..n {
        let yj = x[j] / data[j * n + j];
        x[j] = yj;
        if yj != 0.0 {
            for (xi, &lij) in x[j + 1..].iter_mut().zip(&data[j * n + j + 1..j * n + n]) {
                *xi -= lij * yj;
            }
        }
    }
    // Backward: L' x = y (row-oriented on L').
    for j in (0..n).rev() {
        let col = &data[j * n + j + 1..j * n + n];
        let dot: f64 = col.iter().zip(&x[j + 1..]).map(|(a, b)| a * b).sum();
        x[j] = (x[j] - dot) / data[j * n + j];
    }
}

/// `C = A B` for any shapes of nalgebra matrices, without allocating.
///
/// nalgebra's `mul_to` hands dynamic products to `matrixmultiply`, which
/// allocates packing buffers on each call; at the sizes of the control loop
/// (at most 32 x 32) a column-wise axpy loop is as fast and allocation-free.
pub fn matmul_into<R1, C1, S1, R2, C2, S2, R3, C3, S3>(
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
    c: &mut Matrix<f64, R3, C3, S3>,
) where
    R1: Dim,
    C1: Dim,
    R2: Dim,
    C2: Dim,
    R3: Dim,
    C3: Dim,
    S1: RawStorage<f64, R1, C1>,
    S2: RawStorage<f64, R2, C2>,
    S3: RawStorageMut<f64, R3, C3>,
{
    debug_assert_eq!(a.ncols(), b.nrows());
    debug_assert_eq!((c.nrows(), c.ncols()), (a.nrows(), b.ncols()));
    for j in 0..b.ncols() {
        for i in 0..c.nrows() {
            c[(i, j)] = 0.0;
        }
        for k in 0..a.ncols() {
            let bkj = b[(k, j)];
            if bkj != 0.0 {
                for i in 0..c.nrows() {
                    c[(i, j)] += a[(i, k)] * bkj;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn spd(n: usize, seed: &[f64]) -> DMatrix<f64> {
        let a = DMatrix::from_iterator(n, n, seed.iter().copied().cycle().take(n * n));
        a.transpose() * &a + DMatrix::identity(n, n) * 0.5
    }

    proptest! {
        #[test]
        fn cholesky_solves_match_nalgebra(
            n in 1usize..12,
            seed in proptest::collection::vec(-2.0f64..2.0, 144),
            rhs in proptest::collection::vec(-5.0f64..5.0, 12),
        ) {
            let a = spd(n, &seed);
            let mut l = a.clone();
            cholesky_in_place(&mut l).unwrap();
            let b = DVector::from_iterator(n, rhs.iter().copied().take(n));
            let mut x = b.clone();
            cholesky_solve_vector(&l, &mut x);
            let residual = (&a * &x - &b).norm();
            prop_assert!(residual < 1e-9 * (1.0 + b.norm()), "residual {}", residual);
            let reference = a.clone().cholesky().unwrap().solve(&b);
            prop_assert!((x - reference).norm() < 1e-8);
        }
    }

    #[test]
    fn matmul_into_matches_nalgebra() {
        let a = DMatrix::from_fn(6, 9, |i, j| (i as f64 * 0.3 - j as f64 * 0.7).sin());
        let b = DMatrix::from_fn(9, 4, |i, j| (i as f64 + 2.0 * j as f64).cos());
        let mut c = DMatrix::from_element(6, 4, f64::NAN);
        matmul_into(&a, &b, &mut c);
        assert!((c - &a * &b).norm() < 1e-13);
        let mut small = nalgebra::Matrix6x4::<f64>::zeros();
        matmul_into(&a, &b, &mut small);
        assert!((small - &a * &b).norm() < 1e-13);
    }

    #[test]
    fn indefinite_matrix_is_reported() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let err = cholesky_in_place(&mut a).unwrap_err();
        assert_eq!(err.index, 1);
        assert!(err.pivot < 0.0);
    }

    #[test]
    fn matrix_solve_solves_each_column() {
        let a = spd(5, &[0.3, -1.0, 0.7, 1.5, 0.1, -0.4, 0.9]);
        let mut l = a.clone();
        cholesky_in_place(&mut l).unwrap();
        let b = DMatrix::from_fn(5, 3, |i, j| (i as f64) - (j as f64) * 0.5);
        let mut x = b.clone();
        cholesky_solve_matrix(&l, &mut x);
        assert!((&a * &x - &b).norm() < 1e-10);
    }
}
