//! The figures of `stiffness_laws`, drawn from the results' traces.

use std::path::{Path, PathBuf};

use aphri_plot::{Axis, Figure as _, Panel, Phase, Series, TimeSeries};

use super::{RunResult, StiffnessLaws, Unit};
use crate::framework::error::ExperimentError;
use crate::framework::section::Figure;

fn plot_err(path: &Path) -> impl Fn(aphri_plot::PlotError) -> ExperimentError + '_ {
    move |e| ExperimentError::Figures(format!("{}: {e}", path.display()))
}

/// One panel per anchor mode, one series per run that `keep` keeps (named
/// by `name`); `pick` gives the series' abscissa and ordinate.
fn panels(
    units: &[Unit],
    results: &[RunResult],
    keep: impl Fn(&Unit) -> bool,
    name: impl Fn(&RunResult) -> String,
    y_axis: &Axis,
    pick: impl Fn(&RunResult) -> (Vec<f64>, Vec<f64>),
) -> Vec<Panel> {
    let mut anchors = Vec::new();
    for u in units.iter().filter(|u| keep(u)) {
        if !anchors.contains(&u.anchor) {
            anchors.push(u.anchor);
        }
    }
    anchors
        .into_iter()
        .map(|a| {
            let mut p = Panel::new(Axis::new(
                format!("{} ({} anchor)", y_axis.name, super::anchor_name(a)),
                y_axis.unit.clone(),
            ));
            for (u, r) in units.iter().zip(results) {
                if keep(u) && u.anchor == a && !r.trace.t.is_empty() {
                    let (x, y) = pick(r);
                    p = p.series(Series::new(name(r), x, y));
                }
            }
            p
        })
        .filter(|p| !p.series.is_empty())
        .collect()
}

/// Draws every figure into `out`.
pub fn draw(
    study: &StiffnessLaws,
    units: &[Unit],
    results: &[RunResult],
    out: &Path,
) -> Result<Vec<Figure>, ExperimentError> {
    let s = study.settings();
    let d = &s.drag;
    let hold = Phase::new("hand holds the EE", d.grab, d.release);
    let mut regions: Vec<usize> = Vec::new();
    for u in units {
        if !regions.contains(&u.region) {
            regions.push(u.region);
        }
    }
    let mut figures = Vec::new();
    let mut emit =
        |name: String, fig: TimeSeries, caption: String| -> Result<(), ExperimentError> {
            if fig.panels.is_empty() {
                return Ok(());
            }
            let path = out.join(&name);
            fig.write(&path).map_err(plot_err(&path))?;
            figures.push(Figure {
                path: PathBuf::from(name),
                caption,
            });
            Ok(())
        };
    if let (Some(&first), Some(path)) = (regions.first(), s.paths.first()) {
        let region = &s.regions[first].name;
        let keep = |u: &Unit| u.region == first && u.path == 0;
        let law = |r: &RunResult| r.law.clone();
        let mut fig = TimeSeries::new(format!(
            "Restoring spring force against the distance outside the {region} region (path {})",
            path.name
        ));
        fig.time = Axis::new("signed distance of the reference to the region", "m");
        fig.panels = panels(
            units,
            results,
            keep,
            law,
            &Axis::new("spring force", "N"),
            |r| {
                (
                    r.trace.reference_distance.clone(),
                    r.trace.spring_force.clone(),
                )
            },
        );
        emit(
            "force_distance.svg".into(),
            fig,
            format!(
                "the admittance spring's force on the reference against the reference's signed distance, the drag out and the return, path {}, {region} region, one panel per anchor",
                path.name
            ),
        )?;
        let mut fig = TimeSeries::new(format!(
            "Drag out of the {region} region (path {}) and release: the EE's signed distance",
            path.name
        ))
        .phase(hold.clone());
        fig.panels = panels(
            units,
            results,
            keep,
            law,
            &Axis::new("EE signed distance", "m"),
            |r| (r.trace.t.clone(), r.trace.ee_distance.clone()),
        );
        emit(
            "distance.svg".into(),
            fig,
            format!(
                "the EE's signed distance to the {region} region against time, the hand's hold shaded, path {}, one panel per anchor",
                path.name
            ),
        )?;
        let mut fig = TimeSeries::new(format!(
            "Drag out of the {region} region (path {}) and release: the force the person feels",
            path.name
        ))
        .phase(hold.clone());
        fig.panels = panels(
            units,
            results,
            keep,
            law,
            &Axis::new("hand force", "N"),
            |r| (r.trace.t.clone(), r.trace.hand_force.clone()),
        );
        emit(
            "hand_force.svg".into(),
            fig,
            format!(
                "the magnitude of the hand's force against time, path {}, {region} region, one panel per anchor",
                path.name
            ),
        )?;
    }
    for &region in &regions {
        let name = &s.regions[region].name;
        let mut fig = TimeSeries::new(format!(
            "Passivity audit, {name} region: the integral of the supervisor's reported power"
        ))
        .phase(hold.clone());
        fig.panels = panels(
            units,
            results,
            |u| u.region == region,
            |r| format!("{}, {}", r.law, r.path),
            &Axis::new("injected energy", "J"),
            |r| (r.trace.t.clone(), r.trace.energy.clone()),
        );
        emit(
            format!("energy_{name}.svg"),
            fig,
            format!(
                "the running trapezoid integral of the reported power (energy injected by the stiffness variation), {name} region, one series per law and path, one panel per anchor"
            ),
        )?;
    }
    Ok(figures)
}
