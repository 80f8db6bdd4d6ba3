//! The independent check of the URDF import: MuJoCo, loading the bundled
//! URDF by itself (`experiments/cosim/mujoco_plant.py dynamics-check`), gives
//! the same accelerations as `aphri inspect`'s M^-1 (G u + J' w_h - c - g) at
//! random states, inputs and human wrenches. And the co-simulation client
//! (`mujoco_plant.py run`), driven by the stand-in controller
//! `experiments/cosim/hover_controller.py` (the constant input that holds the
//! initial state), keeps the plant at rest and writes its log as documented.
//! Closed around `aphri control --stdio`, the MuJoCo plant and `aphri
//! simulate`'s own plant (ABA, the same RK4) give the same EE trajectory.
//!
//! Needs MuJoCo and numpy in the tools venv (`make tools`, which `make test`
//! runs first); without them the test fails and says so, it is never skipped.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use aphri_testkit::csv::Table;
use serde_json::Value;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The tools venv's Python with `mujoco` and `numpy` importable.
fn venv_python() -> PathBuf {
    let python = Path::new(ROOT).join("target/tools/venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run `make tools` (it provisions mujoco and numpy for experiments/cosim)",
        python.display()
    );
    let probe = Command::new(&python)
        .args(["-c", "import mujoco, numpy"])
        .output()
        .unwrap();
    assert!(
        probe.status.success(),
        "mujoco or numpy is not importable from {}: run `make tools`\n{}",
        python.display(),
        String::from_utf8_lossy(&probe.stderr)
    );
    python
}

#[test]
fn mujoco_accelerations_match_aphri_dynamics() {
    let python = venv_python();
    let out = Command::new(python)
        .current_dir(ROOT)
        .args([
            "experiments/cosim/mujoco_plant.py",
            "dynamics-check",
            "--model",
            "models/hexarotor_arm.toml",
            "--aphri",
            env!("CARGO_BIN_EXE_aphri"),
            "--states",
            "100",
            "--seed",
            "11",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "dynamics-check failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    let report: Value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("dynamics-check printed no JSON ({e}):\n{stdout}"));
    assert_eq!(report["pass"], Value::Bool(true), "{report}");
    assert_eq!(report["states"], 100, "{report}");
    let number = |key: &str| {
        report[key]
            .as_f64()
            .unwrap_or_else(|| panic!("`{key}` missing: {report}"))
    };
    assert!(number("max_rel_qacc_diff") <= 1e-9, "{report}");
    // The pieces agree too: mass matrix, bias forces, EE position, inertias.
    assert!(number("max_abs_M_diff") <= 1e-12, "{report}");
    assert!(number("max_abs_bias_diff") <= 1e-9, "{report}");
    assert!(number("max_abs_ee_diff_m") <= 1e-12, "{report}");
    assert!(number("max_inertia_diff") <= 1e-12, "{report}");
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aphri-cosim-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `mujoco_plant.py run` of `scenario` (TOML text; `MODEL` is replaced by
/// the bundled manifest's path) with the hover stand-in controller.
fn run_client(dir: &Path, scenario: &str) -> Output {
    let python = venv_python();
    let model = Path::new(ROOT).join("models/hexarotor_arm.toml");
    let path = dir.join("scenario.toml");
    let text = scenario.replace("MODEL", &model.display().to_string());
    std::fs::write(&path, text).unwrap();
    let controller = format!(
        "{} experiments/cosim/hover_controller.py {} {}",
        python.display(),
        env!("CARGO_BIN_EXE_aphri"),
        model.display()
    );
    Command::new(&python)
        .current_dir(ROOT)
        .arg("experiments/cosim/mujoco_plant.py")
        .arg("run")
        .arg(&path)
        .args(["--aphri", env!("CARGO_BIN_EXE_aphri")])
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--controller", &controller])
        .output()
        .unwrap()
}

#[test]
fn mujoco_plant_holds_rest_under_the_holding_input() {
    let dir = scratch("rest");
    // A small tilt (a large one needs thrusts below the minimum), rotor lag
    // on (the speeds start at the command and stay there); the sections for
    // the Rust side are ignored.
    let out = run_client(
        &dir,
        "model = \"MODEL\"\nduration = 0.5\n[rates]\ncontrol = 1000\nphysics = 2000\n\
         [initial]\nbase_position = [0.5, -1.0, 2.0]\nbase_rpy = [0.04, -0.03, 0.3]\n\
         [plant.rotors]\nlag = true\n[controller]\nanything = 1\n[trajectory]\n",
    );
    assert!(
        out.status.success(),
        "run failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let log = Table::read(&dir.join("out/mujoco_log.csv"));
    let (header, rows) = (&log.header, log.numbers());
    assert_eq!(header.len(), 50);
    assert_eq!(
        &header[..5],
        ["t[s]", "p_b_x[m]", "p_b_y[m]", "p_b_z[m]", "quat_b_w[1]"]
    );
    assert_eq!(header[20], "ee_x[m]");
    assert_eq!(header[29], "u_7[N m]");
    assert_eq!(header[38], "w_1[rev/s]");
    assert_eq!(header[49], "w_h_tz[N m]");
    assert_eq!(
        rows.len(),
        501,
        "one row per control step, both ends included"
    );
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert_eq!(rows[500][0], 0.5);
    let first = &rows[0];
    assert_eq!(&first[1..4], [0.5, -1.0, 2.0]);
    for r in &rows {
        let drift = (20..23)
            .map(|i| (r[i] - first[i]).abs())
            .fold(0.0, f64::max);
        assert!(drift < 1e-9, "EE moved by {drift} m at t = {}", r[0]);
        let norm = (4..8).map(|i| r[i] * r[i]).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "quaternion norm {norm}");
        // Thrust = c_f w^2 from the rotor speed state, which stays at the command.
        for i in 0..6 {
            assert!((r[32 + i] - 1.3e-3 * r[38 + i] * r[38 + i]).abs() < 1e-12);
            assert_eq!(r[38 + i], first[38 + i]);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mujoco_plant_refuses_what_it_cannot_simulate() {
    for (name, extra, expected) in [
        (
            "mismatch",
            "[plant.mismatch]\nmass_scale = 1.2\n",
            "[plant.mismatch]",
        ),
        ("human", "[human]\nkind = \"hand\"\n", "[human] kind"),
        (
            "typo",
            "[plant.rotors]\nlagg = true\n",
            "[plant.rotors] lagg",
        ),
        (
            "rates",
            "[rates]\ncontrol = 1000\nphysics = 1500\n",
            "[rates] physics",
        ),
    ] {
        let dir = scratch(name);
        let out = run_client(&dir, &format!("model = \"MODEL\"\nduration = 0.1\n{extra}"));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// Reads a log's `t[s]` and EE position columns.
fn ee_track(path: &Path) -> Vec<[f64; 4]> {
    let log = Table::read(path);
    let cols = ["t[s]", "ee_x[m]", "ee_y[m]", "ee_z[m]"].map(|c| log.column(c));
    log.numbers().iter().map(|f| cols.map(|c| f[c])).collect()
}

/// Runs `scenario` (TOML; `MODEL` replaced by the bundled manifest) in
/// `aphri simulate` and in the MuJoCo client driving `aphri control
/// --stdio`; returns the largest EE position difference over the common
/// control steps and their number.
fn simulate_both(name: &str, scenario: &str) -> (f64, usize) {
    let python = venv_python();
    let dir = scratch(name);
    let model = Path::new(ROOT).join("models/hexarotor_arm.toml");
    let path = dir.join("scenario.toml");
    std::fs::write(
        &path,
        scenario.replace("MODEL", &model.display().to_string()),
    )
    .unwrap();
    let sim = Command::new(env!("CARGO_BIN_EXE_aphri"))
        .arg("simulate")
        .arg(&path)
        .arg("--out")
        .arg(dir.join("sim"))
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "aphri simulate: {}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let mj = Command::new(&python)
        .current_dir(ROOT)
        .arg("experiments/cosim/mujoco_plant.py")
        .arg("run")
        .arg(&path)
        .args(["--aphri", env!("CARGO_BIN_EXE_aphri")])
        .arg("--out")
        .arg(dir.join("mj"))
        .output()
        .unwrap();
    assert!(
        mj.status.success(),
        "mujoco_plant.py run: {}",
        String::from_utf8_lossy(&mj.stderr)
    );
    let a = ee_track(&dir.join("sim/log.csv"));
    let b = ee_track(&dir.join("mj/mujoco_log.csv"));
    let n = a.len().min(b.len());
    assert!(
        n > 0 && b.len() >= a.len(),
        "rows: {} and {}",
        a.len(),
        b.len()
    );
    let mut worst: f64 = 0.0;
    for (ra, rb) in a.iter().zip(&b) {
        assert!(
            (ra[0] - rb[0]).abs() < 1e-12,
            "times {} and {}",
            ra[0],
            rb[0]
        );
        let d =
            ((ra[1] - rb[1]).powi(2) + (ra[2] - rb[2]).powi(2) + (ra[3] - rb[3]).powi(2)).sqrt();
        worst = worst.max(d);
    }
    std::fs::remove_dir_all(&dir).unwrap();
    (worst, n)
}

/// A 3 N pulse along x_W (below saturation) against a stiff spring.
fn push_scenario(lag: bool) -> String {
    format!(
        "model = \"MODEL\"\nduration = 2.5\n\
         [human]\nkind = \"pulse-train\"\namplitude = 3.0\ndirection = [1.0, 0.0, 0.0]\n\
         start = 0.5\nwidth = 1.0\ngap = 1.0\ncount = 1\n\
         [plant.rotors]\nlag = {lag}\n\
         [controller.supervisor.region]\nkind = \"sphere\"\ncenter = [0.46, 0.0, 1.02]\nradius = 0.5\n\
         [controller.supervisor.stiffness]\nkind = \"constant\"\nk = 500.0\n"
    )
}

// Both plants are exact rigid-body algorithms integrated by the same RK4, so
// they agree to round-off (observed: 1e-14 m ideal, 4e-12 m with lag); the
// issue's bounds (1e-6 m, 1e-4 m with lag) would hide a real difference.
const AGREEMENT_M: f64 = 1e-9;

#[test]
fn mujoco_and_aphri_simulate_agree_at_hover() {
    let scenario = "model = \"MODEL\"\nduration = 2.0\n\
                    [controller.null_space]\nobjectives = []\n";
    let (worst, n) = simulate_both("hover", scenario);
    eprintln!("hover: {n} steps, max EE difference {worst:e} m");
    assert_eq!(n, 2000);
    assert!(worst < AGREEMENT_M, "{worst:e} m");
}

#[test]
fn mujoco_and_aphri_simulate_agree_under_a_push() {
    for lag in [false, true] {
        let (worst, n) = simulate_both(&format!("push-{lag}"), &push_scenario(lag));
        eprintln!("3 N push, lag {lag}: {n} steps, max EE difference {worst:e} m");
        assert_eq!(n, 2500);
        assert!(worst < AGREEMENT_M, "lag {lag}: {worst:e} m");
    }
}
