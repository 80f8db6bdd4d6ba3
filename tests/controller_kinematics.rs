//! Properties of the controller's kinematic parts at random states of the
//! bundled model: objective gradients against finite differences along the
//! configuration manifold, and the pseudoinverse identities for every weighting.
#![allow(clippy::unwrap_used, missing_docs)]

mod controller_common;

use aphri::control::inner::Prediction;
use aphri::control::motion::objectives::{
    Gains, NullSpace, NullSpaceSettings, Objective, ObjectiveConfig, ObjectiveContext,
};
use aphri::control::motion::redundancy::{Redundancy, RedundancySettings};
use aphri::control::motion::weighting::{WeightingConfig, WeightingContext};
use aphri::model::{Configuration, Dynamics, RigidBodyDynamics, State};
use controller_common::model;
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;

fn random_state() -> impl Strategy<Value = State> {
    (
        proptest::array::uniform3(-1.0f64..1.0),
        proptest::array::uniform3(-0.6f64..0.6),
        proptest::array::uniform3(-1.0f64..1.0),
        proptest::collection::vec(-1.0f64..1.0, 9),
    )
        .prop_map(|(p, rot, qa, nu)| {
            let m = model();
            let lim = m.limits();
            let q_a = DVector::from_fn(3, |i, _| {
                let mid = 0.5 * (lim.joint_lower[i] + lim.joint_upper[i]);
                mid + 0.45 * qa[i] * (lim.joint_upper[i] - lim.joint_lower[i])
            });
            State {
                q: Configuration {
                    p_b: Vector3::from(p),
                    quat_b: UnitQuaternion::from_scaled_axis(Vector3::from(rot)),
                    q_a,
                },
                nu: DVector::from_vec(nu),
            }
        })
}

fn objectives() -> Vec<ObjectiveConfig> {
    vec![
        ObjectiveConfig::JointMidRange {
            gain: Gains::PerJoint(vec![1.0, 2.0, 0.5]),
        },
        ObjectiveConfig::BaseTilt {
            gain_roll: 1.5,
            gain_pitch: 0.7,
            range: [-0.4, 0.6],
        },
        // Centres near the EE's reach so that the penalty is active.
        ObjectiveConfig::RotorClearance {
            gain: 3.0,
            centres: vec![[0.3, 0.0, -0.3], [0.0, 0.3, -0.4], [0.2, -0.2, -0.5]],
            radius: 0.6,
        },
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// `grad H . e_i = d/dh H(integrate(q, h e_i))` for every velocity direction.
    #[test]
    fn objective_gradients_match_finite_differences(state in random_state()) {
        let m = model();
        let mut dynamics = RigidBodyDynamics::new(m.clone());
        let mut terms = dynamics.new_terms();
        for config in objectives() {
            let settings = NullSpaceSettings {
                objectives: vec![config.clone()],
                damping: Gains::Scalar(0.0),
                gradient_scale: Some(1.0),
            };
            let ns = NullSpace::new(&settings, m.dims(), m.limits()).unwrap();
            let objective = &ns.objectives()[0];
            dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
            let ctx = ObjectiveContext { q: &state.q, nu: &state.nu, terms: &terms, limits: m.limits() };
            let mut grad = DVector::zeros(9);
            let value = objective.add_gradient(&ctx, 1.0, &mut grad);
            prop_assert!((value - objective.value(&ctx)).abs() <= 1e-12 * (1.0 + value.abs()));
            let h = 1e-6;
            let mut fd = DVector::zeros(9);
            for i in 0..9 {
                let mut value = |sign: f64| {
                    let q = state.q.integrate(&DVector::from_fn(9, |k, _| if k == i { sign * h } else { 0.0 }), 1.0).unwrap();
                    let mut t = dynamics.new_terms();
                    dynamics.terms(&q, &state.nu, &mut t).unwrap();
                    objective.value(&ObjectiveContext { q: &q, nu: &state.nu, terms: &t, limits: m.limits() })
                };
                fd[i] = (value(1.0) - value(-1.0)) / (2.0 * h);
            }
            let err = (&grad - &fd).norm();
            prop_assert!(err < 1e-6 * (1.0 + fd.norm()), "{:?}: grad {} fd {}", config, grad, fd);
            if let ObjectiveConfig::RotorClearance { .. } = config {
                // Moving the whole robot does not move the EE relative to its rotors.
                prop_assert!(grad.rows(0, 6).norm() < 1e-9 * (1.0 + grad.norm()));
            }
        }
    }

    /// `J J_W^+ = I`, `J (I - J_W^+ J) = 0` and the task is met, for every weighting.
    #[test]
    fn pseudoinverse_identities_hold_at_random_states(
        state in random_state(),
        a_e in proptest::array::uniform6(-5.0f64..5.0),
        a_z in proptest::collection::vec(-3.0f64..3.0, 9),
    ) {
        let m = model();
        let mut dynamics = RigidBodyDynamics::new(m.clone());
        let mut terms = dynamics.new_terms();
        dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
        let mut prediction = Prediction::new(m.dims());
        prediction.update(&terms, &Vector6::zeros()).unwrap();
        let a_e = Vector6::from(a_e);
        let a_z = DVector::from_vec(a_z);
        for weighting in [
            WeightingConfig::Identity,
            WeightingConfig::Diagonal { base_translation: 20.0, base_rotation: 5.0, arm: 0.5 },
            WeightingConfig::Inertia,
        ] {
            let settings = RedundancySettings { weighting, ..Default::default() };
            let mut red = Redundancy::new(&settings, m.dims()).unwrap();
            let ctx = WeightingContext { terms: &terms, prediction: &prediction };
            let mut a_q = DVector::zeros(9);
            let report = red.resolve(&ctx, &a_e, &a_z, &mut a_q).unwrap();
            prop_assert!(!report.damped);
            let j = &terms.jacobian;
            let pinv = red.pseudoinverse().unwrap();
            prop_assert!((j * pinv - DMatrix::identity(6, 6)).norm() < 1e-9);
            prop_assert!((j * (DMatrix::identity(9, 9) - pinv * j)).norm() < 1e-9);
            let achieved = j * &a_q + terms.jdot_nu;
            prop_assert!((achieved - DVector::from_column_slice(a_e.as_slice())).norm() < 1e-9 * (1.0 + a_e.norm()));
        }
    }
}
