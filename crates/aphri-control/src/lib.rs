//! The control framework of the paper (Section III, Fig. 2): interaction-region
//! supervisor, admittance filter, Cartesian outer loop, acceleration-level
//! redundancy resolution, and the inner-loop formulation handed to an
//! [`aphri_qp::InputSolver`].
//!
//! Data flow of one step: supervisor -> admittance -> outer loop -> redundancy
//! resolution -> formulation -> inner solver.

pub mod choice;
pub mod config;
pub mod config_error;
pub mod controller;
pub mod error;
pub mod inner;
pub mod interaction;
mod linalg;
pub mod motion;
pub mod registry;
pub mod so3;
pub mod testing;
pub mod trajectory;

pub use config::{ControllerConfig, SolverConfig};
pub use controller::{Controller, StepFaults, StepReport};
pub use error::{ConfigError, ControlError};
pub use inner::{
    Fallback, FallbackInput, FallbackPolicy, FallbackReason, FallbackSettings, Formulation,
    FormulationConfig, FormulationInput, InnerSolution, InnerStats, JointLimitSettings,
    ShortcutContext, TiltGuardSettings,
};
pub use motion::objectives::{NullSpaceObjective, Objective, ObjectiveContext};
pub use motion::weighting::{JointWeighting, Weighting, WeightingContext};
pub use registry::{Choice, Registry, RegistryError};
pub use trajectory::TrajectorySample;
