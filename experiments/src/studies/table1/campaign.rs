//! The Table I campaign: the columns in parallel, each column's grid of
//! amplitudes in parallel and then its bisection (probes in order). The
//! results do not depend on the thread count: they are gathered in the
//! columns' and the amplitudes' order.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::bisect::{Limit, limit_from_grid};
use crate::studies::table1::columns::Column;
use crate::studies::table1::run::{RunRow, run};
use crate::studies::table1::settings::{Criteria, Plan, Variant};

/// One column's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnResult {
    /// The scheme with the variant's suffix.
    pub scheme: String,
    /// The scheme's name in the settings.
    pub base_scheme: String,
    /// The solver.
    pub solver: String,
    /// The variant.
    pub variant: String,
    /// Whether it is a solver check's rerun.
    pub solver_check: bool,
    /// The column's heading (`scheme`, or `scheme [solver]` for a check).
    pub label: String,
    /// The grid's runs, by amplitude.
    pub grid: Vec<RunRow>,
    /// The limit.
    pub limit: Limit,
    /// The bisection's runs, in the order they ran.
    pub bisection: Vec<RunRow>,
}

/// Everything the campaign found: what the tables, the report and the
/// figures are made of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table1Results {
    /// `--quick` or the full campaign.
    pub quick: bool,
    /// The pulse train (amplitude swept).
    pub pulses: crate::studies::table1::settings::PulseSettings,
    /// The grid's amplitudes, N.
    pub amplitudes: Vec<f64>,
    /// The bisection's resolution, N.
    pub resolution: f64,
    /// Assumed stable below the first amplitude, N.
    pub floor: Option<f64>,
    /// The stability criteria.
    pub criteria: Criteria,
    /// The plant variants.
    pub variants: Vec<Variant>,
    /// The columns, in the table's order.
    pub columns: Vec<ColumnResult>,
    /// What was skipped, and why.
    pub notes: Vec<String>,
}

impl Table1Results {
    /// Number of simulations run.
    pub fn runs(&self) -> usize {
        self.columns
            .iter()
            .map(|c| c.grid.len() + c.bisection.len())
            .sum()
    }

    /// The column of `scheme` (with suffix) and `solver`.
    pub fn column(&self, scheme: &str, solver: &str) -> Option<&ColumnResult> {
        self.columns
            .iter()
            .find(|c| c.scheme == scheme && c.solver == solver)
    }
}

/// The campaign with its columns (for figure hooks that rerun a run to
/// record it).
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The results.
    pub results: Table1Results,
    /// The columns the results came from, in the same order.
    pub columns: Vec<Column>,
    /// What ran.
    pub plan: Plan,
}

/// Runs one column: its grid of amplitudes (in parallel, gathered in the
/// amplitudes' order), then its bisection (probes in order).
pub fn run_column(
    column: &Column,
    plan: &Plan,
    criteria: &Criteria,
) -> Result<ColumnResult, ExperimentError> {
    let mut grid: Vec<RunRow> = plan
        .amplitudes
        .par_iter()
        .map(|&a| run(column, &plan.pulses, a, criteria).map(|(row, _)| row))
        .collect::<Result<_, _>>()?;
    grid.sort_by(|a, b| a.force_n.total_cmp(&b.force_n));
    let verdicts: Vec<(f64, bool)> = grid.iter().map(|r| (r.force_n, r.stable)).collect();
    let mut bisection = Vec::new();
    let limit = limit_from_grid(&verdicts, plan.resolution, plan.floor, |a| {
        let (row, _) = run(column, &plan.pulses, a, criteria)?;
        let stable = row.stable;
        bisection.push(row);
        Ok::<_, ExperimentError>(stable)
    })?;
    Ok(ColumnResult {
        scheme: column.scheme.clone(),
        base_scheme: column.base_scheme.clone(),
        solver: column.solver.clone(),
        variant: column.variant.clone(),
        solver_check: column.solver_check,
        label: column.label(),
        grid,
        limit,
        bisection,
    })
}
