//! The plant's forward dynamics and integrators against independent routes.
#![allow(clippy::unwrap_used, missing_docs)]

use std::sync::Arc;

use aphri_model::{Configuration, Data, Dynamics, Model, RigidBodyDynamics, State, kinetic_energy};
use aphri_sim::{
    Integrator, Plant, PlantSettings, PlantState, Rk4, SemiImplicitEuler,
    integrator::inverse_right_jacobian,
};
use aphri_testkit::plant::{hover_state, model};
use nalgebra::{DVector, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;

/// Ideal actuators without any limit: the plant applies `u` exactly.
fn unlimited() -> PlantSettings {
    let mut s = PlantSettings::default();
    s.rotors.speed_limits = false;
    s.arm.torque_limits = false;
    s.arm.joint_stops = false;
    s
}

fn plant_state(model: &Model, rigid: State) -> PlantState {
    PlantState {
        rigid,
        rotor_speed: DVector::zeros(model.n_p()),
    }
}

fn random_state(model: &Model, v: &[f64]) -> State {
    let mut s = hover_state(model);
    s.q.p_b += Vector3::new(v[0], v[1], v[2]);
    s.q.quat_b = UnitQuaternion::from_euler_angles(v[3], v[4], v[5]);
    for k in 0..model.n_a() {
        s.q.q_a[k] += v[6 + k];
    }
    for k in 0..model.nv() {
        s.nu[k] = v[9 + k];
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// ABA with the plant's own rotor forces and the wrench at the EE equals
    /// `M^-1 (G u - c - g + J^T w_h)` from the controller's CRBA/RNEA/G/J route.
    #[test]
    fn plant_acceleration_matches_the_controller_model(
        v in prop::collection::vec(-1.0f64..1.0, 18),
        u in prop::collection::vec(0.0f64..20.0, 9),
        w in prop::collection::vec(-15.0f64..15.0, 6),
    ) {
        let m = model();
        let state = random_state(&m, &v);
        let mut u = DVector::from_vec(u);
        for k in 6..9 { u[k] -= 10.0; }
        let w_h = Vector6::from_column_slice(&w);
        let mut plant = Plant::new(&m, &unlimited()).unwrap();
        plant.command(&u);
        plant.set_human_wrench(&w_h);
        let x = plant_state(&m, state.clone());
        let mut acc = DVector::zeros(m.nv());
        let mut rotor = DVector::zeros(m.n_p());
        plant.derivative(&x, &mut acc, &mut rotor).unwrap();

        let mut dynamics = RigidBodyDynamics::new(m.clone());
        let mut terms = dynamics.new_terms();
        dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
        let rhs = &terms.input_map * &u - &terms.coriolis - &terms.gravity
            + terms.jacobian.transpose() * w_h;
        let expected = terms.mass.clone().cholesky().unwrap().solve(&rhs);
        let err = (&acc - &expected).amax();
        prop_assert!(err < 1e-10 * (1.0 + expected.amax()), "difference {err:e}");
    }
}

#[test]
fn inverse_right_jacobian_inverts_the_exponential_map_derivative() {
    // d/dt (R0 exp(xi)) = R0 exp(xi) [w]x with xi' = Jr^-1(xi) w: check by
    // finite differences of exp along xi'.
    for (xi, w) in [
        (Vector3::new(0.3, -0.5, 0.8), Vector3::new(1.0, 2.0, -0.5)),
        (
            Vector3::new(1e-5, 2e-5, -1e-5),
            Vector3::new(-0.3, 0.1, 0.7),
        ),
        (Vector3::new(2.0, 0.5, -1.0), Vector3::new(0.2, -1.0, 0.4)),
    ] {
        let dxi = inverse_right_jacobian(&xi, &w);
        let h = 1e-6;
        let r0 = UnitQuaternion::from_scaled_axis(xi - dxi * h);
        let r1 = UnitQuaternion::from_scaled_axis(xi + dxi * h);
        let w_fd = (r0.inverse() * r1).scaled_axis() / (2.0 * h);
        assert!((w_fd - w).norm() < 1e-8, "xi {xi:?}: {w_fd:?} vs {w:?}");
    }
}

/// A smooth run: constant thrusts a little off hover, joint torques, an
/// initial spin; no stops or limits.
fn smooth_run<I: Integrator>(mut integrator: I, h: f64, t_end: f64) -> State {
    let m = model();
    let mut plant = Plant::new(&m, &unlimited()).unwrap();
    let mut u = DVector::from_element(9, m.total_mass() * 9.81 / 6.0 / 0.95);
    u[0] *= 1.05;
    u[3] *= 0.97;
    u[6] = 0.2;
    u[7] = -0.5;
    u[8] = 0.3;
    plant.command(&u);
    plant.set_human_wrench(&Vector6::new(1.0, -0.5, 0.3, 0.0, 0.05, 0.0));
    let mut rigid = hover_state(&m);
    rigid.nu[3] = 0.8;
    rigid.nu[4] = -0.6;
    rigid.nu[5] = 1.2;
    rigid.nu[7] = 0.5;
    let mut x = plant_state(&m, rigid);
    let n = (t_end / h).round() as usize;
    for _ in 0..n {
        integrator.step(&mut plant, &mut x, h).unwrap();
    }
    x.rigid
}

fn distance(a: &State, b: &State) -> f64 {
    let dq = a.q.difference(&b.q).unwrap();
    dq.norm() + (&a.nu - &b.nu).norm()
}

fn errors<I: Integrator>(make: impl Fn(&PlantState) -> I) -> Vec<f64> {
    let m = model();
    let template = plant_state(&m, hover_state(&m));
    let t_end = 0.4;
    let reference = smooth_run(make(&template), 0.4 / 2048.0, t_end);
    [0.4 / 32.0, 0.4 / 64.0, 0.4 / 128.0]
        .iter()
        .map(|&h| distance(&smooth_run(make(&template), h, t_end), &reference))
        .collect()
}

#[test]
fn rk4_converges_at_fourth_order_on_the_manifold() {
    let e = errors(Rk4::new);
    let ratios = [e[0] / e[1], e[1] / e[2]];
    eprintln!("RK4 errors {e:?}, ratios {ratios:?}");
    for r in ratios {
        assert!((13.0..19.0).contains(&r), "ratio {r} (errors {e:?})");
    }
}

#[test]
fn semi_implicit_euler_converges_at_first_order() {
    let e = errors(SemiImplicitEuler::new);
    let ratios = [e[0] / e[1], e[1] / e[2]];
    eprintln!("semi-implicit Euler errors {e:?}, ratios {ratios:?}");
    for r in ratios {
        assert!((1.7..2.3).contains(&r), "ratio {r} (errors {e:?})");
    }
}

/// Kinetic plus potential energy.
fn energy(m: &Arc<Model>, s: &State) -> f64 {
    let mut data = Data::new(m);
    let ke = kinetic_energy(m, &mut data, &s.q, &s.nu).unwrap();
    aphri_model::forward_kinematics(m, &mut data, &s.q).unwrap();
    let mut pe = 0.0;
    for (i, body) in m.bodies().iter().enumerate() {
        let placement = data.body_placement(i);
        let com = placement.act_point(&body.inertia.com());
        pe += body.inertia.mass * 9.81 * com.z;
    }
    ke + pe
}

#[test]
fn energy_is_conserved_to_the_integrators_order_under_gravity_alone() {
    let m = model();
    let run = |h: f64| {
        let mut plant = Plant::new(&m, &unlimited()).unwrap();
        plant.command(&DVector::zeros(9));
        let mut rigid = hover_state(&m);
        rigid.nu[3] = 1.5;
        rigid.nu[5] = -0.7;
        rigid.nu[6] = 2.0;
        rigid.nu[8] = -1.0;
        let e0 = energy(&m, &rigid);
        let mut x = plant_state(&m, rigid);
        let mut rk = Rk4::new(&x);
        let n = (0.5 / h).round() as usize;
        let mut drift: f64 = 0.0;
        for _ in 0..n {
            rk.step(&mut plant, &mut x, h).unwrap();
            drift = drift.max((energy(&m, &x.rigid) - e0).abs());
        }
        drift / e0.abs()
    };
    let (coarse, fine) = (run(1.0 / 500.0), run(1.0 / 1000.0));
    eprintln!("relative energy drift {coarse:e} at 2 ms, {fine:e} at 1 ms");
    assert!(fine < 1e-8, "drift {fine:e}");
    assert!(coarse / fine > 10.0, "drift ratio {}", coarse / fine);
}

#[test]
fn quaternion_stays_unit_without_renormalization() {
    let m = model();
    let mut plant = Plant::new(&m, &unlimited()).unwrap();
    plant.command(&DVector::zeros(9));
    let mut rigid = hover_state(&m);
    rigid.nu[3] = 3.0;
    rigid.nu[4] = -2.0;
    rigid.nu[5] = 5.0;
    let mut x = plant_state(&m, rigid);
    let mut rk = Rk4::new(&x);
    for _ in 0..20_000 {
        rk.step(&mut plant, &mut x, 5e-4).unwrap();
    }
    let norm = x.rigid.q.quat_b.as_ref().norm();
    assert!((norm - 1.0).abs() < 1e-12, "|q| - 1 = {:e}", norm - 1.0);
    let _ = Configuration::home(&m);
}
