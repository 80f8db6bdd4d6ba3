//! `table1 --quick` end to end: every output exists, parses and has the
//! expected columns, the CSVs do not depend on the thread count, and the
//! results have the shape the physics gives (exact below the onset, the
//! best QP scheme past PSFL).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use aphri_experiments::Table1Settings;

fn config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("table1.toml")
}

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run_table1(out: &Path, threads: Option<usize>) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_table1"));
    cmd.arg("--quick")
        .arg("--config")
        .arg(config())
        .arg("--out")
        .arg(out);
    if let Some(n) = threads {
        cmd.env("RAYON_NUM_THREADS", n.to_string());
    }
    let output = cmd.output().expect("table1 runs");
    assert!(
        output.status.success(),
        "table1 failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The records of a CSV, the header first, read by the project's reader
/// (quoted fields may hold commas and quotes).
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let t = aphri_testkit::csv::Table::parse(text, "csv");
    std::iter::once(t.header).chain(t.rows).collect()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The (scheme, solver) columns the settings imply, in order.
fn expected_columns(settings: &Table1Settings) -> Vec<(String, String)> {
    let registry = aphri_control::Registry::with_builtins();
    let mut cols = Vec::new();
    for v in &settings.variants {
        for s in &settings.schemes {
            cols.push((format!("{}{}", s.name, v.suffix), s.solver.clone()));
        }
        if let Some(c) = &settings.solver_check
            && c.variants.as_ref().is_none_or(|vs| vs.contains(&v.name))
        {
            for solver in &c.solvers {
                if registry
                    .build_solver(&aphri_control::SolverConfig::named(solver.clone()))
                    .is_ok()
                {
                    cols.push((format!("{}{}", c.scheme, v.suffix), solver.clone()));
                }
            }
        }
    }
    cols
}

#[test]
fn quick_writes_every_output_with_its_columns() {
    let out = out_dir("table1-quick");
    run_table1(&out, None);
    let settings = Table1Settings::from_file(&config()).unwrap();
    let amplitudes = settings.plan(true).amplitudes;
    let columns = expected_columns(&settings);
    assert!(columns.len() >= 2 * settings.schemes.len());

    // table1.csv: the header, one row per column and amplitude, in order.
    let rows = parse_csv(&read(&out.join("table1.csv")));
    assert_eq!(
        rows[0],
        [
            "scheme",
            "solver",
            "force_n",
            "max_sq_error",
            "stable",
            "reason"
        ]
    );
    assert_eq!(rows.len() - 1, columns.len() * amplitudes.len());
    for (i, row) in rows[1..].iter().enumerate() {
        assert_eq!(row.len(), 6, "row {row:?}");
        let (scheme, solver) = &columns[i / amplitudes.len()];
        assert_eq!(&row[0], scheme);
        assert_eq!(&row[1], solver);
        assert_eq!(
            row[2].parse::<f64>().unwrap(),
            amplitudes[i % amplitudes.len()]
        );
        let e: f64 = row[3].parse().unwrap();
        assert!(e >= 0.0, "max_sq_error {e}");
        match row[4].as_str() {
            "true" => assert!(row[5].is_empty(), "a stable run has no reason: {row:?}"),
            "false" => assert!(!row[5].is_empty(), "an unstable run has a reason: {row:?}"),
            other => panic!("stable is {other}"),
        }
    }

    // limits.csv: one row per column; the limit below the first failure,
    // on the grid or within it.
    let limits = parse_csv(&read(&out.join("limits.csv")));
    assert_eq!(
        limits[0],
        ["scheme", "solver", "limit_n", "first_failure_n"]
    );
    assert_eq!(limits.len() - 1, columns.len());
    let lowest = settings.amplitudes.floor.unwrap_or(amplitudes[0]);
    for (row, (scheme, solver)) in limits[1..].iter().zip(&columns) {
        assert_eq!((&row[0], &row[1]), (scheme, solver));
        let limit = (!row[2].is_empty()).then(|| row[2].parse::<f64>().unwrap());
        let failure = (!row[3].is_empty()).then(|| row[3].parse::<f64>().unwrap());
        match (limit, failure) {
            (Some(l), Some(f)) => assert!(l < f && l >= lowest, "{row:?}"),
            (None, Some(f)) => assert_eq!(f, amplitudes[0]),
            (Some(l), None) => assert_eq!(Some(&l), amplitudes.last()),
            (None, None) => panic!("neither a limit nor a failure: {row:?}"),
        }
    }

    // bisection.csv: same columns; every probe strictly between grid points.
    let bisection = parse_csv(&read(&out.join("bisection.csv")));
    assert_eq!(bisection[0], rows[0]);
    for row in &bisection[1..] {
        let a: f64 = row[2].parse().unwrap();
        assert!(!amplitudes.contains(&a), "probe {a} on the grid");
        assert!(columns.iter().any(|(s, v)| s == &row[0] && v == &row[1]));
    }

    // table1.md: a header row naming every column of each variant, a row
    // per amplitude with a number or "unstable" per column, the limits.
    let md = read(&out.join("table1.md"));
    for v in &settings.variants {
        assert!(md.contains(&format!("Plant: {}", v.name)), "{md}");
    }
    let table_rows: Vec<&str> = md
        .lines()
        .filter(|l| {
            l.starts_with("| ")
                && l.split('|')
                    .nth(1)
                    .is_some_and(|c| c.trim().parse::<f64>().is_ok())
        })
        .collect();
    assert_eq!(table_rows.len(), amplitudes.len() * settings.variants.len());
    for line in &table_rows {
        for c in line.split('|').skip(2).filter(|c| !c.trim().is_empty()) {
            let c = c.trim();
            assert!(
                c == "unstable" || c.parse::<f64>().is_ok(),
                "cell {c:?} in {line}"
            );
        }
    }
    assert_eq!(md.matches("**limit (N)**").count(), settings.variants.len());
    let headers: BTreeSet<&str> = md
        .lines()
        .filter(|l| l.starts_with("| force (N)"))
        .flat_map(|l| {
            l.split('|')
                .skip(2)
                .map(str::trim)
                .filter(|c| !c.is_empty())
        })
        .collect();
    assert_eq!(headers.len(), columns.len());

    // results.json parses and holds every column; settings.toml is the input.
    let json: serde_json::Value = serde_json::from_str(&read(&out.join("results.json"))).unwrap();
    assert_eq!(json["columns"].as_array().unwrap().len(), columns.len());
    assert_eq!(json["quick"], serde_json::Value::Bool(true));
    assert_eq!(read(&out.join("settings.toml")), read(&config()));

    // runs/: a summary per grid and bisection run.
    let runs = out.join("runs");
    let mut summaries = 0;
    for scheme in std::fs::read_dir(&runs).unwrap() {
        for force in std::fs::read_dir(scheme.unwrap().path()).unwrap() {
            let s: serde_json::Value =
                serde_json::from_str(&read(&force.unwrap().path().join("summary.json"))).unwrap();
            assert!(s["max_sq_error"].is_number());
            summaries += 1;
        }
    }
    assert_eq!(summaries, rows.len() - 1 + bisection.len() - 1);
}

#[test]
fn the_csvs_do_not_depend_on_the_thread_count() {
    let one = out_dir("table1-threads-1");
    let two = out_dir("table1-threads-2");
    run_table1(&one, Some(1));
    run_table1(&two, Some(2));
    for name in [
        "table1.csv",
        "limits.csv",
        "bisection.csv",
        "table1.md",
        "results.json",
    ] {
        let a = std::fs::read(one.join(name)).unwrap();
        let b = std::fs::read(two.join(name)).unwrap();
        assert!(a == b, "{name} differs between 1 and 2 threads");
    }
}

/// The physics the quick campaign must show on the ideal plant: every
/// scheme tracks exactly (max e_E'e_E under 1e-6) at 5 N, below the static
/// onset (6.38 N), and the best QP scheme outlasts PSFL.
#[test]
fn the_quick_campaign_has_the_expected_shape() {
    let out = out_dir("table1-shape");
    run_table1(&out, None);
    let rows = parse_csv(&std::fs::read_to_string(out.join("table1.csv")).unwrap());
    let header = &rows[0];
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (scheme, force, error, stable) = (
        col("scheme"),
        col("force_n"),
        col("max_sq_error"),
        col("stable"),
    );
    let mut ideal_schemes = 0;
    for r in &rows[1..] {
        let f: f64 = r[force].parse().unwrap();
        if f == 5.0 && !r[scheme].ends_with("+lag") {
            ideal_schemes += 1;
            assert_eq!(r[stable], "true", "{r:?}");
            let e: f64 = r[error].parse().unwrap();
            assert!(e < 1e-6, "{} at 5 N: {e}", r[scheme]);
        }
    }
    assert!(ideal_schemes >= 10, "{ideal_schemes} schemes");
    let limits = parse_csv(&std::fs::read_to_string(out.join("limits.csv")).unwrap());
    let limit = |name: &str| -> f64 {
        limits[1..]
            .iter()
            .find(|r| r[0] == name && r[1] != "clarabel" && r[1] != "osqp")
            .map(|r| r[2].parse().unwrap())
            .unwrap()
    };
    let best = ["joint-space+tv", "prioritized+tv"]
        .map(limit)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(best > limit("psfl"), "best {best}, psfl {}", limit("psfl"));
}

/// `table1 --config FILE` on settings `text`: exit code 1, exactly
/// `message` (with `FILE` for the settings' path) on stderr, nothing written.
fn refuses(name: &str, text: &str, message: &str) {
    let dir = out_dir(name);
    std::fs::create_dir_all(&dir).expect("the test directory");
    let file = dir.join("table1.toml");
    std::fs::write(&file, text).expect("the settings file");
    let out = dir.join("out");
    let output = Command::new(env!("CARGO_BIN_EXE_table1"))
        .arg("--quick")
        .arg("--config")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("table1 runs");
    assert_eq!(output.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&output.stderr),
        format!(
            "table1: {}\n",
            message.replace("FILE", &file.display().to_string())
        )
    );
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn bad_settings_name_file_line_and_key() {
    let head = "scenario = \"s.toml\"\n[[schemes]]\nname = \"psfl\"\nsolver = \"psfl\"\n";
    refuses(
        "settings-value",
        &format!("{head}[amplitudes]\nresolution = 0.0\n"),
        "FILE:6: amplitudes.resolution: must be finite and positive, got 0",
    );
    refuses(
        "settings-missing",
        &format!("{head}[[schemes]]\nname = \"qp\"\n"),
        "FILE:5: schemes[1].solver: required, but missing",
    );
    refuses(
        "settings-empty",
        "",
        "FILE: scenario: required, but missing",
    );
    refuses(
        "settings-syntax",
        &format!("{head}[pulses]\ncount = = 3\n"),
        "FILE:6: extra `=`, expected nothing",
    );
}
