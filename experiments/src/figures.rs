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

/// The hooks `table1` and `reproduce` call: max `e_E' e_E` against the
/// amplitude for every scheme, one figure per plant variant.
pub fn hooks() -> Vec<FigureHook> {
    vec![max_error_figures]
}

/// `max_error_<variant>.svg`: max `e_E' e_E` (log scale) against the pulse
/// amplitude, one series per column over its stable grid amplitudes, the
/// exact-tracking threshold dashed.
pub fn max_error_figures(campaign: &Campaign, out: &Path) -> Result<Vec<Figure>, ExperimentError> {
    use aphri_plot::{Axis, Figure as _, Panel, Series, TimeSeries};
    let r = &campaign.results;
    let mut figures = Vec::new();
    for variant in &r.variants {
        let mut panel = Panel::new(Axis::new("max e_E' e_E", "1")).log_y();
        let mut any = false;
        for c in r.columns.iter().filter(|c| c.variant == variant.name) {
            // Only stable runs, and a positive floor for the log axis.
            let (x, y): (Vec<f64>, Vec<f64>) = c
                .grid
                .iter()
                .filter(|row| row.stable)
                .map(|row| (row.force_n, row.max_sq_error.max(1e-30)))
                .unzip();
            if x.is_empty() {
                continue;
            }
            any = true;
            panel = panel.series(Series::new(c.label.clone(), x, y));
        }
        if !any {
            continue;
        }
        let panel = panel.limit("exact tracking", 1e-6);
        let mut figure = TimeSeries::new(format!(
            "Table I, plant {}: max e_E'e_E of the stable runs against the push",
            variant.name
        ))
        .panel(panel);
        figure.time = Axis::new("pulse amplitude", "N");
        let name = format!("max_error_{}.svg", variant.name);
        let path = out.join(&name);
        figure
            .write(&path)
            .map_err(|e| ExperimentError::Figures(format!("{}: {e}", path.display())))?;
        figures.push(Figure {
            path: PathBuf::from(name),
            caption: format!(
                "max e_E'e_E against the pulse amplitude, stable runs only, plant `{}` ({})",
                variant.name, variant.description
            ),
        });
    }
    Ok(figures)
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
