//! `aphri control --stdio`, the co-simulation bridge: a Rust test plays the
//! plant (aphri-sim's own plant and RK4, outside the simulator's loop)
//! through the JSON protocol, and the run matches the simulator's; every line
//! gets exactly one answer: malformed ones (blank, not UTF-8, over-long, bad
//! JSON, a `t` that does not advance by one control period) an error line
//! that echoes nothing and names no Rust type, and the controller keeps its
//! state.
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
    /// Lines sent so far.
    sent: u64,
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
            sent: 0,
        }
    }

    fn ask(&mut self, line: &str) -> Value {
        self.ask_bytes(line.as_bytes())
    }

    /// Sends `line` and a `\n`, returns the one answer (a missing answer
    /// hangs the test, an extra one shows up as the next answer).
    fn ask_bytes(&mut self, line: &[u8]) -> Value {
        self.stdin.write_all(line).unwrap();
        self.stdin.write_all(b"\n").unwrap();
        self.stdin.flush().unwrap();
        self.sent += 1;
        let mut answer = String::new();
        self.stdout.read_line(&mut answer).unwrap();
        let v: Value =
            serde_json::from_str(&answer).unwrap_or_else(|e| panic!("bad answer {answer:?}: {e}"));
        if let Some(message) = v.get("error") {
            let message = message.as_str().unwrap();
            assert_eq!(v["line"], self.sent, "{v}");
            assert!(message.starts_with(&format!("line {}: ", self.sent)), "{v}");
            assert_no_echo_no_type(message);
        }
        v
    }

    fn finish(self) -> std::process::ExitStatus {
        let Bridge {
            mut child, stdin, ..
        } = self;
        drop(stdin);
        child.wait().unwrap()
    }
}

/// An error message is short (it quotes no input) and in the protocol's
/// words, not the implementation's.
fn assert_no_echo_no_type(message: &str) {
    assert!(
        message.len() < 200,
        "{} bytes: {message:.300}",
        message.len()
    );
    for word in [
        "struct",
        "Request",
        "StateLine",
        "Vec",
        "f64",
        "usize",
        "invalid type",
        "sequence",
    ] {
        assert!(!message.contains(word), "`{word}` in {message}");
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
    let period = 1.0 / settings.control_rate;
    let oversized = vec![b' '; 3 << 20];
    let garbage: Vec<&[u8]> = vec![
        b"",
        b"  \t ",
        b"\xff{\"t\": 0}",
        &oversized,
        b"not json",
        b"{\"t\": 0.1}",
        b"{\"t\": 0.1, \"state\": {}, \"w_h\": [0,0,0,0,0,0]}",
        b"{\"t\": 0.1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[2,0,0,0],\"q_a\":[0,0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0,0,0,0]}",
        b"{\"t\": 0.1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[1,0,0,0],\"q_a\":[0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0,0,0,0]}",
        b"{\"t\": 0.1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[1,0,0,0],\"q_a\":[0,0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0]}",
        b"{\"t\": 0.1, \"extra\": 1, \"state\": {\"p_b\":[0,0,1],\"quat_b\":[1,0,0,0],\"q_a\":[0,0,0],\"v_b\":[0,0,0],\"omega_b\":[0,0,0],\"dq_a\":[0,0,0]}, \"w_h\": [0,0,0,0,0,0]}",
    ];
    let mut bridge = Bridge::start(path);
    let mut track = Vec::new();
    for k in 0..settings.control_steps() {
        let t = k as f64 / settings.control_rate;
        let ee: EeState = plant.ee_state(&x.rigid).unwrap();
        track.push([ee.position.x, ee.position.y, ee.position.z]);
        let w_h = human.wrench(t, &ee);
        if garbage_every > 0 && k % garbage_every == 0 {
            let bad = garbage[(k / garbage_every) % garbage.len()];
            let answer = bridge.ask_bytes(bad);
            assert!(answer.get("error").is_some(), "step {k}: {answer}");
            // The right state and wrench at a wrong time: the time of the
            // last answer again, one period before it, two periods on.
            if k > 0 {
                for wrong in [t - period, t - 2.0 * period, t + period] {
                    let answer = bridge.ask(&request(wrong, &x.rigid, &w_h));
                    let message = answer["error"].as_str().unwrap();
                    assert!(
                        message.contains(&format!("`t` is {wrong} s, expected ")),
                        "{message}"
                    );
                }
            }
        }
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

/// The initial state of `path`'s scenario, at rest, as a request at `t`.
fn rest_request(path: &Path, t: f64) -> String {
    let scenario = Scenario::from_file(path).unwrap();
    let model = scenario.load_model().unwrap();
    let initial = scenario.initial_state(&model).unwrap();
    request(t, &initial, &Vector6::zeros())
}

/// All of `lines` written at once (each with its `\n`, the last without),
/// stdin closed, then every answer read: one answer per line, in order.
fn answers(path: &Path, lines: &[Vec<u8>]) -> Vec<Value> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_aphri"))
        .args(["control", "--stdio"])
        .arg(path)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = lines.join(&b'\n');
    let writer = std::thread::spawn(move || stdin.write_all(&input).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success(), "end of input ends it cleanly");
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn every_line_gets_exactly_one_answer() {
    let dir = scratch("lines");
    let path = scenario(&dir);
    let valid = |t: f64| rest_request(&path, t).into_bytes();
    // (line, None for a good answer or what its error says)
    let cases: Vec<(Vec<u8>, Option<&str>)> = vec![
        (valid(0.0), None),
        (b"".to_vec(), Some("blank line")),
        (b" \t\r".to_vec(), Some("blank line")),
        (
            b"{\"t\": \xc3\x28}".to_vec(),
            Some("not UTF-8 (bad byte at offset 6)"),
        ),
        (vec![b'{'; 2 << 20], Some("line longer than 1048576 bytes")),
        (valid(0.001), None),
        (valid(0.001), Some("`t` is 0.001 s, expected 0.002 s")),
        (valid(0.0), Some("`t` is 0 s, expected 0.002 s")),
        (valid(0.003), Some("`t` is 0.003 s, expected 0.002 s")),
        (
            valid(0.00200001),
            Some("`t` is 0.00200001 s, expected 0.002 s"),
        ),
        // Within a millionth of a period: a client's rounding.
        (valid(0.0020000001), None),
        (valid(0.003), None),
        (valid(0.004), None),
    ];
    let lines: Vec<Vec<u8>> = cases.iter().map(|(l, _)| l.clone()).collect();
    let got = answers(&path, &lines);
    assert_eq!(got.len(), cases.len(), "{got:#?}");
    for (k, ((_, want), answer)) in cases.iter().zip(&got).enumerate() {
        match want {
            None => {
                assert!(answer.get("error").is_none(), "line {}: {answer}", k + 1);
                assert_eq!(answer["u"].as_array().unwrap().len(), 9, "{answer}");
                assert_eq!(answer["status"], "optimal", "{answer}");
                // A step that went as designed: no fallback, no absorbed fault.
                assert!(answer["fallback"].is_null(), "{answer}");
                assert!(answer["fallback_input"].is_null(), "{answer}");
                assert_eq!(answer["faults"], json!({}), "{answer}");
            }
            Some(what) => {
                let message = answer["error"].as_str().unwrap();
                assert_eq!(answer["line"], k + 1, "{answer}");
                assert!(
                    message.starts_with(&format!("line {}: {what}", k + 1)),
                    "{message}"
                );
                assert_no_echo_no_type(message);
            }
        }
    }
    // The good answers are those of the same requests without the bad ones.
    let clean: Vec<Vec<u8>> = [0.0, 0.001, 0.0020000001, 0.003, 0.004].map(valid).to_vec();
    let alone = answers(&path, &clean);
    let good: Vec<&Value> = got.iter().filter(|a| a.get("error").is_none()).collect();
    assert_eq!(good.len(), alone.len());
    for (a, b) in good.iter().zip(&alone) {
        assert_eq!(a["u"], b["u"]);
        assert_eq!(a["reference_position"], b["reference_position"]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn messages_quote_no_input_and_name_no_rust_type() {
    let dir = scratch("messages");
    let path = scenario(&dir);
    let valid = rest_request(&path, 0.0);
    let w_h_of = |w_h: &str| {
        let (head, _) = valid.split_once("\"w_h\":").unwrap();
        format!("{head}\"w_h\":{w_h}}}")
    };
    let zeros = |n: usize| format!("[{}0]", "0,".repeat(n - 1));
    let cases: Vec<(String, &str)> = vec![
        // 10 MB of w_h: over the cap, read no further than it.
        (w_h_of(&zeros(5_000_000)), "line longer than 1048576 bytes"),
        // Under the cap, the length is named, not the numbers.
        (
            w_h_of(&zeros(200_000)),
            "`w_h` has length 200000, expected 6",
        ),
        (
            w_h_of(&format!("\"{}\"", "x".repeat(500_000))),
            "`w_h` must be an array of 6 numbers, got a string",
        ),
        (
            w_h_of(&format!("[0,0,0,0,0,\"{}\"]", "x".repeat(500_000))),
            "`w_h[5]` must be a number, got a string",
        ),
        (
            valid.replacen(
                "\"t\":0.0",
                &format!("\"t\":\"{}\"", "1".repeat(500_000)),
                1,
            ),
            "`t` must be a number, got a string",
        ),
        (
            r#"{"t": 0, "state": 5, "w_h": [0,0,0,0,0,0]}"#.to_owned(),
            "`state` must be an object, got a number",
        ),
        (
            format!(r#"{{"t": 0, "{}": 1}}"#, "k".repeat(500_000)),
            "unknown field `kkkkkkkkkk",
        ),
        (r#"{"t": 0}"#.to_owned(), "missing field `state`"),
        (
            r#"[1, 2]"#.to_owned(),
            "expected a JSON object, got an array",
        ),
        (r#"{"t": 0, "t": 1}"#.to_owned(), "field `t` appears twice"),
        (
            valid.replacen("\"q_a\":[", "\"q_a\":[1,", 1),
            "`state.q_a` has length 4, expected 3",
        ),
        (
            valid.replacen("\"v_b\":[0.0", "\"v_b\":[null", 1),
            "`state.v_b[0]` must be a number, got null",
        ),
        ("{\"t\": 1e999}".to_owned(), "not valid JSON at column"),
    ];
    let mut lines: Vec<Vec<u8>> = cases.iter().map(|(l, _)| l.clone().into_bytes()).collect();
    lines.push(valid.clone().into_bytes());
    let got = answers(&path, &lines);
    assert_eq!(got.len(), lines.len());
    for (k, ((line, what), answer)) in cases.iter().zip(&got).enumerate() {
        let message = answer["error"]
            .as_str()
            .unwrap_or_else(|| panic!("{:.200}: {answer}", line));
        assert!(
            message.starts_with(&format!("line {}: {what}", k + 1)),
            "{message}"
        );
        assert_no_echo_no_type(message);
    }
    assert!(
        got.last().unwrap().get("error").is_none(),
        "{}",
        got.last().unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
