//! `aphri control --stdio`, the co-simulation bridge: a Rust test plays the
//! plant (aphri-sim's own plant and RK4, outside the simulator's loop)
//! through the JSON protocol, and the run matches the simulator's; malformed
//! lines are answered with an error line and the controller keeps its state.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use aphri::model::State;
use aphri::sim::human::EeState;
use aphri::sim::{HumanInput, Integrator, Plant, PlantState, Rk4, Scenario};
use nalgebra::{DVector, Vector6};
use serde_json::{Value, json};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A scenario with a 6 N pulse (saturating some rotors) and rotor lag.
fn scenario(dir: &Path) -> PathBuf {
    let model = Path::new(ROOT).join("models/hexarotor_arm.toml");
    let text = format!(
        "model = \"{}\"\nduration = 1.2\n\
         [human]\nkind = \"pulse-train\"\namplitude = 6.0\ndirection = [1.0, 0.0, 0.0]\n\
         start = 0.2\nwidth = 0.5\ngap = 1.0\ncount = 1\n\
         [plant.rotors]\nlag = true\n\
         [controller.supervisor.region]\nkind = \"sphere\"\ncenter = [0.46, 0.0, 1.02]\nradius = 0.5\n\
         [controller.supervisor.stiffness]\nkind = \"constant\"\nk = 500.0\n",
        model.display()
    );
    let path = dir.join("bridge.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aphri-bridge-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

struct Bridge {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Bridge {
    fn start(scenario: &Path) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_aphri"))
            .args(["control", "--stdio"])
            .arg(scenario)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        Self {
            child,
            stdin,
            stdout,
        }
    }

    fn ask(&mut self, line: &str) -> Value {
        writeln!(self.stdin, "{line}").unwrap();
        self.stdin.flush().unwrap();
        let mut answer = String::new();
        self.stdout.read_line(&mut answer).unwrap();
        serde_json::from_str(&answer).unwrap_or_else(|e| panic!("bad answer {answer:?}: {e}"))
    }

    fn finish(self) -> std::process::ExitStatus {
        let Bridge {
            mut child, stdin, ..
        } = self;
        drop(stdin);
        child.wait().unwrap()
    }
}

fn request(t: f64, s: &State, w_h: &Vector6<f64>) -> String {
    let q = s.q.quat_b.as_ref();
    let n_a = s.q.q_a.len();
    json!({
        "t": t,
        "state": {
            "p_b": s.q.p_b.as_slice(),
            "quat_b": [q.w, q.i, q.j, q.k],
            "q_a": s.q.q_a.as_slice(),
            "v_b": &s.nu.as_slice()[0..3],
            "omega_b": &s.nu.as_slice()[3..6],
            "dq_a": &s.nu.as_slice()[6..6 + n_a],
        },
        "w_h": w_h.as_slice(),
    })
    .to_string()
}

/// Plays the plant of `scenario` through the bridge; every `garbage_every`
/// steps (0: never) a malformed line goes first and must get an error line.
/// Returns the EE positions at each control step.
fn play(path: &Path, garbage_every: usize) -> Vec<[f64; 3]> {
    let scenario = Scenario::from_file(path).unwrap();
    let model = scenario.load_model().unwrap();
    let initial = scenario.initial_state(&model).unwrap();
    let mut human = scenario.human(nalgebra::Vector3::zeros()).unwrap();
    let mut plant = Plant::new(&model, &scenario.spec.plant).unwrap();
    let mut x = PlantState {
        rigid: initial,
        rotor_speed: DVector::zeros(model.n_p()),
    };
    let mut rk = Rk4::new(&x);
    let settings = scenario.run_settings();
    let substeps = settings.validate().unwrap();
    let h = 1.0 / settings.physics_rate;
    let garbage = [
        "not json",
        "{\"t\": 0.1}",
        "{\"t\": 0.1, \"state\": {}, \"w_h\": [0,0,0,0,0,0]}",
        "{\"t\": 0.1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[2,0,0,0],\"q_a\":[0,0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0,0,0,0]}",
        "{\"t\": 0.1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[1,0,0,0],\"q_a\":[0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0,0,0,0]}",
        "{\"t\": 0.1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[1,0,0,0],\"q_a\":[0,0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0]}",
        "{\"t\": 0.1, \"extra\": 1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[1,0,0,0],\"q_a\":[0,0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0,0,0,0]}",
    ];
    let mut bridge = Bridge::start(path);
    let mut track = Vec::new();
    for k in 0..settings.control_steps() {
        let t = k as f64 / settings.control_rate;
        if garbage_every > 0 && k % garbage_every == 0 {
            let bad = garbage[(k / garbage_every) % garbage.len()];
            let answer = bridge.ask(bad);
            let message = answer["error"]
                .as_str()
                .unwrap_or_else(|| panic!("{bad}: {answer}"));
            assert!(message.starts_with("line "), "{message}");
        }
        let ee: EeState = plant.ee_state(&x.rigid).unwrap();
        track.push([ee.position.x, ee.position.y, ee.position.z]);
        let w_h = human.wrench(t, &ee);
        let answer = bridge.ask(&request(t, &x.rigid, &w_h));
        assert!(answer.get("error").is_none(), "step {k}: {answer}");
        let u: Vec<f64> = serde_json::from_value(answer["u"].clone()).unwrap();
        plant.command(&DVector::from_vec(u));
        if k == 0 {
            let w0 = plant.commanded_speed().to_vec();
            x.rotor_speed.as_mut_slice().copy_from_slice(&w0);
        }
        for s in 0..substeps {
            let w = if s == 0 {
                w_h
            } else {
                let ee = plant.ee_state(&x.rigid).unwrap();
                human.wrench(t + s as f64 * h, &ee)
            };
            plant.set_human_wrench(&w);
            rk.step(&mut plant, &mut x, h).unwrap();
        }
    }
    assert!(bridge.finish().success(), "end of input ends it cleanly");
    track
}

#[test]
fn a_plant_played_through_the_bridge_matches_the_simulator() {
    let dir = scratch("match");
    let path = scenario(&dir);
    let bridged = play(&path, 0);
    let mut sim = Scenario::from_file(&path).unwrap().build().unwrap();
    let result = sim.run();
    assert_eq!(result.status, aphri::sim::RunStatus::Completed);
    let rec = sim.recording();
    let cols: Vec<Vec<f64>> = ["ee_x[m]", "ee_y[m]", "ee_z[m]"]
        .iter()
        .map(|c| rec.column(c).unwrap().collect())
        .collect();
    assert_eq!(bridged.len(), cols[0].len());
    let mut worst: f64 = 0.0;
    for (k, p) in bridged.iter().enumerate() {
        for i in 0..3 {
            worst = worst.max((p[i] - cols[i][k]).abs());
        }
    }
    // JSON carries every number exactly (shortest round trip both ways),
    // but the bridge normalizes the quaternion it reads (an outside
    // simulator's is unit only to its own rounding): the runs part by
    // rounding only (observed 8e-14 m).
    assert!(worst < 1e-12, "max EE difference {worst:e} m");
    let peak = sim.summary().saturation_fraction;
    assert!(peak > 0.0, "the push saturates some steps");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_lines_are_answered_and_survived() {
    let dir = scratch("garbage");
    let path = scenario(&dir);
    let clean = play(&path, 0);
    let with_garbage = play(&path, 50);
    assert_eq!(clean, with_garbage, "the controller kept its state");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_scenario_exits_with_its_error() {
    let dir = scratch("bad");
    let path = dir.join("bad.toml");
    std::fs::write(&path, "model = \"nowhere.toml\"\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_aphri"))
        .args(["control", "--stdio"])
        .arg(&path)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        format!(
            "aphri control: {}:1: model: no model manifest at {}\n",
            path.display(),
            dir.join("nowhere.toml").display()
        )
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
