//! The elements of an SVG document, parsed as XML: what the polar and heat
//! map tests check (tag, class, data-name, text), with no NaN or infinity
//! anywhere.
#![allow(dead_code, clippy::unwrap_used)]

use quick_xml::Reader;
use quick_xml::events::Event;

/// One element: its tag, `class`, `data-name` and text.
#[derive(Debug, Default, Clone)]
pub struct Element {
    pub tag: String,
    pub class: Option<String>,
    pub name: Option<String>,
    pub fill: Option<String>,
    pub text: String,
}

/// Parses `svg` (an error fails the test) and checks that no number in it
/// is NaN or infinite.
pub fn parse(svg: &str) -> Vec<Element> {
    assert!(!svg.contains("NaN"), "NaN in the document");
    let mut reader = Reader::from_str(svg);
    let mut out: Vec<Element> = Vec::new();
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) | Event::Empty(e) => {
                let get = |key: &str| {
                    e.try_get_attribute(key)
                        .unwrap()
                        .map(|a| a.unescape_value().unwrap().into_owned())
                };
                for a in e.attributes() {
                    let v = a.unwrap().unescape_value().unwrap().into_owned();
                    finite(&v);
                }
                out.push(Element {
                    tag: String::from_utf8(e.name().as_ref().to_vec()).unwrap(),
                    class: get("class"),
                    name: get("data-name"),
                    fill: get("fill"),
                    text: String::new(),
                });
            }
            Event::Text(t) => {
                let text = t.decode().unwrap().into_owned();
                finite(&text);
                if let Some(last) = out.last_mut() {
                    last.text.push_str(text.trim());
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(out.first().map(|e| e.tag.as_str()), Some("svg"));
    out
}

fn finite(s: &str) {
    for token in s.split(|c: char| c.is_whitespace() || ",()\"=;:".contains(c)) {
        if let Ok(v) = token.parse::<f64>() {
            assert!(v.is_finite(), "`{token}` in {s:?}");
        }
    }
}

/// The elements of `class`.
pub fn of_class<'a>(elements: &'a [Element], class: &str) -> Vec<&'a Element> {
    elements
        .iter()
        .filter(|e| e.class.as_deref() == Some(class))
        .collect()
}
