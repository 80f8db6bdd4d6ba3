//! The tables of the campaign as text: `table1.csv`, `limits.csv`,
//! `bisection.csv` and `table1.md` (laid out like the paper's Table I).
//! No timings: the text depends only on the results.

use std::fmt::Write;

use crate::shared::tables::{self, CsvText, amplitude_list};
use crate::studies::table1::campaign::{ColumnResult, Table1Results};
use crate::studies::table1::run::RunRow;

/// The header of `table1.csv` and `bisection.csv`.
pub const RUNS_HEADER: &str = "scheme,solver,force_n,max_sq_error,stable,reason";
/// The header of `limits.csv`.
pub const LIMITS_HEADER: &str = "scheme,solver,limit_n,first_failure_n";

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

/// A column's limit as text ([`crate::shared::tables::limit_text`]; `< `
/// the first amplitude when none is stable).
pub fn limit_text(c: &ColumnResult, amplitudes: &[f64]) -> String {
    tables::limit_text(
        c.limit.limit,
        c.limit.scan.first_failure,
        amplitudes.first().copied().unwrap_or(0.0),
    )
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

    use super::*;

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
}
