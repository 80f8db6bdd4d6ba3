//! The controller's configuration: one serde struct per part, each with
//! documented defaults and validation; read from TOML.

use serde::{Deserialize, Serialize};

pub use crate::choice::SolverConfig;
use crate::config_error::ConfigError;
use crate::inner::feedback_linearization::ShortcutSettings;
use crate::inner::{FallbackSettings, FormulationConfig};
use crate::interaction::admittance::AdmittanceSettings;
use crate::interaction::supervisor::SupervisorSettings;
use crate::motion::null_space::NullSpaceSettings;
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
