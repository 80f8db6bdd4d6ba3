//! `experiments/slurm/sweep.sbatch`, both ways: without Slurm, run as array
//! tasks 1 and 2 of 2 (the environment Slurm would set) and then as the
//! merge job, it writes the outputs of one unsharded `envelope --quick` run,
//! byte for byte, and the merge job without every slice fails and writes no
//! table; on a real Slurm (ignored unless one runs: `make test-slurm` starts
//! one), the documented submission does the same through `sbatch`.
#![allow(clippy::unwrap_used, missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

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

/// One unsharded `envelope --quick` run into `out`.
fn unsharded(out: &Path) -> PathBuf {
    let o = Command::new(BIN)
        .current_dir(root())
        .args(["--quick", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    out.to_owned()
}

/// Every table, report and settings file of the unsharded run is in
/// `swept`, with the same bytes.
fn assert_same_outputs(single: &Path, swept: &Path) {
    let mut compared = 0;
    for entry in std::fs::read_dir(single).unwrap() {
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
}

#[test]
fn array_tasks_then_the_merge_job_give_the_unsharded_outputs() {
    let dir = out_dir("slurm");
    let single = unsharded(&dir.join("single"));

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
    assert_same_outputs(&single, &swept);

    // Without SHARDS outside an array, the script says what is missing.
    let o = sweep(&swept, &[("MERGE", "1")]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("SHARDS"), "{}", stderr(&o));
}

/// `sbatch --parsable <args> sweep.sbatch` from `logs` (where the logs go),
/// with the environment of the book's submission for a 2-way
/// `envelope --quick` sweep into `swept`, then `env`: the job id.
fn sbatch(logs: &Path, swept: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let mut cmd = Command::new("sbatch");
    cmd.current_dir(logs)
        .arg("--parsable")
        .args(args)
        .arg(root().join("experiments/slurm/sweep.sbatch"))
        .env("STUDY", "envelope")
        .env("SHARDS", "2")
        .env("CONFIG", root().join("experiments/envelope.toml"))
        .env("BIN", BIN)
        .env("OUT", swept)
        .env("FLAGS", "--quick");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd
        .output()
        .unwrap_or_else(|e| panic!("sbatch: {e} (make test-slurm starts a Slurm)"));
    assert!(o.status.success(), "sbatch {args:?}: {}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    // `id` or `id;cluster`.
    let id = out.trim().split(';').next().unwrap().to_owned();
    assert!(
        !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()),
        "sbatch printed {out:?}"
    );
    id
}

/// Cancels its jobs when dropped: none outlives the test, pass or fail.
struct Jobs(Vec<String>);

impl Drop for Jobs {
    fn drop(&mut self) {
        let _ = Command::new("scancel").args(&self.0).status();
    }
}

/// States (squeue's `%T`) that end a job other than COMPLETED.
const FAILED: &[&str] = &[
    "FAILED",
    "CANCELLED",
    "TIMEOUT",
    "NODE_FAIL",
    "OUT_OF_MEMORY",
    "BOOT_FAIL",
    "DEADLINE",
    "PREEMPTED",
];

/// Reasons (squeue's `%r`) of a pending job that no wait ends.
const NEVER: &[&str] = &[
    "PartitionConfig",
    "DependencyNeverSatisfied",
    "BadConstraints",
    "PartitionNodeLimit",
    "PartitionTimeLimit",
];

/// Waits, at most `limit`, until squeue lists every one of `expected`
/// (job ids, array tasks as `id_k`) of `jobs` as COMPLETED. Fails at once
/// when one of them ended otherwise or is pending for a reason that never
/// clears, and at `limit` when they are still pending or running: the
/// error has squeue's lines (state and pending reason) and every log.
fn wait_completed(
    jobs: &Jobs,
    expected: &[String],
    logs: &Path,
    limit: Duration,
) -> Result<(), String> {
    let start = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["--noheader", "--states=all", "--format=%i|%T|%r", "--jobs"])
            .arg(jobs.0.join(","))
            .output()
            .unwrap();
        if !o.status.success() {
            return Err(format!("squeue: {}", stderr(&o)));
        }
        let text = String::from_utf8(o.stdout).unwrap();
        let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split('|').collect()).collect();
        let report = |what: String| {
            let mut s = format!("{what}\nsqueue (job|state|reason):\n{text}");
            let mut files: Vec<_> = std::fs::read_dir(logs)
                .unwrap()
                .map(|e| e.unwrap().path())
                .collect();
            files.sort();
            for f in files {
                let log = std::fs::read_to_string(&f).unwrap_or_default();
                s += &format!("--- {} ---\n{log}", f.display());
            }
            s
        };
        if let Some(l) = lines.iter().find(|l| {
            l.len() == 3 && (FAILED.contains(&l[1]) || (l[1] == "PENDING" && NEVER.contains(&l[2])))
        }) {
            return Err(report(format!(
                "job {} is {} (reason {})",
                l[0], l[1], l[2]
            )));
        }
        let completed = |id: &String| {
            lines
                .iter()
                .any(|l| l.len() == 3 && l[0] == id && l[1] == "COMPLETED")
        };
        if expected.iter().all(completed) {
            return Ok(());
        }
        if start.elapsed() > limit {
            return Err(report(format!(
                "after {limit:?}, not every job of {expected:?} has completed"
            )));
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// The merge's flags of the book's submission, after `after`.
fn merge_args(after: &str) -> [&str; 3] {
    [
        after,
        "--export=ALL,MERGE=1",
        "--output=slurm-%x-merge-%j.out",
    ]
}

#[test]
#[ignore = "needs a running Slurm: make test-slurm starts one"]
fn real_slurm_sbatch_of_the_array_then_the_merge_gives_the_unsharded_outputs() {
    let dir = out_dir("slurm-cluster");
    let single = unsharded(&dir.join("single"));
    let swept = dir.join("swept");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    // The book's submission (Running large sweeps), from `logs`.
    let array = sbatch(&logs, &swept, &["--array=1-2"], &[]);
    let mut jobs = Jobs(vec![array.clone()]);
    let after = format!("--dependency=afterok:{array}");
    let merge = sbatch(&logs, &swept, &merge_args(&after), &[]);
    jobs.0.push(merge.clone());
    let expected = [format!("{array}_1"), format!("{array}_2"), merge.clone()];
    if let Err(e) = wait_completed(&jobs, &expected, &logs, Duration::from_secs(300)) {
        panic!("{e}");
    }
    assert_same_outputs(&single, &swept);
    // One log per array task and one for the merge, named after its job.
    let mut names: Vec<String> = std::fs::read_dir(&logs)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let mut want = vec![
        format!("slurm-aphri-sweep-{array}_1.out"),
        format!("slurm-aphri-sweep-{array}_2.out"),
        format!("slurm-aphri-sweep-merge-{merge}.out"),
    ];
    want.sort();
    assert_eq!(names, want);
}

#[test]
#[ignore = "needs a running Slurm: make test-slurm starts one"]
fn real_slurm_a_task_larger_than_every_node_fails_the_wait_with_its_reason() {
    let dir = out_dir("slurm-too-large");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let o = Command::new("sinfo")
        .args(["--noheader", "--format=%c"])
        .output()
        .unwrap();
    assert!(o.status.success(), "sinfo: {}", stderr(&o));
    let most: u32 = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| l.trim().trim_end_matches('+').parse::<u32>().unwrap())
        .max()
        .unwrap();
    let cpus = format!("--cpus-per-task={}", most + 1);
    let array = sbatch(&logs, &dir.join("swept"), &["--array=1-2", &cpus], &[]);
    let jobs = Jobs(vec![array.clone()]);
    let expected = [format!("{array}_1"), format!("{array}_2")];
    let e = wait_completed(&jobs, &expected, &logs, Duration::from_secs(60)).unwrap_err();
    assert!(e.contains("PENDING (reason PartitionConfig)"), "{e}");
}

#[test]
#[ignore = "needs a running Slurm: make test-slurm starts one"]
fn real_slurm_a_failed_task_fails_the_wait_with_its_log_and_holds_the_merge() {
    let dir = out_dir("slurm-failed-task");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let swept = dir.join("swept");
    let missing = [("BIN", "/nonexistent/envelope")];
    let array = sbatch(&logs, &swept, &["--array=1-2"], &missing);
    let mut jobs = Jobs(vec![array.clone()]);
    let after = format!("--dependency=afterok:{array}");
    let merge = sbatch(&logs, &swept, &merge_args(&after), &missing);
    jobs.0.push(merge.clone());
    let expected = [format!("{array}_1"), format!("{array}_2"), merge.clone()];
    let e = wait_completed(&jobs, &expected, &logs, Duration::from_secs(60)).unwrap_err();
    assert!(e.contains("is FAILED"), "{e}");
    assert!(e.contains("/nonexistent/envelope is missing"), "{e}");
    // The merge stays held, its dependency never satisfied, and has not run.
    let reason = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["--noheader", "--format=%T|%r", "--jobs", &merge])
            .output()
            .unwrap();
        let line = String::from_utf8(o.stdout).unwrap();
        if line.trim() == "PENDING|DependencyNeverSatisfied" {
            break;
        }
        assert!(
            line.trim().starts_with("PENDING") && reason.elapsed() < Duration::from_secs(30),
            "the merge: {line:?}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    assert!(!swept.join("envelope.csv").exists());
}
