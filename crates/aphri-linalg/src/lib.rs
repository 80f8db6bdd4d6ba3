//! The workspace's small dense kernels, on flat column-major slices: the
//! Cholesky factorization with its solves, updates and deletes
//! ([`cholesky`], and the owning [`Cholesky`]), Gaussian elimination
//! ([`lu`]), products and Gram updates ([`product`]), and the vector
//! primitives [`dot`], [`axpy`] and [`mul_add`].
//!
//! One storage layout: a matrix of `k` rows is stored by columns with a
//! leading dimension `ld >= k` (entry `(i, j)` at `j * ld + i`). A Cholesky
//! factor is the lower triangle `L` (`S = L L'`) in that layout, its
//! diagonal included, with the reciprocals of the pivots (`dinv`) alongside.
//!
//! One FMA policy: every multiply-add goes through [`mul_add`], fused iff
//! the cargo feature `fma` is on, whatever CPU the build targets.
//!
//! Every public kernel checks the lengths of its slices against its
//! dimensions once, on entry, and returns [`LinalgError`] instead of
//! panicking; the inner loops then run on size-fixed copies (dimensions 1 to
//! 12, fully unrolled on stack arrays) or on the run-time loops with the
//! same arithmetic. Nothing allocates except the constructor of
//! [`Cholesky`].

// Dense kernels index several parallel arrays in one loop; iterator chains
// would obscure the equations.
#![allow(clippy::needless_range_loop)]

/// Calls `$kernel::<K>(args)` with `K = $k` for the sizes of the control
/// loop (1 to 12: fully unrolled copies on stack arrays), else `$fallback`
/// (the run-time loops, same arithmetic).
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

pub mod cholesky;
mod error;
pub mod lu;
pub mod product;

pub use cholesky::{Cholesky, FixedCholesky};
pub use error::{IndexError, LeadingDimensionError, LinalgError, SizeError};

/// `a * b + c`: the workspace's one FMA policy. With the cargo feature
/// `fma` it is fused (`f64::mul_add`: one rounding, an instruction where the
/// CPU has FMA and a correctly rounded library call where it does not);
/// without it, a multiply and an add (Rust never contracts them). Either way
/// the result depends on the feature, never on the CPU the build targets.
#[inline(always)]
pub fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    if cfg!(feature = "fma") {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `sum_i a_i b_i` over the common length of `a` and `b`.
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

/// `y += alpha x` over the common length of `x` and `y`.
#[inline]
pub fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = mul_add(alpha, xi, *yi);
    }
}

/// Bitwise equality of two slices (`false` if their lengths differ), without
/// early exit so that it vectorizes (a scalar float compare of 81 entries
/// cost more than the rest of an f-only solve). `-0.0` and `0.0` differ,
/// which is harmless for its use: detecting unchanged data to skip work.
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

/// Entries a column-major matrix of `rows x cols` with leading dimension
/// `ld` spans (the last column ends at row `rows`); saturates on overflow,
/// so that an absurd size fails the length check.
#[inline(always)]
fn span(ld: usize, rows: usize, cols: usize) -> usize {
    if cols == 0 || rows == 0 {
        0
    } else {
        ld.saturating_mul(cols - 1).saturating_add(rows)
    }
}

/// `Ok` if `len >= need`, else the size error for `what`.
#[inline(always)]
fn check_len(what: &'static str, len: usize, need: usize) -> Result<(), LinalgError> {
    if len < need {
        Err(LinalgError::size(what, need, len))
    } else {
        Ok(())
    }
}

/// `Ok` if a matrix of `rows` rows fits its leading dimension `ld`.
#[inline(always)]
fn check_ld(what: &'static str, ld: usize, rows: usize) -> Result<(), LinalgError> {
    if ld < rows {
        Err(LinalgError::leading_dimension(what, ld, rows))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_primitives() {
        let a: Vec<f64> = (0..11).map(|i| i as f64 * 0.5).collect();
        let b: Vec<f64> = (0..11).map(|i| 1.0 - i as f64).collect();
        let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - naive).abs() < 1e-12);
        assert_eq!(dot(&a[..3], &b), dot(&a[..3], &b[..3]));
        let mut y = b.clone();
        axpy(2.0, &a, &mut y);
        assert!(
            y.iter()
                .zip(&a)
                .zip(&b)
                .all(|((y, a), b)| *y == 2.0 * a + b)
        );
        assert!(same_bits(&a, &a.clone()));
        assert!(!same_bits(&a, &b));
        assert!(!same_bits(&a, &a[..3]));
        assert!(!same_bits(&[0.0], &[-0.0]));
        assert_eq!(span(5, 3, 0), 0);
        assert_eq!(span(5, 3, 2), 8);
        assert_eq!(span(usize::MAX, 3, 3), usize::MAX);
    }
}
