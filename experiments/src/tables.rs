//! The tables of the campaign as text: `table1.csv`, `limits.csv`,
//! `bisection.csv` and `table1.md` (laid out like the paper's Table I).
//! No timings: the text depends only on the results.

use std::fmt::Write;

use crate::campaign::{ColumnResult, Table1Results};
use crate::run::RunRow;

/// The header of `table1.csv` and `bisection.csv`.
pub const RUNS_HEADER: &str = "scheme,solver,force_n,max_sq_error,stable,reason";
/// The header of `limits.csv`.
pub const LIMITS_HEADER: &str = "scheme,solver,limit_n,first_failure_n";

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

fn runs_csv<'a>(rows: impl Iterator<Item = &'a RunRow>) -> String {
    let mut out = CsvText::new(RUNS_HEADER);
    for r in rows {
        out.row(&[
            &r.scheme,
            &r.solver,
            &r.force_n,
            &format_args!("{:e}", r.max_sq_error),
            &r.stable,
            &r.reason,
        ]);
    }
    out.finish()
}

/// `table1.csv`: every grid run, columns in the table's order, amplitudes increasing.
pub fn table1_csv(results: &Table1Results) -> String {
    runs_csv(results.columns.iter().flat_map(|c| c.grid.iter()))
}

/// `bisection.csv`: every bisection run, in the order each column's ran.
pub fn bisection_csv(results: &Table1Results) -> String {
    runs_csv(results.columns.iter().flat_map(|c| c.bisection.iter()))
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// `limits.csv`: one row per column; `limit_n` empty when the first
/// amplitude fails, `first_failure_n` empty when none does.
pub fn limits_csv(results: &Table1Results) -> String {
    let mut out = CsvText::new(LIMITS_HEADER);
    for c in &results.columns {
        out.row(&[
            &c.scheme,
            &c.solver,
            &opt(c.limit.limit),
            &opt(c.limit.scan.first_failure),
        ]);
    }
    out.finish()
}

/// A table cell: max `e_E' e_E` in scientific notation, or `unstable`.
pub fn cell(row: &RunRow) -> String {
    if row.stable {
        format!("{:.2e}", row.max_sq_error)
    } else {
        "unstable".into()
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

/// The limit as text: `8.3`, `>= 30` (no failure), `< 5` (the first fails).
pub fn limit_text(c: &ColumnResult, amplitudes: &[f64]) -> String {
    match (c.limit.limit, c.limit.scan.first_failure) {
        (Some(l), Some(_)) => format!("{l}"),
        (Some(l), None) => format!(">= {l}"),
        (None, _) => format!("< {}", amplitudes.first().copied().unwrap_or(0.0)),
    }
}

/// The columns of `variant`, in order.
pub fn variant_columns<'a>(
    results: &'a Table1Results,
    variant: &'a str,
) -> impl Iterator<Item = &'a ColumnResult> + 'a {
    results.columns.iter().filter(move |c| c.variant == variant)
}

/// `table1.md`: per plant variant, one row per amplitude and one column per
/// scheme (max `e_E' e_E` or `unstable`), then the limits, the first
/// failures and any stable amplitude above the first failure.
/// `heading` is the level of the top heading (`#`).
pub fn table1_md(results: &Table1Results, heading: &str) -> String {
    let p = &results.pulses;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{heading} Table I: max e_E'e_E under a train of {} pulses of {} s, {} s apart, along {:?}\n",
        p.count, p.width, p.gap, p.direction
    );
    let c = &results.criteria;
    let _ = writeln!(
        out,
        "{} campaign. Each run ends {} s after the last pulse ({} s). Stable: the run completes \
         (finite state, base tilt under {} deg throughout) and over the last {} s the EE stays \
         within {} m and {} rad of the desired pose. Limits by bisection to {} N between the \
         last stable amplitude below the first failure and that failure.\n",
        if results.quick { "Quick" } else { "Full" },
        p.settle,
        p.duration(),
        c.max_tilt_deg,
        c.window,
        c.max_position_error,
        c.max_orientation_error,
        results.resolution
    );
    if let Some(f) = results.floor {
        let _ = writeln!(
            out,
            "When the first amplitude fails, the limit is bisected between {f} N (assumed stable, \
             not run) and it.\n"
        );
    }
    for v in &results.variants {
        let cols: Vec<&ColumnResult> = variant_columns(results, &v.name).collect();
        if cols.is_empty() {
            continue;
        }
        let _ = writeln!(out, "{heading}# Plant: {} ({})\n", v.name, v.description);
        let _ = write!(out, "| force (N) |");
        for c in &cols {
            let _ = write!(out, " {} |", c.label);
        }
        let _ = write!(out, "\n|---:|");
        for _ in &cols {
            let _ = write!(out, "---:|");
        }
        out.push('\n');
        for (i, a) in results.amplitudes.iter().enumerate() {
            let _ = write!(out, "| {a} |");
            for c in &cols {
                let _ = write!(out, " {} |", c.grid.get(i).map(cell).unwrap_or_default());
            }
            out.push('\n');
        }
        let _ = write!(out, "| **limit (N)** |");
        for c in &cols {
            let _ = write!(out, " **{}** |", limit_text(c, &results.amplitudes));
        }
        let _ = write!(out, "\n| first failure (N) |");
        for c in &cols {
            let _ = write!(
                out,
                " {} |",
                c.limit
                    .scan
                    .first_failure
                    .map(|f| f.to_string())
                    .unwrap_or_else(|| "none".into())
            );
        }
        let _ = write!(out, "\n| stable above it (N) |");
        for c in &cols {
            let above = &c.limit.scan.stable_above_failure;
            let text = amplitude_list(above);
            let _ = write!(out, " {text} |");
        }
        out.push_str("\n\n");
    }
    if !results.notes.is_empty() {
        let _ = writeln!(out, "Notes:\n");
        for n in &results.notes {
            let _ = writeln!(out, "- {n}");
        }
        out.push('\n');
    }
    out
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

    #[test]
    fn a_reason_with_a_comma_and_a_quote_reads_back_as_written() {
        let reason = "tilt 31.2 deg > 30 deg at t = 1.5 s, \"base\" unstable";
        let mut t = CsvText::new(RUNS_HEADER);
        t.row(&[
            &"psfl",
            &"own",
            &10.0,
            &format_args!("{:e}", 0.5),
            &false,
            &reason,
        ]);
        let read = Table::parse(&t.finish(), "table1.csv");
        assert_eq!(read.header.join(","), RUNS_HEADER);
        assert_eq!(read.rows, [["psfl", "own", "10", "5e-1", "false", reason]]);
    }

    proptest! {
        #[test]
        fn any_row_of_text_reads_back_as_written(
            row in proptest::collection::vec(any::<String>(), 4),
        ) {
            let mut t = CsvText::new(LIMITS_HEADER);
            t.row(&[&row[0], &row[1], &row[2], &row[3]]);
            let read = Table::parse(&t.finish(), "limits.csv");
            prop_assert_eq!(read.rows, vec![row]);
        }
    }
}
