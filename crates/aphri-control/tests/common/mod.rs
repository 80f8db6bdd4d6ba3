//! Shared fixtures of the aphri-control integration tests: synthetic dynamics
//! terms, a reference solver, and the closed loop of the fault tests.
#![allow(dead_code, clippy::unwrap_used)]

use aphri_control::inner::feedback_linearization::ShortcutSettings;
use aphri_control::{
    Controller, ControllerConfig, FallbackPolicy, FallbackSettings, FormulationConfig, StepReport,
};
use aphri_model::{Dims, Limits, RigidBodyDynamics, State, Terms};
use aphri_qp::{Active, InputQp, InputSolver, QpError, Solution, Solver, Status};
use aphri_testkit::allocations_in;
use aphri_testkit::plant::{Plant, ee_sample, hover_state, model};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};

/// `formulation` with the shortcut off (every step solves its QP) and the
/// fallback `policy`; the rest default.
pub fn qp_config(formulation: FormulationConfig, policy: FallbackPolicy) -> ControllerConfig {
    ControllerConfig {
        formulation,
        shortcut: ShortcutSettings { enabled: false },
        fallback: FallbackSettings {
            policy,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Every entry of `u` finite and inside `[lower, upper]`, exactly.
pub fn assert_inside(u: &DVector<f64>, limits: &Limits, what: &str) {
    for i in 0..u.len() {
        let (lo, hi) = (limits.input_lower[i], limits.input_upper[i]);
        assert!(
            u[i].is_finite() && lo <= u[i] && u[i] <= hi,
            "{what}: u[{i}] = {} outside [{lo}, {hi}]",
            u[i]
        );
    }
}

/// Runs `steps` closed-loop steps of the bundled model from hover, holding
/// the EE where it starts: the plant is pushed at the EE by `push` and the
/// controller is told `measured`. Asserts that each step returns `Ok` with
/// a finite input inside the bounds, calls `check` with the step index and
/// the report, and returns the allocations counted after step 0 (the test
/// binary's global allocator must count).
pub fn run_closed_loop(
    controller: &mut Controller<RigidBodyDynamics, Solver>,
    steps: usize,
    push: &Vector6<f64>,
    measured: &Vector6<f64>,
    mut check: impl FnMut(usize, &StepReport),
) -> usize {
    let m = model();
    let mut plant = Plant::new(m.clone());
    let mut state: State = hover_state(&m);
    let desired = ee_sample(&mut plant.dynamics, &state);
    let limits = controller.limits().clone();
    let mut allocations = 0;
    for k in 0..steps {
        let mut outcome = Ok(());
        let n = allocations_in(|| {
            outcome = controller
                .step(&state, measured, &desired, 1e-3)
                .map(|_| ());
        });
        if let Err(e) = outcome {
            panic!("step {k} returned Err: {e}");
        }
        if k > 0 {
            allocations += n;
        }
        let report = controller.report();
        assert_inside(&report.u, &limits, &format!("step {k}"));
        check(k, report);
        let u = report.u.clone();
        state = plant.step(&state, &u, push, 1e-3);
    }
    allocations
}

pub const DIMS: Dims = Dims { n_a: 3, n_p: 6 };

pub fn vec_of(seed: &[f64], n: usize, offset: usize) -> Vec<f64> {
    (0..n)
        .map(|i| seed[(i * 7 + offset) % seed.len()])
        .collect()
}

/// Synthetic terms: `M = A'A + I`, `G` diagonally dominant, `J` with the
/// floating-base structure `[I, X, Ja; 0, Y, Jw]`.
pub fn synthetic_terms(seed: &[f64]) -> Terms {
    let nv = DIMS.nv();
    let n_u = DIMS.n_u();
    let mut t = Terms::new(DIMS);
    let a = DMatrix::from_vec(nv, nv, vec_of(seed, nv * nv, 1));
    t.mass = a.transpose() * &a + DMatrix::identity(nv, nv);
    t.input_map = DMatrix::from_vec(nv, n_u, vec_of(seed, nv * n_u, 3)) * 0.3
        + DMatrix::identity(nv, n_u) * 3.0;
    let mut j = DMatrix::from_vec(6, nv, vec_of(seed, 6 * nv, 5));
    for r in 0..3 {
        for c in 0..3 {
            j[(r, c)] = if r == c { 1.0 } else { 0.0 };
            j[(r + 3, c)] = 0.0;
        }
    }
    t.jacobian = j;
    t.coriolis = DVector::from_vec(vec_of(seed, nv, 11));
    t.gravity = DVector::from_vec(vec_of(seed, nv, 13)) * 5.0;
    t.jdot_nu = Vector6::from_vec(vec_of(seed, 6, 17));
    t
}

pub fn limits(lower: f64, upper: f64) -> Limits {
    Limits {
        input_lower: DVector::from_element(DIMS.n_u(), lower),
        input_upper: DVector::from_element(DIMS.n_u(), upper),
        joint_lower: DVector::from_element(DIMS.n_a, -1.0),
        joint_upper: DVector::from_element(DIMS.n_a, 1.0),
        joint_velocity: DVector::from_element(DIMS.n_a, 5.0),
    }
}

/// A test solver: the unconstrained minimizer, ignoring bounds and rows, and
/// reporting whether it lies in the box.
pub struct Unconstrained;

impl InputSolver for Unconstrained {
    fn name(&self) -> &str {
        "unconstrained"
    }
    fn setup(&mut self, _n: usize, _row_capacity: usize) -> Result<(), QpError> {
        Ok(())
    }
    fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
        let u = qp.p().clone().cholesky().unwrap().solve(&(-qp.f()));
        let inside = (0..qp.n()).all(|i| qp.lower()[i] <= u[i] && u[i] <= qp.upper()[i]);
        solution.u.copy_from(&u);
        solution.status = if inside {
            Status::Optimal
        } else {
            Status::Clipped
        };
        solution.box_active.fill(Active::Inactive);
        Ok(())
    }
}

/// A small deterministic generator (Knuth's MMIX LCG) for synthetic data
/// and long runs.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in `[-1, 1)`.
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// Three uniforms in `[-1, 1)`.
    pub fn vector(&mut self) -> Vector3<f64> {
        Vector3::new(self.uniform(), self.uniform(), self.uniform())
    }
}

/// 97 deterministic pseudo-random numbers in [-1, 1) from `seed` (the
/// [`Lcg`] one step past `seed`).
pub fn seeded(seed: u64) -> Vec<f64> {
    let mut rng = Lcg(seed);
    rng.uniform();
    (0..97).map(|_| rng.uniform()).collect()
}

/// `G^-1 (M a_q + c + g - J' w_h)`, by an LU solve (an independent route to
/// what every formulation must return when nothing saturates).
pub fn feedback_linearizing_input(
    terms: &Terms,
    a_q: &DVector<f64>,
    w_h: &Vector6<f64>,
) -> DVector<f64> {
    let rhs =
        &terms.mass * a_q + &terms.coriolis + &terms.gravity - terms.jacobian.transpose() * w_h;
    terms.input_map.clone().lu().solve(&rhs).unwrap()
}
