//! Run-time choice of a solver by name: [`SolverKind`], [`SolverSettings`]
//! and the [`Solver`] enum that dispatches statically over the built-in
//! solvers (plus a boxed user solver).

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use serde::de::DeserializeOwned;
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

/// The configuration name, for name-based selection
/// ([`SolverRegistry`](crate::SolverRegistry), a controller's `solver.kind`).
impl From<SolverKind> for String {
    fn from(kind: SolverKind) -> Self {
        kind.name().to_owned()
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
                registered: SolverKind::ALL.map(SolverKind::name).join(", "),
            })
    }
}

/// Settings of every built-in solver, as read from configuration; each
/// section and field is optional and defaults as documented on its type.
///
/// A section named after any other solver (a user's, see
/// [`SolverRegistry`](crate::SolverRegistry)) is kept as TOML in
/// [`SolverSettings::custom`] for that solver's builder to read; whoever
/// builds from a registry checks that each such section names a registered
/// solver ([`SolverRegistry::unknown_section`](crate::SolverRegistry::unknown_section)).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "kebab-case")]
pub struct SolverSettings {
    /// Settings of `active-set`.
    pub active_set: ActiveSetSettings,
    /// Settings of `clarabel`.
    pub clarabel: ClarabelSettings,
    /// Settings of `osqp` (accepted even when the feature is off).
    pub osqp: OsqpSettings,
    /// Settings of `psfl`.
    pub psfl: PsflSettings,
    /// Sections of users' solvers, by solver name.
    #[serde(flatten)]
    pub custom: BTreeMap<String, toml::Value>,
}

impl SolverSettings {
    /// Validates every built-in section.
    pub fn validate(&self) -> Result<(), QpError> {
        self.active_set.validate()?;
        self.clarabel.validate()?;
        self.osqp.validate()?;
        self.psfl.validate()
    }

    /// The user's section `name` (`[solver.settings.<name>]`), if given.
    pub fn section(&self, name: &str) -> Option<&toml::Value> {
        self.custom.get(name)
    }

    /// The user's section `name` read as `T`, or `T::default()` when absent;
    /// a section that does not match `T` is [`QpError::Section`].
    pub fn section_as<T: DeserializeOwned + Default>(&self, name: &str) -> Result<T, QpError> {
        match self.custom.get(name) {
            None => Ok(T::default()),
            Some(value) => value.clone().try_into().map_err(|e| QpError::Section {
                section: name.to_owned(),
                reason: e.to_string(),
            }),
        }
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
    /// set up, built by the builder the kind registers in
    /// [`SolverRegistry::with_builtins`](crate::SolverRegistry::with_builtins). `osqp` without the cargo feature
    /// is [`QpError::Unavailable`].
    pub fn new(kind: SolverKind, settings: &SolverSettings) -> Result<Self, QpError> {
        match kind {
            SolverKind::ActiveSet => crate::active_set::build(settings),
            SolverKind::Clarabel => crate::clarabel::build(settings),
            SolverKind::Osqp => crate::osqp::build(settings),
            SolverKind::Psfl => crate::psfl::build(settings),
        }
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
