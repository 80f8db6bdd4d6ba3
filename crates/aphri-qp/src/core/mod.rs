//! The problem, the solution and its status, the KKT check, the solver
//! contract and the errors, and what every solver's `solve` shares.

pub(crate) mod error;
pub(crate) mod kkt;
pub(crate) mod problem;
pub(crate) mod shared;
pub(crate) mod solution;
pub(crate) mod solver;
pub(crate) mod status;
