//! `experiments/solvers.toml`: the recorded run, the solvers, the
//! tolerances and the `[quick]` run.

use std::path::{Path, PathBuf};

use aphri_qp::{SolverKind, SolverSettings};
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::settings::{parse_settings, positive};

/// The whole settings file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// The closed loop, relative to the settings file (its solver is replaced).
    pub scenario: PathBuf,
    /// The run's duration, s.
    pub duration: f64,
    /// Times the recorded sequence is replayed for the timings.
    pub passes: usize,
    /// A solver reaches the reference's tolerance when its largest scaled
    /// KKT residual over the replay is at most this, 1.
    pub kkt_tolerance: f64,
    /// The closed loop of such a solver should stay within this of the
    /// reference's EE position, m.
    pub closed_loop_tolerance: f64,
    /// Keep every k-th control step in the figures' traces.
    pub trace_every: usize,
    /// The solvers; the first is the reference (it records the run).
    pub solvers: Vec<SolverEntry>,
    /// What `--quick` changes.
    pub quick: Quick,
}

/// `[[solvers]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverEntry {
    /// Its name in the tables.
    pub name: String,
    /// The built-in solver.
    pub kind: SolverKind,
    /// Its settings (the `[controller.solver.settings]` table). Default: the solver's defaults.
    #[serde(default)]
    pub settings: SolverSettings,
}

/// `[quick]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quick {
    /// The run's duration, s.
    pub duration: f64,
    /// Replay passes.
    pub passes: usize,
}

impl Settings {
    /// Reads, parses and checks the file; the settings and their text.
    pub fn from_file(path: &Path) -> Result<(Self, String), ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::io(path, e))?;
        let settings = parse_settings(&text, path, Self::validate)?;
        Ok((settings, text))
    }

    /// Checks the values; an error is `(key path, reason)`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let err = |k: &str, r: String| Err((k.to_owned(), r));
        positive("duration", self.duration)?;
        positive("kkt_tolerance", self.kkt_tolerance)?;
        positive("closed_loop_tolerance", self.closed_loop_tolerance)?;
        positive("quick.duration", self.quick.duration)?;
        if self.passes == 0 {
            return err("passes", "must be at least 1".into());
        }
        if self.quick.passes == 0 {
            return err("quick.passes", "must be at least 1".into());
        }
        if self.trace_every == 0 {
            return err("trace_every", "must be at least 1".into());
        }
        match self.solvers.first() {
            None => return err("solvers", "must not be empty".into()),
            Some(s) if s.kind != SolverKind::ActiveSet => {
                return err(
                    "solvers[0].kind",
                    format!("the reference must be active-set, got {}", s.kind),
                );
            }
            Some(_) => {}
        }
        for (i, s) in self.solvers.iter().enumerate() {
            if self.solvers[..i].iter().any(|o| o.name == s.name) {
                return err(&format!("solvers[{i}].name"), format!("{:?} twice", s.name));
            }
            s.settings
                .validate()
                .map_err(|e| (format!("solvers[{i}].settings"), e.to_string()))?;
        }
        Ok(())
    }
}
