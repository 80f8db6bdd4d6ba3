//! `solvers`: a closed loop recorded with the active-set solver (every
//! step's QP), replayed through every solver in order and warm-started as
//! in the loop: the solve-time distribution (a measurement, kept apart from
//! the deterministic tables), the suboptimality against the best objective
//! of each problem, and the closed loop each solver drives (its largest EE
//! difference to the active set's over the run).

mod run;
pub mod settings;
mod write;

use std::collections::BTreeMap;
use std::path::Path;

use aphri_sim::Scenario;
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::settings::scenario_beside;
pub use settings::{Settings, SolverEntry};

/// The study's name (binary, output folder).
pub const NAME: &str = "solvers";

/// A solve's time, measured: not deterministic, kept out of the tables.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Timing {
    /// Every solve of every pass, ns, in the order solved.
    pub solve_ns: Vec<u64>,
}

/// What one solver gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverResult {
    /// Its name in the settings.
    pub name: String,
    /// The built-in solver.
    pub kind: String,
    /// Problems in the recorded sequence.
    pub problems: usize,
    /// The objective `1/2 u'Pu + f'u` of its answer to each problem (first pass).
    pub objectives: Vec<f64>,
    /// The scaled primal infeasibility of its answer to each problem.
    pub primal: Vec<f64>,
    /// The control time of each problem, s.
    pub times: Vec<f64>,
    /// Largest scaled KKT residual over the problems (none: a NaN answer).
    pub max_kkt: Option<f64>,
    /// Median scaled KKT residual.
    pub median_kkt: Option<f64>,
    /// Largest scaled primal infeasibility.
    pub max_primal: Option<f64>,
    /// Mean iterations per solve.
    pub mean_iterations: f64,
    /// Solves per status.
    pub statuses: BTreeMap<String, usize>,
    /// The closed loop it drives completed.
    pub completed: bool,
    /// Why that loop stopped early (empty when completed).
    pub reason: String,
    /// Largest EE distance to the desired position in its own closed loop, m.
    pub max_ee_error_m: f64,
    /// Largest EE position difference to the reference's closed loop over
    /// the control steps both reached, m.
    pub max_ee_difference_m: f64,
    /// The trace of that difference (every `trace_every`-th step): time, s.
    pub trace_t: Vec<f64>,
    /// The difference, m.
    pub trace_difference: Vec<f64>,
    /// The solve times (a measurement).
    pub timing: Timing,
}

/// The study.
#[derive(Debug)]
pub struct Solvers {
    settings: Settings,
    text: String,
    base: Scenario,
    quick: bool,
    duration: f64,
    passes: usize,
    /// Indices of the solvers this build has.
    available: Vec<usize>,
    notes: Vec<String>,
}

/// The median of `v` (sorted copy; none when empty or with a NaN).
pub fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() || v.iter().any(|x| x.is_nan()) {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    Some(s[s.len() / 2])
}

impl Solvers {
    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The solvers skipped (not in this build).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Whether this is the `--quick` study.
    pub fn quick(&self) -> bool {
        self.quick
    }

    /// The run's duration, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The replay passes.
    pub fn passes(&self) -> usize {
        self.passes
    }
}

impl Study for Solvers {
    type Unit = usize;
    type Result = SolverResult;

    const NAME: &'static str = NAME;

    /// Reads the settings and the base scenario.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let (settings, text) = Settings::from_file(config)?;
        let base = scenario_beside(config, &settings.scenario, NAME)?;
        let mut available = Vec::new();
        let mut notes = Vec::new();
        for (i, s) in settings.solvers.iter().enumerate() {
            if s.kind.available() {
                available.push(i);
            } else {
                notes.push(format!(
                    "{} ({}) skipped: not in this build (cargo feature `{}`)",
                    s.name, s.kind, s.kind
                ));
            }
        }
        let (duration, passes) = if quick {
            (settings.quick.duration, settings.quick.passes)
        } else {
            (settings.duration, settings.passes)
        };
        Ok(Self {
            settings,
            text,
            base,
            quick,
            duration,
            passes,
            available,
            notes,
        })
    }

    /// The available solvers, in the settings' order.
    fn units(&self) -> Vec<usize> {
        self.available.clone()
    }

    fn run_unit(&self, unit: &usize) -> Result<SolverResult, ExperimentError> {
        run::run(self, unit)
    }

    fn write(
        &self,
        _units: &[usize],
        results: &[SolverResult],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        write::write(self, results, out)
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
}
