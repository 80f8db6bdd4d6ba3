//! Zero heap allocation in `solve` after `setup`: asserted for active-set and
//! PSFL (box only and with rows, cold and warm, P changing or not); reported
//! (not asserted) for Clarabel and OSQP. Its own test binary because it
//! installs a counting global allocator.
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

/// Allocations in the solves after the first (which may build caches).
fn count(kind: SolverKind, seq: &[InputQp]) -> usize {
    let cap = seq[0].row_capacity();
    let mut s = Solver::with_setup(kind, &SolverSettings::default(), 9, cap).unwrap();
    let mut sol = Solution::new(9, cap);
    s.solve(&seq[0], &mut sol).unwrap();
    let mut total = 0;
    for (k, qp) in seq.iter().enumerate().skip(1) {
        total += allocations_in(|| {
            if k == 25 {
                s.reset();
            }
            s.solve(qp, &mut sol).unwrap();
        });
    }
    total
}

#[test]
fn solve_does_not_allocate_after_setup() {
    for (m, fixed_p) in [(0, false), (0, true), (6, false), (6, true)] {
        let seq = sequence(m, fixed_p);
        for kind in SolverKind::ALL.into_iter().filter(|k| k.available()) {
            let n = count(kind, &seq);
            let per = n as f64 / (seq.len() - 1) as f64;
            println!(
                "{kind:>10} rows {m} P fixed {fixed_p:5}: {n} allocations in {} solves ({per:.1} per solve)",
                seq.len() - 1
            );
            if matches!(kind, SolverKind::ActiveSet | SolverKind::Psfl) {
                assert_eq!(n, 0, "{kind} allocated in solve");
            }
        }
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
