//! The [`InputSolver`] trait that every inner-loop solver implements.

use crate::{InputQp, QpError, Solution};

/// A solver for [`InputQp`]: set up once for a size, then solve many times,
/// warm-starting each solve from the previous one.
///
/// `solve` must not allocate once `setup` has run. Solver outcomes
/// (iteration limit, infeasibility) are reported in [`Solution::status`];
/// `Err` is reserved for problems the solver was not set up for.
pub trait InputSolver {
    /// The solver's name as used in configuration (`active-set`, `clarabel`, ...).
    fn name(&self) -> &str;

    /// Prepares for problems with `n` variables and up to `row_capacity` general rows.
    fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError>;

    /// Solves `qp`, warm-started from the previous call, into `solution`
    /// (sized by [`Solution::new`] with the same `n` and row capacity).
    fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError>;

    /// Forgets the warm start, so that the next solve is a cold start.
    fn reset(&mut self) {}
}
