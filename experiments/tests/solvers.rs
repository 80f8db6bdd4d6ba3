//! `solvers --quick` end to end: the outputs exist, parse and have the
//! expected shape; every solver that reaches the reference's tolerance
//! drives a closed loop within 1e-6 m of the active set's (the reference's
//! own rerun exactly); the deterministic tables do not depend on how the
//! units are sharded (the timings, a measurement, are apart).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{assert_figure, csv, out_dir};

fn solvers(args: &[&str], out: &Path) {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("solvers.toml");
    let output = Command::new(env!("CARGO_BIN_EXE_solvers"))
        .arg("--quick")
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .expect("solvers runs");
    assert!(
        output.status.success(),
        "solvers {args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn quick_study_replays_every_solver_and_compares_the_loops() {
    let out = out_dir("solvers_quick");
    solvers(&[], &out);
    let (header, rows) = csv(&out.join("solvers.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    // active-set, clarabel and psfl always; osqp and osqp-tight with the feature.
    let names: Vec<&str> = rows.iter().map(|r| r[col("solver")].as_str()).collect();
    assert_eq!(names[0], "active-set");
    assert!(
        names.contains(&"clarabel") && names.contains(&"psfl"),
        "{names:?}"
    );
    assert_eq!(rows.len(), if cfg!(feature = "osqp") { 5 } else { 3 });
    let problems: usize = rows[0][col("problems")].parse().unwrap();
    assert_eq!(problems, 1500, "one problem per 1 ms control step");

    // The reference's own rerun is the same loop, bit for bit.
    assert_eq!(
        rows[0][col("max_ee_difference_m")].parse::<f64>().unwrap(),
        0.0
    );
    assert_eq!(rows[0][col("same_tolerance")], "true");
    // The proof: every solver at the reference's tolerance drives the same
    // closed loop to 1e-6 m. Clarabel at least is such a solver.
    let mut same = 0;
    for r in &rows {
        if r[col("same_tolerance")] == "true" {
            same += 1;
            let d: f64 = r[col("max_ee_difference_m")].parse().unwrap();
            assert!(d <= 1e-6, "{}: {d} m", r[col("solver")]);
            assert_eq!(r[col("completed")], "true");
            assert_eq!(r[col("within_closed_loop_tolerance")], "true");
        }
    }
    assert!(same >= 2, "{rows:?}");
    // PSFL does not solve the QP: far from its optimum.
    let psfl = rows.iter().find(|r| r[col("solver")] == "psfl").unwrap();
    assert_eq!(psfl[col("same_tolerance")], "false");
    assert!(psfl[col("max_suboptimality")].parse::<f64>().unwrap() > 1e-3);

    let (theader, trows) = csv(&out.join("timings.csv"));
    assert_eq!(
        theader,
        ["solver", "solves", "median_ns", "p99_ns", "max_ns"]
    );
    assert_eq!(trows.len(), rows.len());
    for t in &trows {
        let v: Vec<u64> = t[2..].iter().map(|x| x.parse().unwrap()).collect();
        assert!(v[0] > 0 && v[0] <= v[1] && v[1] <= v[2], "{t:?}");
    }
    let (sheader, srows) = csv(&out.join("suboptimality.csv"));
    assert_eq!(sheader.len(), 2 + rows.len());
    assert_eq!(srows.len(), problems);

    assert_figure(&out.join("solve_times.svg"), rows.len());
    assert_figure(&out.join("ee_difference.svg"), rows.len() - 1);
    assert_figure(&out.join("suboptimality.svg"), rows.len());

    // Two shards merged give the same deterministic tables.
    let sharded = out_dir("solvers_quick_shards");
    solvers(&["--shard", "1/2"], &sharded);
    solvers(&["--shard", "2/2"], &sharded);
    let parts: Vec<PathBuf> = (1..=2)
        .map(|k| sharded.join(format!("solvers.shard-{k}-of-2.json")))
        .collect();
    let mut args = vec!["merge"];
    let parts_text: Vec<String> = parts.iter().map(|p| p.display().to_string()).collect();
    args.extend(parts_text.iter().map(String::as_str));
    solvers(&args, &sharded);
    for f in ["solvers.csv", "suboptimality.csv", "solvers.md"] {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap(),
            std::fs::read_to_string(sharded.join(f)).unwrap(),
            "{f}"
        );
    }
}
