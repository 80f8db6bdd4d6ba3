//! One unit of the solvers study: a solver replays the recorded QPs (its
//! solve times, objectives, KKT residuals) and drives its own closed loop.

use std::collections::BTreeMap;
use std::time::Instant;

use aphri_control::SolverConfig;
use aphri_qp::{InputQp, InputSolver, KktWorkspace, Solution, Solver, kkt_residual_with};
use aphri_sim::{RunStatus, Scenario};
use nalgebra::Vector3;

use super::{NAME, SolverEntry, SolverResult, Solvers, Timing, median};
use crate::framework::error::ExperimentError;
use crate::shared::verdict::stop_reason;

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
impl Solvers {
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

/// The result of unit `unit`: the solver `settings.solvers[unit]`.
pub(super) fn run(study: &Solvers, unit: &usize) -> Result<SolverResult, ExperimentError> {
    let entry = &study.settings.solvers[*unit];
    let reference = &study.settings.solvers[0];
    // The recorded run (the same for every unit: the loop is deterministic).
    let LoopRun {
        ee: ref_ee,
        qps: seq,
        times,
        ..
    } = study.closed_loop(reference, true)?;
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
    let mut solve_ns = Vec::with_capacity(seq.len() * study.passes);
    for pass in 0..study.passes {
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
    } = study.closed_loop(entry, false)?;
    let rows = ee.len().min(ref_ee.len());
    let diff: Vec<f64> = (0..rows).map(|k| (ee[k] - ref_ee[k]).norm()).collect();
    let every = study.settings.trace_every;
    let dt = 1.0 / study.base.spec.rates.control;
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
