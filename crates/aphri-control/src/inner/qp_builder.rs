//! [`QpBuilder`]: one stage's QP, assembled term by term. Every built-in
//! objective is a sum of least-squares terms `weight/2 |E u + r|^2`, each
//! adding `weight E'E` to `P` and `weight E'r` to `f`; the builder also holds
//! the stage's general rows (tilt guard, holds), its solution and the
//! previous input that the regularization pulls toward.

use aphri_model::{Configuration, Dims, Limits};
use aphri_qp::{InputQp, InputSolver, Solution, Status};
use nalgebra::{DMatrix, DVector, Vector6};

use super::joint_limits::{JointLimitRows, JointLimitSettings};
use super::rows::{RowSource, RowWriter};
use super::tilt_guard::TiltGuard;
use super::{FormulationInput, InnerSolution, TiltGuardSettings};
use crate::config_error::{ConfigError, check_non_negative};
use crate::error::ControlError;
use crate::linalg::{add_gram, copy_into, matmul_into};

/// The QP of one stage and the buffers that build it; allocation-free after
/// construction.
#[derive(Debug, Clone)]
pub(super) struct QpBuilder {
    guard: TiltGuard,
    joint_limits: JointLimitRows,
    /// The model's limits (the joint-limit rows' activation reads them).
    limits: Limits,
    /// `lambda` of `lambda/2 |u - u_prev|^2`.
    regularization: f64,
    qp: InputQp,
    pub(super) solution: Solution,
    p: DMatrix<f64>,
    f: DVector<f64>,
    /// Residual buffer of length `nv`.
    pub(super) r: DVector<f64>,
    /// `E` buffer, `nv x n_u`.
    pub(super) e: DMatrix<f64>,
    /// `J B`, `6 x n_u`.
    jb: DMatrix<f64>,
    /// General rows and their bounds, `capacity x n_u`.
    pub(super) rows: DMatrix<f64>,
    pub(super) rows_lower: DVector<f64>,
    pub(super) rows_upper: DVector<f64>,
    /// The input applied at the previous step (kept when the
    /// regularization is on).
    u_prev: DVector<f64>,
}

impl QpBuilder {
    /// Buffers for `dims` with `row_capacity` general rows; `path` names
    /// the configuration section in errors.
    pub(super) fn new(
        dims: Dims,
        limits: &Limits,
        guard: &TiltGuardSettings,
        joint_limits: &JointLimitSettings,
        regularization: f64,
        row_capacity: usize,
        path: &str,
    ) -> Result<Self, ConfigError> {
        check_non_negative(&format!("{path}.regularization"), regularization)?;
        if dims.n_u() > dims.nv() && regularization <= 0.0 {
            return Err(ConfigError::Invalid {
                path: format!("{path}.regularization"),
                reason: format!(
                    "{} inputs exceed {} velocities, so P is only semidefinite: set a positive regularization",
                    dims.n_u(),
                    dims.nv()
                ),
            });
        }
        let guard = TiltGuard::new(guard, &format!("{path}.tilt_guard"))?;
        let joint_limits = JointLimitRows::new(joint_limits, &format!("{path}.joint_limits"))?;
        let (n_u, nv) = (dims.n_u(), dims.nv());
        let mut qp = InputQp::with_capacity(n_u, row_capacity);
        qp.set_bounds(limits.input_lower.as_slice(), limits.input_upper.as_slice())
            .map_err(|e| ConfigError::Invalid {
                path: "model.limits".into(),
                reason: e.to_string(),
            })?;
        // Start the input-smoothing reference at the middle of the box.
        let u_prev = DVector::from_fn(n_u, |i, _| {
            let (l, u) = (limits.input_lower[i], limits.input_upper[i]);
            if l.is_finite() && u.is_finite() {
                0.5 * (l + u)
            } else {
                0.0
            }
        });
        Ok(Self {
            guard,
            joint_limits,
            limits: limits.clone(),
            regularization,
            qp,
            solution: Solution::new(n_u, row_capacity),
            p: DMatrix::zeros(n_u, n_u),
            f: DVector::zeros(n_u),
            r: DVector::zeros(nv),
            e: DMatrix::zeros(nv, n_u),
            jb: DMatrix::zeros(6, n_u),
            rows: DMatrix::zeros(row_capacity, n_u),
            rows_lower: DVector::zeros(row_capacity),
            rows_upper: DVector::zeros(row_capacity),
            u_prev,
        })
    }

    pub(super) fn clear_objective(&mut self) {
        // On the slices: nalgebra's element iterator does not vectorize.
        self.p.as_mut_slice().fill(0.0);
        self.f.as_mut_slice().fill(0.0);
    }

    /// Adds `weight/2 |E u + r|^2` with `E` = the first `k` rows of `self.e`
    /// and `r` = the first `k` entries of `self.r`.
    pub(super) fn add_least_squares(&mut self, k: usize, weight: f64) -> Result<(), ControlError> {
        let ld = self.e.nrows();
        add_gram(
            &mut self.p,
            &mut self.f,
            self.e.as_slice(),
            ld,
            k,
            self.r.as_slice(),
            weight,
        )?;
        Ok(())
    }

    /// Adds the joint-space term `weight/2 |B u + h - a_q|^2`.
    pub(super) fn add_joint_space(
        &mut self,
        input: &FormulationInput<'_>,
        weight: f64,
    ) -> Result<(), ControlError> {
        let b = &input.prediction.b;
        copy_into(&mut self.r, &input.prediction.h);
        self.r -= input.a_q;
        add_gram(
            &mut self.p,
            &mut self.f,
            b.as_slice(),
            b.nrows(),
            b.nrows(),
            self.r.as_slice(),
            weight,
        )?;
        Ok(())
    }

    /// Adds the task-space term `1/2 |J (B u + h) + Jdot nu - a_e|^2`.
    pub(super) fn add_task_space(
        &mut self,
        input: &FormulationInput<'_>,
    ) -> Result<(), ControlError> {
        matmul_into(&input.terms.jacobian, &input.prediction.b, &mut self.jb)?;
        let mut r6 = Vector6::zeros();
        matmul_into(&input.terms.jacobian, &input.prediction.h, &mut r6)?;
        r6 += input.terms.jdot_nu - input.a_e;
        add_gram(
            &mut self.p,
            &mut self.f,
            self.jb.as_slice(),
            6,
            6,
            r6.as_slice(),
            1.0,
        )?;
        Ok(())
    }

    /// Adds `lambda/2 |u - u_prev|^2`.
    pub(super) fn add_regularization(&mut self) {
        if self.regularization > 0.0 {
            let lambda = self.regularization;
            for i in 0..self.p.nrows() {
                self.p[(i, i)] += lambda;
            }
            self.f.axpy(-lambda, &self.u_prev, 1.0);
        }
    }

    /// `u_fl` is the optimum of this stage's objective when it is feasible:
    /// no regularization pulls toward `u_prev` and no tilt-guard or
    /// joint-limit row is written at `(q, nu)`.
    #[inline]
    pub(super) fn plain_at(&self, q: &Configuration, nu: &DVector<f64>) -> bool {
        self.regularization == 0.0
            && !self.guard.acts_at(q)
            && !self.joint_limits.acts_at(&self.limits, &q.q_a, nu)
    }

    /// Writes the rows of `source` (from row `start`, as many as fit) and
    /// returns how many.
    pub(super) fn write_rows(
        &mut self,
        source: RowSource,
        input: &FormulationInput<'_>,
        start: usize,
    ) -> usize {
        let mut out = RowWriter::new(
            &mut self.rows,
            &mut self.rows_lower,
            &mut self.rows_upper,
            start,
        );
        match source {
            RowSource::JointLimits => self.joint_limits.write_rows(input, &mut out),
            RowSource::TiltGuard => self.guard.write_rows(input, &mut out),
        }
        out.written()
    }
    /// Loads `P`, `f` and the first `m` rows into the QP and solves it with
    /// `solver`; if the guard rows (the last `guard` of the `m`) make it
    /// infeasible, solves again without them.
    pub(super) fn solve_stage<S: InputSolver>(
        &mut self,
        solver: &mut S,
        m: usize,
        guard: usize,
    ) -> Result<(Status, bool), ControlError> {
        // P is exactly symmetric: add_gram gives P_ij and P_ji the same value.
        self.qp.set_quadratic_columns(self.p.as_slice())?;
        self.qp.set_linear(self.f.as_slice())?;
        self.load_rows(m)?;
        solver.solve(&self.qp, &mut self.solution)?;
        let mut dropped = false;
        if guard > 0 && self.solution.status == Status::Infeasible {
            self.load_rows(m - guard)?;
            solver.solve(&self.qp, &mut self.solution)?;
            dropped = true;
        }
        Ok((self.solution.status, dropped))
    }

    fn load_rows(&mut self, m: usize) -> Result<(), ControlError> {
        if m == 0 {
            self.qp.clear_rows();
        } else {
            self.qp.set_rows(
                self.rows.rows(0, m),
                &self.rows_lower.as_slice()[..m],
                &self.rows_upper.as_slice()[..m],
            )?;
        }
        Ok(())
    }

    pub(super) fn qp(&self) -> &InputQp {
        &self.qp
    }

    /// Records the applied input for the regularization (only it reads it).
    #[inline]
    pub(super) fn remember(&mut self, u: &DVector<f64>) {
        if self.regularization > 0.0 {
            copy_into(&mut self.u_prev, u);
        }
    }

    /// Row capacity of the stage.
    pub(super) fn row_capacity(&self) -> usize {
        self.rows.nrows()
    }

    /// Copies this stage's solution into `out`, whatever its status: the
    /// controller checks the status and the bounds and applies its fallback.
    pub(super) fn finish(&self, out: &mut InnerSolution) {
        copy_into(&mut out.u, &self.solution.u);
        out.stats.active_bounds = self.solution.active_bounds();
    }
}
