//! The simulator on the shipped `experiments/scenarios/pulses.toml` (the
//! Table I pulse train: five 1 s pulses along x_W, joint stops on, ideal
//! rotors, 1 kHz control, 2 kHz RK4, active-set solver), run for 20 s.
//! Group `simulator`:
//! - `run-20s`: the whole run, recording every step (goal: at least 100x
//!   faster than real time, i.e. under 200 ms);
//! - `run-20s-unrecorded`: the same without recording (recording must cost
//!   under 10 %);
//! - `control-period`: one control step and its two physics steps;
//! - `rk4-step`: one RK4 step of the plant (four derivatives);
//! - `derivative`: one derivative of the plant (rotor forces, ABA with the
//!   wrench at the EE).
#![allow(clippy::unwrap_used, missing_docs)]

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use aphri::sim::{
    Desired, Human, Integrator, Plant, PlantSettings, PlantState, Rk4, RunStatus, Scenario,
    Simulation,
};
use aphri_testkit::plant::{hover_state, model};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Vector6};

fn simulation(record: bool) -> Simulation<Human, Desired> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenarios/pulses.toml");
    let mut scenario = Scenario::from_file(&path).unwrap();
    scenario.spec.duration = 20.0;
    scenario.spec.record.enabled = record;
    scenario.build().unwrap()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulator");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for (id, record) in [("run-20s", true), ("run-20s-unrecorded", false)] {
        g.bench_function(id, |b| {
            b.iter_batched(
                || simulation(record),
                |mut sim| {
                    let r = sim.run();
                    assert_eq!(r.status, RunStatus::Completed);
                    black_box(r)
                },
                criterion::BatchSize::PerIteration,
            )
        });
    }
    {
        // Steps of one run, timed in stretches; when the run ends, the next
        // one is built outside the timing.
        let mut sim = simulation(false);
        for _ in 0..2000 {
            sim.step();
        }
        g.bench_function("control-period", |b| {
            b.iter_custom(|iters| {
                let mut timed = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    let start = Instant::now();
                    let mut ended = false;
                    while left > 0 && !ended {
                        ended = sim.step().is_some();
                        left -= 1;
                    }
                    timed += start.elapsed();
                    if ended {
                        sim = simulation(false);
                    }
                }
                timed
            })
        });
    }
    let m = model();
    let mut plant = Plant::new(&m, &PlantSettings::default()).unwrap();
    let mut u = DVector::from_element(9, m.total_mass() * 9.81 / 6.0 / 0.95);
    u[6] = 0.3;
    plant.command(&u);
    plant.set_human_wrench(&Vector6::new(5.0, 0.0, 0.0, 0.0, 0.0, 0.0));
    let mut x = PlantState {
        rigid: hover_state(&m),
        rotor_speed: DVector::zeros(6),
    };
    let start = x.clone();
    let mut rk = Rk4::new(&x);
    g.bench_function("rk4-step", |b| {
        b.iter(|| {
            rk.step(&mut plant, &mut x, 5e-4).unwrap();
            if x.rigid.q.p_b.norm() > 10.0 {
                x = start.clone();
            }
        })
    });
    let mut acc = DVector::zeros(9);
    let mut rate = DVector::zeros(6);
    g.bench_function("derivative", |b| {
        b.iter(|| {
            plant
                .derivative(black_box(&start), &mut acc, &mut rate)
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
