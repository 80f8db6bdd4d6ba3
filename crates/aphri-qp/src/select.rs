//! Run-time choice of a solver by name: [`SolverKind`], [`SolverSettings`]
//! and the [`Solver`] enum that dispatches statically over the built-in
//! solvers (plus a boxed user solver).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::clarabel::{Clarabel, ClarabelSettings};
#[cfg(feature = "osqp")]
use crate::osqp::Osqp;
use crate::osqp::OsqpSettings;
use crate::{
    ActiveSet, ActiveSetSettings, InputQp, InputSolver, Psfl, PsflSettings, QpError, Solution,
};

/// The built-in solvers, by their configuration names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// `active-set`: the project's own dual active-set method.
    ActiveSet,
    /// `clarabel`: the Clarabel interior-point solver.
    Clarabel,
    /// `osqp`: the OSQP ADMM solver (cargo feature `osqp`).
    Osqp,
    /// `psfl`: post-saturated feedback linearization (unconstrained optimum, clipped).
    Psfl,
}

impl SolverKind {
    /// Every kind, in a fixed order.
    pub const ALL: [SolverKind; 4] = [
        SolverKind::ActiveSet,
        SolverKind::Clarabel,
        SolverKind::Osqp,
        SolverKind::Psfl,
    ];

    /// The configuration name.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::ActiveSet => "active-set",
            SolverKind::Clarabel => "clarabel",
            SolverKind::Osqp => "osqp",
            SolverKind::Psfl => "psfl",
        }
    }

    /// Whether this build can construct the solver (`osqp` needs the feature).
    pub fn available(self) -> bool {
        self != SolverKind::Osqp || cfg!(feature = "osqp")
    }
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

impl FromStr for SolverKind {
    type Err = QpError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SolverKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| QpError::UnknownSolver {
                name: s.to_string(),
            })
    }
}

/// Settings of every built-in solver, as read from configuration; each
/// section and field is optional and defaults as documented on its type.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct SolverSettings {
    /// Settings of `active-set`.
    pub active_set: ActiveSetSettings,
    /// Settings of `clarabel`.
    pub clarabel: ClarabelSettings,
    /// Settings of `osqp` (accepted even when the feature is off).
    pub osqp: OsqpSettings,
    /// Settings of `psfl`.
    pub psfl: PsflSettings,
}

impl SolverSettings {
    /// Validates every section.
    pub fn validate(&self) -> Result<(), QpError> {
        self.active_set.validate()?;
        self.clarabel.validate()?;
        self.osqp.validate()?;
        self.psfl.validate()
    }
}

/// A solver chosen at run time. Built-in solvers are dispatched statically;
/// [`Solver::Custom`] holds a user's own [`InputSolver`].
// The active-set solver is kept inline (no indirection on the hot path).
#[allow(clippy::large_enum_variant)]
pub enum Solver {
    /// The project's own dual active-set method.
    ActiveSet(ActiveSet),
    /// Clarabel.
    Clarabel(Box<Clarabel>),
    /// OSQP.
    #[cfg(feature = "osqp")]
    Osqp(Box<Osqp>),
    /// Post-saturated feedback linearization.
    Psfl(Psfl),
    /// A user's solver.
    Custom(Box<dyn InputSolver + Send>),
}

impl fmt::Debug for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Solver({})", self.name())
    }
}

impl Solver {
    /// The solver `kind` with its section of `settings` (validated), not yet
    /// set up. `osqp` without the cargo feature is [`QpError::Unavailable`].
    pub fn new(kind: SolverKind, settings: &SolverSettings) -> Result<Self, QpError> {
        Ok(match kind {
            SolverKind::ActiveSet => {
                settings.active_set.validate()?;
                Solver::ActiveSet(ActiveSet::new(settings.active_set.clone()))
            }
            SolverKind::Clarabel => {
                settings.clarabel.validate()?;
                Solver::Clarabel(Box::new(Clarabel::new(settings.clarabel.clone())))
            }
            SolverKind::Osqp => {
                settings.osqp.validate()?;
                #[cfg(feature = "osqp")]
                {
                    Solver::Osqp(Box::new(Osqp::new(settings.osqp.clone())))
                }
                #[cfg(not(feature = "osqp"))]
                {
                    return Err(QpError::Unavailable {
                        solver: "osqp",
                        reason: "built without the cargo feature `osqp` (cargo build --features osqp)",
                    });
                }
            }
            SolverKind::Psfl => {
                settings.psfl.validate()?;
                Solver::Psfl(Psfl::new(settings.psfl.clone()))
            }
        })
    }

    /// [`Solver::new`] followed by [`InputSolver::setup`].
    pub fn with_setup(
        kind: SolverKind,
        settings: &SolverSettings,
        n: usize,
        row_capacity: usize,
    ) -> Result<Self, QpError> {
        let mut s = Self::new(kind, settings)?;
        s.setup(n, row_capacity)?;
        Ok(s)
    }

    /// Wraps a user's solver.
    pub fn custom(solver: Box<dyn InputSolver + Send>) -> Self {
        Solver::Custom(solver)
    }

    /// The built-in kind, or `None` for a custom solver.
    pub fn kind(&self) -> Option<SolverKind> {
        match self {
            Solver::ActiveSet(_) => Some(SolverKind::ActiveSet),
            Solver::Clarabel(_) => Some(SolverKind::Clarabel),
            #[cfg(feature = "osqp")]
            Solver::Osqp(_) => Some(SolverKind::Osqp),
            Solver::Psfl(_) => Some(SolverKind::Psfl),
            Solver::Custom(_) => None,
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $s:ident => $e:expr) => {
        match $self {
            Solver::ActiveSet($s) => $e,
            Solver::Clarabel($s) => $e,
            #[cfg(feature = "osqp")]
            Solver::Osqp($s) => $e,
            Solver::Psfl($s) => $e,
            Solver::Custom($s) => $e,
        }
    };
}

impl InputSolver for Solver {
    fn name(&self) -> &str {
        dispatch!(self, s => s.name())
    }

    fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
        dispatch!(self, s => s.setup(n, row_capacity))
    }

    #[inline]
    fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
        dispatch!(self, s => s.solve(qp, solution))
    }

    fn reset(&mut self) {
        dispatch!(self, s => s.reset())
    }
}
