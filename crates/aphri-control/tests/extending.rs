//! The book's examples of extending the controller, compiled and run:
//! a weighting, a null-space objective and an inner-loop formulation of one's own.
#![allow(clippy::unwrap_used, missing_docs)]

mod common;

use aphri_control::error::ControlError;
use aphri_control::inner::Prediction;
use aphri_control::inner::{Formulation, FormulationInput, InnerSolution};
use aphri_control::motion::objectives::{Objective, ObjectiveContext, roll_pitch};
use aphri_control::motion::redundancy::{Redundancy, RedundancySettings};
use aphri_control::motion::weighting::{JointWeighting, Weighting, WeightingContext};
use aphri_linalg::{Cholesky, product};
use aphri_model::{Configuration, Dims};
use aphri_qp::{InputQp, InputSolver, Solution};
use common::{DIMS, Unconstrained, feedback_linearizing_input, limits, seeded, synthetic_terms};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};

// --- A weighting: W = M + k I ------------------------------------------------

/// Inertia weighting with a floor `k I`, so light coordinates are not free.
struct InertiaWithFloor {
    k: f64,
    w: DMatrix<f64>,
    factor: Cholesky,
}

impl Weighting for InertiaWithFloor {
    fn apply_inverse(
        &mut self,
        ctx: &WeightingContext<'_>,
        x: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        self.w.copy_from(&ctx.terms.mass);
        for i in 0..self.w.nrows() {
            self.w[(i, i)] += self.k;
        }
        self.factor
            .factor(self.w.as_slice())
            .map_err(|e| ControlError::factor("M + kI", e))?;
        self.factor.solve_in_place(x.as_mut_slice())?;
        Ok(())
    }
}

#[test]
fn custom_weighting_keeps_the_task_exact() {
    let terms = synthetic_terms(&seeded(1));
    let mut prediction = Prediction::new(DIMS);
    prediction.update(&terms, &Vector6::zeros()).unwrap();
    let weighting = JointWeighting::Custom(Box::new(InertiaWithFloor {
        k: 0.1,
        w: DMatrix::zeros(9, 9),
        factor: Cholesky::new(9),
    }));
    let mut red =
        Redundancy::with_weighting(&RedundancySettings::default(), weighting, DIMS).unwrap();
    let ctx = WeightingContext {
        terms: &terms,
        prediction: &prediction,
    };
    let a_e = Vector6::new(0.5, -0.2, 0.1, 0.0, 0.3, -0.1);
    let a_z = DVector::from_element(9, 0.7);
    let mut a_q = DVector::zeros(9);
    red.resolve(&ctx, &a_e, &a_z, &mut a_q).unwrap();
    let achieved = &terms.jacobian * &a_q + terms.jdot_nu;
    assert!((achieved - DVector::from_column_slice(a_e.as_slice())).norm() < 1e-10);
}

// --- An objective: hold the base yaw at zero --------------------------------

/// `H = k/2 psi^2` with `psi` the ZYX yaw of the base. Since
/// `psi_dot = (sin(phi) w_y + cos(phi) w_z) / cos(theta)`, the gradient in the
/// body angular-velocity block is `k psi (0, sin(phi), cos(phi)) / cos(theta)`.
struct YawHold {
    k: f64,
}

fn yaw(r: &nalgebra::Matrix3<f64>) -> f64 {
    r[(1, 0)].atan2(r[(0, 0)])
}

impl Objective for YawHold {
    fn name(&self) -> &str {
        "yaw-hold"
    }

    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        let psi = yaw(ctx.q.quat_b.to_rotation_matrix().matrix());
        0.5 * self.k * psi * psi
    }

    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64 {
        let r = ctx.q.quat_b.to_rotation_matrix();
        let (roll, pitch) = roll_pitch(r.matrix());
        let psi = yaw(r.matrix());
        let c = scale * self.k * psi / pitch.cos();
        grad[4] += c * roll.sin();
        grad[5] += c * roll.cos();
        0.5 * self.k * psi * psi
    }
}

#[test]
fn custom_objective_gradient_matches_finite_differences() {
    let terms = synthetic_terms(&seeded(2));
    let limits = limits(-10.0, 10.0);
    let q = Configuration {
        p_b: Vector3::zeros(),
        quat_b: UnitQuaternion::from_euler_angles(0.2, -0.3, 0.7),
        q_a: DVector::zeros(3),
    };
    let nu = DVector::zeros(9);
    let objective = YawHold { k: 2.0 };
    let w_h = nalgebra::Vector6::zeros();
    let ctx = ObjectiveContext {
        q: &q,
        nu: &nu,
        terms: &terms,
        limits: &limits,
        w_h: &w_h,
        dt: 1e-3,
    };
    let mut grad = DVector::zeros(9);
    let value = objective.add_gradient(&ctx, 1.0, &mut grad);
    assert_eq!(value, objective.value(&ctx));
    // Central differences along body rotations R exp([e_k h]).
    let h = 1e-6;
    for k in 0..3 {
        let axis = Vector3::ith(k, h);
        let value_at = |sign: f64| {
            let qk = Configuration {
                quat_b: q.quat_b * UnitQuaternion::from_scaled_axis(axis * sign),
                ..q.clone()
            };
            objective.value(&ObjectiveContext { q: &qk, ..ctx })
        };
        let fd = (value_at(1.0) - value_at(-1.0)) / (2.0 * h);
        assert!(
            (fd - grad[3 + k]).abs() < 1e-7,
            "axis {k}: {fd} vs {}",
            grad[3 + k]
        );
    }
}

// --- A formulation: EE position rows weighted above orientation --------------

/// `min |S (J qdd + Jdot nu - a_e)|^2 + mu |qdd - a_q|^2` with
/// `S = diag(w_p, w_p, w_p, w_o, w_o, w_o)`.
struct PositionFirst {
    w_position: f64,
    w_orientation: f64,
    mu: f64,
    qp: InputQp,
    solution: Solution,
    p: DMatrix<f64>,
    f: DVector<f64>,
    jb: DMatrix<f64>,
    r: DVector<f64>,
}

impl PositionFirst {
    fn new(dims: Dims, lower: &DVector<f64>, upper: &DVector<f64>) -> Self {
        let n_u = dims.n_u();
        let mut qp = InputQp::with_capacity(n_u, 0);
        qp.set_bounds(lower.as_slice(), upper.as_slice()).unwrap();
        Self {
            w_position: 10.0,
            w_orientation: 1.0,
            mu: 1e-3,
            qp,
            solution: Solution::new(n_u, 0),
            p: DMatrix::zeros(n_u, n_u),
            f: DVector::zeros(n_u),
            jb: DMatrix::zeros(6, n_u),
            r: DVector::zeros(dims.nv()),
        }
    }
}

impl<S: InputSolver> Formulation<S> for PositionFirst {
    fn name(&self) -> &str {
        "position-first"
    }

    fn stages(&self) -> usize {
        1
    }

    fn row_capacity(&self, _stage: usize) -> usize {
        0
    }

    fn solve(
        &mut self,
        input: &FormulationInput<'_>,
        solvers: &mut [S],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        let pred = input.prediction;
        // Task term with row weights.
        let (j, nv, n_u) = (&input.terms.jacobian, pred.b.nrows(), pred.b.ncols());
        product::matmul(
            j.as_slice(),
            pred.b.as_slice(),
            self.jb.as_mut_slice(),
            6,
            nv,
            n_u,
        )?;
        let mut r6 = Vector6::zeros();
        product::matmul(j.as_slice(), pred.h.as_slice(), r6.as_mut_slice(), 6, nv, 1)?;
        r6 += input.terms.jdot_nu - input.a_e;
        for i in 0..6 {
            let w = if i < 3 {
                self.w_position
            } else {
                self.w_orientation
            };
            self.jb.row_mut(i).scale_mut(w);
            r6[i] *= w;
        }
        self.p.gemm_tr(1.0, &self.jb, &self.jb, 0.0);
        self.f.gemv_tr(1.0, &self.jb, &r6, 0.0);
        // Joint-space term.
        self.r.copy_from(&pred.h);
        self.r -= input.a_q;
        self.p.gemm_tr(self.mu, &pred.b, &pred.b, 1.0);
        self.f.gemv_tr(self.mu, &pred.b, &self.r, 1.0);
        self.qp.set_objective(self.p.as_view(), self.f.as_slice())?;
        solvers[0].solve(&self.qp, &mut self.solution)?;
        out.u.copy_from(&self.solution.u);
        out.stats.status = self.solution.status;
        out.stats.iterations = self.solution.iterations;
        out.stats.active_bounds = self.solution.active_bounds();
        Ok(())
    }
}

#[test]
fn custom_formulation_returns_feedback_linearization_when_unsaturated() {
    let terms = synthetic_terms(&seeded(3));
    let w_h = Vector6::new(1.0, 0.0, -2.0, 0.0, 0.1, 0.0);
    let mut prediction = Prediction::new(DIMS);
    prediction.update(&terms, &w_h).unwrap();
    let ctx = WeightingContext {
        terms: &terms,
        prediction: &prediction,
    };
    let mut red = Redundancy::new(&RedundancySettings::default(), DIMS).unwrap();
    let a_e = Vector6::new(0.3, 0.1, -0.2, 0.05, 0.0, 0.1);
    let mut a_q = DVector::zeros(9);
    red.resolve(&ctx, &a_e, &DVector::zeros(9), &mut a_q)
        .unwrap();
    let limits = limits(-1e6, 1e6);
    let q = Configuration {
        p_b: Vector3::zeros(),
        quat_b: UnitQuaternion::identity(),
        q_a: DVector::zeros(3),
    };
    let nu = DVector::zeros(9);
    let input = FormulationInput {
        q: &q,
        nu: &nu,
        terms: &terms,
        prediction: &prediction,
        a_q: &a_q,
        a_e: &a_e,
        limits: &limits,
    };
    let mut formulation = PositionFirst::new(DIMS, &limits.input_lower, &limits.input_upper);
    let mut out = InnerSolution::new(DIMS.n_u());
    formulation
        .solve(&input, &mut [Unconstrained], &mut out)
        .unwrap();
    let u_fl = feedback_linearizing_input(&terms, &a_q, &w_h);
    assert!((&out.u - &u_fl).norm() < 1e-7 * (1.0 + u_fl.norm()));
}
