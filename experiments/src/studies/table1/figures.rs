//! Figure hooks: where the plotting crate plugs in. A hook gets the
//! campaign (results, columns, plan) and the output directory, writes its
//! figures there and names them; the tables and the report link them. No
//! figure is drawn here.

use std::path::{Path, PathBuf};

use aphri_sim::Recording;

use crate::framework::error::ExperimentError;
use crate::framework::section::Figure;
use crate::studies::table1::campaign::Campaign;
use crate::studies::table1::columns::Column;
use crate::studies::table1::run::{RunRow, run};

/// A figure hook: `(campaign, output directory) -> figures written`.
pub type FigureHook = fn(&Campaign, &Path) -> Result<Vec<Figure>, ExperimentError>;

/// The hooks `table1` and `reproduce` call: max `e_E' e_E` against the
/// amplitude for every scheme, one figure per plant variant.
pub fn hooks() -> Vec<FigureHook> {
    vec![max_error_figures, run_figures]
}

/// The amplitudes of [`run_figures`], N: past PSFL's limit and past the
/// unvectored QP's, below the best scheme's.
pub const RUN_FIGURE_AMPLITUDES: [f64; 2] = [7.0, 12.0];

/// `runs_<A>N.svg` (full campaign only, ideal plant): PSFL, the paper's
/// joint-space QP and the QP scheme with the highest limit rerun at each of
/// [`RUN_FIGURE_AMPLITUDES`]: EE position error, base tilt, the smallest and
/// largest thrust with the thrust bounds, and the last joint with its limits,
/// against time (a run that went unstable ends where it stopped).
pub fn run_figures(campaign: &Campaign, out: &Path) -> Result<Vec<Figure>, ExperimentError> {
    use aphri_plot::{Axis, Figure as _, Panel, Series, TimeSeries};
    let r = &campaign.results;
    if r.quick {
        return Ok(Vec::new());
    }
    let ideal = |c: &&crate::studies::table1::campaign::ColumnResult| {
        r.variants.first().is_some_and(|v| v.name == c.variant) && !c.solver_check
    };
    let best = r
        .columns
        .iter()
        .filter(ideal)
        .filter(|c| c.solver != "psfl")
        .max_by(|a, b| {
            let la = a.limit.limit.unwrap_or(f64::NEG_INFINITY);
            let lb = b.limit.limit.unwrap_or(f64::NEG_INFINITY);
            la.total_cmp(&lb)
        });
    let mut chosen: Vec<&crate::studies::table1::campaign::ColumnResult> = Vec::new();
    for name in ["psfl", "joint-space"] {
        if let Some(c) = r
            .columns
            .iter()
            .filter(ideal)
            .find(|c| c.base_scheme == name)
        {
            chosen.push(c);
        }
    }
    if let Some(b) = best
        && !chosen.iter().any(|c| c.label == b.label)
    {
        chosen.push(b);
    }
    let err = |e: aphri_plot::PlotError| ExperimentError::Figures(e.to_string());
    let mut figures = Vec::new();
    for amplitude in RUN_FIGURE_AMPLITUDES {
        let mut position = Panel::new(Axis::new("EE position error", "m")).log_y();
        let mut tilt = Panel::new(Axis::new("base tilt", "deg")).limit("stop", 60.0);
        let mut thrust = Panel::new(Axis::new("smallest and largest thrust", "N"));
        let mut joint = Panel::new(Axis::new("joint 3", "rad"));
        for c in &chosen {
            let Some(column) = campaign
                .columns
                .iter()
                .find(|k| k.label() == c.label && k.variant == c.variant)
            else {
                continue;
            };
            let (_, rec) = rerun(campaign, column, amplitude)?;
            let col = |name: &str| -> Result<Vec<f64>, ExperimentError> {
                rec.column(name).map(|it| it.collect()).ok_or_else(|| {
                    ExperimentError::Figures(format!("the recording has no column {name}"))
                })
            };
            let t = col("t[s]")?;
            let (ex, ey, ez) = (col("e_px[m]")?, col("e_py[m]")?, col("e_pz[m]")?);
            let e: Vec<f64> = (0..t.len())
                .map(|k| {
                    (ex[k] * ex[k] + ey[k] * ey[k] + ez[k] * ez[k])
                        .sqrt()
                        .max(1e-15)
                })
                .collect();
            let thrusts: Vec<Vec<f64>> = (1..=6)
                .map(|i| col(&format!("u_{i}[N]")))
                .collect::<Result<_, _>>()?;
            let lo: Vec<f64> = (0..t.len())
                .map(|k| thrusts.iter().map(|u| u[k]).fold(f64::INFINITY, f64::min))
                .collect();
            let hi: Vec<f64> = (0..t.len())
                .map(|k| {
                    thrusts
                        .iter()
                        .map(|u| u[k])
                        .fold(f64::NEG_INFINITY, f64::max)
                })
                .collect();
            position = position.series(Series::new(c.label.clone(), t.clone(), e));
            tilt = tilt.series(Series::new(c.label.clone(), t.clone(), col("tilt[deg]")?));
            thrust = thrust
                .series(Series::new(format!("{} min", c.label), t.clone(), lo))
                .series(Series::new(format!("{} max", c.label), t.clone(), hi));
            joint = joint.series(Series::new(c.label.clone(), t, col("q_a_3[rad]")?));
        }
        if let Some(c) = campaign.columns.first() {
            let model = c
                .scenario
                .load_model()
                .map_err(|e| ExperimentError::Figures(e.to_string()))?;
            let p = model.rotor_params();
            thrust = thrust
                .limit("lower thrust bound", p.thrust_min())
                .limit("upper thrust bound", p.thrust_max());
            let l = model.limits();
            let n = l.joint_lower.len();
            if n > 0 {
                joint = joint
                    .limit("lower joint limit", l.joint_lower[n - 1])
                    .limit("upper joint limit", l.joint_upper[n - 1]);
            }
        }
        let name = format!("runs_{amplitude}N.svg");
        let path = out.join(&name);
        TimeSeries::new(format!(
            "Table I at {amplitude} N (ideal rotors): error, tilt, thrusts, last joint"
        ))
        .panel(position)
        .panel(tilt)
        .panel(thrust)
        .panel(joint)
        .write(&path)
        .map_err(err)?;
        figures.push(Figure {
            path: PathBuf::from(name),
            caption: format!(
                "runs at {amplitude} N: EE position error, base tilt, smallest and largest thrust with the bounds, the last joint with its limits"
            ),
        });
    }
    Ok(figures)
}

/// `max_error_<variant>.svg`: max `e_E' e_E` (log scale) against the pulse
/// amplitude, small multiples: one panel per scheme family (the columns of
/// one base scheme: its modifiers and its solver checks), one series per
/// column over its stable grid amplitudes, the exact-tracking threshold
/// dashed in each.
pub fn max_error_figures(campaign: &Campaign, out: &Path) -> Result<Vec<Figure>, ExperimentError> {
    use aphri_plot::Figure as _;
    let r = &campaign.results;
    let mut figures = Vec::new();
    for variant in &r.variants {
        let Some(mut figure) = max_error_figure(r, &variant.name) else {
            continue;
        };
        figure.title = format!(
            "Table I, plant {}: max e_E'e_E of the stable runs against the push, per scheme family",
            variant.name
        );
        let name = format!("max_error_{}.svg", variant.name);
        let path = out.join(&name);
        figure
            .write(&path)
            .map_err(|e| ExperimentError::Figures(format!("{}: {e}", path.display())))?;
        figures.push(Figure {
            path: PathBuf::from(name),
            caption: format!(
                "max e_E'e_E against the pulse amplitude, stable runs only, one panel per scheme family, plant `{}` ({})",
                variant.name, variant.description
            ),
        });
    }
    Ok(figures)
}

/// The max-error figure of `variant` (none without a stable run): a panel
/// per base scheme, in the columns' order, with each of its columns.
pub fn max_error_figure(
    r: &crate::studies::table1::campaign::Table1Results,
    variant: &str,
) -> Option<aphri_plot::TimeSeries> {
    use aphri_plot::{Axis, Panel, Series, TimeSeries};
    let columns: Vec<_> = r.columns.iter().filter(|c| c.variant == variant).collect();
    // A scheme's family: its name before the first modifier (`joint-space+tv`).
    let family_of = |c: &crate::studies::table1::campaign::ColumnResult| -> String {
        c.base_scheme
            .split('+')
            .next()
            .unwrap_or_default()
            .to_owned()
    };
    let mut families: Vec<String> = Vec::new();
    for c in &columns {
        if !families.contains(&family_of(c)) {
            families.push(family_of(c));
        }
    }
    let mut figure = TimeSeries::new(format!("Table I, plant {variant}"));
    figure.time = Axis::new("pulse amplitude", "N");
    figure.panel_height = 200;
    // The whole grid, even where no column is stable.
    if let (Some(&a), Some(&b)) = (r.amplitudes.first(), r.amplitudes.last())
        && a < b
    {
        figure.x_range = Some((a, b));
    }
    for family in families {
        let mut panel = Panel::new(Axis::new("max e_E' e_E", "1")).log_y();
        for c in columns.iter().filter(|c| family_of(c) == family) {
            // Only stable runs, and a positive floor for the log axis.
            let (x, y): (Vec<f64>, Vec<f64>) = c
                .grid
                .iter()
                .filter(|row| row.stable)
                .map(|row| (row.force_n, row.max_sq_error.max(1e-30)))
                .unzip();
            if !x.is_empty() {
                panel = panel.series(Series::new(c.label.clone(), x, y));
            }
        }
        if !panel.series.is_empty() {
            figure = figure.panel(panel.limit("exact tracking", 1e-6));
        }
    }
    (!figure.panels.is_empty()).then_some(figure)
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
