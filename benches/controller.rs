//! One full controller step on the bundled 9-DoF model, from state in to
//! inputs out, on the states of a recorded closed-loop run (hover, then a
//! 7 N push at the EE that saturates rotors), with the active-set solver.
//!
//! `step` is the whole step with the default configuration, in which the
//! steps that do not saturate take the feedback-linearization shortcut (no
//! QP); `step-qp` has the shortcut off, so that every step builds and solves
//! its QP. `terms` is the dynamics terms alone and `qp` the inner-loop solves
//! alone on the same run, so that the controller's own share of `step-qp` is
//! `step-qp - terms - qp`. `step-prioritized` is the two-stage formulation
//! (shortcut on).
#![allow(clippy::unwrap_used, missing_docs)]

#[path = "../tests/controller_common/mod.rs"]
mod controller_common;

use std::hint::black_box;

use aphri::control::inner::FormulationConfig;
use aphri::control::inner::feedback_linearization::ShortcutSettings;
use aphri::control::{Controller, ControllerConfig, TrajectorySample};
use aphri::model::{Dynamics, RigidBodyDynamics, State};
use aphri::qp::{InputQp, InputSolver, Solution, Solver, SolverKind, SolverSettings};
use controller_common::{Plant, ee_sample, hover_state, model};
use criterion::{Criterion, criterion_group, criterion_main};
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

fn bench_step(c: &mut Criterion, name: &str, config: &ControllerConfig, run: &Run) {
    let m = model();
    let mut controller = Controller::new(RigidBodyDynamics::new(m), config).unwrap();
    let shortcut = run
        .states
        .iter()
        .filter(|(state, w_h)| {
            let report = controller.step(state, w_h, &run.desired, 1e-3).unwrap();
            report.inner.shortcut
        })
        .count();
    eprintln!(
        "{name}: {shortcut} of {} steps take the shortcut",
        run.states.len()
    );
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (state, w_h) = &run.states[k];
            k = (k + 1) % run.states.len();
            black_box(
                controller
                    .step(black_box(state), w_h, &run.desired, 1e-3)
                    .unwrap()
                    .u[0],
            )
        })
    });
}

fn benches(c: &mut Criterion) {
    let config = ControllerConfig::default();
    let always_qp = ControllerConfig {
        shortcut: ShortcutSettings { enabled: false },
        ..Default::default()
    };
    // Recorded without the shortcut, so that every step leaves its QP.
    let run = record(&always_qp);

    bench_step(c, "step", &config, &run);
    bench_step(c, "step-qp", &always_qp, &run);

    let m = model();
    let mut dynamics = RigidBodyDynamics::new(m.clone());
    let mut terms = dynamics.new_terms();
    let mut k = 0;
    c.bench_function("terms", |b| {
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
    c.bench_function("qp", |b| {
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
            regularization: 0.0,
        },
        ..Default::default()
    };
    let run = record(&prioritized);
    bench_step(c, "step-prioritized", &prioritized, &run);
}

criterion_group!(controller, benches);
criterion_main!(controller);
