//! Interaction regions: signed distances, nearest points and normals checked
//! against their defining properties, brute-force boundary sampling for the
//! box and the ellipsoid, configuration and validation.
#![allow(clippy::unwrap_used)]

use aphri_control::ConfigError;
use aphri_control::interaction::region::{
    Cuboid, Cylinder, Ellipsoid, Region, RegionConfig, Sphere,
};
use aphri_control::so3;
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

type Implicit = Box<dyn Fn(&Vector3<f64>) -> f64>;

fn sphere_implicit(c: Vector3<f64>, r: f64) -> Implicit {
    Box::new(move |p| (p - c).norm() - r)
}

fn box_implicit(c: Vector3<f64>, h: Vector3<f64>, rot: Rotation3<f64>) -> Implicit {
    Box::new(move |p| {
        let q = rot.inverse() * (p - c);
        (q.abs() - h).max()
    })
}

fn cylinder_implicit(c: Vector3<f64>, r: f64, height: f64) -> Implicit {
    Box::new(move |p| {
        let q = p - c;
        (q.x.hypot(q.y) - r).max(q.z.abs() - 0.5 * height)
    })
}

fn ellipsoid_implicit(c: Vector3<f64>, a: Vector3<f64>, rot: Rotation3<f64>) -> Implicit {
    Box::new(move |p| {
        let q = rot.inverse() * (p - c);
        (q.x / a.x).powi(2) + (q.y / a.y).powi(2) + (q.z / a.z).powi(2) - 1.0
    })
}

/// The defining properties of a projection, at tolerance `tol` (scaled by the
/// size of the problem).
fn check_projection(
    region: &dyn Region,
    implicit: &dyn Fn(&Vector3<f64>) -> f64,
    p: &Vector3<f64>,
    scale: f64,
) -> Result<(), String> {
    let tol = 1e-9 * scale;
    let pr = region.project(p);
    let d = pr.signed_distance;
    if !(d.is_finite() && pr.nearest.iter().all(|v| v.is_finite())) {
        return Err(format!("non-finite projection of {p:?}: {pr:?}"));
    }
    if (pr.normal.norm() - 1.0).abs() > 1e-12 {
        return Err(format!("normal not unit: {:?}", pr.normal));
    }
    if ((p - pr.nearest).norm() - d.abs()).abs() > tol {
        return Err(format!(
            "|p - nearest| = {} but d = {d}",
            (p - pr.nearest).norm()
        ));
    }
    if (p - pr.nearest - pr.normal * d).norm() > tol {
        return Err(format!(
            "p - nearest = {:?} is not d n = {:?}",
            p - pr.nearest,
            pr.normal * d
        ));
    }
    if implicit(&pr.nearest).abs() > tol {
        return Err(format!(
            "nearest {:?} off the boundary: {}",
            pr.nearest,
            implicit(&pr.nearest)
        ));
    }
    if d.abs() > tol && (d < 0.0) != (implicit(p) < 0.0) {
        return Err(format!(
            "sign of d = {d} disagrees with the implicit function {}",
            implicit(p)
        ));
    }
    // The distance grows at rate 1 along the normal, with the same nearest
    // point: outward from anywhere, inward up to the boundary.
    let steps: &[f64] = if d > 0.0 { &[1e-6, 0.3] } else { &[1e-6, 0.5] };
    for &t in steps {
        let t = if d > 0.0 { t * scale } else { t * d.abs() };
        if t == 0.0 {
            continue;
        }
        let moved = region.project(&(p + pr.normal * t));
        if (moved.signed_distance - (d + t)).abs() > tol {
            return Err(format!(
                "d(p + {t} n) = {} but d + t = {}",
                moved.signed_distance,
                d + t
            ));
        }
    }
    Ok(())
}

/// Brute force over a boundary given as six faces parametrized on
/// `[-1, 1]^2`: no sample is nearer than |d|, and the nearest sample (a
/// pattern search from the best grid sample of every face) is within `slack`
/// of |d|.
///
/// A zoom into a fixed window of grid cells around the best sample was used
/// before; on a slender spheroid (semi-axes 0.2, 0.2, 2.9) the distance is so
/// flat along the long direction of a face that the best grid sample lay
/// more cells from the minimum than the window reached, and the zoom stalled
/// 1.5e-4 above the true distance (which an independent 2-D reduction of
/// that case confirmed to be the region's). The pattern search walks as far
/// as it needs to.
fn check_against_samples(
    p: &Vector3<f64>,
    d: f64,
    face: &dyn Fn(usize, f64, f64) -> Vector3<f64>,
    slack: f64,
) -> Result<(), String> {
    let mut best_overall = f64::INFINITY;
    for f in 0..6 {
        let eval = |u: f64, v: f64| -> Result<f64, String> {
            let dist = (face(f, u, v) - p).norm();
            if dist < d.abs() - 1e-9 {
                return Err(format!(
                    "boundary sample at distance {dist} < |d| = {}",
                    d.abs()
                ));
            }
            Ok(dist)
        };
        let n = 60;
        let h = 2.0 / n as f64;
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for i in 0..=n {
            for j in 0..=n {
                let (u, v) = (-1.0 + h * i as f64, -1.0 + h * j as f64);
                let dist = eval(u, v)?;
                if dist < best.0 {
                    best = (dist, u, v);
                }
            }
        }
        // Pattern search over the eight neighbours: a success doubles the
        // step (up to a grid cell), a failure halves it; it stops at 1e-11
        // of the face, fine enough even 1 mm off the surface (the excess
        // distance of a sample e away is e^2 / 2|d|).
        let (mut dist, mut u, mut v) = best;
        let mut step = h;
        let mut evaluations = 0;
        while step > 1e-11 && evaluations < 200_000 {
            let mut moved = false;
            for (du, dv) in [
                (1.0, 0.0),
                (-1.0, 0.0),
                (0.0, 1.0),
                (0.0, -1.0),
                (1.0, 1.0),
                (1.0, -1.0),
                (-1.0, 1.0),
                (-1.0, -1.0),
            ] {
                evaluations += 1;
                let (u1, v1) = (u + du * step, v + dv * step);
                let d1 = eval(u1, v1)?;
                if d1 < dist {
                    (dist, u, v) = (d1, u1, v1);
                    moved = true;
                    break;
                }
            }
            step = if moved {
                (2.0 * step).min(h)
            } else {
                0.5 * step
            };
        }
        best_overall = best_overall.min(dist);
    }
    if best_overall > d.abs() + slack {
        return Err(format!(
            "nearest sample at {best_overall} but |d| = {}",
            d.abs()
        ));
    }
    Ok(())
}

/// A point of the unit cube's face `f` (axis f/2, sign by parity) at (s, t).
fn cube_point(f: usize, s: f64, t: f64) -> Vector3<f64> {
    let axis = f / 2;
    let mut c = Vector3::zeros();
    c[axis] = if f.is_multiple_of(2) { 1.0 } else { -1.0 };
    c[(axis + 1) % 3] = s;
    c[(axis + 2) % 3] = t;
    c
}

/// The ellipsoid as a mapped cube: the gnomonic map of each face has no
/// singular point, and extends smoothly past the face for refinement.
fn ellipsoid_faces(e: &Ellipsoid) -> impl Fn(usize, f64, f64) -> Vector3<f64> + '_ {
    move |f, s, t| {
        let u = cube_point(f, s, t).normalize();
        e.center() + e.rotation() * e.semi_axes().component_mul(&u)
    }
}

/// The six faces of a box (clamped to the face).
fn box_faces(b: &Cuboid) -> impl Fn(usize, f64, f64) -> Vector3<f64> + '_ {
    move |f, s, t| {
        let c = cube_point(f, s.clamp(-1.0, 1.0), t.clamp(-1.0, 1.0));
        b.center() + b.rotation() * b.half_extents().component_mul(&c)
    }
}

fn vec3(range: std::ops::Range<f64>) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(range).prop_map(Vector3::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn sphere_projections_are_exact(c in vec3(-2.0..2.0), r in 0.1f64..3.0, off in vec3(-5.0..5.0)) {
        let s = Sphere::new(c, r).unwrap();
        let p = c + off;
        check_projection(&s, &*sphere_implicit(c, r), &p, 1.0 + off.norm()).map_err(TestCaseError::fail)?;
        prop_assert!((s.signed_distance(&p) - (off.norm() - r)).abs() < 1e-12);
    }

    #[test]
    fn box_projections_are_exact(
        c in vec3(-2.0..2.0), h in vec3(0.1..3.0), rv in vec3(-3.0..3.0), off in vec3(-5.0..5.0),
    ) {
        let rot = so3::exp(&rv);
        let b = Cuboid::new(c, h, rot).unwrap();
        check_projection(&b, &*box_implicit(c, h, rot), &(c + off), 1.0 + off.norm()).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn cylinder_projections_are_exact(
        c in vec3(-2.0..2.0), r in 0.1f64..3.0, height in 0.1f64..4.0, off in vec3(-5.0..5.0),
    ) {
        let cyl = Cylinder::new(c, r, height).unwrap();
        check_projection(&cyl, &*cylinder_implicit(c, r, height), &(c + off), 1.0 + off.norm()).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn ellipsoid_projections_are_exact(
        c in vec3(-2.0..2.0), a in vec3(0.1..3.0), rv in vec3(-3.0..3.0), off in vec3(-5.0..5.0),
    ) {
        let rot = so3::exp(&rv);
        let e = Ellipsoid::new(c, a, rot).unwrap();
        check_projection(&e, &*ellipsoid_implicit(c, a, rot), &(c + off), 1.0 + off.norm()).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn points_near_the_boundary_project_back(
        a in vec3(0.1..3.0), rv in vec3(-3.0..3.0), dir in vec3(-1.0..1.0), eps in -1e-3f64..1e-3,
    ) {
        prop_assume!(dir.norm() > 1e-3);
        let rot = so3::exp(&rv);
        let zero = Vector3::zeros();
        // (region, implicit, inscribed radius, smooth boundary)
        let regions: Vec<(Box<dyn Region>, Implicit, f64, bool)> = vec![
            (Box::new(Ellipsoid::new(zero, a, rot).unwrap()), ellipsoid_implicit(zero, a, rot), a.min(), true),
            (Box::new(Cuboid::new(zero, a, rot).unwrap()), box_implicit(zero, a, rot), a.min(), false),
            (Box::new(Cylinder::new(zero, a.x, a.y).unwrap()), cylinder_implicit(zero, a.x, a.y), a.x.min(0.5 * a.y), false),
        ];
        for (region, implicit, inscribed, smooth) in &regions {
            // A boundary point, projected from inside (off the edges of the
            // box and cylinder), pushed off it by eps along its normal.
            let on = region.project(&(dir.normalize() * (0.5 * inscribed))).nearest;
            let pr = region.project(&on);
            prop_assert!(pr.signed_distance.abs() < 1e-9);
            let p = on + pr.normal * eps;
            check_projection(region.as_ref(), implicit, &p, 1.0).map_err(TestCaseError::fail)?;
            let d = region.signed_distance(&p);
            if eps >= 0.0 || *smooth {
                prop_assert!((d - eps).abs() < 1e-9, "{} vs {}", d, eps);
            } else {
                // Inward, an adjacent face closer than |eps| may take over.
                prop_assert!(d <= 1e-12 && d >= eps - 1e-9, "{} vs {}", d, eps);
            }
        }
    }

    #[test]
    fn signed_distances_are_one_lipschitz(
        a in vec3(0.1..3.0), rv in vec3(-3.0..3.0), p in vec3(-4.0..4.0), q in vec3(-4.0..4.0),
    ) {
        let rot = so3::exp(&rv);
        let regions: [Box<dyn Region>; 4] = [
            Box::new(Sphere::new(Vector3::zeros(), a.x).unwrap()),
            Box::new(Cuboid::new(Vector3::zeros(), a, rot).unwrap()),
            Box::new(Cylinder::new(Vector3::zeros(), a.x, a.z).unwrap()),
            Box::new(Ellipsoid::new(Vector3::zeros(), a, rot).unwrap()),
        ];
        for region in &regions {
            let gap = (region.signed_distance(&p) - region.signed_distance(&q)).abs();
            prop_assert!(gap <= (p - q).norm() + 1e-12);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn ellipsoid_distance_is_the_true_euclidean_distance(
        a in vec3(0.2..3.0), rv in vec3(-3.0..3.0), off in vec3(-4.0..4.0), shrink in 0.0f64..1.0,
    ) {
        let e = Ellipsoid::new(Vector3::new(0.5, -0.2, 1.0), a, so3::exp(&rv)).unwrap();
        // Half the cases inside: scale the offset into the ellipsoid.
        let p = e.center() + if shrink < 0.5 { off * shrink * 0.2 } else { off };
        let d = e.signed_distance(&p);
        check_against_samples(&p, d, &ellipsoid_faces(&e), 1e-7).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn box_distance_is_the_true_euclidean_distance(
        h in vec3(0.2..3.0), rv in vec3(-3.0..3.0), off in vec3(-4.0..4.0), shrink in 0.0f64..1.0,
    ) {
        let b = Cuboid::new(Vector3::new(-0.3, 0.4, 1.2), h, so3::exp(&rv)).unwrap();
        let p = b.center() + if shrink < 0.5 { off * shrink * 0.2 } else { off };
        let d = b.signed_distance(&p);
        check_against_samples(&p, d, &box_faces(&b), 1e-7).map_err(TestCaseError::fail)?;
    }
}

/// Every special branch of the ellipsoid solver: centre, axes, principal
/// planes (inside, where the nearest point leaves the plane, and outside),
/// points a hair off a plane, and spheroids with equal semi-axes.
#[test]
fn ellipsoid_special_points_are_exact() {
    let shapes = [
        Vector3::new(3.0, 2.0, 1.0),
        Vector3::new(1.0, 2.0, 3.0),
        Vector3::new(2.0, 2.0, 1.0),
        Vector3::new(2.0, 1.0, 1.0),
        Vector3::new(1.5, 1.5, 1.5),
    ];
    let points = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.5, 0.0, 0.0),
        Vector3::new(0.0, 0.7, 0.0),
        Vector3::new(0.0, 0.0, 0.4),
        Vector3::new(4.0, 0.0, 0.0),
        Vector3::new(0.0, -3.0, 0.0),
        Vector3::new(0.0, 0.0, -5.0),
        Vector3::new(0.3, 0.2, 0.0),
        Vector3::new(-0.3, 0.2, 1e-12),
        Vector3::new(0.3, -0.2, 1e-200),
        Vector3::new(2.5, 1.5, 0.0),
        Vector3::new(0.0, 0.3, 0.2),
        Vector3::new(0.4, 0.0, -0.1),
        Vector3::new(1e-13, 0.3, 0.2),
        Vector3::new(2.0, 2.0, 2.0),
        Vector3::new(-0.1, 0.05, 0.02),
    ];
    for a in shapes {
        let e = Ellipsoid::new(Vector3::zeros(), a, Rotation3::identity()).unwrap();
        let implicit = ellipsoid_implicit(Vector3::zeros(), a, Rotation3::identity());
        for p in &points {
            check_projection(&e, &*implicit, p, 1.0).unwrap_or_else(|m| panic!("{a:?} {p:?}: {m}"));
            let d = e.signed_distance(p);
            check_against_samples(p, d, &ellipsoid_faces(&e), 1e-7)
                .unwrap_or_else(|m| panic!("{a:?} {p:?}: {m}"));
        }
        // Continuity across the principal plane: a hair off it, same answer.
        for p in [Vector3::new(0.3, 0.2, 0.0), Vector3::new(2.5, 1.5, 0.0)] {
            let on = e.project(&p);
            let off = e.project(&(p + Vector3::new(0.0, 0.0, 1e-10)));
            assert!(
                (on.signed_distance - off.signed_distance).abs() < 1e-9,
                "{a:?} {p:?}"
            );
        }
    }
    // A point 5 mm outside a flat, rotated ellipsoid (once a sampling miss).
    let flat = Ellipsoid::new(
        Vector3::new(0.5, -0.2, 1.0),
        Vector3::new(
            2.863_318_239_854_264_5,
            0.710_731_741_892_095_4,
            0.277_363_038_676_122,
        ),
        so3::exp(&Vector3::new(
            -1.826_027_522_045_710_3,
            2.093_372_061_158_888,
            -0.062_017_660_566_025_92,
        )),
    )
    .unwrap();
    let off = Vector3::new(
        -3.430_158_492_981_596_5,
        -1.518_960_581_526_996,
        2.813_892_537_257_690_4,
    );
    let p = flat.center() + off * (0.349_221_588_837_333_2 * 0.2);
    let d = flat.signed_distance(&p);
    assert!(d > 0.0 && d < 0.01, "{d}");
    check_against_samples(&p, d, &ellipsoid_faces(&flat), 1e-7).unwrap();
    // With equal semi-axes it is a sphere.
    let e = Ellipsoid::new(
        Vector3::new(1.0, 2.0, 3.0),
        Vector3::repeat(1.5),
        so3::exp(&Vector3::new(0.3, 0.2, 0.1)),
    )
    .unwrap();
    let s = Sphere::new(Vector3::new(1.0, 2.0, 3.0), 1.5).unwrap();
    for p in [
        Vector3::new(1.1, 2.3, 2.9),
        Vector3::new(4.0, -1.0, 0.0),
        Vector3::new(1.0, 2.0, 3.0),
    ] {
        assert!((e.signed_distance(&p) - s.signed_distance(&p)).abs() < 1e-12);
    }
}

#[test]
fn medial_and_centre_points_have_documented_normals() {
    let s = Sphere::new(Vector3::new(1.0, 1.0, 1.0), 2.0).unwrap();
    let pr = s.project(&Vector3::new(1.0, 1.0, 1.0));
    assert_eq!(pr.normal, Vector3::z());
    assert_eq!(pr.signed_distance, -2.0);
    assert_eq!(pr.nearest, Vector3::new(1.0, 1.0, 3.0));

    let cyl = Cylinder::new(Vector3::zeros(), 1.0, 6.0).unwrap();
    let pr = cyl.project(&Vector3::new(0.0, 0.0, 0.5));
    assert_eq!(pr.normal, Vector3::x());
    assert_eq!(pr.signed_distance, -1.0);
    let flat = Cylinder::new(Vector3::zeros(), 3.0, 1.0).unwrap();
    assert_eq!(flat.project(&Vector3::zeros()).normal, Vector3::z());

    let b = Cuboid::axis_aligned(Vector3::zeros(), Vector3::new(1.0, 1.0, 1.0)).unwrap();
    let pr = b.project(&Vector3::zeros());
    assert_eq!(pr.normal, Vector3::x());
    assert_eq!(pr.signed_distance, -1.0);
    // Outside a corner the normal points from the corner to the point.
    let pr = b.project(&Vector3::new(2.0, 2.0, 2.0));
    assert!((pr.normal - Vector3::repeat(1.0).normalize()).norm() < 1e-15);
    assert!((pr.signed_distance - 3f64.sqrt()).abs() < 1e-15);

    let e = Ellipsoid::new(
        Vector3::zeros(),
        Vector3::new(3.0, 2.0, 1.0),
        Rotation3::identity(),
    )
    .unwrap();
    let pr = e.project(&Vector3::zeros());
    assert_eq!(pr.signed_distance, -1.0);
    assert_eq!(pr.normal, Vector3::z());
}

#[test]
fn a_rotated_box_is_the_axis_aligned_box_seen_in_its_frame() {
    let rot = so3::exp(&Vector3::new(0.0, 0.0, 0.7));
    let c = Vector3::new(1.0, -1.0, 2.0);
    let h = Vector3::new(0.5, 1.0, 1.5);
    let rotated = Cuboid::new(c, h, rot).unwrap();
    let aligned = Cuboid::axis_aligned(Vector3::zeros(), h).unwrap();
    for p in [
        Vector3::new(2.0, 0.5, 2.0),
        Vector3::new(1.1, -0.9, 2.1),
        Vector3::new(-3.0, 2.0, 5.0),
    ] {
        let local = rot.inverse() * (p - c);
        let a = rotated.project(&p);
        let b = aligned.project(&local);
        assert!((a.signed_distance - b.signed_distance).abs() < 1e-14);
        assert!((a.normal - rot * b.normal).norm() < 1e-14);
        assert!((a.nearest - (c + rot * b.nearest)).norm() < 1e-14);
    }
}

#[test]
fn every_kind_builds_from_toml() {
    let cases = [
        ("kind = \"sphere\"\ncenter = [0, 0, 1.5]\nradius = 1.0", 0.5),
        (
            "kind = \"box\"\ncenter = [0, 0, 1.5]\nhalf_extents = [1.0, 2.0, 0.5]",
            0.0,
        ),
        (
            "kind = \"cuboid\"\ncenter = [0, 0, 1.5]\nhalf_extents = [1.0, 2.0, 0.5]\nrotation = [0, 0, 0.3]",
            0.0,
        ),
        (
            "kind = \"cylinder\"\ncenter = [0, 0, 1.5]\nradius = 1.0\nheight = 2.0",
            0.5,
        ),
        (
            "kind = \"ellipsoid\"\ncenter = [0, 0, 1.5]\nsemi_axes = [1.0, 2.0, 0.5]\nrotation = [0.1, 0.2, 0.3]",
            0.0,
        ),
    ];
    for (text, _) in cases {
        let config: RegionConfig = toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        let region = config.build_at("supervisor.region").unwrap();
        // The centre is inside, a far point outside.
        assert!(region.contains(&Vector3::new(0.0, 0.0, 1.5)));
        assert!(!region.contains(&Vector3::new(10.0, 0.0, 1.5)));
        // Serialization round-trips.
        let again: RegionConfig = toml::from_str(&toml::to_string(&config).unwrap()).unwrap();
        assert_eq!(again, config);
    }
    let sphere: RegionConfig = toml::from_str(cases[0].0).unwrap();
    let r = sphere.build_at("region").unwrap();
    assert!((r.signed_distance(&Vector3::new(0.0, 0.0, 3.0)) - cases[0].1).abs() < 1e-15);
}

#[test]
fn bad_region_configs_return_the_right_error() {
    let err = |text: &str| {
        let config: RegionConfig = toml::from_str(text).unwrap();
        config.build_at("supervisor.region").err().unwrap()
    };
    assert_eq!(
        err("kind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 0.0"),
        ConfigError::NotPositive {
            path: "supervisor.region.radius".into(),
            value: 0.0
        }
    );
    assert_eq!(
        err("kind = \"box\"\ncenter = [0, 0, 0]\nhalf_extents = [1.0, -2.0, 1.0]"),
        ConfigError::NotPositive {
            path: "supervisor.region.half_extents[1]".into(),
            value: -2.0
        }
    );
    assert_eq!(
        err("kind = \"cylinder\"\ncenter = [0, 0, 0]\nradius = 1.0\nheight = -1.0"),
        ConfigError::NotPositive {
            path: "supervisor.region.height".into(),
            value: -1.0
        }
    );
    assert_eq!(
        err("kind = \"ellipsoid\"\ncenter = [0, 0, 0]\nsemi_axes = [1.0, 1.0, 0.0]"),
        ConfigError::NotPositive {
            path: "supervisor.region.semi_axes[2]".into(),
            value: 0.0
        }
    );
    assert!(matches!(
        err("kind = \"sphere\"\ncenter = [0, nan, 0]\nradius = 1.0"),
        ConfigError::NotFinite { path, .. } if path == "supervisor.region.center[1]"
    ));
    assert!(matches!(
        err("kind = \"box\"\ncenter = [0, 0, 0]\nhalf_extents = [1, 1, 1]\nrotation = [0, inf, 0]"),
        ConfigError::NotFinite { path, .. } if path == "supervisor.region.rotation[1]"
    ));
    assert!(matches!(
        err("kind = \"cylinder\"\ncenter = [0, 0, 0]\nradius = inf\nheight = 1.0"),
        ConfigError::NotFinite { path, .. } if path == "supervisor.region.radius"
    ));
    // Programmatic constructors use the `region` root.
    assert_eq!(
        Sphere::new(Vector3::zeros(), -1.0).unwrap_err(),
        ConfigError::NotPositive {
            path: "region.radius".into(),
            value: -1.0
        }
    );
    let reflection = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_diagonal(
        &Vector3::new(1.0, 1.0, -1.0),
    ));
    assert!(matches!(
        Cuboid::new(Vector3::zeros(), Vector3::repeat(1.0), reflection).unwrap_err(),
        ConfigError::Invalid { path, .. } if path == "region.rotation"
    ));
    // Unknown kinds, missing sizes and unknown fields are serde errors.
    assert!(toml::from_str::<RegionConfig>("kind = \"torus\"\ncenter = [0, 0, 0]").is_err());
    assert!(toml::from_str::<RegionConfig>("kind = \"sphere\"\ncenter = [0, 0, 0]").is_err());
    assert!(
        toml::from_str::<RegionConfig>(
            "kind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.0\nradiu = 2.0"
        )
        .is_err()
    );
}
