//! The controller on the nominal model: feedback linearization when nothing
//! saturates (every formulation, every solver), the closed-loop EE error
//! against the analytic PD solution, and null-space motion that leaves the
//! EE alone.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_control::inner::feedback_linearization::ShortcutSettings;
use aphri_control::inner::{FormulationConfig, TiltGuardSettings};
use aphri_control::motion::null_space::NullSpaceSettings;
use aphri_control::motion::objectives::{Gains, ObjectiveConfig, roll_pitch};
use aphri_control::{Controller, ControllerConfig, SolverConfig};
use aphri_model::{
    Configuration, Dims, Dynamics, Limits, ModelError, RigidBodyDynamics, State, Terms,
};
use aphri_qp::{SolverKind, SolverSettings, Status};
use aphri_testkit::plant::{Plant, ee_sample, hover_state, model, solvers};
use nalgebra::{DVector, UnitQuaternion, Vector3, Vector6};

fn formulations() -> Vec<FormulationConfig> {
    FormulationConfig::builtins(&TiltGuardSettings::default()).to_vec()
}

/// The shortcut is off, so that every step builds the QP and calls the
/// solver under test.
///
/// OSQP's ADMM stops at a residual tolerance, and the error in `u` is that
/// residual amplified by the conditioning of P: the task-space Hessian
/// (J B)'(J B) + mu B'B is conditioned like 1/mu. OSQP therefore runs at 1e-9
/// here, and still lands about 1e-3 (relative) from the exact input on the
/// task-space and prioritized formulations.
fn config(formulation: FormulationConfig, solver: SolverKind) -> ControllerConfig {
    let mut settings = SolverSettings::default();
    settings.osqp.eps_abs = 1e-9;
    settings.osqp.eps_rel = 1e-9;
    settings.osqp.max_iter = 100_000;
    ControllerConfig {
        formulation,
        solver: SolverConfig {
            kind: solver.into(),
            settings,
        },
        shortcut: ShortcutSettings { enabled: false },
        ..Default::default()
    }
}

/// Tolerance on `u` relative to `1 + |u|` for a solver.
fn tolerance(kind: SolverKind) -> f64 {
    match kind {
        SolverKind::ActiveSet | SolverKind::Psfl => 1e-9,
        SolverKind::Clarabel => 1e-6,
        SolverKind::Osqp => 5e-3,
    }
}

/// At states near hover with small tracking errors, every formulation with
/// every solver returns `u = G^-1 (M a_q + c + g - J' w_h)`.
#[test]
fn unsaturated_step_is_feedback_linearization_for_every_formulation_and_solver() {
    let model = model();
    let mut probe = RigidBodyDynamics::new(model.clone());
    let cases: Vec<(State, Vector3<f64>, Vector6<f64>)> = (0..6)
        .map(|k| {
            let x = k as f64;
            let mut s = hover_state(&model);
            s.q.quat_b =
                UnitQuaternion::from_euler_angles(0.03 * x.sin(), -0.02 * x.cos(), 0.3 * x);
            s.q.q_a += DVector::from_vec(vec![0.1 * x.sin(), -0.05 * x, 0.07 * x.cos()]);
            s.nu = DVector::from_fn(9, |i, _| 0.05 * ((i as f64) + x).sin());
            let offset = Vector3::new(0.01 * x.cos(), -0.008, 0.005 * x.sin());
            let w_h = Vector6::new(1.0 * x.sin(), 0.5, -0.3 * x, 0.0, 0.05, 0.0);
            (s, offset, w_h)
        })
        .collect();
    for formulation in formulations() {
        for kind in solvers() {
            let dynamics = RigidBodyDynamics::new(model.clone());
            let mut controller =
                Controller::new(dynamics, &config(formulation.clone(), kind)).unwrap();
            for (state, offset, w_h) in &cases {
                controller.reset();
                let mut desired = ee_sample(&mut probe, state);
                desired.position += offset;
                let report = controller.step(state, w_h, &desired, 1e-3).unwrap().clone();
                let t = controller.terms();
                let rhs =
                    &t.mass * &report.a_q + &t.coriolis + &t.gravity - t.jacobian.transpose() * w_h;
                let u_fl = t.input_map.clone().lu().solve(&rhs).unwrap();
                let lim = controller.limits();
                assert!(
                    (0..u_fl.len())
                        .all(|i| u_fl[i] > lim.input_lower[i] && u_fl[i] < lim.input_upper[i]),
                    "test state saturates: {u_fl}"
                );
                let err = (&report.u - &u_fl).norm() / (1.0 + u_fl.norm());
                assert!(
                    err < tolerance(kind),
                    "{formulation:?} / {kind}: relative error {err:e}, status {:?}",
                    report.inner.status
                );
                assert!(matches!(report.inner.status, Status::Optimal));
                assert!(!report.inner.shortcut);
            }
        }
    }
}

/// The shortcut changes nothing but the work done: on a closed loop that
/// saturates (hover, a 7 N push at the EE, recovery), every formulation with
/// the tilt guard on gives the same inputs with and without it, to rounding;
/// it is taken exactly at the steps whose QP has no active bound and no row.
#[test]
fn shortcut_gives_the_inputs_of_the_qp() {
    let model = model();
    let guard = TiltGuardSettings {
        enabled: true,
        threshold: 0.05,
        ..Default::default()
    };
    let mut guarded_total = 0;
    for formulation in FormulationConfig::builtins(&guard) {
        let mut with = config(formulation.clone(), SolverKind::ActiveSet);
        with.shortcut.enabled = true;
        let without = config(formulation.clone(), SolverKind::ActiveSet);
        let mut fast = Controller::new(RigidBodyDynamics::new(model.clone()), &with).unwrap();
        let mut slow = Controller::new(RigidBodyDynamics::new(model.clone()), &without).unwrap();
        let mut plant = Plant::new(model.clone());
        let mut state = hover_state(&model);
        let desired = ee_sample(&mut plant.dynamics, &state);
        let single = !matches!(formulation, FormulationConfig::Prioritized { .. });
        let exact_task = matches!(
            formulation,
            FormulationConfig::TaskSpace { .. } | FormulationConfig::Prioritized { .. }
        );
        let (mut taken, mut saturated, mut guarded) = (0, 0, 0);
        for k in 0..1500 {
            let t = k as f64 * 1e-3;
            let push = if (0.3..0.8).contains(&t) { 7.0 } else { 0.0 };
            let w_h = Vector6::new(push, 0.0, 0.0, 0.0, 0.0, 0.0);
            let a = fast.step(&state, &w_h, &desired, 1e-3).unwrap().clone();
            let b = slow.step(&state, &w_h, &desired, 1e-3).unwrap().clone();
            let err = (&a.u - &b.u).norm() / (1.0 + b.u.norm());
            assert!(
                err < 1e-9,
                "{formulation:?}, step {k}: relative difference {err:e}"
            );
            let plain = b.inner.active_bounds == 0
                && b.inner.guard_rows == 0
                && !(exact_task && b.redundancy.damped);
            // Two stages: the second may end with no active bound while the
            // first had some (then u_fl is infeasible and the QP runs).
            if single {
                assert_eq!(
                    a.inner.shortcut, plain,
                    "{formulation:?}, step {k}: {:?}",
                    b.inner
                );
            } else {
                assert!(
                    !a.inner.shortcut || plain,
                    "{formulation:?}, step {k}: {:?}",
                    b.inner
                );
            }
            if a.inner.shortcut {
                taken += 1;
                assert_eq!((a.inner.status, a.inner.iterations), (Status::Optimal, 0));
            }
            saturated += usize::from(b.inner.active_bounds > 0);
            guarded += usize::from(b.inner.guard_rows > 0);
            // Both controllers see the same state: a difference stays a difference of one step.
            state = plant.step(&state, &b.u, &w_h, 1e-3);
        }
        assert!(
            taken > 500,
            "{formulation:?}: shortcut taken at {taken} steps"
        );
        assert!(
            saturated > 20,
            "{formulation:?}: the push saturated {saturated} steps"
        );
        eprintln!("{formulation:?}: shortcut {taken}, saturated {saturated}, guarded {guarded}");
        guarded_total += guarded;
    }
    assert!(guarded_total > 0, "the tilt guard never acted");
}

/// Closed loop on the nominal model: each axis of `e = p_r - p_e` follows
/// `e'' + 12 e' + 36 e = 0`, i.e. `e(t) = e_0 (1 + 6t) exp(-6t)` from rest.
#[test]
fn closed_loop_position_error_follows_the_analytic_pd_response() {
    let model = model();
    let dt = 1e-3;
    let steps = 1500;
    // Every formulation with the active-set solver, and every solver with joint-space.
    let mut combos: Vec<(FormulationConfig, SolverKind)> = formulations()
        .into_iter()
        .map(|f| (f, SolverKind::ActiveSet))
        .collect();
    for kind in solvers()
        .into_iter()
        .filter(|k| *k != SolverKind::ActiveSet)
    {
        combos.push((formulations().remove(0), kind));
    }
    for (formulation, kind) in combos {
        {
            let dynamics = RigidBodyDynamics::new(model.clone());
            let mut controller =
                Controller::new(dynamics, &config(formulation.clone(), kind)).unwrap();
            let mut plant = Plant::new(model.clone());
            let mut state = hover_state(&model);
            let mut desired = ee_sample(&mut plant.dynamics, &state);
            let e0 = Vector3::new(0.03, -0.02, 0.025);
            desired.position += e0;
            let w_h = Vector6::zeros();
            let mut worst: f64 = 0.0;
            for k in 0..steps {
                let t = k as f64 * dt;
                let report = controller.step(&state, &w_h, &desired, dt).unwrap();
                assert_eq!(
                    report.inner.active_bounds, 0,
                    "{kind}: saturated at t = {t}"
                );
                let e = report.pose_error.fixed_rows::<3>(0).into_owned();
                let analytic = e0 * ((1.0 + 6.0 * t) * (-6.0 * t).exp());
                worst = worst.max((e - analytic).norm());
                let u = report.u.clone();
                state = plant.step(&state, &u, &w_h, dt);
            }
            let relative = worst / e0.norm();
            // Zero-order hold at 1 kHz against poles at -6/s: well under 1 %.
            assert!(
                relative < 5e-3,
                "{formulation:?} / {kind}: deviation {relative:e} of |e0|"
            );
        }
    }
}

fn run_hold(
    null_space: NullSpaceSettings,
    state0: &State,
    steps: usize,
) -> (Vec<Vector6<f64>>, State, f64) {
    let model = model();
    let config = ControllerConfig {
        null_space,
        ..Default::default()
    };
    let mut controller = Controller::new(RigidBodyDynamics::new(model.clone()), &config).unwrap();
    let mut plant = Plant::new(model.clone());
    let desired = ee_sample(&mut plant.dynamics, state0);
    let mut state = state0.clone();
    let mut errors = Vec::new();
    let mut initial_objective = f64::NAN;
    for k in 0..steps {
        let report = controller
            .step(&state, &Vector6::zeros(), &desired, 1e-3)
            .unwrap();
        assert_eq!(
            report.inner.active_bounds, 0,
            "saturated at step {k}: u = {}",
            report.u
        );
        if k == 0 {
            initial_objective = report.objective;
        }
        errors.push(report.pose_error);
        let u = report.u.clone();
        state = plant.step(&state, &u, &Vector6::zeros(), 1e-3);
    }
    (errors, state, initial_objective)
}

fn only(objective: ObjectiveConfig) -> NullSpaceSettings {
    NullSpaceSettings {
        objectives: vec![objective.into()],
        damping: Gains::Scalar(3.0),
        gradient_scale: Some(5.0),
    }
}

/// Joints start away from mid-range with the EE held still: they move toward
/// mid-range, and the EE pose error stays at integration-error level.
///
/// With the EE orientation held, the base pitch is tied to `q2 + q3` (both
/// joints turn about the base y axis): moving the sum pitches the base, and a
/// pitched hover soon drives a rotor to its lower bound. The tilt objective
/// therefore runs with a gain ten times the joints', so that the split
/// between `q2` and `q3` and the yaw joint `q1` move while the base stays level.
#[test]
fn joint_objective_moves_joints_to_mid_range_without_moving_the_ee() {
    let model = model();
    let mut s = hover_state(&model);
    s.q.q_a = DVector::from_vec(vec![0.4, -0.3, -1.2708]);
    let settings = NullSpaceSettings {
        objectives: vec![
            ObjectiveConfig::JointMidRange {
                gain: Gains::Scalar(4.0),
            }
            .into(),
            ObjectiveConfig::BaseTilt {
                gain_roll: 40.0,
                gain_pitch: 40.0,
                range: [-0.5, 0.5],
            }
            .into(),
        ],
        damping: Gains::Scalar(3.0),
        gradient_scale: Some(5.0),
    };
    let (errors, end, _) = run_hold(settings, &s, 4000);
    let lim = model.limits();
    let h = |q: &DVector<f64>| {
        (0..3)
            .map(|i| {
                let (l, u) = (lim.joint_lower[i], lim.joint_upper[i]);
                ((q[i] - 0.5 * (l + u)) / (u - l)).powi(2)
            })
            .sum::<f64>()
    };
    // The free part of H: q1 -> 0 and the split of q2 + q3 by the ranges
    // (the constrained optimum is H = 0.074 here, from 0.100).
    assert!(
        h(&end.q.q_a) < 0.8 * h(&s.q.q_a),
        "joints did not approach mid-range: {} -> {}",
        s.q.q_a,
        end.q.q_a
    );
    assert!(end.q.q_a[0].abs() < 0.4 * s.q.q_a[0].abs());
    let sum = |q: &DVector<f64>| q[1] + q[2];
    assert!(
        (sum(&end.q.q_a) - sum(&s.q.q_a)).abs() < 0.02,
        "base pitched"
    );
    // The zero-order hold at 1 kHz leaves errors of order 1e-4 m during this
    // fast reconfiguration; a null-space acceleration leaking into the task
    // would move the EE by centimetres.
    let worst = errors.iter().map(|e| e.norm()).fold(0.0, f64::max);
    assert!(worst < 2e-4, "EE disturbed by {worst}");
}

/// The base starts rolled and pitched with the EE held. With the arm's axes
/// (z, y, y in the base frame at home) the base attitudes that keep the EE
/// orientation form the family `R_E (Rz(q1) Ry(q2 + q3))^-1`: pitch is in
/// the null space of the task, roll is not. So the tilt objective levels the
/// pitch, cannot touch the roll, and the EE does not move.
#[test]
fn tilt_objective_levels_the_base_without_moving_the_ee() {
    let model = model();
    let mut s = hover_state(&model);
    s.q.quat_b = UnitQuaternion::from_euler_angles(0.06, -0.04, 0.0);
    let (errors, end, _) = run_hold(
        only(ObjectiveConfig::BaseTilt {
            gain_roll: 1.0,
            gain_pitch: 1.0,
            range: [-0.5, 0.5],
        }),
        &s,
        5000,
    );
    let (r0, p0) = roll_pitch(s.q.quat_b.to_rotation_matrix().matrix());
    let (r1, p1) = roll_pitch(end.q.quat_b.to_rotation_matrix().matrix());
    assert!(p1.abs() < 0.1 * p0.abs(), "pitch {p0} -> {p1}");
    assert!((r1 - r0).abs() < 1e-3, "roll {r0} -> {r1}");
    let worst = errors.iter().map(|e| e.norm()).fold(0.0, f64::max);
    assert!(worst < 1e-4, "EE disturbed by {worst}");
}

/// The EE error trajectory with null-space objectives equals the one without.
#[test]
fn null_space_motion_does_not_change_the_ee_error_trajectory() {
    let model = model();
    let mut s = hover_state(&model);
    s.q.q_a = DVector::from_vec(vec![0.3, -0.6, -0.9]);
    s.q.quat_b = UnitQuaternion::from_euler_angles(0.1, 0.05, 0.2);
    let busy = NullSpaceSettings::default();
    let idle = NullSpaceSettings {
        objectives: vec![],
        damping: Gains::Scalar(0.0),
        gradient_scale: None,
    };
    // Start with a tracking error so that the EE task is active.
    let mut plant = Plant::new(model.clone());
    let run = |settings: NullSpaceSettings, plant: &mut Plant| {
        let config = ControllerConfig {
            null_space: settings,
            ..Default::default()
        };
        let mut controller =
            Controller::new(RigidBodyDynamics::new(model.clone()), &config).unwrap();
        let mut desired = ee_sample(&mut plant.dynamics, &s);
        desired.position += Vector3::new(0.02, 0.01, -0.01);
        let mut state = s.clone();
        let mut out = Vec::new();
        for _ in 0..1000 {
            let r = controller
                .step(&state, &Vector6::zeros(), &desired, 1e-3)
                .unwrap();
            out.push(r.pose_error);
            let u = r.u.clone();
            state = plant.step(&state, &u, &Vector6::zeros(), 1e-3);
        }
        (out, state)
    };
    let (with, end_with) = run(busy, &mut plant);
    let (without, end_without) = run(idle, &mut plant);
    let worst = with
        .iter()
        .zip(&without)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "EE error trajectories differ by {worst}");
    // ... while the internal motion did differ.
    let internal = (&end_with.q.q_a - &end_without.q.q_a).norm();
    assert!(internal > 1e-3, "null space did nothing: {internal}");
}

/// A model that does not provide `solve_input_map`: the controller factors
/// `G(q)` itself (dense LU) and gets the same inputs.
struct DenseInputMap(RigidBodyDynamics);

impl Dynamics for DenseInputMap {
    fn dims(&self) -> Dims {
        self.0.dims()
    }
    fn limits(&self) -> &Limits {
        self.0.limits()
    }
    fn terms(
        &mut self,
        q: &Configuration,
        nu: &DVector<f64>,
        out: &mut Terms,
    ) -> Result<(), ModelError> {
        self.0.terms(q, nu, out)
    }
    fn forward_dynamics(
        &mut self,
        q: &Configuration,
        nu: &DVector<f64>,
        tau: &DVector<f64>,
        qdd: &mut DVector<f64>,
    ) -> Result<(), ModelError> {
        self.0.forward_dynamics(q, nu, tau, qdd)
    }
}

#[test]
fn shortcut_factors_the_input_map_when_the_model_does_not_solve_it() {
    let model = model();
    let mut with = config(FormulationConfig::default(), SolverKind::ActiveSet);
    with.shortcut.enabled = true;
    let dense = DenseInputMap(RigidBodyDynamics::new(model.clone()));
    let mut fast = Controller::new(dense, &with).unwrap();
    let mut reference = Controller::new(RigidBodyDynamics::new(model.clone()), &with).unwrap();
    let mut plant = Plant::new(model.clone());
    let mut state = hover_state(&model);
    let desired = ee_sample(&mut plant.dynamics, &state);
    let mut taken = 0;
    for k in 0..600 {
        let push = if (100..300).contains(&k) { 7.0 } else { 0.0 };
        let w_h = Vector6::new(push, 0.0, 0.0, 0.0, 0.0, 0.0);
        let a = fast.step(&state, &w_h, &desired, 1e-3).unwrap().clone();
        let b = reference
            .step(&state, &w_h, &desired, 1e-3)
            .unwrap()
            .clone();
        assert_eq!(a.inner.shortcut, b.inner.shortcut, "step {k}");
        let err = (&a.u - &b.u).norm() / (1.0 + b.u.norm());
        assert!(err < 1e-11, "step {k}: relative difference {err:e}");
        taken += usize::from(a.inner.shortcut);
        state = plant.step(&state, &b.u, &w_h, 1e-3);
    }
    assert!(taken > 300, "shortcut taken at {taken} steps");
}
