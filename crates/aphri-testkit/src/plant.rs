//! The test plant of the controller's tests and benches: the bundled model,
//! a plant step (RK4 on the model's own forward dynamics, inputs held over
//! the step) and a desired sample at the current EE pose.

use std::path::PathBuf;
use std::sync::Arc;

use aphri_control::TrajectorySample;
use aphri_model::{Configuration, Dynamics, Model, RigidBodyDynamics, State, Terms};
use aphri_qp::SolverKind;
use nalgebra::{DVector, Rotation3, Vector3, Vector6};

/// The bundled 9-DoF model.
pub fn model() -> Arc<Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/hexarotor_arm.toml");
    Arc::new(Model::from_manifest(path).unwrap())
}

/// Solvers this build has.
pub fn solvers() -> Vec<SolverKind> {
    SolverKind::ALL
        .into_iter()
        .filter(|k| k.available())
        .collect()
}

/// Hover state at the home configuration, 1.5 m up.
pub fn hover_state(model: &Model) -> State {
    let mut q = Configuration::home(model);
    q.p_b = Vector3::new(0.0, 0.0, 1.5);
    State {
        q,
        nu: DVector::zeros(model.nv()),
    }
}

/// The EE pose of `state` as a sample at rest.
pub fn ee_sample(dynamics: &mut RigidBodyDynamics, state: &State) -> TrajectorySample {
    let mut terms = dynamics.new_terms();
    dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
    TrajectorySample::at_rest(
        terms.ee_position,
        Rotation3::from_matrix_unchecked(terms.ee_rotation),
    )
}

/// The plant: RK4 on `M qdd + c + g = G u + J' w_h`, with `u` and `w_h` held.
pub struct Plant {
    pub dynamics: RigidBodyDynamics,
    terms: Terms,
}

impl Plant {
    pub fn new(model: Arc<Model>) -> Self {
        let dynamics = RigidBodyDynamics::new(model);
        let terms = dynamics.new_terms();
        Self { dynamics, terms }
    }

    fn acceleration(&mut self, s: &State, u: &DVector<f64>, w_h: &Vector6<f64>) -> DVector<f64> {
        self.dynamics.terms(&s.q, &s.nu, &mut self.terms).unwrap();
        let tau = &self.terms.input_map * u + self.terms.jacobian.transpose() * w_h;
        let mut qdd = DVector::zeros(s.nu.len());
        self.dynamics
            .forward_dynamics(&s.q, &s.nu, &tau, &mut qdd)
            .unwrap();
        qdd
    }

    /// One step of length `dt`.
    pub fn step(&mut self, s: &State, u: &DVector<f64>, w_h: &Vector6<f64>, dt: f64) -> State {
        let at = |q: &Configuration, v: &DVector<f64>, h: f64, nu: &DVector<f64>| State {
            q: q.integrate(v, h).unwrap(),
            nu: nu.clone(),
        };
        let a1 = self.acceleration(s, u, w_h);
        let v1 = s.nu.clone();
        let s2 = at(&s.q, &v1, dt / 2.0, &(&s.nu + &a1 * (dt / 2.0)));
        let a2 = self.acceleration(&s2, u, w_h);
        let v2 = s2.nu.clone();
        let s3 = at(&s.q, &v2, dt / 2.0, &(&s.nu + &a2 * (dt / 2.0)));
        let a3 = self.acceleration(&s3, u, w_h);
        let v3 = s3.nu.clone();
        let s4 = at(&s.q, &v3, dt, &(&s.nu + &a3 * dt));
        let a4 = self.acceleration(&s4, u, w_h);
        let v4 = s4.nu.clone();
        let v = (v1 + v2 * 2.0 + v3 * 2.0 + v4) / 6.0;
        let a = (a1 + a2 * 2.0 + a3 * 2.0 + a4) / 6.0;
        State {
            q: s.q.integrate(&v, dt).unwrap(),
            nu: &s.nu + a * dt,
        }
    }
}
