//! The text of the studies' tables: CSV fields, lists of amplitudes.

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// A run's reason as a field of the studies' CSVs, which are read without
/// quoting: commas become semicolons and line breaks spaces (then [`field`]
/// quotes what still needs it).
pub fn reason_field(r: &str) -> String {
    field(&r.replace(',', ";").replace(['\n', '\r'], " "))
}

/// Amplitudes as `a, b, c`, or `-` for none (the stable amplitudes above a
/// first failure, in the tables and the report).
pub fn amplitude_list(values: &[f64]) -> String {
    if values.is_empty() {
        "-".to_owned()
    } else {
        values
            .iter()
            .map(|a| a.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A limit as text: `8.3`, `>= 30` (no failure up to it), `< 5` (none
/// stable; `below` is where the search began).
pub fn limit_text(limit: Option<f64>, failure: Option<f64>, below: f64) -> String {
    match (limit, failure) {
        (Some(l), Some(_)) => format!("{l}"),
        (Some(l), None) => format!(">= {l}"),
        (None, _) => format!("< {below}"),
    }
}
