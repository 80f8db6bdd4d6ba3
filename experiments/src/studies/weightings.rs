//! The weightings study: each pseudoinverse weighting of eq. (14) crossed
//! with each QP formulation of Table I, under Table I's pulse train at a
//! few amplitudes around PSFL's limit (how the EE tracks, how far the base
//! and the arm move, how long the inputs saturate, how far the base
//! tilts), and the stability limit of each pair (settings:
//! `experiments/weightings.toml`).
//!
//! A unit is one run of a pair at one amplitude, or the limit search of a
//! pair ([`crate::studies::envelope::search::Search`]).

use std::fmt::Write;
use std::path::{Path, PathBuf};

use aphri_plot::{Axis, Figure as _, HeatMap};
use aphri_sim::Recording;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::columns::{Column, columns};
use crate::error::ExperimentError;
use crate::figures::Figure;
use crate::merge::merge;
use crate::run::run;
use crate::settings::{Criteria, Plan, Scheme, parse_settings};
use crate::studies::envelope::search::Search;
use crate::studies::envelope::settings::Bracket;
use crate::study::{Section, Study};
use crate::table1::Table1Ref;
use crate::tables::CsvText;

/// The whole `weightings.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightingsSettings {
    /// Table I's settings (relative to this file): the scenario, the pulse
    /// train, the amplitude range, the resolution, the criteria and the
    /// formulations' schemes. Required.
    pub table1: PathBuf,
    /// Table I's plant variant. Default `ideal`.
    #[serde(default = "ideal")]
    pub variant: String,
    /// Table I's schemes whose formulations are crossed with the
    /// weightings, by name, in the tables' order. Required, not empty.
    pub formulations: Vec<String>,
    /// The amplitudes of the runs, N, increasing. Required, not empty.
    pub amplitudes: Vec<f64>,
    /// The weightings, in the tables' order. Required, not empty.
    pub weightings: Vec<NamedWeighting>,
    /// The bracket of the limit search.
    pub search: Bracket,
    /// What `--quick` changes.
    pub quick: QuickWeightings,
}

fn ideal() -> String {
    "ideal".into()
}

/// `[[weightings]]`: a named `redundancy.weighting`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedWeighting {
    /// Its name in the tables. Required, unique.
    pub name: String,
    /// The controller's `redundancy.weighting` table (`kind` = `identity`,
    /// `diagonal` with its weights, or `inertia`). Required.
    pub weighting: Table,
}

/// `[quick]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickWeightings {
    /// The amplitudes of the runs, N, increasing. Required, not empty.
    pub amplitudes: Vec<f64>,
}

impl WeightingsSettings {
    /// Parses and checks `text` (read from `file`).
    pub fn from_str(text: &str, file: &Path) -> Result<Self, ExperimentError> {
        let config = |key: String, reason: String| ExperimentError::Config {
            file: file.display().to_string(),
            line: None,
            key,
            reason,
        };
        let s: Self = parse_settings(text, file, |_| Ok(()))?;
        let increasing = |key: &str, v: &[f64]| {
            if v.is_empty()
                || v.iter().any(|a| !a.is_finite() || *a < 0.0)
                || v.windows(2).any(|w| w[1] <= w[0])
            {
                Err(config(
                    key.into(),
                    format!("must be finite, >= 0, increasing and not empty, got {v:?}"),
                ))
            } else {
                Ok(())
            }
        };
        increasing("amplitudes", &s.amplitudes)?;
        increasing("quick.amplitudes", &s.quick.amplitudes)?;
        if s.formulations.is_empty() {
            return Err(config("formulations".into(), "must not be empty".into()));
        }
        if s.weightings.is_empty() {
            return Err(config("weightings".into(), "must not be empty".into()));
        }
        for (i, w) in s.weightings.iter().enumerate() {
            if w.name.is_empty() || w.name.contains(['/', ',']) {
                return Err(config(
                    format!("weightings[{i}].name"),
                    "must not be empty nor hold `/` or `,`".into(),
                ));
            }
            if s.weightings[..i].iter().any(|v| v.name == w.name) {
                return Err(config(
                    format!("weightings[{i}].name"),
                    format!("{:?} appears twice", w.name),
                ));
            }
            if !w.weighting.contains_key("kind") {
                return Err(config(
                    format!("weightings[{i}].weighting"),
                    "needs a `kind` (identity, diagonal, inertia)".into(),
                ));
            }
        }
        let b = &s.search;
        if !(b.first_step.is_finite() && b.first_step > 0.0) {
            return Err(config(
                "search.first_step".into(),
                format!("must be finite and positive, got {}", b.first_step),
            ));
        }
        if !(b.growth.is_finite() && b.growth >= 1.0) {
            return Err(config(
                "search.growth".into(),
                format!("must be finite and >= 1, got {}", b.growth),
            ));
        }
        Ok(s)
    }
}

/// One unit of a (formulation, weighting) pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unit {
    /// One run at an amplitude, N.
    Run {
        /// The pair's column.
        column: usize,
        /// The amplitude, N.
        force_n: f64,
    },
    /// The pair's limit search.
    Limit {
        /// The pair's column.
        column: usize,
    },
}

impl Unit {
    fn column(&self) -> usize {
        match *self {
            Unit::Run { column, .. } | Unit::Limit { column } => column,
        }
    }
}

/// What one run measured. Values that a diverging run makes non-finite
/// are none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// The amplitude, N.
    pub force_n: f64,
    /// Table I's verdict.
    pub stable: bool,
    /// Why it is unstable (empty when stable).
    pub reason: String,
    /// RMS of the EE position error (reference against actual), m.
    pub rms_position_error_m: Option<f64>,
    /// Largest distance of the base from where it started, m.
    pub base_displacement_m: Option<f64>,
    /// Largest angle of any arm joint from where it started, rad.
    pub arm_excursion_rad: Option<f64>,
    /// Time with at least one input saturated, s.
    pub saturation_time_s: Option<f64>,
    /// Largest base tilt, deg.
    pub peak_tilt_deg: Option<f64>,
    /// Simulated time reached, s.
    pub time_s: f64,
}

/// A pair's limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairLimit {
    /// The limit, N (none: no stable amplitude).
    pub limit_n: Option<f64>,
    /// The smallest amplitude found unstable, N (none: stable to the cap).
    pub failure_n: Option<f64>,
    /// Runs of the search.
    pub runs: usize,
    /// Why the run at `failure_n` failed.
    pub failure_reason: String,
}

/// A unit's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Outcome {
    /// A run's measurements.
    Run(RunMetrics),
    /// A limit.
    Limit(PairLimit),
}

/// The study, loaded.
#[derive(Debug)]
pub struct Weightings {
    quick: bool,
    settings: WeightingsSettings,
    /// Formulation-major: column `f * n_w + w`.
    columns: Vec<Column>,
    plan: Plan,
    criteria: Criteria,
    search: Search,
    text: String,
}

impl Weightings {
    /// Reads `config` and the Table I settings it names.
    pub fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(config).map_err(|e| ExperimentError::io(config, e))?;
        let settings = WeightingsSettings::from_str(&text, config)?;
        let t1 = Table1Ref::read(config, &settings.table1)?;
        let (table1, table1_file) = (&t1.settings, &t1.file);
        // The crossed schemes: each formulation's Table I scheme with each
        // weighting merged into its controller, on the one variant.
        let mut crossed = table1.clone();
        crossed.solver_check = None;
        crossed.variants.retain(|v| v.name == settings.variant);
        if crossed.variants.is_empty() {
            return Err(ExperimentError::Config {
                file: config.display().to_string(),
                line: None,
                key: "variant".into(),
                reason: format!("{:?} is not a variant of Table I", settings.variant),
            });
        }
        crossed.schemes = Vec::new();
        for (i, f) in settings.formulations.iter().enumerate() {
            let scheme = table1
                .schemes
                .iter()
                .find(|s| &s.name == f)
                .ok_or_else(|| ExperimentError::Config {
                    file: config.display().to_string(),
                    line: None,
                    key: format!("formulations[{i}]"),
                    reason: format!("{f:?} is not a scheme of {}", settings.table1.display()),
                })?;
            for w in &settings.weightings {
                let mut controller = scheme.controller.clone();
                let mut redundancy = Table::new();
                redundancy.insert("weighting".into(), Value::Table(w.weighting.clone()));
                let mut fragment = Table::new();
                fragment.insert("redundancy".into(), Value::Table(redundancy));
                merge(&mut controller, &fragment);
                crossed.schemes.push(Scheme {
                    name: format!("{f}/{}", w.name),
                    solver: scheme.solver.clone(),
                    controller,
                });
            }
        }
        let (cols, _) = columns(&crossed, table1_file)?;
        let plan = table1.plan(quick);
        let search = Search::from_plan(&plan, table1, &settings.search);
        let text = t1.record("weightings", quick, &text, &settings.table1);
        Ok(Self {
            quick,
            settings,
            columns: cols,
            plan,
            criteria: table1.criteria.clone(),
            search,
            text,
        })
    }

    fn amplitudes(&self) -> &[f64] {
        if self.quick {
            &self.settings.quick.amplitudes
        } else {
            &self.settings.amplitudes
        }
    }

    /// (formulation, weighting) of a column.
    fn pair(&self, column: usize) -> (&str, &str) {
        let n_w = self.settings.weightings.len();
        (
            &self.settings.formulations[column / n_w],
            &self.settings.weightings[column % n_w].name,
        )
    }
}

/// The largest distance of the base from its first recorded position, m,
/// and the largest angle of an arm joint from its first recorded angle,
/// rad; none when the recording lacks the columns or is empty.
fn excursions(recording: &Recording) -> (Option<f64>, Option<f64>) {
    let p: Option<Vec<usize>> = ["p_b_x[m]", "p_b_y[m]", "p_b_z[m]"]
        .iter()
        .map(|c| recording.column_index(c))
        .collect();
    let q: Vec<usize> = (1..)
        .map_while(|k| recording.column_index(&format!("q_a_{k}[rad]")))
        .collect();
    if recording.is_empty() {
        return (None, None);
    }
    let first = recording.row(0);
    let mut base = p.as_ref().map(|_| 0.0_f64);
    let mut arm = (!q.is_empty()).then_some(0.0_f64);
    for i in 0..recording.len() {
        let row = recording.row(i);
        if let (Some(p), Some(b)) = (&p, base.as_mut()) {
            let d = p
                .iter()
                .map(|&c| (row[c] - first[c]).powi(2))
                .sum::<f64>()
                .sqrt();
            *b = if d.is_nan() { f64::NAN } else { b.max(d) };
        }
        if let Some(a) = arm.as_mut() {
            for &c in &q {
                let d = (row[c] - first[c]).abs();
                *a = if d.is_nan() { f64::NAN } else { a.max(d) };
            }
        }
    }
    (
        base.filter(|v| v.is_finite()),
        arm.filter(|v| v.is_finite()),
    )
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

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

fn limit_text(l: &PairLimit, from: f64) -> String {
    match (l.limit_n, l.failure_n) {
        (Some(v), Some(_)) => format!("{v}"),
        (Some(v), None) => format!(">= {v}"),
        (None, _) => format!("< {from}"),
    }
}

/// The header of `runs.csv`.
pub const RUNS_HEADER: &str = "formulation,weighting,force_n,stable,rms_position_error_m,base_displacement_m,arm_excursion_rad,saturation_time_s,peak_tilt_deg,time_s,reason";
/// The header of `limits.csv`.
pub const LIMITS_HEADER: &str = "formulation,weighting,limit_n,failure_n,runs,failure_reason";

impl Study for Weightings {
    type Unit = Unit;
    type Result = Outcome;

    fn name(&self) -> &str {
        "weightings"
    }

    fn units(&self) -> Vec<Unit> {
        let mut out = Vec::new();
        for column in 0..self.columns.len() {
            for &force_n in self.amplitudes() {
                out.push(Unit::Run { column, force_n });
            }
            out.push(Unit::Limit { column });
        }
        out
    }

    fn run_unit(&self, unit: &Unit) -> Result<Outcome, ExperimentError> {
        let column = &self.columns[unit.column()];
        match *unit {
            Unit::Run { force_n, .. } => {
                let (row, recording) = run(column, &self.plan.pulses, force_n, &self.criteria)?;
                let (base, arm) = excursions(&recording);
                let summary = row.summary.as_ref();
                let saturation = summary.map(|s| s.saturation_fraction * s.duration_s);
                Ok(Outcome::Run(RunMetrics {
                    force_n,
                    stable: row.stable,
                    reason: row.reason.clone(),
                    rms_position_error_m: summary.and_then(|s| finite(s.rms_position_error_m)),
                    base_displacement_m: base,
                    arm_excursion_rad: arm,
                    saturation_time_s: saturation.and_then(finite),
                    peak_tilt_deg: finite(row.peak_tilt_deg),
                    time_s: row.time_s,
                }))
            }
            Unit::Limit { .. } => {
                let mut reasons: Vec<(f64, String)> = Vec::new();
                let found = self.search.run(|a| {
                    let (row, _) = run(column, &self.plan.pulses, a, &self.criteria)?;
                    reasons.push((a, row.reason));
                    Ok::<_, ExperimentError>(row.stable)
                })?;
                let failure_reason = found
                    .failure
                    .and_then(|f| reasons.iter().find(|(a, _)| *a == f))
                    .map(|(_, r)| r.clone())
                    .unwrap_or_default();
                Ok(Outcome::Limit(PairLimit {
                    limit_n: found.limit,
                    failure_n: found.failure,
                    runs: found.probes.len(),
                    failure_reason,
                }))
            }
        }
    }

    fn write(
        &self,
        units: &[Unit],
        results: &[Outcome],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        let from = self.search.from;
        let mut runs_csv = CsvText::new(RUNS_HEADER);
        let mut limits_csv = CsvText::new(LIMITS_HEADER);
        let n_f = self.settings.formulations.len();
        let n_w = self.settings.weightings.len();
        let mut limits: Vec<Option<&PairLimit>> = vec![None; n_f * n_w];
        let mut runs: Vec<(usize, &RunMetrics)> = Vec::new();
        for (u, r) in units.iter().zip(results) {
            let (f, w) = self.pair(u.column());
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
        let formulations = &self.settings.formulations;
        let mut md = String::new();
        let p = &self.plan.pulses;
        let _ = writeln!(md, "## Weightings\n");
        let _ = writeln!(
            md,
            "{} run. Every pseudoinverse weighting of eq. (14) (rows) with every QP formulation of \
             Table I (columns, with Table I's joint-limit rows), under Table I's train of {} pulses \
             of {} s, {} s apart, along {:?} (runs of {} s), stable as in Table I. The limit is \
             searched as in the envelope study: a bracket from {} N in steps of {} N growing \
             {}-fold up to {} N, then bisection to {} N.\n",
            if self.quick { "Quick" } else { "Full" },
            p.count,
            p.width,
            p.gap,
            p.direction,
            p.duration(),
            from,
            self.search.first_step,
            self.search.growth,
            self.search.to,
            self.search.resolution
        );
        let _ = writeln!(
            md,
            "The weightings (W of eq. 14; a larger weight moves that part less):\n"
        );
        for w in &self.settings.weightings {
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
        for (w, weighting) in self.settings.weightings.iter().enumerate() {
            let _ = write!(md, "| {} |", weighting.name);
            let mut row = Vec::new();
            for f in 0..n_f {
                let l = limits[f * n_w + w];
                let _ = write!(
                    md,
                    " {} |",
                    l.map_or(String::new(), |l| limit_text(l, from))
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
        for &a in self.amplitudes() {
            let _ = writeln!(
                md,
                "### Runs at {a} N\n\n| formulation | weighting | verdict | EE RMS error (m) | \
                 base displacement (m) | arm excursion (rad) | saturated (s) | peak tilt (deg) |\n\
                 |---|---|---|---:|---:|---:|---:|---:|"
            );
            for (c, m) in runs.iter().filter(|(_, m)| m.force_n == a) {
                let (f, w) = self.pair(*c);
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
        let mut written = Vec::new();
        for (name, text) in files {
            crate::output::write(&out.join(name), &text)?;
            written.push(PathBuf::from(name));
        }
        Ok(Section {
            markdown: md,
            figures: vec![figure],
            files: written,
            ..Default::default()
        })
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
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

#[cfg(test)]
mod settings_tests {
    use super::*;

    const GOOD: &str = "table1 = \"table1.toml\"\nformulations = [\"joint-space\"]\n\
                        amplitudes = [6.0, 7.0]\n[[weightings]]\nname = \"identity\"\n\
                        weighting = { kind = \"identity\" }\n[search]\nfirst_step = 1.0\n\
                        growth = 2.0\n[quick]\namplitudes = [6.0]\n";

    fn error(text: &str) -> String {
        WeightingsSettings::from_str(text, Path::new("w.toml"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn good_settings_parse_and_bad_ones_name_their_key() {
        let s = WeightingsSettings::from_str(GOOD, Path::new("w.toml")).unwrap();
        assert_eq!(s.weightings[0].name, "identity");
        let e = error(&GOOD.replace("[6.0, 7.0]", "[7.0, 6.0]"));
        assert!(e.contains("amplitudes"), "{e}");
        let e = error(&GOOD.replace("{ kind = \"identity\" }", "{ arm = 1.0 }"));
        assert!(e.contains("weightings[0].weighting"), "{e}");
        let e = error(&GOOD.replace("growth = 2.0", "growth = 0.0"));
        assert!(e.contains("search.growth"), "{e}");
    }
}
