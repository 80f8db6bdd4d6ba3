//! The predicted acceleration of eq. (6), `qdd = B u + h`, with
//! `B = M^-1 G` and `h = M^-1 (-c - g + J' w_h)`: the affine map from inputs to
//! accelerations on which every inner-loop formulation is built.

use aphri_model::{Dims, Terms};
use nalgebra::{DMatrix, DVector, Vector6};

use crate::error::ControlError;
use crate::linalg::{cholesky_in_place, cholesky_solve_matrix, cholesky_solve_vector, copy_into};

/// `B`, `h` and the Cholesky factor of `M` at one state; reused every step.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Cholesky factor of `M = L L'` in the layout of [`crate::linalg::cholesky_in_place`].
    pub mass_factor: DMatrix<f64>,
    /// `B = M^-1 G`, `nv x n_u`.
    pub b: DMatrix<f64>,
    /// `h = M^-1 (-c - g + w_ext)`, length `nv`.
    pub h: DVector<f64>,
    /// Generalized human force `w_ext = J' w_h` of eq. (5), length `nv`.
    pub w_ext: DVector<f64>,
}

impl Prediction {
    /// Buffers sized for `dims`.
    pub fn new(dims: Dims) -> Self {
        let nv = dims.nv();
        Self {
            mass_factor: DMatrix::zeros(nv, nv),
            b: DMatrix::zeros(nv, dims.n_u()),
            h: DVector::zeros(nv),
            w_ext: DVector::zeros(nv),
        }
    }

    /// Factors `M` and computes `B`, `h` and `w_ext` for the human wrench `w_h`
    /// (force, torque at the EE, world frame).
    pub fn update(&mut self, terms: &Terms, w_h: &Vector6<f64>) -> Result<(), ControlError> {
        copy_into(&mut self.mass_factor, &terms.mass);
        cholesky_in_place(&mut self.mass_factor).map_err(|e| {
            ControlError::NotPositiveDefinite {
                what: "M",
                index: e.index,
                pivot: e.pivot,
            }
        })?;
        copy_into(&mut self.b, &terms.input_map);
        cholesky_solve_matrix(&self.mass_factor, &mut self.b);
        self.w_ext.gemv_tr(1.0, &terms.jacobian, w_h, 0.0);
        copy_into(&mut self.h, &self.w_ext);
        self.h -= &terms.coriolis;
        self.h -= &terms.gravity;
        cholesky_solve_vector(&self.mass_factor, &mut self.h);
        Ok(())
    }

    /// The acceleration `B u + h` that input `u` produces, into `qdd`.
    pub fn acceleration(&self, u: &DVector<f64>, qdd: &mut DVector<f64>) {
        copy_into(qdd, &self.h);
        qdd.gemv(1.0, &self.b, u, 1.0);
    }
}
