//! A user's plug-in that fails at run time (a stiffness law returning NaN, an
//! objective with a NaN gradient, a weighting that returns `Err` or NaN) does
//! not end the step: the step returns `Ok` with a finite input inside the
//! bounds, names the error in `StepReport::faults` and does what the fault's
//! documentation says instead, under every fallback policy, allocating
//! nothing.
#![allow(clippy::unwrap_used, missing_docs)]

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use aphri_control::error::ControlError;
use aphri_control::interaction::stiffness::{StiffnessLaw, StiffnessValue};
use aphri_control::interaction::supervisor::SupervisorError;
use aphri_control::motion::objectives::{Objective, ObjectiveContext};
use aphri_control::motion::redundancy::RedundancySettings;
use aphri_control::motion::weighting::{JointWeighting, Weighting, WeightingContext};
use aphri_control::{
    Controller, ControllerConfig, FallbackPolicy, FormulationConfig, Registry, StepReport,
};
use aphri_model::RigidBodyDynamics;
use aphri_qp::Solver;
use aphri_testkit::plant::{Plant, ee_sample, hover_state, model};
use aphri_testkit::{CountingAllocator, allocations_in};
use nalgebra::{DMatrix, DVector, Vector6};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const POLICIES: [FallbackPolicy; 3] = [
    FallbackPolicy::Psfl,
    FallbackPolicy::Project,
    FallbackPolicy::Hold,
];

/// Whether step `k` (0-based) is one at which the plug-ins below fail: every
/// other step from the second.
fn fails(k: usize) -> bool {
    k % 2 == 1
}

fn config(policy: FallbackPolicy) -> ControllerConfig {
    common::qp_config(FormulationConfig::default(), policy)
}

/// Runs `steps` closed-loop steps pushed along +x (the push measured),
/// asserting that each returns `Ok` with a finite input inside the bounds;
/// calls `check` with the step index and the report; returns the
/// allocations after step 0.
fn run(
    controller: &mut Controller<RigidBodyDynamics, Solver>,
    steps: usize,
    check: impl FnMut(usize, &StepReport),
) -> usize {
    let push = Vector6::new(3.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    common::run_closed_loop(controller, steps, &push, &push, check)
}

/// `K = 50` N/m, NaN at every other evaluation (one per step).
struct NanEveryOther {
    calls: AtomicUsize,
}

impl StiffnessLaw for NanEveryOther {
    fn evaluate(&self, _d: f64) -> StiffnessValue {
        let k = self.calls.fetch_add(1, Ordering::Relaxed);
        StiffnessValue {
            stiffness: if fails(k) { f64::NAN } else { 50.0 },
            slope: 0.0,
        }
    }
}

#[test]
fn a_nan_stiffness_holds_the_reference() {
    let mut registry = Registry::with_builtins();
    registry
        .register_stiffness("nan-every-other", |_, _| {
            Ok(Box::new(NanEveryOther {
                calls: AtomicUsize::new(0),
            }))
        })
        .unwrap();
    for policy in POLICIES {
        let mut cfg =
            ControllerConfig::from_toml_str("[supervisor.stiffness]\nkind = \"nan-every-other\"\n")
                .unwrap();
        cfg.shortcut.enabled = false;
        cfg.fallback.policy = policy;
        let mut controller =
            Controller::from_registry(RigidBodyDynamics::new(model()), &cfg, &registry).unwrap();
        let mut last_reference = None;
        let mut last_stiffness = f64::NAN;
        let mut moved = false;
        let allocations = run(&mut controller, 40, |k, r| {
            if fails(k) {
                assert_eq!(
                    r.faults.reference,
                    Some(ControlError::Supervisor(SupervisorError::Stiffness)),
                    "step {k}"
                );
                // Held: the reference of the step before, bit for bit, and
                // the supervisor's last good evaluation.
                assert_eq!(Some(&r.reference), last_reference.as_ref(), "step {k}");
                assert_eq!(r.supervisor.stiffness, last_stiffness);
            } else {
                assert!(!r.faults.any(), "step {k}: {:?}", r.faults);
                assert_eq!(r.supervisor.stiffness, 50.0);
                moved |= last_reference.as_ref().is_some_and(|l| *l != r.reference);
            }
            assert!(r.inner.fallback.is_none(), "{:?}", r.inner);
            last_reference = Some(r.reference.clone());
            last_stiffness = r.supervisor.stiffness;
        });
        assert!(moved, "the push never moved the reference");
        assert_eq!(allocations, 0, "{policy:?}");
    }
}

/// A user objective whose gradient is NaN at every other step.
struct NanGradient {
    calls: AtomicUsize,
}

impl Objective for NanGradient {
    fn name(&self) -> &str {
        "nan-gradient"
    }
    fn value(&self, _ctx: &ObjectiveContext<'_>) -> f64 {
        0.0
    }
    fn add_gradient(
        &self,
        _ctx: &ObjectiveContext<'_>,
        scale: f64,
        grad: &mut DVector<f64>,
    ) -> f64 {
        let k = self.calls.fetch_add(1, Ordering::Relaxed);
        grad[6] += scale * if fails(k) { f64::NAN } else { 0.1 };
        0.0
    }
}

#[test]
fn a_nan_objective_gradient_leaves_only_the_null_space_damping() {
    for policy in POLICIES {
        let cfg = config(policy);
        let controller = Controller::new(RigidBodyDynamics::new(model()), &cfg).unwrap();
        let mut controller = controller.with_objective(Box::new(NanGradient {
            calls: AtomicUsize::new(0),
        }));
        let allocations = run(&mut controller, 40, |k, r| {
            if fails(k) {
                assert_eq!(
                    r.faults.null_space,
                    Some(ControlError::Diverged {
                        what: "null-space objective (value or gradient)"
                    }),
                    "step {k}"
                );
                assert_eq!(r.objective, 0.0);
                assert!(r.a_z.iter().all(|v| v.is_finite()));
            } else {
                assert!(!r.faults.any(), "step {k}: {:?}", r.faults);
            }
            assert!(r.inner.fallback.is_none(), "{:?}", r.inner);
        });
        assert_eq!(allocations, 0, "{policy:?}");
    }
}

#[test]
fn the_damping_only_null_space_is_minus_k_n_nu() {
    // At a state with velocity, the replaced a_z is exactly -K_n nu
    // (K_n = 2, the default, on every velocity); the objective fails at
    // its first call here.
    let m = model();
    let mut controller = Controller::new(
        RigidBodyDynamics::new(m.clone()),
        &config(FallbackPolicy::Psfl),
    )
    .unwrap()
    .with_objective(Box::new(NanGradient {
        calls: AtomicUsize::new(1),
    }));
    let mut plant = Plant::new(m.clone());
    let mut state = hover_state(&m);
    let desired = ee_sample(&mut plant.dynamics, &state);
    state.nu = DVector::from_fn(m.nv(), |i, _| 0.01 * (i as f64 + 1.0));
    let r = controller
        .step(&state, &Vector6::zeros(), &desired, 1e-3)
        .unwrap();
    assert!(r.faults.null_space.is_some());
    assert_eq!(r.a_z, &state.nu * -2.0);
}

/// A user weighting that fails at every other call: with `Err`, or (with
/// `nan`) by writing NaN and returning `Ok`; `W = I` otherwise.
struct Failing {
    calls: usize,
    nan: bool,
}

impl Weighting for Failing {
    fn apply_inverse(
        &mut self,
        _ctx: &WeightingContext<'_>,
        x: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        let k = self.calls;
        self.calls += 1;
        if !fails(k) {
            return Ok(());
        }
        if self.nan {
            x[(0, 0)] = f64::NAN;
            Ok(())
        } else {
            Err(ControlError::Diverged {
                what: "failing weighting",
            })
        }
    }
}

#[test]
fn a_failing_weighting_resolves_with_the_identity() {
    for nan in [false, true] {
        for policy in POLICIES {
            let cfg = config(policy);
            let mut controller = Controller::new(RigidBodyDynamics::new(model()), &cfg)
                .unwrap()
                .with_weighting(
                    JointWeighting::Custom(Box::new(Failing { calls: 0, nan })),
                    &RedundancySettings::default(),
                )
                .unwrap();
            // The same controller with W = I (the default), stepped at the
            // same states, gives the a_q the failed steps must have.
            let mut identity = Controller::new(RigidBodyDynamics::new(model()), &cfg).unwrap();
            let m = model();
            let mut plant = Plant::new(m.clone());
            let mut state = hover_state(&m);
            let desired = ee_sample(&mut plant.dynamics, &state);
            let push = Vector6::new(3.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for k in 0..30 {
                let expected = identity
                    .step(&state, &push, &desired, 1e-3)
                    .unwrap()
                    .clone();
                let mut outcome = Ok(());
                let n = allocations_in(|| {
                    outcome = controller.step(&state, &push, &desired, 1e-3).map(|_| ());
                });
                outcome.unwrap_or_else(|e| panic!("step {k}: {e}"));
                assert!(k == 0 || n == 0, "step {k}: {n} allocations");
                let r = controller.report();
                if fails(k) {
                    assert!(r.faults.weighting.is_some(), "step {k}: {:?}", r.faults);
                    if !nan {
                        assert_eq!(
                            r.faults.weighting,
                            Some(ControlError::Diverged {
                                what: "failing weighting"
                            })
                        );
                    }
                } else {
                    assert!(!r.faults.any(), "step {k}: {:?}", r.faults);
                }
                // The failing weighting is W = I when it works, so every
                // step matches the identity controller.
                assert_eq!(r.a_q, expected.a_q, "step {k}");
                assert_eq!(r.u, expected.u, "step {k}");
                assert!(r.inner.fallback.is_none());
                let u = r.u.clone();
                state = plant.step(&state, &u, &push, 1e-3);
            }
        }
    }
}
