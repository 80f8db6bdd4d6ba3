//! `aphri inspect`: JSON lines in, one JSON object per good line out; bad
//! lines are reported with their number, later lines still processed, exit 2;
//! `--describe` reports what the loader understood.
#![allow(clippy::unwrap_used, clippy::needless_range_loop, missing_docs)]

use std::io::Write;
use std::process::{Command, Output, Stdio};

use serde_json::Value;

fn inspect(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_aphri"))
        .arg("inspect")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

const MODEL: &str = "models/hexarotor_arm.toml";
const HOME: &str = r#"{"p_b":[0,0,0],"quat_b":[1,0,0,0],"q_a":[0,-0.7853981633974483,-0.7853981633974483],"v_b":[0,0,0],"omega_b":[0,0,0],"dq_a":[0,0,0]}"#;
const MOVING: &str = r#"{"p_b":[1,2,3],"quat_b":[0.9238795325112867,0,0.3826834323650898,0],"q_a":[0.1,-0.5,-0.9],"v_b":[0.5,0,-0.2],"omega_b":[0.1,0.2,-0.3],"dq_a":[0.5,-0.4,0.3]}"#;

fn matrix(v: &Value, rows: usize, cols: usize) -> Vec<Vec<f64>> {
    let m: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(m.len(), rows);
    assert!(m.iter().all(|r| r.len() == cols));
    m
}

#[test]
fn evaluates_each_line() {
    let out = inspect(&[MODEL], &format!("{HOME}\n\n{MOVING}\n"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    for v in &lines {
        let m = matrix(&v["M"], 9, 9);
        for i in 0..9 {
            for j in 0..9 {
                assert!((m[i][j] - m[j][i]).abs() < 1e-12);
            }
        }
        matrix(&v["J"], 6, 9);
        matrix(&v["G"], 9, 9);
        matrix(&v["ee"]["R"], 3, 3);
        for key in ["c", "g"] {
            assert_eq!(v[key].as_array().unwrap().len(), 9);
        }
        assert_eq!(v["Jdot_nu"].as_array().unwrap().len(), 6);
    }
    // Home: EE 0.46 m ahead and 0.48 m below the base, tool axis along +x_W;
    // at rest c = 0 and the base force rows of g hold the weight.
    let home = &lines[0];
    let p: Vec<f64> = serde_json::from_value(home["ee"]["p"].clone()).unwrap();
    assert!(
        (p[0] - 0.4621).abs() < 1e-3 && p[1].abs() < 1e-9 && (p[2] + 0.4821).abs() < 1e-3,
        "{p:?}"
    );
    let r = matrix(&home["ee"]["R"], 3, 3);
    assert!((r[0][2] - 1.0).abs() < 1e-6);
    let c: Vec<f64> = serde_json::from_value(home["c"].clone()).unwrap();
    assert!(c.iter().all(|x| x.abs() < 1e-12));
    let g: Vec<f64> = serde_json::from_value(home["g"].clone()).unwrap();
    assert!((g[2] - 3.54 * 9.81).abs() < 1e-9);
}

#[test]
fn bad_lines_are_reported_and_skipped() {
    let input = format!(
        "{HOME}\nnot json\n{}\n{}\n{MOVING}\n",
        HOME.replace(r#""q_a":[0,"#, r#""q_a":["#),
        HOME.replace(r#""quat_b":[1,0,0,0]"#, r#""quat_b":[2,0,0,0]"#),
    );
    let out = inspect(&[MODEL], &input);
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        stdout.lines().count(),
        2,
        "the good lines 1 and 5 are answered"
    );
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("line 2: bad JSON"), "{stderr}");
    assert!(
        stderr.contains("line 3: `q_a` has length 2, expected 3"),
        "{stderr}"
    );
    assert!(stderr.contains("line 4: `quat_b` has norm 2"), "{stderr}");
    assert!(
        !stderr.contains("line 1:") && !stderr.contains("line 5:"),
        "{stderr}"
    );
}

#[test]
fn missing_and_unknown_fields_are_errors() {
    let out = inspect(
        &[MODEL],
        &format!("{}\n", HOME.replace(r#""v_b""#, r#""v_world""#)),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 1"));
}

#[test]
fn describe_reports_the_loaded_model() {
    let out = inspect(&[MODEL, "--describe"], "");
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["urdf"], "models/hexarotor_arm.urdf");
    assert_eq!(v["base_link"], "base_link");
    assert_eq!(v["ee_link"], "ee_link");
    assert_eq!(
        v["joints"],
        serde_json::json!(["arm_joint_1", "arm_joint_2", "arm_joint_3"])
    );
    assert_eq!(
        v["rotors"],
        serde_json::json!([
            "rotor_1", "rotor_2", "rotor_3", "rotor_4", "rotor_5", "rotor_6"
        ])
    );
    assert_eq!(v["nv"], 9);
    assert_eq!(v["n_p"], 6);
    assert!((v["total_mass"].as_f64().unwrap() - 3.54).abs() < 1e-12);
}

#[test]
fn unloadable_model_fails_cleanly() {
    let out = inspect(&["models/no_such_model.toml"], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_model.toml"));
}
