//! `aphri inspect`: JSON lines in, exactly one JSON object per line out (an
//! error object for a bad line, also reported on stderr with its number);
//! later lines still processed, exit 2; `--describe` reports what the loader
//! understood.
#![allow(clippy::unwrap_used, clippy::needless_range_loop, missing_docs)]

use std::io::Write;
use std::process::{Command, Output, Stdio};

use serde_json::Value;

fn inspect(args: &[&str], stdin: &str) -> Output {
    inspect_bytes(args, stdin.as_bytes().to_vec())
}

fn inspect_bytes(args: &[&str], stdin: Vec<u8>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_aphri"))
        .arg("inspect")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || input.write_all(&stdin).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    out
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
    let out = inspect(&[MODEL], &format!("{HOME}\n{MOVING}\n"));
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

/// The moving state's numbers, not only their shapes: the CLI evaluates
/// `Dynamics::terms`; here each quantity is computed again by the library's
/// separate algorithms (CRBA, the bias pass, the world-frame sweep for J and
/// Jdot nu, which is a different route from the RNEA accelerations `terms`
/// uses, the input map and the EE pose), from the state as written in the
/// JSON line, and compared entry by entry.
#[test]
fn moving_state_values_match_the_library() {
    use aphri::model::oracles::jacobian_and_bias;
    use aphri::model::{Configuration, Data, Model, bias, crba, ee_pose, input_map};
    use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3, Vector6};

    let out = inspect(&[MODEL], &format!("{MOVING}\n"));
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();

    let model =
        Model::from_manifest(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(MODEL)).unwrap();
    let state: Value = serde_json::from_str(MOVING).unwrap();
    let list = |key: &str| -> Vec<f64> { serde_json::from_value(state[key].clone()).unwrap() };
    let (p, quat, q_a) = (list("p_b"), list("quat_b"), list("q_a"));
    let q = Configuration {
        p_b: Vector3::new(p[0], p[1], p[2]),
        // The line's order is (w, x, y, z).
        quat_b: UnitQuaternion::from_quaternion(Quaternion::new(
            quat[0], quat[1], quat[2], quat[3],
        )),
        q_a: DVector::from_vec(q_a),
    };
    let nu = DVector::from_vec([list("v_b"), list("omega_b"), list("dq_a")].concat());
    assert_eq!(nu.len(), model.nv());

    let nv = model.nv();
    let mut data = Data::new(&model);
    let mut mass = DMatrix::zeros(nv, nv);
    crba(&model, &mut data, &q, &mut mass).unwrap();
    let (mut c, mut g) = (DVector::zeros(nv), DVector::zeros(nv));
    bias(&model, &mut data, &q, &nu, &mut c, &mut g).unwrap();
    let mut jac = DMatrix::zeros(6, nv);
    let mut jdot_nu = Vector6::zeros();
    jacobian_and_bias(
        &model,
        &mut data,
        &q,
        &nu,
        model.ee_frame(),
        &mut jac,
        &mut jdot_nu,
    )
    .unwrap();
    let mut gmap = DMatrix::zeros(nv, model.dims().n_u());
    input_map(&model, &q, &mut gmap).unwrap();
    let pose = ee_pose(&model, &mut data, &q).unwrap();

    // Entry-wise, relative to the size of the quantity: the two routes to
    // Jdot nu differ by rounding only.
    let close = |what: &str, got: &[f64], want: &[f64]| {
        assert_eq!(got.len(), want.len(), "{what}");
        let scale = 1.0 + want.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        for (k, (a, b)) in got.iter().zip(want).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9 * scale,
                "{what}[{k}]: CLI {a}, library {b}"
            );
        }
    };
    let flat = |m: &DMatrix<f64>| -> Vec<f64> {
        (0..m.nrows())
            .flat_map(|r| m.row(r).iter().copied().collect::<Vec<_>>())
            .collect()
    };
    let json_rows = |key: &Value, rows: usize, cols: usize| matrix(key, rows, cols).concat();
    let json_list = |key: &Value| -> Vec<f64> { serde_json::from_value(key.clone()).unwrap() };
    close("M", &json_rows(&v["M"], nv, nv), &flat(&mass));
    close("c", &json_list(&v["c"]), c.as_slice());
    close("g", &json_list(&v["g"]), g.as_slice());
    close("J", &json_rows(&v["J"], 6, nv), &flat(&jac));
    close("Jdot_nu", &json_list(&v["Jdot_nu"]), jdot_nu.as_slice());
    close(
        "G",
        &json_rows(&v["G"], nv, model.dims().n_u()),
        &flat(&gmap),
    );
    close("ee.p", &json_list(&v["ee"]["p"]), pose.trans.as_slice());
    let rot = DMatrix::from_fn(3, 3, |i, j| pose.rot[(i, j)]);
    close("ee.R", &json_rows(&v["ee"]["R"], 3, 3), &flat(&rot));
    // The state moves: the velocity terms are not trivially zero.
    assert!(
        c.amax() > 1e-3 && jdot_nu.amax() > 1e-3,
        "c {c}, Jdot nu {jdot_nu}"
    );
}

/// The answers on stdout, one JSON value per line.
fn answers(out: &Output) -> Vec<Value> {
    String::from_utf8(out.stdout.clone())
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `answer` is the error object of line `line`, its message starting `what`.
fn assert_error(answer: &Value, line: usize, what: &str) {
    let message = answer["error"]
        .as_str()
        .unwrap_or_else(|| panic!("line {line}: {answer}"));
    assert_eq!(answer["line"], line, "{answer}");
    assert!(
        message.starts_with(&format!("line {line}: {what}")),
        "{message}"
    );
    assert!(message.len() < 200, "{message:.300}");
}

#[test]
fn bad_lines_are_answered_and_reported() {
    let input = format!(
        "{HOME}\nnot json\n{}\n{}\n{MOVING}\n",
        HOME.replace(r#""q_a":[0,"#, r#""q_a":["#),
        HOME.replace(r#""quat_b":[1,0,0,0]"#, r#""quat_b":[2,0,0,0]"#),
    );
    let out = inspect(&[MODEL], &input);
    assert_eq!(out.status.code(), Some(2));
    let got = answers(&out);
    assert_eq!(got.len(), 5, "one answer per line");
    assert!(got[0].get("M").is_some() && got[4].get("M").is_some());
    assert_error(&got[1], 2, "not valid JSON at column 2");
    assert_error(&got[2], 3, "`q_a` has length 2, expected 3");
    assert_error(&got[3], 4, "`quat_b` has norm 2");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("line 2: not valid JSON"), "{stderr}");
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

/// Blank, non-UTF-8 and over-long lines (1 MiB is the cap) are answered
/// like any bad line, and the lines after them still are evaluated; the
/// last line needs no `\n`.
#[test]
fn every_line_gets_exactly_one_answer() {
    let mut input = Vec::new();
    for line in [
        HOME.as_bytes(),
        b"",
        b"  \t\r",
        b"{\"p_b\": [\xff]}",
        &vec![b'['; 3 << 20],
        MOVING.as_bytes(),
    ] {
        input.extend_from_slice(line);
        input.push(b'\n');
    }
    input.extend_from_slice(HOME.as_bytes());
    let out = inspect_bytes(&[MODEL], input);
    assert_eq!(out.status.code(), Some(2));
    let got = answers(&out);
    assert_eq!(got.len(), 7, "{got:#?}");
    assert_error(&got[1], 2, "blank line");
    assert_error(&got[2], 3, "blank line");
    assert_error(&got[3], 4, "not UTF-8 (bad byte at offset 9)");
    assert_error(&got[4], 5, "line longer than 1048576 bytes");
    for k in [0, 5, 6] {
        assert!(got[k].get("M").is_some(), "line {}: {}", k + 1, got[k]);
    }
    assert_eq!(got[0], got[6], "the same state, the same answer");
    assert_ne!(got[0], got[5]);
}

#[test]
fn missing_and_unknown_fields_are_errors() {
    let out = inspect(
        &[MODEL],
        &format!(
            "{}\n{}\n",
            HOME.replace(r#""v_b""#, r#""v_world""#),
            HOME.replace(r#""v_b":[0,0,0],"#, "")
        ),
    );
    assert_eq!(out.status.code(), Some(2));
    let got = answers(&out);
    assert_eq!(got.len(), 2);
    assert_error(
        &got[0],
        1,
        "unknown field `v_world`, expected `p_b`, `quat_b`, `q_a`, `v_b`, `omega_b`, `dq_a`",
    );
    assert_error(&got[1], 2, "missing field `v_b`");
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
