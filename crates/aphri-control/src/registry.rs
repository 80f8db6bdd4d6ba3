//! Parts by name: a [`Registry`] maps configuration names to builders of
//! solvers, null-space objectives, weightings and stiffness laws, so that a
//! TOML file selects a user's part by its `kind` exactly like a built-in.
//!
//! The built-ins register themselves ([`Registry::with_builtins`]); a user
//! adds theirs with [`Registry::register_objective`] (and the like) and
//! builds the controller with
//! [`Controller::from_registry`](crate::Controller::from_registry). In the
//! configuration, an objective, the weighting and the stiffness law are a
//! [`Choice`]: a built-in kind is parsed strictly into its typed
//! configuration; any other kind is kept as [`Choice::Named`], its keys
//! (`kind` removed) handed to the builder registered under that name when
//! the controller is built. A name nobody registered is an error then,
//! naming the key path and the registered names.
//!
//! ```
//! use aphri_control::registry::{Choice, Registry};
//! use aphri_control::motion::objectives::{ObjectiveChoice, ObjectiveConfig};
//!
//! let registry = Registry::with_builtins();
//! assert!(registry.objective_names().any(|n| n == "base-tilt"));
//! let builtin: ObjectiveChoice = toml::from_str("kind = \"base-tilt\"\ngain_roll = 1.0\ngain_pitch = 1.0\nrange = [-0.5, 0.5]")?;
//! assert!(matches!(builtin, Choice::Builtin(ObjectiveConfig::BaseTilt { .. })));
//! let named: ObjectiveChoice = toml::from_str("kind = \"yaw-hold\"\ngain = 2.0")?;
//! assert!(matches!(&named, Choice::Named { kind, params } if kind == "yaw-hold" && params.contains_key("gain")));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;
use std::fmt;

use aphri_model::{Dims, Limits};
use aphri_qp::{QpError, Solver, SolverRegistry, SolverSettings};
use thiserror::Error;

pub(crate) use crate::choice::parse_builtin;
pub use crate::choice::{BuiltinKinds, Choice, SolverConfig, parse_params};
use crate::config_error::ConfigError;
pub use crate::interaction::stiffness::BoxedLaw;
use crate::interaction::stiffness::{StiffnessChoice, StiffnessConfig};
use crate::motion::objectives::{NullSpaceObjective, ObjectiveChoice, ObjectiveConfig};
use crate::motion::weighting::{JointWeighting, WeightingChoice, WeightingConfig};

/// What an objective's builder is given besides its parameters.
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveBuild<'a> {
    /// Size of the model.
    pub dims: Dims,
    /// Joint limits and input bounds of the model.
    pub limits: &'a Limits,
    /// Key path of the entry (`null_space.objectives[2]`), for errors.
    pub path: &'a str,
}

/// What a weighting's builder is given besides its parameters.
#[derive(Debug, Clone, Copy)]
pub struct WeightingBuild<'a> {
    /// Size of the model.
    pub dims: Dims,
    /// Key path of the entry (`redundancy.weighting`), for errors.
    pub path: &'a str,
}

/// Builds an objective from the entry's keys (without `kind`).
pub type ObjectiveBuilder = Box<
    dyn Fn(&toml::Table, &ObjectiveBuild<'_>) -> Result<NullSpaceObjective, ConfigError>
        + Send
        + Sync,
>;

/// Builds a weighting from the entry's keys (without `kind`).
pub type WeightingBuilder = Box<
    dyn Fn(&toml::Table, &WeightingBuild<'_>) -> Result<JointWeighting, ConfigError> + Send + Sync,
>;

/// Builds a stiffness law from the entry's keys (without `kind`) and its key path.
pub type StiffnessBuilder =
    Box<dyn Fn(&toml::Table, &str) -> Result<BoxedLaw, ConfigError> + Send + Sync>;

/// A registration that cannot be made.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RegistryError {
    /// The name is taken (by a built-in or an earlier registration).
    #[error("{what} {name:?} is already registered")]
    Duplicate {
        /// Which kind of part ("objective", "weighting", "stiffness law").
        what: &'static str,
        /// The name.
        name: String,
    },
    /// The name is empty.
    #[error("a {what} name must not be empty")]
    EmptyName {
        /// Which kind of part.
        what: &'static str,
    },
    /// The solver registry refused the name.
    #[error(transparent)]
    Solver(#[from] QpError),
}

/// Builders of one kind of part, by name.
struct Builders<B> {
    what: &'static str,
    map: BTreeMap<String, B>,
}

impl<B> Builders<B> {
    fn new(what: &'static str) -> Self {
        Self {
            what,
            map: BTreeMap::new(),
        }
    }

    fn insert(&mut self, name: String, builder: B) -> Result<(), RegistryError> {
        if name.is_empty() {
            return Err(RegistryError::EmptyName { what: self.what });
        }
        if self.map.contains_key(&name) {
            return Err(RegistryError::Duplicate {
                what: self.what,
                name,
            });
        }
        self.map.insert(name, builder);
        Ok(())
    }

    /// Inserts a built-in: its names are distinct and inserted into an empty
    /// map first, so a clash is a programming error (the tests build the
    /// built-ins' registry).
    fn insert_builtin(&mut self, name: &str, builder: B) {
        let previous = self.map.insert(name.to_owned(), builder);
        debug_assert!(
            previous.is_none(),
            "built-in {} {name:?} registered twice",
            self.what
        );
    }

    fn names(&self) -> impl Iterator<Item = &str> {
        self.map.keys().map(String::as_str)
    }

    /// The builder of `kind`, or an error at `{path}.kind` listing the names.
    fn get(&self, kind: &str, path: &str) -> Result<&B, ConfigError> {
        self.map.get(kind).ok_or_else(|| ConfigError::Invalid {
            path: format!("{path}.kind"),
            reason: format!(
                "unknown {} {kind:?} (registered: {})",
                self.what,
                self.names().collect::<Vec<_>>().join(", ")
            ),
        })
    }
}

/// Solvers, objectives, weightings and stiffness laws by name.
pub struct Registry {
    /// The inner-loop solvers.
    pub solvers: SolverRegistry,
    objectives: Builders<ObjectiveBuilder>,
    weightings: Builders<WeightingBuilder>,
    stiffness: Builders<StiffnessBuilder>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registry")
            .field("solvers", &self.solvers)
            .field("objectives", &self.objective_names().collect::<Vec<_>>())
            .field("weightings", &self.weighting_names().collect::<Vec<_>>())
            .field("stiffness", &self.stiffness_names().collect::<Vec<_>>())
            .finish()
    }
}

impl Default for Registry {
    /// [`Registry::with_builtins`].
    fn default() -> Self {
        Self::with_builtins()
    }
}

impl Registry {
    /// A registry with nothing in it (not even the built-ins; a built-in
    /// kind parsed from TOML is built without the registry all the same).
    pub fn new() -> Self {
        Self {
            solvers: SolverRegistry::new(),
            objectives: Builders::new("objective"),
            weightings: Builders::new("weighting"),
            stiffness: Builders::new("stiffness law"),
        }
    }

    /// Every built-in, registered the same way a user's part is: the solvers
    /// of [`SolverRegistry::with_builtins`], the objectives `joint-mid-range`,
    /// `base-tilt`, `thrust-vectoring`, `rotor-clearance`, the weightings `identity`, `diagonal`,
    /// `inertia`, the stiffness laws `paper`, `constant`, `smoothstep`,
    /// `exponential`.
    pub fn with_builtins() -> Self {
        let mut registry = Self::new();
        registry.solvers = SolverRegistry::with_builtins();
        for kind in ObjectiveConfig::KINDS {
            registry.objectives.insert_builtin(
                kind,
                Box::new(move |params, ctx: &ObjectiveBuild<'_>| {
                    let config: ObjectiveConfig = parse_builtin(kind, params, ctx.path)?;
                    NullSpaceObjective::from_config(&config, ctx.dims, ctx.limits, ctx.path)
                }),
            );
        }
        for kind in WeightingConfig::KINDS {
            registry.weightings.insert_builtin(
                kind,
                Box::new(move |params, ctx: &WeightingBuild<'_>| {
                    let config: WeightingConfig = parse_builtin(kind, params, ctx.path)?;
                    JointWeighting::from_config_at(&config, ctx.dims, ctx.path)
                }),
            );
        }
        for kind in StiffnessConfig::KINDS {
            registry.stiffness.insert_builtin(
                kind,
                Box::new(move |params, path: &str| {
                    let config: StiffnessConfig = parse_builtin(kind, params, path)?;
                    config.build_at(path)
                }),
            );
        }
        registry
    }

    /// Registers a solver; see [`SolverRegistry::register`].
    pub fn register_solver<F>(
        &mut self,
        name: impl Into<String>,
        builder: F,
    ) -> Result<(), RegistryError>
    where
        F: Fn(&SolverSettings) -> Result<Solver, QpError> + Send + Sync + 'static,
    {
        Ok(self.solvers.register(name, builder)?)
    }

    /// Registers a null-space objective under `name` (`kind = "<name>"` in
    /// `[[null_space.objectives]]`). A taken or empty name is an error.
    pub fn register_objective<F>(
        &mut self,
        name: impl Into<String>,
        builder: F,
    ) -> Result<(), RegistryError>
    where
        F: Fn(&toml::Table, &ObjectiveBuild<'_>) -> Result<NullSpaceObjective, ConfigError>
            + Send
            + Sync
            + 'static,
    {
        self.objectives.insert(name.into(), Box::new(builder))
    }

    /// Registers a weighting under `name` (`redundancy.weighting = { kind = "<name>", .. }`).
    pub fn register_weighting<F>(
        &mut self,
        name: impl Into<String>,
        builder: F,
    ) -> Result<(), RegistryError>
    where
        F: Fn(&toml::Table, &WeightingBuild<'_>) -> Result<JointWeighting, ConfigError>
            + Send
            + Sync
            + 'static,
    {
        self.weightings.insert(name.into(), Box::new(builder))
    }

    /// Registers a stiffness law under `name` (`[supervisor.stiffness] kind = "<name>"`).
    pub fn register_stiffness<F>(
        &mut self,
        name: impl Into<String>,
        builder: F,
    ) -> Result<(), RegistryError>
    where
        F: Fn(&toml::Table, &str) -> Result<BoxedLaw, ConfigError> + Send + Sync + 'static,
    {
        self.stiffness.insert(name.into(), Box::new(builder))
    }

    /// Registered objective names, in lexicographic order.
    pub fn objective_names(&self) -> impl Iterator<Item = &str> {
        self.objectives.names()
    }

    /// Registered weighting names.
    pub fn weighting_names(&self) -> impl Iterator<Item = &str> {
        self.weightings.names()
    }

    /// Registered stiffness-law names.
    pub fn stiffness_names(&self) -> impl Iterator<Item = &str> {
        self.stiffness.names()
    }

    /// The solver of `config` (not yet set up). Every user section
    /// `solver.settings.<name>` must name a registered solver; an unknown
    /// `solver.kind` is an error at that key listing the registered names;
    /// a builder's refusal is an error at `solver`.
    pub fn build_solver(&self, config: &SolverConfig) -> Result<Solver, ConfigError> {
        if let Some(name) = self.solvers.unknown_section(&config.settings) {
            return Err(ConfigError::Invalid {
                path: format!("solver.settings.{name}"),
                reason: format!(
                    "no solver {name:?} is registered (registered: {})",
                    self.solvers.names().collect::<Vec<_>>().join(", ")
                ),
            });
        }
        self.solvers
            .build(&config.kind, &config.settings)
            .map_err(|e| ConfigError::Invalid {
                path: match e {
                    QpError::UnknownSolver { .. } => "solver.kind".into(),
                    QpError::Section { ref section, .. } => format!("solver.settings.{section}"),
                    _ => "solver".into(),
                },
                reason: e.to_string(),
            })
    }

    /// Builds a named objective; `ctx.path` is the entry's key path.
    pub fn build_objective(
        &self,
        kind: &str,
        params: &toml::Table,
        ctx: &ObjectiveBuild<'_>,
    ) -> Result<NullSpaceObjective, ConfigError> {
        self.objectives.get(kind, ctx.path)?(params, ctx)
    }

    /// Builds a named weighting; `ctx.path` is the entry's key path.
    pub fn build_weighting(
        &self,
        kind: &str,
        params: &toml::Table,
        ctx: &WeightingBuild<'_>,
    ) -> Result<JointWeighting, ConfigError> {
        self.weightings.get(kind, ctx.path)?(params, ctx)
    }

    /// Builds a named stiffness law at key path `path`.
    pub fn build_stiffness(
        &self,
        kind: &str,
        params: &toml::Table,
        path: &str,
    ) -> Result<BoxedLaw, ConfigError> {
        self.stiffness.get(kind, path)?(params, path)
    }

    /// Builds a built-in objective or a named one; `path` names it in errors.
    pub fn resolve_objective(
        &self,
        choice: &ObjectiveChoice,
        dims: Dims,
        limits: &Limits,
        path: &str,
    ) -> Result<NullSpaceObjective, ConfigError> {
        match choice {
            Choice::Builtin(config) => NullSpaceObjective::from_config(config, dims, limits, path),
            Choice::Named { kind, params } => {
                self.build_objective(kind, params, &ObjectiveBuild { dims, limits, path })
            }
        }
    }

    /// Builds a built-in weighting or a named one; `path` names it in errors.
    pub fn resolve_weighting(
        &self,
        choice: &WeightingChoice,
        dims: Dims,
        path: &str,
    ) -> Result<JointWeighting, ConfigError> {
        match choice {
            Choice::Builtin(config) => JointWeighting::from_config_at(config, dims, path),
            Choice::Named { kind, params } => {
                self.build_weighting(kind, params, &WeightingBuild { dims, path })
            }
        }
    }

    /// Builds a built-in stiffness law or a named one at key path `path`.
    pub fn resolve_stiffness(
        &self,
        choice: &StiffnessChoice,
        path: &str,
    ) -> Result<BoxedLaw, ConfigError> {
        match choice {
            Choice::Builtin(config) => config.build_at(path),
            Choice::Named { kind, params } => self.build_stiffness(kind, params, path),
        }
    }
}
