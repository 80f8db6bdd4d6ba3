//! The weightings study: each pseudoinverse weighting of eq. (14) crossed
//! with each QP formulation of Table I, under Table I's pulse train at a
//! few amplitudes around PSFL's limit (how the EE tracks, how far the base
//! and the arm move, how long the inputs saturate, how far the base
//! tilts), and the stability limit of each pair (settings:
//! `experiments/weightings.toml`).
//!
//! A unit is one run of a pair at one amplitude, or the limit search of a
//! pair ([`crate::studies::envelope::run::Search`]).

pub mod run;
pub mod settings;
pub mod write;

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::toml_merge::merge;
use crate::studies::envelope::run::Search;
use crate::studies::table1::columns::{Column, columns};
use crate::studies::table1::reference::Table1Ref;
use crate::studies::table1::settings::{Criteria, Plan, Scheme};

pub use settings::{NamedWeighting, QuickWeightings, WeightingsSettings};
pub use write::{LIMITS_HEADER, RUNS_HEADER};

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

impl Study for Weightings {
    type Unit = Unit;
    type Result = Outcome;

    const NAME: &'static str = "weightings";

    /// Reads `config` and the Table I settings it names.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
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
        run::run_unit(self, unit)
    }

    fn write(
        &self,
        units: &[Unit],
        results: &[Outcome],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        write::write(self, units, results, out)
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
}
