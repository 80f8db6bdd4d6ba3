//! The outputs of the mismatch study, from the units' results only: the
//! per-sample limits (`limits.csv`), every run (`runs.csv`), the samples'
//! plants (`samples.csv`), the per-scheme summary (`summary.csv`), the
//! markdown tables (`mismatch.md`), the box plot of the limits and the
//! report section.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use aphri_plot::{Axis, BoxGroup, BoxPlot, Figure as _, Quartiles};

use super::{MismatchStudy, Unit, UnitResult, Verdict};
use crate::framework::error::ExperimentError;
use crate::framework::section::Figure;
use crate::framework::section::{KeyResult, Section, Topic};
use crate::shared::files as output;
use crate::shared::tables::CsvText;

/// The header of `limits.csv`.
pub const LIMITS_HEADER: &str = "sample,nominal,scheme,limit_n,first_failure_n,stable_at_fixed,completion_limit_n,completion_first_failure_n,completes_at_fixed,hover_stable,hover_completes,runs";
/// The header of `runs.csv`.
pub const RUNS_HEADER: &str = "sample,scheme,stage,amplitude_n,stable,completed,time_s,max_sq_error,final_position_error_m,reason";
/// The header of `summary.csv`.
pub const SUMMARY_HEADER: &str = "scheme,verdict,nominal_limit_n,samples,median_n,q1_n,q3_n,min_n,max_n,below_nominal,at_0n,stable_at_fixed,fraction_stable_at_fixed";

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

fn sci(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.4e}")).unwrap_or_default()
}

/// The results by scheme (in the settings' order), each in the samples'
/// order: `(sample is nominal, result)`.
fn by_scheme<'a>(
    study: &MismatchStudy,
    units: &[Unit],
    results: &'a [UnitResult],
) -> Result<Vec<Vec<(bool, &'a UnitResult)>>, ExperimentError> {
    let mut out = vec![Vec::new(); study.columns.len()];
    for (u, r) in units.iter().zip(results) {
        let sample = study
            .samples
            .get(u.sample)
            .ok_or_else(|| ExperimentError::Figures(format!("unit {u:?}: no such sample")))?;
        let column = study
            .columns
            .get(u.scheme)
            .ok_or_else(|| ExperimentError::Figures(format!("unit {u:?}: no such scheme")))?;
        if r.sample != sample.index || r.scheme != column.base_scheme {
            return Err(ExperimentError::Figures(format!(
                "the result of {u:?} is of sample {} and scheme {}",
                r.sample, r.scheme
            )));
        }
        out[u.scheme].push((sample.nominal, r));
    }
    Ok(out)
}

/// One scheme's summary over its perturbed samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SchemeSummary {
    /// The scheme.
    pub scheme: String,
    /// The verdict.
    pub verdict: Verdict,
    /// Its limit on the nominal plant, N (none without a nominal sample).
    pub nominal: Option<f64>,
    /// The perturbed samples' limits, N (a limit is never none with
    /// Table I's floor; a unit without one is left out).
    pub limits: Vec<f64>,
    /// Their quartiles.
    pub quartiles: Option<Quartiles>,
    /// Perturbed samples whose limit is below the nominal one.
    pub below_nominal: usize,
    /// Perturbed samples meeting the verdict at the fixed amplitude.
    pub stable_at_fixed: usize,
    /// Perturbed samples meeting the verdict without a push.
    pub hover: usize,
    /// Perturbed samples.
    pub samples: usize,
}

impl SchemeSummary {
    /// The fraction stable at the fixed amplitude (none without samples).
    pub fn fraction(&self) -> Option<f64> {
        (self.samples > 0).then(|| self.stable_at_fixed as f64 / self.samples as f64)
    }
}

/// The summary of every scheme under `verdict`.
pub fn summaries(rows: &[Vec<(bool, &UnitResult)>], verdict: Verdict) -> Vec<SchemeSummary> {
    rows.iter()
        .filter_map(|rs| {
            let scheme = rs.first()?.1.scheme.clone();
            let nominal = rs
                .iter()
                .find(|(n, _)| *n)
                .and_then(|(_, r)| r.get(verdict).limit.limit);
            let perturbed: Vec<&UnitResult> =
                rs.iter().filter(|(n, _)| !*n).map(|(_, r)| *r).collect();
            let limits: Vec<f64> = perturbed
                .iter()
                .filter_map(|r| r.get(verdict).limit.limit)
                .collect();
            Some(SchemeSummary {
                quartiles: Quartiles::of(&limits),
                below_nominal: nominal
                    .map(|n| limits.iter().filter(|l| **l < n).count())
                    .unwrap_or(0),
                stable_at_fixed: perturbed.iter().filter(|r| r.get(verdict).at_fixed).count(),
                hover: perturbed
                    .iter()
                    .filter(|r| match verdict {
                        Verdict::Table1 => r.hover_stable,
                        Verdict::Completes => r.hover_completes,
                    })
                    .count(),
                samples: perturbed.len(),
                scheme,
                verdict,
                nominal,
                limits,
            })
        })
        .collect()
}

fn limits_csv(rows: &[Vec<(bool, &UnitResult)>]) -> String {
    let mut out = CsvText::new(LIMITS_HEADER);
    // In the units' order: samples outer, schemes inner.
    let n = rows.iter().map(Vec::len).max().unwrap_or(0);
    for i in 0..n {
        for (nominal, r) in rows.iter().filter_map(|rs| rs.get(i)) {
            let (t, c) = (&r.table1, &r.completes);
            out.row(&[
                &r.sample,
                nominal,
                &r.scheme,
                &opt(t.limit.limit),
                &opt(t.limit.scan.first_failure),
                &t.at_fixed,
                &opt(c.limit.limit),
                &opt(c.limit.scan.first_failure),
                &c.at_fixed,
                &r.hover_stable,
                &r.hover_completes,
                &r.runs.len(),
            ]);
        }
    }
    out.finish()
}

fn runs_csv(rows: &[Vec<(bool, &UnitResult)>]) -> String {
    let mut out = CsvText::new(RUNS_HEADER);
    let n = rows.iter().map(Vec::len).max().unwrap_or(0);
    for i in 0..n {
        for (_, r) in rows.iter().filter_map(|rs| rs.get(i)) {
            for p in &r.runs {
                out.row(&[
                    &r.sample,
                    &r.scheme,
                    &p.stage.as_str(),
                    &p.amplitude_n,
                    &p.stable,
                    &p.completed,
                    &p.time_s,
                    &sci(p.max_sq_error),
                    &sci(p.final_position_error_m),
                    &p.reason,
                ]);
            }
        }
    }
    out.finish()
}

/// `samples.csv`: each sample's plant, one row per sample (the draws, not
/// results: they follow from the settings alone).
fn samples_csv(study: &MismatchStudy) -> String {
    let mut header = String::from("sample,nominal,seed,noise_seed,thrust_coefficient_scale");
    for b in &study.bodies {
        let _ = write!(
            header,
            ",{b}_mass_scale,{b}_inertia_scale,{b}_com_x_m,{b}_com_y_m,{b}_com_z_m"
        );
    }
    let mut out = CsvText::new(&header);
    for s in &study.samples {
        let m = &s.mismatch;
        let mut bodies = Vec::new();
        for b in &study.bodies {
            let l = m.links.iter().find(|l| &l.name == b);
            let (ms, is, c) = l.map_or((1.0, 1.0, [0.0; 3]), |l| {
                (l.mass_scale, l.inertia_scale, l.com_shift)
            });
            bodies.extend([ms, is, c[0], c[1], c[2]]);
        }
        let mut row: Vec<&dyn std::fmt::Display> = vec![
            &s.index,
            &s.nominal,
            &s.seed,
            &s.noise_seed,
            &m.thrust_coefficient_scale,
        ];
        row.extend(bodies.iter().map(|v| v as &dyn std::fmt::Display));
        out.row(&row);
    }
    out.finish()
}

fn summary_csv(summaries: &[SchemeSummary]) -> String {
    let mut out = CsvText::new(SUMMARY_HEADER);
    for s in summaries {
        let q = s.quartiles;
        out.row(&[
            &s.scheme,
            &s.verdict.as_str(),
            &opt(s.nominal),
            &s.samples,
            &opt(q.map(|q| round(q.median))),
            &opt(q.map(|q| round(q.q1))),
            &opt(q.map(|q| round(q.q3))),
            &opt(q.map(|q| q.min)),
            &opt(q.map(|q| q.max)),
            &s.below_nominal,
            &s.hover,
            &s.stable_at_fixed,
            &s.fraction().map(|f| format!("{f:.4}")).unwrap_or_default(),
        ]);
    }
    out.finish()
}

/// A quartile to 1e-6 N (interpolation leaves rounding digits on limits
/// that are multiples of the resolution).
fn round(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

fn cell(v: Option<f64>) -> String {
    v.map(|v| format!("{}", round(v)))
        .unwrap_or_else(|| "-".into())
}

fn summary_md(study: &MismatchStudy, summaries: &[SchemeSummary]) -> String {
    let fixed = study.settings.fixed_amplitude;
    let mut out = format!(
        "| scheme | verdict | nominal limit (N) | perturbed samples | median (N) | quartiles (N) | min (N) | max (N) | below nominal | at 0 N | at {fixed} N |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for s in summaries {
        let q = s.quartiles;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} - {} | {} | {} | {} | {}/{} | {}/{} ({}) |",
            s.scheme,
            s.verdict.as_str(),
            cell(s.nominal),
            s.samples,
            cell(q.map(|q| q.median)),
            cell(q.map(|q| q.q1)),
            cell(q.map(|q| q.q3)),
            cell(q.map(|q| q.min)),
            cell(q.map(|q| q.max)),
            if s.nominal.is_some() {
                s.below_nominal.to_string()
            } else {
                "-".into()
            },
            s.hover,
            s.samples,
            s.stable_at_fixed,
            s.samples,
            s.fraction()
                .map(|f| format!("{:.0} %", 100.0 * f))
                .unwrap_or_else(|| "-".into())
        );
    }
    out
}

fn samples_md(study: &MismatchStudy, rows: &[Vec<(bool, &UnitResult)>]) -> String {
    let names: Vec<&str> = study
        .columns
        .iter()
        .map(|c| c.base_scheme.as_str())
        .collect();
    let mut out = format!(
        "| sample | thrust coefficient scale | {} |\n|---:|---:|{}\n",
        names.join(" | "),
        "---:|".repeat(names.len())
    );
    let limit = |v: &super::VerdictLimit| {
        format!(
            "{}{}",
            cell(v.limit.limit),
            if v.at_fixed { "" } else { "*" }
        )
    };
    for (i, s) in study.samples.iter().enumerate() {
        let label = if s.nominal {
            format!("{} (nominal)", s.index)
        } else {
            s.index.to_string()
        };
        let cells: Vec<String> = rows
            .iter()
            .map(|rs| {
                rs.get(i)
                    .map(|(_, r)| format!("{} / {}", limit(&r.table1), limit(&r.completes)))
                    .unwrap_or_else(|| "-".into())
            })
            .collect();
        let _ = writeln!(
            out,
            "| {label} | {:.4} | {} |",
            s.mismatch.thrust_coefficient_scale,
            cells.join(" | ")
        );
    }
    out
}

fn setup_md(study: &MismatchStudy) -> String {
    let p = &study.settings.perturbation;
    let pulses = &study.plan.pulses;
    let c = &study.criteria;
    let perturbed = study.samples.iter().filter(|s| !s.nominal).count();
    format!(
        "{} run: {perturbed} perturbed plants{} on Table I's `{}` plant, master seed {}. Each moving body ({}) has its mass and its inertia about its centre of mass scaled by independent factors uniform on 1 +- {} and 1 +- {}, its centre of mass shifted by up to +-{} mm per axis; the thrust coefficient is scaled by 1 +- {}; the measurement noise is on (its seed drawn per sample). The controller keeps the nominal model. Each scheme's limit is Table I's: {} pulses of {} s, {} s apart, along {:?}; Table I's grid ({}) walked up to its first failure, then bisection to {} N (floor {} N); stable when the run completes (tilt under {} deg) and over the last {} s the EE is within {} m and {} rad of the desired pose (verdict `table1`). The same limit is also found for the verdict `completes`: the run reaches its end within the simulator's stop bounds (tilt, EE distance, finite state), wherever the EE ends up, which separates divergence from a steady offset. The bisection assumes that the verdict changes once between the last stable grid amplitude and the first failure; amplitudes above the first failure are not run (Table I shows they can be stable again).\n",
        if study.quick {
            "Quick (`--quick`)"
        } else {
            "Full"
        },
        if study.samples.iter().any(|s| s.nominal) {
            " and the nominal plant (sample 0: no mismatch, no noise)"
        } else {
            ""
        },
        study.settings.variant,
        study.settings.seed,
        study.bodies.join(", "),
        p.mass,
        p.inertia,
        p.com_shift * 1e3,
        p.thrust_coefficient,
        pulses.count,
        pulses.width,
        pulses.gap,
        pulses.direction,
        grid_text(&study.plan.amplitudes),
        study.plan.resolution,
        opt(study.plan.floor),
        c.max_tilt_deg,
        c.window,
        c.max_position_error,
        c.max_orientation_error,
    )
}

fn grid_text(a: &[f64]) -> String {
    match (a.first(), a.get(1), a.last()) {
        (Some(f), Some(s), Some(l)) if a.len() > 3 => {
            format!("{f} to {l} N in steps of {} N", s - f)
        }
        _ => format!(
            "{} N",
            a.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn tables_md(
    study: &MismatchStudy,
    rows: &[Vec<(bool, &UnitResult)>],
    s: &[SchemeSummary],
) -> String {
    format!(
        "# Plant mismatch: Table I's limit on perturbed plants\n\n{}\n## Per scheme\n\nQuartiles interpolate between order statistics; over the perturbed samples only (the nominal plant's limit is its own column).\n\n{}\n## Per sample\n\nThe limit, N, under `table1` / under `completes`; `*`: that verdict fails at the fixed amplitude {} N.\n\n{}",
        setup_md(study),
        summary_md(study, s),
        study.settings.fixed_amplitude,
        samples_md(study, rows)
    )
}

fn box_plot(study: &MismatchStudy, s: &[SchemeSummary], what: &str) -> BoxPlot {
    let mut plot = BoxPlot::new(
        format!(
            "{what} on {} perturbed plants ({} plant)",
            s.iter().map(|s| s.samples).max().unwrap_or(0),
            study.settings.variant
        ),
        "scheme",
        Axis::new("limit", "N"),
    )
    .reference_label("nominal plant")
    .limit(
        format!("fixed amplitude {} N", study.settings.fixed_amplitude),
        study.settings.fixed_amplitude,
    );
    for sc in s.iter().filter(|s| !s.limits.is_empty()) {
        let mut g = BoxGroup::new(sc.scheme.clone(), sc.limits.clone());
        if let Some(n) = sc.nominal {
            g = g.reference(n);
        }
        plot = plot.group(g);
    }
    plot
}

/// Writes everything into `out` and returns the section.
pub fn write(
    study: &MismatchStudy,
    units: &[Unit],
    results: &[UnitResult],
    out: &Path,
) -> Result<Section, ExperimentError> {
    let rows = by_scheme(study, units, results)?;
    let s: Vec<SchemeSummary> = Verdict::ALL
        .iter()
        .flat_map(|v| summaries(&rows, *v))
        .collect();
    let files = output::write_each(
        out,
        [
            ("limits.csv", limits_csv(&rows)),
            ("runs.csv", runs_csv(&rows)),
            ("samples.csv", samples_csv(study)),
            ("summary.csv", summary_csv(&s)),
            ("mismatch.md", tables_md(study, &rows, &s)),
        ],
    )?;
    let mut figures = Vec::new();
    for (verdict, name, what, caption) in [
        (
            Verdict::Table1,
            "limits.svg",
            "Table I limit",
            "Table I's limit per scheme over the perturbed plants",
        ),
        (
            Verdict::Completes,
            "completion_limits.svg",
            "Limit of completing the run",
            "The amplitude up to which the run completes (does not diverge), per scheme over the perturbed plants",
        ),
    ] {
        let own: Vec<SchemeSummary> = s.iter().filter(|x| x.verdict == verdict).cloned().collect();
        if own.iter().all(|x| x.limits.is_empty()) {
            continue;
        }
        box_plot(study, &own, what)
            .write(&out.join(name))
            .map_err(|e| ExperimentError::Figures(e.to_string()))?;
        figures.push(Figure {
            path: PathBuf::from(name),
            caption: format!("{caption}: box from the first to the third quartile, line at the median, whiskers to the extremes, a dot per plant; dashed: the nominal plant's limit and the fixed amplitude"),
        });
    }
    let markdown = section_md(study, &s, &figures);
    Ok(Section {
        key_results: vec![KeyResult {
            topic: Topic::Mismatch,
            text: key_result(&s),
        }],
        markdown,
        figures,
        files,
        glossary: Vec::new(),
    })
}

/// The report's key line: each scheme's median Table I limit over the
/// perturbed plants against its nominal limit.
pub fn key_result(summaries: &[SchemeSummary]) -> String {
    let parts: Vec<String> = summaries
        .iter()
        .filter(|x| x.verdict == Verdict::Table1)
        .map(|x| {
            format!(
                "`{}` median {} N against {} N nominal ({} of {} plants below it)",
                x.scheme,
                cell(x.quartiles.map(|q| q.median)),
                cell(x.nominal),
                x.below_nominal,
                x.samples
            )
        })
        .collect();
    if parts.is_empty() || summaries.iter().all(|x| x.samples == 0) {
        return "no perturbed plant in this run".to_owned();
    }
    format!(
        "Table I's limit over the perturbed plants: {}.",
        parts.join("; ")
    )
}

fn section_md(study: &MismatchStudy, s: &[SchemeSummary], figures: &[Figure]) -> String {
    let mut out = format!(
        "## Plant mismatch\n\n{}\nTables: `limits.csv` (per sample and scheme), `summary.csv`, `runs.csv` (every run), `samples.csv` (every sample's plant), `mismatch.md`; settings: `settings.toml`.\n\n{}\n",
        setup_md(study),
        summary_md(study, s)
    );
    for f in figures {
        let _ = writeln!(out, "![{}]({})\n", f.caption, f.path.display());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(scheme: &str, verdict: Verdict, limits: &[f64], nominal: f64) -> SchemeSummary {
        SchemeSummary {
            scheme: scheme.into(),
            verdict,
            nominal: Some(nominal),
            limits: limits.to_vec(),
            quartiles: Quartiles::of(limits),
            below_nominal: limits.iter().filter(|l| **l < nominal).count(),
            stable_at_fixed: 0,
            hover: 0,
            samples: limits.len(),
        }
    }

    #[test]
    fn the_key_line_gives_each_schemes_median_against_its_nominal_limit() {
        let s = [
            summary("psfl", Verdict::Table1, &[1.0, 2.0, 6.0], 7.8),
            summary("joint-space+tv", Verdict::Table1, &[0.0, 9.0, 12.5], 8.1),
            summary("psfl", Verdict::Completes, &[30.0], 30.0),
        ];
        assert_eq!(
            key_result(&s),
            "Table I's limit over the perturbed plants: `psfl` median 2 N against 7.8 N nominal \
             (3 of 3 plants below it); `joint-space+tv` median 9 N against 8.1 N nominal (1 of 3 \
             plants below it)."
        );
        let none = [summary("psfl", Verdict::Table1, &[], 7.8)];
        assert_eq!(key_result(&none), "no perturbed plant in this run");
    }
}
