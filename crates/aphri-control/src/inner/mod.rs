//! The inner loop (eqs. 6-10): the predicted acceleration `qdd = B u + h`
//! ([`prediction`]), the feedback-linearizing input ([`feedback_linearization`]),
//! and the formulations that build the QP handed to the solver from it and
//! the outputs of the outer loop and of the redundancy resolution. The
//! formulation decides what is given up when the inputs saturate.
//!
//! Every built-in is a sum of least-squares terms `1/2 |E u + r|^2`, which add
//! `E'E` to `P` and `E'r` to `f`:
//! - `joint-space` (eq. 9 as printed): `E = B`, `r = h - a_q`;
//! - `weighted-joint-space`: `E = W_q B`, `r = W_q (h - a_q)`;
//! - `task-space`: `E = J B`, `r = J h + Jdot nu - a_e`, plus `mu` times the joint-space term;
//! - `prioritized`: a first stage on the base rows of `qdd` (what keeps the
//!   platform flyable), then the task-space problem with rows that hold the
//!   first stage's base accelerations.
//!
//! When no bound binds, each has the exact feedback-linearizing input as its
//! unique minimizer: `B u + h = a_q` zeroes every term (`J a_q + Jdot nu = a_e`
//! by eq. 14).

mod builtin;
mod config;
mod fallback;
pub mod feedback_linearization;
mod joint_limits;
pub(crate) mod prediction;
mod prioritized;
mod qp_builder;
mod rows;
mod single_stage;
mod tilt_guard;

use aphri_model::{Configuration, Limits, Terms};
use aphri_qp::{InputQp, InputSolver, Status};
use nalgebra::{DVector, Vector6};

use crate::error::ControlError;
pub use builtin::BuiltinFormulation;
pub(crate) use builtin::FormulationChoice;
pub use config::{FormulationConfig, JointLimitSettings, TiltGuardSettings, WeightRows};
pub use fallback::{Fallback, FallbackInput, FallbackPolicy, FallbackReason, FallbackSettings};
pub(crate) use fallback::{FallbackContext, Safeguard};
pub use prediction::Prediction;

/// Everything a formulation may use at one step.
#[derive(Debug, Clone, Copy)]
pub struct FormulationInput<'a> {
    /// Configuration.
    pub q: &'a Configuration,
    /// Velocity.
    pub nu: &'a DVector<f64>,
    /// Dynamics terms.
    pub terms: &'a Terms,
    /// `B`, `h` of `qdd = B u + h`.
    pub prediction: &'a Prediction,
    /// Desired joint-space acceleration from eq. (14).
    pub a_q: &'a DVector<f64>,
    /// Commanded EE acceleration from eqs. (11)-(12).
    pub a_e: &'a Vector6<f64>,
    /// Input bounds and joint limits.
    pub limits: &'a Limits,
}

/// How the inner loop's solves went at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnerStats {
    /// Status of the answer the formulation returned (its last stage that
    /// succeeded, or the stage that failed).
    pub status: Status,
    /// Status of each stage (unused stages stay `Unsolved`).
    pub stage_status: [Status; 2],
    /// Solver iterations summed over the stages.
    pub iterations: usize,
    /// Active box bounds in the final solution.
    pub active_bounds: usize,
    /// Tilt-guard rows added to the QP.
    pub guard_rows: usize,
    /// The tilt-guard rows made a stage infeasible and were dropped for it.
    pub guard_dropped: bool,
    /// The input applied is not the formulation's solution: which input
    /// replaced it and why (a solve that returned an error, a failed or
    /// unconverged solve, a non-finite answer, an answer outside the input
    /// bounds; see [`FallbackSettings`]).
    /// `None` when the solution was applied.
    pub fallback: Option<Fallback>,
    /// Largest distance by which the returned input was moved onto the
    /// input bounds (a solver's tolerance-sized violation); zero when it was
    /// inside them.
    pub bound_correction: f64,
    /// The step used the feedback-linearizing input without building or
    /// solving a QP (see `ShortcutSettings`); the statuses then read optimal
    /// with no iterations.
    pub shortcut: bool,
}

impl Default for InnerStats {
    fn default() -> Self {
        Self {
            status: Status::Unsolved,
            stage_status: [Status::Unsolved; 2],
            iterations: 0,
            active_bounds: 0,
            guard_rows: 0,
            guard_dropped: false,
            fallback: None,
            bound_correction: 0.0,
            shortcut: false,
        }
    }
}

/// The inputs a formulation chose and how its solves went.
#[derive(Debug, Clone, PartialEq)]
pub struct InnerSolution {
    /// Inputs `u = (rotor thrusts, joint efforts)`.
    pub u: DVector<f64>,
    /// How the solves went.
    pub stats: InnerStats,
    /// The error of a stage's solve: one a formulation recovered from (the
    /// `prioritized` formulation's second stage, whose failure keeps the
    /// first stage's input), or the one [`Formulation::solve`] returned (put
    /// here by the controller). The controller clears it before each solve
    /// and moves it into the step report
    /// ([`StepFaults::inner`](crate::StepFaults::inner)).
    pub error: Option<ControlError>,
}

impl InnerSolution {
    /// Zeroed, for `n_u` inputs.
    pub fn new(n_u: usize) -> Self {
        Self {
            u: DVector::zeros(n_u),
            stats: InnerStats::default(),
            error: None,
        }
    }
}

/// How the QP of the inner loop is built and solved; implement this to plug in your own.
///
/// A formulation with `stages() == k` receives `k` solvers, one per stage, so
/// that each stage warm-starts from the same stage of the previous step.
pub trait Formulation<S: InputSolver>: Send {
    /// Name for diagnostics.
    fn name(&self) -> &str;

    /// Number of QPs solved per step.
    fn stages(&self) -> usize;

    /// General rows the QP of `stage` may carry.
    fn row_capacity(&self, stage: usize) -> usize;

    /// Builds and solves the QPs of one step into `out`: the inputs and the
    /// statuses. Must not allocate. Whatever it writes, the controller
    /// applies `out.u` only if the call returned `Ok`, `out.stats.status` is
    /// `Optimal` or `Clipped` and `out.u` is finite and inside the input
    /// bounds; otherwise it applies its fallback input (see
    /// [`FallbackSettings`]): an `Err` here (a solver's, a QP's
    /// construction's) is a fallback reason
    /// ([`FallbackReason::Error`]), never an error of the step. The
    /// controller resets `out.stats` and `out.error` before the call; a
    /// formulation sets `out.stats.fallback` only to report a fallback of
    /// its own (a later stage that failed, whose error, if it returned one,
    /// goes to `out.error`).
    fn solve(
        &mut self,
        input: &FormulationInput<'_>,
        solvers: &mut [S],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError>;

    /// The QP of `stage` as last solved, for recording (`None` if not kept).
    fn last_qp(&self, _stage: usize) -> Option<&InputQp> {
        None
    }

    /// Whether, at this step, the feedback-linearizing input `u_fl`
    /// (`B u + h = a_q`, eq. 10) is the unique optimum of this formulation
    /// whenever it lies inside the input bounds. If so (and the shortcut is
    /// enabled), the controller uses `u_fl` without calling [`Self::solve`].
    /// Default: `false` (always solve).
    fn feedback_linearizing(&self, _ctx: &ShortcutContext<'_>) -> bool {
        false
    }

    /// Called at the end of every step with the input the controller
    /// applied: the formulation's own solution, the feedback-linearizing
    /// input of a shortcut step, or a fallback input. (After a shortcut or a
    /// fallback the controller restarts the solvers cold at the next solve.)
    /// Must not allocate. Default: nothing.
    fn applied(&mut self, _u: &DVector<f64>) {}
}

/// What [`Formulation::feedback_linearizing`] may look at.
#[derive(Debug, Clone, Copy)]
pub struct ShortcutContext<'a> {
    /// Configuration.
    pub q: &'a Configuration,
    /// Velocity.
    pub nu: &'a DVector<f64>,
    /// The redundancy resolution was damped, so that `J a_q + Jdot nu` is
    /// not exactly `a_e` (a task-space objective then prefers another input).
    pub damped: bool,
}
