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
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use thiserror::Error;

use crate::config::SolverConfig;
use crate::error::ConfigError;
use crate::interaction::stiffness::StiffnessLaw;
use crate::motion::objectives::NullSpaceObjective;
use crate::motion::weighting::JointWeighting;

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

/// A stiffness law as the supervisor holds it.
pub type BoxedLaw = Box<dyn StiffnessLaw + Send + Sync>;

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
        crate::motion::objectives::register(&mut registry);
        crate::motion::weighting::register(&mut registry);
        crate::interaction::stiffness::register(&mut registry);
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
}

/// Reads an entry's parameters as `T` (use `#[serde(deny_unknown_fields)]`
/// on `T` to refuse unknown keys); an error names `path`.
pub fn parse_params<T: DeserializeOwned>(
    params: &toml::Table,
    path: &str,
) -> Result<T, ConfigError> {
    toml::Value::Table(params.clone())
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::Invalid {
            path: path.to_owned(),
            reason: e.message().trim_end().to_owned(),
        })
}

/// Reads a built-in's typed configuration `C` (tagged by `kind`) from an
/// entry's parameters, as the built-ins' registered builders do.
pub(crate) fn parse_builtin<C: DeserializeOwned>(
    kind: &str,
    params: &toml::Table,
    path: &str,
) -> Result<C, ConfigError> {
    let mut table = params.clone();
    table.insert("kind".into(), toml::Value::String(kind.to_owned()));
    parse_params(&table, path)
}

/// The built-in kinds of a typed configuration `C`.
pub trait BuiltinKinds {
    /// What the part is, for messages ("objective").
    const WHAT: &'static str;
    /// Its built-in `kind` names.
    const KINDS: &'static [&'static str];
}

/// A part in configuration: a built-in's typed configuration, or a kind
/// resolved by name against a [`Registry`] when the controller is built.
///
/// Serde form: a table with a string `kind`; the other keys are the
/// built-in's fields (strictly checked) or the named part's parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum Choice<C> {
    /// A built-in, typed.
    Builtin(C),
    /// Any other kind, with the entry's other keys.
    Named {
        /// The registered name.
        kind: String,
        /// The entry's keys other than `kind`.
        params: toml::Table,
    },
}

impl<C> From<C> for Choice<C> {
    fn from(config: C) -> Self {
        Self::Builtin(config)
    }
}

impl<C: Default> Default for Choice<C> {
    fn default() -> Self {
        Self::Builtin(C::default())
    }
}

impl<C> Choice<C> {
    /// A named part with its parameters.
    pub fn named(kind: impl Into<String>, params: toml::Table) -> Self {
        Self::Named {
            kind: kind.into(),
            params,
        }
    }

    /// The typed configuration of a built-in, `None` for a named part.
    pub fn builtin(&self) -> Option<&C> {
        match self {
            Self::Builtin(c) => Some(c),
            Self::Named { .. } => None,
        }
    }
}

impl<C: BuiltinKinds + DeserializeOwned> Choice<C> {
    /// Reads a table: a built-in kind strictly into `C`, any other kind as
    /// [`Choice::Named`]. The message of an error names the part and kind.
    pub fn from_table(mut table: toml::Table) -> Result<Self, String> {
        let kind = match table.get("kind") {
            Some(toml::Value::String(kind)) => kind.clone(),
            Some(other) => {
                return Err(format!(
                    "{}: `kind` must be a string, not {}",
                    C::WHAT,
                    other.type_str()
                ));
            }
            None => return Err(format!("{}: missing `kind`", C::WHAT)),
        };
        if C::KINDS.contains(&kind.as_str()) {
            toml::Value::Table(table)
                .try_into()
                .map(Self::Builtin)
                .map_err(|e: toml::de::Error| {
                    format!("{} {kind:?}: {}", C::WHAT, e.message().trim_end())
                })
        } else {
            table.remove("kind");
            Ok(Self::Named {
                kind,
                params: table,
            })
        }
    }
}

impl<'de, C: BuiltinKinds + DeserializeOwned> Deserialize<'de> for Choice<C> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let table = toml::Table::deserialize(deserializer)?;
        Self::from_table(table).map_err(serde::de::Error::custom)
    }
}

impl<C: Serialize> Serialize for Choice<C> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Builtin(c) => c.serialize(serializer),
            Self::Named { kind, params } => {
                let mut table = params.clone();
                table.insert("kind".into(), toml::Value::String(kind.clone()));
                table.serialize(serializer)
            }
        }
    }
}
