//! The mismatch Monte Carlo: Table I's limit when the plant is not the
//! controller's model. Each sample is a plant drawn from a seed (link
//! masses, inertias and centres of mass, the thrust coefficient; the
//! measurement noise's seed), on a Table I plant variant (rotor lag by
//! default); each scheme named in `experiments/mismatch.toml` (a scheme of
//! `table1.toml`) keeps the nominal model. A unit is one (sample, scheme):
//! its limit under Table I's verdict and under "the run completes" (the
//! pulse train, the amplitude grid, the bisection and the criteria of
//! `table1.toml`), its verdicts at one fixed amplitude and without a push.

pub mod draw;
mod run;
pub mod settings;
pub mod write;

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::bisect::Limit;
use crate::studies::table1::columns::{Column, columns, load_base};
use crate::studies::table1::reference::Table1Ref;
use crate::studies::table1::run::RunRow;
use crate::studies::table1::settings::{BaseScenario, Criteria, Plan};

use draw::Sample;
use settings::MismatchStudySettings;

/// A unit: indices into the samples and the schemes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// The sample (an index into [`MismatchStudy::samples`]).
    pub sample: usize,
    /// The scheme (an index into [`MismatchStudy::columns`]).
    pub scheme: usize,
}

/// Why a run was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stage {
    /// On Table I's grid, walking up to the first failure.
    Grid,
    /// A probe of the bisection.
    Bisection,
    /// At the fixed amplitude (when neither the grid nor the bisection ran it).
    Fixed,
    /// Without a push (0 N): whether the plant holds its pose at all.
    Hover,
}

impl Stage {
    /// Its name in the tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            Stage::Grid => "grid",
            Stage::Bisection => "bisection",
            Stage::Fixed => "fixed",
            Stage::Hover => "hover",
        }
    }
}

/// One run of a unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// Why it ran.
    pub stage: Stage,
    /// The pulse amplitude, N.
    pub amplitude_n: f64,
    /// Table I's verdict.
    pub stable: bool,
    /// Whether the run completed within the stop bounds.
    pub completed: bool,
    /// Simulated time reached, s.
    pub time_s: f64,
    /// Max `e_E' e_E` (none when not finite).
    pub max_sq_error: Option<f64>,
    /// Largest EE position error in the final window, m (none when the run
    /// stopped early).
    pub final_position_error_m: Option<f64>,
    /// Why it is unstable (empty when stable).
    pub reason: String,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl Probe {
    fn new(stage: Stage, row: &RunRow) -> Self {
        Self {
            stage,
            amplitude_n: row.force_n,
            stable: row.stable,
            // The final errors are measured exactly when the run completed
            // with its tilt under the bound.
            completed: row.final_position_error_m.is_some(),
            time_s: row.time_s,
            max_sq_error: finite(row.max_sq_error),
            final_position_error_m: row.final_position_error_m.and_then(finite),
            reason: row.reason.clone(),
        }
    }
}

/// The two verdicts a limit is found for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Table I's: the run completes and the EE is back on the desired pose
    /// in the final window.
    Table1,
    /// The run completes: it stays within the simulator's stop bounds
    /// (finite state, tilt under the bound, EE within its distance) to the
    /// end, wherever the EE ends up.
    Completes,
}

impl Verdict {
    /// Both, in the tables' order.
    pub const ALL: [Verdict; 2] = [Verdict::Table1, Verdict::Completes];

    /// Its name in the tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Table1 => "table1",
            Verdict::Completes => "completes",
        }
    }

    /// The verdict of `probe`.
    pub fn of(&self, probe: &Probe) -> bool {
        match self {
            Verdict::Table1 => probe.stable,
            Verdict::Completes => probe.completed,
        }
    }
}

/// A limit under one verdict, and that verdict at the fixed amplitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerdictLimit {
    /// The grid walked up to its first failure, then Table I's bisection.
    pub limit: Limit,
    /// The verdict at the fixed amplitude.
    pub at_fixed: bool,
}

/// A unit's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitResult {
    /// The sample's index.
    pub sample: usize,
    /// The scheme.
    pub scheme: String,
    /// Under Table I's verdict.
    pub table1: VerdictLimit,
    /// Under "the run completes".
    pub completes: VerdictLimit,
    /// Table I's verdict without a push (0 N).
    pub hover_stable: bool,
    /// Whether the run without a push completes.
    pub hover_completes: bool,
    /// Every run, in the order it ran (an amplitude runs once; both
    /// verdicts read it).
    pub runs: Vec<Probe>,
}

impl UnitResult {
    /// The limit under `verdict`.
    pub fn get(&self, verdict: Verdict) -> &VerdictLimit {
        match verdict {
            Verdict::Table1 => &self.table1,
            Verdict::Completes => &self.completes,
        }
    }
}

/// The study.
#[derive(Debug, Clone)]
pub struct MismatchStudy {
    /// The settings.
    pub settings: MismatchStudySettings,
    text: String,
    /// `--quick`.
    pub quick: bool,
    /// Table I's pulse train, grid, resolution and floor as run.
    pub plan: Plan,
    /// Table I's criteria.
    pub criteria: Criteria,
    /// The variant's column of each scheme, in the settings' order.
    pub columns: Vec<Column>,
    /// The samples, in order.
    pub samples: Vec<Sample>,
    /// The model's moving bodies, as perturbed.
    pub bodies: Vec<String>,
}

impl MismatchStudy {
    /// The column of scheme `scheme` on the plant of sample `sample`: the
    /// sample's mismatch and, unless nominal, the settings' noise with the
    /// sample's noise seed. The controller is the column's (nominal model).
    pub fn column(&self, sample: usize, scheme: usize) -> Column {
        let mut column = self.columns[scheme].clone();
        let s = &self.samples[sample];
        let spec = &mut column.scenario.spec;
        spec.plant.mismatch = s.mismatch.clone();
        if !s.nominal {
            spec.plant.noise = self.settings.noise;
            spec.seed = s.noise_seed;
        }
        column
    }
}

impl Study for MismatchStudy {
    type Unit = Unit;
    type Result = UnitResult;

    const NAME: &'static str = "mismatch";

    /// Reads the settings at `config`, table1's settings and scenario, and
    /// draws the samples.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let (settings, mut text) = MismatchStudySettings::from_file(config)?;
        let cfg = |key: &str, reason: String| ExperimentError::Config {
            file: config.display().to_string(),
            line: None,
            key: key.to_owned(),
            reason,
        };
        let t1 = Table1Ref::read(config, &settings.table1)?;
        let (table1, table1_path, table1_text) = (&t1.settings, &t1.file, &t1.text);
        if !table1.variants.iter().any(|v| v.name == settings.variant) {
            return Err(cfg(
                "variant",
                format!(
                    "{:?} is not a variant of {}",
                    settings.variant,
                    table1_path.display()
                ),
            ));
        }
        let plan = table1.plan(quick && settings.quick.table1_quick);
        let (all, _) = columns(table1, table1_path)?;
        let mut picked = Vec::new();
        for (i, name) in settings.schemes.iter().enumerate() {
            let column = all
                .iter()
                .find(|c| {
                    c.base_scheme == *name && c.variant == settings.variant && !c.solver_check
                })
                .ok_or_else(|| {
                    cfg(
                        &format!("schemes[{i}]"),
                        format!("{name:?} is not a scheme of {}", table1_path.display()),
                    )
                })?;
            picked.push(column.clone());
        }
        let first = picked
            .first()
            .ok_or_else(|| cfg("schemes", "must not be empty".into()))?;
        let model = first
            .scenario
            .load_model()
            .map_err(|source| ExperimentError::Scenario {
                scheme: first.scheme.clone(),
                source,
            })?;
        let bodies: Vec<String> = model.bodies().iter().map(|b| b.link.clone()).collect();
        let n = settings.samples(quick);
        let samples: Vec<Sample> = settings
            .nominal
            .then(|| draw::nominal(0))
            .into_iter()
            .chain((1..=n).map(|i| draw::draw(settings.seed, i, &bodies, &settings.perturbation)))
            .collect();
        // Table I's settings and scenario produce results too: fingerprint
        // and copy them with these settings (as comments, so that the file
        // stays this settings file).
        let mut quote = |name: &str, body: &str| {
            let _ = write!(text, "\n# {name} as read:\n");
            for line in body.lines() {
                let _ = writeln!(text, "#| {line}");
            }
        };
        quote(&table1_path.display().to_string(), table1_text);
        if let BaseScenario::File(f) = &table1.scenario {
            let (_, base_name, _) = load_base(&table1.scenario, table1_path)?;
            let path = table1_path
                .parent()
                .map(|d| d.join(f))
                .unwrap_or_else(|| f.clone());
            let scenario_text =
                std::fs::read_to_string(&path).map_err(|e| ExperimentError::io(&path, e))?;
            quote(&base_name, &scenario_text);
        }
        Ok(Self {
            criteria: table1.criteria.clone(),
            settings,
            text,
            quick,
            plan,
            columns: picked,
            samples,
            bodies,
        })
    }

    fn units(&self) -> Vec<Unit> {
        let k = self.columns.len();
        (0..self.samples.len())
            .flat_map(|sample| (0..k).map(move |scheme| Unit { sample, scheme }))
            .collect()
    }

    fn run_unit(&self, unit: &Unit) -> Result<UnitResult, ExperimentError> {
        run::run(self, unit)
    }

    fn write(
        &self,
        units: &[Unit],
        results: &[UnitResult],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        write::write(self, units, results, out)
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
}
