//! The `[human]` section: every kind parses from TOML and round-trips,
//! unknown keys are rejected inside every variant (internally tagged enums
//! need care), validation names the key path of nested settings, and no
//! built-in allocates in `wrench`.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use aphri_sim::{BuildContext, EeState, Human, HumanInput, HumanSettings, SimError};
use aphri_testkit::{CountingAllocator, allocations_in, counting_is_installed};
use nalgebra::{Matrix3, Vector3};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const PULSES: &str = r#"
kind = "pulse-train"
amplitude = 10
direction = [2.0, 0.0, 0.0]
start = 2.0
width = 1.0
gap = 4.0
count = 5
"#;

const PHASED: &str = r#"
kind = "phased"
[[phases]]
name = "navigation"
start = 0.0
end = 5.0
input = { kind = "none" }
[[phases]]
name = "interaction"
start = 5.0
end = 15.0
input = { kind = "pulse-train", amplitude = 5.0, direction = [1.0, 0.0, 0.0], start = 1.0, width = 1.0, gap = 1.0, count = 3, edge = 0.2 }
[[phases]]
name = "collision"
start = 20.0
end = inf
[phases.input]
kind = "hand"
stiffness = 100.0
damping = 10.0
max_force = 20.0
target = { waypoints = [{ t = 0.0, position = [1.0, 0.0, 1.0] }] }
"#;

const HAND: &str = r#"
kind = "hand"
stiffness = 200.0
damping = 20.0
max_force = 15.0
grab = 1.0
release = 9.0
[target]
relative = true
waypoints = [{ t = 1.0, position = [0.0, 0.0, 0.0] }, { t = 5.0, position = [0.3, 0.0, 0.0] }]
"#;

const SUM: &str = r#"
kind = "sum"
[[terms]]
kind = "pulse-train"
amplitude = 5.0
direction = [0.0, 1.0, 0.0]
start = 1.0
width = 0.5
gap = 0.5
count = 2
[[terms]]
kind = "replay"
file = "push.csv"
scale = 2.0
[[terms]]
kind = "none"
"#;

fn parse(text: &str) -> Result<HumanSettings, String> {
    toml::from_str::<HumanSettings>(text).map_err(|e| e.to_string())
}

fn ctx(dir: &Path) -> BuildContext<'_> {
    BuildContext {
        base_dir: dir,
        ee_start: Vector3::new(0.0, 0.0, 1.0),
    }
}

fn key_of(e: SimError) -> String {
    match e {
        SimError::Scenario { key, .. } => key,
        other => panic!("expected a scenario error, got {other}"),
    }
}

fn ee() -> EeState {
    EeState {
        position: Vector3::new(0.1, 0.0, 1.0),
        rotation: Matrix3::identity(),
        linear_velocity: Vector3::new(0.0, 0.1, 0.0),
        angular_velocity: Vector3::zeros(),
    }
}

/// A scratch directory with a `push.csv`, written once per test binary:
/// tests run in parallel, and rewriting the file while another test reads
/// it would hand that test an empty file.
fn data_dir() -> std::path::PathBuf {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("human_settings");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("push.csv"),
            "t,fx,fy,fz,tx,ty,tz\n0,0,0,0,0,0,0\n1,1,2,3,0.1,0.2,0.3\n3,0,0,0,0,0,0\n",
        )
        .unwrap();
        dir
    })
    .clone()
}

#[test]
fn every_kind_parses_and_round_trips() {
    let replay = "kind = \"replay\"\nfile = \"push.csv\"";
    for text in ["kind = \"none\"", PULSES, PHASED, HAND, SUM, replay] {
        let s = parse(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        s.validate().unwrap();
        let written = toml::to_string(&s).unwrap();
        assert_eq!(parse(&written).unwrap(), s, "{written}");
    }
}

#[test]
fn defaults_are_the_documented_ones() {
    assert_eq!(HumanSettings::default(), parse("kind = \"none\"").unwrap());
    let HumanSettings::PulseTrain(p) = parse(PULSES).unwrap() else {
        panic!("not a pulse train")
    };
    assert_eq!(p.edge, 0.0);
    assert_eq!(p.amplitude, 10.0); // an integer in TOML is accepted as f64
    let no_window = HAND
        .replace("grab = 1.0\n", "")
        .replace("release = 9.0\n", "");
    let HumanSettings::Hand(h) = parse(&no_window).unwrap() else {
        panic!("not a hand")
    };
    assert_eq!((h.grab, h.release), (0.0, f64::INFINITY));
    let HumanSettings::Replay(r) = parse("kind = \"replay\"\nfile = \"a.csv\"").unwrap() else {
        panic!("not a replay")
    };
    assert_eq!(r.scale, 1.0);
}

#[test]
fn unknown_keys_are_rejected_inside_every_variant() {
    let cases = [
        ("kind = \"none\"\namplitude = 1.0", "amplitude"),
        (&*format!("{PULSES}\nwidht = 1.0"), "widht"),
        (&*format!("{HAND}\nstifness = 1.0"), "stifness"),
        (
            &*HAND.replace("relative = true", "relative = true\nrelatve = true"),
            "relatve",
        ),
        ("kind = \"replay\"\nfile = \"a.csv\"\nscal = 2.0", "scal"),
        (
            &*SUM.replace("kind = \"sum\"", "kind = \"sum\"\nextra = 1"),
            "extra",
        ),
        (
            &*PHASED.replace("end = 5.0", "end = 5.0\nstop = 6.0"),
            "stop",
        ),
        (
            &*PHASED.replace("count = 3, edge", "count = 3, egde"),
            "egde",
        ),
    ];
    for (text, typo) in cases {
        let e = parse(text).expect_err(text);
        assert!(e.contains(typo), "{typo}: {e}");
    }
    let e = parse("kind = \"pulse\"").unwrap_err();
    assert!(e.contains("pulse-train"), "lists the kinds: {e}");
    assert!(parse("amplitude = 1.0").is_err(), "kind is required");
}

#[test]
fn nested_validation_names_the_key_path() {
    let bad_amplitude = PHASED.replace("amplitude = 5.0", "amplitude = nan");
    let cases = [
        (PULSES.replace("count = 5", "count = 0"), "count"),
        (
            PULSES.replace("[2.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]"),
            "direction",
        ),
        (PULSES.replace("width = 1.0", "width = 0.0"), "width"),
        (format!("{PULSES}edge = 0.6"), "edge"),
        (bad_amplitude, "phases[1].input.amplitude"),
        (
            PHASED.replace("start = 20.0", "start = 14.0"),
            "phases[2].start",
        ),
        (PHASED.replace("end = 15.0", "end = 5.0"), "phases[1].end"),
        (
            PHASED.replace("\"collision\"", "\"navigation\""),
            "phases[2].name",
        ),
        (
            PHASED.replace("t = 0.0, position", "t = -1.0, position"),
            "phases[2].input.target.waypoints[0].t",
        ),
        (HAND.replace("release = 9.0", "release = 1.0"), "release"),
        (
            HAND.replace("max_force = 15.0", "max_force = 0.0"),
            "max_force",
        ),
        (HAND.replace("damping = 20.0", "damping = -1.0"), "damping"),
        (HAND.replace("t = 5.0", "t = 0.5"), "target.waypoints[1].t"),
        (SUM.replace("gap = 0.5", "gap = -0.5"), "terms[0].gap"),
        ("kind = \"sum\"\nterms = []".into(), "terms"),
        ("kind = \"phased\"\nphases = []".into(), "phases"),
        (
            "kind = \"replay\"\nfile = \"a.csv\"\nscale = inf".into(),
            "scale",
        ),
    ];
    let dir = data_dir();
    for (text, key) in cases {
        let s = parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(key_of(s.validate().unwrap_err()), key, "{text}");
        assert_eq!(key_of(s.build(&ctx(&dir)).unwrap_err()), key, "{text}");
    }
    // The scenario code adds the section and the file.
    let e = parse(&PULSES.replace("count = 5", "count = 0"))
        .unwrap()
        .validate()
        .unwrap_err()
        .in_file("run.toml", "human");
    assert_eq!(e.to_string(), "run.toml: human.count: must be at least 1");
}

#[test]
fn replay_paths_resolve_against_the_base_dir() {
    let dir = data_dir();
    let s = parse(SUM).unwrap();
    let Human::Sum(mut sum) = s.build(&ctx(&dir)).unwrap() else {
        panic!("not a sum")
    };
    // t = 1: the pulse train is on (5 N along y), the replay at its sample x 2.
    let w = sum.wrench(1.0, &ee());
    let expected = [2.0, 4.0 + 5.0, 6.0, 0.2, 0.4, 0.6];
    assert!(
        w.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-12),
        "{w}"
    );

    let e = s.build(&ctx(Path::new("/nonexistent-dir"))).unwrap_err();
    match e {
        SimError::Io { path, .. } => assert_eq!(path, Path::new("/nonexistent-dir/push.csv")),
        other => panic!("expected an I/O error, got {other}"),
    }
}

#[test]
fn phases_are_exposed_for_plots() {
    let human = parse(PHASED).unwrap().build(&ctx(Path::new("."))).unwrap();
    let names: Vec<(&str, f64, f64)> = human
        .phases()
        .iter()
        .map(|p| (p.name.as_str(), p.start, p.end))
        .collect();
    assert_eq!(
        names,
        [
            ("navigation", 0.0, 5.0),
            ("interaction", 5.0, 15.0),
            ("collision", 20.0, f64::INFINITY)
        ]
    );
    assert!(Human::None.phases().is_empty());
}

#[test]
fn wrench_does_not_allocate_for_any_built_in() {
    assert!(counting_is_installed());
    let dir = data_dir();
    let replay = "kind = \"replay\"\nfile = \"push.csv\"";
    for text in ["kind = \"none\"", PULSES, PHASED, HAND, SUM, replay] {
        let mut human = parse(text).unwrap().build(&ctx(&dir)).unwrap();
        let state = ee();
        let mut total = Vector3::zeros();
        let n = allocations_in(|| {
            for k in 0..3000 {
                let w = human.wrench(f64::from(k) * 0.01, &state);
                total += w.fixed_rows::<3>(0);
            }
            // Backwards too (a replay's cursor searches).
            total += human.wrench(0.5, &state).fixed_rows::<3>(0);
        });
        assert_eq!(n, 0, "{text}");
        assert!(total.iter().all(|v| v.is_finite()));
        if text != "kind = \"none\"" {
            assert!(total.norm() > 0.0, "the model did push: {text}");
        }
    }
}

/// Every `[human]` and `[trajectory]` example of the book's chapter parses
/// and validates: the chapter cannot drift from the code.
#[test]
fn the_book_chapter_examples_are_valid() {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Sections {
        human: Option<HumanSettings>,
        trajectory: Option<aphri_sim::WaypointSettings>,
    }
    let chapter = include_str!("../../../book/src/human-input.md");
    let mut checked = 0;
    for block in chapter.split("```toml\n").skip(1) {
        let text = &block[..block.find("```").unwrap()];
        let s: Sections = toml::from_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        if let Some(h) = &s.human {
            h.validate().unwrap_or_else(|e| panic!("{e}\n{text}"));
            checked += 1;
        }
        if let Some(t) = &s.trajectory {
            t.validate().unwrap_or_else(|e| panic!("{e}\n{text}"));
            checked += 1;
        }
    }
    assert_eq!(
        checked, 7,
        "none, pulse-train, phased, hand, replay, sum, trajectory"
    );
}
