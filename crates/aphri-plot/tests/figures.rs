//! The figures as files: every SVG parses as XML, draws exactly one line
//! per series (elements tagged `class="series"`), has no NaN or infinity
//! anywhere; a series with a NaN or unequal lengths is an error naming it;
//! a scheme has the same colour in two different figures.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;

use aphri_plot::{
    Axis, EePath, Figure, Panel, PathView, Phase, PlotError, Region, Series, TimeSeries, style,
};
use aphri_testkit::svg::{Element, parse};

/// Writes `fig` into a file of its own, reads it back and parses it.
fn write_and_parse(fig: &impl Figure, name: &str) -> Vec<Element> {
    let dir = std::env::temp_dir().join(format!("aphri-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path: PathBuf = dir.join(format!("{name}.svg"));
    fig.write(&path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert_eq!(svg, fig.to_svg().unwrap(), "the file is the string");
    parse(&svg)
}

/// Names of the series lines, in order.
fn series_names(elements: &[Element]) -> Vec<&str> {
    elements
        .iter()
        .filter(|e| e.is("series"))
        .map(|e| {
            assert_eq!(e.name, "polyline", "a series is one polyline");
            e.attr("data-name").unwrap()
        })
        .collect()
}

/// Texts of the legend.
fn legend_texts(elements: &[Element]) -> Vec<&str> {
    elements
        .iter()
        .filter(|e| e.is("legend") && e.name == "text")
        .map(|e| e.text.as_str())
        .collect()
}

/// The stroke of the series `name`'s line.
fn stroke_of<'a>(elements: &'a [Element], name: &str) -> &'a str {
    elements
        .iter()
        .find(|e| e.is("series") && e.attr("data-name") == Some(name))
        .and_then(|e| e.attr("stroke"))
        .unwrap_or_else(|| panic!("no series `{name}`"))
}

fn ramp(n: usize, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let y = t.iter().map(|&t| f(t)).collect();
    (t, y)
}

fn series(name: &str, n: usize, f: impl Fn(f64) -> f64) -> Series {
    let (t, y) = ramp(n, f);
    Series::new(name, t, y)
}

/// Three stacked panels (3, 2 and 1 series), limits, two phases.
fn stacked() -> TimeSeries {
    TimeSeries::new("EE position")
        .panel(
            Panel::new(Axis::new("x", "m"))
                .series(series("desired", 3000, |t| t.sin()))
                .series(series("reference", 3000, |t| 0.9 * t.sin()))
                .series(series("actual", 3000, |t| 0.8 * t.sin())),
        )
        .panel(
            Panel::new(Axis::new("thrust", "N"))
                .series(series("rotor 1", 3000, |t| 5.0 + t))
                .series(series("rotor 2", 3000, |t| 5.0 - t))
                .limit("thrust min", 0.5)
                .limit("thrust max", 9.0),
        )
        .panel(Panel::new(Axis::new("pitch", "deg")).series(series("pitch", 3000, |t| 3.0 * t)))
        .phase(Phase::new("navigation", 0.0, 1.0))
        .phase(Phase::new("interaction", 2.0, f64::INFINITY))
}

#[test]
fn a_stacked_time_series_draws_every_series_limit_and_phase() {
    let el = write_and_parse(&stacked(), "stacked");
    assert_eq!(
        series_names(&el),
        [
            "actual",
            "desired",
            "reference",
            "rotor 1",
            "rotor 2",
            "pitch"
        ]
    );
    // Two dashed limit lines, each many dash segments, in their colour.
    let limits: Vec<&Element> = el.iter().filter(|e| e.is("limit")).collect();
    assert!(
        limits
            .iter()
            .any(|e| e.attr("data-name") == Some("thrust min"))
    );
    assert!(
        limits
            .iter()
            .any(|e| e.attr("data-name") == Some("thrust max"))
    );
    assert!(limits.len() > 10, "dashed: {} segments", limits.len());
    assert!(
        limits
            .iter()
            .all(|e| e.attr("stroke") == Some(style::LIMIT_COLOUR.hex().as_str()))
    );
    // Each phase shaded in each of the 3 panels, named in the top one; the
    // infinite end clipped to the figure.
    for phase in ["navigation", "interaction"] {
        let rects = el
            .iter()
            .filter(|e| e.is("phase") && e.name == "rect" && e.attr("data-name") == Some(phase))
            .count();
        assert_eq!(rects, 3, "{phase}");
        let named = el
            .iter()
            .filter(|e| e.is("phase") && e.name == "text" && e.text == phase)
            .count();
        assert_eq!(named, 1, "{phase}");
    }
    // Phases behind the series: in each panel, its shading before its lines.
    let order: String = el
        .iter()
        .filter_map(|e| match (e.attr("class"), e.name.as_str()) {
            (Some("phase"), "rect") => Some('p'),
            (Some("series"), _) => Some('s'),
            _ => None,
        })
        .collect();
    assert_eq!(order, "ppsssppsspps");
    // The legends: every series and limit, once.
    let mut legend = legend_texts(&el);
    legend.sort_unstable();
    let mut expected = vec![
        "desired",
        "reference",
        "actual",
        "rotor 1",
        "rotor 2",
        "thrust min",
        "thrust max",
        "pitch",
    ];
    expected.sort_unstable();
    assert_eq!(legend, expected);
    // The title and the axis labels with their units.
    let texts: Vec<&str> = el
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    for label in [
        "EE position",
        "time [s]",
        "x [m]",
        "thrust [N]",
        "pitch [deg]",
    ] {
        assert!(texts.contains(&label), "{label} in {texts:?}");
    }
    // A name outside the fixed palette keeps a colour of its own in its figure.
    assert_ne!(stroke_of(&el, "rotor 1"), stroke_of(&el, "rotor 2"));
}

#[test]
fn long_series_are_thinned_deterministically() {
    let fig = TimeSeries::new("long").panel(Panel::new(Axis::new("y", "1")).series(series(
        "noise",
        100_000,
        |t| (t * 977.0).sin(),
    )));
    let svg = fig.to_svg().unwrap();
    assert_eq!(svg, fig.to_svg().unwrap());
    let el = parse(&svg);
    let line = el.iter().find(|e| e.is("series")).unwrap();
    let points = line.attr("points").unwrap().split_whitespace().count();
    assert!(points <= fig.max_points + 2, "{points} points");
    assert!(svg.len() < 200_000, "{} bytes", svg.len());
}

#[test]
fn a_log_scale_panel_draws_and_refuses_what_it_cannot_show() {
    let fig = TimeSeries::new("max error").panel(
        Panel::new(Axis::new("max e'e", "1"))
            .log_y()
            .series(series("psfl", 200, |t| 1e-12 + t * t))
            .series(series("prioritized", 200, |t| 1e-9 + t))
            .limit("bound", 1e-2),
    );
    let el = write_and_parse(&fig, "log");
    assert_eq!(series_names(&el), ["psfl", "prioritized"]);

    let mut bad = fig.clone();
    bad.panels[0].series[1].y[7] = 0.0;
    assert_eq!(
        bad.to_svg().unwrap_err(),
        PlotError::NotPositive {
            series: "prioritized".into(),
            index: 7,
            value: 0.0
        }
    );
}

#[test]
fn a_nan_or_an_infinity_is_an_error_naming_the_series_and_the_index() {
    let mut fig = stacked();
    fig.panels[2].series[0].y[5] = f64::NAN;
    let err = fig.to_svg().unwrap_err();
    match &err {
        PlotError::NotFinite {
            series,
            axis,
            index,
            value,
        } => {
            assert_eq!((series.as_str(), *axis, *index), ("pitch", "y", 5));
            assert!(value.is_nan());
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        err.to_string(),
        "series `pitch`: y[5] is NaN, not a finite number"
    );

    let mut fig = stacked();
    fig.panels[1].series[1].x[42] = f64::INFINITY;
    assert!(matches!(
        fig.to_svg().unwrap_err(),
        PlotError::NotFinite { ref series, axis: "x", index: 42, .. } if series == "rotor 2"
    ));

    let mut path = EePath::new("actual", vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0, 1.0]);
    path.z[1] = f64::NEG_INFINITY;
    let err = PathView::new("path").path(path).to_svg().unwrap_err();
    assert!(
        matches!(err, PlotError::NotFinite { ref series, axis: "z", index: 1, .. } if series == "actual")
    );
}

#[test]
fn unequal_lengths_and_an_empty_series_are_errors_naming_them() {
    let mut fig = stacked();
    fig.panels[0].series[1].y.pop();
    let err = fig.to_svg().unwrap_err();
    assert_eq!(
        err,
        PlotError::LengthMismatch {
            series: "reference".into(),
            lengths: "x has 3000 points, y has 2999 points".into()
        }
    );
    assert_eq!(
        err.to_string(),
        "series `reference`: x has 3000 points, y has 2999 points"
    );

    let path = EePath::new("desired", vec![0.0; 4], vec![0.0; 4], vec![0.0; 3]);
    let err = PathView::new("path").path(path).to_svg().unwrap_err();
    assert!(
        matches!(err, PlotError::LengthMismatch { ref series, ref lengths }
        if series == "desired" && lengths.contains("z has 3 points"))
    );

    let fig = TimeSeries::new("empty").panel(Panel::new(Axis::time()).series(Series::new(
        "nothing",
        vec![],
        vec![],
    )));
    assert_eq!(
        fig.to_svg().unwrap_err(),
        PlotError::Empty {
            series: "nothing".into()
        }
    );
}

#[test]
fn a_figure_needs_a_title_units_series_and_ordered_phases() {
    let what = |fig: TimeSeries| match fig.to_svg().unwrap_err() {
        PlotError::Invalid { what, .. } => what,
        other => panic!("{other:?}"),
    };
    let mut fig = stacked();
    fig.title = " ".into();
    assert!(what(fig).contains("no title"));
    let mut fig = stacked();
    fig.panels[1].y.unit = String::new();
    assert!(what(fig).contains("`thrust` has no unit"));
    let mut fig = stacked();
    fig.time.unit = String::new();
    assert!(what(fig).contains("no unit"));
    assert!(what(TimeSeries::new("t")).contains("no panel"));
    assert!(
        what(TimeSeries::new("t").panel(Panel::new(Axis::new("y", "m")))).contains("has no series")
    );
    assert!(what(stacked().phase(Phase::new("late", 3.0, 2.0))).contains("phase `late`"));
    let mut fig = stacked();
    fig.panels[1].limits[0].value = f64::NAN;
    assert!(what(fig).contains("limit `thrust min`"));
}

fn circle_path(name: &str, r: f64) -> EePath {
    let n = 500;
    let phi: Vec<f64> = (0..n)
        .map(|k| std::f64::consts::TAU * k as f64 / n as f64)
        .collect();
    EePath::new(
        name,
        phi.iter().map(|p| 1.0 + r * p.cos()).collect(),
        phi.iter().map(|p| r * p.sin()).collect(),
        phi.iter().map(|p| 1.2 + 0.1 * p.sin()).collect(),
    )
}

#[test]
fn a_path_view_draws_both_views_with_the_region() {
    for (file, region) in [
        (
            "sphere",
            Region::Sphere {
                centre: [1.0, 0.0, 1.2],
                radius: 0.3,
            },
        ),
        (
            "cylinder",
            Region::Cylinder {
                centre: [1.0, 0.0, 1.2],
                radius: 0.3,
                height: 0.4,
            },
        ),
    ] {
        let fig = PathView::new("EE path")
            .path(circle_path("desired", 0.2))
            .path(circle_path("reference", 0.19))
            .path(circle_path("actual", 0.18))
            .region(region);
        let el = write_and_parse(&fig, file);
        // Top view, then side view: three lines each.
        assert_eq!(
            series_names(&el),
            [
                "desired",
                "reference",
                "actual",
                "desired",
                "reference",
                "actual"
            ],
            "{file}"
        );
        assert!(
            el.iter().filter(|e| e.is("region")).count() > 10,
            "{file}: dashed outline"
        );
        let texts: Vec<&str> = el
            .iter()
            .filter(|e| e.name == "text")
            .map(|e| e.text.as_str())
            .collect();
        for label in [
            "EE path",
            "top view",
            "side view",
            "x [m]",
            "y [m]",
            "z [m]",
        ] {
            assert!(texts.contains(&label), "{file}: {label} in {texts:?}");
        }
        assert_eq!(
            legend_texts(&el)
                .iter()
                .filter(|t| **t == "interaction region")
                .count(),
            2,
            "{file}"
        );
    }
    let bad = PathView::new("bad")
        .path(circle_path("actual", 0.1))
        .region(Region::Sphere {
            centre: [0.0, 0.0, f64::NAN],
            radius: 0.3,
        });
    assert!(
        matches!(bad.to_svg().unwrap_err(), PlotError::Invalid { ref what, .. } if what.contains("region"))
    );
}

#[test]
fn a_scheme_has_the_same_colour_in_two_different_figures() {
    let errors = TimeSeries::new("pose error").panel(
        Panel::new(Axis::new("e'e", "1"))
            .series(series("joint-space", 100, |t| t))
            .series(series("psfl", 100, |t| 2.0 * t))
            .series(series("some new scheme", 100, |t| 3.0 * t)),
    );
    let paths = PathView::new("paths")
        .path(circle_path("psfl", 0.2))
        .path(circle_path("task-space", 0.1))
        .path(circle_path("joint-space", 0.3));
    let a = parse(&errors.to_svg().unwrap());
    let b = parse(&paths.to_svg().unwrap());
    for scheme in ["psfl", "joint-space"] {
        assert_eq!(stroke_of(&a, scheme), stroke_of(&b, scheme), "{scheme}");
        assert_eq!(
            stroke_of(&a, scheme),
            style::colour(scheme).hex(),
            "{scheme}"
        );
    }
    // The schemes are told apart, and a name outside the palette's fixed
    // entries gets its hashed colour when it is free.
    assert_ne!(stroke_of(&a, "psfl"), stroke_of(&a, "joint-space"));
    assert_eq!(
        style::assign(&["some new scheme"]),
        [style::colour("some new scheme")]
    );
}

/// The `(x, y, width, height)` of a `rect` element.
fn rect(e: &Element) -> (f64, f64, f64, f64) {
    let v = |k: &str| e.attr(k).unwrap().parse::<f64>().unwrap();
    (v("x"), v("y"), v("width"), v("height"))
}

/// The `(x, y)` of a `text` element.
fn at(e: &Element) -> (f64, f64) {
    let v = |k: &str| e.attr(k).unwrap().parse::<f64>().unwrap();
    (v("x"), v("y"))
}

/// The points of a `polyline` element.
fn points(e: &Element) -> Vec<(f64, f64)> {
    e.attr("points")
        .unwrap()
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

#[test]
fn each_phase_has_a_tint_of_its_own_and_its_name_above_the_curves() {
    // `hover` and `guide` hash to one colour; in one figure they differ.
    assert_eq!(style::colour("hover"), style::colour("guide"));
    let fig = TimeSeries::new("phases")
        .panel(Panel::new(Axis::new("x", "m")).series(series("actual", 3000, |t| t)))
        .panel(Panel::new(Axis::new("y", "m")).series(series("actual", 3000, |t| -t)))
        .phase(Phase::new("hover", 0.0, 1.0))
        .phase(Phase::new("guide", 1.0, 2.0))
        .phase(Phase::new("hover", 2.0, 2.5));
    let el = write_and_parse(&fig, "phases");
    let fill = |name: &str| -> Vec<&str> {
        el.iter()
            .filter(|e| e.is("phase") && e.name == "rect" && e.attr("data-name") == Some(name))
            .map(|e| e.attr("fill").unwrap())
            .collect()
    };
    let (hover, guide) = (fill("hover"), fill("guide"));
    assert_eq!((hover.len(), guide.len()), (4, 2));
    assert!(hover.iter().all(|f| *f == hover[0]), "{hover:?}");
    assert_ne!(hover[0], guide[0]);
    // The names lie above the top panel's plot (its shading's top), where
    // no curve is drawn.
    let top = el
        .iter()
        .filter(|e| e.is("phase") && e.name == "rect")
        .map(|e| rect(e).1)
        .fold(f64::INFINITY, f64::min);
    let names: Vec<&Element> = el
        .iter()
        .filter(|e| e.is("phase") && e.name == "text")
        .collect();
    assert_eq!(names.len(), 3);
    for n in names {
        assert!(
            at(n).1 < top,
            "{} at {:?}, the plot from {top}",
            n.text,
            at(n)
        );
    }
    let highest = el
        .iter()
        .filter(|e| e.is("series"))
        .flat_map(points)
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    assert!(
        highest >= top,
        "a curve at {highest}, above the plot at {top}"
    );
}

#[test]
fn the_targets_are_dashed_above_the_actual_line() {
    let el = write_and_parse(&stacked(), "dashed");
    let dash = |name: &str| {
        el.iter()
            .filter(|e| e.attr("data-name") == Some(name) && e.name == "polyline")
            .map(|e| e.attr("stroke-dasharray"))
            .collect::<Vec<_>>()
    };
    for (name, d) in style::DASHED {
        assert_eq!(
            dash(name),
            [Some(format!("{} {}", d.0, d.1).as_str())],
            "{name}"
        );
    }
    assert_eq!(dash("actual"), [None]);
    // The legend's samples are dashed as the lines are.
    let samples: Vec<Option<&str>> = el
        .iter()
        .filter(|e| e.is("legend") && e.name == "polyline")
        .take(3)
        .map(|e| e.attr("stroke-dasharray"))
        .collect();
    assert_eq!(samples, [Some("10 6"), Some("4 4"), None]);
}

#[test]
fn round_off_is_drawn_flat_in_the_minimum_span() {
    // 6e-15 m of round-off about zero, against a real 1 mm motion.
    let flat = |min_span: Option<f64>| {
        let mut panel = Panel::new(Axis::new("y", "m"))
            .series(series("actual", 1000, |t| 6e-15 * (40.0 * t).sin()));
        if let Some(s) = min_span {
            panel = panel.min_span(s);
        }
        parse(&TimeSeries::new("flat").panel(panel).to_svg().unwrap())
    };
    for (min_span, span) in [(None, aphri_plot::MIN_SPAN), (Some(1e-3), 1e-3)] {
        let el = flat(min_span);
        // The y tick labels read a range at least `span` wide.
        let ticks: Vec<f64> = el
            .iter()
            .filter(|e| e.name == "text" && e.attr("class").is_none())
            .filter(|e| e.attr("text-anchor") == Some("end"))
            .filter_map(|e| e.text.parse::<f64>().ok())
            .collect();
        let range = ticks.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b))
            - ticks.iter().fold(f64::INFINITY, |a, b| a.min(*b));
        assert!(range >= 0.5 * span, "ticks {ticks:?} for a span of {span}");
        // The line is flat: its pixels' rows differ by less than one.
        let line = el.iter().find(|e| e.is("series")).unwrap();
        let ys: Vec<f64> = points(line).iter().map(|p| p.1).collect();
        let (lo, hi) = ys
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(*y), b.max(*y))
            });
        assert!(hi - lo <= 1.0, "drawn over {} px", hi - lo);
    }
    let bad = TimeSeries::new("bad").panel(
        Panel::new(Axis::new("y", "m"))
            .min_span(f64::NAN)
            .series(series("a", 10, |t| t)),
    );
    assert!(
        bad.to_svg()
            .unwrap_err()
            .to_string()
            .contains("minimum span")
    );
}

#[test]
fn a_series_of_one_point_is_a_dot() {
    let fig = TimeSeries::new("one point").panel(
        Panel::new(Axis::new("e", "1"))
            .series(Series::new("psfl", vec![5.0], vec![1e-3]))
            .series(series("joint-space", 10, |t| t)),
    );
    let el = write_and_parse(&fig, "dot");
    let dot: Vec<&Element> = el
        .iter()
        .filter(|e| e.is("series") && e.attr("data-name") == Some("psfl"))
        .collect();
    assert_eq!(dot.len(), 1);
    assert_eq!(dot[0].name, "circle");
    assert_eq!(
        dot[0].attr("fill"),
        Some(style::colour("psfl").hex().as_str())
    );
    // Over a given abscissa's range, its ends ticked; a reversed range is
    // an error.
    let mut ranged = fig.clone();
    ranged.x_range = Some((5.0, 12.0));
    let el = parse(&ranged.to_svg().unwrap());
    let x_ticks: Vec<&str> = el
        .iter()
        .filter(|e| e.name == "text" && e.attr("text-anchor") == Some("middle"))
        .map(|e| e.text.as_str())
        .filter(|t| t.parse::<f64>().is_ok())
        .collect();
    assert!(
        x_ticks.contains(&"5") && x_ticks.contains(&"12"),
        "{x_ticks:?}"
    );
    ranged.x_range = Some((12.0, 5.0));
    assert!(
        ranged
            .to_svg()
            .unwrap_err()
            .to_string()
            .contains("abscissa")
    );
}

#[test]
fn a_log_axis_has_ticks_over_the_whole_range() {
    let fig = TimeSeries::new("wide").panel(Panel::new(Axis::new("max e'e", "1")).log_y().series(
        Series::new(
            "psfl",
            vec![5.0, 6.0, 7.0, 8.0],
            vec![1e-30, 1e-28, 1e-3, 10.0],
        ),
    ));
    let el = write_and_parse(&fig, "log_ticks");
    let ticks: Vec<f64> = el
        .iter()
        .filter(|e| e.name == "text" && e.text.contains('e'))
        .filter_map(|e| e.text.parse::<f64>().ok())
        .collect();
    let (lo, hi) = ticks
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    assert!(ticks.len() >= 3 && ticks.len() <= 9, "{ticks:?}");
    // Within a tick step of each end: 1e-30 to 10 with a step of 5 decades.
    assert!(lo <= 1e-30 * 1e5 && hi >= 10.0 / 1e5, "{ticks:?}");
    assert_eq!(aphri_plot::log_ticks(1e-31, 1e2).len(), 7);
    let narrow = aphri_plot::log_ticks(2e-3, 8e-3);
    assert_eq!(narrow.len(), 2, "{narrow:?}");
    for (t, v) in narrow.iter().zip([2e-3, 5e-3]) {
        assert!((t - v).abs() < 1e-15, "{narrow:?}");
    }
}

#[test]
fn legends_fit_their_labels_and_the_figure() {
    let long = "weighted-joint-space+guard [clarabel]";
    let mut panel = Panel::new(Axis::new("e", "1"));
    for k in 0..15 {
        panel = panel.series(series(&format!("{long} {k}"), 100, move |t| t + k as f64));
    }
    let fig = TimeSeries::new("many").panel(panel);
    let svg = fig.to_svg().unwrap();
    let el = parse(&svg);
    let svg_el = &el[0];
    let (w, h) = (
        svg_el.attr("width").unwrap().parse::<f64>().unwrap(),
        svg_el.attr("height").unwrap().parse::<f64>().unwrap(),
    );
    let boxes: Vec<&Element> = el
        .iter()
        .filter(|e| e.is("legend") && e.name == "rect")
        .collect();
    assert_eq!(boxes.len(), 1);
    let (x, y, bw, bh) = rect(boxes[0]);
    assert!(
        x >= 0.0 && y >= 0.0 && x + bw <= w && y + bh <= h,
        "box {:?} in {w} x {h}",
        rect(boxes[0])
    );
    for t in el.iter().filter(|e| e.is("legend") && e.name == "text") {
        let (tx, ty) = at(t);
        let width = t.text.chars().count() as f64 * 0.62 * f64::from(style::LABEL_SIZE);
        assert!(tx + width <= x + bw && ty <= y + bh, "{} overflows", t.text);
    }
    // Fifteen names, ten colours: within the panel, no two alike while
    // colours last, and a panel of its own each never repeats one.
    let names: Vec<String> = (0..15).map(|k| format!("{long} {k}")).collect();
    let a: Vec<&str> = names[..5].iter().map(String::as_str).collect();
    let b: Vec<&str> = names[5..10].iter().map(String::as_str).collect();
    let c: Vec<&str> = names[10..].iter().map(String::as_str).collect();
    for panel in style::assign_panels(&[&a, &b, &c]) {
        for (i, x) in panel.iter().enumerate() {
            assert!(!panel[..i].contains(x), "{panel:?}");
        }
    }
}
