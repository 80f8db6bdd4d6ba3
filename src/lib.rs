//! aphri: a toolkit for research on controlling aerial manipulators in physical
//! contact with people.
//!
//! This facade re-exports the library crates:
//! - [`model`]: URDF + manifest import and rigid-body dynamics;
//! - [`qp`]: the inner-loop input solvers;
//! - [`control`]: supervisor, admittance, outer loop, redundancy resolution and formulations;
//! - [`linalg`]: the dense kernels the solvers and the controller share.

pub use aphri_control as control;
pub use aphri_linalg as linalg;
pub use aphri_model as model;
pub use aphri_qp as qp;
