//! Errors of model loading and of dynamics calls.

use thiserror::Error;

/// Everything that can go wrong when loading a model or calling its dynamics.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A vector or matrix handed to the model has the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length it was given.
        got: usize,
    },
    /// A state contains NaN or an infinite number.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which argument.
        what: &'static str,
    },
}
