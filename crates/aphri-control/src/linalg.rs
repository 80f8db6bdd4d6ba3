//! Adapters from nalgebra's contiguous matrices to the slice kernels of
//! [`aphri_linalg`] (products, Gram updates), and the slice copy
//! [`copy_into`]. The kernels themselves, and the one FMA policy, live in
//! `aphri_linalg`.

use aphri_linalg::{LinalgError, product};
use nalgebra::{DMatrix, DVector, Dim, IsContiguous, Matrix, RawStorage, RawStorageMut};

/// `dst <- src` for contiguous matrices of the same shape, as one slice copy
/// (nalgebra's `copy_from` goes element by element).
#[inline]
pub(crate) fn copy_into<R1, C1, S1, R2, C2, S2>(
    dst: &mut Matrix<f64, R1, C1, S1>,
    src: &Matrix<f64, R2, C2, S2>,
) where
    R1: Dim,
    C1: Dim,
    R2: Dim,
    C2: Dim,
    S1: RawStorageMut<f64, R1, C1> + IsContiguous,
    S2: RawStorage<f64, R2, C2> + IsContiguous,
{
    assert_eq!(dst.shape(), src.shape(), "copy_into: shapes differ");
    dst.as_mut_slice().copy_from_slice(src.as_slice());
}

/// `C = A B` for contiguous (column-major) matrices of any shapes, without
/// allocating ([`product::matmul`]); a size error if the shapes disagree.
#[inline]
pub(crate) fn matmul_into<R1, C1, S1, R2, C2, S2, R3, C3, S3>(
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
    c: &mut Matrix<f64, R3, C3, S3>,
) -> Result<(), LinalgError>
where
    R1: Dim,
    C1: Dim,
    R2: Dim,
    C2: Dim,
    R3: Dim,
    C3: Dim,
    S1: RawStorage<f64, R1, C1> + IsContiguous,
    S2: RawStorage<f64, R2, C2> + IsContiguous,
    S3: RawStorageMut<f64, R3, C3> + IsContiguous,
{
    let (m, inner, cols) = (a.nrows(), a.ncols(), b.ncols());
    if b.nrows() != inner {
        return Err(shape("matmul_into: rows of B", inner, b.nrows()));
    }
    if c.shape() != (m, cols) {
        return Err(shape("matmul_into: C", m * cols, c.len()));
    }
    product::matmul(a.as_slice(), b.as_slice(), c.as_mut_slice(), m, inner, cols)
}

/// `P += w E'E`, `f += w E'r` ([`product::add_gram`]) for the `n x n` `P`,
/// `E` the first `k` rows of the column-major `e` (leading dimension `ld`).
#[inline]
pub(crate) fn add_gram(
    p: &mut DMatrix<f64>,
    f: &mut DVector<f64>,
    e: &[f64],
    ld: usize,
    k: usize,
    r: &[f64],
    w: f64,
) -> Result<(), LinalgError> {
    let n = p.ncols();
    if p.nrows() != n || f.len() != n {
        return Err(shape("add_gram: P and f", n, f.len()));
    }
    product::add_gram(p.as_mut_slice(), f.as_mut_slice(), n, e, ld, k, r, w)
}

fn shape(what: &'static str, need: usize, got: usize) -> LinalgError {
    LinalgError::size(what, need, got)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn adapters_match_nalgebra_and_refuse_bad_shapes() {
        let a = DMatrix::from_fn(6, 9, |i, j| (i as f64 * 0.3 - j as f64 * 0.7).sin());
        let b = DMatrix::from_fn(9, 4, |i, j| (i as f64 + 2.0 * j as f64).cos());
        let mut c = DMatrix::from_element(6, 4, f64::NAN);
        matmul_into(&a, &b, &mut c).unwrap();
        assert!((c - &a * &b).norm() < 1e-13);
        let mut small = nalgebra::Matrix6x4::<f64>::zeros();
        matmul_into(&a, &b, &mut small).unwrap();
        assert!((small - &a * &b).norm() < 1e-13);
        assert!(matmul_into(&b, &a, &mut small).is_err());
        assert!(matmul_into(&a, &b, &mut DMatrix::zeros(6, 3)).is_err());
        let e = DMatrix::from_fn(7, 5, |i, j| ((i * 5 + j) as f64 * 0.37).sin());
        let r = DVector::from_fn(7, |i, _| (i as f64).cos());
        let mut p = DMatrix::from_element(5, 5, 1.0);
        let mut f = DVector::from_element(5, 2.0);
        add_gram(&mut p, &mut f, e.as_slice(), 7, 4, r.as_slice(), 0.5).unwrap();
        let e4 = e.rows(0, 4);
        let expect_p = DMatrix::from_element(5, 5, 1.0) + e4.transpose() * e4 * 0.5;
        let expect_f = DVector::from_element(5, 2.0) + e4.transpose() * r.rows(0, 4) * 0.5;
        assert!((p.clone() - expect_p).norm() < 1e-13);
        assert!((f - expect_f).norm() < 1e-13);
        assert_eq!(p.clone(), p.transpose());
        let mut f4 = DVector::zeros(4);
        assert!(add_gram(&mut p, &mut f4, e.as_slice(), 7, 4, r.as_slice(), 0.5).is_err());
    }
}
