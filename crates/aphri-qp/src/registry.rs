//! Solvers by name: a [`SolverRegistry`] maps a configuration name to a
//! builder that makes a [`Solver`] from the [`SolverSettings`].
//!
//! The built-in solvers are registered here, each under its name in the
//! list of [`SolverKind`] ([`SolverRegistry::with_builtins`]); a user registers theirs the same way
//! and a configuration then selects it by its name, like a built-in. A
//! user's solver comes back as [`Solver::Custom`]; its settings, if any, are
//! the section of its own name ([`SolverSettings::section`]).
//!
//! ```
//! use aphri_qp::{Psfl, Solver, SolverRegistry, SolverSettings, InputSolver};
//!
//! let mut registry = SolverRegistry::with_builtins();
//! // A user's solver under its own name (here a PSFL in disguise).
//! registry.register("my-psfl", |_settings: &SolverSettings| {
//!     Ok(Solver::custom(Box::new(Psfl::default())))
//! })?;
//! assert!(registry.names().any(|n| n == "my-psfl"));
//! let solver = registry.build("my-psfl", &SolverSettings::default())?;
//! assert_eq!(solver.kind(), None);
//! assert_eq!(registry.build("active-set", &SolverSettings::default())?.name(), "active-set");
//! // Names are unique, and an unknown name lists what is registered.
//! assert!(registry.register("my-psfl", |_: &SolverSettings| unreachable!()).is_err());
//! let e = registry.build("gurobi", &SolverSettings::default()).unwrap_err();
//! assert!(e.to_string().contains("my-psfl"));
//! # Ok::<(), aphri_qp::QpError>(())
//! ```

use std::collections::BTreeMap;
use std::fmt;

use crate::{QpError, Solver, SolverKind, SolverSettings};

/// Makes a solver (not yet set up) from the settings; validates its section.
pub type SolverBuilder = Box<dyn Fn(&SolverSettings) -> Result<Solver, QpError> + Send + Sync>;

/// Solver builders by configuration name.
#[derive(Default)]
pub struct SolverRegistry {
    builders: BTreeMap<String, SolverBuilder>,
}

impl fmt::Debug for SolverRegistry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set().entries(self.names()).finish()
    }
}

impl SolverRegistry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// A registry holding every built-in solver: `active-set`, `clarabel`,
    /// `osqp` (without the cargo feature its builder returns
    /// [`QpError::Unavailable`]) and `psfl`.
    pub fn with_builtins() -> Self {
        let mut registry = Self::new();
        for kind in SolverKind::ALL {
            registry.insert_builtin(kind.name(), move |settings| Solver::new(kind, settings));
        }
        registry
    }

    /// Registers `builder` under `name`. A name already registered (a
    /// built-in's included) or an empty name is an error.
    pub fn register<F>(&mut self, name: impl Into<String>, builder: F) -> Result<(), QpError>
    where
        F: Fn(&SolverSettings) -> Result<Solver, QpError> + Send + Sync + 'static,
    {
        let name = name.into();
        if name.is_empty() {
            return Err(QpError::SolverName {
                name,
                reason: "a solver name must not be empty",
            });
        }
        if self.builders.contains_key(&name) {
            return Err(QpError::SolverName {
                name,
                reason: "already registered",
            });
        }
        self.builders.insert(name, Box::new(builder));
        Ok(())
    }

    /// Registration of a built-in: the names are distinct by construction.
    pub(crate) fn insert_builtin<F>(&mut self, name: &'static str, builder: F)
    where
        F: Fn(&SolverSettings) -> Result<Solver, QpError> + Send + Sync + 'static,
    {
        self.builders.insert(name.to_owned(), Box::new(builder));
    }

    /// Builds the solver registered as `name` from `settings`. An unknown
    /// name is [`QpError::UnknownSolver`], whose message lists the
    /// registered names.
    pub fn build(&self, name: &str, settings: &SolverSettings) -> Result<Solver, QpError> {
        match self.builders.get(name) {
            Some(builder) => builder(settings),
            None => Err(QpError::UnknownSolver {
                name: name.to_owned(),
                registered: self.names().collect::<Vec<_>>().join(", "),
            }),
        }
    }

    /// Whether `name` is registered.
    pub fn contains(&self, name: &str) -> bool {
        self.builders.contains_key(name)
    }

    /// The registered names, in lexicographic order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.builders.keys().map(String::as_str)
    }

    /// Checks that every user section of `settings`
    /// ([`SolverSettings::custom`]) is named after a registered solver;
    /// returns the first one that is not.
    pub fn unknown_section<'a>(&self, settings: &'a SolverSettings) -> Option<&'a str> {
        settings
            .custom
            .keys()
            .map(String::as_str)
            .find(|name| !self.contains(name))
    }
}
