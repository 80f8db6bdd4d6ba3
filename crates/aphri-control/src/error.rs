//! Configuration errors (with the key path of the offending value) and run-time errors.

use thiserror::Error;

/// A configuration value that cannot be used; `path` is its key path
/// (for example `admittance.stiffness_rot[2]`).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// A number is NaN or infinite.
    #[error("{path}: {value} is not finite")]
    NotFinite {
        /// Key path.
        path: String,
        /// The value.
        value: f64,
    },
    /// A number must be strictly positive.
    #[error("{path}: {value} must be positive")]
    NotPositive {
        /// Key path.
        path: String,
        /// The value.
        value: f64,
    },
    /// A number must not be negative.
    #[error("{path}: {value} must not be negative")]
    Negative {
        /// Key path.
        path: String,
        /// The value.
        value: f64,
    },
    /// A list has the wrong length.
    #[error("{path}: expected {expected} entries, got {got}")]
    Length {
        /// Key path.
        path: String,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// Any other invalid value.
    #[error("{path}: {reason}")]
    Invalid {
        /// Key path.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(path: &str, value: f64) -> Result<(), ConfigError> {
    check_finite(path, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotPositive {
            path: path.to_owned(),
            value,
        })
    }
}

/// Checks that `value` is finite and not negative.
pub fn check_non_negative(path: &str, value: f64) -> Result<(), ConfigError> {
    check_finite(path, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Negative {
            path: path.to_owned(),
            value,
        })
    }
}

/// Checks that `value` is finite.
pub fn check_finite(path: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::NotFinite {
            path: path.to_owned(),
            value,
        })
    }
}

/// Checks each entry of `values` with `check`, naming the entry `path[i]`.
pub fn check_each(
    path: &str,
    values: &[f64],
    check: fn(&str, f64) -> Result<(), ConfigError>,
) -> Result<(), ConfigError> {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, &v)| check(&format!("{path}[{i}]"), v))
}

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
    Supervisor(#[from] crate::interaction::supervisor::SupervisorError),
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
