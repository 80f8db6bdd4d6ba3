//! `weightings --quick` end to end: one run row per (pair, amplitude), one
//! limit per pair, a heat map cell per pair; below the QP formulations'
//! onset every pair tracks exactly; the identity weighting is Table I's
//! default (its runs are Table I's scheme's, number for number), and with
//! the full pulse train its limits are Table I's (the book's
//! `table1_limits.csv`) to 0.1 N, as is the limit of the joint-space
//! formulation with the base-rotation-heavy weighting (Table I's
//! joint-space+W).
#![allow(clippy::unwrap_used, missing_docs)]

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use aphri_experiments::studies::table1::run::run;
use aphri_experiments::studies::weightings::{LIMITS_HEADER, RUNS_HEADER};
use aphri_experiments::{Table1Settings, columns};
use aphri_testkit::svg;
use common::{csv, out_dir};

const BIN: &str = env!("CARGO_BIN_EXE_weightings");

fn manifest(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
}

fn weightings(args: &[&str], out: &Path, config: &Path) -> Output {
    let output = Command::new(BIN)
        .args(args)
        .arg("--config")
        .arg(config)
        .arg("--out")
        .arg(out)
        .output()
        .expect("weightings runs");
    assert!(
        output.status.success(),
        "weightings failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn settings() -> toml::Table {
    std::fs::read_to_string(manifest("weightings.toml"))
        .unwrap()
        .parse()
        .unwrap()
}

fn names(v: &toml::Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_owned())
        .collect()
}

#[test]
fn quick_outputs_cross_every_weighting_with_every_formulation() {
    let out = out_dir("weightings-quick");
    weightings(&["--quick"], &out, &manifest("weightings.toml"));
    let s = settings();
    let formulations = names(&s["formulations"]);
    let weights: Vec<String> = s["weightings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["name"].as_str().unwrap().to_owned())
        .collect();
    let amplitudes: Vec<f64> = s["quick"]["amplitudes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_float().unwrap())
        .collect();
    let pairs = formulations.len() * weights.len();
    let (header, runs) = csv(&out.join("runs.csv"));
    assert_eq!(header.join(","), RUNS_HEADER);
    assert_eq!(runs.len(), pairs * amplitudes.len());
    let (header, limits) = csv(&out.join("limits.csv"));
    assert_eq!(header.join(","), LIMITS_HEADER);
    assert_eq!(limits.len(), pairs);
    for (i, l) in limits.iter().enumerate() {
        assert_eq!(l[0], formulations[i / weights.len()]);
        assert_eq!(l[1], weights[i % weights.len()]);
        let v: f64 = l[2].parse().unwrap_or_else(|_| panic!("{l:?}"));
        assert!((0.0..=30.0).contains(&v), "{l:?}");
    }
    // 6 N is below the QP formulations' onset (6.38 N along +x_W): exact.
    for r in runs.iter().filter(|r| r[2] == "6") {
        assert_eq!(r[3], "true", "{r:?}");
        let rms: f64 = r[4].parse().unwrap();
        assert!(rms < 1e-9, "{r:?}");
        assert_eq!(r[7], "0", "no saturation below the onset: {r:?}");
    }
    // Every run's measurements are there when it is stable.
    for r in runs.iter().filter(|r| r[3] == "true") {
        for v in &r[4..9] {
            let v: f64 = v.parse().unwrap_or_else(|_| panic!("{r:?}"));
            assert!(v >= 0.0 && v.is_finite(), "{r:?}");
        }
    }
    // The heat map: a cell per pair, named by both.
    let cells: BTreeSet<String> =
        svg::of_class(&svg::read(&out.join("weightings_limits.svg")), "cell")
            .into_iter()
            .filter_map(|e| e.data_name().map(str::to_owned))
            .collect();
    let expected: BTreeSet<String> = weights
        .iter()
        .flat_map(|w| formulations.iter().map(move |f| format!("{w} / {f}")))
        .collect();
    assert_eq!(cells, expected);
    let md = std::fs::read_to_string(out.join("weightings.md")).unwrap();
    assert!(md.starts_with("## Weightings\n"));
    assert!(md.contains("(weightings_limits.svg)"));

    // The identity weighting is Table I's default: its runs are those of
    // Table I's schemes, run here through the library.
    let table1_file = manifest("table1.toml");
    let table1 = Table1Settings::from_file(&table1_file).unwrap();
    let (cols, _) = columns(&table1, &table1_file).unwrap();
    let plan = table1.plan(true);
    for f in &formulations {
        let col = cols
            .iter()
            .find(|c| &c.base_scheme == f && c.variant == "ideal" && !c.solver_check)
            .unwrap();
        for &a in &amplitudes {
            let (row, _) = run(col, &plan.pulses, a, &table1.criteria).unwrap();
            let mine = runs
                .iter()
                .find(|r| &r[0] == f && r[1] == "identity" && r[2].parse::<f64>().unwrap() == a)
                .unwrap();
            assert_eq!(mine[3], row.stable.to_string(), "{f} at {a} N");
            assert_eq!(mine[8], row.peak_tilt_deg.to_string(), "{f} at {a} N");
        }
    }
}

#[test]
fn with_the_full_pulse_train_the_identity_and_base_rotation_rows_give_table1s_limits() {
    let mut s = settings();
    s.insert(
        "table1".into(),
        toml::Value::String(manifest("table1.toml").display().to_string()),
    );
    s.insert("amplitudes".into(), toml::Value::Array(vec![6.0.into()]));
    let kept: Vec<toml::Value> = s["weightings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| matches!(w["name"].as_str(), Some("identity" | "base-rotation-heavy")))
        .cloned()
        .collect();
    assert_eq!(kept.len(), 2);
    s.insert("weightings".into(), toml::Value::Array(kept));
    let dir = out_dir("weightings-identity");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("weightings.toml");
    std::fs::write(&cfg, toml::to_string(&s).unwrap()).unwrap();
    weightings(&[], &dir.join("out"), &cfg);
    let (_, limits) = csv(&dir.join("out/limits.csv"));
    let (_, table1) = csv(&manifest("../book/src/generated/table1_limits.csv"));
    assert_eq!(limits.len(), 2 * names(&s["formulations"]).len());
    // base-rotation-heavy with the joint-space formulation is Table I's
    // joint-space+W scheme.
    let w = limits
        .iter()
        .find(|l| l[0] == "joint-space" && l[1] == "base-rotation-heavy")
        .unwrap();
    let t = table1.iter().find(|t| t[0] == "joint-space+W").unwrap();
    let (mine, theirs): (f64, f64) = (w[2].parse().unwrap(), t[2].parse().unwrap());
    assert!(
        (mine - theirs).abs() <= 0.1 + 1e-9,
        "joint-space with base-rotation-heavy: {mine} N, Table I's joint-space+W {theirs} N"
    );
    for l in limits.iter().filter(|l| l[1] == "identity") {
        let t = table1
            .iter()
            .find(|t| t[0] == l[0] && t[1] == "active-set")
            .unwrap_or_else(|| panic!("{} in Table I", l[0]));
        let (mine, theirs): (f64, f64) = (l[2].parse().unwrap(), t[2].parse().unwrap());
        assert!(
            (mine - theirs).abs() <= 0.1 + 1e-9,
            "{}: {mine} N with the identity weighting, Table I {theirs} N",
            l[0]
        );
    }
}
