//! Run statistics, gathered step by step without allocating and in bounded
//! memory, and the summary written to `summary.json`.

use aphri_control::StepReport;
use serde::{Deserialize, Serialize};

use crate::histogram::DurationHistogram;
use crate::outcome::{RunResult, RunStatus};

/// The figures of one run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `completed` or `unstable`.
    pub status: RunStatus,
    /// Why an unstable run stopped (empty when completed).
    pub reason: String,
    /// Simulated time reached, s.
    pub duration_s: f64,
    /// Control steps taken.
    pub steps: usize,
    /// Max of `e_E' e_E` over the run (eq. 13's error, reference against
    /// actual; the figure of the paper's Table I).
    pub max_sq_error: f64,
    /// RMS of the position part of `e_E`, m.
    pub rms_position_error_m: f64,
    /// RMS of the orientation part of `e_E`, rad.
    pub rms_orientation_error_rad: f64,
    /// Fraction of control steps with at least one input saturated.
    pub saturation_fraction: f64,
    /// Largest base tilt, deg, over every state the divergence checks saw
    /// (the one that stopped an unstable run included).
    pub peak_tilt_deg: f64,
    /// Control steps on which a fallback input replaced the solver's answer.
    pub fallback_steps: usize,
    /// Control steps on which the controller absorbed a failure of one of
    /// its parts instead of refusing the step (`StepReport::faults`: a
    /// supervisor or filter that failed, a non-finite objective, a failing
    /// weighting, an inner solve's `Err`).
    pub fault_steps: usize,
    /// The first such failure, as text (empty when none).
    pub first_fault: String,
    /// The measured wall times: not part of `summary.json`, whose bytes
    /// depend only on the scenario (`aphri simulate` writes them to
    /// `timing.json`).
    #[serde(skip)]
    pub timing: Timing,
}

/// The wall times of one run (`timing.json`): they differ from run to run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Timing {
    /// Median wall time of the inner loop per control step, ns (to 0.8 %,
    /// [`DurationHistogram`]).
    pub solve_time_median_ns: f64,
    /// 99th percentile of the same, ns.
    pub solve_time_p99_ns: f64,
    /// Simulated time over wall time (0 when not timed).
    pub realtime_factor: f64,
}

/// Running statistics of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    steps: usize,
    max_sq_error: f64,
    sum_sq_position: f64,
    sum_sq_orientation: f64,
    saturated_steps: usize,
    fallback_steps: usize,
    fault_steps: usize,
    first_fault: Option<String>,
    peak_tilt: f64,
    solve_times: DurationHistogram,
    wall_time: f64,
}

impl Default for Stats {
    fn default() -> Self {
        Self {
            steps: 0,
            max_sq_error: 0.0,
            sum_sq_position: 0.0,
            sum_sq_orientation: 0.0,
            saturated_steps: 0,
            fallback_steps: 0,
            fault_steps: 0,
            first_fault: None,
            peak_tilt: 0.0,
            solve_times: DurationHistogram::default(),
            wall_time: 0.0,
        }
    }
}

impl Stats {
    /// No step yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts the base tilt of a state the divergence checks saw, deg.
    pub fn observe_tilt(&mut self, deg: f64) {
        self.peak_tilt = self.peak_tilt.max(deg);
    }

    /// Adds one control step.
    pub fn add(&mut self, report: &StepReport, saturated: bool) {
        let e = &report.pose_error;
        let sq_p = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        let sq_r = e[3] * e[3] + e[4] * e[4] + e[5] * e[5];
        self.steps += 1;
        self.max_sq_error = self.max_sq_error.max(sq_p + sq_r);
        self.sum_sq_position += sq_p;
        self.sum_sq_orientation += sq_r;
        self.saturated_steps += usize::from(saturated);
        self.fallback_steps += usize::from(report.inner.fallback.is_some());
        if report.faults.any() {
            self.fault_steps += 1;
            if self.first_fault.is_none() {
                self.first_fault = Some(first_fault_text(report));
            }
        }
        self.solve_times.add(report.solve_time_ns);
    }

    /// Records the run's wall time, s.
    pub fn set_wall_time(&mut self, seconds: f64) {
        self.wall_time = seconds;
    }

    /// Control steps added so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Max of `e_E' e_E` so far.
    pub fn max_sq_error(&self) -> f64 {
        self.max_sq_error
    }

    /// The summary of a run that ended with `result`.
    pub fn summary(&self, result: &RunResult) -> Summary {
        let n = self.steps.max(1) as f64;
        Summary {
            status: result.status,
            reason: result
                .reason
                .as_ref()
                .map(|r| r.to_string())
                .unwrap_or_default(),
            duration_s: result.time,
            steps: result.steps,
            max_sq_error: self.max_sq_error,
            rms_position_error_m: (self.sum_sq_position / n).sqrt(),
            rms_orientation_error_rad: (self.sum_sq_orientation / n).sqrt(),
            saturation_fraction: self.saturated_steps as f64 / n,
            peak_tilt_deg: self.peak_tilt,
            fallback_steps: self.fallback_steps,
            fault_steps: self.fault_steps,
            first_fault: self.first_fault.clone().unwrap_or_default(),
            timing: Timing {
                solve_time_median_ns: self.solve_times.quantile(0.5),
                solve_time_p99_ns: self.solve_times.quantile(0.99),
                realtime_factor: if self.wall_time > 0.0 {
                    result.time / self.wall_time
                } else {
                    0.0
                },
            },
        }
    }
}

/// The first absorbed failure of a step, named by its part (allocates: only
/// at the first faulty step of a run).
fn first_fault_text(report: &StepReport) -> String {
    report
        .faults
        .parts()
        .next()
        .map(|(name, e)| format!("{name}: {e}"))
        .unwrap_or_default()
}
