//! `experiments/slurm/sweep.sbatch` without Slurm: run as array tasks 1
//! and 2 of 2 (the environment Slurm would set) and then as the merge job,
//! it writes the outputs of one unsharded `envelope --quick` run, byte for
//! byte; the merge job without every slice fails and writes no table.
#![allow(clippy::unwrap_used, missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::out_dir;

const BIN: &str = env!("CARGO_BIN_EXE_envelope");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The script as Slurm would run it, with `env` set.
fn sweep(out: &Path, env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new("bash");
    cmd.arg(root().join("experiments/slurm/sweep.sbatch"))
        .current_dir(root())
        .env("STUDY", "envelope")
        .env("BIN", BIN)
        .env("OUT", out)
        .env("FLAGS", "--quick")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env_remove("MERGE");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn array_tasks_then_the_merge_job_give_the_unsharded_outputs() {
    let dir = out_dir("slurm");
    let single = dir.join("single");
    let o = Command::new(BIN)
        .current_dir(root())
        .args(["--quick", "--out"])
        .arg(&single)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));

    let swept = dir.join("swept");
    // The merge job before any task has run: refused, nothing written.
    let early = sweep(&swept, &[("SHARDS", "2"), ("MERGE", "1")]);
    assert!(!early.status.success());
    assert!(!swept.join("envelope.csv").exists());
    for k in ["1", "2"] {
        let o = sweep(
            &swept,
            &[("SLURM_ARRAY_TASK_ID", k), ("SLURM_ARRAY_TASK_COUNT", "2")],
        );
        assert!(o.status.success(), "task {k}: {}", stderr(&o));
    }
    // One slice removed: the merge names it and writes no table.
    let second = swept.join("envelope.shard-2-of-2.json");
    let kept = std::fs::read(&second).unwrap();
    std::fs::remove_file(&second).unwrap();
    let o = sweep(&swept, &[("SHARDS", "2"), ("MERGE", "1")]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("2/2") || stderr(&o).contains("shard-2-of-2"),
        "{}",
        stderr(&o)
    );
    assert!(!swept.join("envelope.csv").exists());
    std::fs::write(&second, kept).unwrap();

    let o = sweep(&swept, &[("SHARDS", "2"), ("MERGE", "1")]);
    assert!(o.status.success(), "merge: {}", stderr(&o));
    let mut compared = 0;
    for entry in std::fs::read_dir(&single).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_owned();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !["csv", "md", "toml"].contains(&ext) {
            continue;
        }
        let merged = std::fs::read(swept.join(&name))
            .unwrap_or_else(|e| panic!("{name:?} missing after the merge: {e}"));
        assert!(
            merged == std::fs::read(&path).unwrap(),
            "{name:?} differs between the swept and the single run"
        );
        compared += 1;
    }
    assert!(compared >= 3, "only {compared} files compared");

    // Without SHARDS outside an array, the script says what is missing.
    let o = sweep(&swept, &[("MERGE", "1")]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("SHARDS"), "{}", stderr(&o));
}
