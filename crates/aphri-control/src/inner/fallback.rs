//! The inner loop's failure path: what the controller applies when the
//! formulation's answer cannot be used.
//!
//! The controller applies a formulation's input only when the formulation
//! returned `Ok`, its status is `Optimal` or `Clipped` and every entry is
//! finite and inside the input bounds up to
//! [`FallbackSettings::bound_tolerance`] (then it is moved onto the bounds
//! exactly). Otherwise it applies the input of [`FallbackSettings::policy`],
//! checked in turn: a replacement that is not finite and inside the bounds
//! is itself replaced (by `u_fl` clipped, then the previous input, then the
//! middle of the box). Either way the step's input lies inside the bounds,
//! and [`InnerStats::fallback`](super::InnerStats::fallback) says which input
//! was applied and why.

use aphri_model::{Configuration, Dynamics, Limits, Terms};
use aphri_qp::Status;
use nalgebra::{DVector, Vector6};
use serde::{Deserialize, Serialize};

use super::InnerSolution;
use super::feedback_linearization::FeedbackLinearization;
use crate::config_error::{ConfigError, check_non_negative};
use crate::error::ControlError;
use crate::linalg::copy_into;

/// What replaces an unusable inner-loop answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FallbackPolicy {
    /// `psfl` (default): the feedback-linearizing input `u_fl` of eq. (10)
    /// clipped to the bounds, i.e. what PSFL would apply.
    #[default]
    Psfl,
    /// `project`: the solver's last iterate moved onto the bounds (when every
    /// entry is finite; else, and when the solve returned an error and so
    /// left no iterate, as `psfl`).
    Project,
    /// `hold`: the input applied at the previous step (at the first step, as
    /// `psfl`).
    Hold,
}

/// The failure path of the inner loop.
///
/// ```toml
/// [fallback]
/// policy = "psfl"          # psfl | project | hold
/// bound_tolerance = 1e-6
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FallbackSettings {
    /// Which input replaces an unusable answer. Default `psfl`.
    pub policy: FallbackPolicy,
    /// How far an answer may lie outside a bound, relative to
    /// `1 + |bound|`, and still be used (moved onto the bound): interior-point
    /// and ADMM solvers meet the bounds only to their tolerance. Default 1e-6.
    pub bound_tolerance: f64,
}

impl Default for FallbackSettings {
    fn default() -> Self {
        Self {
            policy: FallbackPolicy::Psfl,
            bound_tolerance: 1e-6,
        }
    }
}

impl FallbackSettings {
    /// Checks the tolerance; `path` is the section's key path.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        check_non_negative(&format!("{path}.bound_tolerance"), self.bound_tolerance)
    }
}

/// Which input the controller applied instead of the formulation's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FallbackInput {
    /// A multi-stage formulation's later stage failed; its first stage's
    /// input was used (decided by the formulation).
    FirstStage,
    /// `u_fl` clipped to the bounds (policy `psfl`).
    ClippedFeedbackLinearization,
    /// The solver's iterate moved onto the bounds (policy `project`).
    ProjectedIterate,
    /// The previous step's input (policy `hold`).
    Previous,
    /// The middle of the input box: `u_fl` did not exist (singular or
    /// non-square `G`, or not finite) and no previous input was kept (it is
    /// kept for policy `hold` and when `G` is not square), or neither was
    /// finite and inside the bounds.
    BoxMidpoint,
}

/// Why the formulation's answer was not applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FallbackReason {
    /// The formulation's solve of `stage` (0-based) returned an error: a
    /// solver's `Err`, a QP built from non-finite data (`QpError::NotFinite`),
    /// a solver back end's build error. The error itself is in the step
    /// report ([`StepFaults::inner`](crate::StepFaults::inner)).
    Error {
        /// The stage: the first whose status the formulation had not
        /// written when it returned (0 for a single-stage formulation).
        stage: usize,
    },
    /// The solve of `stage` (0-based) ended with this status.
    Status {
        /// The stage.
        stage: usize,
        /// Its status.
        status: Status,
    },
    /// Entry `index` of the answer is NaN or infinite.
    NotFinite {
        /// First non-finite entry.
        index: usize,
    },
    /// Entry `index` lies `excess` outside its bound, more than the tolerance.
    OutsideBounds {
        /// The entry that lies farthest out.
        index: usize,
        /// By how much.
        excess: f64,
    },
}

impl std::fmt::Display for FallbackInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FallbackInput::ClippedFeedbackLinearization => "clipped feedback linearization",
            FallbackInput::FirstStage => "first stage",
            FallbackInput::ProjectedIterate => "projected iterate",
            FallbackInput::Previous => "previous input",
            FallbackInput::BoxMidpoint => "box midpoint",
        })
    }
}

impl std::fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FallbackReason::Error { stage } => write!(f, "stage {stage}: error"),
            FallbackReason::Status { stage, status } => write!(f, "stage {stage}: {status}"),
            FallbackReason::NotFinite { index } => write!(f, "u[{index}] not finite"),
            FallbackReason::OutsideBounds { index, excess } => {
                write!(f, "u[{index}] {excess:e} outside its bound")
            }
        }
    }
}

/// Which input was applied and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fallback {
    /// The input applied.
    pub input: FallbackInput,
    /// Why the formulation's answer was not.
    pub reason: FallbackReason,
}

/// Statuses whose input the controller may apply.
pub(crate) fn succeeded(status: Status) -> bool {
    matches!(status, Status::Optimal | Status::Clipped)
}

/// Everything the feedback-linearizing fallback needs.
pub(crate) struct FallbackContext<'a, D: Dynamics> {
    pub dynamics: &'a mut D,
    pub feedback: &'a mut FeedbackLinearization,
    pub q: &'a Configuration,
    pub terms: &'a Terms,
    pub w_h: &'a Vector6<f64>,
    pub a_q: &'a DVector<f64>,
    /// The input bounds the answer must respect.
    pub limits: &'a Limits,
}

/// Checks the inner loop's answers and applies the fallback; remembers the
/// applied input for `hold`. Allocation-free after construction.
#[derive(Debug, Clone)]
pub(crate) struct Safeguard {
    settings: FallbackSettings,
    previous: DVector<f64>,
    has_previous: bool,
    /// Whether a fallback can need the previous input: policy `hold`, or
    /// a `G` that is not square (no `u_fl`).
    keep_previous: bool,
}

impl Safeguard {
    /// For the input bounds of `limits` of a model with `nv` velocities.
    pub(crate) fn new(
        settings: &FallbackSettings,
        limits: &Limits,
        nv: usize,
    ) -> Result<Self, ConfigError> {
        settings.validate("fallback")?;
        let n = limits.input_lower.len();
        Ok(Self {
            settings: settings.clone(),
            previous: DVector::zeros(n),
            has_previous: false,
            keep_previous: settings.policy == FallbackPolicy::Hold || n != nv,
        })
    }

    /// Forgets the previous input.
    pub(crate) fn reset(&mut self) {
        self.has_previous = false;
    }

    /// Records the input applied at this step (when a fallback can need it).
    #[inline]
    pub(crate) fn applied(&mut self, u: &DVector<f64>) {
        if self.keep_previous {
            copy_into(&mut self.previous, u);
            self.has_previous = true;
        }
    }

    /// Makes `out.u` an input inside the bounds: the formulation's own when
    /// it can be used (moved onto the bounds if it lies within the tolerance
    /// outside them), else the fallback input. `failed` is the stage whose
    /// solve returned an error, if the formulation did. Writes
    /// `out.stats.fallback` (a fallback replaces whatever the formulation
    /// reported) and `out.stats.bound_correction`.
    pub(crate) fn enforce<D: Dynamics>(
        &mut self,
        out: &mut InnerSolution,
        failed: Option<usize>,
        ctx: FallbackContext<'_, D>,
    ) -> Result<(), ControlError> {
        let checked = match failed {
            Some(stage) => Err(FallbackReason::Error { stage }),
            None => self.check(out, ctx.limits),
        };
        match checked {
            Ok(correction) => {
                out.stats.bound_correction = correction;
                Ok(())
            }
            Err(reason) => {
                let input = self.replace(&mut out.u, reason, ctx)?;
                out.stats.fallback = Some(Fallback { input, reason });
                out.stats.bound_correction = 0.0;
                Ok(())
            }
        }
    }

    /// `Ok(correction)` after clamping `out.u` when the answer can be used.
    fn check(&self, out: &mut InnerSolution, limits: &Limits) -> Result<f64, FallbackReason> {
        let stats = &out.stats;
        if !succeeded(stats.status) {
            // The first stage that failed, else (a formulation that sets
            // only the overall status) the overall status as stage 0's.
            let failed = stats
                .stage_status
                .iter()
                .position(|s| !succeeded(*s) && *s != Status::Unsolved);
            let (stage, status) = match failed {
                Some(i) => (i, stats.stage_status[i]),
                None => (0, stats.status),
            };
            return Err(FallbackReason::Status { stage, status });
        }
        let u = out.u.as_mut_slice();
        let (lower, upper) = (limits.input_lower.as_slice(), limits.input_upper.as_slice());
        if inside(u, lower, upper) {
            return Ok(0.0);
        }
        if let Some(index) = u.iter().position(|v| !v.is_finite()) {
            return Err(FallbackReason::NotFinite { index });
        }
        let tol = self.settings.bound_tolerance;
        let (mut worst, mut worst_excess, mut worst_scaled) = (0, 0.0_f64, 0.0_f64);
        for (i, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
            let excess = (lo - u[i]).max(u[i] - hi).max(0.0);
            let bound = if u[i] < lo { lo } else { hi };
            let scaled = excess / (1.0 + bound.abs());
            if scaled > worst_scaled {
                (worst, worst_excess, worst_scaled) = (i, excess, scaled);
            }
        }
        if worst_scaled > tol {
            return Err(FallbackReason::OutsideBounds {
                index: worst,
                excess: worst_excess,
            });
        }
        if worst_excess > 0.0 {
            clamp(u, lower, upper);
        }
        Ok(worst_excess)
    }

    /// Writes the fallback input of the policy into `u`. Each candidate is
    /// checked (finite, inside the bounds) before it is taken; the next one
    /// is tried when it fails.
    fn replace<D: Dynamics>(
        &self,
        u: &mut DVector<f64>,
        reason: FallbackReason,
        ctx: FallbackContext<'_, D>,
    ) -> Result<FallbackInput, ControlError> {
        let (lower, upper) = (
            ctx.limits.input_lower.as_slice(),
            ctx.limits.input_upper.as_slice(),
        );
        match self.settings.policy {
            // An error leaves no iterate of this step, and a non-finite one
            // has no projection (`f64::max` drops a NaN for the bound).
            FallbackPolicy::Project
                if !matches!(reason, FallbackReason::Error { .. })
                    && u.iter().all(|v| v.is_finite()) =>
            {
                clamp(u.as_mut_slice(), lower, upper);
                if inside(u.as_slice(), lower, upper) {
                    return Ok(FallbackInput::ProjectedIterate);
                }
            }
            FallbackPolicy::Hold if self.has_previous => {
                copy_into(u, &self.previous);
                if inside(u.as_slice(), lower, upper) {
                    return Ok(FallbackInput::Previous);
                }
            }
            _ => {}
        }
        let FallbackContext {
            dynamics,
            feedback,
            q,
            terms,
            w_h,
            a_q,
            ..
        } = ctx;
        if feedback.compute(dynamics, q, terms, w_h, a_q)? {
            copy_into(u, feedback.input());
            clamp(u.as_mut_slice(), lower, upper);
            if inside(u.as_slice(), lower, upper) {
                return Ok(FallbackInput::ClippedFeedbackLinearization);
            }
        }
        if self.has_previous {
            copy_into(u, &self.previous);
            if inside(u.as_slice(), lower, upper) {
                return Ok(FallbackInput::Previous);
            }
        }
        for (i, v) in u.as_mut_slice().iter_mut().enumerate() {
            *v = midpoint(lower[i], upper[i]);
        }
        Ok(FallbackInput::BoxMidpoint)
    }
}

/// Every entry finite and inside `[lower, upper]` (NaN fails both
/// comparisons); one branch-free pass, the usual case of every step.
#[inline]
fn inside(u: &[f64], lower: &[f64], upper: &[f64]) -> bool {
    let n = u.len().min(lower.len()).min(upper.len());
    let mut inside = true;
    for i in 0..n {
        let v = u[i];
        inside &= (lower[i] <= v) & (v <= upper[i]) & (v.abs() < f64::INFINITY);
    }
    inside
}

/// The middle of `[lo, hi]`, or the finite end (zero when both are infinite).
fn midpoint(lo: f64, hi: f64) -> f64 {
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => 0.5 * (lo + hi),
        (true, false) => lo.max(0.0),
        (false, true) => hi.min(0.0),
        (false, false) => 0.0,
    }
}

/// `u_i <- min(max(u_i, lo_i), hi_i)`.
fn clamp(u: &mut [f64], lower: &[f64], upper: &[f64]) {
    for (v, (&lo, &hi)) in u.iter_mut().zip(lower.iter().zip(upper)) {
        *v = v.max(lo).min(hi);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use aphri_model::{RigidBodyDynamics, State};
    use aphri_testkit::plant::{hover_state, model};

    use super::*;

    /// The bundled model at hover, with what a fallback is handed.
    struct Hover {
        dynamics: RigidBodyDynamics,
        feedback: FeedbackLinearization,
        state: State,
        terms: Terms,
        limits: Limits,
    }

    impl Hover {
        /// At hover, under the model's limits changed by `edit`.
        fn new(edit: impl FnOnce(&mut Limits)) -> Self {
            let m = model();
            let mut dynamics = RigidBodyDynamics::new(m.clone());
            let mut limits = dynamics.limits().clone();
            edit(&mut limits);
            let state = hover_state(&m);
            let mut terms = dynamics.new_terms();
            dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
            let feedback = FeedbackLinearization::new(m.nv(), limits.input_lower.len());
            Self {
                dynamics,
                feedback,
                state,
                terms,
                limits,
            }
        }

        /// A safeguard of `policy` (other settings default) for these limits.
        fn safeguard(&self, policy: FallbackPolicy) -> Safeguard {
            let settings = FallbackSettings {
                policy,
                ..Default::default()
            };
            Safeguard::new(&settings, &self.limits, self.state.nu.len()).unwrap()
        }

        /// `guard.enforce` on `out` with the desired acceleration `a_q` and no push.
        fn enforce(&mut self, guard: &mut Safeguard, out: &mut InnerSolution, a_q: &DVector<f64>) {
            let ctx = FallbackContext {
                dynamics: &mut self.dynamics,
                feedback: &mut self.feedback,
                q: &self.state.q,
                terms: &self.terms,
                w_h: &Vector6::zeros(),
                a_q,
                limits: &self.limits,
            };
            guard.enforce(out, None, ctx).unwrap();
        }
    }

    /// A candidate that is not an input inside the bounds is not applied:
    /// `hold` with a previous input that is NaN (which the controller never
    /// records: this is the re-check itself) falls through to `u_fl`
    /// clipped, and with no `u_fl` (a non-finite `a_q`) to the box midpoint.
    #[test]
    fn a_replacement_that_is_not_inside_the_bounds_is_replaced_in_turn() {
        let mut hover = Hover::new(|_| {});
        let (nv, n_u) = (hover.state.nu.len(), hover.limits.input_lower.len());
        let mut guard = hover.safeguard(FallbackPolicy::Hold);
        guard.applied(&DVector::from_element(n_u, f64::NAN));
        for (a_q, expected) in [
            (
                DVector::zeros(nv),
                FallbackInput::ClippedFeedbackLinearization,
            ),
            (
                DVector::from_element(nv, f64::NAN),
                FallbackInput::BoxMidpoint,
            ),
        ] {
            let mut out = InnerSolution::new(n_u);
            out.stats.status = Status::NumericalFailure;
            hover.enforce(&mut guard, &mut out, &a_q);
            assert_eq!(out.stats.fallback.unwrap().input, expected);
            let limits = &hover.limits;
            assert!(inside(
                out.u.as_slice(),
                limits.input_lower.as_slice(),
                limits.input_upper.as_slice()
            ));
        }
    }

    /// `project` never clamps a NaN onto a bound: with an infinite bound the
    /// clamp would give an infinite input, with a finite one a bound the
    /// solver never chose.
    #[test]
    fn project_does_not_clamp_a_nan_iterate() {
        // One input unbounded below: f64::max(NaN, -inf) is -inf.
        let mut hover = Hover::new(|limits| {
            let n_u = limits.input_lower.len();
            limits.input_lower[n_u - 1] = f64::NEG_INFINITY;
        });
        let (nv, n_u) = (hover.state.nu.len(), hover.limits.input_lower.len());
        let mut guard = hover.safeguard(FallbackPolicy::Project);
        let mut out = InnerSolution::new(n_u);
        out.u.fill(f64::NAN);
        out.stats.status = Status::IterationLimit;
        hover.enforce(&mut guard, &mut out, &DVector::zeros(nv));
        assert_eq!(
            out.stats.fallback.unwrap().input,
            FallbackInput::ClippedFeedbackLinearization
        );
        assert!(out.u.iter().all(|v| v.is_finite()));
    }
}
