//! [`SimError`]: what can be wrong with a scenario, its files, or a run's set-up.

use std::path::PathBuf;

use aphri_control::{ConfigError, ControlError};
use aphri_model::ModelError;
use aphri_model::place::located;

/// Errors of the simulator crate. A run that diverges is not an error (it is
/// a [`crate::RunStatus::Unstable`] result); these are the faults that stop a
/// run from being set up, or a file from being read.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A scenario value is invalid: `key` is its path in the file
    /// (`plant.rotors.time_constant_up`), `reason` says what was expected;
    /// shown as `file:line: key: reason`.
    #[error("{}", located(file, *line, key, reason))]
    Scenario {
        /// The scenario file (or `<scenario>` when built in code).
        file: String,
        /// 1-based line of the value (or of its closest enclosing key), when known.
        line: Option<usize>,
        /// Key path of the offending value; empty for a syntax error.
        key: String,
        /// What is wrong and what was expected.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        reason: String,
    },
    /// A malformed line in a CSV file.
    #[error("{}:{line}: {reason}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The model could not be loaded or evaluated (a loading error names
    /// its file).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The controller configuration is invalid.
    #[error("controller: {0}")]
    Config(#[from] ConfigError),
    /// The controller failed in a way that is not a run's result.
    #[error("controller: {0}")]
    Control(#[from] ControlError),
}

impl SimError {
    /// A [`SimError::Scenario`] of a scenario built in code (no file).
    pub fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        SimError::Scenario {
            file: "<scenario>".into(),
            line: None,
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// Sets the file of a [`SimError::Scenario`] and prefixes its key path
    /// with `prefix` (when not empty); other errors pass unchanged.
    pub fn in_file(self, file: &str, prefix: &str) -> Self {
        match self {
            SimError::Scenario {
                key, line, reason, ..
            } => SimError::Scenario {
                file: file.into(),
                line,
                key: if prefix.is_empty() {
                    key
                } else if key.is_empty() {
                    prefix.into()
                } else {
                    format!("{prefix}.{key}")
                },
                reason,
            },
            other => other,
        }
    }
}

/// Checks that `value` (at `key`) is finite and strictly positive.
pub fn positive(key: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            key,
            format!("must be a finite number > 0, got {value}"),
        ))
    }
}

/// Checks that `value` (at `key`) is finite and not negative.
pub fn non_negative(key: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            key,
            format!("must be a finite number >= 0, got {value}"),
        ))
    }
}

/// Checks that every entry of `values` (at `key`) is finite.
pub fn finite(key: &str, values: &[f64]) -> Result<(), SimError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(SimError::invalid(
            format!("{key}[{i}]"),
            format!("must be finite, got {}", values[i]),
        )),
    }
}
