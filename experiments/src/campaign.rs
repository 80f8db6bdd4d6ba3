//! The Table I campaign: every (column, amplitude) run in parallel, then
//! each column's bisection (columns in parallel, a bisection's probes in
//! order), with one progress bar. The results do not depend on the thread
//! count: they are gathered in the columns' and the amplitudes' order.

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::bisect::{Limit, limit_from_grid, max_probes};
use crate::columns::{Column, columns};
use crate::error::ExperimentError;
use crate::run::{RunRow, run};
use crate::settings::{Criteria, Plan, Table1Settings, Variant};

/// How to run the campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Options {
    /// The shortened campaign (`[quick]`).
    pub quick: bool,
    /// Draw a progress bar on stderr (only when it is a terminal).
    pub progress: bool,
}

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
    pub pulses: crate::settings::PulseSettings,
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
/// record it) and its wall time.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The results.
    pub results: Table1Results,
    /// The columns the results came from, in the same order.
    pub columns: Vec<Column>,
    /// What ran.
    pub plan: Plan,
    /// Wall time of the runs, s.
    pub wall_time_s: f64,
    /// Threads of the rayon pool.
    pub threads: usize,
}

/// Runs the campaign of `settings` (read from `settings_file`, against
/// which the base scenario's path resolves).
pub fn run_campaign(
    settings: &Table1Settings,
    settings_file: &Path,
    options: Options,
) -> Result<Campaign, ExperimentError> {
    let started = Instant::now();
    let plan = settings.plan(options.quick);
    let criteria = &settings.criteria;
    let (cols, notes) = columns(settings, settings_file)?;
    let n_amp = plan.amplitudes.len();
    let below = match (plan.floor, plan.amplitudes.first()) {
        (Some(f), Some(&a)) => max_probes(f, a, plan.resolution),
        _ => 0,
    };
    let upper = plan
        .amplitudes
        .windows(2)
        .map(|w| max_probes(w[0], w[1], plan.resolution))
        .max()
        .unwrap_or(0)
        .max(below);
    let bar = progress_bar(
        options.progress,
        (cols.len() * (n_amp + upper)) as u64,
        "table1",
    );
    let tasks: Vec<(usize, f64)> = (0..cols.len())
        .flat_map(|c| plan.amplitudes.iter().map(move |&a| (c, a)))
        .collect();
    let grid: Vec<RunRow> = tasks
        .par_iter()
        .map(|&(c, a)| {
            let r = run(&cols[c], &plan.pulses, a, criteria).map(|(row, _)| row);
            bar.inc(1);
            r
        })
        .collect::<Result<_, _>>()?;
    let mut grid: Vec<Vec<RunRow>> = grid.chunks(n_amp).map(<[RunRow]>::to_vec).collect();
    for g in &mut grid {
        g.sort_by(|a, b| a.force_n.total_cmp(&b.force_n));
    }
    let limits: Vec<(Limit, Vec<RunRow>)> = cols
        .par_iter()
        .zip(grid.par_iter())
        .map(|(column, g)| {
            let verdicts: Vec<(f64, bool)> = g.iter().map(|r| (r.force_n, r.stable)).collect();
            let mut rows = Vec::new();
            let limit = limit_from_grid(&verdicts, plan.resolution, plan.floor, |a| {
                let (row, _) = run(column, &plan.pulses, a, criteria)?;
                bar.inc(1);
                let stable = row.stable;
                rows.push(row);
                Ok::<_, ExperimentError>(stable)
            })?;
            // The bar reserved `upper` probes per column.
            bar.inc(upper.saturating_sub(rows.len()) as u64);
            Ok((limit, rows))
        })
        .collect::<Result<_, ExperimentError>>()?;
    bar.finish_and_clear();
    let columns_out = cols
        .iter()
        .zip(grid)
        .zip(limits)
        .map(|((c, grid), (limit, bisection))| ColumnResult {
            scheme: c.scheme.clone(),
            base_scheme: c.base_scheme.clone(),
            solver: c.solver.clone(),
            variant: c.variant.clone(),
            solver_check: c.solver_check,
            label: c.label(),
            grid,
            limit,
            bisection,
        })
        .collect();
    let results = Table1Results {
        quick: options.quick,
        pulses: plan.pulses.clone(),
        amplitudes: plan.amplitudes.clone(),
        resolution: plan.resolution,
        floor: plan.floor,
        criteria: criteria.clone(),
        variants: settings.variants.clone(),
        columns: columns_out,
        notes,
    };
    Ok(Campaign {
        results,
        columns: cols,
        plan,
        wall_time_s: started.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    })
}

/// One bar of `len` steps on stderr; hidden unless asked for and stderr
/// is a terminal.
pub fn progress_bar(show: bool, len: u64, name: &str) -> ProgressBar {
    if !(show && std::io::stderr().is_terminal()) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} runs, eta {eta}",
    ) {
        bar.set_style(style);
    }
    bar.set_prefix(name.to_owned());
    bar
}
