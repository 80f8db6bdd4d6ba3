//! The control framework of the paper (Section III, Fig. 2): interaction-region
//! supervisor, admittance filter, Cartesian outer loop, acceleration-level
//! redundancy resolution, and the inner-loop formulation handed to an
//! [`aphri_qp::InputSolver`].
//!
//! Data flow of one step: supervisor -> admittance -> outer loop -> redundancy
//! resolution -> formulation -> inner solver.

pub mod admittance;
pub mod config;
pub mod controller;
pub mod error;
pub mod feedback_linearization;
pub mod formulation;
pub mod linalg;
pub mod objectives;
pub mod outer_loop;
pub mod prediction;
pub mod redundancy;
pub mod region;
pub mod so3;
pub mod stiffness;
pub mod supervisor;
pub mod trajectory;
pub mod weighting;

pub use config::{ControllerConfig, SolverConfig};
pub use controller::{Controller, FormulationChoice, StepReport};
pub use error::{ConfigError, ControlError};
pub use trajectory::TrajectorySample;
