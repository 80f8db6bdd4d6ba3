//! Dense Cholesky kernels on flat, preallocated buffers.
//!
//! A factor `L` (lower triangular, `S = L L'`) of dimension `k` is stored by
//! columns in a slice with leading dimension `ld >= k`: entry `(i, j)`,
//! `i >= j`, is `l[j * ld + i]`, so the part of column `j` on and below the
//! diagonal is the contiguous `l[j * ld + j .. j * ld + k]`. The
//! factorization (left-looking, as in LAPACK's `potrf` "jki" form), the
//! forward solve and the rank-one updates are `axpy`s over those contiguous
//! column segments, which vectorize, and the backward solve is a dot product
//! per column; there are no per-element bounds checks in the inner loops and
//! no allocation. Reciprocals of the pivots (`dinv`) are kept next to the
//! factor so that the triangular solves multiply instead of divide. The
//! active-set solver updates these factors when a constraint enters or
//! leaves ([`delete`], [`rank1_update`], [`rank1_downdate`], appending a
//! row). The box-only solves (active set and PSFL) run on the factor's unit
//! form ([`unit_form`], [`solve_gathered_neg`]); [`factor`] and [`solve`]
//! are the plain reference versions.
//!
//! At the sizes of the inner loop the triangular solves are bound by the
//! latency of their chains of dependent operations, not by their operation
//! count, so the kernels keep those chains short: multiply-adds are fused
//! where the target has FMA ([`mul_add`]); a backward dot product sums from
//! the far end, so the entry solved last enters last; and the unit form
//! leaves one multiply-add between consecutive entries instead of a
//! multiply-add and a multiply.
//!
//! The kernels panic only on buffers smaller than the dimensions they are
//! given, which callers size once at set-up.

/// Calls `$kernel::<K>(args)` with `K = $k` for the sizes of the inner loop
/// (1 to 12: fully unrolled copies on stack arrays), else `$fallback` (the
/// run-time loops, same arithmetic).
macro_rules! with_size {
    ($k:expr, $kernel:ident ( $($arg:expr),* ), $fallback:expr) => {
        match $k {
            1 => $kernel::<1>($($arg),*),
            2 => $kernel::<2>($($arg),*),
            3 => $kernel::<3>($($arg),*),
            4 => $kernel::<4>($($arg),*),
            5 => $kernel::<5>($($arg),*),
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

/// `a * b + c`: the crate's one FMA policy. With the cargo feature `fma`
/// it is fused (`f64::mul_add`: one rounding, an instruction where the CPU
/// has FMA and a correctly rounded library call where it does not); without
/// it, a multiply and an add (Rust never contracts them). Either way the
/// result depends on the feature, never on the CPU the build targets.
#[inline(always)]
pub fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    if cfg!(feature = "fma") {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `sum_i a_i b_i` over the common length.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Short vectors (the usual case here): two interleaved partial sums,
    // in a fixed order so that results are deterministic.
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s0 = 0.0;
    let mut s1 = 0.0;
    let mut pa = a.chunks_exact(2);
    let mut pb = b.chunks_exact(2);
    for (x, y) in (&mut pa).zip(&mut pb) {
        s0 = mul_add(x[0], y[0], s0);
        s1 = mul_add(x[1], y[1], s1);
    }
    if let (Some(x), Some(y)) = (pa.remainder().first(), pb.remainder().first()) {
        s0 = mul_add(*x, *y, s0);
    }
    s0 + s1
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
    // One accumulator: LLVM vectorizes an OR reduction over the whole slice
    // (four scalar accumulators were not vectorized).
    let acc = a
        .iter()
        .zip(b)
        .fold(0u64, |t, (x, y)| t | (x.to_bits() ^ y.to_bits()));
    acc == 0
}

/// `y += alpha x` over the common length.
#[inline]
pub fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = mul_add(alpha, xi, *yi);
    }
}

/// Factors the symmetric `n x n` column-major matrix `p` into `l` (leading
/// dimension `n`) and the reciprocal pivots `dinv`. Only the lower triangle
/// of `p` is read. Returns `false` if a pivot is not positive or not finite,
/// i.e. `p` is not numerically positive definite.
pub fn factor(p: &[f64], n: usize, l: &mut [f64], dinv: &mut [f64]) -> bool {
    for j in 0..n {
        let (done, rest) = l.split_at_mut(j * n);
        let col = &mut rest[j..n];
        col.copy_from_slice(&p[j * n + j..j * n + n]);
        for c in 0..j {
            let prev = &done[c * n + j..c * n + n];
            axpy(-prev[0], prev, col);
        }
        if !pivot(col, &mut dinv[j]) {
            return false;
        }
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
    with_size!(
        idx.len(),
        factor_gathered_sized(p, n, idx, l, ld, dinv),
        factor_gathered_any(p, n, idx, l, ld, dinv)
    )
}

/// [`factor_gathered`] for dimension `K` on a local `K x K` array
/// (`a[col][row]`); on failure `l` is left as it was.
fn factor_gathered_sized<const K: usize>(
    p: &[f64],
    n: usize,
    idx: &[usize],
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> bool {
    let idx = &idx[..K];
    let mut a = [[0.0; K]; K];
    for j in 0..K {
        let col = &p[idx[j] * n..idx[j] * n + n];
        for i in 0..K {
            a[j][i] = col[idx[i]];
        }
    }
    // Whole-column updates (constant length, so they vectorize without
    // remainders): entry `i` of a column only combines entries `i` of
    // earlier columns, so the extra work above the diagonal never reaches
    // the factor, which is bit for bit that of the triangular loops.
    let mut inv = [0.0; K];
    for j in 0..K {
        for c in 0..j {
            let ljc = a[c][j];
            let (done, rest) = a.split_at_mut(j);
            let (col_c, col_j) = (&done[c], &mut rest[0]);
            for i in 0..K {
                col_j[i] = mul_add(-ljc, col_c[i], col_j[i]);
            }
        }
        let d = a[j][j];
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let r = d.sqrt();
        inv[j] = 1.0 / r;
        for i in 0..K {
            a[j][i] *= inv[j];
        }
        a[j][j] = r;
    }
    for j in 0..K {
        l[j * ld + j..j * ld + K].copy_from_slice(&a[j][j..]);
    }
    dinv[..K].copy_from_slice(&inv);
    true
}

fn factor_gathered_any(
    p: &[f64],
    n: usize,
    idx: &[usize],
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> bool {
    let k = idx.len();
    for (j, &gj) in idx.iter().enumerate() {
        let p_col = &p[gj * n..gj * n + n];
        let (done, rest) = l.split_at_mut(j * ld);
        let col = &mut rest[j..k];
        for (x, &gi) in col.iter_mut().zip(&idx[j..]) {
            *x = p_col[gi];
        }
        for c in 0..j {
            let prev = &done[c * ld + j..c * ld + k];
            axpy(-prev[0], prev, col);
        }
        if !pivot(col, &mut dinv[j]) {
            return false;
        }
    }
    true
}

/// `sqrt(a^2 + b^2)`: directly when the squares can neither overflow nor
/// lose precision to underflow (the usual case, a few instructions), else by
/// the careful `hypot`.
#[inline]
fn norm2(a: f64, b: f64) -> f64 {
    let r = (a * a + b * b).sqrt();
    if r.is_finite() && r > 1e-150 {
        r
    } else {
        a.hypot(b)
    }
}

/// Finishes a column: square root of the pivot `col[0]`, scaling below it.
#[inline]
fn pivot(col: &mut [f64], dinv: &mut f64) -> bool {
    let d = col[0];
    if !(d > 0.0 && d.is_finite()) {
        return false;
    }
    let r = d.sqrt();
    let inv = 1.0 / r;
    col[0] = r;
    for x in &mut col[1..] {
        *x *= inv;
    }
    *dinv = inv;
    true
}

/// `dinv[i] = 1 / L[i][i]` for `i` in `from..k` (after an update of `L`).
pub fn reciprocals(l: &[f64], ld: usize, from: usize, k: usize, dinv: &mut [f64]) {
    for i in from..k {
        dinv[i] = 1.0 / l[i * ld + i];
    }
}

/// `x <- L^{-1} x` for the leading `k` entries of `x` (`dinv`: reciprocal pivots).
#[inline]
pub fn forward(l: &[f64], ld: usize, dinv: &[f64], k: usize, x: &mut [f64]) {
    forward_from(l, ld, dinv, 0, k, x);
}

/// [`forward`] for a right-hand side that is zero before index `from`.
#[inline]
pub fn forward_from(l: &[f64], ld: usize, dinv: &[f64], from: usize, k: usize, x: &mut [f64]) {
    with_size!(
        k,
        forward_sized(l, ld, dinv, from, x),
        forward_any(l, ld, dinv, from, k, x)
    )
}

/// [`forward_from`] for dimension `K`, `x` held in a local array.
fn forward_sized<const K: usize>(l: &[f64], ld: usize, dinv: &[f64], from: usize, x: &mut [f64]) {
    let mut v = [0.0; K];
    v.copy_from_slice(&x[..K]);
    forward_local(l, ld, dinv, from, &mut v);
    x[..K].copy_from_slice(&v);
}

/// `v <- L^{-1} v` on a local array, `v` zero before index `from`: the one
/// forward substitution of the size-fixed kernels.
#[inline(always)]
fn forward_local<const K: usize>(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    from: usize,
    v: &mut [f64; K],
) {
    let dinv = &dinv[..K];
    // The loop over `j` unrolls fully only with a constant start: the full
    // solve (the usual case) gets its own copy.
    let step = |v: &mut [f64; K], j: usize| {
        let xj = v[j] * dinv[j];
        v[j] = xj;
        let col = &l[j * ld..j * ld + K];
        for i in (j + 1)..K {
            v[i] = mul_add(-col[i], xj, v[i]);
        }
    };
    if from == 0 {
        for j in 0..K {
            step(v, j);
        }
    } else {
        for j in from..K {
            step(v, j);
        }
    }
}

fn forward_any(l: &[f64], ld: usize, dinv: &[f64], from: usize, k: usize, x: &mut [f64]) {
    for j in from..k {
        let (head, tail) = x[..k].split_at_mut(j + 1);
        let xj = head[j] * dinv[j];
        head[j] = xj;
        axpy(-xj, &l[j * ld + j + 1..j * ld + k], tail);
    }
}

/// `x <- L^{-T} x` for the leading `k` entries of `x` (`dinv`: reciprocal pivots).
#[inline]
pub fn backward(l: &[f64], ld: usize, dinv: &[f64], k: usize, x: &mut [f64]) {
    with_size!(
        k,
        backward_sized(l, ld, dinv, x),
        backward_any(l, ld, dinv, k, x)
    )
}

/// [`backward`] for dimension `K`, `x` held in a local array.
fn backward_sized<const K: usize>(l: &[f64], ld: usize, dinv: &[f64], x: &mut [f64]) {
    let mut v = [0.0; K];
    v.copy_from_slice(&x[..K]);
    backward_local(l, ld, dinv, &mut v);
    x[..K].copy_from_slice(&v);
}

/// `v <- L^{-T} v` on a local array: the one backward substitution of the
/// size-fixed kernels.
#[inline(always)]
fn backward_local<const K: usize>(l: &[f64], ld: usize, dinv: &[f64], v: &mut [f64; K]) {
    let dinv = &dinv[..K];
    for i in (0..K).rev() {
        let col = &l[i * ld..i * ld + K];
        // Summed from the far end, so that `v[i + 1]`, the entry solved
        // last, enters last: the chain of dependent operations per entry is
        // one multiply-add and one multiply, not `K - i` multiply-adds.
        let mut s = v[i];
        for r in ((i + 1)..K).rev() {
            s = mul_add(-col[r], v[r], s);
        }
        v[i] = s * dinv[i];
    }
}

fn backward_any(l: &[f64], ld: usize, dinv: &[f64], k: usize, x: &mut [f64]) {
    for i in (0..k).rev() {
        let (head, tail) = x[..k].split_at_mut(i + 1);
        head[i] = (head[i] - dot(&l[i * ld + i + 1..i * ld + k], tail)) * dinv[i];
    }
}

/// The unit form of a factor `L` of dimension `k`: `M = L D^{-1}` with `D`
/// the diagonal of `L` (column `j` below the diagonal scaled by `dinv[j]`,
/// written into `m` in the same layout; its unit diagonal is not stored) and
/// `d2[j] = dinv[j]^2`. Since `L L' = M D^2 M'`, a solve with `M` needs no
/// multiply between consecutive entries of a triangular solve: see
/// [`solve_gathered_neg`].
pub fn unit_form(l: &[f64], ld: usize, dinv: &[f64], k: usize, m: &mut [f64], d2: &mut [f64]) {
    with_size!(
        k,
        unit_form_sized(l, ld, dinv, m, d2),
        unit_form_any(l, ld, dinv, k, m, d2)
    )
}

/// [`unit_form`] for dimension `K`: whole columns (constant length, so they
/// vectorize without remainders); what lands on and above the diagonal of
/// `m` is never read.
fn unit_form_sized<const K: usize>(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    m: &mut [f64],
    d2: &mut [f64],
) {
    for (j, (&s, d2j)) in dinv[..K].iter().zip(&mut d2[..K]).enumerate() {
        let col = j * ld..j * ld + K;
        for (mij, &lij) in m[col.clone()].iter_mut().zip(&l[col]) {
            *mij = lij * s;
        }
        *d2j = s * s;
    }
}

fn unit_form_any(l: &[f64], ld: usize, dinv: &[f64], k: usize, m: &mut [f64], d2: &mut [f64]) {
    for (j, (&s, d2j)) in dinv[..k].iter().zip(&mut d2[..k]).enumerate() {
        let below = j * ld + j + 1..j * ld + k;
        for (mij, &lij) in m[below.clone()].iter_mut().zip(&l[below]) {
            *mij = lij * s;
        }
        *d2j = s * s;
    }
}

/// `out[idx[q]] = -((L L')^{-1} rhs[idx])_q` for the factor `L` of the
/// principal submatrix on `idx` (dimension `idx.len()`), given in its unit
/// form `(M, d2)` from [`unit_form`]: the gather, `w = M^{-1} b`,
/// `x = M^{-T} (d2 .* w)` and the scatter in one pass. Each entry of either
/// solve waits for the one before it through a single multiply-add (with
/// `L` itself it would be a multiply-add and a multiply), which halves the
/// latency that bounds these short solves.
#[inline]
pub fn solve_gathered_neg(
    m: &[f64],
    ld: usize,
    d2: &[f64],
    idx: &[usize],
    rhs: &[f64],
    out: &mut [f64],
) {
    with_size!(
        idx.len(),
        solve_gathered_sized(m, ld, d2, idx, rhs, out),
        solve_gathered_any(m, ld, d2, idx, rhs, out)
    )
}

fn solve_gathered_sized<const K: usize>(
    m: &[f64],
    ld: usize,
    d2: &[f64],
    idx: &[usize],
    rhs: &[f64],
    out: &mut [f64],
) {
    let (idx, d2) = (&idx[..K], &d2[..K]);
    let mut v = [0.0; K];
    for (x, &j) in v.iter_mut().zip(idx) {
        *x = rhs[j];
    }
    for j in 0..K {
        let col = &m[j * ld..j * ld + K];
        let wj = v[j];
        for i in (j + 1)..K {
            v[i] = mul_add(-col[i], wj, v[i]);
        }
    }
    for (x, &s) in v.iter_mut().zip(d2) {
        *x *= s;
    }
    for i in (0..K).rev() {
        // From the far end, so that `v[i + 1]`, solved last, enters last.
        let col = &m[i * ld..i * ld + K];
        let mut s = v[i];
        for r in ((i + 1)..K).rev() {
            s = mul_add(-col[r], v[r], s);
        }
        v[i] = s;
    }
    for (x, &j) in v.iter().zip(idx) {
        out[j] = -x;
    }
}

/// [`solve_gathered_neg`] for any size, without a local array: the solves
/// run on `out` indexed through `idx`.
fn solve_gathered_any(
    m: &[f64],
    ld: usize,
    d2: &[f64],
    idx: &[usize],
    rhs: &[f64],
    out: &mut [f64],
) {
    let k = idx.len();
    for &j in idx {
        out[j] = rhs[j];
    }
    for j in 0..k {
        let wj = out[idx[j]];
        for i in (j + 1)..k {
            out[idx[i]] = mul_add(-m[j * ld + i], wj, out[idx[i]]);
        }
    }
    for (&j, &s) in idx.iter().zip(d2) {
        out[j] *= s;
    }
    for i in (0..k).rev() {
        let mut s = out[idx[i]];
        for r in ((i + 1)..k).rev() {
            s = mul_add(-m[i * ld + r], out[idx[r]], s);
        }
        out[idx[i]] = s;
    }
    for &j in idx {
        out[j] = -out[j];
    }
}

/// `x <- (L L')^{-1} x` with a factor of dimension `n`, leading dimension `n`.
pub fn solve(l: &[f64], dinv: &[f64], n: usize, x: &mut [f64]) {
    forward(l, n, dinv, n, x);
    backward(l, n, dinv, n, x);
}

/// Sets row `k` of the factor (the last, when the dimension grows from `k`
/// to `k + 1`): `L[k][0..k] = row`, `L[k][k] = diag`.
pub fn set_last_row(l: &mut [f64], ld: usize, k: usize, row: &[f64], diag: f64) {
    for (c, &x) in row[..k].iter().enumerate() {
        l[c * ld + k] = x;
    }
    l[k * ld + k] = diag;
}

/// Removes index `p` from the factored matrix `S = L L'` (dimension `k`),
/// leaving the factor of `S` without row and column `p` in the leading
/// `k - 1` rows and columns (O(k^2) Givens rotations, no refactorization).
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
    if k == 0 {
        return;
    }
    // Drop row p. In the columns before p, rows below p move up by one.
    for c in 0..p {
        l.copy_within(c * ld + p + 1..c * ld + k, c * ld + p);
    }
    // From column p on, the shifted matrix has a super-diagonal (each
    // column's old pivot, one row up), which rotations of the column pairs
    // (i, i + 1) remove. The shift is done inside the sweep: column i + 1 is
    // read one row below where it is written (rows increasing, so nothing is
    // overwritten before it is read), and column p likewise at its step;
    // later columns i arrive shifted by the previous step. This saves one
    // memmove per column.
    for i in p..k - 1 {
        let below = usize::from(i == p);
        let (left, right) = l.split_at_mut((i + 1) * ld);
        let col_i = &mut left[i * ld..i * ld + ld];
        let col_j = &mut right[..ld];
        let a = col_i[i + below];
        let b = col_j[i + 1];
        let r = norm2(a, b);
        let (c, s) = if r > 0.0 {
            let inv = 1.0 / r;
            (a * inv, b * inv)
        } else {
            (1.0, 0.0)
        };
        col_i[i] = r;
        col_j[i] = 0.0;
        for row in i + 1..k - 1 {
            let (xv, yv) = (col_i[row + below], col_j[row + 1]);
            col_i[row] = c * xv + s * yv;
            col_j[row] = c * yv - s * xv;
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
        let col = &mut l[j * ld + j..j * ld + k];
        let ljj = col[0];
        let wj = w[j];
        let r = norm2(ljj, wj);
        let c = r / ljj;
        let s = wj / ljj;
        let cinv = 1.0 / c;
        col[0] = r;
        for (lij, wi) in col[1..].iter_mut().zip(&mut w[j + 1..k]) {
            let v = (*lij + s * *wi) * cinv;
            *lij = v;
            *wi = c * *wi - s * v;
        }
    }
}

/// `L <- chol(L L' - w w')` in place (dimension `k`); `w` is overwritten.
/// Returns `false` (and leaves `L` partly modified) if the result would not be
/// positive definite.
pub fn rank1_downdate(l: &mut [f64], ld: usize, k: usize, w: &mut [f64]) -> bool {
    for j in 0..k {
        let col = &mut l[j * ld + j..j * ld + k];
        let ljj = col[0];
        let wj = w[j];
        let d = (ljj - wj) * (ljj + wj);
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let r = d.sqrt();
        let c = r / ljj;
        let s = wj / ljj;
        let cinv = 1.0 / c;
        col[0] = r;
        for (lij, wi) in col[1..].iter_mut().zip(&mut w[j + 1..k]) {
            let v = (*lij - s * *wi) * cinv;
            *lij = v;
            *wi = c * *wi - s * v;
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

    /// `L L'` from a column-major factor.
    fn reconstruct(l: &[f64], ld: usize, k: usize) -> Vec<f64> {
        let mut s = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                let mut acc = 0.0;
                for r in 0..=i.min(j) {
                    acc += l[r * ld + i] * l[r * ld + j];
                }
                s[j * k + i] = acc;
            }
        }
        s
    }

    /// The size-specialized kernels (whole-column factor updates, unrolled
    /// solves) give the run-time kernels' factor and forward solve bit for
    /// bit, for every size they cover and a gathered, permuted subset of the
    /// variables.
    #[test]
    fn sized_kernels_agree_bitwise_with_the_general_ones() {
        for k in 1..=12 {
            let n = k + 2;
            let p = spd(n, k as u64);
            let idx: Vec<usize> = (0..n).rev().filter(|&i| i != 1 && i != n / 2).collect();
            let idx = &idx[..k];
            let (mut l1, mut l2) = (vec![f64::NAN; n * n], vec![0.0; n * n]);
            let (mut d1, mut d2) = (vec![0.0; n], vec![0.0; n]);
            assert!(factor_gathered(&p, n, idx, &mut l1, n, &mut d1));
            assert!(factor_gathered_any(&p, n, idx, &mut l2, n, &mut d2));
            for j in 0..k {
                assert_eq!(l1[j * n + j..j * n + k], l2[j * n + j..j * n + k], "k {k}");
            }
            assert_eq!(d1[..k], d2[..k]);
            for from in [0, k / 2] {
                let mut x: Vec<f64> = (0..k).map(|i| (i as f64 * 0.9).cos()).collect();
                x[..from].fill(0.0);
                let mut y = x.clone();
                forward_from(&l1, n, &d1, from, k, &mut x);
                forward_any(&l1, n, &d1, from, k, &mut y);
                assert_eq!(x, y, "forward k {k} from {from}");
                if from == 0 {
                    // The fused gather-solve-scatter in the unit form
                    // against the two solves with L (the unit form's unused
                    // entries are NaN: never read).
                    let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.9).sin()).collect();
                    let (mut m, mut d2) = (vec![f64::NAN; n * n], vec![0.0; n]);
                    unit_form(&l1, n, &d1, k, &mut m, &mut d2);
                    let mut fused = vec![7.0; n];
                    solve_gathered_neg(&m, n, &d2, idx, &rhs, &mut fused);
                    let mut any = vec![7.0; n];
                    solve_gathered_any(&m, n, &d2, idx, &rhs, &mut any);
                    let mut z: Vec<f64> = idx.iter().map(|&j| rhs[j]).collect();
                    forward(&l1, n, &d1, k, &mut z);
                    backward(&l1, n, &d1, k, &mut z);
                    for (q, &j) in idx.iter().enumerate() {
                        let tol = 1e-13 * (1.0 + z[q].abs());
                        assert!((fused[j] + z[q]).abs() <= tol, "fused k {k}");
                        assert_eq!(any[j], fused[j], "any k {k}");
                    }
                    assert!((0..n).filter(|j| !idx.contains(j)).all(|j| fused[j] == 7.0));
                }
                // The general backward solve sums in two interleaved
                // halves: equal to rounding, not bit for bit.
                backward(&l1, n, &d1, k, &mut x);
                backward_any(&l1, n, &d1, k, &mut y);
                for (a, b) in x.iter().zip(&y) {
                    assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()), "backward k {k}");
                }
            }
        }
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
        let up = reconstruct(&l3, n, n);
        for i in 0..n {
            for j in 0..n {
                assert!((up[j * n + i] - p[j * n + i] - w[i] * w[j]).abs() < 1e-10);
            }
        }
        assert!(rank1_downdate(&mut l3, n, n, &mut w.clone()));
        let down = reconstruct(&l3, n, n);
        for (x, y) in down.iter().zip(&p) {
            assert!((x - y).abs() < 1e-10);
        }
        // Deleting every position, with V rotated alongside.
        for del in 0..n {
            let mut ld = l.clone();
            let x: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.7).sin()).collect();
            let mut v = x.clone();
            for c in 0..2 {
                forward(&l, n, &dinv, n, &mut v[c * n..c * n + n]);
            }
            delete(&mut ld, n, n, del, Some((&mut v, n, 2)));
            let idx: Vec<usize> = (0..n).filter(|&i| i != del).collect();
            let got = reconstruct(&ld, n, n - 1);
            let mut lw = vec![0.0; n * n];
            let mut dw = vec![0.0; n];
            assert!(factor_gathered(&p, n, &idx, &mut lw, n, &mut dw));
            let want = reconstruct(&lw, n, n - 1);
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() < 1e-12, "delete {del}");
            }
            // V_new = L_new^{-1} X_new.
            reciprocals(&ld, n, 0, n - 1, &mut dw);
            for c in 0..2 {
                let mut xn: Vec<f64> = idx.iter().map(|&i| x[c * n + i]).collect();
                forward(&ld, n, &dw, n - 1, &mut xn);
                for r in 0..n - 1 {
                    assert!((xn[r] - v[c * n + r]).abs() < 1e-10, "delete {del} V");
                }
            }
        }
        // Not positive definite.
        let mut bad = p.clone();
        bad[0] = -1.0;
        assert!(!factor(&bad, n, &mut l, &mut dinv));
    }

    use nalgebra::DMatrix;
    use proptest::prelude::*;

    /// A symmetric positive definite `n x n` matrix `Q diag(s) Q'` with
    /// eigenvalues spread log-uniformly over `[1, cond]` and `Q` from the QR
    /// of the random `a` (column-major, `n * n` entries).
    fn conditioned(n: usize, a: &[f64], cond: f64) -> DMatrix<f64> {
        let q = DMatrix::from_column_slice(n, n, a).qr().q();
        let s = DMatrix::from_fn(n, n, |i, j| {
            let t = if n > 1 {
                i as f64 / (n - 1) as f64
            } else {
                0.0
            };
            if i == j { cond.powf(t) } else { 0.0 }
        });
        let p = &q * s * q.transpose();
        (&p + p.transpose()) * 0.5
    }

    proptest! {
        /// The box-only path (size-fixed factorization of a permuted
        /// principal submatrix, its unit form, the fused solve) against
        /// nalgebra's Cholesky solve of the same submatrix, for every size
        /// the kernels specialize and two beyond, at condition numbers up to
        /// 1e6: the forward error stays within a small multiple of
        /// `cond * eps`.
        #[test]
        fn unit_form_solve_matches_an_independent_cholesky(
            n in 1usize..=14,
            drop in 0usize..3,
            a in proptest::collection::vec(-1.0f64..1.0, 14 * 14),
            rhs in proptest::collection::vec(-10.0f64..10.0, 14),
            log_cond in 0.0f64..6.0,
            seed in any::<u64>(),
        ) {
            let cond = 10f64.powf(log_cond);
            let p = conditioned(n, &a[..n * n], cond);
            // A subset of the variables in a scrambled order.
            let mut idx: Vec<usize> = (0..n).collect();
            let mut s = seed;
            for i in (1..n).rev() {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                idx.swap(i, (s >> 33) as usize % (i + 1));
            }
            idx.truncate(n - drop.min(n - 1));
            let k = idx.len();
            // NaN wherever the kernels must not read (above the diagonals).
            let (mut l, mut dinv) = (vec![f64::NAN; n * n], vec![0.0; n]);
            prop_assert!(factor_gathered(p.as_slice(), n, &idx, &mut l, n, &mut dinv));
            let (mut m, mut d2) = (vec![f64::NAN; n * n], vec![0.0; n]);
            unit_form(&l, n, &dinv, k, &mut m, &mut d2);
            let mut out = vec![0.0; n];
            solve_gathered_neg(&m, n, &d2, &idx, &rhs[..n], &mut out);
            let sub = DMatrix::from_fn(k, k, |i, j| p[(idx[i], idx[j])]);
            let b = nalgebra::DVector::from_fn(k, |i, _| rhs[idx[i]]);
            let want = sub.cholesky().unwrap().solve(&b);
            let scale = want.amax().max(1e-300);
            for (q, &j) in idx.iter().enumerate() {
                let err = (out[j] + want[q]).abs() / scale;
                prop_assert!(err <= 50.0 * cond * f64::EPSILON, "k {k}: error {err:e} at cond {cond:e}");
            }
        }
    }
}
