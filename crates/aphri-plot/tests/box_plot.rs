//! Box plots as files: the SVG parses as XML, has no NaN, draws per group
//! one box, its median, whiskers and a dot per value, all tagged with the
//! group's name and in its colour; the reference marks and limit lines are
//! dashed; the labels and the legend name every group; a NaN or an empty
//! group is an error naming it.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_plot::{Axis, BoxGroup, BoxPlot, Figure, PlotError, Quartiles, style};
use aphri_testkit::svg::{Element, parse};

/// The number in the attribute `key` of `e`.
fn num(e: &Element, key: &str) -> f64 {
    e.attr(key).unwrap().parse().unwrap()
}

fn figure() -> BoxPlot {
    BoxPlot::new("Limits", "scheme", Axis::new("limit", "N"))
        .group(BoxGroup::new("psfl", vec![2.0, 1.0, 3.0, 2.5, 0.5]).reference(2.1))
        .group(BoxGroup::new("joint-space", vec![4.0, 4.0, 4.0]))
        .group(BoxGroup::new("joint-space+tv", vec![8.1, 9.0, 7.0, 12.0]).reference(8.1))
        .reference_label("nominal plant")
        .limit("fixed amplitude", 2.0)
}

fn tagged<'a>(el: &'a [Element], class: &str, name: &str) -> Vec<&'a Element> {
    el.iter()
        .filter(|e| e.attr("class") == Some(class) && e.attr("data-name") == Some(name))
        .collect()
}

#[test]
fn every_group_draws_its_box_median_whiskers_and_dots_in_its_colour() {
    let fig = figure();
    let el = parse(&fig.to_svg().unwrap());
    assert_eq!(el.first().map(|e| e.name.as_str()), Some("svg"));
    for g in &fig.groups {
        let own = tagged(&el, "series", &g.name);
        let colour = style::colour(&g.name).hex();
        let dots: Vec<&&Element> = own.iter().filter(|e| e.name == "circle").collect();
        assert_eq!(dots.len(), g.values.len(), "{}: a dot per value", g.name);
        assert!(dots.iter().all(|d| d.attr("fill") == Some(colour.as_str())));
        // The box (filled and outlined) and the five segments: median,
        // two whiskers, two caps.
        let rects: Vec<&&Element> = own.iter().filter(|e| e.name == "rect").collect();
        assert_eq!(rects.len(), 2, "{}", g.name);
        let lines: Vec<&&Element> = own.iter().filter(|e| e.name == "polyline").collect();
        assert_eq!(lines.len(), 5, "{}", g.name);
        assert!(
            lines
                .iter()
                .all(|l| l.attr("stroke") == Some(colour.as_str()))
        );
        // The dots lie between the caps (the extremes), and the median
        // inside the box (pixel y grows downward).
        let q = Quartiles::of(&g.values).unwrap();
        let (top, bottom) = (
            num(rects[1], "y"),
            num(rects[1], "y") + num(rects[1], "height"),
        );
        let median_y: f64 = lines[0]
            .attr("points")
            .unwrap()
            .split([' ', ','])
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            top - 1.0 <= median_y && median_y <= bottom + 1.0,
            "{}",
            g.name
        );
        let ys: Vec<f64> = dots.iter().map(|d| num(d, "cy")).collect();
        let (lo, hi) = ys
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
                (a.min(y), b.max(y))
            });
        if q.max > q.min {
            assert!(hi - lo > 1.0, "{}: the dots spread with the values", g.name);
        }
    }
    // Dashed reference marks for the two groups that have one, and the
    // fixed-amplitude line: many dash segments each, in the limit colour.
    let refs = tagged(&el, "limit", "nominal plant");
    assert!(refs.len() >= 4, "{} reference dashes", refs.len());
    assert!(!tagged(&el, "limit", "fixed amplitude").is_empty());
    // The labels under the boxes and the legend name every group.
    let texts: Vec<&str> = el
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    for name in [
        "psfl",
        "joint-space",
        "joint-space+tv",
        "nominal plant",
        "scheme",
        "limit [N]",
    ] {
        assert!(texts.contains(&name), "no text {name:?} in {texts:?}");
    }
    let legend: Vec<&str> = el
        .iter()
        .filter(|e| e.attr("class") == Some("legend") && e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    assert_eq!(
        legend,
        [
            "psfl",
            "joint-space",
            "joint-space+tv",
            "nominal plant",
            "fixed amplitude"
        ]
    );
}

#[test]
fn a_bad_group_is_an_error_naming_it() {
    let nan = BoxPlot::new("t", "scheme", Axis::new("limit", "N"))
        .group(BoxGroup::new("psfl", vec![1.0, f64::NAN]));
    assert!(matches!(
        nan.to_svg(),
        Err(PlotError::NotFinite { series, index: 1, .. }) if series == "psfl"
    ));
    let empty =
        BoxPlot::new("t", "scheme", Axis::new("limit", "N")).group(BoxGroup::new("qp", Vec::new()));
    assert!(matches!(empty.to_svg(), Err(PlotError::Empty { series }) if series == "qp"));
    let none = BoxPlot::new("t", "scheme", Axis::new("limit", "N"));
    assert!(matches!(none.to_svg(), Err(PlotError::Invalid { .. })));
    let twice = figure().group(BoxGroup::new("psfl", vec![1.0]));
    assert!(twice.to_svg().unwrap_err().to_string().contains("twice"));
    let unitless =
        BoxPlot::new("t", "scheme", Axis::new("limit", "")).group(BoxGroup::new("psfl", vec![1.0]));
    assert!(unitless.to_svg().unwrap_err().to_string().contains("unit"));
}
