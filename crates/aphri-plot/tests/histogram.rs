//! The histogram as a file: it parses as XML, draws one outline per sample
//! set (tagged `class="series"` with the set's name) and one dashed line per
//! marker, has no NaN; every set's fractions add up to one over the shared
//! bins; bad input is an error naming it.
#![allow(clippy::unwrap_used, missing_docs)]

use std::collections::BTreeSet;

use aphri_plot::{Axis, Figure, Histogram, PlotError, Samples};
use aphri_testkit::svg;

/// (class, data-name) of every element of `svg`, parsed as XML.
fn tagged(svg: &str) -> Vec<(String, String)> {
    let tag = |v: Option<&str>| v.unwrap_or_default().to_owned();
    svg::parse(svg)
        .iter()
        .map(|e| (tag(e.class()), tag(e.data_name())))
        .collect()
}

fn sets() -> (Samples, Samples) {
    let fast: Vec<f64> = (0..300).map(|i| 1.5 + (i % 11) as f64 * 0.2).collect();
    let slow: Vec<f64> = (0..40).map(|i| 30.0 + (i % 9) as f64 * 5.0).collect();
    (
        Samples::new("active-set", fast),
        Samples::new("clarabel", slow),
    )
}

#[test]
fn one_outline_per_set_and_a_dashed_marker() {
    let (a, b) = sets();
    for log in [false, true] {
        let mut h = Histogram::new("Solve times", Axis::new("solve time", "us"))
            .samples(a.clone())
            .samples(b.clone())
            .marker("control period", 1000.0);
        if log {
            h = h.log_x();
        }
        let svg = h.to_svg().unwrap();
        let elements = tagged(&svg);
        let series: BTreeSet<&str> = elements
            .iter()
            .filter(|(c, _)| c == "series")
            .map(|(_, n)| n.as_str())
            .collect();
        assert_eq!(series, BTreeSet::from(["active-set", "clarabel"]));
        assert!(
            elements
                .iter()
                .any(|(c, n)| c == "limit" && n == "control period")
        );
        assert!(svg.contains("fraction of samples [1]"));
        assert!(svg.contains("solve time [us]"));
    }
}

#[test]
fn fractions_add_up_to_one_over_shared_edges() {
    let (a, b) = sets();
    for log in [false, true] {
        let mut h = Histogram::new("t", Axis::new("v", "1"))
            .samples(a.clone())
            .samples(b.clone());
        h.bins = 17;
        if log {
            h = h.log_x();
        }
        let edges = h.edges();
        assert_eq!(edges.len(), 18);
        assert!(edges.windows(2).all(|w| w[1] > w[0]));
        assert!(edges[0] <= 1.5 && *edges.last().unwrap() >= 70.0);
        for s in [&a, &b] {
            let f = Histogram::fractions(&edges, s);
            assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // All of `slow` lies above all of `fast`: no bin holds both when
        // the bins are logarithmic (a factor of 1.13 each).
        if log {
            let fa = Histogram::fractions(&edges, &a);
            let fb = Histogram::fractions(&edges, &b);
            assert!(fa.iter().zip(&fb).all(|(x, y)| *x == 0.0 || *y == 0.0));
        }
    }
}

#[test]
fn bad_input_is_an_error_naming_it() {
    let h =
        Histogram::new("t", Axis::new("v", "1")).samples(Samples::new("bad", vec![1.0, f64::NAN]));
    assert!(matches!(h.to_svg(), Err(PlotError::NotFinite { series, .. }) if series == "bad"));
    let h = Histogram::new("t", Axis::new("v", "1"))
        .samples(Samples::new("zero", vec![0.0, 1.0]))
        .log_x();
    let e = h.to_svg().unwrap_err().to_string();
    assert!(e.contains("zero"), "{e}");
    let h = Histogram::new("t", Axis::new("v", "1")).samples(Samples::new("none", vec![]));
    assert!(matches!(h.to_svg(), Err(PlotError::Empty { .. })));
    assert!(Histogram::new("t", Axis::new("v", "1")).to_svg().is_err());
}
