//! The SVG documents aphri-plot writes, as the tests read them: parsed as
//! XML (an error fails the test) into their elements, with no NaN or
//! infinity anywhere.
//!
//! ```
//! use aphri_testkit::svg;
//!
//! let doc = r#"<svg width="10"><text class="legend" x="1" y="2">a b</text></svg>"#;
//! let el = svg::parse(doc);
//! assert_eq!(el[0].name, "svg");
//! assert_eq!(svg::of_class(&el, "legend")[0].text, "a b");
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use quick_xml::Reader;
use quick_xml::events::Event;

/// One element of a document: its tag, attributes and text (the trimmed
/// pieces of text that follow its start tag, joined).
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Element {
    /// The tag, e.g. `polyline`.
    pub name: String,
    /// Every attribute, its value unescaped.
    pub attributes: BTreeMap<String, String>,
    /// The text.
    pub text: String,
}

impl Element {
    /// The value of the attribute `key`.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attributes.get(key).map(String::as_str)
    }

    /// The `class` attribute.
    pub fn class(&self) -> Option<&str> {
        self.attr("class")
    }

    /// The `data-name` attribute (a series', a limit's, a phase's name).
    pub fn data_name(&self) -> Option<&str> {
        self.attr("data-name")
    }

    /// Whether the element's `class` is `class`.
    pub fn is(&self, class: &str) -> bool {
        self.class() == Some(class)
    }
}

/// Fails when a token of `s` reads as a number that is not finite (`NaN`,
/// `inf`, `infinity`, in any case).
fn assert_finite(s: &str, what: &str) {
    for token in s.split(|c: char| c.is_whitespace() || ",()\"=;:".contains(c)) {
        if let Ok(v) = token.parse::<f64>() {
            assert!(v.is_finite(), "{what}: `{token}` in {s:?}");
        }
    }
}

/// Parses `svg` as XML (any error fails the test) into its elements, in
/// document order; fails when the document holds `NaN` or `inf`, when an
/// attribute value or a text reads as a non-finite number, or when the
/// root is not `svg`.
pub fn parse(svg: &str) -> Vec<Element> {
    elements(svg, "the document")
}

/// Reads the SVG file at `path` and parses it as [`parse`] does; a failure
/// names the file.
pub fn read(path: &Path) -> Vec<Element> {
    let svg = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    elements(&svg, &path.display().to_string())
}

/// [`parse`], its failures naming `doc`.
fn elements(svg: &str, doc: &str) -> Vec<Element> {
    assert!(
        !svg.contains("NaN") && !svg.contains("inf"),
        "{doc}: a non-finite number"
    );
    let mut reader = Reader::from_str(svg);
    let mut elements: Vec<Element> = Vec::new();
    loop {
        match reader.read_event().unwrap_or_else(|e| panic!("{doc}: {e}")) {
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
                for (k, v) in &attributes {
                    assert_finite(v, &format!("{doc}: <{name} {k}>"));
                }
                elements.push(Element {
                    name,
                    attributes,
                    text: String::new(),
                });
            }
            Event::Text(t) => {
                let text = t.decode().unwrap().into_owned();
                assert_finite(&text, &format!("{doc}: text"));
                if let Some(last) = elements.last_mut() {
                    last.text.push_str(text.trim());
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(
        elements.first().map(|e| e.name.as_str()),
        Some("svg"),
        "{doc}: the root element"
    );
    elements
}

/// The elements whose `class` is `class`, in document order.
pub fn of_class<'a>(elements: &'a [Element], class: &str) -> Vec<&'a Element> {
    elements.iter().filter(|e| e.is(class)).collect()
}
