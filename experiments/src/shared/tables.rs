//! The text of the studies' tables: CSV in the project's one dialect,
//! lists of amplitudes, limits.

use std::fmt::Write;

/// A CSV text being written, in the one dialect of every CSV the project
/// writes (that of `log.csv`): comma-separated, a field quoted only when it
/// holds a comma, a quote or a line break ([`csv::QuoteStyle::Necessary`]),
/// `\n` line ends. Each field is formatted by its `Display` into a reused
/// buffer, exactly as `format!` would, and handed to the `csv` crate as
/// bytes.
pub struct CsvText {
    out: csv::Writer<Vec<u8>>,
    field: String,
    width: usize,
}

impl CsvText {
    /// A text that starts with `header`, column names joined by commas
    /// (as the `*_HEADER` constants are).
    pub fn new(header: &str) -> Self {
        let out = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Necessary)
            .terminator(csv::Terminator::Any(b'\n'))
            // Each row is checked against the header's width (below).
            .flexible(true)
            .from_writer(Vec::new());
        let mut text = Self {
            out,
            field: String::new(),
            width: header.split(',').count(),
        };
        // Writing to memory cannot fail.
        let _ = text.out.write_record(header.split(','));
        text
    }

    /// Appends a row, as wide as the header.
    pub fn row(&mut self, fields: &[&dyn std::fmt::Display]) {
        debug_assert_eq!(fields.len(), self.width, "a row as wide as its header");
        for f in fields {
            self.field.clear();
            let _ = write!(self.field, "{f}");
            let _ = self.out.write_field(self.field.as_bytes());
        }
        let _ = self.out.write_record(None::<&[u8]>);
    }

    /// The text written.
    pub fn finish(self) -> String {
        // Memory takes every byte, and every byte came from a `str`.
        let bytes = self.out.into_inner().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }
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

#[cfg(test)]
mod tests {
    use aphri_testkit::csv::Table;
    use proptest::prelude::*;

    use super::*;

    #[test]
    fn a_field_is_quoted_only_when_it_needs_it() {
        let mut t = CsvText::new("a,b,c");
        t.row(&[&"x,y", &"say \"hi\"", &"plain"]);
        t.row(&[&1.5, &format_args!("{:e}", 0.00025), &"two\nlines"]);
        assert_eq!(
            t.finish(),
            "a,b,c\n\"x,y\",\"say \"\"hi\"\"\",plain\n1.5,2.5e-4,\"two\nlines\"\n"
        );
    }

    proptest! {
        #[test]
        fn any_row_of_text_reads_back_as_written(
            row in proptest::collection::vec(any::<String>(), 4),
        ) {
            let mut t = CsvText::new("a,b,c,d");
            t.row(&[&row[0], &row[1], &row[2], &row[3]]);
            let read = Table::parse(&t.finish(), "limits.csv");
            prop_assert_eq!(read.rows, vec![row]);
        }
    }
}
