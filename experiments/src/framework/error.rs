//! Errors of the experiments: each names the file, the key path or the run.

use std::path::{Path, PathBuf};

use aphri_model::place::located;
use aphri_sim::SimError;

/// Why an experiment could not run or write its results (a run that
/// diverges is a result, not an error).
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A file could not be read or written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The settings are malformed or out of range; shown as
    /// `file:line: key: reason`.
    #[error("{}", located(file, *line, key, reason))]
    Config {
        /// The settings file.
        file: String,
        /// 1-based line of the value (or of its closest enclosing key), when known.
        line: Option<usize>,
        /// The key path (`schemes[2].solver`); empty for a syntax error.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// A scheme's scenario does not build.
    #[error("scheme {scheme}: {source}")]
    Scenario {
        /// The scheme (with its variant suffix) and solver.
        scheme: String,
        /// The simulator's error (it names the scenario's file and key).
        #[source]
        source: SimError,
    },
    /// A run's recording lacks what the verdict reads.
    #[error("scheme {scheme} at {force_n} N: {reason}")]
    Recording {
        /// The scheme.
        scheme: String,
        /// The amplitude, N.
        force_n: f64,
        /// What is missing.
        reason: String,
    },
    /// A partial result (`--shard`) is malformed, of other settings, or
    /// the set given to `merge` is not exactly the N slices.
    #[error("{}: {reason}", file.display())]
    Shard {
        /// The partial file (or the output directory when no file is to blame).
        file: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A figure hook failed.
    #[error("figures: {0}")]
    Figures(String),
}

impl ExperimentError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, e: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        }
    }
}
