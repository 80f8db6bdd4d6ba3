//! Replaying a recorded sequence through a solver, as in a control loop:
//! in order, warm-started, each solve timed with [`Instant`].

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;

use crate::{InputQp, InputSolver, KktWorkspace, QpError, Solution, kkt_residual_with};

/// What `aphri qp replay` prints (one JSON object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// Solver name.
    pub solver: String,
    /// Problems solved.
    pub count: usize,
    /// Median wall time of one `solve` call, nanoseconds.
    pub median_ns: u64,
    /// 99th percentile (nearest rank), nanoseconds.
    pub p99_ns: u64,
    /// Longest solve, nanoseconds.
    pub max_ns: u64,
    /// The fastest of `passes` further passes, each timed as a whole (no
    /// per-solve clock reads, no residuals), divided by the sequence length:
    /// nanoseconds per solve. Interference from other jobs only ever adds
    /// time, so this is the steadiest figure for comparing two builds on a
    /// shared machine.
    pub best_pass_ns_per_solve: f64,
    /// Largest scaled KKT residual ([`crate::kkt_residual`]) over the solves
    /// (PSFL's measures its distance from the QP optimum; infinite if a
    /// solve produced NaN).
    pub max_kkt_residual: f64,
    /// Mean iterations per solve.
    pub mean_iterations: f64,
    /// How many solves ended with each status.
    pub statuses: BTreeMap<String, usize>,
}

/// Solves `seq` in order with `solver` (set up here for the largest row
/// count), timing each `solve`. All problems must have the same `n`.
pub fn replay(seq: &[InputQp], solver: &mut dyn InputSolver) -> Result<ReplayReport, QpError> {
    replay_repeated(seq, solver, 1)
}

/// [`replay`] of `seq` `passes` times in a row (at least once), the warm
/// start carried from the end of one pass to the start of the next; the
/// statistics are over every solve. More passes give a steadier 99th
/// percentile on a noisy machine, and after the first pass the problems'
/// data is no longer touched for the first time. Then `passes` more passes,
/// each timed as one block, for [`ReplayReport::best_pass_ns_per_solve`].
pub fn replay_repeated(
    seq: &[InputQp],
    solver: &mut dyn InputSolver,
    passes: usize,
) -> Result<ReplayReport, QpError> {
    let n = seq.first().map_or(0, InputQp::n);
    let cap = seq.iter().map(InputQp::m).max().unwrap_or(0);
    if let Some(bad) = seq.iter().find(|q| q.n() != n) {
        return Err(QpError::dimension("replay: n of every problem", n, bad.n()));
    }
    solver.setup(n, cap)?;
    let mut sol = Solution::new(n, cap);
    let mut ws = KktWorkspace::new(n, cap);
    let passes = passes.max(1);
    let mut times = Vec::with_capacity(seq.len() * passes);
    let mut max_kkt = 0.0_f64;
    let mut iterations = 0usize;
    let mut statuses = BTreeMap::new();
    for qp in (0..passes).flat_map(|_| seq) {
        let start = Instant::now();
        solver.solve(qp, &mut sol)?;
        let ns = start.elapsed().as_nanos();
        times.push(u64::try_from(ns).unwrap_or(u64::MAX));
        let r = kkt_residual_with(qp, &sol, &mut ws).max();
        max_kkt = max_kkt.max(if r.is_nan() { f64::INFINITY } else { r });
        iterations += sol.iterations;
        *statuses.entry(sol.status.as_str().to_string()).or_insert(0) += 1;
    }
    let mut best_pass = f64::INFINITY;
    for _ in 0..passes {
        let start = Instant::now();
        for qp in seq {
            solver.solve(qp, &mut sol)?;
        }
        best_pass = best_pass.min(start.elapsed().as_nanos() as f64);
    }
    times.sort_unstable();
    let count = times.len();
    let rank = |q: f64| {
        if count == 0 {
            0
        } else {
            let k = ((q * count as f64).ceil() as usize).clamp(1, count);
            times[k - 1]
        }
    };
    Ok(ReplayReport {
        solver: solver.name().to_string(),
        count,
        median_ns: rank(0.5),
        p99_ns: rank(0.99),
        max_ns: times.last().copied().unwrap_or(0),
        best_pass_ns_per_solve: if seq.is_empty() {
            0.0
        } else {
            best_pass / seq.len() as f64
        },
        max_kkt_residual: max_kkt,
        mean_iterations: if count == 0 {
            0.0
        } else {
            iterations as f64 / count as f64
        },
        statuses,
    })
}
