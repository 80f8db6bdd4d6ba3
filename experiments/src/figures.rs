//! Figure hooks: where the plotting crate plugs in. A hook gets the
//! campaign (results, columns, plan) and the output directory, writes its
//! figures there and names them; the tables and the report link them. No
//! figure is drawn here.

use std::path::{Path, PathBuf};

use aphri_sim::Recording;

use crate::campaign::Campaign;
use crate::columns::Column;
use crate::error::ExperimentError;
use crate::run::{RunRow, run};

/// A figure written by a hook.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Its file, relative to the output directory.
    pub path: PathBuf,
    /// One line on what it shows.
    pub caption: String,
}

/// A figure hook: `(campaign, output directory) -> figures written`.
pub type FigureHook = fn(&Campaign, &Path) -> Result<Vec<Figure>, ExperimentError>;

/// The hooks `table1` and `reproduce` call: none yet (the plotting crate
/// adds its own, e.g. max e_E'e_E against the amplitude for every scheme,
/// and the time series of a few runs through [`rerun`]).
pub fn hooks() -> Vec<FigureHook> {
    Vec::new()
}

/// Calls every hook in order; the figures they wrote.
pub fn draw(
    hooks: &[FigureHook],
    campaign: &Campaign,
    out: &Path,
) -> Result<Vec<Figure>, ExperimentError> {
    let mut figures = Vec::new();
    for hook in hooks {
        figures.extend(hook(campaign, out)?);
    }
    Ok(figures)
}

/// Reruns `column` at `amplitude` with the campaign's pulse train and
/// criteria, for its recording (time series of a figure).
pub fn rerun(
    campaign: &Campaign,
    column: &Column,
    amplitude: f64,
) -> Result<(RunRow, Recording), ExperimentError> {
    run(
        column,
        &campaign.plan.pulses,
        amplitude,
        &campaign.results.criteria,
    )
}
