//! The formulations' acceleration-level joint-limit rows: near its upper
//! limit and moving toward it, a joint's predicted acceleration stays under
//! the stopping bound `2 (q_u - q - dq T) / T^2` when the rows are on (and,
//! for the joint-space and prioritized formulations here, exceeds it when
//! they are off).
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_control::inner::feedback_linearization::ShortcutSettings;
use aphri_control::{Controller, ControllerConfig, FormulationConfig, JointLimitSettings};
use aphri_model::{Dynamics, RigidBodyDynamics};
use aphri_testkit::plant::{ee_sample, hover_state, model};
use nalgebra::{Vector3, Vector6};

/// The joint acceleration the controller's input produces at the state.
fn joint_acceleration(joint_limits: JointLimitSettings, kind: &str) -> (f64, f64) {
    let m = model();
    let mut dynamics = RigidBodyDynamics::new(m.clone());
    let mut state = hover_state(&m);
    let upper = m.limits().joint_upper[2];
    state.q.q_a[2] = upper - 0.05;
    state.nu[8] = 1.0;
    // Desired EE pose 10 cm off: the outer loop asks for a large acceleration.
    let mut desired = ee_sample(&mut dynamics, &hover_state(&m));
    desired.position += Vector3::new(0.1, 0.0, -0.1);
    let mut formulation: FormulationConfig = toml::from_str(&format!("kind = \"{kind}\"")).unwrap();
    match &mut formulation {
        FormulationConfig::JointSpace {
            joint_limits: j, ..
        }
        | FormulationConfig::TaskSpace {
            joint_limits: j, ..
        }
        | FormulationConfig::Prioritized {
            joint_limits: j, ..
        }
        | FormulationConfig::WeightedJointSpace {
            joint_limits: j, ..
        } => *j = joint_limits,
    }
    let config = ControllerConfig {
        formulation,
        shortcut: ShortcutSettings { enabled: false },
        ..ControllerConfig::default()
    };
    let mut controller = Controller::new(RigidBodyDynamics::new(m.clone()), &config).unwrap();
    let u = controller
        .step(&state, &Vector6::zeros(), &desired, 1e-3)
        .unwrap()
        .u
        .clone();
    let mut terms = dynamics.new_terms();
    dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
    let rhs = &terms.input_map * &u - &terms.coriolis - &terms.gravity;
    let qdd = terms.mass.clone().cholesky().unwrap().solve(&rhs);
    let t = 0.1;
    let bound = 2.0 * (upper - state.q.q_a[2] - state.nu[8] * t) / (t * t);
    (qdd[8], bound)
}

#[test]
fn rows_keep_a_joint_from_running_into_its_limit() {
    for kind in ["joint-space", "task-space", "prioritized"] {
        let on = JointLimitSettings {
            enabled: true,
            ..JointLimitSettings::default()
        };
        let (with_rows, bound) = joint_acceleration(on, kind);
        let (without, _) = joint_acceleration(JointLimitSettings::default(), kind);
        eprintln!("{kind}: qdd {with_rows:.3} with rows, {without:.3} without, bound {bound:.3}");
        assert!(
            with_rows <= bound + 1e-6,
            "{kind}: {with_rows} over {bound}"
        );
        if kind != "task-space" {
            // The case binds: without the rows the joint runs on.
            assert!(without > bound + 1.0, "{without} vs {bound}");
        }
    }
}
