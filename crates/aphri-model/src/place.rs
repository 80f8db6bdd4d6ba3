//! Where a file the user wrote is wrong, and the one message format that
//! says so: `file:line: key.path: what`, leaving out the line or the key
//! when it is not known (`file: key.path: what`, `file:line: what`).
//!
//! The manifest, the URDF, the scenario and the studies' settings all
//! render their errors with [`located`]; the TOML files find the line and
//! the dotted key path (`controller.inner.policy`, `regions[2].radius`)
//! with [`parse_toml`] and [`key_line`].

use std::ops::Range;

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};

/// `file:line: key: what`, without `:line` when `line` is `None` and
/// without `key: ` when `key` is empty.
pub fn located(file: &str, line: Option<usize>, key: &str, what: &str) -> String {
    let mut s = file.to_owned();
    if let Some(l) = line {
        s.push_str(&format!(":{l}"));
    }
    s.push_str(": ");
    if !key.is_empty() {
        s.push_str(key);
        s.push_str(": ");
    }
    s.push_str(what);
    s
}

/// 1-based line of byte `offset` of `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// What a text that begins with `<` is (`a URDF` or `XML`), `None` for any
/// other text: the answer to a URDF given where a TOML file is expected.
pub fn xml_kind(text: &str) -> Option<&'static str> {
    if !text.trim_start().starts_with('<') {
        None
    } else if text.contains("<robot") {
        Some("a URDF (XML)")
    } else {
        Some("XML")
    }
}

/// A TOML file's error without its file: the line and the key path when
/// known, and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TomlError {
    /// 1-based line.
    pub line: Option<usize>,
    /// Dotted key path, empty for a syntax error.
    pub key: String,
    /// What is wrong.
    pub what: String,
}

/// Parses `text` as a `T`. An error has the line and the key path of the
/// offending value; a missing key is named by its own path (`model`,
/// `schemes[1].solver`) at the line of its table's header (none at the top
/// level); a syntax error has the line only; XML says that it is XML, not
/// the TOML `expected` (e.g. `scenario`).
pub fn parse_toml<T: DeserializeOwned>(text: &str, expected: &str) -> Result<T, TomlError> {
    toml::from_str(text).map_err(|e| {
        if let Some(kind) = xml_kind(text) {
            return TomlError {
                line: None,
                key: String::new(),
                what: format!("this is {kind}, not a TOML {expected}"),
            };
        }
        let message = e.message().to_owned();
        let span = e.span().unwrap_or(0..0);
        let Ok(doc) = DeTable::parse(text) else {
            return TomlError {
                line: Some(line_of(text, span.start)),
                key: String::new(),
                what: message,
            };
        };
        let nodes = nodes(doc.get_ref());
        if let Some(field) = message
            .strip_prefix("missing field `")
            .and_then(|r| r.split('`').next())
        {
            // toml points at the table's header, or at nothing (0..0) for
            // the top level.
            let table = (!span.is_empty())
                .then(|| path_at(&nodes, span.start))
                .flatten();
            return TomlError {
                line: table.as_ref().map(|_| line_of(text, span.start)),
                key: match table {
                    Some(t) => format!("{t}.{field}"),
                    None => field.to_owned(),
                },
                what: "required, but missing".into(),
            };
        }
        let (key, at) = locate(&nodes, span.start, &message);
        TomlError {
            line: Some(line_of(text, at)),
            key,
            what: message,
        }
    })
}

/// The line of `key` (a key path like `initial.base_position[1]`) in a TOML
/// text, or of its closest enclosing key that the text spells out.
pub fn key_line(text: &str, key: &str) -> Option<usize> {
    let doc = DeTable::parse(text).ok()?;
    let nodes = nodes(doc.get_ref());
    let mut key = key;
    loop {
        if let Some(n) = nodes.iter().find(|n| n.path == key) {
            return Some(line_of(text, n.start()));
        }
        key = &key[..key.rfind(['.', '['])?];
    }
}

/// One key or array entry of a parsed TOML document: its key path
/// (`plant.mismatch.links[0].name`), the spans of its key (none for an array
/// entry) and of its value (for a table opened by a header, the header).
struct Node<'a, 'i> {
    path: String,
    key: Option<Range<usize>>,
    span: Range<usize>,
    value: &'a DeValue<'i>,
}

impl Node<'_, '_> {
    /// Where the node starts in the text (its key, else its value).
    fn start(&self) -> usize {
        self.key.as_ref().map_or(self.span.start, |k| k.start)
    }
}

/// Every key and array entry of a parsed TOML document, in document order.
fn nodes<'a, 'i>(doc: &'a DeTable<'i>) -> Vec<Node<'a, 'i>> {
    fn table<'a, 'i>(t: &'a DeTable<'i>, prefix: &str, out: &mut Vec<Node<'a, 'i>>) {
        for (k, v) in t.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            out.push(Node {
                path: path.clone(),
                key: Some(k.span()),
                span: v.span(),
                value: v.get_ref(),
            });
            children(v.get_ref(), &path, out);
        }
    }
    fn children<'a, 'i>(v: &'a DeValue<'i>, path: &str, out: &mut Vec<Node<'a, 'i>>) {
        match v {
            DeValue::Table(t) => table(t, path, out),
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    let path = format!("{path}[{i}]");
                    out.push(Node {
                        path: path.clone(),
                        key: None,
                        span: e.span(),
                        value: e.get_ref(),
                    });
                    children(e.get_ref(), &path, out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    table(doc, "", &mut out);
    out.sort_by_key(Node::start);
    out
}

/// The key path of the smallest key or value whose span holds `offset`.
fn path_at(nodes: &[Node], offset: usize) -> Option<String> {
    nodes
        .iter()
        .flat_map(|n| {
            n.key
                .iter()
                .chain(std::iter::once(&n.span))
                .map(move |s| (s, n))
        })
        .filter(|(s, _)| s.contains(&offset))
        .min_by_key(|(s, _)| s.len())
        .map(|(_, n)| n.path.clone())
}

/// Whether `path` is `prefix` or below it.
fn is_below(path: &str, prefix: &str) -> bool {
    prefix.is_empty()
        || path == prefix
        || path
            .strip_prefix(prefix)
            .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}

/// Whether `value` is the one serde describes as `unexpected` in an
/// "invalid type" message (`string "x"`, ``integer `5` ``, ``floating point
/// `1.5` ``, ``boolean `true` ``, `sequence`, `map`).
fn is_unexpected(unexpected: &str, value: &DeValue) -> bool {
    let quoted = |prefix: &str| {
        unexpected
            .strip_prefix(prefix)
            .and_then(|r| r.strip_prefix('`'))
            .and_then(|r| r.strip_suffix('`'))
    };
    match value {
        DeValue::String(s) => unexpected == format!("string {s:?}"),
        DeValue::Integer(i) => quoted("integer ").is_some_and(|n| {
            let digits = i.as_str().replace('_', "");
            match (n.parse::<i128>(), i128::from_str_radix(&digits, i.radix())) {
                (Ok(a), Ok(b)) => a == b,
                _ => false,
            }
        }),
        DeValue::Float(f) => quoted("floating point ").is_some_and(|n| {
            match (n.parse::<f64>(), f.as_str().replace('_', "").parse::<f64>()) {
                (Ok(a), Ok(b)) => a == b || (a.is_nan() && b.is_nan()),
                _ => false,
            }
        }),
        DeValue::Boolean(b) => quoted("boolean ").is_some_and(|v| v == b.to_string()),
        DeValue::Array(_) => unexpected == "sequence",
        DeValue::Table(_) => unexpected == "map",
        DeValue::Datetime(_) => false,
    }
}

/// A TOML error's key path and byte offset, sharpened where serde blurs it.
///
/// serde reads an internally tagged section (`[human]`, a phase's `input`)
/// or an untagged one as a whole before choosing its variant, so toml can
/// only point at the section: an unknown key or a wrong type anywhere in it
/// is reported at the section's header. The message still names the
/// unknown key (or shows the offending value), so the key is looked up
/// below the section: the first key of that name, or the only value that
/// fits the message.
fn locate(nodes: &[Node], offset: usize, message: &str) -> (String, usize) {
    let Some(path) = path_at(nodes, offset) else {
        return (String::new(), offset);
    };
    let within = || nodes.iter().filter(|n| is_below(&n.path, &path));
    let found = if let Some(field) = message
        .strip_prefix("unknown field `")
        .and_then(|r| r.split('`').next())
    {
        within().find(|n| n.path.rsplit('.').next() == Some(field) && n.key.is_some())
    } else if let Some(unexpected) = message
        .strip_prefix("invalid type: ")
        .and_then(|r| r.rsplit_once(", expected "))
        .map(|(u, _)| u)
    {
        let mut fits = within().filter(|n| n.path != path && is_unexpected(unexpected, n.value));
        match (fits.next(), fits.next()) {
            (Some(only), None) => Some(only),
            _ => None,
        }
    } else {
        None
    };
    match found {
        Some(n) => (n.path.clone(), n.start()),
        None => (path, offset),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        model: String,
        #[serde(default)]
        duration: f64,
        #[serde(default)]
        schemes: Vec<Scheme>,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Scheme {
        name: String,
        solver: String,
    }

    fn err(text: &str) -> TomlError {
        match parse_toml::<Doc>(text, "document") {
            Ok(d) => panic!("accepted: {d:?}"),
            Err(e) => e,
        }
    }

    fn at(line: Option<usize>, key: &str, what: &str) -> TomlError {
        TomlError {
            line,
            key: key.into(),
            what: what.into(),
        }
    }

    #[test]
    fn the_format_leaves_out_what_is_unknown() {
        assert_eq!(
            located("f.toml", Some(3), "a.b", "bad"),
            "f.toml:3: a.b: bad"
        );
        assert_eq!(located("f.toml", None, "a.b", "bad"), "f.toml: a.b: bad");
        assert_eq!(located("f.toml", Some(3), "", "bad"), "f.toml:3: bad");
        assert_eq!(located("f.toml", None, "", "bad"), "f.toml: bad");
    }

    #[test]
    fn a_missing_key_is_named_by_its_own_path() {
        let missing = "required, but missing";
        assert_eq!(err(""), at(None, "model", missing));
        assert_eq!(err("duration = 5.0\n"), at(None, "model", missing));
        let text =
            "model = \"m\"\n[[schemes]]\nname = \"a\"\nsolver = \"b\"\n[[schemes]]\nname = \"c\"\n";
        assert_eq!(err(text), at(Some(5), "schemes[1].solver", missing));
    }

    #[test]
    fn a_bad_value_has_its_line_and_key_a_syntax_error_its_line() {
        let e = err("\n\nduration = 5.0\nmodel = 3\n");
        assert_eq!((e.line, e.key.as_str()), (Some(4), "model"));
        let e = err("model = \"m\"\n[[schemes]]\nname = \"a\"\nsolver = \"b\"\nsovler = 1\n");
        assert_eq!((e.line, e.key.as_str()), (Some(5), "schemes[0].sovler"));
        let e = err("model = \"m\"\nduration = = 3\n");
        assert_eq!((e.line, e.key.as_str()), (Some(2), ""));
    }

    #[test]
    fn xml_is_named_as_such() {
        let urdf = "<?xml version=\"1.0\"?>\n<robot name=\"x\">\n</robot>\n";
        assert_eq!(
            err(urdf),
            at(None, "", "this is a URDF (XML), not a TOML document")
        );
        assert_eq!(
            err("<a/>"),
            at(None, "", "this is XML, not a TOML document")
        );
    }

    #[test]
    fn key_line_falls_back_to_the_enclosing_key() {
        let text = "model = \"m\"\n\n[initial]\nbase_position = [0.0, 0.0, 1.0]\n";
        assert_eq!(key_line(text, "initial.base_position[1]"), Some(4));
        assert_eq!(key_line(text, "initial.joints"), Some(3));
        assert_eq!(key_line(text, "rates.control"), None);
    }
}
