//! Acceleration-level redundancy resolution, eq. (14):
//! `a_q = J_W^+ (a_e - Jdot nu) + (I - J_W^+ J) a_z`,
//! with `J_W^+ = W^-1 J' (J W^-1 J')^-1`.
//!
//! Implemented without forming the projector or the pseudoinverse:
//! `a_q = a_z + W^-1 J' y` with `(J W^-1 J') y = a_e - Jdot nu - J a_z`,
//! which is the same expression.
//! Near a singular `J W^-1 J'` the inverse is damped (damped least squares,
//! `(J W^-1 J' + lambda^2 I)^-1`) and the step reports it.

use aphri_linalg::Cholesky;
use aphri_model::Dims;
use nalgebra::{DMatrix, DVector, Vector6};
use serde::{Deserialize, Serialize};

use crate::config_error::{ConfigError, check_non_negative, check_positive};
use crate::error::ControlError;
use crate::linalg::{copy_into, matmul_into};
use crate::motion::weighting::{
    JointWeighting, Weighting, WeightingChoice, WeightingConfig, WeightingContext,
};
use crate::registry::Registry;

/// Settings of the redundancy resolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RedundancySettings {
    /// The weighting `W` of eq. (14), built-in or registered by name.
    /// Default: identity.
    pub weighting: WeightingChoice,
    /// Smallest singular value of `J W^-1/2` below which damping starts
    /// (units of `J W^-1/2`). Default `1e-2`.
    pub singular_threshold: f64,
    /// Damping `lambda` reached when that singular value is zero. Default `0.1`.
    pub max_damping: f64,
}

impl Default for RedundancySettings {
    fn default() -> Self {
        Self {
            weighting: WeightingConfig::Identity.into(),
            singular_threshold: 1e-2,
            max_damping: 0.1,
        }
    }
}

impl RedundancySettings {
    /// Checks the settings; `path` prefixes key paths.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        self.weighting.validate(&format!("{path}.weighting"))?;
        check_positive(
            &format!("{path}.singular_threshold"),
            self.singular_threshold,
        )?;
        check_non_negative(&format!("{path}.max_damping"), self.max_damping)
    }
}

/// What one resolution found about the conditioning of the task.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RedundancyReport {
    /// Lower bound on the smallest eigenvalue of `J W^-1 J'`: `1 / trace((J W^-1 J')^-1)`,
    /// which lies within a factor 6 below the true value.
    pub min_eigenvalue_bound: f64,
    /// Damping `lambda^2` added to `J W^-1 J'` (zero when not damped).
    pub damping: f64,
    /// True when damped least squares replaced the exact pseudoinverse.
    pub damped: bool,
}

/// Workspace and settings of eq. (14).
#[derive(Debug)]
pub struct Redundancy {
    weighting: JointWeighting,
    threshold_sq: f64,
    max_damping_sq: f64,
    /// `W^-1 J'`, `nv x 6`.
    wjt: DMatrix<f64>,
    /// `J_W^+`, `nv x 6`.
    pinv: DMatrix<f64>,
    /// `J W^-1 J'`, its factor and (on demand) its inverse, `6 x 6`.
    a: DMatrix<f64>,
    factor: Cholesky,
    inverse: DMatrix<f64>,
    /// `(J W^-1 J')^-1 r`.
    y: DVector<f64>,
}

impl Redundancy {
    /// Builds the resolution for a model of size `dims`.
    /// A named weighting is resolved against the built-ins' registry.
    pub fn new(settings: &RedundancySettings, dims: Dims) -> Result<Self, ConfigError> {
        Self::with_registry(settings, dims, &Registry::with_builtins())
    }

    /// Builds the resolution, resolving a named weighting against `registry`.
    pub fn with_registry(
        settings: &RedundancySettings,
        dims: Dims,
        registry: &Registry,
    ) -> Result<Self, ConfigError> {
        settings.validate("redundancy")?;
        let weighting =
            registry.resolve_weighting(&settings.weighting, dims, "redundancy.weighting")?;
        Self::with_weighting(settings, weighting, dims)
    }

    /// Builds the resolution with a given (possibly user-defined) weighting;
    /// `settings.weighting` is ignored, the rest of `settings` is validated,
    /// and so is a diagonal weighting (length `nv`, finite positive entries).
    pub fn with_weighting(
        settings: &RedundancySettings,
        weighting: JointWeighting,
        dims: Dims,
    ) -> Result<Self, ConfigError> {
        settings.validate("redundancy")?;
        let nv = dims.nv();
        if let JointWeighting::Diagonal(inverse) = &weighting {
            if inverse.len() != nv {
                return Err(ConfigError::Length {
                    path: "redundancy.weighting".into(),
                    expected: nv,
                    got: inverse.len(),
                });
            }
            for (i, &w) in inverse.iter().enumerate() {
                check_positive(&format!("redundancy.weighting[{i}] (inverse weight)"), w)?;
            }
        }
        Ok(Self {
            weighting,
            threshold_sq: settings.singular_threshold * settings.singular_threshold,
            max_damping_sq: settings.max_damping * settings.max_damping,
            wjt: DMatrix::zeros(nv, 6),
            pinv: DMatrix::zeros(nv, 6),
            a: DMatrix::zeros(6, 6),
            factor: Cholesky::new(6),
            inverse: DMatrix::zeros(6, 6),
            y: DVector::zeros(6),
        })
    }

    /// Whether the weighting reads the prediction (`B`, `h`, the factor of
    /// `M`), which must then be computed before [`Self::resolve`].
    pub fn needs_prediction(&self) -> bool {
        self.weighting.needs_prediction()
    }

    /// The weighted (possibly damped) pseudoinverse `J_W^+` of the last call
    /// to [`Self::resolve`]. `resolve` never forms it; this computes it, for
    /// tests and diagnostics.
    pub fn pseudoinverse(&mut self) -> Result<&DMatrix<f64>, ControlError> {
        self.inverse.fill_with_identity();
        self.factor.solve_in_place(self.inverse.as_mut_slice())?;
        matmul_into(&self.wjt, &self.inverse, &mut self.pinv)?;
        Ok(&self.pinv)
    }

    /// Computes `a_q` of eq. (14) from the commanded EE acceleration `a_e` and
    /// the null-space acceleration `a_z`.
    pub fn resolve(
        &mut self,
        ctx: &WeightingContext<'_>,
        a_e: &Vector6<f64>,
        a_z: &DVector<f64>,
        a_q: &mut DVector<f64>,
    ) -> Result<RedundancyReport, ControlError> {
        ctx.terms.jacobian.transpose_to(&mut self.wjt);
        self.weighting.apply_inverse(ctx, &mut self.wjt)?;
        self.solve(ctx, a_e, a_z, a_q)
    }

    /// As [`Self::resolve`] with `W = I` whatever the weighting: the
    /// minimum-norm acceleration, which the controller uses for a step at
    /// which the weighting failed (an `Err` or a non-finite `a_q`).
    pub fn resolve_unweighted(
        &mut self,
        ctx: &WeightingContext<'_>,
        a_e: &Vector6<f64>,
        a_z: &DVector<f64>,
        a_q: &mut DVector<f64>,
    ) -> Result<RedundancyReport, ControlError> {
        ctx.terms.jacobian.transpose_to(&mut self.wjt);
        self.solve(ctx, a_e, a_z, a_q)
    }

    /// Eq. (14) with `self.wjt = W^-1 J'` written.
    fn solve(
        &mut self,
        ctx: &WeightingContext<'_>,
        a_e: &Vector6<f64>,
        a_z: &DVector<f64>,
        a_q: &mut DVector<f64>,
    ) -> Result<RedundancyReport, ControlError> {
        let j = &ctx.terms.jacobian;
        matmul_into(j, &self.wjt, &mut self.a)?;
        let mut report = RedundancyReport::default();
        // Exact symmetry (a user weighting may round asymmetrically).
        for c in 0..6 {
            for r in (c + 1)..6 {
                let v = 0.5 * (self.a[(r, c)] + self.a[(c, r)]);
                self.a[(r, c)] = v;
                self.a[(c, r)] = v;
            }
        }
        match self.factor.factor(self.a.as_slice()) {
            Ok(()) => {
                let work = self.inverse.as_mut_slice();
                report.min_eigenvalue_bound = 1.0 / self.factor.inverse_trace(work)?;
            }
            Err(aphri_linalg::LinalgError::NotPositiveDefinite { .. }) => {}
            Err(e) => return Err(e.into()),
        }
        if report.min_eigenvalue_bound < self.threshold_sq {
            let ratio = (report.min_eigenvalue_bound / self.threshold_sq).max(0.0);
            report.damping = self.max_damping_sq * (1.0 - ratio);
            report.damped = true;
            // `a` is rebuilt every call: damp it in place.
            for i in 0..6 {
                self.a[(i, i)] += report.damping;
            }
            if self.factor.factor(self.a.as_slice()).is_err() {
                return Err(ControlError::NotPositiveDefinite {
                    what: "J W^-1 J' + lambda^2 I",
                    index: 0,
                    pivot: report.damping,
                });
            }
        }

        // r = a_e - Jdot nu - J a_z; a_q = a_z + W^-1 J' (J W^-1 J')^-1 r.
        let mut j_az = Vector6::zeros();
        matmul_into(j, a_z, &mut j_az)?;
        let r = a_e - ctx.terms.jdot_nu - j_az;
        self.y.as_mut_slice().copy_from_slice(r.as_slice());
        self.factor.solve_in_place(self.y.as_mut_slice())?;
        copy_into(a_q, a_z);
        a_q.gemv(1.0, &self.wjt, &self.y, 1.0);
        if a_q.as_slice().iter().all(|v| v.is_finite()) {
            Ok(report)
        } else {
            Err(ControlError::Diverged { what: "a_q" })
        }
    }
}
