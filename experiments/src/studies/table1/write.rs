//! Writes the campaign's files into the output directory.

use std::path::{Path, PathBuf};

use crate::framework::error::ExperimentError;
use crate::shared::files::write;
use crate::studies::table1::campaign::Campaign;
use crate::studies::table1::tables::{bisection_csv, limits_csv, table1_csv, table1_md};

/// A file name from a scheme and solver (`psfl+lag@psfl`).
pub fn run_dir(scheme: &str, solver: &str) -> String {
    format!("{scheme}@{solver}")
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || "+-_@.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes into `out`: `table1.md`, `table1.csv`, `limits.csv`,
/// `bisection.csv`, `results.json` (every figure, no timings) and, when
/// `runs`, `runs/<scheme>@<solver>/<force>/summary.json`. Returns the
/// files written (not the runs).
pub fn write_table1(
    campaign: &Campaign,
    out: &Path,
    runs: bool,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let r = &campaign.results;
    let files = [
        ("table1.md", table1_md(r, "#")),
        ("table1.csv", table1_csv(r)),
        ("limits.csv", limits_csv(r)),
        ("bisection.csv", bisection_csv(r)),
        (
            "results.json",
            serde_json::to_string_pretty(r).map_err(|e| ExperimentError::io(out, e))? + "\n",
        ),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(name);
        write(&path, &text)?;
        written.push(path);
    }
    if runs {
        for c in &r.columns {
            for row in c.grid.iter().chain(&c.bisection) {
                let Some(summary) = &row.summary else {
                    continue;
                };
                let path = out
                    .join("runs")
                    .join(run_dir(&c.scheme, &c.solver))
                    .join(format!("{}", row.force_n))
                    .join("summary.json");
                let text = serde_json::to_string_pretty(summary)
                    .map_err(|e| ExperimentError::io(&path, e))?;
                write(&path, &(text + "\n"))?;
            }
        }
    }
    Ok(written)
}
