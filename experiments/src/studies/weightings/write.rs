//! The outputs of the weightings study, from the units' results only:
//! `runs.csv`, `limits.csv`, the heat maps and the report section.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use aphri_plot::{Axis, Figure as _, HeatMap};

use super::{Outcome, PairLimit, RunMetrics, Unit, Weightings};
use crate::framework::error::ExperimentError;
use crate::framework::section::Figure;
use crate::framework::section::Section;
use crate::shared::tables::{self, CsvText};

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// A number for a markdown cell, 3 significant digits, `-` for none.
fn num(v: Option<f64>) -> String {
    match v {
        Some(0.0) => "0".into(),
        Some(v) if v.abs() >= 0.01 && v.abs() < 1e4 => {
            let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
            format!("{v:.decimals$}")
        }
        Some(v) => format!("{v:.2e}"),
        None => "-".into(),
    }
}

/// The header of `runs.csv`.
pub const RUNS_HEADER: &str = "formulation,weighting,force_n,stable,rms_position_error_m,base_displacement_m,arm_excursion_rad,saturation_time_s,peak_tilt_deg,time_s,reason";
/// The header of `limits.csv`.
pub const LIMITS_HEADER: &str = "formulation,weighting,limit_n,failure_n,runs,failure_reason";

/// Writes `runs.csv`, `limits.csv`, the heat maps and the report section
/// from every unit's result, in the units' order.
pub fn write(
    w: &Weightings,
    units: &[Unit],
    results: &[Outcome],
    out: &Path,
) -> Result<Section, ExperimentError> {
    let from = w.search.from;
    let mut runs_csv = CsvText::new(RUNS_HEADER);
    let mut limits_csv = CsvText::new(LIMITS_HEADER);
    let n_f = w.settings.formulations.len();
    let n_w = w.settings.weightings.len();
    let mut limits: Vec<Option<&PairLimit>> = vec![None; n_f * n_w];
    let mut runs: Vec<(usize, &RunMetrics)> = Vec::new();
    for (u, r) in units.iter().zip(results) {
        let (f, w) = w.pair(u.column());
        match r {
            Outcome::Run(m) => {
                runs_csv.row(&[
                    &f,
                    &w,
                    &m.force_n,
                    &m.stable,
                    &opt(m.rms_position_error_m),
                    &opt(m.base_displacement_m),
                    &opt(m.arm_excursion_rad),
                    &opt(m.saturation_time_s),
                    &opt(m.peak_tilt_deg),
                    &m.time_s,
                    &m.reason,
                ]);
                runs.push((u.column(), m));
            }
            Outcome::Limit(l) => {
                limits_csv.row(&[
                    &f,
                    &w,
                    &opt(l.limit_n),
                    &opt(l.failure_n),
                    &l.runs,
                    &l.failure_reason,
                ]);
                if let Some(slot) = limits.get_mut(u.column()) {
                    *slot = Some(l);
                }
            }
        }
    }
    // The limits: a table and a heat map (weighting x formulation).
    let formulations = &w.settings.formulations;
    let mut md = String::new();
    let p = &w.plan.pulses;
    let _ = writeln!(md, "## Weightings\n");
    let _ = writeln!(
        md,
        "{} run. Every pseudoinverse weighting of eq. (14) (rows) with every QP formulation of \
         Table I (columns, with Table I's joint-limit rows), under Table I's train of {} pulses \
         of {} s, {} s apart, along {:?} (runs of {} s), stable as in Table I. The limit is \
         searched as in the envelope study: a bracket from {} N in steps of {} N growing \
         {}-fold up to {} N, then bisection to {} N.\n",
        if w.quick { "Quick" } else { "Full" },
        p.count,
        p.width,
        p.gap,
        p.direction,
        p.duration(),
        from,
        w.search.first_step,
        w.search.growth,
        w.search.to,
        w.search.resolution
    );
    let _ = writeln!(
        md,
        "The weightings (W of eq. 14; a larger weight moves that part less):\n"
    );
    for w in &w.settings.weightings {
        let _ = writeln!(
            md,
            "- `{}`: `{}`",
            w.name,
            toml::to_string(&w.weighting)
                .unwrap_or_default()
                .trim()
                .replace('\n', ", ")
        );
    }
    let _ = write!(md, "\n### Stability limit (N)\n\n| weighting |");
    for f in formulations {
        let _ = write!(md, " {f} |");
    }
    let _ = write!(md, "\n|---|");
    for _ in formulations {
        let _ = write!(md, "---:|");
    }
    md.push('\n');
    let mut heat = HeatMap::new(
        "Stability limit by weighting and formulation",
        "weighting",
        "formulation",
        Axis::new("stability limit", "N"),
    )
    .columns(formulations.clone());
    for (w, weighting) in w.settings.weightings.iter().enumerate() {
        let _ = write!(md, "| {} |", weighting.name);
        let mut row = Vec::new();
        for f in 0..n_f {
            let l = limits[f * n_w + w];
            let _ = write!(
                md,
                " {} |",
                l.map_or(String::new(), |l| tables::limit_text(
                    l.limit_n,
                    l.failure_n,
                    from
                ))
            );
            row.push(l.and_then(|l| l.limit_n));
        }
        md.push('\n');
        heat = heat.row(weighting.name.clone(), row);
    }
    std::fs::create_dir_all(out).map_err(|e| ExperimentError::io(out, e))?;
    let file = "weightings_limits.svg";
    heat.write(&out.join(file))
        .map_err(|e| ExperimentError::Figures(e.to_string()))?;
    let figure = Figure {
        path: PathBuf::from(file),
        caption: "The stability limit of each weighting (rows) with each QP formulation \
                  (columns) under Table I's pulse train; a grey cell has no stable amplitude."
            .into(),
    };
    let _ = writeln!(md, "\n![{}]({})\n", figure.caption, figure.path.display());
    // The runs, one table per amplitude.
    for &a in w.amplitudes() {
        let _ = writeln!(
            md,
            "### Runs at {a} N\n\n| formulation | weighting | verdict | EE RMS error (m) | \
             base displacement (m) | arm excursion (rad) | saturated (s) | peak tilt (deg) |\n\
             |---|---|---|---:|---:|---:|---:|---:|"
        );
        for (c, m) in runs.iter().filter(|(_, m)| m.force_n == a) {
            let (f, w) = w.pair(*c);
            let verdict = if m.stable {
                "stable".to_owned()
            } else {
                format!("unstable at {} s", m.time_s)
            };
            let _ = writeln!(
                md,
                "| {f} | {w} | {verdict} | {} | {} | {} | {} | {} |",
                num(m.rms_position_error_m),
                num(m.base_displacement_m),
                num(m.arm_excursion_rad),
                num(m.saturation_time_s),
                num(m.peak_tilt_deg)
            );
        }
        md.push('\n');
    }
    let files = [
        ("runs.csv", runs_csv.finish()),
        ("limits.csv", limits_csv.finish()),
        ("weightings.md", md.clone()),
    ];
    let written = crate::shared::files::write_each(out, files)?;
    Ok(Section {
        markdown: md,
        figures: vec![figure],
        files: written,
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_with_three_significant_digits() {
        assert_eq!(num(Some(0.01234)), "0.0123");
        assert_eq!(num(Some(12.345)), "12.3");
        assert_eq!(num(Some(1.5e-5)), "1.50e-5");
        assert_eq!(num(Some(0.0)), "0");
        assert_eq!(num(None), "-");
    }
}
