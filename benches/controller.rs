//! One full controller step on the bundled 9-DoF model, from state in to
//! inputs out, on the states of a recorded closed-loop run (hover, then a
//! 7 N push at the EE that saturates rotors), with the active-set solver.
//!
//! All in the group `controller`:
//! - `step-qp`: the shortcut off, so that every step builds and solves its QP
//!   (the saturated steps included); goal 3 us median, 6 us p99;
//! - `step-shortcut`: only the steps of the default configuration that take
//!   the feedback-linearization shortcut (no QP), timed one by one;
//! - `step-mix`: the default configuration over the whole recorded run, the
//!   mix of shortcut and QP steps that a closed loop sees;
//! - `terms` (the dynamics terms alone) and `qp` (the inner-loop solves alone
//!   on the same run), so that the controller's own share of `step-qp` is
//!   `step-qp - terms - qp`;
//! - `step-prioritized`: the two-stage formulation (shortcut on), as a mix.
//!
//! The controller is reset at the start of every pass over the run, so each
//! pass repeats the recorded closed loop. After each step function the bench
//! prints the per-step median and p99 from single-step timings (criterion
//! reports means and medians of batches, not tails).
#![allow(clippy::unwrap_used, missing_docs)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use aphri::control::inner::FormulationConfig;
use aphri::control::inner::feedback_linearization::ShortcutSettings;
use aphri::control::{Controller, ControllerConfig, TrajectorySample};
use aphri::model::{Dynamics, RigidBodyDynamics, State};
use aphri::qp::{InputQp, InputSolver, Solution, Solver, SolverKind, SolverSettings};
use aphri_testkit::plant::{Plant, ee_sample, hover_state, model};
use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, criterion_group, criterion_main};
use nalgebra::Vector6;

struct Run {
    states: Vec<(State, Vector6<f64>)>,
    qps: Vec<InputQp>,
    desired: TrajectorySample,
}

/// 2 s at 1 kHz: 0.5 s hover, 0.5 s of a 7 N push along x, 1 s recovery.
fn record(config: &ControllerConfig) -> Run {
    let m = model();
    let mut controller = Controller::new(RigidBodyDynamics::new(m.clone()), config).unwrap();
    let mut plant = Plant::new(m.clone());
    let mut state = hover_state(&m);
    let desired = ee_sample(&mut plant.dynamics, &state);
    let mut states = Vec::new();
    let mut qps = Vec::new();
    let mut saturated = 0;
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let push = if (0.5..1.0).contains(&t) { 7.0 } else { 0.0 };
        let w_h = Vector6::new(push, 0.0, 0.0, 0.0, 0.0, 0.0);
        let report = controller.step(&state, &w_h, &desired, 1e-3).unwrap();
        saturated += usize::from(report.inner.active_bounds > 0);
        let u = report.u.clone();
        qps.push(controller.last_qp(0).unwrap().clone());
        states.push((state.clone(), w_h));
        state = plant.step(&state, &u, &w_h, 1e-3);
    }
    eprintln!("recorded 2000 steps, {saturated} with active bounds");
    Run {
        states,
        qps,
        desired,
    }
}

/// Which steps of a pass a bench times.
#[derive(Clone, Copy, PartialEq)]
enum Steps {
    /// Every step.
    All,
    /// The steps that take the shortcut.
    Shortcut,
}

/// One step of the pass, advancing `k` (and resetting the controller when
/// a pass starts); returns its duration and whether it took the shortcut.
fn timed_step(
    controller: &mut Controller<RigidBodyDynamics, Solver>,
    run: &Run,
    k: &mut usize,
) -> (Duration, bool) {
    if *k == 0 {
        controller.reset();
    }
    let (state, w_h) = &run.states[*k];
    *k = (*k + 1) % run.states.len();
    let start = Instant::now();
    let report = controller
        .step(black_box(state), w_h, &run.desired, 1e-3)
        .unwrap();
    let elapsed = start.elapsed();
    black_box(report.u[0]);
    (elapsed, report.inner.shortcut)
}

fn bench_step(
    group: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    config: &ControllerConfig,
    steps: Steps,
    run: &Run,
) {
    let m = model();
    let mut controller = Controller::new(RigidBodyDynamics::new(m), config).unwrap();
    let mut k = 0;
    match steps {
        Steps::All => group.bench_function(name, |b| {
            b.iter(|| {
                if k == 0 {
                    controller.reset();
                }
                let (state, w_h) = &run.states[k];
                k = (k + 1) % run.states.len();
                black_box(
                    controller
                        .step(black_box(state), w_h, &run.desired, 1e-3)
                        .unwrap()
                        .u[0],
                )
            })
        }),
        Steps::Shortcut => group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut timed = 0;
                while timed < iters {
                    let (elapsed, shortcut) = timed_step(&mut controller, run, &mut k);
                    if shortcut {
                        total += elapsed;
                        timed += 1;
                    }
                }
                total
            })
        }),
    };
    // The tail, from five passes of single-step timings.
    let mut times = Vec::with_capacity(5 * run.states.len());
    let mut shortcut_steps = 0;
    let mut k = 0;
    for _ in 0..5 * run.states.len() {
        let (elapsed, shortcut) = timed_step(&mut controller, run, &mut k);
        shortcut_steps += usize::from(shortcut);
        if steps == Steps::All || shortcut {
            times.push(elapsed.as_nanos());
        }
    }
    times.sort_unstable();
    let at = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    eprintln!(
        "{name}: per step median {} ns, p99 {} ns over {} timed steps ({} of {} steps took the shortcut)",
        at(0.5),
        at(0.99),
        times.len(),
        shortcut_steps,
        5 * run.states.len()
    );
}

fn benches(c: &mut Criterion) {
    let config = ControllerConfig::default();
    let always_qp = ControllerConfig {
        shortcut: ShortcutSettings { enabled: false },
        ..Default::default()
    };
    // Recorded without the shortcut, so that every step leaves its QP.
    let run = record(&always_qp);

    let mut group = c.benchmark_group("controller");
    bench_step(&mut group, "step-qp", &always_qp, Steps::All, &run);
    bench_step(&mut group, "step-shortcut", &config, Steps::Shortcut, &run);
    bench_step(&mut group, "step-mix", &config, Steps::All, &run);

    let m = model();
    let mut dynamics = RigidBodyDynamics::new(m.clone());
    let mut terms = dynamics.new_terms();
    let mut k = 0;
    group.bench_function("terms", |b| {
        b.iter(|| {
            let (state, _) = &run.states[k];
            k = (k + 1) % run.states.len();
            dynamics
                .terms(black_box(&state.q), &state.nu, &mut terms)
                .unwrap();
            black_box(terms.mass[(0, 0)])
        })
    });

    let mut solver = Solver::with_setup(
        SolverKind::ActiveSet,
        &SolverSettings::default(),
        m.dims().n_u(),
        run.qps[0].row_capacity(),
    )
    .unwrap();
    let mut solution = Solution::new(m.dims().n_u(), run.qps[0].row_capacity());
    let mut k = 0;
    group.bench_function("qp", |b| {
        b.iter(|| {
            let qp = &run.qps[k];
            k = (k + 1) % run.qps.len();
            solver.solve(black_box(qp), &mut solution).unwrap();
            black_box(solution.u[0])
        })
    });

    let prioritized = ControllerConfig {
        formulation: FormulationConfig::Prioritized {
            stage1_weights: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            mu1: 1e-3,
            mu2: 1e-3,
            hold_tolerance: 1e-6,
            tilt_guard: Default::default(),
            joint_limits: Default::default(),
            regularization: 0.0,
        },
        ..Default::default()
    };
    let run = record(&prioritized);
    bench_step(
        &mut group,
        "step-prioritized",
        &prioritized,
        Steps::All,
        &run,
    );
    group.finish();
}

criterion_group!(controller, benches);
criterion_main!(controller);
