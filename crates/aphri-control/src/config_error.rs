//! The error of a configuration value that cannot be used, named by its key
//! path, and the checks that raise it. Imports nothing of the crate, so that
//! every part can validate its settings with it.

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
