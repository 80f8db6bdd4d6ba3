//! Every kernel against nalgebra's implementation of the same operation (or
//! the definition), on random well- and ill-conditioned matrices, for the
//! size-fixed dimensions and beyond.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_linalg::{LinalgError, cholesky, lu, mul_add, product};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// A symmetric positive definite `n x n` matrix `Q diag(s) Q'` with
/// eigenvalues spread log-uniformly over `[1, cond]` and `Q` from the QR of
/// the random `a` (column-major, `n * n` entries).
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

/// A permutation of `0..n` from `seed`, truncated to `k` entries.
fn scrambled(n: usize, k: usize, seed: u64) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    let mut s = seed;
    for i in (1..n).rev() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        idx.swap(i, (s >> 33) as usize % (i + 1));
    }
    idx.truncate(k);
    idx
}

/// `L` (dimension `k`, leading dimension `ld`) as a dense lower triangle.
fn lower(l: &[f64], ld: usize, k: usize) -> DMatrix<f64> {
    DMatrix::from_fn(k, k, |i, j| if i >= j { l[j * ld + i] } else { 0.0 })
}

fn max_rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

proptest! {
    /// The factor equals nalgebra's (the Cholesky factor with a positive
    /// diagonal is unique), the reciprocal pivots are the reciprocals of its
    /// diagonal to a few roundings, and the solves (one vector, several
    /// columns) agree with nalgebra's solve to a small multiple of
    /// `cond * eps`.
    #[test]
    fn factor_and_solves(
        n in 1usize..=14,
        a in proptest::collection::vec(-1.0f64..1.0, 14 * 14),
        rhs in proptest::collection::vec(-10.0f64..10.0, 3 * 14),
        log_cond in 0.0f64..6.0,
        pad in 0usize..3,
    ) {
        let cond = 10f64.powf(log_cond);
        let p = conditioned(n, &a[..n * n], cond);
        let ld = n + pad;
        let (mut l, mut dinv) = (vec![f64::NAN; ld * n], vec![0.0; n]);
        cholesky::factor(p.as_slice(), n, &mut l, ld, &mut dinv).unwrap();
        let want = p.clone().cholesky().unwrap();
        prop_assert!(max_rel(&lower(&l, ld, n), &want.l()) <= 1e-12 * cond.sqrt().max(1.0) * 10.0);
        for j in 0..n {
            // `sqrt(d) * (1 / d)` is three roundings from `1 / sqrt(d)`, and
            // `1 / L[j][j]` as computed here two more.
            let near = 1.0 / l[j * ld + j];
            prop_assert!((dinv[j] - near).abs() <= 3.0 * f64::EPSILON * near);
        }
        let b = DMatrix::from_column_slice(n, 3, &rhs[..3 * n]);
        let x_want = want.solve(&b);
        let scale = x_want.amax().max(1e-300);
        let tol = 50.0 * cond * f64::EPSILON * scale;
        let mut x = b.clone();
        // Several columns need leading dimension n in x; the factor keeps ld.
        cholesky::solve_columns(&l, ld, &dinv, n, x.as_mut_slice()).unwrap();
        prop_assert!((&x - &x_want).amax() <= tol);
        let mut one = b.column(0).clone_owned();
        cholesky::solve(&l, ld, &dinv, n, one.as_mut_slice()).unwrap();
        prop_assert!((&one - x_want.column(0)).amax() <= tol);
        // The forward and backward halves separately: L y = b, L' x = y.
        let mut y = b.column(1).clone_owned();
        cholesky::forward(&l, ld, &dinv, n, y.as_mut_slice()).unwrap();
        let y_want = want.l().solve_lower_triangular(&b.column(1)).unwrap();
        prop_assert!((&y - &y_want).amax() <= 50.0 * cond * f64::EPSILON * y_want.amax().max(1.0));
        cholesky::backward(&l, ld, &dinv, n, y.as_mut_slice()).unwrap();
        prop_assert!((&y - x_want.column(1)).amax() <= tol);
        // The owning factor is the same factor.
        let mut c = cholesky::Cholesky::new(n);
        c.factor(p.as_slice()).unwrap();
        let mut xc = b.clone();
        c.solve_in_place(xc.as_mut_slice()).unwrap();
        prop_assert!((&xc - &x_want).amax() <= tol);
        // trace(P^-1) against nalgebra's inverse.
        let trace = c.inverse_trace(&mut vec![0.0; n]).unwrap();
        let trace_want = want.inverse().trace();
        prop_assert!((trace - trace_want).abs() <= 50.0 * cond * f64::EPSILON * trace_want);
    }

    /// The box-only path (size-fixed factorization of a permuted principal
    /// submatrix, its unit form, the fused solve) against nalgebra's
    /// Cholesky solve of the same submatrix, for every size the kernels
    /// specialize and two beyond, at condition numbers up to 1e6: the
    /// forward error stays within a small multiple of `cond * eps`.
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
        let idx = scrambled(n, n - drop.min(n - 1), seed);
        let k = idx.len();
        // NaN wherever the kernels must not read (above the diagonals).
        let (mut l, mut dinv) = (vec![f64::NAN; n * n], vec![0.0; n]);
        cholesky::factor_gathered(p.as_slice(), n, &idx, &mut l, n, &mut dinv).unwrap();
        let (mut m, mut d2) = (vec![f64::NAN; n * n], vec![0.0; n]);
        cholesky::unit_form(&l, n, &dinv, k, &mut m, &mut d2).unwrap();
        let mut out = vec![0.0; n];
        cholesky::solve_gathered_neg(&m, n, &d2, &idx, &rhs[..n], &mut out).unwrap();
        let sub = DMatrix::from_fn(k, k, |i, j| p[(idx[i], idx[j])]);
        let b = DVector::from_fn(k, |i, _| rhs[idx[i]]);
        let want = sub.cholesky().unwrap().solve(&b);
        let scale = want.amax().max(1e-300);
        for (q, &j) in idx.iter().enumerate() {
            let err = (out[j] + want[q]).abs() / scale;
            prop_assert!(err <= 50.0 * cond * f64::EPSILON, "k {k}: error {err:e} at cond {cond:e}");
        }
    }

    /// A rank-one update, then the downdate by the same vector: each the
    /// Cholesky factor (nalgebra's) of `S + w w'` and of `S` again.
    #[test]
    fn rank_one_update_and_downdate(
        n in 1usize..=14,
        a in proptest::collection::vec(-1.0f64..1.0, 14 * 14),
        w in proptest::collection::vec(-2.0f64..2.0, 14),
        log_cond in 0.0f64..4.0,
    ) {
        let cond = 10f64.powf(log_cond);
        let p = conditioned(n, &a[..n * n], cond);
        let (mut l, mut dinv) = (vec![0.0; n * n], vec![0.0; n]);
        cholesky::factor(p.as_slice(), n, &mut l, n, &mut dinv).unwrap();
        let wv = DVector::from_column_slice(&w[..n]);
        let up_want = (&p + &wv * wv.transpose()).cholesky().unwrap();
        let mut work = w[..n].to_vec();
        cholesky::rank1_update(&mut l, n, n, &mut work).unwrap();
        prop_assert!(max_rel(&lower(&l, n, n), &up_want.l()) <= 1e-10 * cond);
        let mut work = w[..n].to_vec();
        cholesky::rank1_downdate(&mut l, n, n, &mut work).unwrap();
        let want = p.clone().cholesky().unwrap();
        prop_assert!(max_rel(&lower(&l, n, n), &want.l()) <= 1e-9 * cond);
        // Downdating by a vector that leaves S indefinite fails as such.
        let big: Vec<f64> = (0..n).map(|i| if i == 0 { 2.0 * l[0] } else { 0.0 }).collect();
        let mut work = big.clone();
        let r = cholesky::rank1_downdate(&mut l, n, n, &mut work);
        let failed = matches!(r, Err(LinalgError::NotPositiveDefinite { index: 0, .. }));
        prop_assert!(failed);
    }

    /// Deleting any position by Givens rotations gives nalgebra's factor of
    /// the matrix without that row and column, and rotates `V = L^{-1} X`
    /// into `L_new^{-1} X_new`; appending the row back (`set_last_row`)
    /// gives the factor of the matrix with the variable moved last.
    #[test]
    fn givens_delete_and_append(
        n in 2usize..=14,
        del in 0usize..14,
        a in proptest::collection::vec(-1.0f64..1.0, 14 * 14),
        x in proptest::collection::vec(-1.0f64..1.0, 2 * 14),
        log_cond in 0.0f64..4.0,
    ) {
        let del = del % n;
        let cond = 10f64.powf(log_cond);
        let p = conditioned(n, &a[..n * n], cond);
        let (mut l, mut dinv) = (vec![0.0; n * n], vec![0.0; n]);
        cholesky::factor(p.as_slice(), n, &mut l, n, &mut dinv).unwrap();
        let mut v = x[..2 * n].to_vec();
        for c in 0..2 {
            cholesky::forward(&l, n, &dinv, n, &mut v[c * n..c * n + n]).unwrap();
        }
        cholesky::delete(&mut l, n, n, del, Some((&mut v, n, 2))).unwrap();
        cholesky::reciprocals(&l, n, del, n - 1, &mut dinv).unwrap();
        let keep: Vec<usize> = (0..n).filter(|&i| i != del).collect();
        let sub = DMatrix::from_fn(n - 1, n - 1, |i, j| p[(keep[i], keep[j])]);
        let want = sub.clone().cholesky().unwrap();
        prop_assert!(max_rel(&lower(&l, n, n - 1), &want.l()) <= 1e-11 * cond);
        for c in 0..2 {
            let xn = DVector::from_fn(n - 1, |i, _| x[c * n + keep[i]]);
            let vn = want.l().solve_lower_triangular(&xn).unwrap();
            for r in 0..n - 1 {
                prop_assert!((vn[r] - v[c * n + r]).abs() <= 1e-9 * cond * (1.0 + vn.amax()));
            }
        }
        // Append the deleted variable back, as the last one.
        let k = n - 1;
        let mut z: Vec<f64> = keep.iter().map(|&q| p[(q, del)]).collect();
        cholesky::forward(&l, n, &dinv, k, &mut z).unwrap();
        let d = p[(del, del)] - z.iter().map(|v| v * v).sum::<f64>();
        cholesky::set_last_row(&mut l, n, k, &z, d.sqrt()).unwrap();
        let mut order = keep.clone();
        order.push(del);
        let moved = DMatrix::from_fn(n, n, |i, j| p[(order[i], order[j])]);
        prop_assert!(max_rel(&lower(&l, n, n), &moved.cholesky().unwrap().l()) <= 1e-10 * cond);
    }

    /// Gaussian elimination against nalgebra's LU on well-conditioned
    /// non-symmetric matrices with a permuted dominant part (so that
    /// pivoting is exercised).
    #[test]
    fn lu_solve_matches_nalgebra(
        n in 1usize..14,
        seed in proptest::collection::vec(-2.0f64..2.0, 200),
    ) {
        let a = DMatrix::from_fn(n, n, |i, j| {
            let base = seed[(i * 13 + j * 7) % seed.len()];
            if (i + 1) % n == j { base + 4.0 } else { base * 0.3 }
        });
        let b = DVector::from_fn(n, |i, _| seed[(i * 5 + 3) % seed.len()]);
        let expect = a.clone().lu().solve(&b).unwrap();
        let mut work = a.clone();
        let mut x = b.clone();
        lu::solve_in_place(work.as_mut_slice(), x.as_mut_slice()).unwrap();
        prop_assert!((&x - &expect).norm() <= 1e-10 * (1.0 + expect.norm()));
        prop_assert!((&a * &x - &b).norm() <= 1e-10 * (1.0 + b.norm()));
    }

    /// The size-fixed Gram kernel adds each entry's terms in index order
    /// (unfused, its exception to the FMA policy): equal to that sequential sum
    /// bit for bit, hence exactly symmetric, and equal to nalgebra's
    /// `E'E`, `E'r` to rounding; other sizes to rounding.
    #[test]
    fn gram_update(
        n in 1usize..=13,
        rows in 1usize..=13,
        six in proptest::bool::ANY,
        seed in proptest::collection::vec(-3.0f64..3.0, 169),
        w in 0.1f64..10.0,
    ) {
        let k = if six { 6 } else { rows };
        let e: Vec<f64> = seed.iter().copied().cycle().take(k * n).collect();
        let r: Vec<f64> = seed.iter().rev().copied().take(k).collect();
        let start = DMatrix::from_fn(n, n, |i, j| ((i + j) as f64).sin());
        let mut p = start.clone();
        let mut f = DVector::from_element(n, 0.25);
        product::add_gram(p.as_mut_slice(), f.as_mut_slice(), n, &e, k, k, &r, w).unwrap();
        let em = DMatrix::from_column_slice(k, n, &e);
        let rv = DVector::from_column_slice(&r);
        let p_want = &start + em.transpose() * &em * w;
        let f_want = DVector::from_element(n, 0.25) + em.transpose() * &rv * w;
        let scale = 1.0 + p_want.amax() + f_want.amax();
        prop_assert!((&p - &p_want).amax() <= 1e-13 * scale);
        prop_assert!((&f - &f_want).amax() <= 1e-13 * scale);
        prop_assert_eq!(&p, &p.transpose());
        let fixed = (6..=12).contains(&n) && (k == n || (k == 6 && n > 6));
        if fixed {
            let sequential = |a: usize, b: &[f64]| {
                (0..k).fold(0.0, |s, q| s + e[a * k + q] * b[q])
            };
            let p_seq = DMatrix::from_fn(n, n, |i, j| {
                mul_add(w, sequential(i, &e[j * k..j * k + k]), start[(i, j)])
            });
            let f_seq = DVector::from_fn(n, |i, _| mul_add(w, sequential(i, &r), 0.25));
            prop_assert_eq!(&p, &p_seq);
            prop_assert_eq!(&f, &f_seq);
        }
    }

    /// `C = A B` against nalgebra for every fixed `(6, inner)` copy, the
    /// size-fixed row counts and run-time sizes.
    #[test]
    fn matmul_matches_nalgebra(
        m in 1usize..=14,
        inner in 0usize..=14,
        cols in 0usize..=5,
        seed in proptest::collection::vec(-3.0f64..3.0, 196),
    ) {
        let a = DMatrix::from_fn(m, inner, |i, j| seed[(i * 14 + j) % 196]);
        let b = DMatrix::from_fn(inner, cols, |i, j| seed[(i * 5 + j * 3 + 7) % 196]);
        let mut c = DMatrix::from_element(m, cols, f64::NAN);
        product::matmul(a.as_slice(), b.as_slice(), c.as_mut_slice(), m, inner, cols).unwrap();
        let want = &a * &b;
        prop_assert!((&c - &want).amax() <= 1e-13 * (1.0 + want.amax()));
    }
}

#[test]
fn singular_systems_are_reported() {
    let mut a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0]);
    let mut b = DVector::from_row_slice(&[1.0, 2.0, 3.0]);
    let r = lu::solve_in_place(a.as_mut_slice(), b.as_mut_slice());
    assert!(matches!(r, Err(LinalgError::Singular { .. })));
    let mut a = DMatrix::from_element(2, 2, f64::NAN);
    let mut b = DVector::from_element(2, 1.0);
    assert!(lu::solve_in_place(a.as_mut_slice(), b.as_mut_slice()).is_err());
    assert!(matches!(
        lu::solve_in_place(&mut [1.0; 3], &mut [1.0; 2]),
        Err(LinalgError::Size(_))
    ));
    let mut indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    let mut c = cholesky::Cholesky::new(2);
    let err = c.factor(indefinite.as_mut_slice()).unwrap_err();
    assert!(matches!(err, LinalgError::NotPositiveDefinite { index: 1, pivot } if pivot < 0.0));
}
