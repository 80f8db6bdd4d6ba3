//! `stiffness_laws --quick` end to end: the outputs exist, parse and have
//! the expected shape, and the passivity audit says what the physics says:
//! a constant stiffness injects nothing (zero to rounding), the `desired`
//! anchor pumps energy in or out depending on the sense the hand goes round
//! its loop, and the `blend` anchor's energy over the cycle is within the
//! audit's tolerance.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::process::Command;

use common::{assert_figure, csv, out_dir};

#[test]
fn quick_study_writes_its_outputs_and_audits_energy() {
    let out = out_dir("stiffness_laws_quick");
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("stiffness_laws.toml");
    let output = Command::new(env!("CARGO_BIN_EXE_stiffness_laws"))
        .arg("--quick")
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("stiffness_laws runs");
    assert!(
        output.status.success(),
        "stiffness_laws failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    for f in ["settings.toml", "stiffness_laws.md", "traces.csv"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }

    // Quick: laws constant and paper x anchors desired and blend x the
    // sphere x two hand paths.
    let (header, rows) = csv(&out.join("stiffness_laws.csv"));
    assert_eq!(rows.len(), 8);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let num = |r: &Vec<String>, name: &str| -> f64 { r[col(name)].parse().unwrap() };
    for r in &rows {
        assert_eq!(r[col("completed")], "true", "{r:?}");
        let e = num(r, "energy_j");
        let abs = num(r, "energy_abs_j");
        assert!(abs >= e.abs(), "{r:?}");
        if r[col("law")] == "constant" {
            // The proof: a constant law's audit is zero to rounding.
            assert!(e.abs() <= 1e-12, "constant law injected {e} J: {r:?}");
            assert!(abs <= 1e-12, "{r:?}");
            assert_eq!(r[col("injects")], "false");
        }
    }
    let paper = |anchor: &str, path: &str| {
        rows.iter()
            .find(|r| {
                r[col("law")] == "paper" && r[col("anchor")] == anchor && r[col("path")] == path
            })
            .unwrap()
    };
    // The desired anchor is not conservative: the two senses of the loop
    // give energies of opposite signs, each far beyond the tolerance.
    let a = paper("desired", "loop-ccw");
    let b = paper("desired", "loop-cw");
    let (ea, eb) = (num(a, "cycle_energy_j"), num(b, "cycle_energy_j"));
    assert!(ea * eb < 0.0, "{ea} and {eb}");
    for r in [a, b] {
        assert!(
            num(r, "cycle_energy_j").abs() > 10.0 * num(r, "tolerance_j"),
            "{r:?}"
        );
    }
    assert!([a, b].iter().any(|r| r[col("injects")] == "true"));
    // The blend anchor is: over the cycle, within the tolerance.
    for path in ["loop-ccw", "loop-cw"] {
        let r = paper("blend", path);
        assert!(
            num(r, "cycle_energy_j").abs() <= num(r, "tolerance_j"),
            "{r:?}"
        );
        assert_eq!(r[col("injects")], "false");
    }

    let (theader, trows) = csv(&out.join("traces.csv"));
    assert_eq!(theader[0], "law");
    assert!(trows.len() > 8 * 100);

    for f in ["force_distance.svg", "distance.svg", "hand_force.svg"] {
        assert_figure(&out.join(f), 2);
    }
    assert_figure(&out.join("energy_sphere.svg"), 4);
}
