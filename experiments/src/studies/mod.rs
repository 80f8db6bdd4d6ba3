//! The studies beyond Table I, one module each (issue: the remaining
//! studies). Each implements [`crate::Study`] and has a binary of its name.
pub mod envelope;
pub mod mismatch;
pub mod scenario1;
pub mod solvers;
pub mod stiffness_laws;
pub mod weightings;
