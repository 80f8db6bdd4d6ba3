//! `solvers`: a closed loop recorded with the active-set solver (every
//! step's QP), replayed through every solver in order and warm-started as
//! in the loop: the solve-time distribution (a measurement, kept apart from
//! the deterministic tables), the suboptimality against the best objective
//! of each problem, and the closed loop each solver drives (its largest EE
//! difference to the active set's over the run).

pub mod settings;
mod write;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use aphri_control::SolverConfig;
use aphri_qp::{InputQp, InputSolver, KktWorkspace, Solution, Solver, kkt_residual_with};
use aphri_sim::{RunStatus, Scenario};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::verdict::stop_reason;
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

/// A closed loop's outcome: the EE position at every control step, the
/// QP of every step and its time (when recorded), and whether it completed
/// (why not).
struct LoopRun {
    ee: Vec<Vector3<f64>>,
    /// The largest EE distance to the desired position, m.
    max_error: f64,
    qps: Vec<InputQp>,
    times: Vec<f64>,
    completed: bool,
    reason: String,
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

    fn scenario(&self, entry: &SolverEntry) -> Result<Scenario, ExperimentError> {
        let mut scenario = self.base.clone();
        let spec = &mut scenario.spec;
        spec.duration = self.duration;
        spec.record.enabled = true;
        spec.record.every = 1;
        spec.controller.shortcut.enabled = false;
        spec.controller.solver = SolverConfig {
            kind: entry.kind.name().to_owned(),
            settings: entry.settings.clone(),
        };
        scenario
            .validate()
            .map_err(|source| ExperimentError::Scenario {
                scheme: entry.name.clone(),
                source,
            })?;
        Ok(scenario)
    }

    /// Runs the closed loop with `entry`'s solver: the EE positions at
    /// every control step, the QP of every step when `record`, and the
    /// run's outcome (completed, reason).
    fn closed_loop(&self, entry: &SolverEntry, record: bool) -> Result<LoopRun, ExperimentError> {
        let scenario = self.scenario(entry)?;
        let mut sim = scenario
            .build()
            .map_err(|source| ExperimentError::Scenario {
                scheme: entry.name.clone(),
                source,
            })?;
        let mut qps = Vec::new();
        let mut times = Vec::new();
        let result = loop {
            let t = sim.time();
            let done = sim.step();
            if record
                && done.is_none()
                && let Some(qp) = sim.controller().last_qp(0)
            {
                qps.push(qp.clone());
                times.push(t);
            }
            if let Some(r) = done {
                break r;
            }
        };
        let rec = sim.recording();
        let col = |n: &str| -> Result<Vec<f64>, ExperimentError> {
            rec.column(n)
                .map(|c| c.collect())
                .ok_or_else(|| ExperimentError::Recording {
                    scheme: entry.name.clone(),
                    force_n: 0.0,
                    reason: format!("the recording has no column {n}"),
                })
        };
        let (x, y, z) = (col("ee_x[m]")?, col("ee_y[m]")?, col("ee_z[m]")?);
        let (dx, dy, dz) = (
            col("desired_x[m]")?,
            col("desired_y[m]")?,
            col("desired_z[m]")?,
        );
        let ee: Vec<Vector3<f64>> = (0..x.len())
            .map(|k| Vector3::new(x[k], y[k], z[k]))
            .collect();
        let max_error = (0..x.len())
            .map(|k| (ee[k] - Vector3::new(dx[k], dy[k], dz[k])).norm())
            .fold(0.0, f64::max);
        let completed = result.status == RunStatus::Completed;
        let reason = stop_reason(&result).unwrap_or_default();
        Ok(LoopRun {
            ee,
            max_error,
            qps,
            times,
            completed,
            reason,
        })
    }
}

impl Study for Solvers {
    type Unit = usize;
    type Result = SolverResult;

    const NAME: &'static str = NAME;

    /// Reads the settings and the base scenario.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let (settings, text) = Settings::from_file(config)?;
        let dir = config
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let base = Scenario::from_file(&dir.join(&settings.scenario)).map_err(|source| {
            ExperimentError::Scenario {
                scheme: NAME.into(),
                source,
            }
        })?;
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
        let entry = &self.settings.solvers[*unit];
        let reference = &self.settings.solvers[0];
        // The recorded run (the same for every unit: the loop is deterministic).
        let LoopRun {
            ee: ref_ee,
            qps: seq,
            times,
            ..
        } = self.closed_loop(reference, true)?;
        let solver_err = |e: aphri_qp::QpError| ExperimentError::Config {
            file: NAME.into(),
            line: None,
            key: format!("solvers[{unit}]"),
            reason: e.to_string(),
        };
        let mut solver = Solver::new(entry.kind, &entry.settings).map_err(solver_err)?;
        let n = seq.first().map_or(0, InputQp::n);
        let cap = seq.iter().map(InputQp::m).max().unwrap_or(0);
        solver.setup(n, cap).map_err(solver_err)?;
        let mut sol = Solution::new(n, cap);
        let mut ws = KktWorkspace::new(n, cap);
        let mut objectives = Vec::with_capacity(seq.len());
        let mut kkt = Vec::with_capacity(seq.len());
        let mut primal = Vec::with_capacity(seq.len());
        let mut statuses = BTreeMap::new();
        let mut iterations = 0usize;
        let mut solve_ns = Vec::with_capacity(seq.len() * self.passes);
        for pass in 0..self.passes {
            for qp in &seq {
                let start = Instant::now();
                solver.solve(qp, &mut sol).map_err(solver_err)?;
                let ns = start.elapsed().as_nanos();
                solve_ns.push(u64::try_from(ns).unwrap_or(u64::MAX));
                if pass == 0 {
                    objectives.push(qp.objective(&sol.u));
                    let r = kkt_residual_with(qp, &sol, &mut ws);
                    kkt.push(r.max());
                    primal.push(r.primal);
                    iterations += sol.iterations;
                    *statuses.entry(sol.status.as_str().to_owned()).or_insert(0) += 1;
                }
            }
        }
        let finite_max = |v: &[f64]| {
            if v.iter().any(|x| !x.is_finite()) {
                None
            } else {
                Some(v.iter().copied().fold(0.0, f64::max))
            }
        };
        // The loop this solver drives, against the recorded one.
        let LoopRun {
            ee,
            max_error,
            completed,
            reason,
            ..
        } = self.closed_loop(entry, false)?;
        let rows = ee.len().min(ref_ee.len());
        let diff: Vec<f64> = (0..rows).map(|k| (ee[k] - ref_ee[k]).norm()).collect();
        let every = self.settings.trace_every;
        let dt = 1.0 / self.base.spec.rates.control;
        let keep: Vec<usize> = (0..rows)
            .filter(|k| k % every == 0 || k + 1 == rows)
            .collect();
        Ok(SolverResult {
            name: entry.name.clone(),
            kind: entry.kind.name().to_owned(),
            problems: seq.len(),
            // A non-finite answer (flagged by `max_kkt: None`) as the
            // largest finite number, so that the result survives JSON.
            objectives: objectives
                .into_iter()
                .map(|o| if o.is_finite() { o } else { f64::MAX })
                .collect(),
            times,
            max_kkt: finite_max(&kkt),
            median_kkt: median(&kkt),
            max_primal: finite_max(&primal),
            primal: primal
                .iter()
                .map(|p| if p.is_finite() { *p } else { f64::MAX })
                .collect(),
            mean_iterations: if seq.is_empty() {
                0.0
            } else {
                iterations as f64 / seq.len() as f64
            },
            statuses,
            completed,
            reason,
            max_ee_error_m: max_error,
            max_ee_difference_m: diff.iter().copied().fold(0.0, f64::max),
            trace_t: keep.iter().map(|&k| k as f64 * dt).collect(),
            trace_difference: keep.iter().map(|&k| diff[k]).collect(),
            timing: Timing { solve_ns },
        })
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
