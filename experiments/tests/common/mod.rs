//! What every study's test checks of a figure: the SVG parses as XML, has
//! no NaN or infinity in it, and draws the named series expected.
#![allow(dead_code, clippy::unwrap_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use quick_xml::events::Event;

/// A fresh, empty folder under the test binary's temporary directory.
pub fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The elements of an SVG file as (tag, class, data-name), parsed as XML
/// (a parse error fails the test); asserts no NaN or infinity in its text.
pub fn svg_elements(path: &Path) -> Vec<(String, Option<String>, Option<String>)> {
    svg_attributes(path)
        .into_iter()
        .map(|(tag, a)| (tag, a.get("class").cloned(), a.get("data-name").cloned()))
        .collect()
}

/// The elements of an SVG file as (tag, every attribute, and its text
/// under the key `#text`), parsed as [`svg_elements`] does.
pub fn svg_attributes(path: &Path) -> Vec<(String, BTreeMap<String, String>)> {
    let svg = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        !svg.contains("NaN") && !svg.contains("inf"),
        "{}: a non-finite coordinate",
        path.display()
    );
    let mut reader = quick_xml::Reader::from_str(&svg);
    let mut out = Vec::new();
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) | Event::Empty(e) => {
                let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                let attributes: BTreeMap<String, String> = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        let key = String::from_utf8(a.key.as_ref().to_vec()).unwrap();
                        (key, a.unescape_value().unwrap().into_owned())
                    })
                    .collect();
                out.push((name, attributes));
            }
            Event::Text(t) => {
                if let Some((_, a)) = out.last_mut() {
                    let text = t.decode().unwrap().trim().to_owned();
                    if !text.is_empty() {
                        a.insert("#text".to_owned(), text);
                    }
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

/// The names of the series (`class="series"`) an SVG draws.
pub fn series_names(path: &Path) -> BTreeSet<String> {
    svg_elements(path)
        .into_iter()
        .filter(|(_, class, _)| class.as_deref() == Some("series"))
        .filter_map(|(_, _, name)| name)
        .collect()
}

/// Asserts that the SVG at `path` parses, is finite and draws exactly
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
