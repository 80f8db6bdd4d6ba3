//! The tables, figures and report section of `solvers`. `solvers.csv`,
//! `suboptimality.csv` and `solvers.md` depend on the results' deterministic
//! parts only; the solve times are measurements and go to `timings.csv`,
//! `timings.md` and `solve_times.svg`, which differ from run to run.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use aphri_plot::{Axis, Figure as _, Histogram, Panel, Samples, Series, TimeSeries};

use super::{SolverResult, Solvers, median};
use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::section::{Figure, figure_list};
use crate::shared::files::write as write_file;
use crate::shared::tables::CsvText;

/// The header of `solvers.csv`.
pub const HEADER: &str = "solver,kind,problems,max_kkt,median_kkt,max_primal,mean_iterations,\
statuses,max_suboptimality,median_suboptimality,same_tolerance,completed,max_ee_error_m,\
max_ee_difference_m,within_closed_loop_tolerance";

/// The header of `timings.csv`.
pub const TIMINGS_HEADER: &str = "solver,solves,median_ns,p99_ns,max_ns";

/// The floor of the log-scale figures (an exact zero cannot be drawn).
pub const FLOOR: f64 = 1e-18;

/// Per solver and problem: its objective minus the best objective among
/// the answers feasible to `feasibility` (scaled primal infeasibility; an
/// answer outside the bounds by a hair can have an objective below the
/// optimum). A problem no answer is feasible for takes the best of all.
pub fn suboptimality(results: &[SolverResult], feasibility: f64) -> Vec<Vec<f64>> {
    let n = results
        .iter()
        .map(|r| r.objectives.len().min(r.primal.len()))
        .min()
        .unwrap_or(0);
    let best: Vec<f64> = (0..n)
        .map(|k| {
            let feasible = results
                .iter()
                .filter(|r| r.primal[k] <= feasibility)
                .map(|r| r.objectives[k])
                .fold(f64::INFINITY, f64::min);
            if feasible.is_finite() {
                feasible
            } else {
                results
                    .iter()
                    .map(|r| r.objectives[k])
                    .fold(f64::INFINITY, f64::min)
            }
        })
        .collect();
    results
        .iter()
        .map(|r| (0..n).map(|k| r.objectives[k] - best[k]).collect())
        .collect()
}

/// Nearest-rank quantile `q` of sorted `v`.
fn rank(v: &[u64], q: f64) -> u64 {
    if v.is_empty() {
        return 0;
    }
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[k - 1]
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:e}")).unwrap_or_default()
}

fn same_tolerance(study: &Solvers, r: &SolverResult) -> bool {
    r.max_kkt
        .is_some_and(|k| k <= study.settings().kkt_tolerance)
}

/// `solvers.csv`.
pub fn solvers_csv(study: &Solvers, results: &[SolverResult]) -> String {
    let sub = suboptimality(results, study.settings().kkt_tolerance);
    let mut out = CsvText::new(HEADER);
    for (r, s) in results.iter().zip(&sub) {
        let statuses: Vec<String> = r.statuses.iter().map(|(k, v)| format!("{k}:{v}")).collect();
        out.row(&[
            &r.name,
            &r.kind,
            &r.problems,
            &opt(r.max_kkt),
            &opt(r.median_kkt),
            &opt(r.max_primal),
            &r.mean_iterations,
            &statuses.join(";"),
            &format_args!("{:e}", s.iter().copied().fold(0.0, f64::max)),
            &opt(median(s)),
            &same_tolerance(study, r),
            &r.completed,
            &format_args!("{:e}", r.max_ee_error_m),
            &format_args!("{:e}", r.max_ee_difference_m),
            &(r.max_ee_difference_m <= study.settings().closed_loop_tolerance),
        ]);
    }
    out.finish()
}

/// `suboptimality.csv`: per problem, its time and every solver's gap.
pub fn suboptimality_csv(study: &Solvers, results: &[SolverResult]) -> String {
    let sub = suboptimality(results, study.settings().kkt_tolerance);
    let mut header = String::from("problem,t_s");
    for r in results {
        let _ = write!(header, ",{}", r.name);
    }
    let mut out = CsvText::new(&header);
    let n = sub.first().map_or(0, Vec::len);
    let times = results.first().map(|r| r.times.as_slice()).unwrap_or(&[]);
    for k in 0..n {
        let t = times.get(k).copied().unwrap_or(0.0);
        let gaps: Vec<String> = sub.iter().map(|s| format!("{:e}", s[k])).collect();
        let mut row: Vec<&dyn std::fmt::Display> = vec![&k, &t];
        row.extend(gaps.iter().map(|g| g as &dyn std::fmt::Display));
        out.row(&row);
    }
    out.finish()
}

/// The sorted solve times of a result.
fn sorted(r: &SolverResult) -> Vec<u64> {
    let mut v = r.timing.solve_ns.clone();
    v.sort_unstable();
    v
}

/// `timings.csv` (a measurement).
pub fn timings_csv(results: &[SolverResult]) -> String {
    let mut out = CsvText::new(TIMINGS_HEADER);
    for r in results {
        let v = sorted(r);
        out.row(&[
            &r.name,
            &v.len(),
            &rank(&v, 0.5),
            &rank(&v, 0.99),
            &v.last().copied().unwrap_or(0),
        ]);
    }
    out.finish()
}

fn sci(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.2e}"))
        .unwrap_or_else(|| "NaN".into())
}

/// The deterministic table.
pub fn solvers_md(study: &Solvers, results: &[SolverResult]) -> String {
    let sub = suboptimality(results, study.settings().kkt_tolerance);
    let reference = results.first();
    let mut out = String::from(
        "| solver | max KKT residual | max primal infeasibility | mean iterations | statuses | max suboptimality | median suboptimality | reaches the tolerance | its closed loop | its max EE error (m) | max EE difference (m) |\n|---|---:|---:|---:|---|---:|---:|---|---|---:|---:|\n",
    );
    for (r, s) in results.iter().zip(&sub) {
        let statuses: Vec<String> = r.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect();
        let loop_text = if r.completed {
            "completed".to_owned()
        } else {
            format!("stopped: {}", r.reason)
        };
        let _ = writeln!(
            out,
            "| {}{} | {} | {} | {:.1} | {} | {:.2e} | {} | {} | {} | {:.4} | {:.2e} |",
            r.name,
            if reference.is_some_and(|f| f.name == r.name) {
                " (reference)"
            } else {
                ""
            },
            sci(r.max_kkt),
            sci(r.max_primal),
            r.mean_iterations,
            statuses.join(", "),
            s.iter().copied().fold(0.0, f64::max),
            sci(median(s)),
            if same_tolerance(study, r) {
                "yes"
            } else {
                "no"
            },
            loop_text,
            r.max_ee_error_m,
            r.max_ee_difference_m
        );
    }
    out
}

/// The timings' table (a measurement).
pub fn timings_md(results: &[SolverResult]) -> String {
    let mut out = String::from(
        "| solver | solves | median (us) | p99 (us) | max (us) |\n|---|---:|---:|---:|---:|\n",
    );
    for r in results {
        let v = sorted(r);
        let us = |ns: u64| ns as f64 / 1e3;
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} | {:.1} | {:.1} |",
            r.name,
            v.len(),
            us(rank(&v, 0.5)),
            us(rank(&v, 0.99)),
            us(v.last().copied().unwrap_or(0))
        );
    }
    out
}

fn figures(
    study: &Solvers,
    results: &[SolverResult],
    out: &Path,
) -> Result<Vec<Figure>, ExperimentError> {
    let err = |path: &Path, e: aphri_plot::PlotError| {
        ExperimentError::Figures(format!("{}: {e}", path.display()))
    };
    let mut figs = Vec::new();
    // Solve times (a measurement).
    let mut h = Histogram::new(
        format!(
            "Solve times over {} replay pass(es) of the recorded sequence",
            study.passes()
        ),
        Axis::new("solve time", "us"),
    )
    .log_x();
    for r in results.iter().filter(|r| !r.timing.solve_ns.is_empty()) {
        h = h.samples(Samples::new(
            r.name.clone(),
            r.timing
                .solve_ns
                .iter()
                .map(|&ns| (ns as f64 / 1e3).max(1e-3))
                .collect(),
        ));
    }
    let period_us = 1e6 / study.base.spec.rates.control;
    h = h.marker("control period", period_us);
    let path = out.join("solve_times.svg");
    h.write(&path).map_err(|e| err(&path, e))?;
    figs.push(Figure {
        path: PathBuf::from("solve_times.svg"),
        caption: "the distribution of the solve times per solver, log scale, the control period dashed (a measurement: it differs from run to run)".into(),
    });

    // The closed loops' EE differences to the reference.
    let mut panel = Panel::new(Axis::new(
        "EE position difference to the active set's loop",
        "m",
    ))
    .log_y()
    .limit("tolerance", study.settings().closed_loop_tolerance);
    for r in results.iter().skip(1).filter(|r| !r.trace_t.is_empty()) {
        panel = panel.series(Series::new(
            r.name.clone(),
            r.trace_t.clone(),
            r.trace_difference.iter().map(|d| d.max(FLOOR)).collect(),
        ));
    }
    if !panel.series.is_empty() {
        let path = out.join("ee_difference.svg");
        TimeSeries::new(format!(
            "Each solver's closed loop against the active set's (floored at {FLOOR:e} m)"
        ))
        .panel(panel)
        .write(&path)
        .map_err(|e| err(&path, e))?;
        figs.push(Figure {
            path: PathBuf::from("ee_difference.svg"),
            caption: "the EE position difference of each solver's closed loop to the active set's, log scale, the tolerance dashed".into(),
        });
    }

    // Suboptimality along the run.
    let sub = suboptimality(results, study.settings().kkt_tolerance);
    let mut panel = Panel::new(Axis::new("objective minus the best solver's", "1")).log_y();
    let every = study.settings().trace_every;
    for (r, s) in results.iter().zip(&sub) {
        let keep: Vec<usize> = (0..s.len()).filter(|k| k % every == 0).collect();
        if keep.is_empty() {
            continue;
        }
        // The largest gap within each kept stretch, so that no spike is lost.
        let y: Vec<f64> = keep
            .iter()
            .map(|&k| {
                s[k..(k + every).min(s.len())]
                    .iter()
                    .copied()
                    .fold(FLOOR, f64::max)
            })
            .collect();
        let x: Vec<f64> = keep.iter().map(|&k| r.times[k]).collect();
        panel = panel.series(Series::new(r.name.clone(), x, y));
    }
    if !panel.series.is_empty() {
        let path = out.join("suboptimality.svg");
        TimeSeries::new(format!(
            "Suboptimality of each solver's answer along the recorded run (floored at {FLOOR:e})"
        ))
        .panel(panel)
        .write(&path)
        .map_err(|e| err(&path, e))?;
        figs.push(Figure {
            path: PathBuf::from("suboptimality.svg"),
            caption: format!(
                "each solver's objective minus the best objective of the problem, the largest over every {every} problems, log scale"
            ),
        });
    }
    Ok(figs)
}

/// Writes every table and figure; the report section.
pub fn write(
    study: &Solvers,
    results: &[SolverResult],
    out: &Path,
) -> Result<Section, ExperimentError> {
    let files = [
        ("solvers.csv", solvers_csv(study, results)),
        ("suboptimality.csv", suboptimality_csv(study, results)),
        ("solvers.md", solvers_md(study, results)),
        ("timings.csv", timings_csv(results)),
        ("timings.md", timings_md(results)),
    ];
    let mut written = Vec::new();
    for (name, body) in files {
        write_file(&out.join(name), &body)?;
        written.push(PathBuf::from(name));
    }
    let figures = figures(study, results, out)?;
    let s = study.settings();
    let mut md = String::new();
    let _ = writeln!(md, "## Solvers: one recorded closed loop, every solver\n");
    let _ = writeln!(
        md,
        "{} study. The closed loop of `{}` ({} s, the shortcut off) is run with the \
         active-set solver and every step's QP recorded ({} problems); the sequence is \
         replayed through each solver in order, warm-started as in the loop ({} pass(es) \
         for the timings, the first for everything else); then each solver drives the same \
         closed loop and its EE path is compared with the active set's at every control \
         step. Suboptimality: the objective of a solver's answer minus the smallest \
         objective of the answers to that problem whose scaled primal infeasibility is at \
         most the tolerance below (a slightly infeasible answer can have an objective below \
         the optimum, and negative gaps are such answers). A solver reaches the \
         reference's tolerance when its largest scaled KKT residual is at most {:e}; its \
         closed loop should then stay within {:e} m of the active set's.\n",
        if study.quick() { "Quick" } else { "Full" },
        s.scenario.display(),
        study.duration(),
        results.first().map_or(0, |r| r.problems),
        study.passes(),
        s.kkt_tolerance,
        s.closed_loop_tolerance
    );
    md.push_str(&solvers_md(study, results));
    md.push('\n');
    let _ = writeln!(
        md,
        "Solve times (a measurement on this machine, not deterministic: `timings.csv`, \
         kept out of the tables above):\n"
    );
    md.push_str(&timings_md(results));
    md.push('\n');
    if !study.notes().is_empty() {
        let _ = writeln!(md, "Notes:\n");
        for n in study.notes() {
            let _ = writeln!(md, "- {n}");
        }
        md.push('\n');
    }
    figure_list(&mut md, &figures);
    Ok(Section {
        markdown: md,
        figures,
        files: written,
        ..Default::default()
    })
}
