//! The JSON objects of the JSON-lines subcommands, read field by field with
//! messages of their own: each names the field (`state.q_a`) and what was
//! wrong (a JSON kind, a length expected and got), never a Rust type and
//! never the value sent, which may be megabytes long.

use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::error::Category;
use serde_json::{Map, Value};

/// Parses one line as a JSON value; a key repeated in any object is an error.
pub fn parse(text: &str) -> Result<Value, String> {
    match serde_json::from_str::<Strict>(text) {
        Ok(Strict(v)) => Ok(v),
        Err(e) => {
            // serde_json ends its messages with " at line L column C"; the
            // line is always 1 here, the column is worth keeping.
            let message = e.to_string();
            let what = message
                .rsplit_once(" at line ")
                .map_or(message.as_str(), |(what, _)| what);
            Err(match e.classify() {
                Category::Data => format!("{what} (column {})", e.column()),
                _ => format!("not valid JSON at column {}: {what}", e.column()),
            })
        }
    }
}

/// The fields of the object `value` at `path` ("" for the whole line),
/// which must be exactly `names`.
pub fn object<'a>(
    value: &'a Value,
    path: &str,
    names: &[&str],
) -> Result<&'a Map<String, Value>, String> {
    let Value::Object(map) = value else {
        return Err(match path {
            "" => format!("expected a JSON object, got {}", kind(value)),
            _ => format!("`{path}` must be an object, got {}", kind(value)),
        });
    };
    let list = || {
        let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
        quoted.join(", ")
    };
    if let Some(key) = map.keys().find(|k| !names.contains(&k.as_str())) {
        return Err(format!(
            "unknown field `{}`, expected {}",
            join(path, &short(key)),
            list()
        ));
    }
    if let Some(name) = names.iter().find(|n| !map.contains_key(**n)) {
        return Err(format!("missing field `{}`", join(path, name)));
    }
    Ok(map)
}

/// The finite number `map[name]`.
pub fn number(map: &Map<String, Value>, path: &str, name: &str) -> Result<f64, String> {
    let v = &map[name];
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("`{}` must be a number, got {}", join(path, name), kind(v)))
}

/// The `n` finite numbers of the array `map[name]`.
pub fn numbers(
    map: &Map<String, Value>,
    path: &str,
    name: &str,
    n: usize,
) -> Result<Vec<f64>, String> {
    let field = join(path, name);
    let v = &map[name];
    let Value::Array(items) = v else {
        return Err(format!(
            "`{field}` must be an array of {n} numbers, got {}",
            kind(v)
        ));
    };
    if items.len() != n {
        return Err(format!(
            "`{field}` has length {}, expected {n}",
            items.len()
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{field}[{i}]` must be a number, got {}", kind(x)))
        })
        .collect()
}

/// The name of field `name` of the object at `path`: `state.q_a`.
pub fn join(path: &str, name: &str) -> String {
    match path {
        "" => name.to_owned(),
        _ => format!("{path}.{name}"),
    }
}

/// A key as quoted in a message: at most 40 characters.
fn short(key: &str) -> String {
    const MAX: usize = 40;
    match key.char_indices().nth(MAX) {
        Some((end, _)) => format!("{}...", &key[..end]),
        None => key.to_owned(),
    }
}

/// The JSON kind of `v`, for messages.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A JSON value whose objects have no repeated key (serde_json's own
/// `Value` keeps the last silently).
struct Strict(Value);

impl<'de> Deserialize<'de> for Strict {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(v.into())
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(v.into())
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(v.into())
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(v.into())
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(v.into())
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(Value::Array(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<Value, A::Error> {
        let mut map = Map::new();
        while let Some(key) = access.next_key::<String>()? {
            if map.contains_key(&key) {
                return Err(de::Error::custom(format_args!(
                    "field `{}` appears twice",
                    short(&key)
                )));
            }
            let Strict(v) = access.next_value()?;
            map.insert(key, v);
        }
        Ok(Value::Object(map))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_field_and_not_the_value() {
        let long = "9".repeat(5000);
        let v = parse(&format!(
            r#"{{"a": [1, 2, "{long}"], "b": {{}}, "c": "{long}"}}"#
        ))
        .unwrap();
        let map = object(&v, "", &["a", "b", "c"]).unwrap();
        let e = numbers(map, "", "a", 6).unwrap_err();
        assert_eq!(e, "`a` has length 3, expected 6");
        let e = numbers(map, "", "a", 3).unwrap_err();
        assert_eq!(e, "`a[2]` must be a number, got a string");
        assert_eq!(
            number(map, "", "c").unwrap_err(),
            "`c` must be a number, got a string"
        );
        assert_eq!(
            object(&map["b"], "s", &["x"]).unwrap_err(),
            "missing field `s.x`"
        );
        assert_eq!(
            object(&map["a"], "s", &["x"]).unwrap_err(),
            "`s` must be an object, got an array"
        );
        let e = object(&v, "", &["a"]).unwrap_err();
        assert_eq!(e, "unknown field `b`, expected `a`");
    }

    #[test]
    fn a_long_unknown_key_is_cut() {
        let v = parse(&format!(r#"{{"{}": 1}}"#, "k".repeat(1000))).unwrap();
        let e = object(&v, "", &["a"]).unwrap_err();
        assert!(e.len() < 100, "{e}");
    }

    #[test]
    fn bad_json_and_repeated_keys_are_errors() {
        assert_eq!(
            parse("not json").unwrap_err(),
            "not valid JSON at column 2: expected ident"
        );
        assert_eq!(
            parse(r#"{"t": 1, "s": {"x": 1, "x": 2}}"#).unwrap_err(),
            "field `x` appears twice (column 26)"
        );
        assert!(
            parse("[1, 2] 3")
                .unwrap_err()
                .contains("trailing characters")
        );
    }
}
