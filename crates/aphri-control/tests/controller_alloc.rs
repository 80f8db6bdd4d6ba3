//! A counting global allocator shows that `Controller::step` allocates
//! nothing after construction, for every formulation (tilt guard on) with the
//! active-set and PSFL solvers.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_testkit::{CountingAllocator, allocations_in};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;
use aphri_control::inner::feedback_linearization::ShortcutSettings;
use aphri_control::inner::{FormulationConfig, TiltGuardSettings};
use aphri_control::motion::redundancy::RedundancySettings;
use aphri_control::motion::weighting::WeightingConfig;
use aphri_control::{Controller, ControllerConfig, SolverConfig};
use aphri_model::RigidBodyDynamics;
use aphri_qp::{SolverKind, SolverSettings};
use aphri_testkit::plant::{Plant, ee_sample, hover_state, model};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

/// Allocations in one step, which must return `Ok` with no fault absorbed
/// (a step that failed would allocate nothing and read as a pass).
fn counted_step(
    controller: &mut Controller<RigidBodyDynamics, aphri_qp::Solver>,
    state: &aphri_model::State,
    push: &Vector6<f64>,
    desired: &aphri_control::TrajectorySample,
    what: &str,
) -> usize {
    let mut outcome = Ok(());
    let n = allocations_in(|| {
        outcome = controller.step(state, push, desired, 1e-3).map(|_| ());
    });
    if let Err(e) = outcome {
        panic!("{what}: step returned Err: {e}");
    }
    let faults = &controller.report().faults;
    assert!(!faults.any(), "{what}: {faults:?}");
    n
}

#[test]
fn controller_step_does_not_allocate() {
    let guard = TiltGuardSettings {
        enabled: true,
        threshold: 0.05,
        ..Default::default()
    };
    let mut formulations = FormulationConfig::builtins(&guard);
    // Exercise the regularization path too.
    if let FormulationConfig::WeightedJointSpace { regularization, .. } = &mut formulations[1] {
        *regularization = 1e-6;
    }
    let m = model();
    for formulation in formulations {
        for kind in [SolverKind::ActiveSet, SolverKind::Psfl] {
            for (weighting, shortcut) in [
                (WeightingConfig::Identity, true),
                (WeightingConfig::Identity, false),
                (WeightingConfig::Inertia, true),
            ] {
                let config = ControllerConfig {
                    shortcut: ShortcutSettings { enabled: shortcut },
                    formulation: formulation.clone(),
                    solver: SolverConfig {
                        kind: kind.into(),
                        settings: SolverSettings::default(),
                    },
                    redundancy: RedundancySettings {
                        weighting: weighting.into(),
                        ..Default::default()
                    },
                    ..Default::default()
                };
                let mut controller =
                    Controller::new(RigidBodyDynamics::new(m.clone()), &config).unwrap();
                let mut plant = Plant::new(m.clone());
                let mut state = hover_state(&m);
                // Tilted past the guard threshold, pushed: rows and bounds get used.
                state.q.quat_b = UnitQuaternion::from_euler_angles(0.08, -0.06, 0.1);
                let mut desired = ee_sample(&mut plant.dynamics, &state);
                desired.position += Vector3::new(0.05, 0.0, 0.0);
                let mut total = 0;
                let mut guard_used = false;
                let mut shortcut_used = false;
                let push = Vector6::new(8.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                let what = format!("{formulation:?} / {kind}");
                for k in 0..200 {
                    let n = counted_step(&mut controller, &state, &push, &desired, &what);
                    // The first step may start lazily built parts.
                    if k > 0 {
                        total += n;
                    }
                    let report = controller.report();
                    guard_used |= report.inner.guard_rows > 0;
                    shortcut_used |= report.inner.shortcut;
                    let u = report.u.clone();
                    state = plant.step(&state, &u, &push, 1e-3);
                }
                // Then near hover, unpushed: nothing saturates (the shortcut's path).
                controller.reset();
                let mut state = hover_state(&m);
                let desired = ee_sample(&mut plant.dynamics, &state);
                for _ in 0..100 {
                    total +=
                        counted_step(&mut controller, &state, &Vector6::zeros(), &desired, &what);
                    let report = controller.report();
                    shortcut_used |= report.inner.shortcut;
                    let u = report.u.clone();
                    state = plant.step(&state, &u, &Vector6::zeros(), 1e-3);
                }
                assert_eq!(
                    total, 0,
                    "{formulation:?} / {kind}: {total} allocations in 299 steps"
                );
                assert!(guard_used, "the tilt guard was never exercised");
                // Regularization keeps the QP (u_fl is not its optimum).
                let plain = !matches!(
                    formulation,
                    FormulationConfig::WeightedJointSpace { regularization, .. } if regularization > 0.0
                );
                assert_eq!(
                    shortcut_used,
                    shortcut && plain,
                    "{formulation:?} / {kind}: shortcut use"
                );
            }
        }
    }
}

/// The claims for the other solvers, as the book states them: OSQP's solve
/// allocates nothing after setup, so neither does the step; Clarabel's
/// interior-point solve allocates at every call, so the step does whenever
/// it solves a QP (never on shortcut steps).
#[test]
fn controller_step_allocations_with_clarabel_and_osqp() {
    let m = model();
    let kinds: &[SolverKind] = if cfg!(feature = "osqp") {
        &[SolverKind::Clarabel, SolverKind::Osqp]
    } else {
        &[SolverKind::Clarabel]
    };
    for &kind in kinds {
        let config = ControllerConfig {
            shortcut: ShortcutSettings { enabled: false },
            solver: SolverConfig {
                kind: kind.into(),
                settings: SolverSettings::default(),
            },
            ..Default::default()
        };
        let mut controller = Controller::new(RigidBodyDynamics::new(m.clone()), &config).unwrap();
        let mut plant = Plant::new(m.clone());
        let mut state = hover_state(&m);
        let desired = ee_sample(&mut plant.dynamics, &state);
        let push = Vector6::new(8.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut per_step = Vec::new();
        for k in 0..100 {
            let n = counted_step(&mut controller, &state, &push, &desired, &format!("{kind}"));
            if k > 0 {
                per_step.push(n);
            }
            let u = controller.report().u.clone();
            state = plant.step(&state, &u, &push, 1e-3);
        }
        match kind {
            SolverKind::Osqp => assert!(per_step.iter().all(|&n| n == 0), "{per_step:?}"),
            _ => assert!(per_step.iter().all(|&n| n > 0), "{kind}: {per_step:?}"),
        }
        eprintln!("{kind}: allocations per step {:?}", &per_step[..10]);
    }
}
