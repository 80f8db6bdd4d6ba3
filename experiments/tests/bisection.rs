//! The limit search on synthetic verdict functions.

use std::convert::Infallible;

use aphri_experiments::shared::bisect::{bisect, find_limit, max_probes, scan};

fn grid() -> Vec<f64> {
    (5..=30).map(f64::from).collect()
}

fn ok(f: impl Fn(f64) -> bool) -> impl FnMut(f64) -> Result<bool, Infallible> {
    move |a| Ok(f(a))
}

#[test]
fn a_monotone_verdict_is_bisected_to_the_resolution() {
    let mut asked = Vec::new();
    let limit = find_limit(&grid(), 0.1, None, |a| {
        asked.push(a);
        Ok::<_, Infallible>(a < 12.34)
    })
    .unwrap();
    assert_eq!(limit.scan.first_failure, Some(13.0));
    assert_eq!(limit.scan.last_stable, Some(12.0));
    assert_eq!(limit.limit, Some(12.3));
    assert!(limit.scan.stable_above_failure.is_empty());
    // The grid once, then at most ceil(log2(10)) = 4 probes, all inside (12, 13).
    assert_eq!(asked.len(), 26 + limit.probes.len());
    assert!(limit.probes.len() <= 4 && !limit.probes.is_empty());
    assert!(limit.probes.iter().all(|(a, _)| *a > 12.0 && *a < 13.0));
    for (a, stable) in &limit.probes {
        assert_eq!(*stable, *a < 12.34, "probe {a}");
    }
}

#[test]
fn a_limit_on_a_probe_point_is_found_exactly() {
    // Stable up to and including 17.6.
    let limit = find_limit(&grid(), 0.1, None, ok(|a| a <= 17.6 + 1e-12)).unwrap();
    assert_eq!(limit.limit, Some(17.6));
    assert_eq!(limit.scan.first_failure, Some(18.0));
}

#[test]
fn a_non_monotone_verdict_reports_the_stable_amplitudes_above_the_first_failure() {
    // Unstable in [9.55, 11) and from 20 on: stable again at 11..19.
    let f = |a: f64| !((9.55..11.0).contains(&a) || a >= 20.0);
    let limit = find_limit(&grid(), 0.1, None, ok(f)).unwrap();
    assert_eq!(limit.scan.first_failure, Some(10.0));
    assert_eq!(limit.scan.last_stable, Some(9.0));
    assert_eq!(limit.limit, Some(9.5));
    let above: Vec<f64> = (11..=19).map(f64::from).collect();
    assert_eq!(limit.scan.stable_above_failure, above);
}

#[test]
fn all_stable_gives_the_last_amplitude_and_no_failure() {
    let mut calls = 0;
    let limit = find_limit(&grid(), 0.1, None, |_| {
        calls += 1;
        Ok::<_, Infallible>(true)
    })
    .unwrap();
    assert_eq!(limit.limit, Some(30.0));
    assert_eq!(limit.scan.first_failure, None);
    assert!(limit.probes.is_empty());
    assert_eq!(calls, 26);
}

#[test]
fn all_unstable_gives_no_limit_and_the_first_amplitude_as_failure() {
    let limit = find_limit(&grid(), 0.1, None, ok(|_| false)).unwrap();
    assert_eq!(limit.limit, None);
    assert_eq!(limit.scan.first_failure, Some(5.0));
    assert_eq!(limit.scan.last_stable, None);
    assert!(limit.scan.stable_above_failure.is_empty());
    assert!(limit.probes.is_empty());
}

#[test]
fn a_coarse_grid_is_bisected_on_the_resolution_steps() {
    // The quick grid 5, 8, 12 with 1 N resolution: between 8 and 12.
    let limit = find_limit(&[5.0, 8.0, 12.0], 1.0, None, ok(|a| a < 10.5)).unwrap();
    assert_eq!(limit.limit, Some(10.0));
    assert!(limit.probes.len() <= max_probes(8.0, 12.0, 1.0));
    assert_eq!(max_probes(8.0, 12.0, 1.0), 2);
    assert_eq!(max_probes(12.0, 13.0, 0.1), 4);
    assert_eq!(max_probes(12.0, 13.0, 1.0), 0);
}

#[test]
fn bisection_stops_at_the_first_error() {
    let r = bisect(5.0, 6.0, 0.1, |a| if a > 5.4 { Err(a) } else { Ok(true) });
    assert_eq!(r, Err(5.5));
}

#[test]
fn the_scan_of_an_empty_grid_has_nothing() {
    let s = scan(&[]);
    assert_eq!(s.first_failure, None);
    assert_eq!(s.last_stable, None);
}

#[test]
fn with_a_floor_a_failing_first_amplitude_is_bisected_from_the_floor() {
    let limit = find_limit(&grid(), 0.1, Some(0.0), ok(|a| a < 4.25)).unwrap();
    assert_eq!(limit.scan.first_failure, Some(5.0));
    assert_eq!(limit.scan.last_stable, None);
    assert_eq!(limit.limit, Some(4.2));
    assert!(limit.probes.iter().all(|(a, _)| *a > 0.0 && *a < 5.0));
    assert!(limit.probes.len() <= max_probes(0.0, 5.0, 0.1));
}
