//! Dense Cholesky kernels on flat, preallocated buffers.
//!
//! A factor `L` (lower triangular, `S = L L'`) of dimension `k` is stored by
//! columns in a slice with leading dimension `ld >= k`: entry `(i, j)`,
//! `i >= j`, is `l[j * ld + i]`, so the part of column `j` on and below the
//! diagonal is the contiguous `l[j * ld + j .. j * ld + k]`; what lies above
//! the diagonal is never read. The factorization (left-looking, as in
//! LAPACK's `potrf` "jki" form), the forward solve and the rank-one updates
//! are `axpy`s over those contiguous column segments, and the backward solve
//! is a dot product per column. Reciprocals of the pivots (`dinv`) are kept
//! next to the factor so that the triangular solves multiply instead of
//! divide. [`delete`], [`rank1_update`], [`rank1_downdate`] and
//! [`set_last_row`] modify a factor when a constraint enters or leaves an
//! active set. The box-only solves run on the factor's unit form
//! ([`unit_form`], [`solve_gathered_neg`]).
//!
//! At the sizes of the control loop the triangular solves are bound by the
//! latency of their chains of dependent operations, not by their operation
//! count, so the kernels keep those chains short: multiply-adds go through
//! [`mul_add`]; a backward dot product sums from the far end, so the entry
//! solved last enters last; and the unit form leaves one multiply-add
//! between consecutive entries instead of a multiply-add and a multiply.
//!
//! Every function checks its slices against its dimensions on entry and
//! returns [`LinalgError`]; the loops behind the checks do not allocate.

use crate::{LinalgError, axpy, check_ld, check_len, dot, mul_add, span};

/// Whether a slice of `len` entries holds a factor of dimension `k` with
/// leading dimension `ld`: branch-free (a 128-bit product cannot overflow),
/// so that the checks on the hot paths cost a few instructions.
#[inline(always)]
fn holds(len: usize, ld: usize, k: usize) -> bool {
    let need = ld as u128 * k.saturating_sub(1) as u128 + k as u128;
    (k <= ld) & (need <= len as u128)
}

/// [`holds`] for the constant dimension `K >= 1` of a size-fixed kernel: a
/// multiply by a constant and two compares, checked after the size dispatch
/// so that the dispatch's constant folds into it.
#[inline(always)]
fn holds_k<const K: usize>(len: usize, ld: usize) -> bool {
    let need = ld.checked_mul(K - 1).and_then(|x| x.checked_add(K));
    (K <= ld) & need.is_some_and(|need| need <= len)
}

/// `Ok` if `(l, ld, dinv)` can hold a factor of dimension `k`.
#[inline(always)]
fn check_factor(l: &[f64], ld: usize, dinv: &[f64], k: usize) -> Result<(), LinalgError> {
    if holds(l.len(), ld, k) & (dinv.len() >= k) {
        Ok(())
    } else {
        Err(factor_error("l", l.len(), ld, dinv.len(), k))
    }
}

/// The error [`check_factor`] found, out of line.
#[cold]
#[inline(never)]
fn factor_error(what: &'static str, len: usize, ld: usize, dinv: usize, k: usize) -> LinalgError {
    let check = || {
        check_ld(what, ld, k)?;
        check_len(what, len, span(ld, k, k))?;
        check_len("reciprocal pivots", dinv, k)
    };
    check()
        .err()
        .unwrap_or_else(|| LinalgError::size(what, span(ld, k, k), len))
}

/// `Ok` if every entry of `idx` is below `bound` (one pass, no early exit).
#[inline(always)]
fn check_indices(what: &'static str, idx: &[usize], bound: usize) -> Result<(), LinalgError> {
    let max = idx.iter().fold(0, |m, &i| m.max(i));
    if !idx.is_empty() && max >= bound {
        Err(LinalgError::index(what, max, bound))
    } else {
        Ok(())
    }
}

/// A factor of the symmetric positive definite `n x n` matrix `S = L L'`,
/// in the layout of this module (leading dimension `n`), with its own
/// buffers: the controller's factorizations (the mass matrix, the task-space
/// matrix). Before the first successful [`Cholesky::factor`] it holds
/// zeros, and after a failed one a partial factor.
#[derive(Debug, Clone, PartialEq)]
pub struct Cholesky {
    n: usize,
    l: Vec<f64>,
    dinv: Vec<f64>,
}

impl Cholesky {
    /// Buffers for dimension `n`.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            l: vec![0.0; n * n],
            dinv: vec![0.0; n],
        }
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Factors the column-major `n x n` matrix `a` (only its lower triangle
    /// is read).
    #[inline]
    pub fn factor(&mut self, a: &[f64]) -> Result<(), LinalgError> {
        factor(a, self.n, &mut self.l, self.n, &mut self.dinv)
    }

    /// `X <- S^{-1} X` for the column-major `x` of `n` rows (its length a
    /// multiple of `n`; one vector is one column).
    #[inline]
    pub fn solve_in_place(&self, x: &mut [f64]) -> Result<(), LinalgError> {
        solve_columns(&self.l, self.n, &self.dinv, self.n, x)
    }

    /// `trace(S^{-1})`, with `work` of at least `n` entries (see [`inverse_trace`]).
    #[inline]
    pub fn inverse_trace(&self, work: &mut [f64]) -> Result<f64, LinalgError> {
        inverse_trace(&self.l, self.n, &self.dinv, self.n, work)
    }

    /// The factor `L` (leading dimension `n`) and its reciprocal pivots,
    /// for the slice functions of this module.
    pub fn parts(&self) -> (&[f64], &[f64]) {
        (&self.l, &self.dinv)
    }
}

/// Factors the symmetric column-major `n x n` matrix `p` into `l` (leading
/// dimension `ld`) and the reciprocal pivots `dinv`. Only the lower triangle
/// of `p` is read. Fails with [`LinalgError::NotPositiveDefinite`] if a
/// pivot is not a positive normal number.
#[inline]
pub fn factor(
    p: &[f64],
    n: usize,
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> Result<(), LinalgError> {
    if !((p.len() as u128 >= n as u128 * n as u128) & holds(l.len(), ld, n) & (dinv.len() >= n)) {
        check_len("p", p.len(), n.saturating_mul(n))?;
        return check_factor(l, ld, dinv, n);
    }
    let r = with_size!(
        n,
        factor_sized(p, l, ld, dinv),
        factor_any(p, n, None, l, ld, dinv)
    );
    r.map_err(|e| e.into_error(n, l, ld, dinv, n))
}

/// Factors the principal submatrix `P[idx, idx]` of the symmetric
/// column-major `n x n` matrix `p` into `l` (leading dimension `ld`,
/// dimension `idx.len()`) and `dinv`; as [`factor`] otherwise.
#[inline]
pub fn factor_gathered(
    p: &[f64],
    n: usize,
    idx: &[usize],
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> Result<(), LinalgError> {
    let k = idx.len();
    // The size-fixed kernels check `l` and `dinv` against their constant
    // dimension and the indices in their gather; only `p` is checked here.
    let square = n.checked_mul(n).is_some_and(|nn| nn <= p.len());
    if !square {
        return check_len("p", p.len(), n.saturating_mul(n));
    }
    let r = with_size!(k, factor_gathered_sized(p, n, idx, l, ld, dinv), {
        check_factor(l, ld, dinv, k)?;
        check_indices("idx", idx, n)?;
        factor_any(p, n, Some(idx), l, ld, dinv)
    });
    r.map_err(|e| e.into_error(n, l, ld, dinv, k))
}

/// Why a factorization stopped, as the size-fixed kernels return it: one
/// tag and one integer, so that it comes back in two registers (a
/// [`LinalgError`] comes back through memory); the failing pivot's value is
/// left in `dinv[j]`.
#[derive(Debug, Clone, Copy)]
enum Stop {
    /// Pivot `j` is not usable ([`usable_pivot`]); its value is in `dinv[j]`.
    Pivot(usize),
    /// A gathered index is not below the dimension.
    Index(usize),
    /// `l` or `dinv` cannot hold the factor.
    Size,
}

impl Stop {
    /// The error, out of line (`n`: the bound of the indices; `l`, `ld`,
    /// `dinv` and `k`: the factor's buffers and dimension).
    #[cold]
    #[inline(never)]
    fn into_error(self, n: usize, l: &[f64], ld: usize, dinv: &[f64], k: usize) -> LinalgError {
        match self {
            Stop::Pivot(j) => LinalgError::not_positive_definite(j, dinv[j]),
            Stop::Index(i) => LinalgError::index("idx", i, n),
            Stop::Size => factor_error("l", l.len(), ld, dinv.len(), k),
        }
    }
}

/// [`factor`] for dimension `K`: the matrix is read column by column into a
/// local array.
fn factor_sized<const K: usize>(
    p: &[f64],
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> Result<(), Stop> {
    let mut a = [[0.0; K]; K];
    for (col, chunk) in a.iter_mut().zip(p[..K * K].chunks_exact(K)) {
        col.copy_from_slice(chunk);
    }
    factor_local(&mut a, l, ld, dinv)
}

/// [`factor_gathered`] for dimension `K`.
fn factor_gathered_sized<const K: usize>(
    p: &[f64],
    n: usize,
    idx: &[usize],
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> Result<(), Stop> {
    if !(holds_k::<K>(l.len(), ld) & (dinv.len() >= K)) {
        return Err(Stop::Size);
    }
    let idx = &idx[..K];
    let mut a = [[0.0; K]; K];
    // The indices are checked where the gather's bounds checks are anyway
    // (a compare and a branch each, no separate pass), before anything is
    // written. Every index is an entry index of every column, so each one
    // is tested against `n` there (`col` has `n` entries); a column start
    // only has to lie inside `p`, and a wrapped product can only select a
    // wrong column of a gather whose index test then fails.
    for j in 0..K {
        let start = idx[j].wrapping_mul(n);
        let Some(col) = p.get(start..start.wrapping_add(n)) else {
            return Err(Stop::Index(idx[j]));
        };
        for i in 0..K {
            match col.get(idx[i]) {
                Some(&x) => a[j][i] = x,
                None => return Err(Stop::Index(idx[i])),
            }
        }
    }
    factor_local(&mut a, l, ld, dinv)
}

/// The size-fixed factorization of the local `K x K` array `a` (`a[col][row]`)
/// into `l` and `dinv`; on failure `l` is left as it was and the failing
/// pivot is in `dinv[j]`.
#[inline(always)]
fn factor_local<const K: usize>(
    a: &mut [[f64; K]; K],
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> Result<(), Stop> {
    let inv = match factor_array(a, true) {
        Ok(inv) => inv,
        Err((j, d)) => {
            dinv[j] = d;
            return Err(Stop::Pivot(j));
        }
    };
    for j in 0..K {
        l[j * ld + j..j * ld + K].copy_from_slice(&a[j][j..]);
    }
    dinv[..K].copy_from_slice(&inv);
    Ok(())
}

/// The one size-fixed factorization: `a` (`a[col][row]`, lower triangle
/// read) becomes its factor `L` on and below the diagonal (what lands above
/// it is never read); the reciprocal pivots are returned, or the index and
/// value of the first pivot that is not usable ([`usable_pivot`]).
#[inline(always)]
fn factor_array<const K: usize>(
    a: &mut [[f64; K]; K],
    whole: bool,
) -> Result<[f64; K], (usize, f64)> {
    // With `whole`, whole-column updates (constant length, so they vectorize without
    // remainders): entry `i` of a column only combines entries `i` of
    // earlier columns, so the extra work above the diagonal never reaches
    // the factor, which is bit for bit that of the triangular loops.
    let mut inv = [0.0; K];
    for j in 0..K {
        for c in 0..j {
            let ljc = a[c][j];
            let (done, rest) = a.split_at_mut(j);
            let (col_c, col_j) = (&done[c], &mut rest[0]);
            let top = if whole { 0 } else { j };
            for i in top..K {
                col_j[i] = mul_add(-ljc, col_c[i], col_j[i]);
            }
        }
        let d = a[j][j];
        // Each pivot is tested as it is formed, on `d` itself, so the branch
        // waits for neither the square root nor the division, and in a
        // solver's loop it always goes the same way. (Testing them once
        // after the loop through a multiply-add accumulator executes fewer
        // instructions, but made the active set's `pf` solve about 1.5 % and
        // PSFL's about 4 % slower in interleaved runs.)
        if !usable_pivot(d) {
            return Err((j, d));
        }
        let r = d.sqrt();
        inv[j] = reciprocal_root(d, r);
        for i in (if whole { 0 } else { j + 1 })..K {
            a[j][i] *= inv[j];
        }
        a[j][j] = r;
    }
    Ok(inv)
}

/// A factor of a symmetric positive definite `N x N` matrix on stack
/// arrays, its size fixed by its type (the admittance's 6x6 system): the
/// size-fixed kernels of this module with every index a constant and nothing
/// to check, since the arrays cannot be the wrong size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedCholesky<const N: usize> {
    /// `L` by columns (`l[col][row]`); above the diagonal, never read.
    l: [[f64; N]; N],
    dinv: [f64; N],
}

impl<const N: usize> FixedCholesky<N> {
    /// Factors the column-major `a` (`a[col][row]`; only its lower triangle
    /// is read). Fails with [`LinalgError::NotPositiveDefinite`] if a pivot
    /// is not a positive normal number.
    #[inline(always)]
    pub fn new(a: &[[f64; N]; N]) -> Result<Self, LinalgError> {
        let mut l = *a;
        match factor_array(&mut l, false) {
            Ok(dinv) => Ok(Self { l, dinv }),
            Err((j, d)) => Err(LinalgError::not_positive_definite(j, d)),
        }
    }

    /// `x <- S^{-1} x`.
    #[inline]
    pub fn solve_in_place(&self, x: &mut [f64; N]) {
        let l = self.l.as_flattened();
        forward_local(l, N, &self.dinv, 0, x);
        backward_local(l, N, &self.dinv, x);
    }

    /// The reciprocal pivots `1 / L[j][j]`.
    pub fn reciprocal_pivots(&self) -> &[f64; N] {
        &self.dinv
    }

    /// `L[row][col]` for `row >= col` (zero above the diagonal).
    pub fn entry(&self, row: usize, col: usize) -> f64 {
        if row >= col { self.l[col][row] } else { 0.0 }
    }
}

/// The run-time factorization, of `P` or (with `idx`) of `P[idx, idx]`.
fn factor_any(
    p: &[f64],
    n: usize,
    idx: Option<&[usize]>,
    l: &mut [f64],
    ld: usize,
    dinv: &mut [f64],
) -> Result<(), Stop> {
    let k = idx.map_or(n, <[usize]>::len);
    for j in 0..k {
        let (done, rest) = l.split_at_mut(j * ld);
        let col = &mut rest[j..k];
        match idx {
            Some(idx) => {
                let p_col = &p[idx[j] * n..idx[j] * n + n];
                for (x, &gi) in col.iter_mut().zip(&idx[j..]) {
                    *x = p_col[gi];
                }
            }
            None => col.copy_from_slice(&p[j * n + j..j * n + n]),
        }
        for c in 0..j {
            let prev = &done[c * ld + j..c * ld + k];
            axpy(-prev[0], prev, col);
        }
        if let Err(d) = pivot(col, &mut dinv[j]) {
            dinv[j] = d;
            return Err(Stop::Pivot(j));
        }
    }
    Ok(())
}

/// `sqrt(a^2 + b^2)`: directly when the squares can neither overflow nor
/// lose precision to underflow (the usual case, a few instructions), else by
/// the careful `hypot`.
#[inline]
fn norm2(a: f64, b: f64) -> f64 {
    let r = (a * a + b * b).sqrt();
    // (Float compares only, NaN failing both: see `pivot`.)
    if r < f64::INFINITY && r > 1e-150 {
        r
    } else {
        a.hypot(b)
    }
}

/// Whether `d` can be a pivot: a positive normal number. Zero, negative,
/// infinite and NaN pivots mean that the matrix is not numerically positive
/// definite, and so does a subnormal one, below [`f64::MIN_POSITIVE`]
/// (about 2.2e-308): it has lost bits already, and its reciprocal can
/// overflow (see [`reciprocal_root`]). Two compares on `d` itself, so the
/// branch waits for neither the square root nor the division.
#[inline(always)]
fn usable_pivot(d: f64) -> bool {
    (f64::MIN_POSITIVE..=f64::MAX).contains(&d)
}

/// `1 / sqrt(d)` for a usable pivot `d` (see [`usable_pivot`]) whose square
/// root is `r`, computed as `r * (1 / d)`: the division runs beside the
/// square root instead of after it. A factorization's pivots form one chain
/// of dependent operations (each pivot needs the columns scaled by the
/// pivots before it), and this takes a division's latency off every link
/// of it. It is three roundings from the exact value (2^-53 each) against
/// two for `1 / r`; above 2^1022, where `1 / d` is subnormal, that has one
/// or two bits fewer. There is no branch: a select between this and
/// `1 / r` would put the division after the root again.
#[inline(always)]
fn reciprocal_root(d: f64, r: f64) -> f64 {
    r * (1.0 / d)
}

/// Finishes a column: square root of the pivot `col[0]`, scaling below it;
/// the failing pivot as the error.
#[inline]
fn pivot(col: &mut [f64], dinv: &mut f64) -> Result<(), f64> {
    let d = col[0];
    // On `d`, before the square root (see `factor_array`).
    if !usable_pivot(d) {
        return Err(d);
    }
    let r = d.sqrt();
    let inv = reciprocal_root(d, r);
    col[0] = r;
    for x in &mut col[1..] {
        *x *= inv;
    }
    *dinv = inv;
    Ok(())
}

/// `dinv[i] = 1 / L[i][i]` for `i` in `from..k` (after an update of `L`).
#[inline]
pub fn reciprocals(
    l: &[f64],
    ld: usize,
    from: usize,
    k: usize,
    dinv: &mut [f64],
) -> Result<(), LinalgError> {
    check_factor(l, ld, dinv, k)?;
    for i in from..k {
        dinv[i] = 1.0 / l[i * ld + i];
    }
    Ok(())
}

/// `x <- L^{-1} x` for the leading `k` entries of `x` (`dinv`: reciprocal pivots).
#[inline]
pub fn forward(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    x: &mut [f64],
) -> Result<(), LinalgError> {
    forward_from(l, ld, dinv, 0, k, x)
}

/// [`forward`] for a right-hand side that is zero before index `from` (at
/// most `k`).
#[inline]
pub fn forward_from(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    from: usize,
    k: usize,
    x: &mut [f64],
) -> Result<(), LinalgError> {
    // The size-fixed kernels check the sizes after the dispatch, with the
    // constant dimension, and say whether they fit by a `bool` (in a
    // register, where a `LinalgError` would come back through memory); the
    // error is built out of line.
    let fits = with_size!(k, forward_sized(l, ld, dinv, from, x), {
        let fits = holds(l.len(), ld, k) & (dinv.len() >= k) & (x.len() >= k) & (from <= k);
        if fits {
            forward_any(l, ld, dinv, from, k, x);
        }
        fits
    });
    if !fits {
        return Err(forward_error(l, ld, dinv, from, k, x.len()));
    }
    Ok(())
}

/// The error [`forward_from`] found, out of line.
#[cold]
#[inline(never)]
fn forward_error(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    from: usize,
    k: usize,
    x: usize,
) -> LinalgError {
    let check = || {
        check_factor(l, ld, dinv, k)?;
        check_len("x", x, k)
    };
    check()
        .err()
        .unwrap_or_else(|| LinalgError::index("from", from, k + 1))
}

/// [`forward_from`] for dimension `K`, `x` held in a local array; `false`
/// (nothing done) if the sizes do not fit.
fn forward_sized<const K: usize>(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    from: usize,
    x: &mut [f64],
) -> bool {
    if !(holds_k::<K>(l.len(), ld) & (dinv.len() >= K) & (x.len() >= K) & (from <= K)) {
        return false;
    }
    let mut v = [0.0; K];
    v.copy_from_slice(&x[..K]);
    forward_local(l, ld, dinv, from, &mut v);
    x[..K].copy_from_slice(&v);
    true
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
pub fn backward(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    x: &mut [f64],
) -> Result<(), LinalgError> {
    // Checked as in `forward_from`.
    let fits = with_size!(k, backward_sized(l, ld, dinv, x), {
        let fits = holds(l.len(), ld, k) & (dinv.len() >= k) & (x.len() >= k);
        if fits {
            backward_any(l, ld, dinv, k, x);
        }
        fits
    });
    if !fits {
        return Err(backward_error(l, ld, dinv, k, x.len()));
    }
    Ok(())
}

/// The error [`backward`] found, out of line.
#[cold]
#[inline(never)]
fn backward_error(l: &[f64], ld: usize, dinv: &[f64], k: usize, x: usize) -> LinalgError {
    let check = || {
        check_factor(l, ld, dinv, k)?;
        check_len("x", x, k)
    };
    check()
        .err()
        .unwrap_or_else(|| LinalgError::size("x", k, x))
}

/// [`backward`] for dimension `K`, `x` held in a local array; `false`
/// (nothing done) if the sizes do not fit.
fn backward_sized<const K: usize>(l: &[f64], ld: usize, dinv: &[f64], x: &mut [f64]) -> bool {
    if !(holds_k::<K>(l.len(), ld) & (dinv.len() >= K) & (x.len() >= K)) {
        return false;
    }
    let mut v = [0.0; K];
    v.copy_from_slice(&x[..K]);
    backward_local(l, ld, dinv, &mut v);
    x[..K].copy_from_slice(&v);
    true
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

/// `x <- (L L')^{-1} x` for the leading `k` entries of `x`.
#[inline]
pub fn solve(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    x: &mut [f64],
) -> Result<(), LinalgError> {
    forward(l, ld, dinv, k, x)?;
    backward(l, ld, dinv, k, x)
}

/// `X <- (L L')^{-1} X` for the column-major `x` of `k` rows (leading
/// dimension `k`, its length a multiple of `k`), one column at a time.
#[inline]
pub fn solve_columns(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    x: &mut [f64],
) -> Result<(), LinalgError> {
    check_factor(l, ld, dinv, k)?;
    // (Zero is the only multiple of zero.)
    if !x.len().is_multiple_of(k) {
        let need = if k == 0 { 0 } else { x.len().div_ceil(k) * k };
        return Err(LinalgError::size("x (whole columns)", need, x.len()));
    }
    if k == 0 {
        return Ok(());
    }
    with_size!(
        k,
        solve_columns_sized(l, ld, dinv, x),
        for col in x.chunks_exact_mut(k) {
            forward_any(l, ld, dinv, 0, k, col);
            backward_any(l, ld, dinv, k, col);
        }
    );
    Ok(())
}

/// [`solve_columns`] for dimension `K`, each column in a local array
/// through both solves. A factor with `ld == K` (the owning [`Cholesky`])
/// gets a copy with every index constant.
fn solve_columns_sized<const K: usize>(l: &[f64], ld: usize, dinv: &[f64], x: &mut [f64]) {
    if ld == K {
        solve_each::<K>(&l[..K * K], K, dinv, x);
    } else {
        solve_each::<K>(l, ld, dinv, x);
    }
}

#[inline(always)]
fn solve_each<const K: usize>(l: &[f64], ld: usize, dinv: &[f64], x: &mut [f64]) {
    for chunk in x.chunks_exact_mut(K) {
        let mut v = [0.0; K];
        v.copy_from_slice(chunk);
        forward_local(l, ld, dinv, 0, &mut v);
        backward_local(l, ld, dinv, &mut v);
        chunk.copy_from_slice(&v);
    }
}

/// `trace((L L')^{-1})`: with `(L L')^{-1} = L^{-T} L^{-1}` it is the
/// squared Frobenius norm of `L^{-1}`, column by column by forward
/// substitution (in `work`, at least `k` entries, beyond the size-fixed
/// dimensions).
#[inline]
pub fn inverse_trace(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    work: &mut [f64],
) -> Result<f64, LinalgError> {
    check_factor(l, ld, dinv, k)?;
    check_len("work", work.len(), k)?;
    Ok(with_size!(
        k,
        inverse_trace_sized(l, ld, dinv),
        inverse_trace_any(l, ld, dinv, k, work)
    ))
}

fn inverse_trace_sized<const K: usize>(l: &[f64], ld: usize, dinv: &[f64]) -> f64 {
    let mut f = [[0.0; K]; K];
    for (j, col) in f.iter_mut().enumerate() {
        col.copy_from_slice(&l[j * ld..j * ld + K]);
    }
    let dinv = &dinv[..K];
    let mut total = 0.0;
    for i in 0..K {
        let mut x = [0.0; K];
        x[i] = 1.0;
        for j in i..K {
            let xj = x[j] * dinv[j];
            x[j] = xj;
            total = mul_add(xj, xj, total);
            for r in (j + 1)..K {
                x[r] = mul_add(-f[j][r], xj, x[r]);
            }
        }
    }
    total
}

fn inverse_trace_any(l: &[f64], ld: usize, dinv: &[f64], k: usize, work: &mut [f64]) -> f64 {
    let x = &mut work[..k];
    let mut total = 0.0;
    for i in 0..k {
        x.fill(0.0);
        x[i] = 1.0;
        for j in i..k {
            let xj = x[j] * dinv[j];
            x[j] = xj;
            total = mul_add(xj, xj, total);
            axpy(-xj, &l[j * ld + j + 1..j * ld + k], &mut x[j + 1..]);
        }
    }
    total
}

/// The unit form of a factor `L` of dimension `k`: `M = L D^{-1}` with `D`
/// the diagonal of `L` (column `j` below the diagonal scaled by `dinv[j]`,
/// written into `m` in the same layout; its unit diagonal is not stored) and
/// `d2[j] = dinv[j]^2`. Since `L L' = M D^2 M'`, a solve with `M` needs no
/// multiply between consecutive entries of a triangular solve: see
/// [`solve_gathered_neg`].
#[inline]
pub fn unit_form(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    m: &mut [f64],
    d2: &mut [f64],
) -> Result<(), LinalgError> {
    // Checked as in `forward_from`.
    let fits = with_size!(k, unit_form_sized(l, ld, dinv, m, d2), {
        unit_form_checks(l, ld, dinv, k, m, d2)?;
        unit_form_any(l, ld, dinv, k, m, d2);
        true
    });
    if !fits {
        return unit_form_checks(l, ld, dinv, k, m, d2);
    }
    Ok(())
}

/// The checks of [`unit_form`].
#[inline(always)]
fn unit_form_checks(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    m: &[f64],
    d2: &[f64],
) -> Result<(), LinalgError> {
    if !(holds(l.len(), ld, k) & holds(m.len(), ld, k) & (dinv.len() >= k) & (d2.len() >= k)) {
        return Err(unit_form_error(l, ld, dinv, k, m.len(), d2.len()));
    }
    Ok(())
}

/// The error [`unit_form_checks`] found, out of line.
#[cold]
#[inline(never)]
fn unit_form_error(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    k: usize,
    m: usize,
    d2: usize,
) -> LinalgError {
    check_factor(l, ld, dinv, k)
        .err()
        .unwrap_or_else(|| factor_error("m", m, ld, d2, k))
}

/// [`unit_form`] for dimension `K`: whole columns (constant length, so
/// they vectorize without remainders); what lands on and above the diagonal
/// of `m` is never read. `false` (nothing done) if the sizes do not fit.
fn unit_form_sized<const K: usize>(
    l: &[f64],
    ld: usize,
    dinv: &[f64],
    m: &mut [f64],
    d2: &mut [f64],
) -> bool {
    let fits = holds_k::<K>(l.len(), ld) & holds_k::<K>(m.len(), ld);
    if !(fits & (dinv.len() >= K) & (d2.len() >= K)) {
        return false;
    }
    for (j, (&s, d2j)) in dinv[..K].iter().zip(&mut d2[..K]).enumerate() {
        let col = j * ld..j * ld + K;
        for (mij, &lij) in m[col.clone()].iter_mut().zip(&l[col]) {
            *mij = lij * s;
        }
        *d2j = s * s;
    }
    true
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
/// latency that bounds these short solves. Other entries of `out` are left
/// as they are.
#[inline]
pub fn solve_gathered_neg(
    m: &[f64],
    ld: usize,
    d2: &[f64],
    idx: &[usize],
    rhs: &[f64],
    out: &mut [f64],
) -> Result<(), LinalgError> {
    // The size-fixed kernels check the sizes with their constant dimension
    // and the indices in their gather (where the bounds checks were
    // anyway), before writing anything, and return the offending index
    // (`usize::MAX` for the sizes) in a register.
    let r = with_size!(idx.len(), solve_gathered_sized(m, ld, d2, idx, rhs, out), {
        solve_gathered_checks(m, ld, d2, idx.len(), rhs, out)?;
        check_indices("idx", idx, rhs.len())?;
        solve_gathered_any(m, ld, d2, idx, rhs, out);
        Ok(())
    });
    match r {
        Ok(()) => Ok(()),
        Err(usize::MAX) => solve_gathered_checks(m, ld, d2, idx.len(), rhs, out),
        Err(j) => Err(LinalgError::index("idx", j, rhs.len())),
    }
}

/// The size checks of [`solve_gathered_neg`].
#[inline(always)]
fn solve_gathered_checks(
    m: &[f64],
    ld: usize,
    d2: &[f64],
    k: usize,
    rhs: &[f64],
    out: &[f64],
) -> Result<(), LinalgError> {
    if !(holds(m.len(), ld, k) & (d2.len() >= k) & (out.len() >= rhs.len())) {
        return Err(solve_gathered_error(m, ld, d2, k, rhs.len(), out.len()));
    }
    Ok(())
}

/// The error [`solve_gathered_checks`] found, out of line.
#[cold]
#[inline(never)]
fn solve_gathered_error(
    m: &[f64],
    ld: usize,
    d2: &[f64],
    k: usize,
    rhs: usize,
    out: usize,
) -> LinalgError {
    let check = || {
        check_factor(m, ld, d2, k)?;
        check_len("out", out, rhs)
    };
    check()
        .err()
        .unwrap_or_else(|| LinalgError::size("out", rhs, out))
}

fn solve_gathered_sized<const K: usize>(
    m: &[f64],
    ld: usize,
    d2: &[f64],
    idx: &[usize],
    rhs: &[f64],
    out: &mut [f64],
) -> Result<(), usize> {
    if !(holds_k::<K>(m.len(), ld) & (d2.len() >= K) & (out.len() >= rhs.len())) {
        return Err(usize::MAX);
    }
    let (idx, d2) = (&idx[..K], &d2[..K]);
    let mut v = [0.0; K];
    for (x, &j) in v.iter_mut().zip(idx) {
        match rhs.get(j) {
            Some(&r) => *x = r,
            None => return Err(j),
        }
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
    Ok(())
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

/// Sets row `k` of the factor (the last, when the dimension grows from `k`
/// to `k + 1`): `L[k][0..k] = row[..k]`, `L[k][k] = diag`. The reciprocal
/// pivot is the caller's.
#[inline]
pub fn set_last_row(
    l: &mut [f64],
    ld: usize,
    k: usize,
    row: &[f64],
    diag: f64,
) -> Result<(), LinalgError> {
    let dim = k.saturating_add(1);
    check_ld("l", ld, dim)?;
    check_len("l", l.len(), span(ld, dim, dim))?;
    check_len("row", row.len(), k)?;
    for (c, &x) in row[..k].iter().enumerate() {
        l[c * ld + k] = x;
    }
    l[k * ld + k] = diag;
    Ok(())
}

/// Removes index `p` from the factored matrix `S = L L'` (dimension `k`),
/// leaving the factor of `S` without row and column `p` in the leading
/// `k - 1` rows and columns (O(k^2) Givens rotations, no refactorization).
/// The reciprocal pivots from `p` on are the caller's ([`reciprocals`]).
///
/// If `v` is given as `(buffer, ld_v, ncols)`, the same rotations are applied
/// to the rows `0..k` of the column-major matrix `V = L^{-1} X` (its columns
/// are `ncols` vectors of length `k`, leading dimension `ld_v`): afterwards
/// rows `0..k-1` hold `L_new^{-1} X_new` (row `p` of `X` removed) and row
/// `k - 1` holds the part `w` with `V_old' V_old = V_new' V_new + w w'`.
pub fn delete(
    l: &mut [f64],
    ld: usize,
    k: usize,
    p: usize,
    mut v: Option<(&mut [f64], usize, usize)>,
) -> Result<(), LinalgError> {
    check_ld("l", ld, k)?;
    check_len("l", l.len(), span(ld, k, k))?;
    if p >= k {
        return Err(LinalgError::index("p", p, k));
    }
    if let Some((vb, ldv, ncols)) = v.as_ref() {
        check_ld("v", *ldv, k)?;
        check_len("v", vb.len(), ldv.saturating_mul(*ncols))?;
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
        let col_i = &mut left[i * ld..i * ld + k];
        let col_j = &mut right[..k];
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
    Ok(())
}

/// `L <- chol(L L' + w w')` in place (dimension `k`); `w` (at least `k`
/// entries) is overwritten. The reciprocal pivots are the caller's.
pub fn rank1_update(l: &mut [f64], ld: usize, k: usize, w: &mut [f64]) -> Result<(), LinalgError> {
    check_ld("l", ld, k)?;
    check_len("l", l.len(), span(ld, k, k))?;
    check_len("w", w.len(), k)?;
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
    Ok(())
}

/// `L <- chol(L L' - w w')` in place (dimension `k`); `w` is overwritten.
/// Fails with [`LinalgError::NotPositiveDefinite`] (leaving `L` partly
/// modified) if the result would not be positive definite.
pub fn rank1_downdate(
    l: &mut [f64],
    ld: usize,
    k: usize,
    w: &mut [f64],
) -> Result<(), LinalgError> {
    check_ld("l", ld, k)?;
    check_len("l", l.len(), span(ld, k, k))?;
    check_len("w", w.len(), k)?;
    for j in 0..k {
        let col = &mut l[j * ld + j..j * ld + k];
        let ljj = col[0];
        let wj = w[j];
        let d = (ljj - wj) * (ljj + wj);
        if d.is_nan() || d <= 0.0 {
            return Err(LinalgError::not_positive_definite(j, d));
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
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A deterministic symmetric positive definite `n x n` matrix.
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

    /// The reciprocal root is `1 / sqrt(d)` to a few roundings over the
    /// whole range of usable pivots, those whose reciprocal is subnormal
    /// included, and the pivots outside that range are refused.
    #[test]
    fn reciprocal_root_over_every_exponent() {
        let mut ds = vec![f64::MIN_POSITIVE, 2f64.powi(1022), f64::MAX, 1.0, 2.0, 0.5];
        let mut s = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..20_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            // A random normal positive number: any exponent, any mantissa.
            let lowest = f64::MIN_POSITIVE.to_bits();
            ds.push(f64::from_bits(
                lowest + s % (f64::MAX.to_bits() - lowest + 1),
            ));
        }
        for d in ds {
            assert!(usable_pivot(d), "{d:e}");
            let x = reciprocal_root(d, d.sqrt());
            let near = 1.0 / d.sqrt();
            // Three roundings, and `near`'s two; one more where `1 / d` is
            // subnormal.
            let tol = if d > 2f64.powi(1022) { 4.0 } else { 3.0 };
            assert!(
                (x - near).abs() <= tol * f64::EPSILON * near,
                "1/sqrt({d:e}): {x:e} against {near:e}"
            );
        }
        let refused = [
            0.0,
            -0.0,
            -1.0,
            f64::from_bits(1),
            1e-310,
            f64::INFINITY,
            f64::NAN,
        ];
        for d in refused {
            assert!(!usable_pivot(d), "{d:e}");
            assert!(
                matches!(factor(&[d], 1, &mut [0.0], 1, &mut [0.0]), Err(LinalgError::NotPositiveDefinite { index: 0, pivot }) if pivot.to_bits() == d.to_bits()),
                "{d:e}"
            );
        }
        // The run-time loops (beyond the size-fixed kernels) refuse the same.
        let n = 13;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = if i == n - 1 { 1e-310 } else { 1.0 };
        }
        let r = factor(&a, n, &mut vec![0.0; n * n], n, &mut vec![0.0; n]);
        assert!(
            matches!(r, Err(LinalgError::NotPositiveDefinite { index: 12, .. })),
            "{r:?}"
        );
    }

    /// The size-specialized kernels (whole-column factor updates, unrolled
    /// solves) give the run-time kernels' factor and forward solve bit for
    /// bit, for every size they cover, the whole matrix and a gathered,
    /// permuted subset of the variables.
    #[test]
    fn sized_kernels_agree_bitwise_with_the_general_ones() {
        for k in 1..=12 {
            let n = k + 2;
            let p = spd(n, k as u64);
            let idx: Vec<usize> = (0..n).rev().filter(|&i| i != 1 && i != n / 2).collect();
            let idx = &idx[..k];
            let (mut l1, mut l2) = (vec![f64::NAN; n * n], vec![0.0; n * n]);
            let (mut d1, mut d2) = (vec![0.0; n], vec![0.0; n]);
            factor_gathered(&p, n, idx, &mut l1, n, &mut d1).unwrap();
            factor_any(&p, n, Some(idx), &mut l2, n, &mut d2).unwrap();
            for j in 0..k {
                assert_eq!(l1[j * n + j..j * n + k], l2[j * n + j..j * n + k], "k {k}");
            }
            assert_eq!(d1[..k], d2[..k]);
            // The whole matrix: sized (dimension k, read with n = k) against any.
            let pk = spd(k, 7 + k as u64);
            let (mut a1, mut a2) = (vec![f64::NAN; k * k], vec![0.0; k * k]);
            let (mut e1, mut e2) = (vec![0.0; k], vec![0.0; k]);
            factor(&pk, k, &mut a1, k, &mut e1).unwrap();
            factor_any(&pk, k, None, &mut a2, k, &mut e2).unwrap();
            for j in 0..k {
                assert_eq!(a1[j * k + j..j * k + k], a2[j * k + j..j * k + k], "k {k}");
            }
            assert_eq!(e1, e2);
            for from in [0, k / 2] {
                let mut x: Vec<f64> = (0..k).map(|i| (i as f64 * 0.9).cos()).collect();
                x[..from].fill(0.0);
                let mut y = x.clone();
                forward_from(&l1, n, &d1, from, k, &mut x).unwrap();
                forward_any(&l1, n, &d1, from, k, &mut y);
                assert_eq!(x, y, "forward k {k} from {from}");
                if from == 0 {
                    // The fused gather-solve-scatter in the unit form
                    // against the two solves with L (the unit form's unused
                    // entries are NaN: never read).
                    let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.9).sin()).collect();
                    let (mut m, mut d2) = (vec![f64::NAN; n * n], vec![0.0; n]);
                    unit_form(&l1, n, &d1, k, &mut m, &mut d2).unwrap();
                    let mut fused = vec![7.0; n];
                    solve_gathered_neg(&m, n, &d2, idx, &rhs, &mut fused).unwrap();
                    let mut any = vec![7.0; n];
                    solve_gathered_any(&m, n, &d2, idx, &rhs, &mut any);
                    let mut z: Vec<f64> = idx.iter().map(|&j| rhs[j]).collect();
                    solve(&l1, n, &d1, k, &mut z).unwrap();
                    for (q, &j) in idx.iter().enumerate() {
                        let tol = 1e-13 * (1.0 + z[q].abs());
                        assert!((fused[j] + z[q]).abs() <= tol, "fused k {k}");
                        assert_eq!(any[j], fused[j], "any k {k}");
                    }
                    assert!((0..n).filter(|j| !idx.contains(j)).all(|j| fused[j] == 7.0));
                    // Two columns at once, with ld == k and ld > k.
                    let cols: Vec<f64> = (0..2 * k).map(|i| (i as f64 * 0.3).cos()).collect();
                    let mut both = cols.clone();
                    solve_columns(&l1, n, &d1, k, &mut both).unwrap();
                    let mut packed = cols.clone();
                    solve_columns(&a1, k, &e1, k, &mut packed).unwrap();
                    for c in 0..2 {
                        let mut one = cols[c * k..c * k + k].to_vec();
                        solve(&l1, n, &d1, k, &mut one).unwrap();
                        assert_eq!(both[c * k..c * k + k], one[..], "columns k {k}");
                        let mut one = cols[c * k..c * k + k].to_vec();
                        solve(&a1, k, &e1, k, &mut one).unwrap();
                        assert_eq!(packed[c * k..c * k + k], one[..], "packed k {k}");
                    }
                }
                // The general backward solve sums in two interleaved
                // halves: equal to rounding, not bit for bit.
                backward(&l1, n, &d1, k, &mut x).unwrap();
                backward_any(&l1, n, &d1, k, &mut y);
                for (a, b) in x.iter().zip(&y) {
                    assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()), "backward k {k}");
                }
            }
            // The inverse trace: size-fixed against run-time.
            let mut work = vec![0.0; n];
            let sized = inverse_trace(&l1, n, &d1, k, &mut work).unwrap();
            let any = inverse_trace_any(&l1, n, &d1, k, &mut work);
            assert!((sized - any).abs() <= 1e-13 * any, "inverse trace k {k}");
        }
    }

    #[test]
    fn size_errors_are_errors() {
        let p = spd(4, 1);
        let (mut l, mut dinv) = (vec![0.0; 16], vec![0.0; 4]);
        let short = factor(&p[..15], 4, &mut l, 4, &mut dinv);
        assert!(matches!(short, Err(LinalgError::Size(e)) if e.what == "p"));
        assert!(matches!(
            factor(&p, 4, &mut l, 3, &mut dinv),
            Err(LinalgError::LeadingDimension(_))
        ));
        assert!(matches!(
            factor_gathered(&p, 4, &[0, 4], &mut l, 4, &mut dinv),
            Err(LinalgError::Index(e)) if e.index == 4
        ));
        factor(&p, 4, &mut l, 4, &mut dinv).unwrap();
        let mut x = [1.0; 3];
        assert!(forward(&l, 4, &dinv, 4, &mut x).is_err());
        assert!(backward(&l, 4, &dinv, 4, &mut x).is_err());
        assert!(forward_from(&l, 4, &dinv, 5, 3, &mut x).is_err());
        assert!(solve_columns(&l, 4, &dinv, 4, &mut [0.0; 6]).is_err());
        assert!(solve_columns(&l, 4, &dinv, 0, &mut [0.0; 1]).is_err());
        solve_columns(&l, 4, &dinv, 0, &mut []).unwrap();
        assert!(inverse_trace(&l, 4, &dinv, 4, &mut [0.0; 3]).is_err());
        assert!(delete(&mut l, 4, 4, 4, None).is_err());
        assert!(delete(&mut l, 4, 4, 1, Some((&mut [0.0; 7], 4, 2))).is_err());
        assert!(set_last_row(&mut l, 4, 4, &[0.0; 4], 1.0).is_err());
        assert!(rank1_update(&mut l, 4, 4, &mut [0.0; 3]).is_err());
        assert!(rank1_downdate(&mut l, 4, 4, &mut [0.0; 3]).is_err());
        let (mut m, mut d2) = (vec![0.0; 16], vec![0.0; 4]);
        assert!(unit_form(&l, 4, &dinv, 4, &mut m[..15], &mut d2).is_err());
        unit_form(&l, 4, &dinv, 4, &mut m, &mut d2).unwrap();
        let mut out = [0.0; 4];
        assert!(solve_gathered_neg(&m, 4, &d2, &[0, 1, 2, 3], &[0.0; 3], &mut out).is_err());
        // Zero dimension: nothing to do, nothing to check but the buffers.
        forward(&[], 0, &[], 0, &mut []).unwrap();
        delete(&mut [], 0, 0, 0, None).unwrap_err();
        let mut bad = p.clone();
        bad[0] = -1.0;
        assert_eq!(
            factor(&bad, 4, &mut l, 4, &mut dinv),
            Err(LinalgError::NotPositiveDefinite {
                index: 0,
                pivot: -1.0
            })
        );
    }

    /// The gathered factorization names each bad argument, in the order
    /// `p`, the factor's buffers, the indices, for every size (the
    /// size-fixed kernels, which check in their gather, and the run-time
    /// loops), and writes nothing when it fails that way.
    #[test]
    fn gathered_errors_at_every_size() {
        let n = 14;
        let p = spd(n, 5);
        for k in 1..=n {
            let idx: Vec<usize> = (0..k).map(|i| (i * 5 + 3) % n).collect();
            let (mut l, mut dinv) = (vec![7.0; n * n], vec![7.0; n]);
            let mut run = |p: &[f64], idx: &[usize], l_len: usize, ld: usize, d_len: usize| {
                l.fill(7.0);
                dinv.fill(7.0);
                let r = factor_gathered(p, n, idx, &mut l[..l_len], ld, &mut dinv[..d_len]);
                assert!(
                    l.iter().chain(&dinv).all(|&x| x == 7.0),
                    "k {k}: written on {r:?}"
                );
                r
            };
            let need = (k - 1) * n + k;
            let short_p = run(&p[..n * n - 1], &idx, need, n, k);
            assert!(
                matches!(short_p, Err(LinalgError::Size(e)) if e.what == "p"),
                "k {k}"
            );
            let short_l = run(&p, &idx, need - 1, n, k);
            assert!(
                matches!(short_l, Err(LinalgError::Size(e)) if e.what == "l"),
                "k {k}"
            );
            let narrow = run(&p, &idx, need, k - 1, k);
            assert!(
                matches!(narrow, Err(LinalgError::LeadingDimension(_))),
                "k {k}"
            );
            let short_d = run(&p, &idx, need, n, k - 1);
            assert!(
                matches!(short_d, Err(LinalgError::Size(e)) if e.what == "reciprocal pivots"),
                "k {k}"
            );
            // An index out of range first, last, and so large that its column
            // offset wraps: past `p` (`usize::MAX`), and onto column 3's
            // start (`(2^63 + 3) * 14 = 7 * 2^64 + 42` with 64-bit `usize`).
            let wraps = usize::MAX / 2 + 4;
            assert_eq!(wraps.wrapping_mul(n), 3 * n);
            for (at, bad) in [(0, n), (k - 1, n + 3), (k / 2, usize::MAX), (k / 3, wraps)] {
                let mut wrong = idx.clone();
                wrong[at] = bad;
                let r = run(&p, &wrong, need, n, k);
                assert!(
                    matches!(&r, Err(LinalgError::Index(e)) if e.index == bad && e.bound == n),
                    "k {k} index {bad} at {at}: {r:?}"
                );
            }
            // A short `p` is named before a bad index.
            let mut wrong = idx.clone();
            wrong[0] = n;
            let r = run(&p[..n], &wrong, need, n, k);
            assert!(
                matches!(r, Err(LinalgError::Size(e)) if e.what == "p"),
                "k {k}"
            );
            // The smallest buffers that hold the factor are enough.
            factor_gathered(&p, n, &idx, &mut l[..need], n, &mut dinv[..k]).unwrap();
        }
    }

    #[test]
    fn owning_factor() {
        let n = 5;
        let p = spd(n, 9);
        let mut c = Cholesky::new(n);
        assert_eq!(c.dim(), n);
        c.factor(&p).unwrap();
        let b: Vec<f64> = (0..2 * n).map(|i| i as f64 - 3.0).collect();
        let mut x = b.clone();
        c.solve_in_place(&mut x).unwrap();
        for col in 0..2 {
            for i in 0..n {
                let r: f64 = (0..n).map(|j| p[j * n + i] * x[col * n + j]).sum();
                assert!((r - b[col * n + i]).abs() < 1e-10);
            }
        }
        let (l, dinv) = c.parts();
        assert_eq!((l.len(), dinv.len()), (n * n, n));
        assert!(c.inverse_trace(&mut [0.0; 5]).unwrap() > 0.0);
        assert!(c.factor(&p[..n * n - 1]).is_err());
    }
}
