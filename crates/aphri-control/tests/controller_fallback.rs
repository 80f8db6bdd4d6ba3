//! The inner loop's failure path: whatever the solver returns (an iteration
//! limit, an infeasibility verdict, NaN, an answer outside the box, an
//! `Err`), the step returns `Ok` with an input inside the bounds, says in the
//! report which input it applied and why, and allocates nothing doing so.
#![allow(clippy::unwrap_used, missing_docs)]

mod common;

use aphri_testkit::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;
use aphri_control::{
    ControlError, Controller, ControllerConfig, Fallback, FallbackInput, FallbackPolicy,
    FallbackReason, Formulation, FormulationConfig, FormulationInput, InnerSolution, SolverConfig,
    StepReport, TiltGuardSettings,
};
use aphri_model::RigidBodyDynamics;
use aphri_qp::{
    ActiveSet, ActiveSetSettings, InputQp, InputSolver, QpError, Solution, Solver, SolverKind,
    SolverSettings, Status,
};
use aphri_testkit::plant::{Plant, ee_sample, hover_state, model};
use nalgebra::{DVector, UnitQuaternion, Vector3, Vector6};

/// A saturating push along +x at the EE: beyond the 6.4 N at which holding
/// the home pose against it takes the first rotor to its bound on the
/// bundled model. The controller is not told of it (a measured push is
/// yielded to by the admittance filter), so the outer loop must hold the EE
/// against it.
const PUSH: f64 = 8.0;

fn config(formulation: FormulationConfig, policy: FallbackPolicy) -> ControllerConfig {
    common::qp_config(formulation, policy)
}

/// Runs `steps` closed-loop steps under the push; calls `check` on every
/// report and returns the number of steps whose QP fell back, and the
/// allocations counted after the first step.
fn run(
    controller: &mut Controller<RigidBodyDynamics, Solver>,
    steps: usize,
    mut check: impl FnMut(&StepReport),
) -> (usize, usize) {
    let push = Vector6::new(PUSH, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut fallbacks = 0;
    let allocations =
        common::run_closed_loop(controller, steps, &push, &Vector6::zeros(), |_, report| {
            if report.inner.fallback.is_some() {
                fallbacks += 1;
            }
            check(report);
        });
    (fallbacks, allocations)
}

#[test]
fn an_iteration_limit_falls_back_to_an_input_inside_the_box() {
    let m = model();
    for policy in [
        FallbackPolicy::Psfl,
        FallbackPolicy::Project,
        FallbackPolicy::Hold,
    ] {
        for formulation in FormulationConfig::builtins(&TiltGuardSettings::default()) {
            let mut cfg = config(formulation.clone(), policy);
            cfg.solver = SolverConfig {
                kind: SolverKind::ActiveSet.into(),
                settings: SolverSettings {
                    active_set: ActiveSetSettings {
                        max_iterations: 1,
                        ..Default::default()
                    },
                    ..Default::default()
                },
            };
            let mut controller = Controller::new(RigidBodyDynamics::new(m.clone()), &cfg).unwrap();
            let mut first = true;
            let (fallbacks, allocations) = run(&mut controller, 300, |r| {
                if let Some(Fallback { input, reason }) = r.inner.fallback {
                    if input == FallbackInput::FirstStage {
                        return;
                    }
                    assert!(
                        matches!(
                            reason,
                            FallbackReason::Status {
                                status: Status::IterationLimit,
                                ..
                            }
                        ),
                        "{reason:?}"
                    );
                    let expected = match policy {
                        FallbackPolicy::Psfl => FallbackInput::ClippedFeedbackLinearization,
                        FallbackPolicy::Project => FallbackInput::ProjectedIterate,
                        FallbackPolicy::Hold if first => {
                            FallbackInput::ClippedFeedbackLinearization
                        }
                        FallbackPolicy::Hold => FallbackInput::Previous,
                    };
                    assert_eq!(input, expected, "{policy:?}");
                }
                first = false;
            });
            assert!(
                fallbacks > 0,
                "{formulation:?} / {policy:?}: one iteration never sufficed to fail"
            );
            assert_eq!(allocations, 0, "{formulation:?} / {policy:?}: allocations");
        }
    }
}

/// How [`Faulty`] misbehaves.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    /// Status `Optimal` with a NaN in `u`.
    Nan,
    /// Status `Optimal`, `u` 1 N beyond an upper bound.
    Outside,
    /// Status `Optimal`, `u` 1e-9 beyond an upper bound (within tolerance).
    Rounding,
    /// Status `Infeasible`.
    Infeasible,
    /// Status `IterationLimit` with the iterate scaled out of the box, as a
    /// cycling dual active set leaves it.
    Cycle,
    /// Status `IterationLimit` with a NaN in the iterate.
    NanCycle,
}

/// A user's solver that solves correctly, then breaks its answer.
struct Faulty {
    inner: ActiveSet,
    fault: Fault,
}

impl InputSolver for Faulty {
    fn name(&self) -> &str {
        "faulty"
    }

    fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
        self.inner.setup(n, row_capacity)
    }

    fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
        self.inner.solve(qp, solution)?;
        let last = qp.n() - 4;
        match self.fault {
            Fault::Nan => solution.u[0] = f64::NAN,
            Fault::Outside => solution.u[last] = qp.upper()[last] + 1.0,
            Fault::Rounding => solution.u[last] = qp.upper()[last] + 1e-9,
            Fault::Infeasible => solution.status = Status::Infeasible,
            Fault::Cycle => {
                solution.status = Status::IterationLimit;
                solution.u *= 3.0;
            }
            Fault::NanCycle => {
                solution.status = Status::IterationLimit;
                solution.u[0] = f64::NAN;
            }
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}

fn faulty(fault: Fault) -> Solver {
    Solver::custom(Box::new(Faulty {
        inner: ActiveSet::new(ActiveSetSettings::default()),
        fault,
    }))
}

#[test]
fn a_faulty_solver_never_reaches_the_plant() {
    let m = model();
    for fault in [
        Fault::Nan,
        Fault::Outside,
        Fault::Infeasible,
        Fault::Cycle,
        Fault::NanCycle,
    ] {
        for policy in [
            FallbackPolicy::Psfl,
            FallbackPolicy::Project,
            FallbackPolicy::Hold,
        ] {
            let cfg = config(FormulationConfig::default(), policy);
            let mut controller = Controller::with_solvers(
                RigidBodyDynamics::new(m.clone()),
                &cfg,
                vec![faulty(fault)],
            )
            .unwrap();
            let mut steps = 0;
            let (fallbacks, allocations) = run(&mut controller, 200, |r| {
                let fb = r.inner.fallback.expect("every answer is broken");
                match (fault, fb.reason) {
                    (Fault::Nan, FallbackReason::NotFinite { index: 0 }) => {}
                    (Fault::Outside, FallbackReason::OutsideBounds { excess, .. }) => {
                        assert!((excess - 1.0).abs() < 1e-12, "{excess}");
                    }
                    (
                        Fault::Infeasible,
                        FallbackReason::Status {
                            stage: 0,
                            status: Status::Infeasible,
                        },
                    ) => {}
                    (
                        Fault::Cycle | Fault::NanCycle,
                        FallbackReason::Status {
                            stage: 0,
                            status: Status::IterationLimit,
                        },
                    ) => {}
                    other => panic!("{fault:?}: unexpected {other:?}"),
                }
                // A NaN iterate is never projected (clamping would turn the
                // NaN into a bound), whatever the status said.
                if matches!(fault, Fault::Nan | Fault::NanCycle)
                    && policy == FallbackPolicy::Project
                {
                    assert_eq!(fb.input, FallbackInput::ClippedFeedbackLinearization);
                }
                if fault == Fault::Cycle && policy == FallbackPolicy::Project {
                    assert_eq!(fb.input, FallbackInput::ProjectedIterate);
                }
                assert!(!r.faults.any(), "{:?}", r.faults);
                if policy == FallbackPolicy::Hold && steps > 0 {
                    assert_eq!(fb.input, FallbackInput::Previous);
                }
                steps += 1;
            });
            assert_eq!(fallbacks, 200, "{fault:?} / {policy:?}");
            assert_eq!(allocations, 0, "{fault:?} / {policy:?}: allocations");
        }
    }
}

#[test]
fn the_psfl_fallback_applies_what_the_psfl_solver_would() {
    // With the joint-space formulation and a square G, the PSFL solver's
    // input is u_fl clipped to the box: the fallback of a solver that always
    // fails must give the same inputs, step for step.
    let m = model();
    let mut psfl_cfg = config(FormulationConfig::default(), FallbackPolicy::Psfl);
    psfl_cfg.solver.kind = SolverKind::Psfl.into();
    let mut psfl = Controller::new(RigidBodyDynamics::new(m.clone()), &psfl_cfg).unwrap();
    let mut failing = Controller::with_solvers(
        RigidBodyDynamics::new(m.clone()),
        &config(FormulationConfig::default(), FallbackPolicy::Psfl),
        vec![faulty(Fault::Infeasible)],
    )
    .unwrap();
    let mut plant = Plant::new(m.clone());
    let mut state = hover_state(&m);
    let desired = ee_sample(&mut plant.dynamics, &state);
    let push = Vector6::new(PUSH, 0.0, 0.0, 0.0, 0.0, 0.0);
    let zero = Vector6::zeros();
    let mut saturated = 0;
    for k in 0..300 {
        let a = psfl.step(&state, &zero, &desired, 1e-3).unwrap().clone();
        let b = failing.step(&state, &zero, &desired, 1e-3).unwrap();
        assert_eq!(
            b.inner.fallback.map(|f| f.input),
            Some(FallbackInput::ClippedFeedbackLinearization)
        );
        let scale = 1.0 + a.u.amax();
        assert!(
            (&a.u - &b.u).amax() <= 1e-9 * scale,
            "step {k}: PSFL {} against fallback {}",
            a.u,
            b.u
        );
        if a.inner.active_bounds > 0 {
            saturated += 1;
        }
        state = plant.step(&state, &a.u, &push, 1e-3);
    }
    assert!(saturated > 0, "the push never saturated a rotor");
}

#[test]
fn a_tolerance_sized_violation_is_moved_onto_the_bound_and_reported() {
    let m = model();
    let cfg = config(FormulationConfig::default(), FallbackPolicy::Psfl);
    let mut controller = Controller::with_solvers(
        RigidBodyDynamics::new(m.clone()),
        &cfg,
        vec![faulty(Fault::Rounding)],
    )
    .unwrap();
    let limits = controller.limits().clone();
    let n = limits.input_upper.len();
    let (fallbacks, _) = run(&mut controller, 50, |r| {
        assert!(r.inner.fallback.is_none());
        assert!(
            r.inner.bound_correction > 0.5e-9 && r.inner.bound_correction < 2e-9,
            "{}",
            r.inner.bound_correction
        );
        assert_eq!(r.u[n - 4], limits.input_upper[n - 4]);
    });
    assert_eq!(fallbacks, 0);
}

#[test]
fn a_failed_second_stage_keeps_the_first_stages_input() {
    let m = model();
    let prioritized = FormulationConfig::builtins(&TiltGuardSettings::default())[3].clone();
    assert!(matches!(prioritized, FormulationConfig::Prioritized { .. }));
    let cfg = config(prioritized, FallbackPolicy::Psfl);
    let solvers = vec![
        Solver::ActiveSet(ActiveSet::new(ActiveSetSettings::default())),
        faulty(Fault::Infeasible),
    ];
    let mut controller =
        Controller::with_solvers(RigidBodyDynamics::new(m.clone()), &cfg, solvers).unwrap();
    let (fallbacks, allocations) = run(&mut controller, 100, |r| {
        assert_eq!(
            r.inner.fallback,
            Some(Fallback {
                input: FallbackInput::FirstStage,
                reason: FallbackReason::Status {
                    stage: 1,
                    status: Status::Infeasible,
                },
            })
        );
        assert_eq!(r.inner.status, Status::Optimal);
    });
    assert_eq!(fallbacks, 100);
    assert_eq!(allocations, 0);
}

#[test]
fn an_infeasible_tilt_guard_is_dropped_and_the_input_stays_in_the_box() {
    // Tilted far past a stiff guard: the rows ask for more angular
    // acceleration than the rotors can give, so the QP with them is
    // infeasible; the formulation solves again without them.
    let m = model();
    let guard = TiltGuardSettings {
        enabled: true,
        threshold: 0.05,
        kp: 1e5,
        kd: 0.0,
    };
    for formulation in FormulationConfig::builtins(&guard) {
        let cfg = config(formulation.clone(), FallbackPolicy::Psfl);
        let mut controller = Controller::new(RigidBodyDynamics::new(m.clone()), &cfg).unwrap();
        let limits = controller.limits().clone();
        let mut plant = Plant::new(m.clone());
        let mut state = hover_state(&m);
        state.q.quat_b = UnitQuaternion::from_euler_angles(0.6, 0.0, 0.0);
        let mut desired = ee_sample(&mut plant.dynamics, &state);
        desired.position += Vector3::new(0.0, 0.0, 0.01);
        let report = controller
            .step(&state, &Vector6::zeros(), &desired, 1e-3)
            .unwrap();
        assert!(report.inner.guard_rows > 0, "{formulation:?}");
        assert!(
            report.inner.guard_dropped,
            "{formulation:?}: {:?}",
            report.inner
        );
        assert!(report.inner.fallback.is_none(), "{:?}", report.inner);
        common::assert_inside(&report.u, &limits, &format!("{formulation:?}"));
    }
}

/// A user's formulation that writes only `u` and the overall status, never
/// the fallback field or the stage statuses: every other step its answer
/// lies 1 N above a bound, or (with `by_status`) it says `NumericalFailure`.
struct Alternating {
    step: usize,
    upper: DVector<f64>,
    by_status: bool,
}

impl Formulation<Solver> for Alternating {
    fn name(&self) -> &str {
        "alternating"
    }

    fn stages(&self) -> usize {
        1
    }

    fn row_capacity(&self, _stage: usize) -> usize {
        0
    }

    fn solve(
        &mut self,
        _input: &FormulationInput<'_>,
        _solvers: &mut [Solver],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        out.u.copy_from(&self.upper);
        out.stats.status = Status::Optimal;
        if self.step % 2 == 1 {
            if self.by_status {
                out.stats.status = Status::NumericalFailure;
            } else {
                out.u[0] += 1.0;
            }
        }
        self.step += 1;
        Ok(())
    }
}

#[test]
fn a_fallback_is_reported_for_its_own_step_only() {
    // The report of a good step after a fallback step says no fallback,
    // even from a formulation that never clears the field itself; a
    // failure told by the overall status alone is reported with it.
    let m = model();
    for by_status in [false, true] {
        let cfg = config(FormulationConfig::default(), FallbackPolicy::Psfl);
        let controller = Controller::new(RigidBodyDynamics::new(m.clone()), &cfg).unwrap();
        let upper = controller.limits().input_upper.clone();
        let solvers = vec![Solver::ActiveSet(ActiveSet::new(
            ActiveSetSettings::default(),
        ))];
        let formulation = Alternating {
            step: 0,
            upper,
            by_status,
        };
        let mut controller = controller
            .with_formulation(Box::new(formulation), solvers)
            .unwrap();
        let mut step = 0;
        let (fallbacks, _) = run(&mut controller, 20, |r| {
            assert_eq!(r.inner.fallback.is_some(), step % 2 == 1, "step {step}");
            if let (true, Some(f)) = (by_status, r.inner.fallback) {
                assert_eq!(
                    f.reason,
                    FallbackReason::Status {
                        stage: 0,
                        status: Status::NumericalFailure
                    }
                );
            }
            step += 1;
        });
        assert_eq!(fallbacks, 10);
    }
}

/// When [`Erring`] returns `Err`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ErrWhen {
    Always,
    /// Every third call (the third, the sixth, ...).
    EveryThird,
    /// Every call after five good ones.
    AfterFive,
}

impl ErrWhen {
    fn fails(self, call: usize) -> bool {
        match self {
            Self::Always => true,
            Self::EveryThird => call.is_multiple_of(3),
            Self::AfterFive => call > 5,
        }
    }
}

/// A user's solver that returns `Err` (after scribbling NaN over its
/// solution, as a solve abandoned half way may leave it) on the calls
/// `when` says, and solves correctly on the others.
struct Erring {
    inner: ActiveSet,
    when: ErrWhen,
    calls: usize,
}

/// The error [`Erring`] returns (one that allocates nothing to build).
fn erring_error(call: usize) -> QpError {
    QpError::NotFinite {
        what: "erring solver",
        index: call,
        // Not NaN, so that the report's copy compares equal.
        value: f64::INFINITY,
    }
}

impl InputSolver for Erring {
    fn name(&self) -> &str {
        "erring"
    }

    fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
        self.inner.setup(n, row_capacity)
    }

    fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
        self.calls += 1;
        if self.when.fails(self.calls) {
            solution.u.fill(f64::NAN);
            return Err(erring_error(self.calls));
        }
        self.inner.solve(qp, solution)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}

fn erring(when: ErrWhen) -> Solver {
    Solver::custom(Box::new(Erring {
        inner: ActiveSet::new(ActiveSetSettings::default()),
        when,
        calls: 0,
    }))
}

#[test]
fn a_solver_err_falls_back_under_every_policy() {
    let m = model();
    for when in [ErrWhen::Always, ErrWhen::EveryThird, ErrWhen::AfterFive] {
        for policy in [
            FallbackPolicy::Psfl,
            FallbackPolicy::Project,
            FallbackPolicy::Hold,
        ] {
            let cfg = config(FormulationConfig::default(), policy);
            let mut controller = Controller::with_solvers(
                RigidBodyDynamics::new(m.clone()),
                &cfg,
                vec![erring(when)],
            )
            .unwrap();
            // One solve per step (the default tilt guard is off), so step k
            // is call k + 1.
            let mut step = 0;
            let mut applied_before = false;
            let (fallbacks, allocations) = run(&mut controller, 100, |r| {
                let call = step + 1;
                if when.fails(call) {
                    let fb = r.inner.fallback.expect("an Err falls back");
                    assert_eq!(fb.reason, FallbackReason::Error { stage: 0 }, "{when:?}");
                    assert_eq!(
                        r.faults.inner,
                        Some(ControlError::Qp(erring_error(call))),
                        "{when:?} / {policy:?}: the report names the error"
                    );
                    // An Err leaves no iterate: project acts as psfl.
                    let expected = match policy {
                        FallbackPolicy::Hold if applied_before => FallbackInput::Previous,
                        _ => FallbackInput::ClippedFeedbackLinearization,
                    };
                    assert_eq!(fb.input, expected, "{when:?} / {policy:?} step {step}");
                } else {
                    assert_eq!(r.inner.fallback, None, "{when:?} step {step}");
                    assert_eq!(r.faults.inner, None);
                }
                assert!(r.faults.reference.is_none() && r.faults.weighting.is_none());
                applied_before = true;
                step += 1;
            });
            let expected = (1..=100).filter(|&c| when.fails(c)).count();
            assert_eq!(fallbacks, expected, "{when:?} / {policy:?}");
            assert_eq!(allocations, 0, "{when:?} / {policy:?}: allocations");
        }
    }
}

#[test]
fn a_solver_err_in_either_stage_of_prioritized_falls_back() {
    let m = model();
    let prioritized = FormulationConfig::builtins(&TiltGuardSettings::default())[3].clone();
    assert!(matches!(prioritized, FormulationConfig::Prioritized { .. }));
    for policy in [
        FallbackPolicy::Psfl,
        FallbackPolicy::Project,
        FallbackPolicy::Hold,
    ] {
        let good = || Solver::ActiveSet(ActiveSet::new(ActiveSetSettings::default()));
        // Stage 2 fails: stage 1's input, as for a failed stage-2 status.
        let cfg = config(prioritized.clone(), policy);
        let solvers = vec![good(), erring(ErrWhen::EveryThird)];
        let mut controller =
            Controller::with_solvers(RigidBodyDynamics::new(m.clone()), &cfg, solvers).unwrap();
        let mut step = 0;
        let (fallbacks, allocations) = run(&mut controller, 60, |r| {
            if ErrWhen::EveryThird.fails(step + 1) {
                assert_eq!(
                    r.inner.fallback,
                    Some(Fallback {
                        input: FallbackInput::FirstStage,
                        reason: FallbackReason::Error { stage: 1 },
                    })
                );
                assert_eq!(r.inner.stage_status[0], Status::Optimal);
                assert_eq!(
                    r.faults.inner,
                    Some(ControlError::Qp(erring_error(step + 1)))
                );
            } else {
                assert_eq!(r.inner.fallback, None, "step {step}");
                assert_eq!(r.faults.inner, None);
            }
            step += 1;
        });
        assert_eq!(fallbacks, 20, "{policy:?}");
        assert_eq!(allocations, 0, "{policy:?}");

        // Stage 1 fails: the policy's input, and stage 2 is not solved.
        let solvers = vec![erring(ErrWhen::Always), good()];
        let mut controller =
            Controller::with_solvers(RigidBodyDynamics::new(m.clone()), &cfg, solvers).unwrap();
        let mut step = 0;
        let (fallbacks, _) = run(&mut controller, 20, |r| {
            let fb = r.inner.fallback.expect("stage 1 always fails");
            assert_eq!(fb.reason, FallbackReason::Error { stage: 0 });
            assert_ne!(fb.input, FallbackInput::FirstStage);
            assert_eq!(r.inner.stage_status, [Status::Unsolved; 2]);
            assert_eq!(
                r.faults.inner,
                Some(ControlError::Qp(erring_error(step + 1)))
            );
            step += 1;
        });
        assert_eq!(fallbacks, 20);
    }
}

/// A user's formulation that returns `Err` itself at every other step (a
/// plug-in's failure, not a solver's).
struct FailingFormulation {
    step: usize,
}

impl Formulation<Solver> for FailingFormulation {
    fn name(&self) -> &str {
        "failing"
    }

    fn stages(&self) -> usize {
        1
    }

    fn row_capacity(&self, _stage: usize) -> usize {
        0
    }

    fn solve(
        &mut self,
        input: &FormulationInput<'_>,
        _solvers: &mut [Solver],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        self.step += 1;
        if self.step.is_multiple_of(2) {
            out.u.fill(f64::NAN);
            return Err(ControlError::Diverged {
                what: "failing formulation",
            });
        }
        // Otherwise the middle of the box, which is a valid answer.
        for i in 0..out.u.len() {
            out.u[i] = 0.5 * (input.limits.input_lower[i] + input.limits.input_upper[i]);
        }
        out.stats.status = Status::Optimal;
        Ok(())
    }
}

#[test]
fn a_formulation_err_falls_back_under_every_policy() {
    let m = model();
    for policy in [
        FallbackPolicy::Psfl,
        FallbackPolicy::Project,
        FallbackPolicy::Hold,
    ] {
        let cfg = config(FormulationConfig::default(), policy);
        let controller = Controller::new(RigidBodyDynamics::new(m.clone()), &cfg).unwrap();
        let solvers = vec![Solver::ActiveSet(ActiveSet::new(
            ActiveSetSettings::default(),
        ))];
        let mut controller = controller
            .with_formulation(Box::new(FailingFormulation { step: 0 }), solvers)
            .unwrap();
        let mut step = 0;
        let (fallbacks, _) = run(&mut controller, 20, |r| {
            if step % 2 == 1 {
                assert_eq!(
                    r.inner.fallback.map(|f| f.reason),
                    Some(FallbackReason::Error { stage: 0 })
                );
                assert_eq!(
                    r.faults.inner,
                    Some(ControlError::Diverged {
                        what: "failing formulation"
                    })
                );
                if policy == FallbackPolicy::Hold {
                    assert_eq!(r.inner.fallback.unwrap().input, FallbackInput::Previous);
                }
            } else {
                assert_eq!(r.inner.fallback, None);
                assert!(!r.faults.any());
            }
            step += 1;
        });
        assert_eq!(fallbacks, 10, "{policy:?}");
    }
}
