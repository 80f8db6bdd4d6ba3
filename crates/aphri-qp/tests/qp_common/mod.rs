//! Shared helpers of the QP integration tests. The problem generator is the
//! conformance harness's (`aphri_qp::testing`); these are the few helpers
//! on top of it that panic instead of returning errors.
#![allow(dead_code, unused_imports, clippy::unwrap_used)]

pub use aphri_qp::testing::{Rng, Shape, rel_diff, rel_dist, spd};
use aphri_qp::{InputQp, InputSolver, Solution, Status, kkt_residual};

/// `aphri_qp::testing::random_qp`, which cannot fail for a valid shape.
pub fn random_qp(rng: &mut Rng, shape: Shape) -> InputQp {
    aphri_qp::testing::random_qp(rng, shape).unwrap()
}

/// Solves `qp` with `solver` (set up for it) into a fresh solution.
pub fn solve(solver: &mut dyn InputSolver, qp: &InputQp) -> Solution {
    let mut sol = Solution::new(qp.n(), qp.row_capacity());
    solver.solve(qp, &mut sol).unwrap();
    sol
}

/// A freshly set-up solver's solution.
pub fn solve_cold<S: InputSolver>(mut solver: S, qp: &InputQp) -> Solution {
    solver.setup(qp.n(), qp.row_capacity()).unwrap();
    solve(&mut solver, qp)
}

/// Asserts optimality with KKT residual below `tol`.
pub fn assert_kkt(name: &str, qp: &InputQp, sol: &Solution, tol: f64) {
    assert_eq!(
        sol.status,
        Status::Optimal,
        "{name}: status {:?}",
        sol.status
    );
    let r = kkt_residual(qp, sol);
    assert!(r.max() <= tol, "{name}: KKT residual {r:?} above {tol}");
}
