//! What every study's test checks of a figure: the SVG parses as XML, has
//! no NaN or infinity in it, and draws the named series expected.
#![allow(dead_code, clippy::unwrap_used)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use aphri_testkit::svg;

/// A fresh, empty folder under the test binary's temporary directory.
pub fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The names of the series (`class="series"`) an SVG draws.
pub fn series_names(path: &Path) -> BTreeSet<String> {
    svg::of_class(&svg::read(path), "series")
        .into_iter()
        .filter_map(|e| e.data_name().map(str::to_owned))
        .collect()
}

/// Asserts that the SVG at `path` parses, is finite ([`svg::read`]) and draws exactly
/// `expected` distinct series.
pub fn assert_figure(path: &Path, expected: usize) {
    let names = series_names(path);
    assert_eq!(
        names.len(),
        expected,
        "{}: series {names:?}",
        path.display()
    );
}

/// A CSV as its header and rows of fields, read by the project's reader
/// (quoted fields unquoted; every row as wide as the header).
pub fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let t = aphri_testkit::csv::Table::read(path);
    (t.header, t.rows)
}
