//! Bounded-input quadratic programs of the inner loop (eq. 9) and the solvers
//! that compare saturation handling: the project's own active-set method,
//! Clarabel, OSQP (feature `osqp`) and the post-saturated feedback-linearization
//! baseline (PSFL).
//!
//! The problem is `min 1/2 u'Pu + f'u` subject to `lower <= u <= upper` and
//! optionally `lower_a <= A u <= upper_a`. Multipliers are signed, with the
//! stationarity condition `P u + f + y_box + A' y_rows = 0`: a multiplier is
//! positive at an upper bound and negative at a lower bound.

// Dense kernels index several parallel arrays in one loop; iterator chains
// would obscure the equations.
#![allow(clippy::needless_range_loop)]

mod core;
mod record;
mod registry;
mod replay;
mod solvers;
pub mod testing;

// The modules' former paths, until their users move to the new ones.
use crate::core::{error, kkt, problem, solution, solver};
use solvers::{active_set, builtin as select, clarabel, osqp, psfl};

pub use active_set::{ActiveSet, ActiveSetSettings};
pub use clarabel::{Clarabel, ClarabelSettings};
pub use error::QpError;
pub use kkt::{KktResidual, KktWorkspace, kkt_residual, kkt_residual_with};
#[cfg(feature = "osqp")]
pub use osqp::Osqp;
pub use osqp::OsqpSettings;
pub use problem::InputQp;
pub use psfl::{Psfl, PsflSettings};
pub use record::{
    QpRecorder, RecordError, parse_line, read_sequence, read_sequence_from, to_json_line,
};
pub use registry::{SolverBuilder, SolverRegistry};
pub use replay::{ReplayReport, replay, replay_repeated};
pub use select::{Solver, SolverKind, SolverSettings};
pub use solution::{Active, Solution, Status};
pub use solver::InputSolver;

use aphri_linalg::LinalgError;

/// A kernel's result as "positive definite or not": `Ok(false)` for
/// [`LinalgError::NotPositiveDefinite`] (a property of the data, which the
/// solvers report in their status), every other error passed on.
#[inline]
fn definite(r: Result<(), LinalgError>) -> Result<bool, LinalgError> {
    match r {
        Ok(()) => Ok(true),
        Err(LinalgError::NotPositiveDefinite { .. }) => Ok(false),
        Err(e) => Err(e),
    }
}
