//! `aphri qp replay FILE --solver NAME` end to end.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;
use std::process::Command;

fn aphri(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_aphri"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn data(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("benches/data")
        .join(name)
        .display()
        .to_string()
}

fn tmp(name: &str, text: &str) -> String {
    let path = std::env::temp_dir().join(format!("aphri-cli-qp-{}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn replay_prints_one_json_object_per_solver() {
    // A short prefix of the shipped sequence keeps the debug build fast.
    let text: String = std::fs::read_to_string(data("qp_rows6.jsonl"))
        .unwrap()
        .lines()
        .take(40)
        .map(|l| format!("{l}\n"))
        .collect();
    let file = tmp("rows6.jsonl", &text);
    let mut solvers = vec!["active-set", "clarabel", "psfl"];
    if cfg!(feature = "osqp") {
        solvers.push("osqp");
    }
    for solver in solvers {
        let (code, out, err) = aphri(&["qp", "replay", &file, "--solver", solver]);
        assert_eq!(code, 0, "{solver}: {err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v["solver"], solver);
        assert_eq!(v["count"], 40);
        for key in [
            "median_ns",
            "p99_ns",
            "max_ns",
            "best_pass_ns_per_solve",
            "max_kkt_residual",
            "mean_iterations",
        ] {
            assert!(v[key].is_number(), "{solver}: {key} in {out}");
        }
        assert!(v["median_ns"].as_u64() <= v["p99_ns"].as_u64());
        assert!(v["p99_ns"].as_u64() <= v["max_ns"].as_u64());
        let best = v["best_pass_ns_per_solve"].as_f64().unwrap();
        assert!(best > 0.0 && best.is_finite(), "{out}");
        if solver == "active-set" || solver == "clarabel" {
            assert!(v["max_kkt_residual"].as_f64().unwrap() <= 1e-8, "{out}");
        }
    }
    // Three passes: every solve of every pass counts, the warm start carried
    // across passes; zero passes is refused.
    let (code, out, err) = aphri(&["qp", "replay", &file, "--passes", "3"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["count"], 120);
    assert_eq!(v["statuses"]["optimal"], 120);
    let (code, _, err) = aphri(&["qp", "replay", &file, "--passes", "0"]);
    assert_ne!(code, 0);
    assert!(err.contains("passes"), "{err}");
}

#[test]
fn replay_reports_bad_input() {
    let (code, _, err) = aphri(&["qp", "replay", "/nonexistent/x.jsonl"]);
    assert_eq!(code, 1);
    assert!(err.contains("/nonexistent/x.jsonl"), "{err}");

    let file = tmp(
        "bad.jsonl",
        "{\"P\": [[1]], \"f\": [0], \"lower\": [0], \"upper\": [1]}\n{\"P\": [[1]], \"f\": [0], \"lower\": [0]}\n",
    );
    let (code, _, err) = aphri(&["qp", "replay", &file]);
    assert_eq!(code, 1);
    assert_eq!(
        err,
        format!("aphri qp replay: {file}:2: upper: required, but missing\n")
    );

    // The settings file: its line and what is wrong.
    let settings = tmp(
        "settings.json",
        "{\n  \"active-set\": {\n    \"max_iterations\": \"many\"\n  }\n}\n",
    );
    let (code, _, err) = aphri(&["qp", "replay", &file, "--settings", &settings]);
    assert_eq!(code, 1);
    assert!(
        err.starts_with(&format!(
            "aphri qp replay: {settings}:3: invalid type: string \"many\""
        )),
        "{err}"
    );

    let (code, _, err) = aphri(&["qp", "replay", &file, "--solver", "gurobi"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("gurobi"), "{err}");

    if !cfg!(feature = "osqp") {
        let good = tmp(
            "one.jsonl",
            "{\"P\": [[1]], \"f\": [0], \"lower\": [0], \"upper\": [1]}\n",
        );
        let (code, _, err) = aphri(&["qp", "replay", &good, "--solver", "osqp"]);
        assert_eq!(code, 1);
        assert!(
            err.contains("unavailable") && err.contains("feature"),
            "{err}"
        );
    }
}

#[test]
fn replay_help_says_settings_is_a_file() {
    let (code, out, _) = aphri(&["qp", "replay", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("--settings <FILE>"), "{out}");
    assert!(
        out.contains("the path of a JSON file in the `SolverSettings` format"),
        "{out}"
    );
    assert!(!out.contains("Solver settings as JSON"), "{out}");
}
