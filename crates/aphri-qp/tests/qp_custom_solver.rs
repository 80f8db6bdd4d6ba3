//! How to add one's own solver: implement `InputSolver`, wrap it in
//! `Solver::custom`, and use it wherever a built-in solver is used. The book
//! chapter "Inner loop" includes the code between the ANCHOR lines.
#![allow(clippy::unwrap_used, missing_docs)]

mod qp_common;

use qp_common::*;

// ANCHOR: custom_solver
use aphri_qp::{Active, InputQp, InputSolver, QpError, Solution, Solver, Status};

/// Projected gradient descent on the box (rows are ignored): a deliberately
/// simple example, not a recommendation.
struct ProjectedGradient {
    n: usize,
    steps: usize,
    grad: Vec<f64>,
}

impl InputSolver for ProjectedGradient {
    fn name(&self) -> &str {
        "projected-gradient"
    }

    fn setup(&mut self, n: usize, _row_capacity: usize) -> Result<(), QpError> {
        self.n = n;
        self.grad = vec![0.0; n]; // all allocation happens here, none in solve
        Ok(())
    }

    fn solve(&mut self, qp: &InputQp, sol: &mut Solution) -> Result<(), QpError> {
        if qp.n() != self.n {
            return Err(QpError::Dimension {
                what: "projected-gradient: n",
                expected: self.n.to_string(),
                got: qp.n().to_string(),
            });
        }
        let (p, f) = (qp.p(), qp.f());
        // Step 1 / L with L bounded by the largest absolute row sum of P.
        let l = (0..self.n)
            .map(|i| p.row(i).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        // Warm start: sol.u still holds the previous answer.
        for _ in 0..self.steps {
            for i in 0..self.n {
                self.grad[i] = p.row(i).dot(&sol.u.transpose()) + f[i];
            }
            for i in 0..self.n {
                sol.u[i] = (sol.u[i] - self.grad[i] / l).clamp(qp.lower()[i], qp.upper()[i]);
            }
        }
        for i in 0..self.n {
            let g = p.row(i).dot(&sol.u.transpose()) + f[i];
            let (at_lo, at_hi) = (sol.u[i] <= qp.lower()[i], sol.u[i] >= qp.upper()[i]);
            sol.box_active[i] = match (at_lo, at_hi) {
                (true, true) => Active::Equal,
                (true, false) => Active::Lower,
                (false, true) => Active::Upper,
                _ => Active::Inactive,
            };
            // Signed multiplier from stationarity where a bound is active.
            sol.y_box[i] = if sol.box_active[i] == Active::Inactive {
                0.0
            } else {
                -g
            };
        }
        sol.y_rows.fill(0.0);
        sol.rows_ignored = qp.m() > 0;
        sol.objective = qp.objective(&sol.u);
        sol.iterations = self.steps;
        sol.status = Status::Optimal; // a real solver would test convergence
        Ok(())
    }
}

/// Plugged in next to the built-in solvers.
fn make_custom() -> Solver {
    Solver::custom(Box::new(ProjectedGradient {
        n: 0,
        steps: 5000,
        grad: Vec::new(),
    }))
}
// ANCHOR_END: custom_solver

#[test]
fn a_custom_solver_plugs_in_and_agrees_with_active_set() {
    let qp = random_qp(&mut Rng(1), Shape::box_only(9));
    let mut solver = make_custom();
    solver.setup(9, 0).unwrap();
    assert_eq!(solver.name(), "projected-gradient");
    assert_eq!(solver.kind(), None);
    let sol = solve(&mut solver, &qp);
    let exact = solve_cold(aphri_qp::ActiveSet::default(), &qp);
    assert!(
        rel_dist(&sol.u, &exact.u) < 1e-6,
        "{} vs {}",
        sol.u,
        exact.u
    );
    assert!(aphri_qp::kkt_residual(&qp, &sol).max() < 1e-6);
}
