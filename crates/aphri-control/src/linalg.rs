//! Small dense kernels on preallocated nalgebra buffers: an in-place Cholesky
//! factorization and its solves, products and Gram updates. They never
//! allocate and run down contiguous columns.
//!
//! Each kernel has one implementation, `#[inline(always)]` and written for a
//! run-time size; for the sizes of the control loop (6 to 12) it is also
//! instantiated with the size as a compile-time constant (`with_size!`), so
//! that the compiler unrolls the short loops and drops their bounds checks.
//! Other sizes take the run-time version (same results, slower).

// The kernels index several arrays with one loop variable, as the equations do.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector, Dim, IsContiguous, Matrix, RawStorage, RawStorageMut};

/// `A` is not (numerically) positive definite: pivot `index` was `pivot`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    /// Index of the failing pivot.
    pub index: usize,
    /// Its value before the square root.
    pub pivot: f64,
}

/// Calls `$kernel::<N>(args)` with `N = $n` for sizes 6 to 12, else `$fallback`.
macro_rules! with_size {
    ($n:expr, $kernel:ident ( $($arg:expr),* ), $fallback:expr) => {
        match $n {
            6 => $kernel::<6>($($arg),*),
            7 => $kernel::<7>($($arg),*),
            8 => $kernel::<8>($($arg),*),
            9 => $kernel::<9>($($arg),*),
            10 => $kernel::<10>($($arg),*),
            11 => $kernel::<11>($($arg),*),
            12 => $kernel::<12>($($arg),*),
            _ => $fallback,
        }
    };
}

/// Overwrites the square matrix `a` with its Cholesky factor `A = L L'`:
/// the strict lower triangle holds `L`, the strict upper triangle `L'` (so
/// that both triangular solves run down contiguous columns) and the diagonal
/// `1 / L_jj` (so that the solves multiply instead of dividing on their
/// critical path).
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), NotPositiveDefinite> {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    let data = a.as_mut_slice();
    with_size!(n, cholesky_sized(data), cholesky_impl(data, n))
}

/// [`cholesky_impl`] on a local `N x N` array (column-major, `a[col][row]`):
/// with every index a compile-time bound, the loops unroll and keep the
/// factor in registers and L1.
fn cholesky_sized<const N: usize>(data: &mut [f64]) -> Result<(), NotPositiveDefinite> {
    let data = &mut data[..N * N];
    let mut a = [[0.0; N]; N];
    for (col, chunk) in a.iter_mut().zip(data.chunks_exact(N)) {
        col.copy_from_slice(chunk);
    }
    // Left-looking (measured fewer instructions than right-looking here).
    // The column updates run over the whole column, not only rows `j..N`:
    // constant-length loops vectorize without remainders, and entry `i` of
    // a column only ever combines entries `i` of earlier columns, so the
    // extra work above the diagonal never reaches the factor (it is
    // overwritten by the mirror below). The factor is bit for bit the one of
    // the triangular loops.
    for j in 0..N {
        for k in 0..j {
            let ljk = a[k][j];
            let (done, rest) = a.split_at_mut(j);
            let (col_k, col_j) = (&done[k], &mut rest[0]);
            for i in 0..N {
                col_j[i] -= ljk * col_k[i];
            }
        }
        let pivot = a[j][j];
        if pivot.is_nan() || pivot <= 0.0 || pivot == f64::INFINITY {
            return Err(NotPositiveDefinite { index: j, pivot });
        }
        let inv = 1.0 / pivot.sqrt();
        for i in 0..N {
            a[j][i] *= inv;
        }
        a[j][j] = inv;
    }
    for (c, chunk) in data.chunks_exact_mut(N).enumerate() {
        for (r, v) in chunk.iter_mut().enumerate() {
            *v = if r >= c { a[c][r] } else { a[r][c] };
        }
    }
    Ok(())
}

#[inline(always)]
fn cholesky_impl(data: &mut [f64], n: usize) -> Result<(), NotPositiveDefinite> {
    let data = &mut data[..n * n];
    for j in 0..n {
        // Column j of L: a[j.., j] -= L[j.., 0..j] * L[j, 0..j]' (left-looking).
        let (left, right) = data.split_at_mut(j * n);
        let col_j = &mut right[j..n];
        for k in 0..j {
            let ljk = left[k * n + j];
            axpy(-ljk, &left[k * n + j..k * n + n], col_j);
        }
        let pivot = col_j[0];
        if pivot.is_nan() || pivot <= 0.0 || pivot == f64::INFINITY {
            return Err(NotPositiveDefinite { index: j, pivot });
        }
        let inv = 1.0 / pivot.sqrt();
        col_j[0] = inv;
        for x in &mut col_j[1..] {
            *x *= inv;
        }
        // Mirror column j of L into row j of the upper triangle.
        for i in (j + 1)..n {
            data[i * n + j] = data[j * n + i];
        }
    }
    Ok(())
}

/// `dst <- src` for contiguous matrices of the same shape, as one slice copy
/// (nalgebra's `copy_from` goes element by element).
#[inline]
pub fn copy_into<R1, C1, S1, R2, C2, S2>(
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

/// Solves `L L' x = b` in place for a vector `b`, with the factor of [`cholesky_in_place`].
pub fn cholesky_solve_vector(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    let (l, x) = (l.as_slice(), b.as_mut_slice());
    with_size!(n, solve_sized(l, x), solve_impl(l, x, n))
}

/// Solves `L L' X = B` in place. The right-hand sides advance together, so
/// their independent substitution chains overlap.
pub fn cholesky_solve_matrix(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let n = l.nrows();
    let (l, x) = (l.as_slice(), b.as_mut_slice());
    with_size!(n, solve_sized(l, x), solve_impl(l, x, n))
}

/// [`solve_impl`] with the dimension fixed and one right-hand side at a time
/// in registers; the factor is read in place (its indices are constants
/// after unrolling, so no bounds checks remain). (Blocks of four right-hand
/// sides side by side were measured slower: the gathers cost more than the
/// overlap gains.)
fn solve_sized<const N: usize>(l: &[f64], x: &mut [f64]) {
    let f = &l[..N * N];
    for chunk in x.chunks_exact_mut(N) {
        let mut v = [0.0; N];
        v.copy_from_slice(chunk);
        for j in 0..N {
            let xj = v[j] * f[j * N + j];
            v[j] = xj;
            for i in (j + 1)..N {
                v[i] -= f[j * N + i] * xj;
            }
        }
        for j in (0..N).rev() {
            let xj = v[j] * f[j * N + j];
            v[j] = xj;
            for i in 0..j {
                v[i] -= f[j * N + i] * xj;
            }
        }
        chunk.copy_from_slice(&v);
    }
}

#[inline(always)]
fn solve_impl(l: &[f64], x: &mut [f64], n: usize) {
    let l = &l[..n * n];
    // Forward, L y = b: column j of L below the diagonal.
    for j in 0..n {
        let inv = l[j * n + j];
        let below = &l[j * n + j + 1..j * n + n];
        for col in x.chunks_exact_mut(n) {
            let xj = col[j] * inv;
            col[j] = xj;
            // Right-hand sides often start with zeros (the joint columns of G).
            if xj != 0.0 {
                axpy(-xj, below, &mut col[j + 1..]);
            }
        }
    }
    // Backward, L' x = y: column j of L' above the diagonal.
    for j in (0..n).rev() {
        let inv = l[j * n + j];
        let above = &l[j * n..j * n + j];
        for col in x.chunks_exact_mut(n) {
            let xj = col[j] * inv;
            col[j] = xj;
            axpy(-xj, above, &mut col[..j]);
        }
    }
}

/// `trace(A^-1)` from the factor of [`cholesky_in_place`]: with
/// `A^-1 = L^-T L^-1` it is the squared Frobenius norm of `L^-1`, computed
/// column by column by forward substitution in `work` (at least `n` long).
pub fn cholesky_inverse_trace(l: &DMatrix<f64>, work: &mut [f64]) -> f64 {
    let n = l.nrows();
    let l = l.as_slice();
    with_size!(
        n,
        inverse_trace_sized(l, work),
        inverse_trace_impl(l, work, n)
    )
}

fn inverse_trace_sized<const N: usize>(l: &[f64], _work: &mut [f64]) -> f64 {
    let mut f = [[0.0; N]; N];
    for (col, chunk) in f.iter_mut().zip(l[..N * N].chunks_exact(N)) {
        col.copy_from_slice(chunk);
    }
    let mut total = 0.0;
    for i in 0..N {
        let mut x = [0.0; N];
        x[i] = 1.0;
        for j in i..N {
            let xj = x[j] * f[j][j];
            x[j] = xj;
            total += xj * xj;
            for r in (j + 1)..N {
                x[r] -= f[j][r] * xj;
            }
        }
    }
    total
}

#[inline(always)]
fn inverse_trace_impl(l: &[f64], work: &mut [f64], n: usize) -> f64 {
    let l = &l[..n * n];
    let x = &mut work[..n];
    let mut total = 0.0;
    for i in 0..n {
        x.fill(0.0);
        x[i] = 1.0;
        for j in i..n {
            let xj = x[j] * l[j * n + j];
            x[j] = xj;
            axpy(-xj, &l[j * n + j + 1..j * n + n], &mut x[j + 1..]);
        }
        total += x[i..].iter().map(|v| v * v).sum::<f64>();
    }
    total
}

/// `y += alpha x` on slices of equal length.
#[inline(always)]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Dot product of two slices of equal length, four partial sums.
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `P += w E'E` and `f += w E'r`, where `E` is the first `k` rows of the
/// column-major matrix `e` (leading dimension `ld`, as many columns as `P`)
/// and `r` has at least `k` entries. Only the upper triangle is computed,
/// then mirrored, so `P` stays exactly symmetric.
pub fn add_gram(
    p: &mut DMatrix<f64>,
    f: &mut DVector<f64>,
    e: &[f64],
    ld: usize,
    k: usize,
    r: &[f64],
    w: f64,
) {
    let n = p.ncols();
    assert!(e.len() >= ld * n && k <= ld && r.len() >= k && f.len() == n);
    let (p, f) = (p.as_mut_slice(), f.as_mut_slice());
    // The square case (joint-space terms) and six rows (task-space terms,
    // base rows) get a copy with both sizes fixed; others fix the row count.
    macro_rules! square_or_six {
        ($($n:literal)*; $($m:literal)*) => {
            match (n, k) {
                $(($n, $n) => gram_fixed::<$n, $n>(p, f, e, ld, r, w),)*
                $(($m, 6) => gram_fixed::<$m, 6>(p, f, e, ld, r, w),)*
                _ => with_size!(k, gram_sized(p, f, e, ld, r, w), gram_impl(p, f, e, ld, k, r, w)),
            }
        };
    }
    square_or_six!(6 7 8 9 10 11 12; 7 8 9 10 11 12)
}

/// [`gram_impl`] with both sizes fixed: `E` (`K x N`) is transposed into a
/// local array so that column `j` of `E'E` is a sum over `q` of rows of `E`
/// scaled by `E[q][j]`, vectorized across the column. Every entry is a plain
/// sequential sum over `q` (products commute exactly), so `P_ij = P_ji`
/// exactly without mirroring; it equals [`gram_impl`]'s dot products (four
/// partial sums) to rounding.
fn gram_fixed<const N: usize, const K: usize>(
    p: &mut [f64],
    f: &mut [f64],
    e: &[f64],
    ld: usize,
    r: &[f64],
    w: f64,
) {
    let mut t = [[0.0; N]; K];
    for i in 0..N {
        let col = &e[i * ld..i * ld + K];
        for q in 0..K {
            t[q][i] = col[q];
        }
    }
    let r = &r[..K];
    let (p, f) = (&mut p[..N * N], &mut f[..N]);
    let mut s = [0.0; N];
    for q in 0..K {
        for i in 0..N {
            s[i] += t[q][i] * r[q];
        }
    }
    for i in 0..N {
        f[i] += w * s[i];
    }
    for (j, p_j) in p.chunks_exact_mut(N).enumerate() {
        let mut s = [0.0; N];
        for q in 0..K {
            let e_qj = t[q][j];
            for i in 0..N {
                s[i] += t[q][i] * e_qj;
            }
        }
        for i in 0..N {
            p_j[i] += w * s[i];
        }
    }
}

fn gram_sized<const K: usize>(
    p: &mut [f64],
    f: &mut [f64],
    e: &[f64],
    ld: usize,
    r: &[f64],
    w: f64,
) {
    gram_impl(p, f, e, ld, K, r, w)
}

#[inline(always)]
fn gram_impl(p: &mut [f64], f: &mut [f64], e: &[f64], ld: usize, k: usize, r: &[f64], w: f64) {
    let n = f.len();
    let r = &r[..k];
    for a in 0..n {
        let col_a = &e[a * ld..a * ld + k];
        f[a] += w * dot(col_a, r);
        for b in a..n {
            let v = w * dot(col_a, &e[b * ld..b * ld + k]);
            p[b * n + a] += v;
            if b != a {
                p[a * n + b] += v;
            }
        }
    }
}

/// `C = A B` for contiguous (column-major) nalgebra matrices of any
/// shapes, without allocating.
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
    S1: RawStorage<f64, R1, C1> + IsContiguous,
    S2: RawStorage<f64, R2, C2> + IsContiguous,
    S3: RawStorageMut<f64, R3, C3> + IsContiguous,
{
    let (m, inner, cols) = (a.nrows(), a.ncols(), b.ncols());
    assert_eq!(inner, b.nrows());
    assert_eq!((c.nrows(), c.ncols()), (m, cols));
    let (a, b, c) = (a.as_slice(), b.as_slice(), c.as_mut_slice());
    // Six rows (J times something, the usual case) get a copy with both the
    // row count and the inner dimension fixed.
    match (m, inner) {
        (6, 6) => matmul_fixed::<6, 6>(a, b, c),
        (6, 7) => matmul_fixed::<6, 7>(a, b, c),
        (6, 8) => matmul_fixed::<6, 8>(a, b, c),
        (6, 9) => matmul_fixed::<6, 9>(a, b, c),
        (6, 10) => matmul_fixed::<6, 10>(a, b, c),
        (6, 11) => matmul_fixed::<6, 11>(a, b, c),
        (6, 12) => matmul_fixed::<6, 12>(a, b, c),
        _ => with_size!(
            m,
            matmul_sized(a, b, c, inner),
            matmul_impl(a, b, c, m, inner)
        ),
    }
}

/// [`matmul_impl`] with `A` (`M x K`) in a local array: each column of `C`
/// is a fully unrolled sum of the columns of `A` in the order of `k` (the
/// same sums as [`matmul_impl`], which only skips exact zeros).
fn matmul_fixed<const M: usize, const K: usize>(a: &[f64], b: &[f64], c: &mut [f64]) {
    let mut cols = [[0.0; M]; K];
    for (col, chunk) in cols.iter_mut().zip(a[..M * K].chunks_exact(M)) {
        col.copy_from_slice(chunk);
    }
    for (cj, bj) in c.chunks_exact_mut(M).zip(b.chunks_exact(K)) {
        let mut s = [0.0; M];
        for k in 0..K {
            let bkj = bj[k];
            for i in 0..M {
                s[i] += bkj * cols[k][i];
            }
        }
        cj.copy_from_slice(&s);
    }
}

fn matmul_sized<const M: usize>(a: &[f64], b: &[f64], c: &mut [f64], inner: usize) {
    matmul_impl(a, b, c, M, inner)
}

#[inline(always)]
fn matmul_impl(a: &[f64], b: &[f64], c: &mut [f64], m: usize, inner: usize) {
    for (cj, bj) in c.chunks_exact_mut(m).zip(b.chunks_exact(inner)) {
        cj.fill(0.0);
        for (k, &bkj) in bj.iter().enumerate() {
            if bkj != 0.0 {
                axpy(bkj, &a[k * m..(k + 1) * m], cj);
            }
        }
    }
}

/// Solves `A x = b` in place by Gaussian elimination with partial (row)
/// pivoting: `a` (square, column-major, overwritten by the elimination) and
/// `b` (overwritten by `x`). Returns `false`, with `b` unspecified, if a
/// pivot is zero or not finite (`A` singular to working precision).
pub fn lu_solve_in_place(a: &mut [f64], b: &mut [f64]) -> bool {
    let n = b.len();
    debug_assert_eq!(a.len(), n * n);
    with_size!(n, lu_solve_sized(a, b), lu_solve_impl(a, b, n))
}

fn lu_solve_sized<const N: usize>(a: &mut [f64], b: &mut [f64]) -> bool {
    lu_solve_impl(&mut a[..N * N], &mut b[..N], N)
}

#[inline(always)]
fn lu_solve_impl(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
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
        if !(best > 0.0 && best.is_finite()) {
            return false;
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
    b.iter().all(|v| v.is_finite())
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

    proptest! {
        /// The size-fixed factorization (whole-column updates) gives the
        /// run-time one's factor bit for bit.
        #[test]
        fn fixed_and_generic_cholesky_agree_bitwise(
            n in 6usize..=12,
            seed in proptest::collection::vec(-2.0f64..2.0, 144),
        ) {
            let a = spd(n, &seed);
            let mut fixed = a.clone();
            cholesky_in_place(&mut fixed).unwrap();
            let mut generic = a.clone();
            cholesky_impl(generic.as_mut_slice(), n).unwrap();
            prop_assert_eq!(fixed, generic);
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
        // Every fixed (6, inner) copy and a run-time size, against nalgebra.
        for inner in 5..=13 {
            let a = DMatrix::from_fn(6, inner, |i, j| ((i * inner + j) as f64 * 0.41).cos());
            let b = DMatrix::from_fn(inner, 3, |i, j| (i as f64 - j as f64 * 0.3).sin());
            let mut c = DMatrix::from_element(6, 3, f64::NAN);
            matmul_into(&a, &b, &mut c);
            assert!((c - &a * &b).norm() < 1e-13, "inner {inner}");
        }
    }

    proptest! {
        /// The size-fixed Gram kernel (column sums, vectorized across the
        /// column) adds each entry's terms in index order, like a plain
        /// sequential dot product: equal to that bit for bit, hence exactly
        /// symmetric, and equal to the run-time kernel (two partial sums) to
        /// rounding.
        #[test]
        fn fixed_gram_is_the_sequential_sum(
            n in 6usize..=12,
            six in proptest::bool::ANY,
            seed in proptest::collection::vec(-3.0f64..3.0, 144),
            w in 0.1f64..10.0,
        ) {
            let k = if six { 6 } else { n };
            let e: Vec<f64> = seed.iter().copied().cycle().take(k * n).collect();
            let r: Vec<f64> = seed.iter().rev().copied().take(k).collect();
            let start = DMatrix::from_fn(n, n, |i, j| ((i + j) as f64).sin());
            let mut p_fixed = start.clone();
            let mut f_fixed = DVector::from_element(n, 0.25);
            add_gram(&mut p_fixed, &mut f_fixed, &e, k, k, &r, w);
            let sequential = |a: usize, b: &[f64]| {
                (0..k).fold(0.0, |s, q| s + e[a * k + q] * b[q])
            };
            let p_seq = DMatrix::from_fn(n, n, |i, j| {
                start[(i, j)] + w * sequential(i, &e[j * k..j * k + k])
            });
            let f_seq = DVector::from_fn(n, |i, _| 0.25 + w * sequential(i, &r));
            prop_assert_eq!(&p_fixed, &p_seq);
            prop_assert_eq!(&f_fixed, &f_seq);
            prop_assert_eq!(&p_fixed, &p_fixed.transpose());
            let mut p_any = start.clone();
            let mut f_any = DVector::from_element(n, 0.25);
            gram_impl(p_any.as_mut_slice(), f_any.as_mut_slice(), &e, k, k, &r, w);
            let scale = 1.0 + p_any.norm() + f_any.norm();
            prop_assert!((&p_fixed - &p_any).norm() < 1e-13 * scale);
            prop_assert!((&f_fixed - &f_any).norm() < 1e-13 * scale);
        }
    }

    #[test]
    fn gram_update_matches_the_definition() {
        let e = DMatrix::from_fn(7, 5, |i, j| ((i * 5 + j) as f64 * 0.37).sin());
        let r = DVector::from_fn(7, |i, _| (i as f64).cos());
        let mut p = DMatrix::from_element(5, 5, 1.0);
        let mut f = DVector::from_element(5, 2.0);
        add_gram(&mut p, &mut f, e.as_slice(), 7, 4, r.as_slice(), 0.5);
        let e4 = e.rows(0, 4);
        let expect_p = DMatrix::from_element(5, 5, 1.0) + e4.transpose() * e4 * 0.5;
        let expect_f = DVector::from_element(5, 2.0) + e4.transpose() * r.rows(0, 4) * 0.5;
        assert!((p.clone() - expect_p).norm() < 1e-13);
        assert!((f - expect_f).norm() < 1e-13);
        assert_eq!(p.clone(), p.transpose());
        let a: Vec<f64> = (0..11).map(|i| i as f64 * 0.5).collect();
        let b: Vec<f64> = (0..11).map(|i| 1.0 - i as f64).collect();
        let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - naive).abs() < 1e-12);
    }

    #[test]
    fn inverse_trace_matches_the_explicit_inverse() {
        let a = spd(6, &[0.3, -1.0, 0.7, 1.5, 0.1, -0.4, 0.9, 0.2]);
        let mut l = a.clone();
        cholesky_in_place(&mut l).unwrap();
        let mut work = [0.0; 6];
        let trace = cholesky_inverse_trace(&l, &mut work);
        let expect = a.try_inverse().unwrap().trace();
        assert!((trace - expect).abs() < 1e-10 * expect);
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

    proptest! {
        #[test]
        fn lu_solve_matches_nalgebra(
            n in 1usize..14,
            seed in proptest::collection::vec(-2.0f64..2.0, 200),
        ) {
            // A well-conditioned non-symmetric matrix with a permuted
            // dominant part, so that pivoting is exercised.
            let a = DMatrix::from_fn(n, n, |i, j| {
                let base = seed[(i * 13 + j * 7) % seed.len()];
                if (i + 1) % n == j { base + 4.0 } else { base * 0.3 }
            });
            let b = DVector::from_fn(n, |i, _| seed[(i * 5 + 3) % seed.len()]);
            let expect = a.clone().lu().solve(&b).unwrap();
            let mut work = a.clone();
            let mut x = b.clone();
            prop_assert!(lu_solve_in_place(work.as_mut_slice(), x.as_mut_slice()));
            prop_assert!((&x - &expect).norm() <= 1e-10 * (1.0 + expect.norm()));
            prop_assert!((&a * &x - &b).norm() <= 1e-10 * (1.0 + b.norm()));
        }
    }

    #[test]
    fn lu_solve_reports_a_singular_matrix() {
        let mut a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0]);
        let mut b = DVector::from_row_slice(&[1.0, 2.0, 3.0]);
        assert!(!lu_solve_in_place(a.as_mut_slice(), b.as_mut_slice()));
        let mut a = DMatrix::from_element(2, 2, f64::NAN);
        let mut b = DVector::from_element(2, 1.0);
        assert!(!lu_solve_in_place(a.as_mut_slice(), b.as_mut_slice()));
    }
}
