//! Heap allocation in `solve` after `setup` (box only and with rows, cold and
//! warm, P changing or not): none for active-set, PSFL and OSQP (asserted);
//! some at every solve for Clarabel (asserted too, with the count printed),
//! inside the Clarabel crate's own `solve`: the wrapper refreshes `P`, `q`,
//! `A_c` and `b_c` in place on a persistent solver and allocates nothing
//! itself. Its own test binary because it installs a counting global
//! allocator.
#![allow(clippy::unwrap_used, missing_docs)]

mod qp_common;

use aphri_qp::{InputQp, InputSolver, Solution, Solver, SolverKind, SolverSettings};
use qp_common::*;

use aphri_testkit::{CountingAllocator, allocations_in};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// A sequence of related problems: P and f drift, bounds fixed; `m` rows.
fn sequence(m: usize, fixed_p: bool) -> Vec<InputQp> {
    let mut rng = Rng(99);
    let base = random_qp(
        &mut rng,
        Shape {
            n: 9,
            m,
            log_cond: 3.0,
            inside: false,
            fixed: 0.1,
            infinite: 0.0,
            equal_rows: 0.2,
            infeasible: false,
        },
    );
    (0..50)
        .map(|k| {
            let mut q = base.clone();
            let t = k as f64 * 0.1;
            if !fixed_p {
                let p = q.p() * (1.0 + 0.1 * t.sin());
                q.set_quadratic(p.as_view()).unwrap();
            }
            let f = q.f().map(|v| v * (1.0 + 0.5 * t.cos()) + 0.3 * t.sin());
            q.set_linear(f.as_slice()).unwrap();
            q
        })
        .collect()
}

/// Allocations in each solve after the first (which may build caches).
fn count(kind: SolverKind, seq: &[InputQp]) -> Vec<usize> {
    let cap = seq[0].row_capacity();
    let mut s = Solver::with_setup(kind, &SolverSettings::default(), 9, cap).unwrap();
    let mut sol = Solution::new(9, cap);
    s.solve(&seq[0], &mut sol).unwrap();
    let mut per_solve = Vec::with_capacity(seq.len());
    for (k, qp) in seq.iter().enumerate().skip(1) {
        let mut outcome = Ok(());
        per_solve.push(allocations_in(|| {
            if k == 25 {
                s.reset();
            }
            outcome = s.solve(qp, &mut sol);
        }));
        outcome.unwrap();
    }
    per_solve
}

/// Counts the available solvers that `keep` accepts, over the sequences;
/// returns
/// `(solver, rows, P fixed, allocations per solve)`.
fn measure(keep: impl Fn(SolverKind) -> bool) -> Vec<(SolverKind, usize, bool, Vec<usize>)> {
    let mut out = Vec::new();
    for (m, fixed_p) in [(0, false), (0, true), (6, false), (6, true)] {
        let seq = sequence(m, fixed_p);
        for kind in SolverKind::ALL
            .into_iter()
            .filter(|&k| k.available() && keep(k))
        {
            let per_solve = count(kind, &seq);
            let n: usize = per_solve.iter().sum();
            let per = n as f64 / per_solve.len() as f64;
            println!(
                "{kind:>10} rows {m} P fixed {fixed_p:5}: {n} allocations in {} solves ({per:.1} per solve)",
                per_solve.len()
            );
            out.push((kind, m, fixed_p, per_solve));
        }
    }
    out
}

#[test]
fn solve_does_not_allocate_after_setup() {
    let measured = measure(|k| k != SolverKind::Clarabel);
    // Active set and PSFL always; OSQP when the feature compiles it in.
    let kinds = if SolverKind::Osqp.available() { 3 } else { 2 };
    assert_eq!(measured.len(), 4 * kinds);
    for (kind, m, fixed_p, per_solve) in measured {
        assert!(
            per_solve.iter().all(|&n| n == 0),
            "{kind} allocated in solve (rows {m}, P fixed {fixed_p}): {per_solve:?}"
        );
    }
}

/// Clarabel's interior-point `solve` allocates at every call (7 times per
/// solve box-only, 11 with six rows when this was written), in the Clarabel
/// crate: which is why the controller's step allocates when it solves a QP
/// with Clarabel (see the book's controller chapter).
#[test]
fn clarabel_solve_allocates_at_every_call() {
    let measured = measure(|k| k == SolverKind::Clarabel);
    assert_eq!(measured.len(), 4);
    for (_, m, fixed_p, per_solve) in measured {
        assert!(
            per_solve.iter().all(|&n| n > 0),
            "rows {m}, P fixed {fixed_p}: {per_solve:?}"
        );
    }
}

#[test]
fn the_counter_counts() {
    let n = allocations_in(|| {
        let v = std::hint::black_box(vec![1u8; 10]);
        drop(v);
    });
    assert_eq!(n, 1);
}
