//! Properties of the controller's kinematic parts at random states of the
//! bundled model: objective gradients against finite differences along the
//! configuration manifold, and the pseudoinverse identities for every weighting.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_control::inner::Prediction;
use aphri_control::motion::null_space::{NullSpace, NullSpaceSettings};
use aphri_control::motion::objectives::{Gains, Objective, ObjectiveConfig, ObjectiveContext};
use aphri_control::motion::redundancy::{Redundancy, RedundancySettings};
use aphri_control::motion::weighting::{WeightingConfig, WeightingContext};
use aphri_control::testing::{GradientMismatch, check_objective_gradient};
use aphri_model::{Configuration, Dynamics, RigidBodyDynamics, State};
use aphri_testkit::plant::model;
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

/// A null space holding only `config` (gradient scale 1, no damping).
fn only(config: &ObjectiveConfig, m: &aphri_model::Model) -> NullSpace {
    let settings = NullSpaceSettings {
        objectives: vec![config.clone().into()],
        damping: Gains::Scalar(0.0),
        gradient_scale: Some(1.0),
    };
    NullSpace::new(&settings, m.dims(), m.limits()).unwrap()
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
        // Active at some states only (see the next test for one that is
        // active by construction).
        ObjectiveConfig::RotorClearance {
            gain: 3.0,
            centres: vec![[0.3, 0.0, -0.3], [0.0, 0.3, -0.4], [0.2, -0.2, -0.5]],
            radius: 0.6,
        },
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// `grad H . e_i = d/dh H(integrate(q, h e_i))` for every velocity
    /// direction, through the public harness `check_objective_gradient`.
    #[test]
    fn objective_gradients_match_finite_differences(state in random_state()) {
        let m = model();
        let mut dynamics = RigidBodyDynamics::new(m.clone());
        for config in objectives() {
            let ns = only(&config, &m);
            let objective = &ns.objectives()[0];
            let report = check_objective_gradient(objective, &mut dynamics, &state, 1e-6)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            if let ObjectiveConfig::RotorClearance { .. } = config {
                // Moving the whole robot does not move the EE relative to its rotors.
                let g = &report.gradient;
                prop_assert!(g.rows(0, 6).norm() < 1e-9 * (1.0 + g.norm()));
            }
        }
    }

    /// The rotor-clearance penalty where it acts: a sphere placed around the
    /// EE's own position in the base frame (off centre), so that the
    /// gradient under test is not the zero of an inactive penalty.
    #[test]
    fn active_rotor_clearance_gradient_matches_finite_differences(
        state in random_state(),
        offset in proptest::array::uniform3(-0.1f64..0.1),
    ) {
        let m = model();
        let mut dynamics = RigidBodyDynamics::new(m.clone());
        let mut terms = dynamics.new_terms();
        dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
        let r = state.q.quat_b.to_rotation_matrix();
        let ee_in_base = r.inverse() * (terms.ee_position - state.q.p_b);
        let centre = ee_in_base + Vector3::from(offset);
        let config = ObjectiveConfig::RotorClearance {
            gain: 3.0,
            centres: vec![[centre.x, centre.y, centre.z], [5.0, 5.0, 5.0]],
            radius: 0.3,
        };
        let ns = only(&config, &m);
        let report = check_objective_gradient(&ns.objectives()[0], &mut dynamics, &state, 1e-6)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(report.value > 0.0, "the penalty is inactive");
        prop_assert!(report.gradient.rows(6, 3).norm() > 0.0, "the arm feels no gradient");
    }

    /// Near the pitch singularity (`|theta| -> pi/2`, where the Euler-rate
    /// rows divide by `cos(theta)`): the tilt gradient still matches finite
    /// differences at `|theta| = pi/2 - 1e-3`, and inside the clamp
    /// (`cos(theta) < 1e-6`) it stays finite and its pitch part is exact.
    #[test]
    fn base_tilt_gradient_near_and_at_the_pitch_singularity(
        roll in -0.5f64..0.5,
        yaw in -3.0f64..3.0,
        sign in prop_oneof![Just(-1.0f64), Just(1.0f64)],
    ) {
        let m = model();
        let mut dynamics = RigidBodyDynamics::new(m.clone());
        let config = ObjectiveConfig::BaseTilt { gain_roll: 1.5, gain_pitch: 0.7, range: [-0.4, 0.6] };
        let ns = only(&config, &m);
        let objective = &ns.objectives()[0];
        let at = |pitch: f64| {
            let mut q = Configuration::home(&m);
            q.quat_b = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
            State { q, nu: DVector::zeros(9) }
        };
        let near = at(sign * (std::f64::consts::FRAC_PI_2 - 1e-3));
        check_objective_gradient(objective, &mut dynamics, &near, 1e-4)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let clamped = at(sign * (std::f64::consts::FRAC_PI_2 - 1e-8));
        match check_objective_gradient(objective, &mut dynamics, &clamped, 1e-4) {
            Ok(_) | Err(GradientMismatch::Gradient { .. }) => {}
            Err(e) => return Err(TestCaseError::fail(e.to_string())),
        }
        let mut terms = dynamics.new_terms();
        dynamics.terms(&clamped.q, &clamped.nu, &mut terms).unwrap();
        let w_h = nalgebra::Vector6::zeros();
        let ctx = ObjectiveContext { q: &clamped.q, nu: &clamped.nu, terms: &terms, limits: m.limits(), w_h: &w_h, dt: 1e-3 };
        let mut grad = DVector::zeros(9);
        objective.add_gradient(&ctx, 1.0, &mut grad);
        prop_assert!(grad.iter().all(|g| g.is_finite()));
        // theta_dot = cos(phi) w_y - sin(phi) w_z has no 1/cos(theta):
        // along the body axis (0, cos phi, -sin phi) the pitch rate is 1 and
        // the roll rate 0, so the gradient there is exactly k_2 dH/dtheta.
        // At gimbal lock the extracted roll is not the commanded one.
        let (roll, pitch) = aphri_control::motion::objectives::roll_pitch(clamped.q.quat_b.to_rotation_matrix().matrix());
        let (_, dp) = aphri_control::motion::objectives::mid_range(pitch, -0.4, 0.6);
        let axis = Vector3::new(0.0, roll.cos(), -roll.sin());
        let along = Vector3::new(grad[3], grad[4], grad[5]).dot(&axis);
        prop_assert!((along - 0.7 * dp).abs() < 1e-9 * (1.0 + dp.abs()), "{along} vs {}", 0.7 * dp);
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
            let settings = RedundancySettings { weighting: weighting.into(), ..Default::default() };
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
