//! `mismatch --quick`: the outputs exist, parse and have their shape; the
//! figures parse, are finite and draw a box per scheme; and the Proof:
//! the nominal sample reproduces Table I's limit of each scheme on the lag
//! plant (table1's own `run_column`, run here), a sample is the same plant
//! whatever the sample count, two shards merged write the unsharded
//! outputs byte for byte, and on the perturbed plants PSFL and the paper's
//! QP diverge without any push while the vectoring QPs complete the run.
#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use aphri_experiments::studies::mismatch::MismatchStudy;
use aphri_experiments::studies::mismatch::draw::sample_seed;
use aphri_experiments::studies::table1::campaign::run_column;
use aphri_experiments::{Study, Table1Study};
use common::{assert_figure, csv, out_dir};

const SCHEMES: [&str; 4] = ["psfl", "joint-space", "joint-space+tv", "prioritized+tv"];
/// The nominal sample and the two perturbed ones of `[quick]`.
const SAMPLES: usize = 3;
const FILES: [&str; 8] = [
    "settings.toml",
    "limits.csv",
    "runs.csv",
    "samples.csv",
    "summary.csv",
    "mismatch.md",
    "limits.svg",
    "completion_limits.svg",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn mismatch(args: &[&str], out: &Path) {
    let status = Command::new(env!("CARGO_BIN_EXE_mismatch"))
        .current_dir(root())
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&status.stderr)
    );
}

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
fn quick_mismatch_reproduces_table1_on_the_nominal_plant_and_shards_merge_exactly() {
    let out = out_dir("mismatch_quick");
    mismatch(&["--quick"], &out);
    for f in FILES {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let settings = std::fs::read_to_string(out.join("settings.toml")).unwrap();
    assert!(
        settings.contains("#| name = \"joint-space+tv\""),
        "table1.toml copied"
    );
    assert!(
        settings.contains("#| kind = \"pulse-train\""),
        "its scenario copied"
    );

    // Shape: samples outer, schemes inner, in the settings' order.
    let limits = records(&out.join("limits.csv"));
    assert_eq!(limits.len(), SAMPLES * SCHEMES.len());
    for (k, l) in limits.iter().enumerate() {
        assert_eq!(num(l, "sample") as usize, k / SCHEMES.len());
        assert_eq!(l["scheme"], SCHEMES[k % SCHEMES.len()]);
        assert_eq!(l["nominal"], (k < SCHEMES.len()).to_string());
        // A plant that meets Table I's verdict completes the run.
        assert!(num(l, "completion_limit_n") >= num(l, "limit_n"), "{l:?}");
    }
    let samples = records(&out.join("samples.csv"));
    assert_eq!(samples.len(), SAMPLES);
    assert_eq!(samples[0]["nominal"], "true");
    assert_eq!(num(&samples[0], "thrust_coefficient_scale"), 1.0);
    assert_eq!(num(&samples[0], "base_link_mass_scale"), 1.0);
    for (i, s) in samples.iter().enumerate().skip(1) {
        assert_eq!(s["seed"], sample_seed(20240601, i).to_string());
        let c = num(s, "thrust_coefficient_scale");
        assert!(c != 1.0 && (c - 1.0).abs() <= 0.05, "{s:?}");
        for link in ["base_link", "arm_link_1", "arm_link_2", "arm_link_3"] {
            assert!((num(s, &format!("{link}_mass_scale")) - 1.0).abs() <= 0.1);
            assert!(num(s, &format!("{link}_com_x_m")).abs() <= 0.003);
        }
    }
    let runs = records(&out.join("runs.csv"));
    for r in &runs {
        assert!(["grid", "bisection", "fixed", "hover"].contains(&r["stage"].as_str()));
        assert_eq!(r["stable"] == "true", r["reason"].is_empty(), "{r:?}");
        if r["stable"] == "true" {
            assert_eq!(r["completed"], "true", "{r:?}");
        }
    }
    assert_eq!(
        runs.len(),
        limits
            .iter()
            .map(|l| num(l, "runs") as usize)
            .sum::<usize>()
    );
    let summary = records(&out.join("summary.csv"));
    assert_eq!(summary.len(), 2 * SCHEMES.len());
    for (k, s) in summary.iter().enumerate() {
        assert_eq!(s["scheme"], SCHEMES[k % SCHEMES.len()]);
        assert_eq!(
            s["verdict"],
            if k < SCHEMES.len() {
                "table1"
            } else {
                "completes"
            }
        );
        assert_eq!(s["samples"], "2");
        assert!(num(s, "q1_n") <= num(s, "median_n") && num(s, "median_n") <= num(s, "q3_n"));
    }
    let md = std::fs::read_to_string(out.join("mismatch.md")).unwrap();
    assert!(
        md.contains("## Per scheme") && md.contains("0 (nominal)"),
        "{md}"
    );
    for f in ["limits.svg", "completion_limits.svg"] {
        assert_figure(&out.join(f), SCHEMES.len());
    }

    // Proof 1: the nominal sample is Table I's lag column: the same limit
    // as table1's own grid and bisection (run here on table1's quick plan).
    let table1 = Table1Study::load(&root().join("experiments/table1.toml"), true).unwrap();
    for (k, scheme) in SCHEMES.iter().enumerate() {
        let column = table1
            .columns
            .iter()
            .find(|c| c.base_scheme == *scheme && c.variant == "lag" && !c.solver_check)
            .unwrap();
        let expected = run_column(column, &table1.plan, &table1.settings.criteria)
            .unwrap()
            .limit
            .limit
            .unwrap();
        let got = num(&limits[k], "limit_n");
        assert!(
            (got - expected).abs() < 1e-9,
            "{scheme}: nominal sample {got} N, table1 {expected} N"
        );
    }

    // Proof 2: a sample is the same plant in the quick and the full study
    // (its draws depend on the master seed and its index only).
    let config = root().join("experiments/mismatch.toml");
    let quick = MismatchStudy::load(&config, true).unwrap();
    let full = MismatchStudy::load(&config, false).unwrap();
    assert!(full.samples.len() > quick.samples.len());
    assert_eq!(quick.samples[..], full.samples[..quick.samples.len()]);

    // Proof 3: on every perturbed plant, PSFL and the paper's QP (no
    // null-space objective) diverge without any push, while both vectoring
    // QPs complete the run at the fixed amplitude.
    for l in &limits[SCHEMES.len()..] {
        match l["scheme"].as_str() {
            "psfl" | "joint-space" => assert_eq!(l["hover_completes"], "false", "{l:?}"),
            _ => assert_eq!(l["completes_at_fixed"], "true", "{l:?}"),
        }
    }

    // Proof 4: two shards merged are the unsharded outputs, byte for byte.
    let sharded = out_dir("mismatch_sharded");
    mismatch(&["--quick", "--shard", "1/2"], &sharded);
    mismatch(&["--quick", "--shard", "2/2"], &sharded);
    let parts: Vec<String> = (1..=2)
        .map(|k| {
            sharded
                .join(format!("mismatch.shard-{k}-of-2.json"))
                .display()
                .to_string()
        })
        .collect();
    mismatch(&["--quick", "merge", &parts[0], &parts[1]], &sharded);
    for f in FILES {
        let a = std::fs::read(out.join(f)).unwrap();
        let b = std::fs::read(sharded.join(f)).unwrap();
        assert!(
            a == b,
            "{f}: the merged shards differ from the unsharded run"
        );
    }
}
