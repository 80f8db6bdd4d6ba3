//! How a run ended: its status, why it stopped early, how far it got.

use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunStatus {
    /// The whole duration was simulated.
    Completed,
    /// The run was stopped early: see [`StopReason`].
    Unstable,
}

/// Why a run was declared unstable.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// The plant's state or its derivative is not finite (or ABA failed).
    NonFiniteState(String),
    /// The base tilted past the bound.
    Tilt {
        /// Tilt, deg.
        deg: f64,
    },
    /// The EE is farther from the desired position than the bound.
    EeDistance {
        /// Distance, m.
        m: f64,
    },
    /// The controller returned an error.
    Controller(String),
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::NonFiniteState(what) => write!(f, "non-finite state: {what}"),
            StopReason::Tilt { deg } => write!(f, "base tilt {deg:.1} deg over the bound"),
            StopReason::EeDistance { m } => {
                write!(f, "EE {m:.3} m from the desired position, over the bound")
            }
            StopReason::Controller(e) => write!(f, "controller error: {e}"),
        }
    }
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Completed or unstable.
    pub status: RunStatus,
    /// Why it stopped early.
    pub reason: Option<StopReason>,
    /// Simulated time reached, s.
    pub time: f64,
    /// Control steps taken.
    pub steps: usize,
}
