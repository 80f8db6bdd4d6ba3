//! Scenario files: every shipped scenario parses, validates and builds; every
//! kind of bad scenario is an error naming the file, the key path, the value
//! and what was expected; the resolved copy runs from another directory.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::{Path, PathBuf};

use aphri_sim::{Scenario, SimError};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The bundled model's manifest, absolute.
fn model() -> PathBuf {
    std::fs::canonicalize(root().join("models/hexarotor_arm.toml")).unwrap()
}

/// `path` as a TOML string.
fn quoted(path: &Path) -> String {
    toml::Value::String(path.display().to_string()).to_string()
}

/// A short scenario on the bundled model with `rest` appended.
fn text(rest: &str) -> String {
    format!("model = {}\nduration = 0.05\n{rest}", quoted(&model()))
}

/// An empty directory of its own for the test `name`.
fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("aphri-sim-scenario-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn parse(text: &str) -> Result<Scenario, SimError> {
    Scenario::from_str(text, Path::new("bad.toml"), &root())
}

/// The scenario error's (file, line, key, reason); panics on anything else.
fn scenario_error(e: SimError) -> (String, Option<usize>, String, String) {
    match e {
        SimError::Scenario {
            file,
            line,
            key,
            reason,
        } => (file, line, key, reason),
        other => panic!("expected a scenario error, got {other}"),
    }
}

/// The error of parsing `rest` after the scenario's head: its key path is
/// `key`, its file `bad.toml`, its line `line` (`None`: no line), and its
/// reason contains every one of `says`.
fn rejects(rest: &str, key: &str, line: Option<usize>, says: &[&str]) -> String {
    let e = parse(&text(rest)).expect_err("a bad scenario was accepted");
    check(e, "bad.toml", key, line, says)
}

/// Checks the parts of a scenario error and that it shows as
/// `file:line: key: reason`.
fn check(e: SimError, file: &str, key: &str, line: Option<usize>, says: &[&str]) -> String {
    let shown = e.to_string();
    let (f, l, k, reason) = scenario_error(e);
    assert_eq!(k, key, "key path of: {shown}");
    assert_eq!(f, file, "file of: {shown}");
    assert_eq!(l, line, "line of: {shown}");
    for s in says {
        assert!(reason.contains(s), "{shown:?} does not say {s:?}");
    }
    assert_eq!(
        shown,
        aphri_model::place::located(file, line, key, &reason),
        "the shape file:line: key: reason"
    );
    shown
}

/// The error of building the (valid) scenario `rest`.
fn build_error(rest: &str) -> SimError {
    let scenario = parse(&text(rest)).unwrap();
    match scenario.build() {
        Ok(_) => panic!("a bad scenario was built"),
        Err(e) => e,
    }
}

#[test]
fn every_shipped_scenario_parses_validates_builds_and_resolves() {
    let dir = root().join("experiments/scenarios");
    let elsewhere = temp_dir("golden");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let scenario = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        scenario.validate().unwrap();
        let mut sim = scenario.build().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(sim.step(), None, "{name}: the first step ends the run");

        // The resolved copy parses from another directory, equal to the
        // original but for the model path, and builds.
        let resolved = scenario.resolved_toml().unwrap();
        let copy = elsewhere.join(&name);
        std::fs::write(&copy, &resolved).unwrap();
        let again = Scenario::from_file(&copy).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(again.spec.model, model(), "{name}");
        let mut spec = again.spec.clone();
        spec.model = scenario.spec.model.clone();
        assert_eq!(spec, scenario.spec, "{name}");
        again
            .build()
            .unwrap_or_else(|e| panic!("{name} resolved: {e}"));
        assert_eq!(again.resolved_toml().unwrap(), resolved, "{name}");
        names.push(name);
    }
    names.sort();
    for expected in ["guided.toml", "hover.toml", "pulses.toml"] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} in {names:?}"
        );
    }
}

#[test]
fn unknown_key_at_the_top_level() {
    rejects(
        "seeed = 3\n",
        "seeed",
        Some(3),
        &["unknown field `seeed`", "`seed`"],
    );
}

#[test]
fn unknown_key_in_plant_rotors() {
    rejects(
        "[plant.rotors]\nlag = true\nlagg = true\n",
        "plant.rotors.lagg",
        Some(5),
        &["unknown field `lagg`", "`lag`", "`speed_limits`"],
    );
}

const PULSES: &str = "[human]\nkind = \"pulse-train\"\namplitude = 10.0\ndirection = [1.0, 0.0, 0.0]\nstart = 0.0\nwidth = 1.0\ngap = 1.0\ncount = 1\n";

#[test]
fn unknown_key_inside_human_is_named_at_its_own_line() {
    // serde points at `[human]`; the error names the key and its line.
    rejects(
        &format!("{PULSES}amplitud = 3.0\n"),
        "human.amplitud",
        Some(11),
        &["unknown field `amplitud`", "`amplitude`"],
    );
    // In a phase's input given as a table...
    rejects(
        "[human]\nkind = \"phased\"\n[[human.phases]]\nname = \"a\"\nstart = 0.0\nend = 1.0\n\
         [human.phases.input]\nkind = \"none\"\n[[human.phases]]\nname = \"b\"\nstart = 1.0\n\
         end = 2.0\n[human.phases.input]\nkind = \"pulse-train\"\namplitude = 1.0\n\
         direction = [1.0, 0.0, 0.0]\nstart = 0.0\nwidth = 1.0\ngap = 0.0\ncount = 1\nbogus = 1\n",
        "human.phases[1].input.bogus",
        Some(23),
        &["unknown field `bogus`", "`amplitude`"],
    );
    // ...and inline, in a sum's term.
    rejects(
        "[human]\nkind = \"sum\"\nterms = [\n  { kind = \"none\" },\n  { kind = \"replay\", file = \"a.csv\", scael = 2.0 },\n]\n",
        "human.terms[1].scael",
        Some(7),
        &["unknown field `scael`", "`scale`"],
    );
}

#[test]
fn wrong_type() {
    let e = parse(&format!(
        "model = {}\nduration = \"long\"\n",
        quoted(&model())
    ))
    .unwrap_err();
    check(
        e,
        "bad.toml",
        "duration",
        Some(2),
        &["string \"long\"", "expected f64"],
    );
    rejects(
        "[rates]\ncontrol = true\n",
        "rates.control",
        Some(4),
        &["boolean `true`", "expected f64"],
    );
    rejects(
        "[trajectory]\nwaypoints = [\n  { t = 1.0, position = [0.0, 0.0, 1.0] },\n  { t = \"2\", position = [0.0, 0.0, 1.0] },\n]\n",
        "trajectory.waypoints[1].t",
        Some(6),
        &["string \"2\"", "expected f64"],
    );
    // Inside `[human]`: the only value the message fits.
    rejects(
        &PULSES.replace("width = 1.0", "width = \"1.0\""),
        "human.width",
        Some(8),
        &["string \"1.0\"", "expected f64"],
    );
    rejects(
        &PULSES.replace("count = 1", "count = 1.5"),
        "human.count",
        Some(10),
        &["floating point `1.5`", "expected usize"],
    );
}

#[test]
fn zero_or_negative_rates() {
    for (rates, key, value) in [
        ("control = 0.0", "rates.control", "got 0"),
        ("control = -1000.0", "rates.control", "got -1000"),
        ("physics = 0.0", "rates.physics", "got 0"),
        ("physics = -2000.0", "rates.physics", "got -2000"),
    ] {
        rejects(
            &format!("[rates]\n{rates}\n"),
            key,
            Some(4),
            &["must be a finite number > 0", value],
        );
    }
}

#[test]
fn physics_rate_not_an_integer_multiple_of_the_control_rate() {
    for physics in ["1500.0", "500.0"] {
        rejects(
            &format!("[rates]\ncontrol = 1000.0\nphysics = {physics}\n"),
            "rates.physics",
            Some(5),
            &[
                "integer multiple of rates.control (1000 Hz)",
                physics.trim_end_matches(".0"),
            ],
        );
    }
}

#[test]
fn zero_or_negative_duration() {
    for (duration, value) in [("0.0", "got 0"), ("-1.0", "got -1")] {
        let e = parse(&format!(
            "model = {}\nduration = {duration}\n",
            quoted(&model())
        ))
        .unwrap_err();
        check(
            e,
            "bad.toml",
            "duration",
            Some(2),
            &["must be a finite number > 0", value],
        );
    }
}

#[test]
fn non_positive_stop_constants_and_bounds() {
    rejects(
        "[plant.arm]\nstop_stiffness = 0.0\n",
        "plant.arm.stop_stiffness",
        Some(4),
        &["must be a finite number > 0, got 0"],
    );
    rejects(
        "[plant.arm]\nstop_stiffness = -1000.0\n",
        "plant.arm.stop_stiffness",
        Some(4),
        &["got -1000"],
    );
    rejects(
        "[plant.arm]\nstop_damping = -5.0\n",
        "plant.arm.stop_damping",
        Some(4),
        &["must be a finite number >= 0, got -5"],
    );
    rejects(
        "[stop]\nmax_tilt_deg = 0.0\n",
        "stop.max_tilt_deg",
        Some(4),
        &["> 0, got 0"],
    );
    rejects(
        "[stop]\nmax_ee_distance = -2.0\n",
        "stop.max_ee_distance",
        Some(4),
        &["> 0, got -2"],
    );
    rejects(
        "[record]\nevery = 0\n",
        "record.every",
        Some(4),
        &["at least 1, got 0"],
    );
}

/// Values without meaning, and runs beyond the documented limits, are
/// refused when the file is read, before anything runs.
#[test]
fn meaningless_ranges_and_runs_beyond_the_limits() {
    rejects(
        "[stop]\nmax_tilt_deg = 400.0\n",
        "stop.max_tilt_deg",
        Some(4),
        &["must be at most 180 deg, got 400"],
    );
    rejects(
        "[rates]\ncontrol = 1e12\nphysics = 2e12\n",
        "rates.control",
        Some(4),
        &["must be at most 1000000 Hz, got 1000000000000"],
    );
    rejects(
        "[rates]\ncontrol = 1000.0\nphysics = 1e9\n",
        "rates.physics",
        Some(5),
        &["must be at most 10000000 Hz"],
    );
    for (duration, words) in [
        (
            "0.0004",
            "0.0004 s at rates.control = 1000 Hz is no control step",
        ),
        ("1e12", "1.000e15 control steps, over the limit of 1e8"),
        ("1e6", "1.000e9 control steps, over the limit of 1e8"),
    ] {
        let e = parse(&format!(
            "model = {}\nduration = {duration}\n",
            quoted(&model())
        ))
        .unwrap_err();
        check(e, "bad.toml", "duration", Some(2), &[words]);
    }
    // 2e5 control steps at 1e4 physics steps each.
    let e = parse(&format!(
        "model = {}\nduration = 200.0\n[rates]\ncontrol = 1000.0\nphysics = 1e7\n",
        quoted(&model())
    ))
    .unwrap_err();
    check(
        e,
        "bad.toml",
        "duration",
        Some(2),
        &["2.000e9 physics steps", "limit of 1e9"],
    );
}

/// The rotor time constants are the manifest's: a model whose constant is
/// zero is refused when it is loaded, naming the manifest's key.
#[test]
fn non_positive_time_constant_of_the_model() {
    let dir = temp_dir("time-constant");
    let models = root().join("models");
    for entry in std::fs::read_dir(&models).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
    }
    let manifest = dir.join("hexarotor_arm.toml");
    let original = std::fs::read_to_string(&manifest).unwrap();
    for (key, value) in [
        ("time_constant_up", "0.0"),
        ("time_constant_down", "-0.025"),
    ] {
        let line = original
            .lines()
            .find(|l| l.starts_with(key))
            .unwrap()
            .to_owned();
        std::fs::write(
            &manifest,
            original.replace(&line, &format!("{key} = {value}")),
        )
        .unwrap();
        let scenario = Scenario::from_str(
            "model = \"hexarotor_arm.toml\"\n[plant.rotors]\nlag = true\n",
            &dir.join("s.toml"),
            &dir,
        )
        .unwrap();
        let shown = match scenario.build() {
            Ok(_) => panic!("a zero time constant was accepted"),
            Err(e @ SimError::Model(_)) => e.to_string(),
            Err(e) => panic!("expected a model error, got {e}"),
        };
        assert!(shown.contains(&format!("rotors.{key}")), "{shown}");
        assert!(
            shown.contains(&format!("got {}", value.trim_end_matches(".0"))),
            "{shown}"
        );
    }
}

#[test]
fn negative_noise() {
    for key in ["position", "attitude", "joint_velocity", "force", "torque"] {
        rejects(
            &format!("[plant.noise]\n{key} = -0.5\n"),
            &format!("plant.noise.{key}"),
            Some(4),
            &["must be a finite number >= 0, got -0.5"],
        );
    }
}

#[test]
fn unknown_solver() {
    rejects(
        "[controller.solver]\nkind = \"gurobi\"\n",
        "controller.solver.kind",
        Some(4),
        &["\"gurobi\"", "active-set", "clarabel", "psfl"],
    );
}

#[test]
fn unknown_integrator() {
    rejects(
        "[rates]\nintegrator = \"euler\"\n",
        "rates.integrator",
        Some(4),
        &["unknown variant `euler`", "`rk4`", "`semi-implicit-euler`"],
    );
}

#[test]
fn missing_model_file() {
    let scenario = parse("model = \"nowhere/robot.toml\"\n").unwrap();
    let e = scenario
        .build()
        .err()
        .expect("a missing model was accepted");
    check(
        e,
        "bad.toml",
        "model",
        Some(1),
        &["no model manifest at", "nowhere/robot.toml"],
    );
}

#[test]
fn missing_replay_file_is_named_by_its_key() {
    check(
        build_error("[human]\nkind = \"replay\"\nfile = \"no-such.csv\"\n"),
        "bad.toml",
        "human.file",
        Some(5),
        &["no replay file at", "no-such.csv"],
    );
    check(
        build_error(
            "[human]\nkind = \"phased\"\n[[human.phases]]\nname = \"a\"\nstart = 0.0\nend = 1.0\n\
             input = { kind = \"sum\", terms = [{ kind = \"none\" }, { kind = \"replay\", file = \"gone.csv\" }] }\n",
        ),
        "bad.toml",
        "human.phases[0].input.terms[1].file",
        Some(9),
        &["gone.csv"],
    );
}

#[test]
fn malformed_csv_line_names_its_line() {
    let dir = temp_dir("csv");
    std::fs::write(
        dir.join("push.csv"),
        "t,fx,fy,fz,tx,ty,tz\n0.0,0,0,0,0,0,0\n0.5,8,zero,0,0,0,0\n",
    )
    .unwrap();
    let scenario = Scenario::from_str(
        &text("[human]\nkind = \"replay\"\nfile = \"push.csv\"\n"),
        &dir.join("s.toml"),
        &dir,
    )
    .unwrap();
    let e = scenario
        .build()
        .err()
        .expect("a malformed CSV was accepted");
    let shown = e.to_string();
    match e {
        SimError::Csv { path, line, reason } => {
            assert_eq!(path, dir.join("push.csv"));
            assert_eq!(line, 3);
            assert!(reason.contains("`zero` is not a number"), "{shown}");
            assert!(shown.contains("push.csv:3:"), "{shown}");
        }
        other => panic!("expected a CSV error, got {other}"),
    }
}

#[test]
fn wrong_number_of_initial_joints() {
    check(
        build_error("[initial]\njoints = [0.0, -0.5]\n"),
        "bad.toml",
        "initial.joints",
        Some(4),
        &["expected 3 joint positions, got 2"],
    );
}

#[test]
fn non_finite_initial_values_are_named_with_their_index() {
    rejects(
        "[initial]\nbase_rpy = [0.0, nan, 0.0]\n",
        "initial.base_rpy[1]",
        Some(4),
        &["must be finite, got NaN"],
    );
}

#[test]
fn mismatch_of_a_link_that_is_not_a_moving_body() {
    for name in ["ee_link", "rotor_1", "wing"] {
        check(
            build_error(&format!(
                "[[plant.mismatch.links]]\nname = \"arm_link_2\"\nmass_scale = 1.1\n\
                 [[plant.mismatch.links]]\nname = \"{name}\"\nmass_scale = 1.1\n"
            )),
            "bad.toml",
            "plant.mismatch.links[1].name",
            Some(7),
            &[&format!("`{name}` is not a moving body"), "base_link"],
        );
    }
}

#[test]
fn errors_in_human_settings_are_named_below_the_section_with_their_line() {
    rejects(
        &PULSES.replace("width = 1.0", "width = 0.0"),
        "human.width",
        Some(8),
        &["> 0, got 0"],
    );
}

/// A replay's relative file (alone, in a phase, in a sum) is made absolute
/// in the resolved copy, which then runs from another directory.
#[test]
fn resolved_copy_makes_replay_paths_absolute() {
    let dir = temp_dir("resolve-a");
    let other = temp_dir("resolve-b");
    std::fs::create_dir_all(dir.join("data")).unwrap();
    std::fs::write(
        dir.join("data/push.csv"),
        "t,fx,fy,fz,tx,ty,tz\n0.0,0,0,0,0,0,0\n0.02,1,0,0,0,0,0\n",
    )
    .unwrap();
    std::fs::copy(model(), dir.join("robot.toml")).unwrap();
    std::fs::copy(
        root().join("models/hexarotor_arm.urdf"),
        dir.join("hexarotor_arm.urdf"),
    )
    .unwrap();
    let humans = [
        "[human]\nkind = \"replay\"\nfile = \"data/push.csv\"\n",
        "[human]\nkind = \"phased\"\n[[human.phases]]\nname = \"a\"\nstart = 0.0\nend = 1.0\n\
         input = { kind = \"replay\", file = \"data/push.csv\" }\n",
        "[human]\nkind = \"sum\"\n[[human.terms]]\nkind = \"none\"\n[[human.terms]]\n\
         kind = \"replay\"\nfile = \"./data/../data/push.csv\"\nscale = 2.0\n",
    ];
    let csv = std::fs::canonicalize(dir.join("data/push.csv")).unwrap();
    for human in humans {
        let file = dir.join("scenario.toml");
        std::fs::write(
            &file,
            format!("model = \"robot.toml\"\nduration = 0.05\n{human}"),
        )
        .unwrap();
        let scenario = Scenario::from_file(&file).unwrap();
        scenario.build().unwrap();
        let resolved = scenario.resolved_toml().unwrap();
        let copy = other.join("scenario.toml");
        std::fs::write(&copy, &resolved).unwrap();
        let mut again = Scenario::from_file(&copy).unwrap();
        assert_eq!(
            again.spec.model,
            std::fs::canonicalize(dir.join("robot.toml")).unwrap()
        );
        let paths: Vec<PathBuf> = again
            .spec
            .human
            .paths_mut()
            .into_iter()
            .map(|(_, p)| p.clone())
            .collect();
        assert_eq!(paths, vec![csv.clone()], "{resolved}");
        let mut sim = again.build().unwrap_or_else(|e| panic!("{resolved}\n{e}"));
        sim.run();
        // The same run as the original's (but for the wall-clock column).
        let mut first = scenario.build().unwrap();
        first.run();
        let (a, b) = (sim.recording(), first.recording());
        assert_eq!(a.names(), b.names());
        assert_eq!(a.len(), 50);
        let pushed: f64 = a.column("w_h_fx[N]").unwrap().sum();
        assert!(pushed > 0.0, "the replay pushes");
        for name in a.names().iter().filter(|n| *n != "solve_time[ns]") {
            let (x, y): (Vec<f64>, Vec<f64>) = (
                a.column(name).unwrap().collect(),
                b.column(name).unwrap().collect(),
            );
            assert_eq!(x, y, "{name}");
        }
    }
}

#[test]
fn an_empty_scenario_or_one_without_model_blames_model() {
    for text in [
        "",
        "\n# nothing yet\n",
        "duration = 5.0\n[rates]\ncontrol = 500.0\n",
    ] {
        let e = Scenario::from_str(text, Path::new("bad.toml"), &root())
            .expect_err("a scenario without a model was accepted");
        let shown = check(e, "bad.toml", "model", None, &["required, but missing"]);
        assert_eq!(shown, "bad.toml: model: required, but missing");
    }
}

#[test]
fn scenario_errors_read_file_line_key_what() {
    let shown = rejects("[rates]\ncontrol = 0.0\n", "rates.control", Some(4), &[]);
    assert_eq!(
        shown,
        "bad.toml:4: rates.control: must be a finite number > 0, got 0"
    );
    // A syntax error: the line, no key.
    let shown = rejects("[rates]\ncontrol = = 1.0\n", "", Some(4), &[]);
    assert!(shown.starts_with("bad.toml:4: "), "{shown}");
}

#[test]
fn a_urdf_given_as_the_scenario_or_as_its_model_says_so() {
    let urdf = std::fs::read_to_string(root().join("models/hexarotor_arm.urdf")).unwrap();
    let e = Scenario::from_str(&urdf, Path::new("bad.toml"), &root()).unwrap_err();
    let shown = check(e, "bad.toml", "", None, &[]);
    assert_eq!(shown, "bad.toml: this is a URDF (XML), not a TOML scenario");

    let urdf_path = std::fs::canonicalize(root().join("models/hexarotor_arm.urdf")).unwrap();
    let text = format!("duration = 0.05\nmodel = {}\n", quoted(&urdf_path));
    let scenario = Scenario::from_str(&text, Path::new("bad.toml"), &root()).unwrap();
    let e = scenario
        .build()
        .err()
        .expect("a URDF was taken as a manifest");
    let shown = check(e, "bad.toml", "model", Some(2), &[]);
    assert_eq!(
        shown,
        format!(
            "bad.toml:2: model: {} is a URDF (XML), not a model manifest (the TOML file that names the URDF, its base, end-effector and rotor links)",
            urdf_path.display()
        )
    );
}
