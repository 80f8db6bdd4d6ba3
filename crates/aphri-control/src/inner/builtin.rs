//! [`BuiltinFormulation`]: the built-in formulations behind one enum
//! (static dispatch), built from their [`FormulationConfig`]; and the
//! controller's choice between a built-in and a user's formulation.

use aphri_model::{Dims, Limits};
use aphri_qp::{InputQp, InputSolver};
use nalgebra::DVector;

use super::prioritized::Prioritized;
use super::qp_builder::QpBuilder;
use super::single_stage::{SingleObjective, SingleStage};
use super::{Formulation, FormulationConfig, FormulationInput, InnerSolution, ShortcutContext};
use crate::config_error::{ConfigError, check_each, check_non_negative, check_positive};
use crate::error::ControlError;

/// The built-in formulations, dispatched statically.
// One per controller, kept inline: no indirection on the hot path.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum BuiltinFormulation {
    /// `joint-space`, `weighted-joint-space` or `task-space`.
    Single(SingleStage),
    /// `prioritized`.
    Prioritized(Prioritized),
}

impl BuiltinFormulation {
    /// QPs per step of the formulation `config` describes.
    pub fn stages_of(config: &FormulationConfig) -> usize {
        match config {
            FormulationConfig::Prioritized { .. } => 2,
            _ => 1,
        }
    }

    /// Builds a built-in formulation for a model.
    pub fn new(
        config: &FormulationConfig,
        dims: Dims,
        limits: &Limits,
    ) -> Result<Self, ConfigError> {
        let path = "formulation";
        let (tilt_guard, joint_limits, regularization) = config.stage_settings();
        // Two tilt-guard rows, and one row per joint when the joint-limit
        // rows are on.
        let guard_capacity = 2 + if joint_limits.enabled { dims.n_a } else { 0 };
        let stage = |rows: usize| {
            QpBuilder::new(
                dims,
                limits,
                tilt_guard,
                joint_limits,
                regularization,
                rows,
                path,
            )
        };
        Ok(match config {
            FormulationConfig::JointSpace { .. } => Self::Single(SingleStage {
                objective: SingleObjective::Joint,
                builder: stage(guard_capacity)?,
            }),
            FormulationConfig::WeightedJointSpace { weights, .. } => {
                check_positive(
                    &format!("{path}.weights.base_translation"),
                    weights.base_translation,
                )?;
                check_positive(
                    &format!("{path}.weights.base_rotation"),
                    weights.base_rotation,
                )?;
                check_positive(&format!("{path}.weights.arm"), weights.arm)?;
                let w = DVector::from_fn(dims.nv(), |i, _| match i {
                    0..3 => weights.base_translation,
                    3..6 => weights.base_rotation,
                    _ => weights.arm,
                });
                Self::Single(SingleStage {
                    objective: SingleObjective::Weighted(w),
                    builder: stage(guard_capacity)?,
                })
            }
            FormulationConfig::TaskSpace { mu, .. } => {
                check_positive(&format!("{path}.mu"), *mu)?;
                Self::Single(SingleStage {
                    objective: SingleObjective::Task { mu: *mu },
                    builder: stage(guard_capacity)?,
                })
            }
            FormulationConfig::Prioritized {
                stage1_weights,
                mu1,
                mu2,
                hold_tolerance,
                ..
            } => {
                check_each(
                    &format!("{path}.stage1_weights"),
                    stage1_weights,
                    check_non_negative,
                )?;
                if stage1_weights.iter().all(|w| *w == 0.0) {
                    return Err(ConfigError::Invalid {
                        path: format!("{path}.stage1_weights"),
                        reason: "at least one base row must have a positive weight".into(),
                    });
                }
                check_positive(&format!("{path}.mu1"), *mu1)?;
                check_positive(&format!("{path}.mu2"), *mu2)?;
                check_positive(&format!("{path}.hold_tolerance"), *hold_tolerance)?;
                let hold = stage1_weights.iter().filter(|w| **w > 0.0).count();
                Self::Prioritized(Prioritized {
                    stage1_weights: *stage1_weights,
                    mu1: *mu1,
                    mu2: *mu2,
                    hold_tolerance: *hold_tolerance,
                    first: stage(guard_capacity)?,
                    second: stage(hold + guard_capacity)?,
                })
            }
        })
    }
}

impl<S: InputSolver> Formulation<S> for BuiltinFormulation {
    fn name(&self) -> &str {
        match self {
            Self::Single(s) => s.name(),
            Self::Prioritized(_) => "prioritized",
        }
    }

    fn stages(&self) -> usize {
        match self {
            Self::Single(_) => 1,
            Self::Prioritized(_) => 2,
        }
    }

    fn row_capacity(&self, stage: usize) -> usize {
        match self {
            Self::Single(s) => s.builder.row_capacity(),
            Self::Prioritized(p) if stage == 0 => p.first.row_capacity(),
            Self::Prioritized(p) => p.second.row_capacity(),
        }
    }

    fn last_qp(&self, stage: usize) -> Option<&InputQp> {
        match (self, stage) {
            (Self::Single(s), 0) => Some(s.builder.qp()),
            (Self::Prioritized(p), 0) => Some(p.first.qp()),
            (Self::Prioritized(p), 1) => Some(p.second.qp()),
            _ => None,
        }
    }

    fn feedback_linearizing(&self, ctx: &ShortcutContext<'_>) -> bool {
        match self {
            Self::Single(s) => {
                let task = matches!(s.objective, SingleObjective::Task { .. });
                s.builder.plain_at(ctx.q, ctx.nu) && !(task && ctx.damped)
            }
            // Stage 1 is zero at u_fl; stage 2 holds it and its task-space
            // term is zero there only if the resolution was exact.
            Self::Prioritized(p) => {
                p.first.plain_at(ctx.q, ctx.nu) && p.second.plain_at(ctx.q, ctx.nu) && !ctx.damped
            }
        }
    }

    fn applied(&mut self, u: &DVector<f64>) {
        match self {
            Self::Single(s) => s.builder.remember(u),
            Self::Prioritized(p) => {
                p.first.remember(u);
                p.second.remember(u);
            }
        }
    }

    fn solve(
        &mut self,
        input: &FormulationInput<'_>,
        solvers: &mut [S],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        let needed = <Self as Formulation<S>>::stages(self);
        if solvers.len() < needed {
            return Err(ControlError::Custom {
                part: "formulation",
                reason: format!("{needed} solvers needed, {} given", solvers.len()),
            });
        }
        match self {
            Self::Single(s) => s.solve(input, &mut solvers[0], out),
            Self::Prioritized(p) => p.solve(input, solvers, out),
        }
    }
}

/// The controller's inner-loop formulation: a built-in or a user's own.
// One per controller: the built-in stays inline, off the heap.
#[allow(clippy::large_enum_variant)]
pub(crate) enum FormulationChoice<S: InputSolver> {
    /// A built-in, dispatched statically.
    Builtin(BuiltinFormulation),
    /// A user's formulation.
    Custom(Box<dyn Formulation<S>>),
}

impl<S: InputSolver> FormulationChoice<S> {
    pub(crate) fn get(&mut self) -> &mut dyn Formulation<S> {
        match self {
            Self::Builtin(f) => f,
            Self::Custom(f) => f.as_mut(),
        }
    }

    pub(crate) fn get_ref(&self) -> &dyn Formulation<S> {
        match self {
            Self::Builtin(f) => f,
            Self::Custom(f) => f.as_ref(),
        }
    }
}
