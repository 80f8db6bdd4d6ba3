//! `envelope --quick` end to end: the outputs exist, parse and have one row
//! per (direction, scheme); the figures draw one line per scheme; along
//! +x_W the full pulse train gives Table I's limits (the book's
//! `table1_limits.csv`, from the full campaign) to 0.1 N; and three shards
//! run as separate processes and merged give the unsharded outputs byte for
//! byte, while a missing or a duplicated shard is an error naming it.
#![allow(clippy::unwrap_used, missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

use common::{assert_figure, csv, out_dir};

const BIN: &str = env!("CARGO_BIN_EXE_envelope");

fn config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("envelope.toml")
}

fn envelope(args: &[&str], out: &Path, config: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .arg("--config")
        .arg(config)
        .arg("--out")
        .arg(out)
        .output()
        .expect("envelope runs")
}

fn ok(output: &Output) {
    assert!(
        output.status.success(),
        "envelope failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The schemes of `envelope.toml`.
fn schemes() -> Vec<String> {
    let text = std::fs::read_to_string(config()).unwrap();
    let v: toml::Table = text.parse().unwrap();
    v["schemes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_owned())
        .collect()
}

/// One unsharded `--quick` run, shared by the tests.
fn quick() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = out_dir("envelope-quick");
        ok(&envelope(&["--quick"], &out, &config()));
        out
    })
}

fn limit(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("limit {s:?}"))
}

#[test]
fn quick_outputs_have_a_row_per_direction_and_scheme_and_a_line_per_scheme() {
    let out = quick();
    let schemes = schemes();
    let (header, rows) = csv(&out.join("envelope.csv"));
    assert_eq!(
        header.join(","),
        aphri_experiments::studies::envelope::ENVELOPE_HEADER
    );
    // [quick]: 4 horizontal and 3 vertical directions.
    assert_eq!(rows.len(), 7 * schemes.len());
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[5], schemes[i % schemes.len()], "schemes inner");
        let l = limit(&r[6]);
        assert!((0.0..=30.0).contains(&l), "{r:?}");
        if !r[7].is_empty() {
            assert!(limit(&r[7]) > l, "the failure lies above the limit: {r:?}");
            assert!(!r[9].is_empty(), "a failure has its reason: {r:?}");
        }
        let d: Vec<f64> = r[2..5].iter().map(|v| v.parse().unwrap()).collect();
        let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-5, "{r:?}");
    }
    // +x_W is in both planes (azimuth 0, elevation 0): the same limit.
    for s in &schemes {
        let along_x: Vec<&Vec<String>> =
            rows.iter().filter(|r| &r[5] == s && r[1] == "0").collect();
        assert_eq!(along_x.len(), 2, "{s}");
        assert_eq!(along_x[0][6..], along_x[1][6..], "{s}");
    }
    // The weakest direction of each scheme holds its smallest limit.
    let (_, weakest) = csv(&out.join("weakest.csv"));
    for s in &schemes {
        let least = rows
            .iter()
            .filter(|r| &r[5] == s)
            .map(|r| limit(&r[6]))
            .fold(f64::INFINITY, f64::min);
        let w: Vec<&Vec<String>> = weakest.iter().filter(|r| &r[0] == s).collect();
        assert!(!w.is_empty(), "{s} has a weakest direction");
        for r in w {
            assert_eq!(limit(&r[1]), least, "{s}");
            assert!(
                rows.iter()
                    .any(|e| e[0] == r[2] && e[1] == r[3] && &e[5] == s)
            );
        }
    }
    assert_figure(&out.join("envelope_horizontal.svg"), schemes.len());
    assert_figure(&out.join("envelope_vertical.svg"), schemes.len());
    let md = std::fs::read_to_string(out.join("envelope.md")).unwrap();
    assert!(md.starts_with("## Stability envelope\n"), "{md}");
    assert!(md.contains("(envelope_horizontal.svg)") && md.contains("(envelope_vertical.svg)"));
    assert!(out.join("settings.toml").exists());
}

#[test]
fn along_x_the_full_pulse_train_gives_table1s_limits() {
    // The real settings with +x_W only: one horizontal direction, no vertical.
    let mut v: toml::Table = std::fs::read_to_string(config()).unwrap().parse().unwrap();
    let table1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("table1.toml");
    v.insert(
        "table1".into(),
        toml::Value::String(table1.display().to_string()),
    );
    v["horizontal"]["count"] = toml::Value::Integer(1);
    v["vertical"]["count"] = toml::Value::Integer(0);
    let dir = out_dir("envelope-along-x");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("envelope.toml");
    std::fs::write(&cfg, toml::to_string(&v).unwrap()).unwrap();
    let out = dir.join("out");
    ok(&envelope(&[], &out, &cfg));
    let (_, rows) = csv(&out.join("envelope.csv"));
    let book =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../book/src/generated/table1_limits.csv");
    let (_, table1) = csv(&book);
    let schemes = schemes();
    assert_eq!(rows.len(), schemes.len());
    for (r, s) in rows.iter().zip(&schemes) {
        assert_eq!((r[0].as_str(), r[1].as_str()), ("horizontal", "0"));
        let t = table1
            .iter()
            .find(|t| &t[0] == s && (t[1] == "active-set" || t[1] == "psfl"))
            .unwrap_or_else(|| panic!("{s} in {}", book.display()));
        let (mine, theirs) = (limit(&r[6]), limit(&t[2]));
        assert!(
            (mine - theirs).abs() <= 0.1 + 1e-9,
            "{s}: envelope {mine} N along +x_W, Table I {theirs} N"
        );
    }
}

#[test]
fn three_merged_shards_are_the_unsharded_run_and_a_bad_set_is_an_error() {
    let dir = out_dir("envelope-shards");
    let parts = dir.join("parts");
    // The three slices at once, as separate processes, one thread each.
    let children: Vec<_> = (1..=3)
        .map(|k| {
            Command::new(BIN)
                .args(["--quick", "--shard", &format!("{k}/3")])
                .arg("--config")
                .arg(config())
                .arg("--out")
                .arg(&parts)
                .env("RAYON_NUM_THREADS", "1")
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for child in children {
        ok(&child.wait_with_output().unwrap());
    }
    let part = |k: usize| parts.join(format!("envelope.shard-{k}-of-3.json"));
    let merge = |files: &[usize], out: &Path| {
        let mut args = vec!["merge".to_owned()];
        args.extend(files.iter().map(|&k| part(k).display().to_string()));
        args.push("--quick".into());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        envelope(&args, out, &config())
    };
    let merged = dir.join("merged");
    ok(&merge(&[3, 1, 2], &merged));
    let whole = quick();
    for name in [
        "envelope.csv",
        "weakest.csv",
        "envelope.md",
        "settings.toml",
        "envelope_horizontal.svg",
        "envelope_vertical.svg",
    ] {
        let a = std::fs::read(whole.join(name)).unwrap();
        let b = std::fs::read(merged.join(name)).unwrap();
        assert!(
            a == b,
            "{name} differs between the merged shards and one run"
        );
    }
    // A missing slice and a duplicated one: an error naming the slice, no table.
    let missing = dir.join("missing");
    let out = merge(&[1, 3], &missing);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a missing shard merged: {err}");
    assert!(err.contains("missing slice(s) 2/3"), "{err}");
    assert!(!missing.join("envelope.csv").exists());
    let twice = dir.join("twice");
    let out = merge(&[1, 2, 2, 3], &twice);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a duplicated shard merged: {err}");
    assert!(err.contains("slice 2/3 is given twice"), "{err}");
    assert!(!twice.join("envelope.csv").exists());
}
