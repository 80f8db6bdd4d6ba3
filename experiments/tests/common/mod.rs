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

/// A CSV as its header and rows of fields (no quoting: the studies write none).
pub fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or_else(|| panic!("{}: empty", path.display()))
        .split(',')
        .map(str::to_owned)
        .collect::<Vec<_>>();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "{} row {}", path.display(), i + 2);
    }
    (header, rows)
}
