//! `aphri simulate`: the files it writes (log.csv with units, summary.json,
//! the resolved scenario.toml), the refusal of a non-empty output directory
//! without `--force` and the replacement of every file it owns with it, a
//! bad scenario's exit code and message (also a run too long or of no step,
//! a meaningless bound), an unstable run as a result, the same bytes from
//! two runs, nothing on stderr through a pipe, and the default figures in
//! `DIR/plots/`.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use aphri::sim::Scenario;
use aphri_testkit::csv::Table;
use aphri_testkit::svg;
use serde_json::Value;

/// An empty directory of its own for the test `name`.
fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("aphri-cli-simulate-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scenario file in `dir` on the bundled model (absolute path) with `rest`.
fn scenario(dir: &Path, rest: &str) -> PathBuf {
    let model = std::fs::canonicalize(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/hexarotor_arm.toml"),
    )
    .unwrap();
    let model = toml::Value::String(model.display().to_string());
    let path = dir.join("scenario.toml");
    std::fs::write(&path, format!("model = {model}\n{rest}")).unwrap();
    path
}

/// Half a second of hover.
const SHORT: &str = "duration = 0.5\n[controller.null_space]\nobjectives = []\n";

fn simulate(args: &[&Path], force: bool) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_aphri"));
    cmd.arg("simulate").args(args);
    if force {
        cmd.arg("--force");
    }
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

fn run(file: &Path, out: &Path, force: bool) -> Output {
    simulate(&[file, Path::new("--out"), out], force)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn writes_the_log_the_summary_and_the_resolved_scenario() {
    let dir = temp_dir("writes");
    let file = scenario(&dir, SHORT);
    let out = dir.join("out");
    let o = run(&file, &out, false);
    assert!(o.status.success(), "{}", stderr(&o));
    // The progress bar draws only on a terminal: nothing on a pipe.
    assert_eq!(stderr(&o), "");

    let log = Table::read(&out.join("log.csv"));
    let header = &log.header;
    for name in header {
        let (base, unit) = name
            .strip_suffix(']')
            .and_then(|n| n.split_once('['))
            .unwrap_or_else(|| panic!("column {name:?} has no [unit]"));
        assert!(!base.is_empty() && !unit.is_empty(), "{name}");
    }
    for column in ["t[s]", "ee_x[m]", "sq_error[1]", "qp_status[code]"] {
        assert!(header.iter().any(|h| h == column), "{column} in {header:?}");
    }
    // Wall times stay out of the log unless asked for.
    assert!(!header.iter().any(|h| h == "solve_time[ns]"), "{header:?}");
    let rows = log.numbers();
    // One row per control step at 1 kHz: t = 0, 1 ms, ..., 499 ms.
    assert_eq!(rows.len(), 500);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len(), "row {k}");
        assert!(row.iter().all(|v| v.is_finite()), "row {k}: {row:?}");
        assert!((row[0] - k as f64 * 1e-3).abs() < 1e-12, "t of row {k}");
    }

    let s = summary(&out);
    for key in [
        "status",
        "reason",
        "duration_s",
        "max_sq_error",
        "rms_position_error_m",
        "rms_orientation_error_rad",
        "saturation_fraction",
        "peak_tilt_deg",
        "fallback_steps",
        "fault_steps",
        "first_fault",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}: {s}");
    }
    // The wall times are in timing.json, not in the deterministic summary.
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("timing.json")).unwrap()).unwrap();
    for key in [
        "solve_time_median_ns",
        "solve_time_p99_ns",
        "realtime_factor",
    ] {
        assert!(
            s.get(key).is_none(),
            "summary.json holds the wall time {key}: {s}"
        );
        assert!(
            timing[key].as_f64().unwrap() > 0.0,
            "timing.json: {key}: {timing}"
        );
    }
    assert_eq!(s["fault_steps"], 0);
    assert_eq!(s["first_fault"], "");
    assert_eq!(s["status"], "completed");
    assert_eq!(s["reason"], "");
    assert!((s["duration_s"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(s["steps"], 500);
    // Both real-time factors are printed: the stepping loop's and the whole command's.
    let line = String::from_utf8_lossy(&o.stdout);
    assert!(
        line.contains("x real time simulating") && line.contains("x end to end"),
        "{line}"
    );
    // Hover at an equilibrium: the error stays tiny.
    assert!(s["max_sq_error"].as_f64().unwrap() < 1e-12, "{s}");

    // The resolved scenario parses back as a scenario, from its own directory.
    let resolved = Scenario::from_file(&out.join("scenario.toml")).unwrap();
    let original = Scenario::from_file(&file).unwrap();
    assert_eq!(resolved.spec, original.spec);
    resolved.build().unwrap();
}

#[test]
fn refuses_a_non_empty_output_directory_without_force() {
    let dir = temp_dir("force");
    let file = scenario(&dir, "duration = 0.01\n");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("old.txt"), "keep me").unwrap();

    let o = run(&file, &out, false);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("not empty") && e.contains("--force"), "{e}");
    assert!(!out.join("log.csv").exists());
    assert!(!out.join("summary.json").exists());

    let o = run(&file, &out, true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(summary(&out)["status"], "completed");
    assert_eq!(
        std::fs::read_to_string(out.join("log.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 10
    );
    // Into an empty directory, no --force is needed.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = run(&file, &empty, false);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_bad_scenario_exits_1_naming_the_key_path() {
    let dir = temp_dir("bad");
    let file = scenario(&dir, "duration = 1.0\n[rates]\ncontrol = 0.0\n");
    let out = dir.join("out");
    let o = run(&file, &out, false);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        format!(
            "aphri simulate: {}:4: rates.control: must be a finite number > 0, got 0\n",
            file.display()
        )
    );
    assert!(!out.join("summary.json").exists());

    let file = scenario(&dir, "[human]\nkind = \"replay\"\nfile = \"gone.csv\"\n");
    let o = run(&file, &out, false);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    let head = format!(
        "aphri simulate: {}:4: human.file: no replay file at ",
        file.display()
    );
    assert!(e.starts_with(&head) && e.contains("gone.csv"), "{e}");

    let o = simulate(&[&dir.join("absent.toml"), Path::new("--out"), &out], false);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("absent.toml"), "{}", stderr(&o));
}

#[test]
fn an_unstable_run_is_a_result() {
    let dir = temp_dir("unstable");
    let file = scenario(
        &dir,
        "duration = 3.0\n[human]\nkind = \"pulse-train\"\namplitude = 400.0\n\
         direction = [1.0, 0.0, 0.0]\nstart = 0.1\nwidth = 2.0\ngap = 0.0\ncount = 1\n",
    );
    let out = dir.join("out");
    let o = run(&file, &out, false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let s = summary(&out);
    assert_eq!(s["status"], "unstable", "{s}");
    assert!(!s["reason"].as_str().unwrap().is_empty(), "{s}");
    let t = s["duration_s"].as_f64().unwrap();
    assert!(t > 0.1 && t < 3.0, "{s}");
    // Everything until the stop is kept, and finite.
    let rows = Table::read(&out.join("log.csv")).numbers();
    assert_eq!(rows.len() as u64, s["steps"].as_u64().unwrap());
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn writes_the_default_plots_each_a_parsable_svg() {
    let dir = temp_dir("plots");
    let phased = "[human]\nkind = \"phased\"\n\
        [[human.phases]]\nname = \"rest\"\nstart = 0.0\nend = 0.2\ninput = { kind = \"none\" }\n\
        [[human.phases]]\nname = \"push\"\nstart = 0.2\nend = inf\n\
        input = { kind = \"pulse-train\", amplitude = 2.0, direction = [1.0, 0.0, 0.0], \
        start = 0.0, width = 0.1, gap = 0.1, count = 1, edge = 0.02 }\n";
    let file = scenario(&dir, &format!("{SHORT}{phased}"));
    let out = dir.join("out");
    let o = run(&file, &out, false);
    assert!(o.status.success(), "{}", stderr(&o));
    // (file, series, panels): 6 rotors, 3 arm joints on the bundled robot.
    let expected = [
        ("ee_position.svg", 9, 3),
        ("orientation_error.svg", 3, 1),
        ("thrusts.svg", 12, 2),
        ("rotor_speeds.svg", 6, 1),
        ("base_attitude.svg", 2, 1),
        ("human_wrench.svg", 3, 1),
    ];
    let mut written: Vec<String> = std::fs::read_dir(out.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    written.sort();
    let mut names: Vec<String> = expected.iter().map(|e| e.0.to_owned()).collect();
    names.sort();
    assert_eq!(written, names);
    for (name, series, panels) in expected {
        let el = svg::read(&out.join("plots").join(name));
        assert_eq!(el.first().map(|e| e.name.as_str()), Some("svg"), "{name}");
        let of = |class: &'static str| el.iter().filter(move |e| e.is(class));
        assert_eq!(of("series").count(), series, "{name}");
        // Both phases shaded in every panel.
        for phase in ["rest", "push"] {
            let shaded = of("phase")
                .filter(|e| e.name == "rect" && e.data_name() == Some(phase))
                .count();
            assert_eq!(shaded, panels, "{name}: {phase}");
        }
    }
    // The bounds: the controller's thrusts, the model's rotor speeds.
    let limits = |name: &str| -> Vec<String> {
        let mut l: Vec<String> = svg::of_class(&svg::read(&out.join("plots").join(name)), "limit")
            .into_iter()
            .filter_map(|e| e.data_name().map(str::to_owned))
            .collect();
        l.dedup();
        l
    };
    assert_eq!(
        limits("thrusts.svg"),
        ["thrust min", "thrust max", "thrust min", "thrust max"]
    );
    assert_eq!(limits("rotor_speeds.svg"), ["speed min", "speed max"]);
    // The other outputs are still there.
    for f in ["log.csv", "summary.json", "scenario.toml"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

/// A scenario that must be refused before anything runs: exit code 1, the
/// key on stderr, no panic, no output directory.
fn assert_refused(name: &str, rest: &str, key: &str, words: &str) {
    let dir = temp_dir(name);
    let file = scenario(&dir, rest);
    let out = dir.join("out");
    let o = run(&file, &out, false);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{name}: {e}");
    // `file:line: key: what`, the line that of the key in the file.
    let place = format!("{}:", file.display());
    assert!(e.contains(&place), "{name}: {e}");
    assert!(e.contains(&format!(": {key}: ")), "{name}: {e}");
    assert!(e.contains(words), "{name}: {e}");
    assert!(!e.contains("panicked"), "{name}: {e}");
    assert!(!out.exists(), "{name}: {} was created", out.display());
}

#[test]
fn refuses_a_run_too_long_for_the_limits_before_it_starts() {
    // Before: an abort, "memory allocation of 960000000000000960 bytes failed".
    assert_refused(
        "long",
        "duration = 1e12\n",
        "duration",
        "over the limit of 1e8",
    );
    assert_refused(
        "rate",
        "[rates]\ncontrol = 1e12\nphysics = 2e12\n",
        "rates.control",
        "must be at most 1000000 Hz, got 1000000000000",
    );
    // 2e7 control steps are allowed, but not a log of 2e7 rows.
    assert_refused(
        "output",
        "duration = 20000.0\n",
        "record.every",
        "over the limit of 1e9: set record.every to 3 or more",
    );
}

#[test]
fn refuses_a_run_of_no_control_step() {
    // Before: "completed after 0.000 s", exit code 0.
    assert_refused("zero", "duration = 0.0004\n", "duration", "no control step");
}

#[test]
fn refuses_a_tilt_bound_no_tilt_reaches() {
    assert_refused(
        "tilt",
        "[stop]\nmax_tilt_deg = 400.0\n",
        "stop.max_tilt_deg",
        "must be at most 180 deg, got 400",
    );
}

#[test]
fn force_replaces_every_file_it_owns_and_leaves_the_others() {
    let dir = temp_dir("replace");
    let out = dir.join("out");
    let o = run(&scenario(&dir, SHORT), &out, false);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("plots/thrusts.svg").is_file());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // A run that records nothing writes no figures: the old ones go.
    // (`scenario` writes one file: each run writes its scenario anew.)
    let quiet = || scenario(&dir, "duration = 0.01\n[record]\nenabled = false\n");
    let o = run(&quiet(), &out, true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("plots").exists(), "the old run's plots/ is left");
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 1, "header only: {log}");
    assert_eq!(summary(&out)["steps"], 10);
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    // A file of the user's inside plots/ stays, and so does plots/.
    let o = run(&scenario(&dir, SHORT), &out, true);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(out.join("plots/mine.svg"), "<svg/>").unwrap();
    let o = run(&quiet(), &out, true);
    assert!(o.status.success(), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(out.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["mine.svg"]);
}

#[test]
fn two_runs_of_one_scenario_give_the_same_outputs_byte_for_byte() {
    let dir = temp_dir("same");
    let noisy = "duration = 0.3\nseed = 5\n[plant.noise]\nposition = 0.001\nforce = 0.5\n\
        [plant.rotors]\nlag = true\n[human]\nkind = \"pulse-train\"\namplitude = 5.0\n\
        direction = [1.0, 0.0, 0.0]\nstart = 0.1\nwidth = 0.1\ngap = 0.0\ncount = 1\n";
    let file = scenario(&dir, noisy);
    let (a, b) = (dir.join("a"), dir.join("b"));
    for out in [&a, &b] {
        let o = run(&file, out, false);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let log = |out: &Path| std::fs::read(out.join("log.csv")).unwrap();
    assert_eq!(log(&a).iter().filter(|&&c| c == b'\n').count(), 1 + 300);
    assert!(
        log(&a) == log(&b),
        "two runs of one scenario, different log.csv"
    );
    // So are the summary and the resolved scenario: only timing.json differs.
    for file in ["summary.json", "scenario.toml"] {
        let read = |out: &Path| std::fs::read(out.join(file)).unwrap();
        assert!(
            read(&a) == read(&b),
            "two runs of one scenario, different {file}"
        );
    }
    // The wall times, asked for, come as the last column.
    let timed = scenario(&dir, &format!("{noisy}[record]\nsolve_times = true\n"));
    let c = dir.join("c");
    let o = run(&timed, &c, false);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(log(&c)).unwrap();
    assert!(
        text.lines()
            .next()
            .unwrap()
            .ends_with(",fallback[1],solve_time[ns]")
    );
}

/// `aphri simulate FILE` on a scenario whose text is `text`: exit code 1,
/// exactly `message` (with `FILE` for the scenario's path) on stderr, no
/// panic and nothing written.
fn refuses(name: &str, text: &str, message: &str) {
    refuses_in(&temp_dir(name), text, message);
}

/// As [`refuses`], with the scenario written into `dir` (which may hold the
/// files it names).
fn refuses_in(dir: &Path, text: &str, message: &str) {
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let o = run(&file, &out, false);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "aphri simulate: {}\n",
            message.replace("FILE", &file.display().to_string())
        )
    );
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn an_empty_scenario_or_one_without_model_names_model() {
    refuses("empty", "", "FILE: model: required, but missing");
    refuses(
        "no-model",
        "duration = 1.0\n[rates]\ncontrol = 500.0\n",
        "FILE: model: required, but missing",
    );
}

#[test]
fn a_urdf_given_as_the_scenario_or_as_its_model_is_named_as_such() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/hexarotor_arm.urdf");
    refuses(
        "urdf-scenario",
        &std::fs::read_to_string(&urdf).unwrap(),
        "FILE: this is a URDF (XML), not a TOML scenario",
    );
    let urdf = std::fs::canonicalize(urdf).unwrap();
    refuses(
        "urdf-model",
        &format!(
            "duration = 0.5\nmodel = {}\n",
            toml::Value::String(urdf.display().to_string())
        ),
        &format!(
            "FILE:2: model: {} is a URDF (XML), not a model manifest (the TOML file that names the URDF, its base, end-effector and rotor links)",
            urdf.display()
        ),
    );
}

#[test]
fn an_error_in_the_urdf_names_the_urdf_file_and_line() {
    let dir = temp_dir("bad-urdf");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let urdf = std::fs::read_to_string(root.join("hexarotor_arm.urdf")).unwrap();
    let from = r#"<joint name="arm_joint_2" type="revolute">"#;
    assert!(urdf.contains(from), "test bug: {from} not in the URDF");
    let urdf = urdf.replacen(from, r#"<joint name="arm_joint_2" type="planar">"#, 1);
    let line = urdf[..urdf.find(r#"<joint name="arm_joint_2""#).unwrap()]
        .matches('\n')
        .count()
        + 1;
    std::fs::write(dir.join("hexarotor_arm.urdf"), &urdf).unwrap();
    std::fs::copy(
        root.join("hexarotor_arm.toml"),
        dir.join("hexarotor_arm.toml"),
    )
    .unwrap();
    refuses_in(
        &dir,
        "model = \"hexarotor_arm.toml\"\nduration = 0.5\n",
        &format!(
            "{}:{line}: joint `arm_joint_2`: unsupported type `planar` (use revolute, continuous, prismatic or fixed)",
            dir.join("hexarotor_arm.urdf").display()
        ),
    );
}
