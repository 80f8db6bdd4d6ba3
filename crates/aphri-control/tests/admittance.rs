//! Admittance filter (eqs. 17-18 with the sign fixed): analytic step responses,
//! steady state along the push, exact tracking of the desired trajectory with
//! no wrench, SO(3) over long runs, passivity, feedforward consistency,
//! validation.
#![allow(clippy::unwrap_used)]

mod common;

use aphri_control::interaction::admittance::{
    Admittance, AdmittanceSettings, Matrix6Config, Spring, StepError,
};
use aphri_control::so3;
use aphri_control::{ConfigError, TrajectorySample};
use common::Lcg;
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use proptest::prelude::*;

fn settings(mass: [f64; 6], damping: [f64; 6], k_rot: [f64; 3]) -> AdmittanceSettings {
    AdmittanceSettings {
        mass: Matrix6Config::diagonal(mass),
        damping: Matrix6Config::diagonal(damping),
        stiffness_rot: k_rot,
        wrench_input: true,
    }
}

/// Step response of m x'' + c x' + k x = f from rest.
fn analytic_step(m: f64, c: f64, k: f64, f: f64, t: f64) -> f64 {
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let xs = f / k;
    if (zeta - 1.0).abs() < 1e-12 {
        xs * (1.0 - (-wn * t).exp() * (1.0 + wn * t))
    } else if zeta < 1.0 {
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        xs * (1.0
            - (-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
    } else {
        let s = (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-wn * (zeta - s), -wn * (zeta + s));
        xs * (1.0 + (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r1 - r2))
    }
}

/// Largest deviation from the analytic step response along `axis` (0..6),
/// relative to the steady state, over `t_end` seconds.
fn step_response_error(zeta: f64, axis: usize, dt: f64, t_end: f64) -> f64 {
    let (m, k, f): (f64, f64, f64) = if axis < 3 {
        (2.0, 50.0, 3.0)
    } else {
        (0.05, 1.5, 0.2)
    };
    let c = 2.0 * zeta * (k * m).sqrt();
    let mut mass = [1.0; 6];
    let mut damping = [1.0; 6];
    mass[axis] = m;
    damping[axis] = c;
    let mut k_rot = [1.0; 3];
    if axis >= 3 {
        k_rot[axis - 3] = k;
    }
    let mut filter = Admittance::new(&settings(mass, damping, k_rot)).unwrap();
    let desired = TrajectorySample::at_rest(Vector3::new(0.3, -0.2, 1.5), Rotation3::identity());
    filter.reset(&desired);
    let spring = Spring::isotropic(k, desired.position);
    let mut wrench = Vector6::zeros();
    wrench[axis] = f;
    let steps = (t_end / dt).round() as usize;
    let mut worst: f64 = 0.0;
    for i in 1..=steps {
        let r = filter.step(&desired, &wrench, &spring, dt).unwrap();
        let x = if axis < 3 {
            (r.position - desired.position)[axis]
        } else {
            so3::log(&(r.rotation * desired.rotation.inverse()))[axis - 3]
        };
        let exact = analytic_step(m, c, k, f, i as f64 * dt);
        worst = worst.max((x - exact).abs() / (f / k));
    }
    worst
}

#[test]
fn step_response_matches_the_analytic_solution_on_every_axis() {
    for zeta in [0.2, 1.0, 2.5] {
        for axis in 0..6 {
            let err = step_response_error(zeta, axis, 1e-3, 4.0);
            assert!(
                err < 2e-5,
                "zeta {zeta} axis {axis}: relative error {err:e}"
            );
        }
    }
}

#[test]
fn integrator_is_second_order() {
    for axis in [0, 4] {
        let coarse = step_response_error(0.2, axis, 4e-3, 3.0);
        let fine = step_response_error(0.2, axis, 2e-3, 3.0);
        let ratio = coarse / fine;
        assert!((3.6..4.4).contains(&ratio), "axis {axis}: ratio {ratio}");
    }
}

#[test]
fn a_push_moves_the_reference_along_the_push() {
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let desired = TrajectorySample::at_rest(
        Vector3::new(1.0, 2.0, 3.0),
        so3::exp(&Vector3::new(0.3, -0.4, 0.2)),
    );
    filter.reset(&desired);
    let force = Vector3::new(3.0, -1.0, 2.0);
    let torque = Vector3::new(-0.2, 0.1, 0.3);
    let wrench = Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z);
    let k = 25.0;
    let spring = Spring::isotropic(k, desired.position);
    for _ in 0..4000 {
        filter.step(&desired, &wrench, &spring, 1e-2).unwrap();
    }
    let r = filter.reference();
    let moved = r.position - desired.position;
    assert!((moved - force / k).norm() < 1e-9, "{moved:?}");
    assert!(moved.dot(&force) > 0.0);
    // Default rotational stiffness 1 N m/rad: the reference turns about the torque.
    let turned = so3::log(&(r.rotation * desired.rotation.inverse()));
    assert!((turned - torque).norm() < 1e-9, "{turned:?}");
}

#[test]
fn a_torque_beyond_k_pi_turns_the_reference_continuously() {
    // The restoring torque of the log-map spring is at most k pi (eq. 18's
    // sine spring: at most k, at pi/2); a larger torque has no equilibrium.
    let s = settings([1.0; 6], [1.0, 1.0, 1.0, 0.5, 0.5, 0.5], [1.0; 3]);
    let mut filter = Admittance::new(&s).unwrap();
    let desired = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    filter.reset(&desired);
    let spring = Spring::isotropic(10.0, Vector3::zeros());
    let wrench = Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 3.5);
    let mut min_rate = f64::INFINITY;
    for i in 0..40_000 {
        filter.step(&desired, &wrench, &spring, 1e-3).unwrap();
        if i > 20_000 {
            min_rate = min_rate.min(filter.state().angular_velocity.z);
        }
    }
    // Spinning about +z (the torque), never stopping; the angle wraps at pi.
    assert!(min_rate > 0.5, "{min_rate}");
    assert!(filter.state().rotation_error().norm() <= std::f64::consts::PI + 1e-12);
    assert!(so3::orthonormality_error(&filter.state().rotation) < 1e-13);
}

#[test]
fn steady_state_with_a_full_stiffness_matrix_is_k_inverse_f() {
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let desired = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    filter.reset(&desired);
    let a = Matrix3::new(3.0, 1.0, 0.0, 0.5, 4.0, 1.0, 0.0, -1.0, 2.0);
    let k = a * a.transpose() + Matrix3::identity() * 5.0;
    let anchor = Vector3::new(0.1, 0.2, -0.3);
    let force = Vector3::new(2.0, -4.0, 1.0);
    let wrench = Vector6::new(force.x, force.y, force.z, 0.0, 0.0, 0.0);
    let spring = Spring::new(k, anchor);
    for _ in 0..6000 {
        filter.step(&desired, &wrench, &spring, 1e-2).unwrap();
    }
    let expected = anchor + k.try_inverse().unwrap() * force;
    assert!((filter.reference().position - expected).norm() < 1e-9);
}

/// A desired trajectory with consistent pose, twist and acceleration: a helix
/// for the position, a rotation about a turning axis for the orientation.
fn moving_desired(t: f64) -> TrajectorySample {
    let position = Vector3::new(0.5 * (1.3 * t).cos(), 0.5 * (1.3 * t).sin(), 1.0 + 0.2 * t);
    let linear_velocity = Vector3::new(-0.65 * (1.3 * t).sin(), 0.65 * (1.3 * t).cos(), 0.2);
    let linear_acceleration = Vector3::new(-0.845 * (1.3 * t).cos(), -0.845 * (1.3 * t).sin(), 0.0);
    // R_d(t) = exp(a t z) exp(b t x): w = a z + b exp(a t z) x (world frame).
    let (a, b) = (0.7, 1.1);
    let rz = so3::exp(&(Vector3::z() * (a * t)));
    let rotation = rz * so3::exp(&(Vector3::x() * (b * t)));
    let x_rot = rz * Vector3::x();
    let angular_velocity = Vector3::z() * a + x_rot * b;
    let angular_acceleration = (Vector3::z() * a).cross(&x_rot) * b;
    TrajectorySample {
        position,
        rotation,
        linear_velocity,
        angular_velocity,
        linear_acceleration,
        angular_acceleration,
    }
}

#[test]
fn no_wrench_and_no_error_stays_exactly_on_a_moving_desired_trajectory() {
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let dt = 1e-3;
    filter.reset(&moving_desired(0.0));
    for i in 1..=20_000 {
        let desired = moving_desired(i as f64 * dt);
        let spring = Spring::isotropic(7.0, desired.position);
        let r = filter
            .step(&desired, &Vector6::zeros(), &spring, dt)
            .unwrap();
        assert_eq!(*r, desired, "step {i}");
    }
}

#[test]
fn error_dynamics_are_driven_only_by_the_wrench() {
    let s = AdmittanceSettings::default();
    let (mut still, mut moving) = (Admittance::new(&s).unwrap(), Admittance::new(&s).unwrap());
    let rest = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    still.reset(&rest);
    moving.reset(&moving_desired(0.0));
    let mut rng = Lcg(7);
    let dt = 2e-3;
    for i in 1..=5000 {
        let wrench = Vector6::new(
            4.0 * rng.uniform(),
            4.0 * rng.uniform(),
            4.0 * rng.uniform(),
            0.5 * rng.uniform(),
            0.5 * rng.uniform(),
            0.5 * rng.uniform(),
        );
        let desired = moving_desired(i as f64 * dt);
        still
            .step(&rest, &wrench, &Spring::isotropic(12.0, rest.position), dt)
            .unwrap();
        moving
            .step(
                &desired,
                &wrench,
                &Spring::isotropic(12.0, desired.position),
                dt,
            )
            .unwrap();
        assert_eq!(still.state(), moving.state(), "step {i}");
    }
    // And the error is the reference minus the desired sample.
    let desired = moving_desired(5000.0 * dt);
    let r = moving.reference();
    let e = moving.state();
    assert!((r.position - desired.position - e.position).norm() < 1e-12);
    assert!(
        (r.rotation * desired.rotation.inverse())
            .matrix()
            .relative_eq(e.rotation.matrix(), 1e-12, 1e-12)
    );
}

/// Random torques about changing axes for `steps` steps of a filter with a
/// light rotational inertia, on a moving desired orientation; returns the
/// largest orthonormality error met and the total angle travelled.
fn long_rotation_run(steps: u32) -> (f64, f64) {
    let s = settings(
        [2.0, 2.0, 2.0, 0.01, 0.02, 0.015],
        [4.0, 4.0, 4.0, 0.02, 0.03, 0.01],
        [0.0, 0.2, 0.05],
    );
    let mut filter = Admittance::new(&s).unwrap();
    filter.reset(&moving_desired(0.0));
    let mut rng = Lcg(42);
    let dt = 1e-3;
    let mut torque = Vector3::zeros();
    let mut worst: f64 = 0.0;
    let mut turned = 0.0;
    for i in 1..=steps {
        if i % 100 == 0 {
            torque = rng.vector() * 0.3;
        }
        let desired = moving_desired(f64::from(i) * dt);
        let wrench = Vector6::new(0.0, 0.0, 0.0, torque.x, torque.y, torque.z);
        filter
            .step(
                &desired,
                &wrench,
                &Spring::isotropic(5.0, desired.position),
                dt,
            )
            .unwrap();
        if i % 1000 == 0 {
            worst = worst
                .max(so3::orthonormality_error(&filter.state().rotation))
                .max(so3::orthonormality_error(&filter.reference().rotation));
            assert!(filter.state().rotation.matrix().determinant() > 0.0);
        }
        turned += filter.state().angular_velocity.norm() * dt;
    }
    (worst, turned)
}

#[test]
fn rotation_stays_on_so3_over_a_long_random_torque_run() {
    let (worst, turned) = long_rotation_run(200_000);
    assert!(worst < 1e-12, "orthonormality error {worst:e}");
    // The error rotation really travelled (many full turns), so the check is not vacuous.
    assert!(turned > 100.0, "turned {turned}");
}

/// The same over 10^6 steps (about 90 s in a debug build):
/// `cargo test --release -p aphri-control --test admittance -- --ignored`.
#[test]
#[ignore = "long: run in release with --ignored"]
fn rotation_stays_on_so3_over_a_million_steps() {
    let (worst, turned) = long_rotation_run(1_000_000);
    assert!(worst < 1e-12, "orthonormality error {worst:e}");
    assert!(turned > 1000.0, "turned {turned}");
}

fn random_translation_start(rng: &mut Lcg) -> TrajectorySample {
    let mut r = TrajectorySample::at_rest(rng.vector(), Rotation3::identity());
    r.linear_velocity = rng.vector() * 2.0;
    r
}

#[test]
fn energy_never_grows_without_input_for_a_constant_spring() {
    let mut rng = Lcg(3);
    let full_k = {
        let a = Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, -1.0, 0.5, 0.0, 2.0);
        a * a.transpose() * 20.0
    };
    for (case, dt) in [(0, 1e-3), (1, 0.05), (2, 0.5)] {
        // Translation: exact discrete energy balance, so non-increasing to rounding.
        let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
        let desired = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
        filter
            .reset_at(&desired, &random_translation_start(&mut rng))
            .unwrap();
        let spring = Spring::new(full_k, Vector3::new(0.2, 0.0, -0.1));
        let mut e = filter.energy(&spring);
        let e0 = e;
        for _ in 0..2000 {
            filter
                .step(&desired, &Vector6::zeros(), &spring, dt)
                .unwrap();
            let next = filter.energy(&spring);
            assert!(next <= e + 1e-12 * e0, "case {case}: {e} -> {next}");
            e = next;
        }
        assert!(e < 0.9 * e0);
    }
    // With rotation and an anisotropic rotational stiffness: the rotation
    // update by the exponential map is not exactly the linear one, so allow a
    // relative 1e-9 per step and require an overall decrease.
    let s = settings([2.0; 6], [0.5, 0.5, 0.5, 0.02, 0.02, 0.02], [3.0, 1.0, 0.3]);
    let mut filter = Admittance::new(&s).unwrap();
    let desired = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    let mut start = random_translation_start(&mut rng);
    start.rotation = so3::exp(&Vector3::new(1.0, -0.8, 0.6));
    start.angular_velocity = Vector3::new(-0.5, 2.0, 1.0);
    filter.reset_at(&desired, &start).unwrap();
    let spring = Spring::isotropic(10.0, Vector3::zeros());
    let mut e = filter.energy(&spring);
    let e0 = e;
    for _ in 0..20_000 {
        filter
            .step(&desired, &Vector6::zeros(), &spring, 1e-3)
            .unwrap();
        let next = filter.energy(&spring);
        assert!(next <= e + 1e-9 * e0, "{e} -> {next}");
        e = next;
    }
    assert!(e < 0.9 * e0);
}

#[test]
fn discrete_energy_balance_is_exact_with_input() {
    // E+ - E = dt v_m' (w - D v_m) for the translational part.
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let desired = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    filter.reset(&desired);
    let spring = Spring::isotropic(30.0, Vector3::new(0.0, 0.1, 0.0));
    let d = *filter.damping();
    let mut rng = Lcg(11);
    let dt = 0.01;
    for _ in 0..500 {
        let f = rng.vector() * 5.0;
        let w = Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
        let v0 = filter.state().twist();
        let e0 = filter.energy(&spring);
        filter.step(&desired, &w, &spring, dt).unwrap();
        let vm = (v0 + filter.state().twist()) * 0.5;
        let predicted = dt * vm.dot(&(w - d * vm));
        let actual = filter.energy(&spring) - e0;
        assert!(
            (actual - predicted).abs() < 1e-12 * (1.0 + e0),
            "{actual} vs {predicted}"
        );
    }
}

#[test]
fn reported_acceleration_is_the_derivative_of_the_reported_velocity() {
    // Constant wrench and spring: v+ - v = dt/2 (a + a+) and p+ - p = dt/2 (v + v+)
    // exactly, for the static case.
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let desired = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    filter.reset(&desired);
    let w = Vector6::new(1.0, -2.0, 0.5, 0.1, 0.0, -0.1);
    let spring = Spring::isotropic(40.0, Vector3::zeros());
    let dt = 5e-3;
    filter.step(&desired, &w, &spring, dt).unwrap();
    for _ in 0..300 {
        let before = filter.reference().clone();
        let after = filter.step(&desired, &w, &spring, dt).unwrap();
        let dv = after.linear_velocity - before.linear_velocity;
        let mean_a = (after.linear_acceleration + before.linear_acceleration) * (0.5 * dt);
        assert!((dv - mean_a).norm() < 1e-13, "{dv:?} vs {mean_a:?}");
        let dp = after.position - before.position;
        let mean_v = (after.linear_velocity + before.linear_velocity) * (0.5 * dt);
        assert!((dp - mean_v).norm() < 1e-14);
    }

    // Moving desired and a live rotational error: central differences of the
    // composed reference match its reported twist and acceleration to O(dt^2).
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let dt = 1e-4;
    filter.reset(&moving_desired(0.0));
    let w = Vector6::new(2.0, 0.0, -1.0, 0.3, -0.2, 0.25);
    let mut samples = Vec::new();
    for i in 1..=3000 {
        let desired = moving_desired(i as f64 * dt);
        let r = filter
            .step(&desired, &w, &Spring::isotropic(20.0, desired.position), dt)
            .unwrap();
        if i >= 2997 {
            samples.push(r.clone());
        }
    }
    let (prev, mid, next) = (&samples[0], &samples[1], &samples[2]);
    let dv = (next.linear_velocity - prev.linear_velocity) / (2.0 * dt);
    assert!(
        (dv - mid.linear_acceleration).norm() < 1e-6,
        "{dv:?} {:?}",
        mid.linear_acceleration
    );
    let dp = (next.position - prev.position) / (2.0 * dt);
    assert!((dp - mid.linear_velocity).norm() < 1e-7);
    let dw = (next.angular_velocity - prev.angular_velocity) / (2.0 * dt);
    assert!(
        (dw - mid.angular_acceleration).norm() < 1e-5,
        "{dw:?} {:?}",
        mid.angular_acceleration
    );
    // World-frame angular velocity: R+ R-' = exp(2 dt w).
    let dr = so3::log(&(next.rotation * prev.rotation.inverse())) / (2.0 * dt);
    assert!(
        (dr - mid.angular_velocity).norm() < 1e-6,
        "{dr:?} {:?}",
        mid.angular_velocity
    );
    assert!(mid.angular_velocity.norm() > 0.5 && mid.angular_acceleration.norm() > 0.1);
}

#[test]
fn reset_at_reproduces_the_given_reference() {
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let desired = moving_desired(0.4);
    let mut reference = moving_desired(0.9);
    reference.position += Vector3::new(0.1, 0.0, 0.0);
    filter.reset_at(&desired, &reference).unwrap();
    // Stepping by a tiny dt with a zero spring recomposes (almost) the same reference.
    let r = filter
        .step(
            &desired,
            &Vector6::zeros(),
            &Spring::isotropic(0.0, desired.position),
            1e-12,
        )
        .unwrap();
    assert!((r.position - reference.position).norm() < 1e-9);
    assert!((r.linear_velocity - reference.linear_velocity).norm() < 1e-9);
    assert!((r.angular_velocity - reference.angular_velocity).norm() < 1e-9);
    assert!((r.rotation.matrix() - reference.rotation.matrix()).amax() < 1e-9);
}

#[test]
fn bad_inputs_are_refused_and_leave_the_state_unchanged() {
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    let desired = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    let spring = Spring::isotropic(10.0, Vector3::zeros());
    let push = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    filter.step(&desired, &push, &spring, 0.01).unwrap();
    let state = *filter.state();
    let reference = filter.reference().clone();

    assert_eq!(
        filter.step(&desired, &push, &spring, 0.0),
        Err(StepError::TimeStep(0.0))
    );
    assert_eq!(
        filter.step(&desired, &push, &spring, -1e-3),
        Err(StepError::TimeStep(-1e-3))
    );
    assert!(matches!(
        filter.step(&desired, &push, &spring, f64::NAN),
        Err(StepError::TimeStep(_))
    ));
    let mut nan_wrench = push;
    nan_wrench[4] = f64::NAN;
    assert_eq!(
        filter.step(&desired, &nan_wrench, &spring, 0.01),
        Err(StepError::Wrench)
    );
    let mut bad_desired = desired.clone();
    bad_desired.angular_acceleration.y = f64::INFINITY;
    assert_eq!(
        filter.step(&bad_desired, &push, &spring, 0.01),
        Err(StepError::Desired)
    );
    let asymmetric = Spring::new(
        Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        Vector3::zeros(),
    );
    assert_eq!(
        filter.step(&desired, &push, &asymmetric, 0.01),
        Err(StepError::Spring)
    );
    let indefinite = Spring::new(
        Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)),
        Vector3::zeros(),
    );
    assert_eq!(
        filter.step(&desired, &push, &indefinite, 0.01),
        Err(StepError::Spring)
    );
    let off_diagonal_indefinite = Spring::new(
        Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        Vector3::zeros(),
    );
    assert_eq!(
        filter.step(&desired, &push, &off_diagonal_indefinite, 0.01),
        Err(StepError::Spring)
    );
    let nan_anchor = Spring::isotropic(1.0, Vector3::new(0.0, f64::NAN, 0.0));
    assert_eq!(
        filter.step(&desired, &push, &nan_anchor, 0.01),
        Err(StepError::Spring)
    );
    let mut bad_reference = desired.clone();
    bad_reference.position.x = f64::NAN;
    assert_eq!(
        filter.reset_at(&desired, &bad_reference),
        Err(StepError::Reference)
    );

    assert_eq!(*filter.state(), state);
    assert_eq!(*filter.reference(), reference);
    // A semi-definite (zero) spring is fine.
    assert!(
        filter
            .step(
                &desired,
                &push,
                &Spring::isotropic(0.0, Vector3::zeros()),
                0.01
            )
            .is_ok()
    );
}

fn config_error(s: &AdmittanceSettings) -> ConfigError {
    Admittance::new(s).unwrap_err()
}

#[test]
fn bad_settings_return_the_right_config_error() {
    let base = AdmittanceSettings::default();

    let mut s = base.clone();
    s.mass = Matrix6Config::diagonal([2.0, 2.0, 2.0, -0.05, 0.05, 0.05]);
    assert_eq!(
        config_error(&s),
        ConfigError::NotPositive {
            path: "admittance.mass[3]".into(),
            value: -0.05
        }
    );

    let mut s = base.clone();
    s.damping = Matrix6Config::diagonal([10.0, 0.0, 10.0, 0.5, 0.5, 0.5]);
    assert_eq!(
        config_error(&s),
        ConfigError::NotPositive {
            path: "admittance.damping[1]".into(),
            value: 0.0
        }
    );

    let mut s = base.clone();
    s.damping = Matrix6Config::Diagonal(vec![1.0; 5]);
    assert_eq!(
        config_error(&s),
        ConfigError::Length {
            path: "admittance.damping".into(),
            expected: 6,
            got: 5
        }
    );

    let mut s = base.clone();
    s.stiffness_rot = [1.0, 1.0, -2.0];
    assert_eq!(
        config_error(&s),
        ConfigError::Negative {
            path: "admittance.stiffness_rot[2]".into(),
            value: -2.0
        }
    );

    let mut s = base.clone();
    s.stiffness_rot = [f64::NAN, 1.0, 1.0];
    assert!(
        matches!(config_error(&s), ConfigError::NotFinite { path, .. } if path == "admittance.stiffness_rot[0]")
    );

    let identity: Vec<Vec<f64>> = (0..6)
        .map(|i| (0..6).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();

    let mut rows = identity.clone();
    rows[1][4] = 0.3;
    let mut s = base.clone();
    s.mass = Matrix6Config::Full(rows);
    assert!(
        matches!(config_error(&s), ConfigError::Invalid { path, reason } if path == "admittance.mass" && reason.contains("symmetric"))
    );

    let mut rows = identity.clone();
    rows[0][1] = 2.0;
    rows[1][0] = 2.0;
    let mut s = base.clone();
    s.mass = Matrix6Config::Full(rows);
    assert!(
        matches!(config_error(&s), ConfigError::Invalid { path, reason } if path == "admittance.mass" && reason.contains("positive definite"))
    );

    let mut rows = identity.clone();
    rows[2][5] = f64::INFINITY;
    let mut s = base.clone();
    s.damping = Matrix6Config::Full(rows);
    assert!(
        matches!(config_error(&s), ConfigError::NotFinite { path, .. } if path == "admittance.damping[2][5]")
    );

    let mut rows = identity.clone();
    rows[3].pop();
    let mut s = base.clone();
    s.damping = Matrix6Config::Full(rows);
    assert_eq!(
        config_error(&s),
        ConfigError::Length {
            path: "admittance.damping[3]".into(),
            expected: 6,
            got: 5
        }
    );

    // A nested key path.
    let mut s = base;
    s.stiffness_rot = [1.0, -1.0, 1.0];
    assert!(
        matches!(Admittance::new_at(&s, "controller.admittance").unwrap_err(),
        ConfigError::Negative { path, .. } if path == "controller.admittance.stiffness_rot[1]")
    );
}

#[test]
fn settings_read_from_toml_diagonal_or_full() {
    let s: AdmittanceSettings = toml::from_str(
        r#"
        mass = [2.0, 2.0, 2.0, 0.05, 0.05, 0.05]
        damping = [10, 10, 10, 0.5, 0.5, 0.5]
        stiffness_rot = [1.0, 2.0, 3.0]
        "#,
    )
    .unwrap();
    assert!(Admittance::new(&s).is_ok());
    assert_eq!(s.mass, AdmittanceSettings::default().mass);

    let s: AdmittanceSettings = toml::from_str(
        r#"
        mass = [[2.0, 0.1, 0, 0, 0, 0], [0.1, 2.0, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                [0, 0, 0, 0.05, 0, 0], [0, 0, 0, 0, 0.05, 0], [0, 0, 0, 0, 0, 0.05]]
        "#,
    )
    .unwrap();
    assert!(matches!(s.mass, Matrix6Config::Full(_)));
    assert_eq!(s.damping, AdmittanceSettings::default().damping);
    assert!(Admittance::new(&s).is_ok());

    // Typos are caught.
    assert!(toml::from_str::<AdmittanceSettings>("masss = [1, 1, 1, 1, 1, 1]").is_err());
    // The default round-trips.
    let text = toml::to_string(&AdmittanceSettings::default()).unwrap();
    assert_eq!(
        toml::from_str::<AdmittanceSettings>(&text).unwrap(),
        AdmittanceSettings::default()
    );
}

/// A random symmetric positive definite 3x3 matrix with eigenvalues in [lo, hi].
fn spd(angles: [f64; 3], eig: [f64; 3]) -> Matrix3<f64> {
    let q = so3::exp(&Vector3::from(angles));
    q.matrix() * Matrix3::from_diagonal(&Vector3::from(eig)) * q.matrix().transpose()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn random_settings_settle_at_k_inverse_f_and_stay_passive(
        m in prop::array::uniform3(0.2f64..5.0),
        d in prop::array::uniform3(2.0f64..20.0),
        m_rot in prop::array::uniform3(0.02f64..0.5),
        d_rot in prop::array::uniform3(0.2f64..2.0),
        k_rot in prop::array::uniform3(1.0f64..5.0),
        angles in prop::array::uniform3(-3.0f64..3.0),
        eig in prop::array::uniform3(5.0f64..80.0),
        // Torques below 1 N m per axis: |K_rot^-1 T| < 1.8 < pi, so an
        // equilibrium exists (beyond k pi the reference spins, see below).
        f in prop::array::uniform6(-1.0f64..1.0),
        start in prop::array::uniform6(-1.0f64..1.0),
        turn in prop::array::uniform6(-1.0f64..1.0),
    ) {
        let mass = [m[0], m[1], m[2], m_rot[0], m_rot[1], m_rot[2]];
        let damping = [d[0], d[1], d[2], d_rot[0], d_rot[1], d_rot[2]];
        let mut filter = Admittance::new(&settings(mass, damping, k_rot)).unwrap();
        let desired = TrajectorySample::at_rest(Vector3::new(0.0, 0.0, 1.0), Rotation3::identity());
        let k = spd(angles, eig);
        let spring = Spring::new(k, desired.position);

        // Passive without input, from a random start (anisotropic K_rot included).
        let mut from = TrajectorySample::at_rest(
            desired.position + Vector3::new(start[0], start[1], start[2]),
            so3::exp(&(Vector3::new(turn[0], turn[1], turn[2]) * 2.5)),
        );
        from.linear_velocity = Vector3::new(start[3], start[4], start[5]);
        from.angular_velocity = Vector3::new(turn[3], turn[4], turn[5]) * 3.0;
        filter.reset_at(&desired, &from).unwrap();
        let mut e = filter.energy(&spring);
        let e0 = e;
        for _ in 0..1000 {
            filter.step(&desired, &Vector6::zeros(), &spring, 0.005).unwrap();
            let next = filter.energy(&spring);
            prop_assert!(next <= e + 1e-9 * e0.max(1e-300), "{} -> {}", e, next);
            e = next;
        }

        // Steady state under a constant wrench, reached from rest.
        filter.reset(&desired);
        let w = Vector6::new(3.0 * f[0], 3.0 * f[1], 3.0 * f[2], f[3], f[4], f[5]);
        for _ in 0..20_000 {
            filter.step(&desired, &w, &spring, 0.05).unwrap();
            let st = filter.state();
            if st.twist().norm() < 1e-13 && st.acceleration.norm() < 1e-13 {
                break;
            }
        }
        let force = Vector3::new(f[0], f[1], f[2]) * 3.0;
        let moved = filter.reference().position - desired.position;
        let expected = k.try_inverse().unwrap() * force;
        prop_assert!((moved - expected).norm() < 1e-9 * (1.0 + expected.norm()), "{:?} vs {:?}", moved, expected);
        prop_assert!(moved.dot(&force) >= 0.0);
        // Static balance: the spring wrench (translation K_t x, rotation
        // J_l^-T K_rot e_R) equals the human wrench.
        prop_assert!((filter.spring_wrench(&spring) - w).norm() < 1e-9, "{:?}", filter.spring_wrench(&spring) - w);
        prop_assert!(filter.state().rotation_error().norm() < std::f64::consts::PI);
    }

    #[test]
    fn random_settings_stay_on_the_desired_trajectory_without_wrench(
        m in prop::array::uniform6(0.2f64..5.0),
        d in prop::array::uniform6(0.1f64..20.0),
        k in 0.0f64..100.0,
        dt in 1e-4f64..0.1,
        t0 in 0.0f64..10.0,
    ) {
        let mut filter = Admittance::new(&settings(m, d, [1.0, 2.0, 3.0])).unwrap();
        filter.reset(&moving_desired(t0));
        for i in 1..200 {
            let desired = moving_desired(t0 + i as f64 * dt);
            let r = filter.step(&desired, &Vector6::zeros(), &Spring::isotropic(k, desired.position), dt).unwrap();
            prop_assert_eq!(r, &desired);
        }
    }
}

/// With `wrench_input = false` a push does not move the reference: it stays
/// on the desired sample (the Table I set-up), while the same push moves it
/// with the input on.
#[test]
fn without_wrench_input_the_reference_stays_on_the_desired_trajectory() {
    let desired = TrajectorySample::at_rest(Vector3::new(0.3, 0.0, 1.0), Rotation3::identity());
    let spring = Spring::isotropic(50.0, desired.position);
    let push = Vector6::new(8.0, -3.0, 1.0, 0.2, 0.0, -0.1);
    let mut off = settings(
        [2.0, 2.0, 2.0, 0.05, 0.05, 0.05],
        [10.0, 10.0, 10.0, 0.5, 0.5, 0.5],
        [1.0; 3],
    );
    off.wrench_input = false;
    let on = settings(
        [2.0, 2.0, 2.0, 0.05, 0.05, 0.05],
        [10.0, 10.0, 10.0, 0.5, 0.5, 0.5],
        [1.0; 3],
    );
    let mut still = Admittance::new(&off).unwrap();
    let mut moving = Admittance::new(&on).unwrap();
    still.reset(&desired);
    moving.reset(&desired);
    for _ in 0..500 {
        still.step(&desired, &push, &spring, 1e-3).unwrap();
        moving.step(&desired, &push, &spring, 1e-3).unwrap();
    }
    assert_eq!(still.reference().position, desired.position);
    assert_eq!(still.reference().rotation, desired.rotation);
    assert!((moving.reference().position - desired.position).norm() > 0.05);
    // The wrench is still checked.
    let nan = Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert!(still.step(&desired, &nan, &spring, 1e-3).is_err());
}
