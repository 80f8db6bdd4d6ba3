//! Bounded-input quadratic programs of the inner loop (eq. 9) and the solvers
//! that compare saturation handling: the project's own active-set method,
//! Clarabel, OSQP (feature `osqp`) and the post-saturated feedback-linearization
//! baseline (PSFL).
//!
//! The problem is `min 1/2 u'Pu + f'u` subject to `lower <= u <= upper` and
//! optionally `lower_a <= A u <= upper_a`. Multipliers are signed, with the
//! stationarity condition `P u + f + y_box + A' y_rows = 0`: a multiplier is
//! positive at an upper bound and negative at a lower bound.

mod error;
mod problem;
mod solution;
mod solver;

pub use error::QpError;
pub use problem::InputQp;
pub use solution::{Active, Solution, Status};
pub use solver::InputSolver;
