//! Replay of a recorded wrench: exact at the samples, linear between them
//! (against an independent linear scan, at times in any order), zero
//! outside; every kind of malformed file names its line; a missing file is
//! an I/O error; no allocation in `wrench`.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use aphri_sim::{BuildContext, EeState, HumanInput, Replay, ReplaySettings, SimError};
use aphri_testkit::{CountingAllocator, allocations_in, counting_is_installed};
use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn still() -> EeState {
    EeState {
        position: Vector3::zeros(),
        rotation: Matrix3::identity(),
        linear_velocity: Vector3::zeros(),
        angular_velocity: Vector3::zeros(),
    }
}

fn parse(text: &str) -> Result<Replay, SimError> {
    Replay::parse(text, Path::new("push.csv"), 1.0)
}

/// The CSV text of `rows` (Rust's `{}` of an f64 reads back exactly).
fn csv(header: bool, rows: &[(f64, [f64; 6])]) -> String {
    let mut text = String::new();
    if header {
        text.push_str("t,fx,fy,fz,tx,ty,tz\n");
    }
    for (t, w) in rows {
        text.push_str(&format!("{t}"));
        for v in w {
            text.push_str(&format!(",{v}"));
        }
        text.push('\n');
    }
    text
}

/// Linear interpolation by a scan from the start: the reference.
fn reference(rows: &[(f64, [f64; 6])], t: f64) -> Vector6<f64> {
    let (first, last) = (rows[0].0, rows[rows.len() - 1].0);
    if t < first || t > last {
        return Vector6::zeros();
    }
    for pair in rows.windows(2) {
        let ((t0, w0), (t1, w1)) = (pair[0], pair[1]);
        if t0 <= t && t < t1 {
            let u = (t - t0) / (t1 - t0);
            return Vector6::from(w0) + (Vector6::from(w1) - Vector6::from(w0)) * u;
        }
    }
    Vector6::from(rows[rows.len() - 1].1)
}

fn rows() -> impl Strategy<Value = Vec<(f64, [f64; 6])>> {
    let w = -50.0..50.0f64;
    (
        -1.0..1.0f64,
        prop::collection::vec(
            (
                1e-3..0.5f64,
                [w.clone(), w.clone(), w.clone(), w.clone(), w.clone(), w],
            ),
            1..40,
        ),
    )
        .prop_map(|(t0, steps)| {
            let mut t = t0;
            steps
                .into_iter()
                .map(|(dt, w)| {
                    t += dt;
                    (t, w)
                })
                .collect()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn exact_at_samples_linear_between(
        rows in rows(),
        header in any::<bool>(),
        queries in prop::collection::vec(-0.2..1.2f64, 1..60),
    ) {
        let mut replay = parse(&csv(header, &rows)).unwrap();
        prop_assert_eq!(replay.len(), rows.len());
        for (t, w) in &rows {
            prop_assert_eq!(replay.wrench(*t, &still()), Vector6::from(*w));
        }
        for pair in rows.windows(2) {
            let ((t0, w0), (t1, w1)) = (pair[0], pair[1]);
            let mid = replay.wrench(0.5 * (t0 + t1), &still());
            let expected = (Vector6::from(w0) + Vector6::from(w1)) * 0.5;
            // (t0 + t1) / 2 is off the exact midpoint by a rounding of t,
            // amplified by |w1 - w0| / (t1 - t0).
            let slope = (Vector6::from(w1) - Vector6::from(w0)).norm() / (t1 - t0);
            prop_assert!((mid - expected).norm() < 1e-13 * (1.0 + slope * (1.0 + t1.abs())));
        }
        // Times in any order: the cursor agrees with a scan.
        let (first, last) = replay.span();
        for u in queries {
            let t = first + u * (last - first) + (u - 0.5) * 1e-3;
            let got = replay.wrench(t, &still());
            prop_assert!((got - reference(&rows, t)).norm() < 1e-9, "t = {t}");
        }
        prop_assert_eq!(replay.wrench(first - 1e-9, &still()), Vector6::zeros());
        prop_assert_eq!(replay.wrench(last + 1e-9, &still()), Vector6::zeros());
    }
}

#[test]
fn scale_multiplies_every_value() {
    let text = "0,1,2,3,4,5,6\n1,-1,-2,-3,-4,-5,-6\n";
    let mut r = Replay::parse(text, Path::new("a.csv"), -0.5).unwrap();
    assert_eq!(
        r.wrench(0.0, &still()),
        Vector6::new(-0.5, -1.0, -1.5, -2.0, -2.5, -3.0)
    );
    assert_eq!(r.wrench(0.5, &still()), Vector6::zeros());
}

#[test]
fn a_single_row_is_a_single_instant() {
    let mut r = parse("t,fx,fy,fz,tx,ty,tz\n2.0,1,0,0,0,0,0\n").unwrap();
    assert_eq!(r.wrench(2.0, &still())[0], 1.0);
    assert_eq!(r.wrench(1.99, &still()), Vector6::zeros());
    assert_eq!(r.wrench(2.01, &still()), Vector6::zeros());
}

#[test]
fn header_spacing_line_endings_and_quotes_are_accepted() {
    for text in [
        " t , fx,fy ,fz,  tx,ty,tz \n0, 1, 2, 3, 4, 5, 6\n",
        "t,fx,fy,fz,tx,ty,tz\r\n0,1,2,3,4,5,6\r\n1,1,2,3,4,5,6",
        "\u{feff}t,fx,fy,fz,tx,ty,tz\n0,1,2,3,4,5,6\n",
        "0,1,2,3,4,5,6\n",
        "0,1e0,2.0,3,4,5,6e+0\n",
        "\"t\",fx,fy,fz,tx,ty,tz\n\"0\",1,2,3,4,5,\"6\"\n",
    ] {
        let mut r = parse(text).unwrap_or_else(|e| panic!("{e}: {text:?}"));
        assert_eq!(
            r.wrench(0.0, &still()),
            Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
        );
    }
}

/// The line and the reason of a CSV error.
fn csv_error(text: &str) -> (usize, String) {
    match parse(text).unwrap_err() {
        SimError::Csv { path, line, reason } => {
            assert_eq!(path, Path::new("push.csv"));
            (line, reason)
        }
        other => panic!("expected a CSV error, got {other}"),
    }
}

#[test]
fn every_malformed_line_is_named() {
    let h = "t,fx,fy,fz,tx,ty,tz\n";
    let ok = "0,0,0,0,0,0,0\n";
    let cases: Vec<(String, usize, &str)> = vec![
        (String::new(), 1, "no data rows"),
        (h.into(), 2, "no data rows"),
        (format!("{h}{ok}0.1,1,2,3,4,5\n"), 3, "expected 7 columns"),
        (format!("{h}{ok}0.1,1,2,3,4,5,6,7\n"), 3, "found 8"),
        (
            format!("{h}0,0,0,x,0,0,0\n"),
            2,
            "column 4 (`fz`): `x` is not a number",
        ),
        (format!("{h}0,0,0,,0,0,0\n"), 2, "is not a number"),
        (
            format!("{h}{ok}1,0,0,0,0,0,0\n2,inf,0,0,0,0,0\n"),
            4,
            "not finite",
        ),
        (
            format!("{h}{ok}1,0,0,0,0,NaN,0\n"),
            3,
            "column 6 (`ty`): `NaN` is not finite",
        ),
        (format!("{h}{ok}0,1,1,1,1,1,1\n"), 3, "does not increase"),
        (
            format!("{h}{ok}1,1,1,1,1,1,1\n0.5,1,1,1,1,1,1\n"),
            4,
            "does not increase",
        ),
        (format!("{h}{ok}\n1,1,1,1,1,1,1\n"), 3, "empty line"),
        (
            "t,fx,fy,fz,mx,my,mz\n0,0,0,0,0,0,0\n".into(),
            1,
            "a header must be exactly",
        ),
        (format!("{ok}{h}"), 2, "not a number"),
    ];
    for (text, line, reason) in cases {
        let (got_line, got_reason) = csv_error(&text);
        assert_eq!(got_line, line, "{text:?}: {got_reason}");
        assert!(got_reason.contains(reason), "{text:?}: {got_reason}");
    }
    let e = parse(&format!("{h}{ok}0.1,1,2\n")).unwrap_err().to_string();
    assert!(e.starts_with("push.csv:3: "), "{e}");
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("human_replay");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), text).unwrap();
    dir
}

#[test]
fn files_resolve_against_the_base_dir() {
    let dir = scratch(
        "ok.csv",
        "t,fx,fy,fz,tx,ty,tz\n0,2,0,0,0,0,0\n1,4,0,0,0,0,0\n",
    );
    let ctx = BuildContext {
        base_dir: &dir,
        ee_start: Vector3::zeros(),
    };
    let settings = |file: &str| ReplaySettings {
        file: file.into(),
        scale: 1.0,
    };
    let mut r = Replay::new(&settings("ok.csv"), &ctx).unwrap();
    assert_eq!(r.wrench(0.25, &still())[0], 2.5);
    match Replay::new(&settings("missing.csv"), &ctx).unwrap_err() {
        SimError::Io { path, reason } => {
            assert_eq!(path, dir.join("missing.csv"));
            assert!(!reason.is_empty());
        }
        other => panic!("expected an I/O error, got {other}"),
    }
    scratch("bad.csv", "t,fx,fy,fz,tx,ty,tz\n0,2,0,0,0,0\n");
    match Replay::new(&settings("bad.csv"), &ctx).unwrap_err() {
        SimError::Csv { path, line, .. } => assert_eq!((path, line), (dir.join("bad.csv"), 2)),
        other => panic!("expected a CSV error, got {other}"),
    }
    assert!(Replay::new(&settings(""), &ctx).is_err());
}

#[test]
fn wrench_does_not_allocate_in_either_direction() {
    assert!(counting_is_installed());
    let rows: Vec<(f64, [f64; 6])> = (0..1000)
        .map(|i| (f64::from(i) * 0.01, [f64::from(i); 6]))
        .collect();
    let mut r = parse(&csv(true, &rows)).unwrap();
    let mut total = 0.0;
    let n = allocations_in(|| {
        for k in 0..20_000 {
            total += r.wrench(f64::from(k) * 0.0005, &still())[0];
        }
        for k in (0..100).rev() {
            total += r.wrench(f64::from(k) * 0.1, &still())[0];
        }
    });
    assert_eq!(n, 0);
    assert!(total > 0.0);
}
