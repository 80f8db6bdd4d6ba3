//! The predicted acceleration of eq. (6), `qdd = B u + h`, with
//! `B = M^-1 G` and `h = M^-1 (-c - g + J' w_h)`: the affine map from inputs to
//! accelerations on which every inner-loop formulation is built.

use aphri_linalg::Cholesky;
use aphri_model::{Dims, Terms};
use nalgebra::{DMatrix, DVector, Vector6};

use crate::error::ControlError;
use crate::linalg::copy_into;

/// `B`, `h` and the Cholesky factor of `M` at one state; reused every step.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Cholesky factor of `M = L L'`.
    pub mass_factor: Cholesky,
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
            mass_factor: Cholesky::new(nv),
            b: DMatrix::zeros(nv, dims.n_u()),
            h: DVector::zeros(nv),
            w_ext: DVector::zeros(nv),
        }
    }

    /// Factors `M` and computes `B`, `h` and `w_ext` for the human wrench `w_h`
    /// (force, torque at the EE, world frame).
    pub fn update(&mut self, terms: &Terms, w_h: &Vector6<f64>) -> Result<(), ControlError> {
        self.mass_factor
            .factor(terms.mass.as_slice())
            .map_err(|e| ControlError::factor("M", e))?;
        copy_into(&mut self.b, &terms.input_map);
        self.mass_factor.solve_in_place(self.b.as_mut_slice())?;
        self.w_ext.gemv_tr(1.0, &terms.jacobian, w_h, 0.0);
        copy_into(&mut self.h, &self.w_ext);
        self.h -= &terms.coriolis;
        self.h -= &terms.gravity;
        self.mass_factor.solve_in_place(self.h.as_mut_slice())?;
        Ok(())
    }

    /// The acceleration `B u + h` that input `u` produces, into `qdd`.
    pub fn acceleration(&self, u: &DVector<f64>, qdd: &mut DVector<f64>) {
        copy_into(qdd, &self.h);
        qdd.gemv(1.0, &self.b, u, 1.0);
    }
}
