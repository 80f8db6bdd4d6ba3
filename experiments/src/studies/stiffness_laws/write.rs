//! The tables and the report section of `stiffness_laws`. No timing enters
//! them: they depend on the results only.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use super::{RunResult, StiffnessLaws};
use crate::framework::error::ExperimentError;
use crate::framework::section::{Figure, figure_list};
use crate::shared::files::write;
use crate::shared::tables::CsvText;

/// The header of `stiffness_laws.csv`.
pub const HEADER: &str = "law,anchor,region,path,completed,peak_hand_force_n,max_distance_m,\
release_distance_m,release_force_n,return_time_s,overshoot_m,final_distance_m,energy_j,\
final_reference_distance_m,stored_j,cycle_energy_j,energy_positive_j,energy_abs_j,tolerance_j,\
injects,reason";

/// The header of `traces.csv`.
pub const TRACES_HEADER: &str = "law,anchor,region,path,t_s,ee_distance_m,reference_distance_m,spring_force_n,hand_force_n,energy_j";

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:e}")).unwrap_or_default()
}

/// `stiffness_laws.csv`: one row per run, in the units' order.
pub fn runs_csv(results: &[RunResult]) -> String {
    let mut out = CsvText::new(HEADER);
    for r in results {
        out.row(&[
            &r.law,
            &r.anchor,
            &r.region,
            &r.path,
            &r.completed,
            &format_args!("{:e}", r.peak_hand_force_n),
            &format_args!("{:e}", r.max_distance_m),
            &opt(r.release_distance_m),
            &opt(r.release_force_n),
            &opt(r.return_time_s),
            &opt(r.overshoot_m),
            &opt(r.final_distance_m),
            &format_args!("{:e}", r.energy_j),
            &format_args!("{:e}", r.final_reference_distance_m),
            &format_args!("{:e}", r.stored_j),
            &format_args!("{:e}", r.cycle_energy_j),
            &format_args!("{:e}", r.energy_positive_j),
            &format_args!("{:e}", r.energy_abs_j),
            &format_args!("{:e}", r.tolerance_j),
            &r.injects,
            &r.reason,
        ]);
    }
    out.finish()
}

/// `traces.csv`: every run's thinned trace, long format.
pub fn traces_csv(results: &[RunResult]) -> String {
    let mut out = CsvText::new(TRACES_HEADER);
    for r in results {
        let tr = &r.trace;
        for k in 0..tr.t.len() {
            out.row(&[
                &r.law,
                &r.anchor,
                &r.region,
                &r.path,
                &tr.t[k],
                &format_args!("{:e}", tr.ee_distance[k]),
                &format_args!("{:e}", tr.reference_distance[k]),
                &format_args!("{:e}", tr.spring_force[k]),
                &format_args!("{:e}", tr.hand_force[k]),
                &format_args!("{:e}", tr.energy[k]),
            ]);
        }
    }
    out.finish()
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "-".into())
}

/// The markdown table, one row per run.
pub fn runs_md(results: &[RunResult]) -> String {
    let mut out = String::from(
        "| law | anchor | region | path | peak hand force (N) | max distance (m) | spring force at release (N) | return time (s) | overshoot (m) | final distance (m) | integral of the power (J) | still stored (J) | over the cycle (J) | tolerance (J) | injects |\n\
         |---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in results {
        let status = if r.completed {
            String::new()
        } else {
            format!(" (stopped: {})", r.reason)
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {}{} | {:.2} | {:.3} | {} | {} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.1e} | {} |",
            r.law,
            r.anchor,
            r.region,
            r.path,
            status,
            r.peak_hand_force_n,
            r.max_distance_m,
            cell(r.release_force_n, 2),
            r.return_time_s
                .map(|v| format!("{v:.3}"))
                .unwrap_or_else(|| "not within the run".into()),
            cell(r.overshoot_m, 4),
            cell(r.final_distance_m, 4),
            r.energy_j,
            r.stored_j,
            r.cycle_energy_j,
            r.tolerance_j,
            if r.injects { "**yes**" } else { "no" }
        );
    }
    out
}

/// Per law: the runs, the runs that inject, the largest injected energy.
pub fn audit_md(study: &StiffnessLaws, results: &[RunResult]) -> String {
    let mut out = String::from(
        "| law | runs | runs that inject | largest energy over the cycle (J) | in (anchor / region / path) | smallest (J) |\n|---|---:|---:|---:|---|---:|\n",
    );
    for law in &study.settings().laws {
        let runs: Vec<&RunResult> = results.iter().filter(|r| r.law == law.name).collect();
        if runs.is_empty() {
            continue;
        }
        let flagged = runs.iter().filter(|r| r.injects).count();
        let by = |a: &&&RunResult, b: &&&RunResult| a.cycle_energy_j.total_cmp(&b.cycle_energy_j);
        let (Some(top), Some(low)) = (runs.iter().max_by(by), runs.iter().min_by(by)) else {
            continue;
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3e} | {} / {} / {} | {:.3e} |",
            law.name,
            runs.len(),
            flagged,
            top.cycle_energy_j,
            top.anchor,
            top.region,
            top.path,
            low.cycle_energy_j
        );
    }
    out
}

/// Writes the tables; returns their paths relative to `out`.
pub fn write_tables(
    study: &StiffnessLaws,
    results: &[RunResult],
    out: &Path,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let files = [
        ("stiffness_laws.csv", runs_csv(results)),
        (
            "stiffness_laws.md",
            format!("{}\n{}", runs_md(results), audit_md(study, results)),
        ),
        ("traces.csv", traces_csv(results)),
    ];
    let mut written = Vec::new();
    for (name, body) in files {
        write(&out.join(name), &body)?;
        written.push(PathBuf::from(name));
    }
    Ok(written)
}

/// The report section.
pub fn section(study: &StiffnessLaws, results: &[RunResult], figures: &[Figure]) -> String {
    let s = study.settings();
    let d = &s.drag;
    let paths = s
        .paths
        .iter()
        .map(|p| {
            let points: Vec<String> = p
                .waypoints
                .iter()
                .map(|w| format!("{:?} m at {} s", w.position, w.t))
                .collect();
            format!("{}: {}", p.name, points.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ");
    let mut out = String::new();
    let _ = writeln!(
        out,
        "## Stiffness laws: drag out of the region, let go, and the passivity audit\n"
    );
    let _ = writeln!(
        out,
        "{} study, {} runs (laws x anchors x regions x hand paths). A hand (spring {} N/m, \
         damper {} N s/m, at most {} N) takes the EE at {} s, leads it along a path ({}) and \
         lets go at {} s; the run ends at {} s. Return: the EE \
         within {} m of the region. Overshoot: the largest excursion past the final EE position, \
         opposite to where it was let go. The audit integrates the supervisor's reported power \
         (`injected_power[W]`, every control step) by the trapezoid rule; from that integral it \
         takes what a conservative edge spring of the law still holds because the reference \
         ends outside (`G(d) = int_0^d K'(s) s^2 / 2 ds` at its final distance, zero inside); \
         a run injects energy when the rest (over the cycle) exceeds {:e} x the integral of \
         the power's magnitude + {:e} J.\n",
        if study.quick() { "Quick" } else { "Full" },
        results.len(),
        d.stiffness,
        d.damping,
        d.max_force,
        d.grab,
        paths,
        d.release,
        study.duration(),
        s.metrics.return_distance,
        s.audit.relative,
        s.audit.absolute,
    );
    out.push_str(&runs_md(results));
    out.push('\n');
    let _ = writeln!(out, "The audit per law:\n");
    out.push_str(&audit_md(study, results));
    out.push('\n');
    let stopped: Vec<&RunResult> = results.iter().filter(|r| !r.completed).collect();
    if !stopped.is_empty() {
        let _ = writeln!(out, "Runs that stopped early:\n");
        for r in stopped {
            let _ = writeln!(
                out,
                "- {} / {} / {} / {}: {}",
                r.law, r.anchor, r.region, r.path, r.reason
            );
        }
        out.push('\n');
    }
    figure_list(&mut out, figures);
    out
}
