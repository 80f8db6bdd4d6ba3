//! How the configuration names a part: a [`Choice`] between a built-in's
//! typed configuration and a kind registered by name, the solver by name
//! ([`SolverConfig`]), and the readers of a named part's parameters.

use aphri_qp::{SolverKind, SolverSettings};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::config_error::ConfigError;

/// The inner-loop solver by name, with its settings.
///
/// `kind` is any name registered in the controller's
/// [`Registry`](crate::registry::Registry): the built-ins `active-set`,
/// `clarabel`, `osqp` (cargo feature `osqp`) and `psfl`, or a user's solver
/// registered with [`Registry::register_solver`](crate::registry::Registry::register_solver).
/// `[solver.settings.<name>]` holds the settings of the solver `<name>`:
/// typed and strictly checked for a built-in, handed as TOML to a user's
/// solver ([`SolverSettings::section`]). Only the chosen solver's section is
/// used; a section whose name is not a registered solver, or an unknown
/// `kind`, is an error when the controller is built (at `solver.settings.<name>`
/// or `solver.kind`, listing the registered names).
///
/// ```toml
/// [solver]
/// kind = "active-set"          # active-set | clarabel | osqp | psfl | a registered name
/// [solver.settings.active-set]
/// max_iterations = 100
/// [solver.settings.my-solver]  # read by the solver registered as "my-solver"
/// step = 0.5
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverConfig {
    /// The solver's registered name. Default `active-set`.
    pub kind: String,
    /// Settings by solver name (only the chosen one's are used).
    pub settings: SolverSettings,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self::builtin(SolverKind::ActiveSet)
    }
}

impl SolverConfig {
    /// A built-in solver with default settings.
    pub fn builtin(kind: SolverKind) -> Self {
        Self::named(kind.name())
    }

    /// The solver registered as `name`, with default settings.
    pub fn named(name: impl Into<String>) -> Self {
        Self {
            kind: name.into(),
            settings: SolverSettings::default(),
        }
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
/// resolved by name against the registry when the controller is built.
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
