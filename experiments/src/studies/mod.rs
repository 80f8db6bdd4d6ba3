//! The studies, one folder each. Each implements [`crate::Study`] and has a
//! binary of its name.
pub mod envelope;
pub mod mismatch;
pub mod scenario1;
pub mod solvers;
pub mod stiffness_laws;
pub mod table1;
pub mod weightings;
