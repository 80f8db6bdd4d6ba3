//! Closed-loop runs of the simulator: hover, divergence as a result,
//! reproducibility, and no allocation per step.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_control::{Controller, ControllerConfig};
use aphri_model::{RigidBodyDynamics, State};
use aphri_sim::simulation::ee_at_rest;
use aphri_sim::{
    EeState, Hold, HumanInput, PlantSettings, RunSettings, RunStatus, Simulation, StopReason,
};
use aphri_testkit::plant::{hover_state, model};
use aphri_testkit::{CountingAllocator, allocations_in};
use nalgebra::{Vector3, Vector6};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// A push along `x_W` between `start` and `end`.
struct Push {
    force: f64,
    start: f64,
    end: f64,
}

impl HumanInput for Push {
    fn wrench(&mut self, t: f64, _ee: &EeState) -> Vector6<f64> {
        if t >= self.start && t < self.end {
            Vector6::new(self.force, 0.0, 0.0, 0.0, 0.0, 0.0)
        } else {
            Vector6::zeros()
        }
    }
}

fn simulation(push: Push, plant: PlantSettings, settings: RunSettings) -> Simulation<Push, Hold> {
    simulation_from(
        push,
        plant,
        settings,
        hover_state(&model()),
        &ControllerConfig::default(),
    )
}

fn simulation_from(
    push: Push,
    plant: PlantSettings,
    settings: RunSettings,
    initial: State,
    config: &ControllerConfig,
) -> Simulation<Push, Hold> {
    let m = model();
    let mut dynamics = RigidBodyDynamics::new(m.clone());
    let hold = Hold(ee_at_rest(&mut dynamics, &initial).unwrap());
    let controller = Controller::new(dynamics, config).unwrap();
    Simulation::new(&m, &plant, controller, initial, push, hold, settings).unwrap()
}

/// Largest distance of the base from its start over the recording.
fn base_drift(sim: &Simulation<Push, Hold>, initial: &State) -> f64 {
    let rec = sim.recording();
    let mut worst: f64 = 0.0;
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        for v in rec.column(&format!("p_b_{axis}[m]")).unwrap() {
            worst = worst.max((v - initial.q.p_b[i]).abs());
        }
    }
    worst
}

fn no_push() -> Push {
    Push {
        force: 0.0,
        start: 0.0,
        end: 0.0,
    }
}

/// At an equilibrium of the controller's null-space objectives (here: none)
/// the nominal plant with ideal actuators holds its pose.
#[test]
fn hover_holds_its_pose_for_ten_seconds() {
    let initial = hover_state(&model());
    let mut config = ControllerConfig::default();
    config.null_space.objectives.clear();
    let mut sim = simulation_from(
        no_push(),
        PlantSettings::default(),
        RunSettings::default(),
        initial.clone(),
        &config,
    );
    let r = sim.run();
    assert_eq!(r.status, RunStatus::Completed, "{:?}", r.reason);
    assert_eq!(r.steps, 10_000);
    let worst = base_drift(&sim, &initial);
    let s = sim.summary();
    eprintln!("hover: worst base drift {worst:e} m, summary {s:?}");
    assert!(worst < 1e-9, "base drift {worst:e} m");
    assert!(s.max_sq_error < 1e-18);
    // The recorded EE orientation holds too: the bundled EE frame sits at a
    // rotation of pi, where a rotation vector (or a quaternion without a
    // sign rule) flips between rows.
    let rec = sim.recording();
    for axis in ["w", "x", "y", "z"] {
        let col: Vec<f64> = rec.column(&format!("ee_q{axis}[1]")).unwrap().collect();
        let first = col[0];
        let spread = col.iter().map(|v| (v - first).abs()).fold(0.0, f64::max);
        assert!(spread < 1e-12, "ee_q{axis} varies by {spread}");
    }
}

/// The default objectives (joints mid-range, tilt zero) have their
/// equilibrium at the joints' mid-range, not at the home configuration: from
/// home the arm moves toward mid-range and the base moves under the held EE.
#[test]
fn hover_with_the_default_objectives_holds_at_their_equilibrium_and_drifts_from_home() {
    let m = model();
    let mut mid = hover_state(&m);
    mid.q.q_a.fill(0.0);
    let config = ControllerConfig::default();
    let mut sim = simulation_from(
        no_push(),
        PlantSettings::default(),
        RunSettings::default(),
        mid.clone(),
        &config,
    );
    assert_eq!(sim.run().status, RunStatus::Completed);
    let at_mid = base_drift(&sim, &mid);
    let home = hover_state(&m);
    let mut sim = simulation_from(
        no_push(),
        PlantSettings::default(),
        RunSettings::default(),
        home.clone(),
        &config,
    );
    assert_eq!(sim.run().status, RunStatus::Completed);
    let from_home = base_drift(&sim, &home);
    eprintln!("base drift: {at_mid:e} m from mid-range, {from_home:e} m from home");
    assert!(at_mid < 1e-9, "drift at mid-range {at_mid:e} m");
    assert!(from_home > 1e-3, "drift from home {from_home:e} m");
}

#[test]
fn a_push_far_beyond_the_actuators_ends_unstable_with_a_reason() {
    let push = Push {
        force: 400.0,
        start: 0.5,
        end: 3.0,
    };
    let settings = RunSettings {
        duration: 5.0,
        ..RunSettings::default()
    };
    let mut sim = simulation(push, PlantSettings::default(), settings);
    let r = sim.run();
    assert_eq!(r.status, RunStatus::Unstable);
    let reason = r.reason.clone().unwrap();
    eprintln!("stopped at {} s: {reason}", r.time);
    assert!(r.time > 0.5 && r.time < 5.0);
    assert!(matches!(
        reason,
        StopReason::Tilt { .. } | StopReason::EeDistance { .. } | StopReason::NonFiniteState(_)
    ));
    // Everything recorded until then is kept, and finite.
    let rec = sim.recording();
    assert_eq!(rec.len(), r.steps);
    for i in 0..rec.len() {
        assert!(rec.row(i).iter().all(|v| v.is_finite()), "row {i}");
    }
    let s = sim.summary();
    assert_eq!(s.status, RunStatus::Unstable);
    assert!(!s.reason.is_empty());
}

fn noisy_csv(seed: u64) -> Vec<u8> {
    let mut plant = PlantSettings::default();
    plant.noise.position = 1e-3;
    plant.noise.attitude = 1e-3;
    plant.noise.force = 0.5;
    plant.rotors.lag = true;
    let settings = RunSettings {
        duration: 0.5,
        seed,
        ..RunSettings::default()
    };
    let push = Push {
        force: 5.0,
        start: 0.1,
        end: 0.3,
    };
    let mut sim = simulation(push, plant, settings);
    let r = sim.run();
    assert_eq!(r.status, RunStatus::Completed);
    let mut out = Vec::new();
    sim.recording().write_csv(&mut out).unwrap();
    out
}

#[test]
fn the_same_seed_gives_the_same_csv_another_seed_another_run() {
    let a = noisy_csv(11);
    let b = noisy_csv(11);
    let c = noisy_csv(12);
    assert!(a == b, "same seed, different CSV");
    assert!(a != c, "different seeds, same CSV");
}

/// A run longer than the rows kept in memory: the streamed log has every
/// row, the memory a uniform subset of them, never more than it was given.
#[test]
fn a_run_longer_than_the_memory_streams_every_row_and_keeps_a_bounded_subset() {
    let settings = RunSettings {
        duration: 0.5,
        ..RunSettings::default()
    };
    let push = Push {
        force: 3.0,
        start: 0.1,
        end: 0.2,
    };
    let mut sim = simulation(push, PlantSettings::default(), settings);
    sim.keep_rows(64);
    let path = std::env::temp_dir().join(format!("aphri-sim-stream-{}.csv", std::process::id()));
    sim.log_to_file(&path).unwrap();
    let r = sim.run();
    assert_eq!(r.status, RunStatus::Completed);
    assert_eq!(sim.finish_log().unwrap(), Some(500));
    let rec = sim.recording();
    assert_eq!(rec.capacity(), 64);
    assert_eq!(rec.stride(), 8);
    assert_eq!(rec.len(), 500_usize.div_ceil(8));
    let text = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let table = aphri_testkit::csv::Table::parse(&text, "stream.csv");
    assert_eq!(table.header, rec.names());
    let lines = table.numbers();
    assert_eq!(lines.len(), 500);
    for i in 0..rec.len() {
        let streamed = &lines[i * 8];
        assert_eq!(
            streamed,
            rec.row(i),
            "kept row {i} is streamed row {}",
            i * 8
        );
    }
    // The summary counts every step, not only the rows kept.
    assert_eq!(sim.summary().steps, 500);
}

/// The tilt that stops a run is the summary's peak: both see the same
/// states.
#[test]
fn the_peak_tilt_is_the_tilt_that_stopped_the_run() {
    let push = Push {
        force: 400.0,
        start: 0.5,
        end: 3.0,
    };
    let settings = RunSettings {
        duration: 5.0,
        ..RunSettings::default()
    };
    let mut sim = simulation(push, PlantSettings::default(), settings);
    let r = sim.run();
    let Some(StopReason::Tilt { deg }) = r.reason else {
        panic!("expected a tilt stop, got {:?}", r.reason);
    };
    assert!(deg > 60.0);
    assert_eq!(sim.summary().peak_tilt_deg, deg);
}

#[test]
fn a_step_allocates_nothing() {
    let mut plant = PlantSettings::default();
    plant.rotors.lag = true;
    plant.noise.position = 1e-3;
    let push = Push {
        force: 12.0,
        start: 0.05,
        end: 0.2,
    };
    let settings = RunSettings {
        duration: 0.3,
        ..RunSettings::default()
    };
    let mut sim = simulation(push, plant, settings);
    // Streaming the log included; past the rows kept in memory included.
    sim.log_to(Box::new(std::io::sink()), "sink".into())
        .unwrap();
    sim.keep_rows(16);
    for _ in 0..10 {
        sim.step();
    }
    let n = allocations_in(|| {
        for _ in 0..200 {
            assert!(sim.step().is_none());
        }
    });
    assert_eq!(n, 0, "{n} allocations in 200 steps");
    let _ = Vector3::<f64>::zeros();
}
