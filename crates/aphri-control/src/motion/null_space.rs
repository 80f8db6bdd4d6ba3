//! The null-space acceleration of eq. (16), `a_z = s grad H - K_n nu`, from
//! the objectives of the configuration ([`NullSpaceSettings`]), built-in or
//! registered by name.

use aphri_model::{Dims, Limits};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::config_error::{ConfigError, check_non_negative};
use crate::motion::objectives::{
    Gains, NullSpaceObjective, Objective, ObjectiveChoice, ObjectiveConfig, ObjectiveContext,
};
use crate::registry::Registry;

/// Null-space settings: the objectives, the scale of their gradient and the damping `K_n`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NullSpaceSettings {
    /// Scale `s` of `grad H` in eq. (16). Default (`None`): `1 / (2 + n_a)`.
    pub gradient_scale: Option<f64>,
    /// Diagonal of `K_n` (length `nv`) or one value for all. Default 2.
    pub damping: Gains,
    /// The objectives, built-in or registered by name. Default: joint
    /// mid-range (gain 1) and base tilt (gains 1, range +-0.5 rad).
    pub objectives: Vec<ObjectiveChoice>,
}

impl Default for NullSpaceSettings {
    fn default() -> Self {
        Self {
            gradient_scale: None,
            damping: Gains::Scalar(2.0),
            objectives: vec![
                ObjectiveConfig::JointMidRange {
                    gain: Gains::Scalar(1.0),
                }
                .into(),
                ObjectiveConfig::BaseTilt {
                    gain_roll: 1.0,
                    gain_pitch: 1.0,
                    range: [-0.5, 0.5],
                }
                .into(),
            ],
        }
    }
}

/// The null-space acceleration of eq. (16).
#[derive(Debug)]
pub struct NullSpace {
    objectives: Vec<NullSpaceObjective>,
    scale: f64,
    damping: DVector<f64>,
    /// Some objective may keep state ([`Objective::update`]): a built-in
    /// that does, or a user's, which might.
    stateful: bool,
}

impl NullSpace {
    /// Builds the objectives of `settings` for a model, named ones from the
    /// built-ins' registry ([`Registry::with_builtins`]).
    pub fn new(
        settings: &NullSpaceSettings,
        dims: Dims,
        limits: &Limits,
    ) -> Result<Self, ConfigError> {
        Self::with_registry(settings, dims, limits, &Registry::with_builtins())
    }

    /// Builds the objectives of `settings` for a model, resolving named
    /// ones against `registry`.
    pub fn with_registry(
        settings: &NullSpaceSettings,
        dims: Dims,
        limits: &Limits,
        registry: &Registry,
    ) -> Result<Self, ConfigError> {
        let scale = match settings.gradient_scale {
            Some(s) => {
                check_non_negative("null_space.gradient_scale", s)?;
                s
            }
            None => 1.0 / (2.0 + dims.n_a as f64),
        };
        let damping = match &settings.damping {
            Gains::Scalar(k) => {
                check_non_negative("null_space.damping", *k)?;
                DVector::from_element(dims.nv(), *k)
            }
            gains => gains.expand("null_space.damping", dims.nv())?,
        };
        let objectives: Vec<NullSpaceObjective> = settings
            .objectives
            .iter()
            .enumerate()
            .map(|(i, o)| {
                registry.resolve_objective(o, dims, limits, &format!("null_space.objectives[{i}]"))
            })
            .collect::<Result<_, _>>()?;
        let stateful = objectives.iter().any(NullSpaceObjective::may_update);
        Ok(Self {
            objectives,
            scale,
            damping,
            stateful,
        })
    }

    /// Adds a user objective.
    pub fn push(&mut self, objective: Box<dyn Objective>) {
        self.objectives.push(NullSpaceObjective::Custom(objective));
        self.stateful = true;
    }

    /// The objectives in evaluation order.
    pub fn objectives(&self) -> &[NullSpaceObjective] {
        &self.objectives
    }

    /// The gradient scale `s`.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Total weighted objective `sum_i k_i H_i`.
    pub fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        self.objectives.iter().map(|o| o.value(ctx)).sum()
    }

    /// Lets every objective update its state for this step ([`Objective::update`]).
    #[inline]
    pub fn update(&mut self, ctx: &ObjectiveContext<'_>) {
        if self.stateful {
            for o in &mut self.objectives {
                o.update(ctx);
            }
        }
    }

    /// `a_z = -s sum_i grad (k_i H_i) - K_n nu` (eq. 16), into `a_z`;
    /// returns the total weighted objective `sum_i k_i H_i`.
    pub fn acceleration(&self, ctx: &ObjectiveContext<'_>, a_z: &mut DVector<f64>) -> f64 {
        a_z.as_mut_slice().fill(0.0);
        let mut value = 0.0;
        for o in &self.objectives {
            value += o.add_gradient(ctx, -self.scale, a_z);
        }
        self.subtract_damping(ctx.nu, a_z);
        value
    }

    /// `a_z = -K_n nu`: eq. (16) without the objectives, which the
    /// controller uses for a step at which an objective's gradient or value
    /// was not finite.
    pub fn damping_acceleration(&self, nu: &DVector<f64>, a_z: &mut DVector<f64>) {
        a_z.as_mut_slice().fill(0.0);
        self.subtract_damping(nu, a_z);
    }

    fn subtract_damping(&self, nu: &DVector<f64>, a_z: &mut DVector<f64>) {
        let (damping, nu) = (self.damping.as_slice(), nu.as_slice());
        for ((a, k), v) in a_z.as_mut_slice().iter_mut().zip(damping).zip(nu) {
            *a -= k * v;
        }
    }
}
