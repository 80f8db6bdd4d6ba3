//! The plant's actuator model, joint stops and mismatch.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_model::Model;
use aphri_sim::joint_stops::{ArmSettings, stop_torque};
use aphri_sim::mismatch::{LinkMismatch, MismatchSettings};
use aphri_sim::{Integrator, Plant, PlantSettings, PlantState, Rk4, SimError};
use aphri_testkit::plant::{hover_state, model};
use nalgebra::{DVector, Vector6};

fn state(m: &Model) -> PlantState {
    PlantState {
        rigid: hover_state(m),
        rotor_speed: DVector::zeros(m.n_p()),
    }
}

#[test]
fn stops_push_out_and_never_pull_in() {
    let s = ArmSettings::default();
    // Inside: nothing.
    assert_eq!(stop_torque(&s, -1.0, 1.0, 0.5, 3.0), 0.0);
    // Past the upper stop, at rest: a restoring spring.
    assert!((stop_torque(&s, -1.0, 1.0, 1.01, 0.0) + 10.0).abs() < 1e-12);
    // Past it and leaving fast: the damper would pull back in; clipped to zero.
    assert_eq!(stop_torque(&s, -1.0, 1.0, 1.001, -5.0), 0.0);
    // Moving deeper: spring and damper together.
    assert!((stop_torque(&s, -1.0, 1.0, 1.001, 5.0) + 26.0).abs() < 1e-9);
    // Past the lower stop, moving further in: spring and damper push out.
    assert!((stop_torque(&s, -1.0, 1.0, -1.01, -1.0) - 15.0).abs() < 1e-12);
}

#[test]
fn a_joint_driven_into_its_stop_rests_at_the_torque_over_the_stiffness() {
    let m = model();
    let mut settings = PlantSettings::default();
    settings.rotors.speed_limits = false;
    let mut plant = Plant::new(&m, &settings).unwrap();
    // Drive the last joint up with 2 N m against its upper stop.
    let mut x = state(&m);
    let upper = m.limits().joint_upper[2];
    x.rigid.q.q_a[2] = upper - 0.05;
    let mut rk = Rk4::new(&x);
    let mut u = DVector::zeros(9);
    u[8] = 2.0;
    plant.command(&u);
    let mut deepest: f64 = 0.0;
    for _ in 0..4000 {
        rk.step(&mut plant, &mut x, 5e-4).unwrap();
        deepest = deepest.max(x.rigid.q.q_a[2] - upper);
    }
    // The base falls freely (no thrust), which does not load the joint.
    let pen = x.rigid.q.q_a[2] - upper;
    assert!(pen > 0.0, "in the stop");
    assert!((pen - 2.0 / 1000.0).abs() < 2e-4, "penetration {pen} rad");
    assert!(deepest < 0.05, "overshoot {deepest} rad");
}

#[test]
fn rotor_lag_is_first_order_with_separate_time_constants() {
    let m = model();
    let p = *m.rotor_params();
    let mut settings = PlantSettings::default();
    settings.rotors.lag = true;
    let mut plant = Plant::new(&m, &settings).unwrap();
    let mut x = state(&m);
    let w0 = 50.0;
    x.rotor_speed.fill(w0);
    // Rotor 1 up to 80 rev/s, rotor 2 down to 30 rev/s, the rest held.
    let mut u = DVector::from_element(9, p.thrust_coefficient * w0 * w0);
    u[0] = p.thrust_coefficient * 80.0 * 80.0;
    u[1] = p.thrust_coefficient * 30.0 * 30.0;
    u.rows_mut(6, 3).fill(0.0);
    plant.command(&u);
    let mut rk = Rk4::new(&x);
    let h = 1e-4;
    let t = p.time_constant_up;
    for _ in 0..(t / h).round() as usize {
        rk.step(&mut plant, &mut x, h).unwrap();
    }
    let expected_up = 80.0 - 30.0 * (-1.0f64).exp();
    assert!(
        (x.rotor_speed[0] - expected_up).abs() < 1e-6,
        "{}",
        x.rotor_speed[0]
    );
    // Rotor 2 after one up time constant, with the slower down constant.
    let expected_down = 30.0 + 20.0 * (-t / p.time_constant_down).exp();
    assert!(
        (x.rotor_speed[1] - expected_down).abs() < 1e-6,
        "{}",
        x.rotor_speed[1]
    );
    assert!((x.rotor_speed[2] - w0).abs() < 1e-12);
    // Thrust from the actual speed.
    let mut applied = DVector::zeros(9);
    plant.applied(&x, &mut applied);
    let f = p.thrust_coefficient * x.rotor_speed[0].powi(2);
    assert!((applied[0] - f).abs() < 1e-12);
}

#[test]
fn ideal_actuators_apply_the_controllers_bounds_exactly() {
    let m = model();
    let mut settings = PlantSettings::default();
    settings.mismatch.thrust_coefficient_scale = 1.05;
    let mut plant = Plant::new(&m, &settings).unwrap();
    let lim = m.limits();
    let mut u = DVector::from_element(9, 5.0);
    u[0] = lim.input_upper[0] + 3.0;
    u[1] = lim.input_lower[1] - 1.0;
    u[6] = 100.0;
    plant.command(&u);
    let mut applied = DVector::zeros(9);
    plant.applied(&state(&m), &mut applied);
    assert_eq!(applied[0], 1.05 * lim.input_upper[0]);
    assert_eq!(applied[1], 1.05 * lim.input_lower[1]);
    assert_eq!(applied[2], 1.05 * 5.0);
    assert_eq!(applied[6], lim.input_upper[6]);
}

#[test]
fn mismatch_changes_the_plant_not_the_nominal_model() {
    let m = model();
    let mut mismatch = MismatchSettings {
        mass_scale: 1.1,
        links: vec![LinkMismatch {
            name: m.bodies()[2].link.clone(),
            mass_scale: 1.0,
            inertia_scale: 1.2,
            com_shift: [0.003, 0.0, -0.002],
        }],
        ..MismatchSettings::default()
    };
    mismatch.payload.mass = 0.2;
    let settings = PlantSettings {
        mismatch,
        ..PlantSettings::default()
    };
    let plant = Plant::new(&m, &settings).unwrap();
    let pm = plant.model();
    assert!((pm.total_mass() - (1.1 * m.total_mass() + 0.2)).abs() < 1e-12);
    let shifted = pm.bodies()[2].inertia.com() - m.bodies()[2].inertia.com();
    assert!((shifted - nalgebra::Vector3::new(0.003, 0.0, -0.002)).norm() < 1e-12);
    assert_eq!(m.total_mass(), model().total_mass(), "nominal unchanged");
    // The accelerations differ: the plant is not the controller's model.
    let mut a = DVector::zeros(9);
    let mut b = DVector::zeros(9);
    let mut r = DVector::zeros(6);
    let mut nominal = Plant::new(&m, &PlantSettings::default()).unwrap();
    let mut perturbed = Plant::new(&m, &settings).unwrap();
    let u = DVector::from_element(9, 4.0);
    nominal.command(&u);
    perturbed.command(&u);
    nominal.set_human_wrench(&Vector6::zeros());
    nominal.derivative(&state(&m), &mut a, &mut r).unwrap();
    perturbed.derivative(&state(&m), &mut b, &mut r).unwrap();
    assert!((a - b).amax() > 1e-3);
}

#[test]
fn mismatch_on_a_link_that_is_not_a_body_is_an_error() {
    let m = model();
    let mut settings = PlantSettings::default();
    settings.mismatch.links.push(LinkMismatch {
        name: "rotor_1".into(),
        mass_scale: 1.1,
        inertia_scale: 1.0,
        com_shift: [0.0; 3],
    });
    let err = Plant::new(&m, &settings).unwrap_err();
    match &err {
        SimError::Scenario { key, reason, .. } => {
            assert_eq!(key, "plant.mismatch.links[0].name");
            assert!(
                reason.contains("rotor_1") && reason.contains("base_link"),
                "{reason}"
            );
        }
        other => panic!("{other}"),
    }
}
