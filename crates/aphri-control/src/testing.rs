//! Checks for extenders: a user's null-space [`Objective`] against finite
//! differences of its own value.
//!
//! ```
//! # use std::sync::Arc;
//! use aphri_control::motion::objectives::{BaseTilt, Objective};
//! use aphri_control::testing::check_objective_gradient;
//! use aphri_model::{Configuration, Model, RigidBodyDynamics, State};
//! use nalgebra::{DVector, UnitQuaternion};
//! # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/hexarotor_arm.toml");
//! let model = Arc::new(Model::from_manifest(path)?);
//! let mut dynamics = RigidBodyDynamics::new(model.clone());
//! let mut q = Configuration::home(&model);
//! q.quat_b = UnitQuaternion::from_euler_angles(0.2, -0.3, 0.1);
//! let state = State { q, nu: DVector::zeros(model.nv()) };
//! let objective = BaseTilt::new(1.0, 2.0, [-0.5, 0.5]);
//! let report = check_objective_gradient(&objective, &mut dynamics, &state, 1e-6)?;
//! assert!(report.value > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use aphri_model::{Dynamics, ModelError, State};
use nalgebra::DVector;
use thiserror::Error;

use crate::motion::objective::{Objective, ObjectiveContext};

/// What [`check_objective_gradient`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct GradientReport {
    /// `k H` at the state.
    pub value: f64,
    /// The objective's gradient (velocity coordinates).
    pub gradient: DVector<f64>,
    /// Central differences of `value` along each velocity direction.
    pub finite_difference: DVector<f64>,
    /// `|gradient - finite_difference|`.
    pub error: f64,
}

/// Why an objective failed the check.
#[derive(Debug, Error)]
pub enum GradientMismatch {
    /// The model refused the state.
    #[error("dynamics: {0}")]
    Model(#[from] ModelError),
    /// `add_gradient` returned a value other than `value`.
    #[error("`{name}`: add_gradient returned {from_gradient}, value returned {value}")]
    Value {
        /// The objective.
        name: String,
        /// What `add_gradient` returned.
        from_gradient: f64,
        /// What `value` returned.
        value: f64,
    },
    /// A value or gradient entry is not finite.
    #[error("`{name}`: non-finite value or gradient")]
    NotFinite {
        /// The objective.
        name: String,
    },
    /// The gradient is not that of the value.
    #[error(
        "`{name}`: gradient differs from finite differences by {error:e} (tolerance {tolerance:e}); gradient {gradient:?}, finite differences {finite_difference:?}"
    )]
    Gradient {
        /// The objective.
        name: String,
        /// `|gradient - finite_difference|`.
        error: f64,
        /// The tolerance, relative to `1 + |finite_difference|`.
        tolerance: f64,
        /// The objective's gradient.
        gradient: Vec<f64>,
        /// Central differences.
        finite_difference: Vec<f64>,
    },
}

/// Checks at `state` that `objective.add_gradient` returns `objective.value`
/// and adds the gradient of that value in velocity coordinates: central
/// differences along each velocity direction `e_i` on the configuration
/// manifold (`q.integrate(+-h e_i)`, `h = 1e-6`), with the dynamics terms
/// recomputed at each displaced configuration, agree with it to
/// `tolerance * (1 + |fd|)`. The objective's value must be smooth at `state`
/// (a kink, such as the edge of a clearance sphere, fails the check).
pub fn check_objective_gradient<D: Dynamics>(
    objective: &dyn Objective,
    dynamics: &mut D,
    state: &State,
    tolerance: f64,
) -> Result<GradientReport, GradientMismatch> {
    let name = || objective.name().to_owned();
    let limits = dynamics.limits().clone();
    let nv = dynamics.dims().nv();
    let mut terms = aphri_model::Terms::new(dynamics.dims());
    dynamics.terms(&state.q, &state.nu, &mut terms)?;
    let w_h = nalgebra::Vector6::zeros();
    let ctx = ObjectiveContext {
        q: &state.q,
        nu: &state.nu,
        terms: &terms,
        limits: &limits,
        w_h: &w_h,
        dt: 1e-3,
    };
    let mut gradient = DVector::zeros(nv);
    let from_gradient = objective.add_gradient(&ctx, 1.0, &mut gradient);
    let value = objective.value(&ctx);
    if !(value.is_finite() && from_gradient.is_finite() && gradient.iter().all(|g| g.is_finite())) {
        return Err(GradientMismatch::NotFinite { name: name() });
    }
    if (from_gradient - value).abs() > 1e-12 * (1.0 + value.abs()) {
        return Err(GradientMismatch::Value {
            name: name(),
            from_gradient,
            value,
        });
    }
    let h = 1e-6;
    let mut finite_difference = DVector::zeros(nv);
    let mut displaced = aphri_model::Terms::new(dynamics.dims());
    for i in 0..nv {
        let mut side = |sign: f64| -> Result<f64, GradientMismatch> {
            let step = DVector::from_fn(nv, |k, _| if k == i { sign * h } else { 0.0 });
            let q = state.q.integrate(&step, 1.0)?;
            dynamics.terms(&q, &state.nu, &mut displaced)?;
            Ok(objective.value(&ObjectiveContext {
                q: &q,
                nu: &state.nu,
                terms: &displaced,
                limits: &limits,
                w_h: &w_h,
                dt: 1e-3,
            }))
        };
        finite_difference[i] = (side(1.0)? - side(-1.0)?) / (2.0 * h);
    }
    let error = (&gradient - &finite_difference).norm();
    if error.is_nan() || error > tolerance * (1.0 + finite_difference.norm()) {
        return Err(GradientMismatch::Gradient {
            name: name(),
            error,
            tolerance,
            gradient: gradient.as_slice().to_vec(),
            finite_difference: finite_difference.as_slice().to_vec(),
        });
    }
    Ok(GradientReport {
        value,
        gradient,
        finite_difference,
        error,
    })
}
