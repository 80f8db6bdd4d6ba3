//! The feedback-linearizing input of eq. (10),
//! `u_fl = G^-1 (M a_q + c + g - J' w_h)`: the input whose predicted
//! acceleration `B u + h` (eq. 6) is exactly `a_q`.
//!
//! Every built-in formulation has `u_fl` as its unique optimum whenever it
//! lies inside the input bounds (see `Formulation::feedback_linearizing`), so
//! the controller can skip building and solving the QP at such steps (the
//! shortcut of [`ShortcutSettings`]). Computing `u_fl` costs a product with
//! `M` and a solve with `G` (by the model, which knows its structure, or a
//! dense LU), against the factor of `M`, `B = M^-1 G`, `P = B'B` and the QP.

use aphri_model::{Configuration, Dynamics, InputSolve, Limits, Terms};
use nalgebra::{DMatrix, DVector, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::ControlError;
use crate::linalg::copy_into;

/// When the controller may skip the QP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShortcutSettings {
    /// Use `u_fl` without building or solving the QP when it lies inside the
    /// input bounds and the formulation declares it optimal at this step
    /// (reported as `InnerStats::shortcut`). The inputs are those the QP
    /// would give, to rounding. Default `true`; turn it off to record every
    /// QP of a run or to have the solver called at every step.
    pub enabled: bool,
}

impl Default for ShortcutSettings {
    fn default() -> Self {
        Self { enabled: true }
    }
}

/// Workspace for `u_fl`; allocation-free after construction.
#[derive(Debug, Clone)]
pub struct FeedbackLinearization {
    /// `G`, overwritten by its elimination.
    lu: DMatrix<f64>,
    /// `M a_q + c + g - J' w_h`.
    tau: DVector<f64>,
    /// `u_fl`.
    u: DVector<f64>,
}

impl FeedbackLinearization {
    /// Buffers for `nv` velocities and `n_u` inputs.
    pub fn new(nv: usize, n_u: usize) -> Self {
        Self {
            lu: DMatrix::zeros(nv, n_u),
            tau: DVector::zeros(nv),
            u: DVector::zeros(n_u),
        }
    }

    /// Computes `u_fl` for the desired acceleration `a_q` and the human
    /// wrench `w_h` (world frame, at the EE), with `terms` at configuration
    /// `q`. Returns `true` when `G` is square and nonsingular and `u_fl` is
    /// finite and inside the input bounds; then [`Self::input`] holds it.
    pub fn feasible<D: Dynamics>(
        &mut self,
        dynamics: &mut D,
        q: &Configuration,
        terms: &Terms,
        w_h: &Vector6<f64>,
        a_q: &DVector<f64>,
        limits: &Limits,
    ) -> Result<bool, ControlError> {
        if !self.compute(dynamics, q, terms, w_h, a_q)? {
            return Ok(false);
        }
        let lower = limits.input_lower.as_slice();
        let upper = limits.input_upper.as_slice();
        Ok(self
            .u
            .as_slice()
            .iter()
            .zip(lower.iter().zip(upper))
            .all(|(&u, (&lo, &hi))| lo <= u && u <= hi))
    }

    /// Computes `u_fl` whatever the bounds; returns `true` when `G` is
    /// square and nonsingular and `u_fl` is finite, then [`Self::input`]
    /// holds it. The model solves with `G` if it can
    /// ([`Dynamics::solve_input_map`]), else `G` is factored here.
    pub fn compute<D: Dynamics>(
        &mut self,
        dynamics: &mut D,
        q: &Configuration,
        terms: &Terms,
        w_h: &Vector6<f64>,
        a_q: &DVector<f64>,
    ) -> Result<bool, ControlError> {
        let g = &terms.input_map;
        if g.nrows() != g.ncols() || self.lu.shape() != g.shape() {
            return Ok(false);
        }
        // tau = M a_q + c + g - J' w_h (eq. 5 solved for the generalized force).
        let tau = &mut self.tau;
        copy_into(tau, &terms.coriolis);
        *tau += &terms.gravity;
        tau.gemv(1.0, &terms.mass, a_q, 1.0);
        tau.gemv_tr(-1.0, &terms.jacobian, w_h, 1.0);
        match dynamics.solve_input_map(q, &self.tau, &mut self.u)? {
            InputSolve::Solved => {}
            InputSolve::Singular => return Ok(false),
            InputSolve::Unavailable => {
                copy_into(&mut self.lu, g);
                copy_into(&mut self.u, &self.tau);
                match aphri_linalg::lu::solve_in_place(
                    self.lu.as_mut_slice(),
                    self.u.as_mut_slice(),
                ) {
                    Ok(()) => {}
                    Err(aphri_linalg::LinalgError::Singular { .. }) => return Ok(false),
                    Err(e) => return Err(e.into()),
                }
            }
        }
        Ok(self.u.as_slice().iter().all(|v| v.is_finite()))
    }

    /// `u_fl` of the last [`Self::feasible`] or [`Self::compute`] call that returned `true`.
    pub fn input(&self) -> &DVector<f64> {
        &self.u
    }
}
