//! The controller's configuration: one serde struct per part, each with
//! documented defaults and validation; read from TOML.

use aphri_qp::{SolverKind, SolverSettings};
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::inner::feedback_linearization::ShortcutSettings;
use crate::inner::{FallbackSettings, FormulationConfig};
use crate::interaction::admittance::AdmittanceSettings;
use crate::interaction::supervisor::SupervisorSettings;
use crate::motion::objectives::NullSpaceSettings;
use crate::motion::outer_loop::OuterLoopSettings;
use crate::motion::redundancy::RedundancySettings;

/// Every gain and choice of the controller. Absent sections take their defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Eqs. (11)-(13).
    pub outer_loop: OuterLoopSettings,
    /// Eq. (14).
    pub redundancy: RedundancySettings,
    /// Eqs. (15)-(16).
    pub null_space: NullSpaceSettings,
    /// Eqs. (17)-(18).
    pub admittance: AdmittanceSettings,
    /// The interaction-region supervisor.
    pub supervisor: SupervisorSettings,
    /// How the inner-loop QP is built.
    pub formulation: FormulationConfig,
    /// Which solver solves it.
    pub solver: SolverConfig,
    /// When the QP may be skipped for the feedback-linearizing input.
    pub shortcut: ShortcutSettings,
    /// What is applied when the inner solve fails.
    pub fallback: FallbackSettings,
}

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

impl ControllerConfig {
    /// Parses TOML; syntax and type errors name the line and the key.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Invalid {
            path: "<toml>".into(),
            reason: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every section that can be checked without a model (sizes that
    /// depend on the model are checked when the controller is built).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.outer_loop.validate("outer_loop")?;
        self.redundancy.validate("redundancy")?;
        self.admittance.validate()?;
        self.supervisor.validate()?;
        self.fallback.validate("fallback")?;
        self.solver
            .settings
            .validate()
            .map_err(|e| ConfigError::Invalid {
                path: "solver".into(),
                reason: e.to_string(),
            })
    }
}
