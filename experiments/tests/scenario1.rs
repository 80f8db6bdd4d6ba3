//! `scenario1 --quick`: the outputs exist, parse and have their shape; every
//! figure parses, is finite and draws the expected series; and the Proof:
//! the QP scheme with thrust vectoring stays stable through both ~11 N
//! pushes, which drive rotors into their bounds, while nothing goes wrong
//! before the collision phase.
#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use aphri_testkit::svg;
use common::{assert_figure, csv, out_dir};

const SCHEMES: [&str; 3] = ["psfl", "joint-space", "joint-space+tv"];
const PHASES: [&str; 3] = ["navigation", "interaction", "collision"];
const VARIANTS: [&str; 5] = ["away", "toward", "sideways", "away-short", "away-long"];

/// The rows of a CSV as maps from the header's names.
fn records(path: &Path) -> Vec<BTreeMap<String, String>> {
    let (header, rows) = csv(path);
    rows.into_iter()
        .map(|r| header.iter().cloned().zip(r).collect())
        .collect()
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|e| panic!("{key} = {:?}: {e}", row[key]))
}

#[test]
fn quick_scenario1_writes_its_outputs_and_the_vectoring_qp_survives_both_pushes() {
    let out = out_dir("scenario1_quick");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let status = Command::new(env!("CARGO_BIN_EXE_scenario1"))
        .current_dir(&root)
        .args(["--quick", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    for f in [
        "settings.toml",
        "runs.csv",
        "limits.csv",
        "phases.csv",
        "margin.csv",
        "scenario1.md",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // The settings copy carries the scenario's numbers too.
    let settings = std::fs::read_to_string(out.join("settings.toml")).unwrap();
    assert!(settings.contains("#| amplitude = 11.0"), "{settings}");

    // One run per scheme, in the settings' order, at the scenario's 11 N.
    let runs = records(&out.join("runs.csv"));
    let names: Vec<&str> = runs.iter().map(|r| r["scheme"].as_str()).collect();
    assert_eq!(names, SCHEMES);
    for r in &runs {
        assert_eq!(num(r, "amplitude_n"), 11.0);
        let stable = r["stable"] == "true";
        assert_eq!(stable, r["reason"].is_empty(), "{r:?}");
        // Nothing fails before the first push (11.4 s).
        assert!(stable || num(r, "time_s") > 11.4, "{r:?}");
    }

    // Per scheme and phase.
    let phases = records(&out.join("phases.csv"));
    assert_eq!(phases.len(), SCHEMES.len() * PHASES.len());
    for (k, p) in phases.iter().enumerate() {
        assert_eq!(p["scheme"], SCHEMES[k / 3]);
        assert_eq!(p["phase"], PHASES[k % 3]);
        assert_eq!(p["reached"], "true", "{p:?}");
        if p["phase"] != "collision" {
            // Navigation and interaction: exact tracking of the reference,
            // no rotor at a bound, the hand's force within its cap.
            assert!(num(p, "max_position_error_m") < 1e-3, "{p:?}");
            assert_eq!(p["rotors_at_bound"], "0", "{p:?}");
            assert!(num(p, "peak_force_n") <= 12.0 + 1e-9, "{p:?}");
        } else {
            // The pushes are the scenario's ~11 N and saturate some rotors.
            assert!((num(p, "peak_force_n") - 11.0).abs() < 1e-6, "{p:?}");
            assert!(num(p, "rotors_at_bound") >= 1.0, "{p:?}");
            assert!(num(p, "any_rotor_at_bound_s") > 0.0, "{p:?}");
        }
    }
    // The Proof: the vectoring QP recovers from both pushes: it completes,
    // tracks its reference in the last second, and some rotors were at a
    // bound in between.
    let tv = runs
        .iter()
        .find(|r| r["scheme"] == "joint-space+tv")
        .unwrap();
    assert_eq!(tv["stable"], "true", "{tv:?}");
    assert!(num(tv, "final_position_error_m") < 0.01, "{tv:?}");
    assert_eq!(num(tv, "time_s"), 16.0);

    // The margins: every scheme for every push variant; the vectoring QP's
    // margin as written is at least the scenario's 11 N it survived.
    let limits = records(&out.join("limits.csv"));
    assert_eq!(limits.len(), SCHEMES.len() * VARIANTS.len());
    for (k, l) in limits.iter().enumerate() {
        assert_eq!(l["scheme"], SCHEMES[k / VARIANTS.len()]);
        assert_eq!(l["variant"], VARIANTS[k % VARIANTS.len()]);
    }
    let tv_away = &limits[2 * VARIANTS.len()];
    assert!(num(tv_away, "limit_n") >= 11.0, "{tv_away:?}");
    let margin = records(&out.join("margin.csv"));
    assert!(margin.len() >= limits.len() * 2, "{} runs", margin.len());
    for m in &margin {
        assert!(m["stage"] == "grid" || m["stage"] == "bisection");
    }

    // The figures: the paper's Figs. 4, 5, 7, 8 and the path per scheme,
    // then the human force and the comparison across the schemes.
    let md = std::fs::read_to_string(out.join("scenario1.md")).unwrap();
    assert!(md.contains("Margins"), "{md}");
    for s in SCHEMES {
        for (figure, series) in [
            ("position", 3),
            ("orientation", 3),
            ("admittance", 4),
            ("rotors", 8),
            ("path", 3),
        ] {
            let path = out.join(format!("{s}_{figure}.svg"));
            assert_figure(&path, series);
            let elements = svg::read(&path);
            let has = |class: &str| elements.iter().any(|e| e.is(class));
            if figure == "path" {
                assert!(has("region"), "{}: no region", path.display());
            } else {
                assert!(has("phase"), "{}: no phase shaded", path.display());
            }
            if figure == "rotors" {
                assert!(has("limit"), "{}: no limit line", path.display());
            }
        }
    }
    for figure in ["human_force.svg", "comparison.svg"] {
        assert_figure(&out.join(figure), SCHEMES.len());
    }
}
