//! Bounded-input quadratic programs of the inner loop (eq. 9) and the solvers
//! that compare saturation handling: the project's own active-set method,
//! Clarabel, OSQP (feature `osqp`) and the post-saturated feedback-linearization
//! baseline (PSFL).
//!
//! The problem is `min 1/2 u'Pu + f'u` subject to `lower <= u <= upper` and
//! optionally `lower_a <= A u <= upper_a`. Multipliers are signed, with the
//! stationarity condition `P u + f + y_box + A' y_rows = 0`: a multiplier is
//! positive at an upper bound and negative at a lower bound.
//!
//! The crate is a core and the solvers around it. `core` holds the problem
//! ([`InputQp`]), the [`Solution`] and its [`Status`], the KKT check
//! ([`kkt_residual`]), the solver contract ([`InputSolver`]), the errors and
//! what every solver's `solve` shares; `solvers` holds one module per
//! built-in solver and the list that registers them ([`Solver`],
//! [`SolverKind`], [`SolverSettings`]). Around them: selection by name
//! ([`SolverRegistry`]), recording and replaying sequences of problems, and
//! the conformance harness ([`testing`]).

// Dense kernels index several parallel arrays in one loop; iterator chains
// would obscure the equations.
#![allow(clippy::needless_range_loop)]

mod core;
mod record;
mod registry;
mod replay;
mod solvers;
pub mod testing;

pub use crate::core::error::QpError;
pub use crate::core::kkt::{KktResidual, KktWorkspace, kkt_residual, kkt_residual_with};
pub use crate::core::problem::InputQp;
pub use crate::core::solution::{Active, Solution};
pub use crate::core::solver::InputSolver;
pub use crate::core::status::Status;
pub use record::{
    QpRecorder, RecordError, parse_line, read_sequence, read_sequence_from, to_json_line,
};
pub use registry::{SolverBuilder, SolverRegistry};
pub use replay::{ReplayReport, replay, replay_repeated};
// The built-in solvers and their settings (`ActiveSet`, `ActiveSetSettings`,
// ...) and the enums over them (`Solver`, `SolverKind`, `SolverSettings`).
pub use solvers::*;
