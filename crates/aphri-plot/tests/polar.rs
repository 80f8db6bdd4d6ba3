//! The polar figure as a file: it parses, draws one line per series with
//! the series' colour, writes its rings' radii and its spokes' angles, and
//! refuses what it cannot show (a negative radius, a NaN, a bad sector).
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_plot::{Axis, Figure, PlotError, Polar, Series, style};
use aphri_testkit::svg::{of_class, parse};

fn circle() -> Polar {
    let angles: Vec<f64> = (0..24).map(|k| 15.0 * f64::from(k)).collect();
    let psfl: Vec<f64> = angles.iter().map(|a| 6.0 + a.to_radians().cos()).collect();
    let tv: Vec<f64> = angles
        .iter()
        .map(|a| 15.0 + 2.0 * a.to_radians().sin())
        .collect();
    Polar::new(
        "stability limit, horizontal pushes",
        Axis::new("limit", "N"),
        "azimuth from +x_W towards +y_W",
    )
    .series(Series::new("psfl", angles.clone(), psfl))
    .series(Series::new("joint-space+tv", angles, tv))
}

#[test]
fn a_full_circle_draws_a_closed_line_per_series_over_rings_and_spokes() {
    let fig = circle();
    let svg = fig.to_svg().unwrap();
    let elements = parse(&svg);
    let series = of_class(&elements, "series");
    let names: Vec<&str> = series.iter().map(|e| e.data_name().unwrap()).collect();
    assert_eq!(names, ["psfl", "joint-space+tv"]);
    for e in &series {
        assert_eq!(e.name, "polyline");
    }
    // 24 points and the first again: a closed curve.
    let line = svg
        .lines()
        .find(|l| l.contains("data-name=\"psfl\""))
        .unwrap();
    let points = line.split("points=\"").nth(1).unwrap();
    let points: Vec<&str> = points
        .split('"')
        .next()
        .unwrap()
        .split_whitespace()
        .collect();
    assert_eq!(points.len(), 25);
    assert_eq!(points[0], points[24]);
    assert!(svg.contains(&style::colour("psfl").hex()));
    // The rings (5 N apart up to 20 N) and the 12 spokes are labelled.
    let texts: Vec<&str> = elements.iter().map(|e| e.text.as_str()).collect();
    for ring in ["5", "10", "15", "20"] {
        assert!(texts.contains(&ring), "ring {ring} in {texts:?}");
    }
    for spoke in ["0°", "90°", "180°", "330°"] {
        assert!(texts.contains(&spoke), "spoke {spoke} in {texts:?}");
    }
    assert!(!texts.contains(&"360°"), "360 is 0 on a full circle");
    assert!(texts.iter().any(|t| t.contains("limit [N]")));
    let legend: Vec<&str> = of_class(&elements, "legend")
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    assert_eq!(legend, ["psfl", "joint-space+tv"]);
}

#[test]
fn a_half_circle_draws_open_lines_and_only_its_spokes() {
    let angles: Vec<f64> = (0..=24).map(|k| -90.0 + 7.5 * f64::from(k)).collect();
    let radii: Vec<f64> = angles.iter().map(|a| 10.0 + a / 30.0).collect();
    let fig = Polar::new("vertical", Axis::new("limit", "N"), "elevation")
        .sector(-90.0, 90.0)
        .series(Series::new("psfl", angles, radii));
    let svg = fig.to_svg().unwrap();
    let elements = parse(&svg);
    assert_eq!(of_class(&elements, "series").len(), 1);
    let line = svg
        .lines()
        .find(|l| l.contains("data-name=\"psfl\""))
        .unwrap();
    let points = line.split("points=\"").nth(1).unwrap();
    let n = points.split('"').next().unwrap().split_whitespace().count();
    assert_eq!(n, 25, "open: no point added");
    let texts: Vec<&str> = elements.iter().map(|e| e.text.as_str()).collect();
    assert!(texts.contains(&"-90°") && texts.contains(&"90°"));
    assert!(!texts.contains(&"180°"));
    assert_eq!(svg, fig.to_svg().unwrap(), "deterministic");
}

#[test]
fn what_a_polar_figure_cannot_show_is_an_error_naming_it() {
    let bad = circle().series(Series::new("neg", vec![0.0, 10.0], vec![1.0, -1.0]));
    let e = bad.to_svg().unwrap_err();
    assert!(e.to_string().contains("neg"), "{e}");
    let nan = circle().series(Series::new("nan", vec![0.0], vec![f64::NAN]));
    assert!(matches!(
        nan.to_svg().unwrap_err(),
        PlotError::NotFinite { series, .. } if series == "nan"
    ));
    let sector = circle().sector(90.0, -90.0);
    assert!(sector.to_svg().unwrap_err().to_string().contains("sector"));
    let empty = Polar::new("e", Axis::new("limit", "N"), "azimuth");
    assert!(
        empty
            .to_svg()
            .unwrap_err()
            .to_string()
            .contains("no series")
    );
    let unitless = Polar::new("u", Axis::new("limit", ""), "azimuth").series(Series::new(
        "a",
        vec![0.0],
        vec![1.0],
    ));
    assert!(unitless.to_svg().unwrap_err().to_string().contains("unit"));
}
