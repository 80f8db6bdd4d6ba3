//! The built-in solvers, one module each, and their selection by name.

pub(crate) mod active_set;
pub(crate) mod builtin;
pub(crate) mod clarabel;
pub(crate) mod osqp;
pub(crate) mod psfl;
