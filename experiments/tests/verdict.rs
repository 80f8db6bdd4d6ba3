//! The verdict: its chain of reasons, both things the EE is held to, and
//! the final-window errors against what the recording says.

use std::path::Path;

use aphri_experiments::shared::verdict::{
    Criterion, HeldTo, Verdict, VerdictError, final_errors, orientation_error, stop_reason,
};
use aphri_sim::{Recording, RunResult, RunStatus, Scenario, StopReason, Summary, Timing};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn pulses() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/pulses.toml");
    Scenario::from_file(&path).expect("scenarios/pulses.toml loads")
}

/// Table I's bounds, held to `held_to`.
fn criterion(held_to: HeldTo) -> Criterion {
    Criterion {
        held_to,
        max_tilt_deg: 60.0,
        window: 1.0,
        max_position_error: 0.01,
        max_orientation_error: 0.05,
    }
}

fn completed(time: f64) -> RunResult {
    RunResult {
        status: RunStatus::Completed,
        reason: None,
        time,
        steps: 0,
    }
}

fn summary(duration_s: f64, peak_tilt_deg: f64) -> Summary {
    Summary {
        status: RunStatus::Completed,
        reason: String::new(),
        duration_s,
        steps: 0,
        max_sq_error: 0.0,
        rms_position_error_m: 0.0,
        rms_orientation_error_rad: 0.0,
        saturation_fraction: 0.0,
        peak_tilt_deg,
        fallback_steps: 0,
        fault_steps: 0,
        first_fault: String::new(),
        timing: Timing::default(),
    }
}

/// A recording of what the reference verdict reads: at each time, the
/// position error `e_p` and the EE's orientation relative to the reference
/// (the reference stays at the identity).
fn reference_recording(rows: &[(f64, Vector3<f64>, UnitQuaternion<f64>)]) -> Recording {
    let names = [
        "t[s]",
        "e_px[m]",
        "e_py[m]",
        "e_pz[m]",
        "reference_qw[1]",
        "reference_qx[1]",
        "reference_qy[1]",
        "reference_qz[1]",
        "ee_qw[1]",
        "ee_qx[1]",
        "ee_qy[1]",
        "ee_qz[1]",
    ];
    let mut rec = Recording::new(names.iter().map(|n| n.to_string()).collect(), rows.len());
    for (t, e_p, q) in rows {
        let q = q.quaternion();
        assert!(rec.push(&[
            *t, e_p.x, e_p.y, e_p.z, 1.0, 0.0, 0.0, 0.0, q.w, q.i, q.j, q.k
        ]));
    }
    rec
}

/// A scenario of `duration` s (what the verdict reads of it for the
/// reference: the end of the final window).
fn scenario(duration: f64) -> Scenario {
    let mut s = pulses();
    s.spec.duration = duration;
    s
}

/// The verdict held to the reference on a 3 s run whose EE is `e_p` from it
/// and rotated by `angle` about z over its last 1.5 s (at rest before).
fn held_to_reference(e_p: Vector3<f64>, angle: f64) -> Verdict {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
    let rows: Vec<_> = (0..=30)
        .map(|k| {
            let t = f64::from(k) * 0.1;
            if t < 1.5 {
                (t, Vector3::zeros(), UnitQuaternion::identity())
            } else {
                (t, e_p, rot)
            }
        })
        .collect();
    criterion(HeldTo::Reference)
        .judge(
            &scenario(3.0),
            &completed(3.0),
            &summary(3.0, 5.0),
            &reference_recording(&rows),
        )
        .expect("the recording has the reference's columns and the window")
}

#[test]
fn a_run_the_simulator_stopped_is_unstable_with_its_reason_and_time() {
    let result = RunResult {
        status: RunStatus::Unstable,
        reason: Some(StopReason::Tilt { deg: 61.23 }),
        time: 2.5,
        steps: 5000,
    };
    for held_to in [HeldTo::DesiredPose, HeldTo::Reference] {
        // The recording is not read: an empty one does not fail.
        let rec = Recording::new(vec!["t[s]".into()], 2);
        let v = criterion(held_to)
            .judge(&scenario(3.0), &result, &summary(2.5, 61.23), &rec)
            .unwrap();
        assert_eq!(
            v,
            Verdict {
                stable: false,
                reason: "base tilt 61.2 deg over the bound at t = 2.500 s".into(),
                time_s: 2.5,
                final_position_error_m: None,
                final_orientation_error_rad: None,
            }
        );
    }
    let no_reason = RunResult {
        reason: None,
        ..result
    };
    let rec = Recording::new(vec!["t[s]".into()], 2);
    let v = criterion(HeldTo::Reference)
        .judge(&scenario(3.0), &no_reason, &summary(2.5, 0.0), &rec)
        .unwrap();
    assert_eq!(v.reason, "stopped early");
    assert!(!v.stable);
}

#[test]
fn the_stop_reason_names_the_time_and_is_none_for_a_completed_run() {
    let result = RunResult {
        status: RunStatus::Unstable,
        reason: Some(StopReason::EeDistance { m: 2.0134 }),
        time: 1.23456,
        steps: 0,
    };
    assert_eq!(
        stop_reason(&result).as_deref(),
        Some("EE 2.013 m from the desired position, over the bound at t = 1.235 s")
    );
    assert_eq!(stop_reason(&completed(3.0)), None);
}

#[test]
fn a_peak_tilt_at_the_bound_or_nan_is_unstable() {
    let rec = Recording::new(vec!["t[s]".into()], 2);
    for (tilt, text) in [(60.0, "60.0"), (f64::NAN, "NaN")] {
        let v = criterion(HeldTo::Reference)
            .judge(&scenario(3.0), &completed(3.0), &summary(3.0, tilt), &rec)
            .unwrap();
        assert!(!v.stable);
        assert_eq!(
            v.reason,
            format!("peak base tilt {text} deg, not under 60 deg")
        );
        assert_eq!(v.final_position_error_m, None);
    }
}

#[test]
fn held_to_the_reference_a_position_error_over_the_bound_is_unstable() {
    let v = held_to_reference(Vector3::new(0.012, 0.0, -0.016), 0.0);
    assert!(!v.stable);
    assert_eq!(
        v.reason,
        "EE 0.0200 m from the reference in the last 1 s, not under 0.01 m"
    );
    assert!((v.final_position_error_m.unwrap() - 0.02).abs() < 1e-15);
    assert_eq!(v.final_orientation_error_rad, Some(0.0));
    assert_eq!(v.time_s, 3.0);
}

#[test]
fn held_to_the_reference_an_orientation_error_over_the_bound_is_unstable() {
    let v = held_to_reference(Vector3::new(0.001, 0.0, 0.0), 0.1);
    assert!(!v.stable);
    assert_eq!(
        v.reason,
        "EE 0.1000 rad from the reference in the last 1 s, not under 0.05 rad"
    );
    assert!((v.final_orientation_error_rad.unwrap() - 0.1).abs() < 1e-12);
}

#[test]
fn held_to_the_reference_errors_under_the_bounds_are_stable() {
    let v = held_to_reference(Vector3::new(0.005, 0.005, 0.0), 0.04);
    assert!(v.stable, "{v:?}");
    assert_eq!(v.reason, "");
    assert!((v.final_position_error_m.unwrap() - 0.005 * 2f64.sqrt()).abs() < 1e-15);
}

#[test]
fn only_the_final_window_counts_from_its_first_row_on() {
    let big = Vector3::new(1.0, 0.0, 0.0);
    let id = UnitQuaternion::identity();
    // Far off until 1.9 s, on the reference from 2.0 s (the window's start).
    let rec = reference_recording(&[
        (0.0, big, id),
        (1.9, big, id),
        (2.0, Vector3::zeros(), id),
        (3.0, Vector3::zeros(), id),
    ]);
    let s = scenario(3.0);
    assert_eq!(
        final_errors(&s, &rec, 2.0, HeldTo::Reference).unwrap(),
        (0.0, 0.0)
    );
    let v = criterion(HeldTo::Reference)
        .judge(&s, &completed(3.0), &summary(3.0, 0.0), &rec)
        .unwrap();
    assert!(v.stable, "{v:?}");
    // Off at the window's first row: unstable.
    let rec = reference_recording(&[(1.9, Vector3::zeros(), id), (2.0, big, id)]);
    let v = criterion(HeldTo::Reference)
        .judge(&s, &completed(3.0), &summary(3.0, 0.0), &rec)
        .unwrap();
    assert_eq!(
        v.reason,
        "EE 1.0000 m from the reference in the last 1 s, not under 0.01 m"
    );
}

#[test]
fn a_nan_error_in_the_window_is_unstable() {
    let v = held_to_reference(Vector3::new(f64::NAN, 0.0, 0.0), 0.0);
    assert!(!v.stable);
    assert_eq!(
        v.reason,
        "EE NaN m from the reference in the last 1 s, not under 0.01 m"
    );
}

#[test]
fn a_recording_without_the_window_or_a_column_is_an_error() {
    let id = UnitQuaternion::identity();
    let rec = reference_recording(&[(0.0, Vector3::zeros(), id), (1.0, Vector3::zeros(), id)]);
    let err = criterion(HeldTo::Reference)
        .judge(&scenario(3.0), &completed(3.0), &summary(3.0, 0.0), &rec)
        .unwrap_err();
    assert!(matches!(err, VerdictError::Recording(_)));
    assert_eq!(err.to_string(), "no recorded row from t = 2 s");
    // The reference's columns are not the desired pose's.
    let err = criterion(HeldTo::DesiredPose)
        .judge(&scenario(3.0), &completed(3.0), &summary(3.0, 0.0), &rec)
        .unwrap_err();
    assert_eq!(err.to_string(), "the recording has no column p_b_x[m]");
}

/// A recording of the state columns the desired-pose verdict reads: the
/// scenario's initial state with the base moved by `dp` and turned by
/// `angle` about z, at 0, 0.5, ..., 3 s.
fn state_recording(s: &Scenario, dp: Vector3<f64>, angle: f64) -> Recording {
    let model = s.load_model().expect("the scenario's model loads");
    let initial = s
        .initial_state(&model)
        .expect("the scenario's initial state");
    let n_a = model.n_a();
    let mut names: Vec<String> = ["t[s]", "p_b_x[m]", "p_b_y[m]", "p_b_z[m]"]
        .iter()
        .chain(&["quat_b_w[1]", "quat_b_x[1]", "quat_b_y[1]", "quat_b_z[1]"])
        .map(|n| n.to_string())
        .collect();
    names.extend((1..=n_a).map(|k| format!("q_a_{k}[rad]")));
    let p = initial.q.p_b + dp;
    let q = (UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle) * initial.q.quat_b)
        .into_inner();
    let mut rec = Recording::new(names, 7);
    for k in 0..7 {
        let mut row = vec![f64::from(k) * 0.5, p.x, p.y, p.z, q.w, q.i, q.j, q.k];
        row.extend(initial.q.q_a.iter());
        assert!(rec.push(&row));
    }
    rec
}

#[test]
fn held_to_the_desired_pose_the_initial_state_is_stable_and_a_moved_base_is_not() {
    let s = scenario(3.0);
    let judge = |c: Criterion, rec: &Recording| {
        c.judge(&s, &completed(3.0), &summary(3.0, 0.0), rec)
            .unwrap()
    };
    let at_home = judge(
        criterion(HeldTo::DesiredPose),
        &state_recording(&s, Vector3::zeros(), 0.0),
    );
    assert!(at_home.stable, "{at_home:?}");
    assert!(at_home.final_position_error_m.unwrap() < 1e-12);
    // Moved 2 cm: the EE too.
    let moved = judge(
        criterion(HeldTo::DesiredPose),
        &state_recording(&s, Vector3::new(0.0, 0.02, 0.0), 0.0),
    );
    assert!(!moved.stable);
    assert_eq!(
        moved.reason,
        "EE position error 0.0200 m in the last 1 s, not under 0.01 m"
    );
    // Turned 0.1 rad (its position bound opened, the EE swings too).
    let loose = Criterion {
        max_position_error: 10.0,
        ..criterion(HeldTo::DesiredPose)
    };
    let turned = judge(loose, &state_recording(&s, Vector3::zeros(), 0.1));
    assert!(!turned.stable);
    assert_eq!(
        turned.reason,
        "EE orientation error 0.1000 rad in the last 1 s, not under 0.05 rad"
    );
}

#[test]
fn with_the_reference_on_the_desired_pose_both_verdicts_agree() {
    // Table I's set-up: the push does not drive the admittance filter, so
    // its reference stays at the desired pose; with the rotors' lag the EE
    // does not track it exactly.
    let mut s = pulses();
    s.spec.duration = 2.5;
    s.spec.controller.admittance.wrench_input = false;
    s.spec.plant.rotors.lag = true;
    let mut sim = s.build().unwrap();
    let result = sim.run();
    let summary = sim.summary();
    let rec = sim.recording();
    let desired = criterion(HeldTo::DesiredPose)
        .judge(&s, &result, &summary, rec)
        .unwrap();
    let reference = criterion(HeldTo::Reference)
        .judge(&s, &result, &summary, rec)
        .unwrap();
    assert_eq!(desired.stable, reference.stable);
    let (p, r) = (
        desired.final_position_error_m.unwrap(),
        desired.final_orientation_error_rad.unwrap(),
    );
    let (p_r, r_r) = (
        reference.final_position_error_m.unwrap(),
        reference.final_orientation_error_rad.unwrap(),
    );
    // A pulse is on over the window: the errors are not trivially zero.
    assert!(p > 1e-6, "{p}");
    assert!((p - p_r).abs() <= 1e-9 * (1.0 + p), "{p} vs {p_r}");
    assert!((r - r_r).abs() <= 1e-9 * (1.0 + r), "{r} vs {r_r}");
}

proptest! {
    /// Held to the reference, the verdict is stable exactly when the
    /// largest error in the window is under its bound; scaling a stable
    /// run's errors down keeps it stable.
    #[test]
    fn stable_exactly_when_the_largest_error_is_under_the_bound(
        x in -0.05..0.05_f64,
        y in -0.05..0.05_f64,
        angle in 0.0..0.2_f64,
        scale in 0.0..=1.0_f64,
    ) {
        let e_p = Vector3::new(x, y, 0.0);
        let v = held_to_reference(e_p, angle);
        let expected = e_p.norm() < 0.01 && angle < 0.05;
        prop_assert_eq!(v.stable, expected, "{:?}", v);
        prop_assert_eq!(v.reason.is_empty(), expected);
        if v.stable {
            prop_assert!(held_to_reference(e_p * scale, angle * scale).stable);
        }
    }
}

#[test]
fn the_position_error_from_the_recorded_state_matches_the_recorded_ee_columns() {
    let mut scenario = pulses();
    scenario.spec.duration = 2.5;
    // The admittance yields to the push: the EE leaves the desired pose
    // (with the Table I set-up it tracks it exactly).
    scenario.spec.controller.admittance.wrench_input = true;
    let mut sim = scenario.build().unwrap();
    sim.run();
    let rec = sim.recording();
    let from = 1.5;
    let (p, r) = final_errors(&scenario, rec, from, HeldTo::DesiredPose).unwrap();
    // The same from the ee_* and desired_* position columns.
    let col = |n: &str| rec.column(n).unwrap().collect::<Vec<f64>>();
    let t = col("t[s]");
    let (ex, ey, ez) = (col("ee_x[m]"), col("ee_y[m]"), col("ee_z[m]"));
    let (dx, dy, dz) = (
        col("desired_x[m]"),
        col("desired_y[m]"),
        col("desired_z[m]"),
    );
    let mut expected = 0.0_f64;
    for i in 0..t.len() {
        if t[i] >= from - 1e-9 {
            let e = Vector3::new(ex[i] - dx[i], ey[i] - dy[i], ez[i] - dz[i]).norm();
            expected = expected.max(e);
        }
    }
    // A pulse is on over the window: the error is not trivially zero.
    assert!(expected > 1e-6, "{expected}");
    assert!(
        (p - expected).abs() <= 1e-12 * (1.0 + expected),
        "{p} vs {expected}"
    );
    assert!(r.is_finite() && r >= 0.0);
}

#[test]
fn the_orientation_error_is_the_angle_between_the_rotations() {
    let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5));
    let r_d = Rotation3::from_axis_angle(&axis, 0.7);
    let r = r_d * Rotation3::from_axis_angle(&axis, 0.3);
    assert!((orientation_error(r_d.matrix(), r.matrix()) - 0.3).abs() < 1e-12);
    // Near the identity, with rounding above 1 on the trace: zero, not NaN or pi.
    let mut m = Matrix3::identity();
    m[(0, 0)] += 1e-15;
    m[(2, 2)] += 1e-15;
    m[(0, 2)] += 1e-16;
    let e = orientation_error(&Matrix3::identity(), &m);
    assert!(e < 1e-7, "{e}");
}
