//! Products of small column-major matrices without allocating: `C = A B`
//! and the Gram update `P += w E'E`, `f += w E'r` of least-squares terms.

use crate::{LinalgError, check_ld, check_len, dot, mul_add, span};

/// `C = A B` for column-major `A` (`m x inner`), `B` (`inner x cols`) and
/// `C` (`m x cols`), all with leading dimension their row count.
///
/// (nalgebra's `mul_to` hands dynamic products to `matrixmultiply`, which
/// allocates packing buffers on each call; at the sizes of the control loop
/// a column-wise axpy loop is as fast and allocation-free.)
#[inline]
pub fn matmul(
    a: &[f64],
    b: &[f64],
    c: &mut [f64],
    m: usize,
    inner: usize,
    cols: usize,
) -> Result<(), LinalgError> {
    check_len("a", a.len(), m.saturating_mul(inner))?;
    check_len("b", b.len(), inner.saturating_mul(cols))?;
    check_len("c", c.len(), m.saturating_mul(cols))?;
    let (a, b, c) = (&a[..m * inner], &b[..inner * cols], &mut c[..m * cols]);
    if m == 0 || cols == 0 {
        return Ok(());
    }
    if inner == 0 {
        c.fill(0.0);
        return Ok(());
    }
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
            matmul_any(a, b, c, m, inner)
        ),
    }
    Ok(())
}

/// [`matmul_any`] with `A` (`M x K`) in a local array: each column of `C`
/// is a fully unrolled sum of the columns of `A` in the order of `k` (the
/// same sums as [`matmul_any`], which only skips exact zeros).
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
                s[i] = mul_add(bkj, cols[k][i], s[i]);
            }
        }
        cj.copy_from_slice(&s);
    }
}

fn matmul_sized<const M: usize>(a: &[f64], b: &[f64], c: &mut [f64], inner: usize) {
    matmul_any(a, b, c, M, inner)
}

#[inline(always)]
fn matmul_any(a: &[f64], b: &[f64], c: &mut [f64], m: usize, inner: usize) {
    for (cj, bj) in c.chunks_exact_mut(m).zip(b.chunks_exact(inner)) {
        cj.fill(0.0);
        for (k, &bkj) in bj.iter().enumerate() {
            if bkj != 0.0 {
                crate::axpy(bkj, &a[k * m..(k + 1) * m], cj);
            }
        }
    }
}

/// `P += w E'E` and `f += w E'r` for the column-major `n x n` matrix `p`,
/// the `n`-vector `f`, `E` the first `k` rows of the column-major `e`
/// (leading dimension `ld`, `n` columns) and `r` of at least `k` entries.
/// `P` stays exactly symmetric if it was.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn add_gram(
    p: &mut [f64],
    f: &mut [f64],
    n: usize,
    e: &[f64],
    ld: usize,
    k: usize,
    r: &[f64],
    w: f64,
) -> Result<(), LinalgError> {
    check_len("p", p.len(), n.saturating_mul(n))?;
    check_len("f", f.len(), n)?;
    check_ld("e", ld, k)?;
    check_len("e", e.len(), span(ld, k, n))?;
    check_len("r", r.len(), k)?;
    let (p, f) = (&mut p[..n * n], &mut f[..n]);
    // The square case (joint-space terms) and six rows (task-space terms,
    // base rows) get a copy with both sizes fixed; others fix the row count.
    macro_rules! square_or_six {
        ($($n:literal)*; $($m:literal)*) => {
            match (n, k) {
                $(($n, $n) => gram_fixed::<$n, $n>(p, f, e, ld, r, w),)*
                $(($m, 6) => gram_fixed::<$m, 6>(p, f, e, ld, r, w),)*
                _ => with_size!(k, gram_sized(p, f, e, ld, r, w), gram_any(p, f, e, ld, k, r, w)),
            }
        };
    }
    square_or_six!(6 7 8 9 10 11 12; 7 8 9 10 11 12);
    Ok(())
}

/// [`gram_any`] with both sizes fixed: `E` (`K x N`) is transposed into a
/// local array so that column `j` of `E'E` is a sum over `q` of rows of `E`
/// scaled by `E[q][j]`, vectorized across the column. Every entry is a plain
/// sequential sum over `q` (products commute exactly), so `P_ij = P_ji`
/// exactly without mirroring; it equals [`gram_any`]'s dot products (two
/// partial sums) to rounding.
///
/// The one exception to the FMA policy: the column sums are a multiply and
/// an add whatever the feature `fma` (the final scaling by `w` follows the
/// policy). LLVM vectorizes this form across the column but leaves the
/// fused one scalar and rolled (x86-64-v3, `unroll-threshold=1000`: 729
/// multiply-adds of the 9 x 9 case as 180 scalar FMAs in loops instead of
/// 140 + 140 four-wide multiplies and adds), which cost the controller's
/// QP construction a fifth more instructions in the `fma` build.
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
        f[i] = mul_add(w, s[i], f[i]);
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
            p_j[i] = mul_add(w, s[i], p_j[i]);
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
    gram_any(p, f, e, ld, K, r, w)
}

/// The run-time Gram update: the upper triangle by dot products, mirrored.
#[inline(always)]
fn gram_any(p: &mut [f64], f: &mut [f64], e: &[f64], ld: usize, k: usize, r: &[f64], w: f64) {
    let n = f.len();
    let r = &r[..k];
    for a in 0..n {
        let col_a = &e[a * ld..a * ld + k];
        f[a] = mul_add(w, dot(col_a, r), f[a]);
        for b in a..n {
            let v = w * dot(col_a, &e[b * ld..b * ld + k]);
            p[b * n + a] += v;
            if b != a {
                p[a * n + b] += v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The run-time Gram kernel against the fixed one, for sizes neither
    /// fixed copy covers (`k` neither `n` nor 6).
    #[test]
    fn run_time_gram_is_symmetric() {
        let (n, k, ld) = (4, 3, 5);
        let e: Vec<f64> = (0..ld * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let r = [0.5, -1.0, 2.0];
        let mut p = vec![0.0; n * n];
        let mut f = vec![1.0; n];
        add_gram(&mut p, &mut f, n, &e, ld, k, &r, 0.5).unwrap();
        for i in 0..n {
            for j in 0..n {
                assert_eq!(p[j * n + i], p[i * n + j]);
                let want: f64 = 0.5 * (0..k).map(|q| e[i * ld + q] * e[j * ld + q]).sum::<f64>();
                assert!((p[j * n + i] - want).abs() < 1e-14);
            }
        }
        assert!(add_gram(&mut p, &mut f, n, &e, 2, k, &r, 0.5).is_err());
        assert!(add_gram(&mut p, &mut f, n, &e[..17], ld, k, &r, 0.5).is_err());
        assert!(matmul(&e, &r, &mut f, 4, 3, 2).is_err());
    }
}
