//! The contract of a null-space objective: the [`Objective`] trait and what
//! it may look at ([`ObjectiveContext`]).

use aphri_model::{Configuration, Limits, Terms};
use nalgebra::{DVector, Vector6};

/// What an objective may look at.
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveContext<'a> {
    /// Configuration.
    pub q: &'a Configuration,
    /// Velocity `nu`.
    pub nu: &'a DVector<f64>,
    /// Dynamics terms at `(q, nu)` (Jacobian, EE pose, ...).
    pub terms: &'a Terms,
    /// Joint limits and input bounds of the model.
    pub limits: &'a Limits,
    /// The measured human wrench at the EE (force, torque; world frame).
    pub w_h: &'a Vector6<f64>,
    /// The control period, s.
    pub dt: f64,
}

/// A scalar objective `H(q)` to minimize in the null space of the EE task;
/// implement this to plug in your own. Gains are part of the objective.
pub trait Objective: Send {
    /// Short name for diagnostics.
    fn name(&self) -> &str;

    /// The weighted value `k H(q)`.
    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64;

    /// Adds `scale * grad (k H)` in velocity coordinates to `grad` (length
    /// `nv`) and returns `k H`, so that one evaluation serves both. Must not
    /// allocate.
    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64;

    /// Called once per control step before the gradients, for an objective
    /// with state (a rate-limited target, a held value). Default: nothing.
    /// Must not allocate.
    fn update(&mut self, _ctx: &ObjectiveContext<'_>) {}
}
