//! Waypoint trajectories: velocity and acceleration against finite
//! differences of position, rotation and velocity at random times of random
//! waypoint sets; exact passage through the waypoints; rest before and
//! after; the geodesic midpoint; settings validation with key paths; no
//! allocation in `sample`.
#![allow(clippy::unwrap_used)]

use aphri_control::{TrajectorySample, so3};
use aphri_sim::waypoints::{minimum_jerk, rotation_from_rpy};
use aphri_sim::{DesiredTrajectory, SimError, Waypoint, WaypointSettings, Waypoints};
use aphri_testkit::{CountingAllocator, allocations_in, counting_is_installed};
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn sample(w: &Waypoints, t: f64) -> TrajectorySample {
    let mut s = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    w.sample(t, &mut s);
    s
}

fn rest_at_origin() -> TrajectorySample {
    TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity())
}

fn waypoint(t: f64, position: [f64; 3], rpy: Option<[f64; 3]>) -> Waypoint {
    Waypoint { t, position, rpy }
}

fn settings(waypoints: Vec<Waypoint>) -> WaypointSettings {
    WaypointSettings {
        waypoints,
        relative: false,
    }
}

fn key_of(e: SimError) -> String {
    match e {
        SimError::Scenario { key, .. } => key,
        other => panic!("expected a scenario error, got {other}"),
    }
}

/// Random waypoint sets: 1 to 4 waypoints, the first at t = 0 or in
/// [0.2, 1] s, then steps of 0.2 to 3 s; positions in a 4 m box; about half
/// with an orientation. Segments are at least 0.2 s long because a central
/// difference's error grows as h^2 |jerk| / 6 and a minimum-jerk segment's
/// jerk as 60 A / T^3: a 0.8 ms segment turning 2.4 rad (a case proptest
/// found) is beyond what a step of h = 1e-6 s resolves, not a wrong sample.
fn waypoint_sets() -> impl Strategy<Value = (WaypointSettings, Vector3<f64>, Rotation3<f64>)> {
    let angle = -3.1..3.1f64;
    let rpy = prop::option::of([angle.clone(), angle.clone(), angle.clone()]);
    let point = ([-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64], rpy);
    (
        prop_oneof![Just(0.0), 0.2..1.0f64],
        prop::collection::vec((0.2..3.0f64, point), 1..5),
        any::<bool>(),
        [-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64],
        [angle.clone(), angle.clone(), angle],
    )
        .prop_map(|(first, points, relative, p0, r0)| {
            let mut t = first;
            let mut waypoints = Vec::new();
            for (i, (dt, (position, rpy))) in points.into_iter().enumerate() {
                if i > 0 {
                    t += dt;
                }
                waypoints.push(waypoint(t, position, rpy));
            }
            (
                WaypointSettings {
                    waypoints,
                    relative,
                },
                Vector3::from(p0),
                rotation_from_rpy(&r0),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// v = dp/dt, omega = R (log(R(t-h)' R(t+h)) / 2h), a = dv/dt,
    /// alpha = domega/dt, all by central differences.
    #[test]
    fn derivatives_match_finite_differences(
        (set, p0, r0) in waypoint_sets(),
        u in -0.1..1.1f64,
    ) {
        let w = Waypoints::new(&set, &TrajectorySample::at_rest(p0, r0)).unwrap();
        let t = u * w.end_time();
        let h = 1e-6;
        let (s, before, after) = (sample(&w, t), sample(&w, t - h), sample(&w, t + h));
        let scale = 1.0 + s.linear_velocity.norm() + s.angular_velocity.norm()
            + s.linear_acceleration.norm() + s.angular_acceleration.norm();
        let tol = 1e-6 * scale;

        let v_fd = (after.position - before.position) / (2.0 * h);
        prop_assert!((v_fd - s.linear_velocity).norm() < tol, "v {v_fd} vs {}", s.linear_velocity);

        let body = so3::log(&(before.rotation.inverse() * after.rotation)) / (2.0 * h);
        let omega_fd = s.rotation * body;
        prop_assert!((omega_fd - s.angular_velocity).norm() < tol,
            "omega {omega_fd} vs {}", s.angular_velocity);
        // One-sided, as in the brief: log(R(t)' R(t+h)) / h = R' omega + O(h).
        let one_sided = so3::log(&(s.rotation.inverse() * after.rotation)) / h;
        prop_assert!((one_sided - s.rotation.inverse() * s.angular_velocity).norm() < 1e-4 * scale);

        let a_fd = (after.linear_velocity - before.linear_velocity) / (2.0 * h);
        prop_assert!((a_fd - s.linear_acceleration).norm() < tol,
            "a {a_fd} vs {}", s.linear_acceleration);
        let alpha_fd = (after.angular_velocity - before.angular_velocity) / (2.0 * h);
        prop_assert!((alpha_fd - s.angular_acceleration).norm() < tol,
            "alpha {alpha_fd} vs {}", s.angular_acceleration);

        prop_assert!(so3::orthonormality_error(&s.rotation) < 1e-12);
        prop_assert!(s.is_finite());
    }

    /// At every waypoint's time the sample is that waypoint, exactly, at rest.
    #[test]
    fn passes_through_the_waypoints_exactly((set, p0, r0) in waypoint_sets()) {
        let w = Waypoints::new(&set, &TrajectorySample::at_rest(p0, r0)).unwrap();
        let origin = if set.relative { p0 } else { Vector3::zeros() };
        let mut rotation = r0;
        for wp in &set.waypoints {
            if let Some(rpy) = &wp.rpy {
                rotation = rotation_from_rpy(rpy);
            }
            let s = sample(&w, wp.t);
            prop_assert_eq!(s.position, origin + Vector3::from(wp.position));
            prop_assert_eq!(s.rotation, rotation);
            prop_assert_eq!(s.linear_velocity, Vector3::zeros());
            prop_assert_eq!(s.angular_velocity, Vector3::zeros());
            prop_assert_eq!(s.linear_acceleration, Vector3::zeros());
        }
        // From t = 0 at the start pose when the first waypoint is later.
        if set.waypoints[0].t > 0.0 {
            let s = sample(&w, 0.0);
            prop_assert_eq!(s, TrajectorySample::at_rest(p0, r0));
        }
    }

    /// Inside a segment the rotation is on the geodesic: R_a' R(t) is a
    /// rotation about phi by s(tau) |phi|; at tau = 1/2 it is halfway.
    #[test]
    fn orientation_follows_the_geodesic((set, p0, r0) in waypoint_sets(), tau in 0.0..1.0f64) {
        let w = Waypoints::new(&set, &TrajectorySample::at_rest(p0, r0)).unwrap();
        let times: Vec<f64> = w.times().collect();
        for pair in times.windows(2) {
            let (ta, tb) = (pair[0], pair[1]);
            let (ra, rb) = (sample(&w, ta).rotation, sample(&w, tb).rotation);
            let phi = so3::log(&(ra.inverse() * rb));
            let rt = sample(&w, ta + tau * (tb - ta)).rotation;
            let expected = phi * minimum_jerk(tau).0;
            prop_assert!((so3::log(&(ra.inverse() * rt)) - expected).norm() < 1e-9);
            let mid = sample(&w, 0.5 * (ta + tb)).rotation;
            let d1 = so3::log(&(ra.inverse() * mid)).norm();
            let d2 = so3::log(&(mid.inverse() * rb)).norm();
            prop_assert!((d1 - d2).abs() < 1e-9 && (d1 + d2 - phi.norm()).abs() < 1e-9);
        }
    }
}

#[test]
fn minimum_jerk_law_is_rest_to_rest_and_symmetric() {
    assert_eq!(minimum_jerk(0.0), (0.0, 0.0, 0.0));
    let (s1, ds1, dds1) = minimum_jerk(1.0);
    assert!((s1 - 1.0).abs() < 1e-15 && ds1.abs() < 1e-15 && dds1.abs() < 1e-13);
    for k in 0..=100 {
        let tau = f64::from(k) / 100.0;
        let (s, ds, dds) = minimum_jerk(tau);
        let (m, dm, ddm) = minimum_jerk(1.0 - tau);
        assert!((s + m - 1.0).abs() < 1e-14, "s(tau) + s(1 - tau) = 1");
        assert!((ds - dm).abs() < 1e-12 && (dds + ddm).abs() < 1e-11);
        // The polynomial as written in the brief.
        assert!((s - (10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5))).abs() < 1e-14);
    }
    // Peak velocity 15/8 at the middle.
    assert!((minimum_jerk(0.5).1 - 1.875).abs() < 1e-15);
}

#[test]
fn rpy_is_z_y_x() {
    let (roll, pitch, yaw) = (0.3, -0.7, 1.9);
    let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
    let r = rotation_from_rpy(&[roll, pitch, yaw]);
    assert!((r.matrix() - expected.matrix()).amax() < 1e-15);
}

#[test]
fn holds_before_the_start_and_after_the_end() {
    let set = settings(vec![
        waypoint(1.0, [1.0, 0.0, 1.0], Some([0.0, 0.0, 1.0])),
        waypoint(3.0, [1.0, 2.0, 1.0], None),
    ]);
    let p0 = Vector3::new(0.0, 0.0, 1.0);
    let w = Waypoints::new(&set, &TrajectorySample::at_rest(p0, Rotation3::identity())).unwrap();
    assert_eq!(w.end_time(), 3.0);
    assert_eq!(w.times().collect::<Vec<_>>(), vec![0.0, 1.0, 3.0]);
    let start = TrajectorySample::at_rest(p0, Rotation3::identity());
    assert_eq!(sample(&w, -5.0), start);
    let end = TrajectorySample::at_rest(
        Vector3::new(1.0, 2.0, 1.0),
        rotation_from_rpy(&[0.0, 0.0, 1.0]),
    );
    for t in [3.0, 3.0 + 1e-9, 10.0, 1e9] {
        assert_eq!(sample(&w, t), end);
    }
    // Moving in between: halfway along the second segment, by symmetry.
    let mid = sample(&w, 2.0);
    assert!((mid.position - Vector3::new(1.0, 1.0, 1.0)).norm() < 1e-15);
    assert!((mid.linear_velocity - Vector3::new(0.0, 1.875, 0.0)).norm() < 1e-14);
    // The omitted rpy keeps yaw = 1: no rotation on the second segment.
    assert_eq!(mid.rotation, end.rotation);
    assert_eq!(mid.angular_velocity, Vector3::zeros());
}

#[test]
fn a_first_waypoint_at_zero_replaces_the_start_pose() {
    let set = settings(vec![
        waypoint(0.0, [1.0, 1.0, 1.0], None),
        waypoint(2.0, [2.0, 1.0, 1.0], None),
    ]);
    let r0 = rotation_from_rpy(&[0.1, 0.2, 0.3]);
    let w = Waypoints::new(&set, &TrajectorySample::at_rest(Vector3::zeros(), r0)).unwrap();
    assert_eq!(w.times().collect::<Vec<_>>(), vec![0.0, 2.0]);
    assert_eq!(
        sample(&w, 0.0),
        TrajectorySample::at_rest(Vector3::new(1.0, 1.0, 1.0), r0)
    );
}

#[test]
fn relative_positions_are_offsets_from_the_start() {
    let mut set = settings(vec![waypoint(1.0, [0.5, 0.0, -0.25], None)]);
    set.relative = true;
    let p0 = Vector3::new(1.0, 2.0, 3.0);
    let w = Waypoints::new(&set, &TrajectorySample::at_rest(p0, Rotation3::identity())).unwrap();
    assert_eq!(sample(&w, 1.0).position, Vector3::new(1.5, 2.0, 2.75));
    assert_eq!(sample(&w, 0.0).position, p0);
}

#[test]
fn a_nan_time_gives_a_non_finite_sample() {
    let set = settings(vec![waypoint(1.0, [0.5, 0.0, 0.0], None)]);
    let w = Waypoints::new(&set, &rest_at_origin()).unwrap();
    assert!(!sample(&w, f64::NAN).is_finite());
}

#[test]
fn bad_settings_name_their_key() {
    let build = |s: &WaypointSettings| Waypoints::new(s, &rest_at_origin());
    let cases: Vec<(WaypointSettings, &str)> = vec![
        (settings(vec![]), "waypoints"),
        (
            settings(vec![
                waypoint(1.0, [0.0; 3], None),
                waypoint(0.5, [0.0; 3], None),
            ]),
            "waypoints[1].t",
        ),
        (
            settings(vec![
                waypoint(1.0, [0.0; 3], None),
                waypoint(1.0, [0.0; 3], None),
            ]),
            "waypoints[1].t",
        ),
        (
            settings(vec![waypoint(-1.0, [0.0; 3], None)]),
            "waypoints[0].t",
        ),
        (
            settings(vec![waypoint(f64::NAN, [0.0; 3], None)]),
            "waypoints[0].t",
        ),
        (
            settings(vec![waypoint(f64::INFINITY, [0.0; 3], None)]),
            "waypoints[0].t",
        ),
        (
            settings(vec![
                waypoint(0.0, [0.0; 3], None),
                waypoint(1.0, [0.0, f64::NAN, 0.0], None),
            ]),
            "waypoints[1].position[1]",
        ),
        (
            settings(vec![waypoint(
                1.0,
                [0.0; 3],
                Some([0.0, 0.0, f64::INFINITY]),
            )]),
            "waypoints[0].rpy[2]",
        ),
    ];
    for (s, key) in cases {
        assert_eq!(key_of(s.validate().unwrap_err()), key);
        assert_eq!(key_of(build(&s).unwrap_err()), key);
    }
    let ok = settings(vec![waypoint(1.0, [0.0; 3], None)]);
    let nan_start = Waypoints::new(
        &ok,
        &TrajectorySample::at_rest(Vector3::new(f64::NAN, 0.0, 0.0), Rotation3::identity()),
    );
    assert!(nan_start.is_err());
}

#[test]
fn toml_form_parses_and_rejects_unknown_keys() {
    let text = r#"
        relative = true
        [[waypoints]]
        t = 2
        position = [0.5, 0.0, 1.5]
        rpy = [0.0, 0.0, 0.3]
        [[waypoints]]
        t = 4.5
        position = [0.5, 0.5, 1.5]
    "#;
    let s: WaypointSettings = toml::from_str(text).unwrap();
    assert!(s.relative);
    assert_eq!(
        s.waypoints[0],
        waypoint(2.0, [0.5, 0.0, 1.5], Some([0.0, 0.0, 0.3]))
    );
    assert_eq!(s.waypoints[1].rpy, None);
    let back: WaypointSettings = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
    let defaulted: WaypointSettings =
        toml::from_str("[[waypoints]]\nt = 1.0\nposition = [0.0, 0.0, 0.0]").unwrap();
    assert!(!defaulted.relative);

    let typo = "[[waypoints]]\nt = 1.0\nposition = [0.0, 0.0, 0.0]\nrpi = [0.0, 0.0, 0.0]";
    let e = toml::from_str::<WaypointSettings>(typo)
        .unwrap_err()
        .to_string();
    assert!(e.contains("rpi"), "{e}");
    let top = "relatve = true\n[[waypoints]]\nt = 1.0\nposition = [0.0, 0.0, 0.0]";
    assert!(toml::from_str::<WaypointSettings>(top).is_err());
}

#[test]
fn sample_does_not_allocate() {
    assert!(counting_is_installed());
    let set = settings(vec![
        waypoint(0.5, [1.0, 0.0, 1.0], Some([0.2, 0.0, 1.0])),
        waypoint(1.5, [1.0, 2.0, 1.0], Some([0.0, 0.5, -1.0])),
        waypoint(2.5, [0.0, 2.0, 1.0], None),
    ]);
    let w = Waypoints::new(&set, &rest_at_origin()).unwrap();
    let mut out = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    let n = allocations_in(|| {
        for k in -100..400 {
            w.sample(f64::from(k) * 0.01, &mut out);
        }
        w.sample(f64::NAN, &mut out);
    });
    assert_eq!(n, 0);
}
