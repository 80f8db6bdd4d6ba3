//! Run-time errors of a control step, and the configuration errors (with
//! the key path of the offending value) re-exported from their module.

use thiserror::Error;

pub use crate::config_error::{
    ConfigError, check_each, check_finite, check_non_negative, check_positive,
};

/// Run-time failures of a control step. Solver outcomes such as an iteration
/// limit are not errors: they are reported in the step's diagnostics.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    /// The dynamics model refused the state.
    #[error("dynamics: {0}")]
    Model(#[from] aphri_model::ModelError),
    /// A QP could not be built or the solver was not set up for it.
    #[error("inner loop: {0}")]
    Qp(#[from] aphri_qp::QpError),
    /// An input of the step (state, wrench, desired sample) is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which input.
        what: &'static str,
    },
    /// A rotation handed to the step is not orthonormal with determinant +1.
    #[error("{what} is not a rotation (|R'R - I| = {error:e}, det = {det})")]
    NotARotation {
        /// Which input.
        what: &'static str,
        /// Largest entry of `R'R - I`.
        error: f64,
        /// `det R`.
        det: f64,
    },
    /// The time step is not a positive finite number.
    #[error("time step {dt} must be positive and finite")]
    TimeStep {
        /// The time step.
        dt: f64,
    },
    /// A matrix that must be positive definite (M, or a user weighting) is not.
    #[error("{what} is not positive definite (pivot {index} = {pivot})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// Failing pivot.
        index: usize,
        /// Its value.
        pivot: f64,
    },
    /// A dense kernel refused its buffers (an internal inconsistency of the
    /// controller's workspace, or a user part's buffers).
    #[error("dense kernel: {0}")]
    Linalg(#[from] aphri_linalg::LinalgError),
    /// The admittance filter refused its inputs or diverged.
    #[error("{0}")]
    Admittance(#[from] crate::interaction::admittance::StepError),
    /// The supervisor refused its inputs.
    #[error("{0}")]
    Supervisor(#[from] SupervisorError),
    /// A quantity computed during the step came out NaN or infinite.
    #[error("{what} became non-finite during the step")]
    Diverged {
        /// Which quantity.
        what: &'static str,
    },
    /// A user-supplied part (weighting, objective, formulation) failed.
    #[error("{part}: {reason}")]
    Custom {
        /// Which part.
        part: &'static str,
        /// What it said.
        reason: String,
    },
}

impl ControlError {
    /// The error of factoring the matrix `what`: a pivot that is not
    /// positive becomes [`ControlError::NotPositiveDefinite`], a size error
    /// [`ControlError::Linalg`].
    pub fn factor(what: &'static str, e: aphri_linalg::LinalgError) -> Self {
        match e {
            aphri_linalg::LinalgError::NotPositiveDefinite { index, pivot } => {
                Self::NotPositiveDefinite {
                    what,
                    index: index as usize,
                    pivot,
                }
            }
            e => Self::Linalg(e),
        }
    }
}

/// Why the supervisor refused an evaluation (`Supervisor::evaluate`).
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum SupervisorError {
    /// A position or velocity given to the supervisor is not finite.
    #[error("supervisor: the evaluated point, its velocity or the desired position is not finite")]
    Input,
    /// The region returned a non-finite distance, point or normal.
    #[error("supervisor: the region returned a non-finite projection")]
    Region,
    /// The stiffness law returned a negative or non-finite value.
    #[error("supervisor: the stiffness law returned a negative or non-finite stiffness")]
    Stiffness,
}
