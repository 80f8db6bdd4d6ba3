//! The thrust-vectoring objective: its target tilts the base against the
//! push and widens the rotors' margin, moves no faster than its rate, holds
//! the yaw, and its gradient is that of its value.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_control::motion::objectives::{
    Objective, ObjectiveContext, ThrustVectoring, ThrustVectoringSettings,
};
use aphri_control::testing::check_objective_gradient;
use aphri_model::{Dynamics, RigidBodyDynamics, State, Terms};
use aphri_testkit::plant::{hover_state, model};
use aphri_testkit::{CountingAllocator, allocations_in};
use nalgebra::{UnitQuaternion, Vector6};
use proptest::prelude::*;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn settings() -> ThrustVectoringSettings {
    ThrustVectoringSettings {
        gain: 300.0,
        yaw_gain: 20.0,
        max_tilt: 0.35,
        max_rate: 2.0,
        candidates: 15,
        min_margin: 0.25,
    }
}

fn terms_at(dynamics: &mut RigidBodyDynamics, state: &State) -> Terms {
    let mut terms = dynamics.new_terms();
    dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
    terms
}

/// Updates `objective` `steps` times at `state` under the wrench `w_h`.
fn settle(objective: &mut ThrustVectoring, state: &State, w_h: &Vector6<f64>, steps: usize) {
    let m = model();
    let mut dynamics = RigidBodyDynamics::new(m.clone());
    let terms = terms_at(&mut dynamics, state);
    let ctx = ObjectiveContext {
        q: &state.q,
        nu: &state.nu,
        terms: &terms,
        limits: m.limits(),
        w_h,
        dt: 1e-3,
    };
    for _ in 0..steps {
        objective.update(&ctx);
    }
}

#[test]
fn a_push_along_x_tilts_the_target_against_it_and_widens_the_margin() {
    let m = model();
    let state = hover_state(&m);
    let mut level = ThrustVectoring::new(settings(), m.dims());
    let push = Vector6::new(10.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    settle(&mut level, &state, &push, 1000);
    let [roll, pitch] = level.target();
    // z_b toward -x: a negative pitch, no roll to speak of.
    assert!(pitch < -0.1, "pitch {pitch}");
    assert!(roll.abs() < 0.02, "roll {roll}");
    // At 10 N the level base is past its onset (negative margin); the
    // chosen tilt is inside the bounds.
    assert!(level.margin() > 0.0, "margin {}", level.margin());
}

#[test]
fn the_target_moves_no_faster_than_its_rate() {
    let m = model();
    let state = hover_state(&m);
    let mut o = ThrustVectoring::new(settings(), m.dims());
    let push = Vector6::new(12.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut last = o.target();
    for _ in 0..50 {
        settle(&mut o, &state, &push, 1);
        let t = o.target();
        let step = ((t[0] - last[0]).powi(2) + (t[1] - last[1]).powi(2)).sqrt();
        assert!(step <= 2.0 * 1e-3 + 1e-15, "step {step}");
        last = t;
    }
    assert!(last[1] < -0.09, "moving: pitch {}", last[1]);
}

#[test]
fn update_allocates_nothing() {
    let m = model();
    let state = hover_state(&m);
    let mut dynamics = RigidBodyDynamics::new(m.clone());
    let terms = terms_at(&mut dynamics, &state);
    let push = Vector6::new(8.0, 1.0, 0.0, 0.0, 0.0, 0.0);
    let ctx = ObjectiveContext {
        q: &state.q,
        nu: &state.nu,
        terms: &terms,
        limits: m.limits(),
        w_h: &push,
        dt: 1e-3,
    };
    let mut o = ThrustVectoring::new(settings(), m.dims());
    o.update(&ctx);
    let n = allocations_in(|| {
        for _ in 0..100 {
            o.update(&ctx);
        }
    });
    assert_eq!(n, 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// After updates under a push (target and held yaw set), the gradient
    /// matches central differences of the value at random attitudes.
    #[test]
    fn gradient_matches_finite_differences(
        roll in -0.4f64..0.4, pitch in -0.4f64..0.4, yaw in -1.0f64..1.0,
        fx in -15.0f64..15.0, fy in -15.0f64..15.0,
    ) {
        let m = model();
        let start = hover_state(&m);
        let mut o = ThrustVectoring::new(settings(), m.dims());
        settle(&mut o, &start, &Vector6::new(fx, fy, 0.0, 0.0, 0.0, 0.0), 200);
        let mut state = start.clone();
        state.q.quat_b = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let mut dynamics = RigidBodyDynamics::new(m.clone());
        check_objective_gradient(&o, &mut dynamics, &state, 1e-5)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
    }
}
