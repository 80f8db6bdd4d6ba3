//! Dense Cholesky kernels on flat, preallocated buffers.
//!
//! A factor `L` (lower triangular, `S = L L'`) of dimension `k` is stored row
//! by row in a slice with leading dimension `ld >= k`: row `i` is
//! `l[i * ld .. i * ld + i + 1]`, diagonal last. Rows are contiguous, so the
//! forward solve and the factorization are dot products over slices and the
//! backward solve is a sequence of `axpy`s: no per-element bounds checks in
//! the inner loops and no allocation. The active-set solver updates these
//! factors when a constraint enters or leaves ([`delete`], [`rank1_update`],
//! [`rank1_downdate`], appending a row); PSFL uses [`factor`] and [`solve`].
//!
//! The kernels panic only on buffers smaller than the dimensions they are
//! given, which callers size once at set-up.

/// `sum_i a_i b_i` over the common length.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four partial sums break the dependency chain; the order is fixed, so
    // results are deterministic.
    let mut s = [0.0_f64; 4];
    let (a4, a1) = a.split_at(a.len() & !3);
    let (b4, b1) = b.split_at(a4.len().min(b.len()));
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let tail: f64 = a1.iter().zip(b1).map(|(x, y)| x * y).sum();
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// Bitwise equality of two slices of the same length, without early exit so
/// that it vectorizes (a scalar float compare of 81 entries cost more than
/// the rest of an f-only solve). `-0.0` and `0.0` differ, which is harmless
/// for its use: detecting an unchanged `P` to skip a factorization.
#[inline]
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut acc = [0u64; 4];
    let (a4, a1) = a.split_at(a.len() & !3);
    let (b4, b1) = b.split_at(a4.len());
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        acc[0] |= x[0].to_bits() ^ y[0].to_bits();
        acc[1] |= x[1].to_bits() ^ y[1].to_bits();
        acc[2] |= x[2].to_bits() ^ y[2].to_bits();
        acc[3] |= x[3].to_bits() ^ y[3].to_bits();
    }
    let tail = a1
        .iter()
        .zip(b1)
        .fold(0u64, |t, (x, y)| t | (x.to_bits() ^ y.to_bits()));
    (acc[0] | acc[1] | acc[2] | acc[3] | tail) == 0
}

/// `y += alpha x` over the common length.
#[inline]
pub fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Factors the symmetric `n x n` matrix `p` (column-major; by symmetry its
/// columns are read as rows) into `l` (leading dimension `n`) and the
/// reciprocals of the diagonal into `dinv`. Returns `false` if a pivot is not
/// positive or not finite, i.e. `p` is not numerically positive definite.
pub fn factor(p: &[f64], n: usize, l: &mut [f64], dinv: &mut [f64]) -> bool {
    for i in 0..n {
        // Column i of P equals row i by symmetry: contiguous.
        let p_row = &p[i * n..i * n + n];
        let (done, rest) = l.split_at_mut(i * n);
        let row = &mut rest[..=i];
        for j in 0..i {
            let lj = &done[j * n..j * n + j];
            let s = p_row[j] - dot(&row[..j], lj);
            row[j] = s * dinv[j];
        }
        let d = p_row[i] - dot(&row[..i], &row[..i]);
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let r = d.sqrt();
        row[i] = r;
        dinv[i] = 1.0 / r;
    }
    true
}

/// Factors the principal submatrix `P[idx, idx]` of the symmetric column-major
/// `n x n` matrix `p` into `l` (leading dimension `ld`, dimension
/// `idx.len()`) and `dinv`. Returns `false` if it is not numerically positive
/// definite.
pub fn factor_gathered(
    p: &[f64],
    n: usize,
    idx: &[usize],
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> bool {
    for (i, &gi) in idx.iter().enumerate() {
        let p_col = &p[gi * n..gi * n + n];
        let (done, rest) = l.split_at_mut(i * ld);
        let row = &mut rest[..=i];
        for (j, &gj) in idx[..i].iter().enumerate() {
            let lj = &done[j * ld..j * ld + j];
            let s = p_col[gj] - dot(&row[..j], lj);
            row[j] = s * dinv[j];
        }
        let d = p_col[gi] - dot(&row[..i], &row[..i]);
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let r = d.sqrt();
        row[i] = r;
        dinv[i] = 1.0 / r;
    }
    true
}

/// `dinv[i] = 1 / L[i][i]` for `i` in `from..k` (after an update of `L`).
pub fn reciprocals(l: &[f64], ld: usize, from: usize, k: usize, dinv: &mut [f64]) {
    for i in from..k {
        dinv[i] = 1.0 / l[i * ld + i];
    }
}

/// `x <- L^{-1} x` for the leading `k` entries of `x` (`dinv`: reciprocal diagonal).
#[inline]
pub fn forward(l: &[f64], ld: usize, dinv: &[f64], k: usize, x: &mut [f64]) {
    for i in 0..k {
        let row = &l[i * ld..i * ld + i];
        let (head, tail) = x.split_at_mut(i);
        tail[0] = (tail[0] - dot(row, head)) * dinv[i];
    }
}

/// `x <- L^{-T} x` for the leading `k` entries of `x` (`dinv`: reciprocal diagonal).
#[inline]
pub fn backward(l: &[f64], ld: usize, dinv: &[f64], k: usize, x: &mut [f64]) {
    for i in (0..k).rev() {
        let row = &l[i * ld..i * ld + i];
        let (head, tail) = x.split_at_mut(i);
        let xi = tail[0] * dinv[i];
        tail[0] = xi;
        axpy(-xi, row, head);
    }
}

/// `x <- (L L')^{-1} x` with a factor of dimension `n`, leading dimension `n`.
pub fn solve(l: &[f64], dinv: &[f64], n: usize, x: &mut [f64]) {
    forward(l, n, dinv, n, x);
    backward(l, n, dinv, n, x);
}

/// Removes index `p` from the factored matrix `S = L L'` (dimension `k`),
/// leaving the factor of `S` without row and column `p` in the leading
/// `k - 1` rows (O(k^2) Givens rotations, no refactorization).
///
/// If `v` is given as `(buffer, ld_v, ncols)`, the same rotations are applied
/// to the rows `0..k` of the column-major matrix `V = L^{-1} X` (its columns
/// are `ncols` vectors of length `k`): afterwards rows `0..k-1` hold
/// `L_new^{-1} X_new` (row `p` of `X` removed) and row `k - 1` holds the part
/// `w` with `V_old' V_old = V_new' V_new + w w'`.
pub fn delete(
    l: &mut [f64],
    ld: usize,
    k: usize,
    p: usize,
    mut v: Option<(&mut [f64], usize, usize)>,
) {
    // Drop row p: row i (old i + 1) now has entries 0..=i+1.
    for i in p..k.saturating_sub(1) {
        let src = (i + 1) * ld;
        l.copy_within(src..src + i + 2, i * ld);
    }
    for i in p..k.saturating_sub(1) {
        let a = l[i * ld + i];
        let b = l[i * ld + i + 1];
        let r = a.hypot(b);
        let (c, s) = if r > 0.0 { (a / r, b / r) } else { (1.0, 0.0) };
        l[i * ld + i] = r;
        l[i * ld + i + 1] = 0.0;
        for q in (i + 1)..(k - 1) {
            let row = &mut l[q * ld + i..q * ld + i + 2];
            let (x, y) = (row[0], row[1]);
            row[0] = c * x + s * y;
            row[1] = c * y - s * x;
        }
        if let Some((vb, ldv, ncols)) = v.as_mut() {
            for col in vb.chunks_exact_mut(*ldv).take(*ncols) {
                let pair = &mut col[i..i + 2];
                let (x, y) = (pair[0], pair[1]);
                pair[0] = c * x + s * y;
                pair[1] = c * y - s * x;
            }
        }
    }
}

/// `L <- chol(L L' + w w')` in place (dimension `k`); `w` is overwritten.
pub fn rank1_update(l: &mut [f64], ld: usize, k: usize, w: &mut [f64]) {
    for j in 0..k {
        let ljj = l[j * ld + j];
        let wj = w[j];
        let r = ljj.hypot(wj);
        let c = r / ljj;
        let s = wj / ljj;
        l[j * ld + j] = r;
        for i in (j + 1)..k {
            let lij = (l[i * ld + j] + s * w[i]) / c;
            l[i * ld + j] = lij;
            w[i] = c * w[i] - s * lij;
        }
    }
}

/// `L <- chol(L L' - w w')` in place (dimension `k`); `w` is overwritten.
/// Returns `false` (and leaves `L` partly modified) if the result would not be
/// positive definite.
pub fn rank1_downdate(l: &mut [f64], ld: usize, k: usize, w: &mut [f64]) -> bool {
    for j in 0..k {
        let ljj = l[j * ld + j];
        let wj = w[j];
        let d = (ljj - wj) * (ljj + wj);
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let r = d.sqrt();
        let c = r / ljj;
        let s = wj / ljj;
        l[j * ld + j] = r;
        for i in (j + 1)..k {
            let lij = (l[i * ld + j] - s * w[i]) / c;
            l[i * ld + j] = lij;
            w[i] = c * w[i] - s * lij;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn spd(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let b: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut acc = if i == j { 0.5 } else { 0.0 };
                for r in 0..n {
                    acc += b[r * n + i] * b[r * n + j];
                }
                p[j * n + i] = acc;
            }
        }
        p
    }

    fn reconstruct(l: &[f64], ld: usize, k: usize) -> Vec<f64> {
        let mut s = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                let mut acc = 0.0;
                for r in 0..=i.min(j) {
                    acc += l[i * ld + r] * l[j * ld + r];
                }
                s[j * k + i] = acc;
            }
        }
        s
    }

    #[test]
    fn factor_solve_and_updates_agree_with_definitions() {
        let n = 7;
        let p = spd(n, 3);
        let mut l = vec![0.0; n * n];
        let mut dinv = vec![0.0; n];
        assert!(factor(&p, n, &mut l, &mut dinv));
        let s = reconstruct(&l, n, n);
        for (a, b) in s.iter().zip(&p) {
            assert!((a - b).abs() < 1e-12);
        }
        let rhs: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
        let mut x = rhs.clone();
        solve(&l, &dinv, n, &mut x);
        for i in 0..n {
            let r: f64 = (0..n).map(|j| p[j * n + i] * x[j]).sum();
            assert!((r - rhs[i]).abs() < 1e-10);
        }
        // Delete index 2 and compare with a fresh factor of the submatrix.
        let idx: Vec<usize> = (0..n).filter(|&i| i != 2).collect();
        let mut l2 = vec![0.0; n * n];
        assert!(factor_gathered(&p, n, &idx, &mut l2, n, &mut dinv.clone()));
        let mut l1 = l.clone();
        delete(&mut l1, n, n, 2, None);
        let a = reconstruct(&l1, n, n - 1);
        let b = reconstruct(&l2, n, n - 1);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-12);
        }
        // Update then downdate returns to the start.
        let mut l3 = l.clone();
        let w: Vec<f64> = (0..n).map(|i| 0.3 * i as f64).collect();
        rank1_update(&mut l3, n, n, &mut w.clone());
        assert!(rank1_downdate(&mut l3, n, n, &mut w.clone()));
        for (x, y) in l3.iter().zip(&l) {
            assert!((x - y).abs() < 1e-10);
        }
        // Not positive definite.
        let mut bad = p.clone();
        bad[0] = -1.0;
        assert!(!factor(&bad, n, &mut l, &mut dinv));
    }
}
