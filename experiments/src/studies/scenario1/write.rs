//! The outputs of the scenario-1 study, from the units' results only: the
//! tables (`runs.csv`, `phases.csv`, `margin.csv`, `scenario1.md`), the
//! figures (the paper's Figs. 4-8 per scheme, the human force and a
//! comparison across the schemes, the EE paths with the region) and the
//! report section.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use aphri_plot::{Axis, EePath, Panel, PathView, Phase, PlotError, Region, Series, TimeSeries};

use super::run::{RunOutcome, Signals};
use super::{MarginOutcome, RegionShape, Scenario1, Scenario1Result, Unit};
use crate::framework::error::ExperimentError;
use crate::framework::section::Figure;
use crate::framework::section::Section;
use crate::shared::files as output;
use crate::shared::tables::{CsvText, amplitude_list};

/// The header of `runs.csv`.
pub const RUNS_HEADER: &str = "scheme,solver,amplitude_n,stable,time_s,final_position_error_m,final_orientation_error_rad,reason";
/// The header of `limits.csv`.
pub const LIMITS_HEADER: &str =
    "scheme,solver,variant,limit_n,first_failure_n,stable_above_failure_n";
/// The header of `phases.csv`.
pub const PHASES_HEADER: &str = "scheme,solver,phase,reached,max_position_error_m,max_orientation_error_rad,max_deviation_m,peak_force_n,peak_tilt_deg,max_outside_m,rotors_at_bound,any_rotor_at_bound_s,longest_rotor_at_bound_s";
/// The header of `margin.csv`.
pub const MARGIN_HEADER: &str = "scheme,solver,variant,stage,amplitude_n,stable,collision_max_position_error_m,collision_peak_tilt_deg,collision_rotors_at_bound,collision_any_rotor_at_bound_s,reason";

/// The per-scheme figures, by file suffix, in the section's order.
pub const SCHEME_FIGURES: [&str; 5] = ["position", "orientation", "admittance", "rotors", "path"];

/// A file-name-safe form of a scheme's name.
pub fn slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_alphanumeric() || "+-_".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.4e}")).unwrap_or_default()
}

fn plot(e: PlotError) -> ExperimentError {
    ExperimentError::Figures(e.to_string())
}

/// The results sorted into the runs and the margins, by scheme index.
struct Sorted<'a> {
    runs: Vec<Option<&'a RunOutcome>>,
    /// By scheme, then push variant.
    margins: Vec<Vec<Option<&'a MarginOutcome>>>,
}

fn sort<'a>(
    n: usize,
    v: usize,
    units: &[Unit],
    results: &'a [Scenario1Result],
) -> Result<Sorted<'a>, ExperimentError> {
    let mut s = Sorted {
        runs: vec![None; n],
        margins: vec![vec![None; v]; n],
    };
    for (u, r) in units.iter().zip(results) {
        match (u, r) {
            (Unit::Run(i), Scenario1Result::Run(o)) if *i < n => s.runs[*i] = Some(o.as_ref()),
            (Unit::Margin(i, j), Scenario1Result::Margin(o)) if *i < n && *j < v => {
                s.margins[*i][*j] = Some(o)
            }
            _ => {
                return Err(ExperimentError::Figures(format!(
                    "the result of {u:?} is not of its kind"
                )));
            }
        }
    }
    Ok(s)
}

/// Writes everything into `out` and returns the section.
pub fn write(
    study: &Scenario1,
    units: &[Unit],
    results: &[Scenario1Result],
    out: &Path,
) -> Result<Section, ExperimentError> {
    let n = study.schemes.len();
    let sorted = sort(n, study.settings.margin.variants.len(), units, results)?;
    let mut files = Vec::new();
    let tables = [
        ("runs.csv", runs_csv(&sorted)),
        ("limits.csv", limits_csv(&sorted)),
        ("phases.csv", phases_csv(&sorted)),
        (
            "margin.csv",
            margin_csv(&sorted, &study.settings.collision_phase),
        ),
        ("scenario1.md", tables_md(study, &sorted, "##")),
    ];
    files.extend(output::write_each(out, tables)?);
    let figures = figures(study, &sorted, out)?;
    let markdown = section_md(study, &sorted, &figures);
    Ok(Section {
        markdown,
        figures,
        files,
        ..Default::default()
    })
}

fn runs_csv(s: &Sorted) -> String {
    let mut out = CsvText::new(RUNS_HEADER);
    for r in s.runs.iter().flatten() {
        let v = &r.verdict;
        out.row(&[
            &r.scheme,
            &r.solver,
            &r.amplitude_n,
            &v.stable,
            &v.time_s,
            &opt(v.final_position_error_m),
            &opt(v.final_orientation_error_rad),
            &v.reason,
        ]);
    }
    out.finish()
}

fn limits_csv(s: &Sorted) -> String {
    let mut out = CsvText::new(LIMITS_HEADER);
    for m in s.margins.iter().flatten().flatten() {
        out.row(&[
            &m.scheme,
            &m.solver,
            &m.variant,
            &m.limit.limit.map(|l| l.to_string()).unwrap_or_default(),
            &m.limit
                .scan
                .first_failure
                .map(|l| l.to_string())
                .unwrap_or_default(),
            &m.limit
                .scan
                .stable_above_failure
                .iter()
                .map(|a| a.to_string())
                .collect::<Vec<_>>()
                .join(" "),
        ]);
    }
    out.finish()
}

fn phases_csv(s: &Sorted) -> String {
    let mut out = CsvText::new(PHASES_HEADER);
    for r in s.runs.iter().flatten() {
        for p in &r.phases {
            out.row(&[
                &r.scheme,
                &r.solver,
                &p.name,
                &p.reached,
                &format_args!("{:.4e}", p.max_position_error_m),
                &format_args!("{:.4e}", p.max_orientation_error_rad),
                &format_args!("{:.4e}", p.max_deviation_m),
                &format_args!("{:.3}", p.peak_force_n),
                &format_args!("{:.3}", p.peak_tilt_deg),
                &format_args!("{:.4}", p.max_outside_m),
                &p.rotors_at_bound,
                &format_args!("{:.3}", p.any_rotor_at_bound_s),
                &format_args!("{:.3}", p.longest_rotor_s()),
            ]);
        }
    }
    out.finish()
}

fn margin_csv(s: &Sorted, collision: &str) -> String {
    let mut out = CsvText::new(MARGIN_HEADER);
    for m in s.margins.iter().flatten().flatten() {
        // find_limit runs the whole grid, then the bisection's probes.
        let grid = m.runs.len().saturating_sub(m.limit.probes.len());
        for (k, r) in m.runs.iter().enumerate() {
            let c = r.phases.iter().find(|p| p.name == collision);
            out.row(&[
                &m.scheme,
                &m.solver,
                &m.variant,
                &if k < grid { "grid" } else { "bisection" },
                &r.amplitude_n,
                &r.verdict.stable,
                &c.map(|c| format!("{:.4e}", c.max_position_error_m))
                    .unwrap_or_default(),
                &c.map(|c| format!("{:.3}", c.peak_tilt_deg))
                    .unwrap_or_default(),
                &c.map(|c| c.rotors_at_bound.to_string()).unwrap_or_default(),
                &c.map(|c| format!("{:.3}", c.any_rotor_at_bound_s))
                    .unwrap_or_default(),
                &r.verdict.reason,
            ]);
        }
    }
    out.finish()
}

/// The margin as text: `17.5`, `>= 30` (no failure), `< 5` (the first fails).
fn margin_text(m: &MarginOutcome, first: f64) -> String {
    match (m.limit.limit, m.limit.scan.first_failure) {
        (Some(l), Some(_)) => format!("{l}"),
        (Some(l), None) => format!(">= {l}"),
        (None, _) => format!("< {first}"),
    }
}

/// A push variant's column heading: its name and what it changes.
fn variant_text(v: &super::settings::PushVariant) -> String {
    let mut parts = Vec::new();
    if let Some(d) = v.direction {
        parts.push(format!("direction {d:?}"));
    }
    if let Some(w) = v.width {
        parts.push(format!("{w} s pushes"));
    }
    if parts.is_empty() {
        format!("{} (the scenario's pushes)", v.name)
    } else {
        format!("{} ({})", v.name, parts.join(", "))
    }
}

fn verdict_text(r: &RunOutcome) -> String {
    if r.verdict.stable {
        "recovers".into()
    } else {
        format!("unstable: {}", r.verdict.reason)
    }
}

/// The tables as markdown, headed at `heading` (`##`).
fn tables_md(study: &Scenario1, s: &Sorted, heading: &str) -> String {
    let (amplitudes, resolution) = study.settings.margin(study.quick);
    let first = amplitudes.first().copied().unwrap_or(0.0);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{heading}# Runs at {} N\n\n| scheme | solver | verdict | final EE-reference error (m) |\n|---|---|---|---:|",
        study.amplitude
    );
    for r in s.runs.iter().flatten() {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            r.scheme,
            r.solver,
            verdict_text(r),
            r.verdict
                .final_position_error_m
                .map(|e| format!("{e:.2e}"))
                .unwrap_or_else(|| "-".into()),
        );
    }
    let variants = &study.settings.margin.variants;
    let _ = write!(
        out,
        "\n{heading}# Margins: the largest push amplitude each scheme recovers from (N)\n\nThe pushes' amplitude swept over {} N, the limit bisected to {resolution} N between the last stable amplitude below the first failure and that failure; in brackets the first failure and any stable amplitude above it.\n\n| scheme |",
        amplitude_list(&amplitudes)
    );
    for v in variants {
        let _ = write!(out, " {} |", variant_text(v));
    }
    let _ = write!(out, "\n|---|");
    for _ in variants {
        let _ = write!(out, "---:|");
    }
    out.push('\n');
    for (i, scheme) in study.schemes.iter().enumerate() {
        let _ = write!(out, "| {} |", scheme.name);
        for m in s.margins.get(i).into_iter().flatten() {
            let text = m
                .map(|m| {
                    let above = &m.limit.scan.stable_above_failure;
                    let failure = m
                        .limit
                        .scan
                        .first_failure
                        .map(|f| format!("fails at {f}"))
                        .unwrap_or_else(|| "no failure".into());
                    if above.is_empty() {
                        format!("{} ({failure})", margin_text(m, first))
                    } else {
                        format!(
                            "{} ({failure}; stable again at {})",
                            margin_text(m, first),
                            amplitude_list(above)
                        )
                    }
                })
                .unwrap_or_default();
            let _ = write!(out, " {text} |");
        }
        out.push('\n');
    }
    out.push('\n');
    let _ = writeln!(
        out,
        "{heading}# Per scheme and phase\n\nErrors are the EE against the admittance filter's reference (`|p_r - p_e|`, and the angle between their orientations); the deviation is the EE from the desired position; the region column is the largest signed distance of the supervisor's point to the region's boundary (negative: inside); rotors at a bound count the rotors whose command touched a thrust bound, with the time at least one did and the longest time one did.\n\n| scheme | phase | max position error (m) | max orientation error (rad) | max deviation from desired (m) | peak force (N) | peak tilt (deg) | outside the region (m) | rotors at a bound | time any at a bound (s) | longest one rotor (s) |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in s.runs.iter().flatten() {
        for p in &r.phases {
            if !p.reached {
                let _ = writeln!(
                    out,
                    "| {} | {} | not reached | | | | | | | | |",
                    r.scheme, p.name
                );
                continue;
            }
            let _ = writeln!(
                out,
                "| {} | {} | {:.2e} | {:.2e} | {:.3} | {:.1} | {:.1} | {:.3} | {} | {:.3} | {:.3} |",
                r.scheme,
                p.name,
                p.max_position_error_m,
                p.max_orientation_error_rad,
                p.max_deviation_m,
                p.peak_force_n,
                p.peak_tilt_deg,
                p.max_outside_m,
                p.rotors_at_bound,
                p.any_rotor_at_bound_s,
                p.longest_rotor_s()
            );
        }
    }
    out.push('\n');
    out
}

fn section_md(study: &Scenario1, s: &Sorted, figures: &[Figure]) -> String {
    let mut out = String::new();
    let (start, end, count) = study.pushes;
    let _ = writeln!(
        out,
        "## Scenario 1: navigation, interaction, collision\n\n{} run. The paper's Sec. IV-B: the AM flies its EE to just inside the interaction region, a hand guides it inside (light stiffness), then {count} pushes of {} N between {start} s and {end} s. Stable: the run completes and over the last {} s the EE is within {} m and {} rad of the admittance filter's reference. Settings: `scenario1/settings.toml`; tables: `runs.csv`, `phases.csv`, `limits.csv`, `margin.csv`.\n",
        if study.quick {
            "Quick (`--quick`)"
        } else {
            "Full"
        },
        study.amplitude,
        study.settings.criteria.window,
        study.settings.criteria.max_position_error,
        study.settings.criteria.max_orientation_error,
    );
    let scheme = |name: &str| s.runs.iter().flatten().find(|r| r.scheme == name);
    for (label, name) in [
        ("The paper's QP", &study.settings.paper_qp),
        ("PSFL", &study.settings.paper_psfl),
    ] {
        if let Some(r) = scheme(name) {
            let _ = writeln!(out, "- {label} (`{name}`): {}.", verdict_text(r));
        }
    }
    out.push('\n');
    out.push_str(&tables_md(study, s, "##"));
    for f in figures {
        let _ = writeln!(out, "![{}]({})\n", f.caption, f.path.display());
    }
    out
}

fn phases(study: &Scenario1) -> Vec<Phase> {
    study
        .windows
        .iter()
        .filter(|w| w.end > w.start)
        .map(|w| Phase::new(w.name.clone(), w.start, w.end))
        .collect()
}

fn xyz_panels(what: &str, unit: &str, named: &[(&str, &[Vec<f64>; 3])], t: &[f64]) -> Vec<Panel> {
    ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(a, axis)| {
            named.iter().fold(
                // A thousandth of the unit (mm, mrad, mN) at least: a
                // coordinate that only rounds is drawn flat.
                Panel::new(Axis::new(format!("{what} {axis}"), unit)).min_span(1e-3),
                |p, (name, v)| p.series(Series::new(*name, t.to_vec(), v[a].clone())),
            )
        })
        .collect()
}

fn time_series(title: String, panels: Vec<Panel>, phases: &[Phase]) -> TimeSeries {
    let mut f = panels
        .into_iter()
        .fold(TimeSeries::new(title), TimeSeries::panel);
    f.phases = phases.to_vec();
    f.max_points = 800;
    f
}

fn figures(study: &Scenario1, s: &Sorted, out: &Path) -> Result<Vec<Figure>, ExperimentError> {
    let phases = phases(study);
    let mut figures = Vec::new();
    let mut put = |name: String, fig: &dyn aphri_plot::Figure, caption: String| {
        fig.write(&out.join(&name)).map_err(plot)?;
        figures.push(Figure {
            path: PathBuf::from(name),
            caption,
        });
        Ok::<_, ExperimentError>(())
    };
    let with_signals: Vec<(&RunOutcome, &Signals)> = s
        .runs
        .iter()
        .flatten()
        .filter_map(|r| r.signals.as_ref().map(|g| (*r, g)))
        .filter(|(_, g)| !g.t.is_empty())
        .collect();
    for (r, g) in &with_signals {
        let slug = slug(&r.scheme);
        let t = &g.t;
        let roles: [(&str, &[Vec<f64>; 3]); 3] = [
            ("desired", &g.desired),
            ("reference", &g.reference),
            ("actual", &g.actual),
        ];
        put(
            format!("{slug}_position.svg"),
            &time_series(
                format!("Scenario 1, {}: EE position (Fig. 4)", r.scheme),
                xyz_panels("EE", "m", &roles, t),
                &phases,
            ),
            format!(
                "{}: EE position, desired, reference and actual, phases shaded (the paper's Fig. 4)",
                r.scheme
            ),
        )?;
        let rot: [(&str, &[Vec<f64>; 3]); 3] = [
            ("desired", &g.desired_rot),
            ("reference", &g.reference_rot),
            ("actual", &g.actual_rot),
        ];
        put(
            format!("{slug}_orientation.svg"),
            &time_series(
                format!(
                    "Scenario 1, {}: EE orientation from the start, rotation vector of R R0' (Fig. 5)",
                    r.scheme
                ),
                xyz_panels("EE rotation", "rad", &rot, t),
                &phases,
            ),
            format!(
                "{}: EE orientation relative to the start (rotation vector, world frame), desired, reference and actual (Fig. 5)",
                r.scheme
            ),
        )?;
        let mut panels = xyz_panels("EE", "m", &roles[..2], t);
        panels.push(
            Panel::new(Axis::new("supervisor stiffness", "N/m")).series(Series::new(
                "stiffness",
                t.clone(),
                g.stiffness.clone(),
            )),
        );
        panels.push(
            Panel::new(Axis::new("distance to the region's boundary", "m"))
                .series(Series::new(
                    "signed distance",
                    t.clone(),
                    g.distance.clone(),
                ))
                .limit("boundary", 0.0),
        );
        put(
            format!("{slug}_admittance.svg"),
            &time_series(
                format!(
                    "Scenario 1, {}: desired against reference, the admittance filter's work (Fig. 7)",
                    r.scheme
                ),
                panels,
                &phases,
            ),
            format!(
                "{}: desired and reference EE position, the supervisor's stiffness and the signed distance to the region (Fig. 7)",
                r.scheme
            ),
        )?;
        let speeds = g.rotor_speed.iter().enumerate().fold(
            Panel::new(Axis::new("rotor speed", "rev/s")),
            |p, (k, w)| {
                p.series(Series::new(
                    format!("rotor {}", k + 1),
                    t.clone(),
                    w.clone(),
                ))
            },
        );
        let speeds = speeds
            .limit("speed min", study.speed_limits.0)
            .limit("speed max", study.speed_limits.1);
        let thrust = Panel::new(Axis::new("commanded thrust", "N"))
            .series(Series::new("smallest", t.clone(), g.thrust_min.clone()))
            .series(Series::new("largest", t.clone(), g.thrust_max.clone()))
            .limit("thrust min", study.thrust_bounds.0)
            .limit("thrust max", study.thrust_bounds.1);
        put(
            format!("{slug}_rotors.svg"),
            &time_series(
                format!(
                    "Scenario 1, {}: rotor speeds and their limits (Fig. 8)",
                    r.scheme
                ),
                vec![speeds, thrust],
                &phases,
            ),
            format!(
                "{}: rotor speeds with their limits, and the smallest and largest commanded thrust with the bounds (Fig. 8)",
                r.scheme
            ),
        )?;
    }
    if with_signals.is_empty() {
        return Ok(figures);
    }
    let region = study.region.map(|r| match r {
        RegionShape::Sphere(centre, radius) => Region::Sphere { centre, radius },
        RegionShape::Cylinder(centre, radius, height) => Region::Cylinder {
            centre,
            radius,
            height,
        },
    });
    for (r, g) in &with_signals {
        let path = |name: &str, p: &[Vec<f64>; 3]| {
            EePath::new(name, p[0].clone(), p[1].clone(), p[2].clone())
        };
        let mut view = PathView::new(format!(
            "Scenario 1, {}: EE path from above (x-y) and from the side (x-z), interaction region dashed",
            r.scheme
        ))
        .path(path("desired", &g.desired))
        .path(path("reference", &g.reference))
        .path(path("actual", &g.actual));
        view.region = region;
        view.max_points = 1000;
        put(
            format!("{}_path.svg", slug(&r.scheme)),
            &view,
            format!(
                "{}: the EE path, desired, reference and actual, from above and from the side, with the interaction region (a run that went unstable ends where it stopped)",
                r.scheme
            ),
        )?;
    }
    let force: Vec<Panel> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(a, axis)| {
            with_signals.iter().fold(
                Panel::new(Axis::new(format!("human force {axis}"), "N")),
                |p, (r, g)| {
                    p.series(Series::new(
                        r.scheme.clone(),
                        g.t.clone(),
                        g.force[a].clone(),
                    ))
                },
            )
        })
        .collect();
    put(
        "human_force.svg".into(),
        &time_series(
            "Scenario 1: the human force at the EE, world frame, per scheme (Fig. 6)".into(),
            force,
            &phases,
        ),
        "the person's force at the EE (the hand's spring-damper, then the pushes), per scheme (Fig. 6)"
            .into(),
    )?;
    let mut error = Panel::new(Axis::new("EE to reference |p_r - p_e|", "m")).log_y();
    let mut tilt = Panel::new(Axis::new("base tilt", "deg"));
    let mut lo = Panel::new(Axis::new("smallest commanded thrust", "N"))
        .limit("thrust min", study.thrust_bounds.0);
    let mut hi = Panel::new(Axis::new("largest commanded thrust", "N"))
        .limit("thrust max", study.thrust_bounds.1);
    for (r, g) in &with_signals {
        let name = r.scheme.clone();
        error = error.series(Series::new(
            name.clone(),
            g.t.clone(),
            g.position_error.iter().map(|e| e.max(1e-12)).collect(),
        ));
        tilt = tilt.series(Series::new(name.clone(), g.t.clone(), g.tilt.clone()));
        lo = lo.series(Series::new(name.clone(), g.t.clone(), g.thrust_min.clone()));
        hi = hi.series(Series::new(name, g.t.clone(), g.thrust_max.clone()));
    }
    put(
        "comparison.svg".into(),
        &time_series(
            "Scenario 1: the schemes compared, tracking error, tilt, extreme thrusts".into(),
            vec![error, tilt, lo, hi],
            &phases,
        ),
        "every scheme: EE-to-reference error (log), base tilt, smallest and largest commanded thrust with the bounds (a run that went unstable ends where it stopped)"
            .into(),
    )?;
    Ok(figures)
}
