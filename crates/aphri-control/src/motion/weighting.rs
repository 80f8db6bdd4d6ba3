//! Weightings `W` of the weighted pseudoinverse of eq. (14),
//! `J_W^+ = W^-1 J' (J W^-1 J')^-1`.
//!
//! `J_W^+` minimizes `qdd' W qdd` among the accelerations that achieve the
//! task, so a large weight on a coordinate makes it move less. A weighting is
//! used only through `W^-1 X` for a matrix `X`: [`Weighting::apply_inverse`].

use aphri_model::{Dims, Terms};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::choice::{BuiltinKinds, Choice};
use crate::config_error::{ConfigError, check_positive};
use crate::error::ControlError;
use crate::inner::prediction::Prediction;

/// What a weighting may look at: the dynamics terms and the factor of `M`.
#[derive(Debug, Clone, Copy)]
pub struct WeightingContext<'a> {
    /// Dynamics terms at the current state.
    pub terms: &'a Terms,
    /// `B`, `h` and the Cholesky factor of `M` at the current state; only
    /// up to date for the weightings that need it
    /// ([`JointWeighting::needs_prediction`]).
    pub prediction: &'a Prediction,
}

/// A symmetric positive-definite weighting `W(q)`; implement this to plug in your own.
pub trait Weighting: Send {
    /// Overwrites `x` (`nv x k`) with `W^-1 x`. Must not allocate.
    fn apply_inverse(
        &mut self,
        ctx: &WeightingContext<'_>,
        x: &mut DMatrix<f64>,
    ) -> Result<(), ControlError>;
}

/// Serde form of the built-in weightings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum WeightingConfig {
    /// `W = I`: the minimum-norm acceleration.
    #[default]
    Identity,
    /// `W = diag(w_t I_3, w_r I_3, w_a I_{n_a})`: with `base_translation`
    /// and `base_rotation` above `arm`, the arm does the manipulation and the
    /// vehicle the navigation (ref. [18] of the paper).
    Diagonal {
        /// Weight of the base translation rows.
        base_translation: f64,
        /// Weight of the base rotation rows.
        base_rotation: f64,
        /// Weight of every joint.
        arm: f64,
    },
    /// `W = M(q)`: the dynamically consistent pseudoinverse (kinetic-energy metric).
    Inertia,
}

impl WeightingConfig {
    /// Checks the weights (positive, finite); `path` prefixes key paths.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        if let Self::Diagonal {
            base_translation,
            base_rotation,
            arm,
        } = self
        {
            check_positive(&format!("{path}.base_translation"), *base_translation)?;
            check_positive(&format!("{path}.base_rotation"), *base_rotation)?;
            check_positive(&format!("{path}.arm"), *arm)?;
        }
        Ok(())
    }
}

impl BuiltinKinds for WeightingConfig {
    const WHAT: &'static str = "weighting";
    const KINDS: &'static [&'static str] = &["identity", "diagonal", "inertia"];
}

/// `redundancy.weighting`: a built-in ([`WeightingConfig`]) or a user's
/// weighting registered by name (`Registry::register_weighting`).
pub type WeightingChoice = Choice<WeightingConfig>;

impl WeightingChoice {
    /// Checks a built-in's weights; a named weighting is checked by its
    /// builder when the controller is built.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        match self {
            Choice::Builtin(config) => config.validate(path),
            Choice::Named { .. } => Ok(()),
        }
    }
}

/// The weighting used by the controller: a built-in (static dispatch) or your own.
pub enum JointWeighting {
    /// `W = I`.
    Identity,
    /// `W = diag(w)`; holds `1 / w`.
    Diagonal(DVector<f64>),
    /// `W = M(q)`.
    Inertia,
    /// A user's weighting.
    Custom(Box<dyn Weighting>),
}

impl std::fmt::Debug for JointWeighting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Identity => write!(f, "Identity"),
            Self::Diagonal(w) => write!(f, "Diagonal(inverse {:?})", w.as_slice()),
            Self::Inertia => write!(f, "Inertia"),
            Self::Custom(_) => write!(f, "Custom"),
        }
    }
}

impl JointWeighting {
    /// Whether [`Weighting::apply_inverse`] reads [`WeightingContext::prediction`]
    /// (the factor of `M`; a user's weighting may read any of it).
    pub fn needs_prediction(&self) -> bool {
        matches!(self, Self::Inertia | Self::Custom(_))
    }

    /// Builds a built-in weighting for a model of size `dims`.
    pub fn from_config(config: &WeightingConfig, dims: Dims) -> Result<Self, ConfigError> {
        Self::from_config_at(config, dims, "redundancy.weighting")
    }

    /// As [`JointWeighting::from_config`], with key paths rooted at `path`.
    pub fn from_config_at(
        config: &WeightingConfig,
        dims: Dims,
        path: &str,
    ) -> Result<Self, ConfigError> {
        config.validate(path)?;
        Ok(match config {
            WeightingConfig::Identity => Self::Identity,
            WeightingConfig::Diagonal {
                base_translation,
                base_rotation,
                arm,
            } => Self::Diagonal(DVector::from_fn(dims.nv(), |i, _| match i {
                0..3 => 1.0 / base_translation,
                3..6 => 1.0 / base_rotation,
                _ => 1.0 / arm,
            })),
            WeightingConfig::Inertia => Self::Inertia,
        })
    }
}

impl Weighting for JointWeighting {
    fn apply_inverse(
        &mut self,
        ctx: &WeightingContext<'_>,
        x: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        match self {
            Self::Identity => Ok(()),
            Self::Diagonal(inverse) => {
                for mut col in x.column_iter_mut() {
                    col.component_mul_assign(inverse);
                }
                Ok(())
            }
            Self::Inertia => {
                ctx.prediction
                    .mass_factor
                    .solve_in_place(x.as_mut_slice())?;
                Ok(())
            }
            Self::Custom(w) => w.apply_inverse(ctx, x),
        }
    }
}
