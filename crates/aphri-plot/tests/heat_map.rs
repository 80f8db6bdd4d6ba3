//! The heat map as a file: it parses, draws one cell per (row, column)
//! named by both, coloured from the scale's low end to its high end, writes
//! every value, marks a missing one, and refuses a row of the wrong length
//! or a NaN.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_plot::{Axis, Figure, HeatMap, PlotError};
use aphri_testkit::svg::{of_class, parse};

fn map() -> HeatMap {
    HeatMap::new(
        "stability limit by weighting and formulation",
        "weighting",
        "formulation",
        Axis::new("stability limit", "N"),
    )
    .columns(vec![
        "joint-space".into(),
        "task-space".into(),
        "prioritized".into(),
    ])
    .row("identity", vec![Some(6.3), Some(6.3), Some(6.5)])
    .row("base-heavy", vec![Some(7.5), None, Some(9.0)])
}

#[test]
fn every_cell_is_drawn_named_and_written() {
    let fig = map();
    let svg = fig.to_svg().unwrap();
    let elements = parse(&svg);
    let cells = of_class(&elements, "cell");
    let names: Vec<&str> = cells.iter().map(|e| e.data_name().unwrap()).collect();
    assert_eq!(
        names,
        [
            "identity / joint-space",
            "identity / task-space",
            "identity / prioritized",
            "base-heavy / joint-space",
            "base-heavy / task-space",
            "base-heavy / prioritized",
        ]
    );
    // The smallest value has the scale's first colour, the largest its last,
    // the missing one grey.
    assert_eq!(cells[0].attr("fill"), Some("#440154"));
    assert_eq!(cells[5].attr("fill"), Some("#FDE725"));
    assert_eq!(cells[4].attr("fill"), Some("#C8C8C8"));
    let texts: Vec<&str> = elements.iter().map(|e| e.text.as_str()).collect();
    for t in [
        "6.3",
        "7.5",
        "9",
        "-",
        "identity",
        "prioritized",
        "stability limit [N]",
        "no value",
    ] {
        assert!(texts.contains(&t), "{t} in {texts:?}");
    }
    assert_eq!(svg, fig.to_svg().unwrap(), "deterministic");
}

#[test]
fn a_bad_row_is_an_error_naming_it() {
    let short = map().row("arm-heavy", vec![Some(1.0)]);
    assert!(matches!(
        short.to_svg().unwrap_err(),
        PlotError::LengthMismatch { series, .. } if series == "arm-heavy"
    ));
    let nan = map().row("inertia", vec![Some(1.0), Some(f64::NAN), None]);
    assert!(matches!(
        nan.to_svg().unwrap_err(),
        PlotError::NotFinite { series, index: 1, .. } if series == "inertia"
    ));
    let empty = HeatMap::new("e", "r", "c", Axis::new("v", "N"));
    assert!(empty.to_svg().is_err());
}
