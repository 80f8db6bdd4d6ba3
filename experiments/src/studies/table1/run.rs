//! One run of a column at one amplitude, and its verdict (held to the
//! desired pose, [`crate::shared::verdict`]).

use aphri_sim::{HumanSettings, Recording, Scenario, Summary};
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::verdict::{Criterion, HeldTo, VerdictError};
use crate::studies::table1::columns::Column;
use crate::studies::table1::settings::{Criteria, PulseSettings};

/// The outcome of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// The column's scheme (with the variant's suffix).
    pub scheme: String,
    /// The solver.
    pub solver: String,
    /// The variant.
    pub variant: String,
    /// The pulse amplitude, N.
    pub force_n: f64,
    /// Max of `e_E' e_E` over the run (until it stopped, when unstable).
    pub max_sq_error: f64,
    /// The verdict.
    pub stable: bool,
    /// Why it is unstable (empty when stable).
    pub reason: String,
    /// Largest base tilt, deg.
    pub peak_tilt_deg: f64,
    /// Simulated time reached, s.
    pub time_s: f64,
    /// Largest EE position error to the desired pose over the final
    /// window, m (none when the run stopped early).
    pub final_position_error_m: Option<f64>,
    /// Largest EE orientation error over the final window, rad.
    pub final_orientation_error_rad: Option<f64>,
    /// The simulator's summary (holds wall times: not in the tables).
    #[serde(skip)]
    pub summary: Option<Summary>,
}

/// The scenario of `column` at `amplitude`: the pulse train, the duration
/// and the tilt bound set on the column's spec.
pub fn scenario_at(
    column: &Column,
    pulses: &PulseSettings,
    amplitude: f64,
    criteria: &Criteria,
) -> Scenario {
    let mut scenario = column.scenario.clone();
    let spec = &mut scenario.spec;
    spec.human = HumanSettings::PulseTrain(pulses.train(amplitude));
    spec.duration = pulses.duration();
    spec.stop.max_tilt_deg = criteria.max_tilt_deg;
    spec.record.enabled = true;
    scenario
}

/// Runs `column` at `amplitude`; returns the row and the recording.
pub fn run(
    column: &Column,
    pulses: &PulseSettings,
    amplitude: f64,
    criteria: &Criteria,
) -> Result<(RunRow, Recording), ExperimentError> {
    let scenario = scenario_at(column, pulses, amplitude, criteria);
    let wrap = |source| ExperimentError::Scenario {
        scheme: format!("{} [{}] at {amplitude} N", column.scheme, column.solver),
        source,
    };
    scenario.validate().map_err(wrap)?;
    let mut sim = scenario.build().map_err(wrap)?;
    let result = sim.run();
    let summary = sim.summary();
    let recording = sim.recording();
    let criterion = Criterion {
        held_to: HeldTo::DesiredPose,
        max_tilt_deg: criteria.max_tilt_deg,
        window: criteria.window,
        max_position_error: criteria.max_position_error,
        max_orientation_error: criteria.max_orientation_error,
    };
    let verdict = criterion
        .judge(&scenario, &result, &summary, recording)
        .map_err(|e| match e {
            VerdictError::Scenario(source) => wrap(source),
            VerdictError::Recording(reason) => ExperimentError::Recording {
                scheme: column.scheme.clone(),
                force_n: amplitude,
                reason,
            },
        })?;
    let row = RunRow {
        scheme: column.scheme.clone(),
        solver: column.solver.clone(),
        variant: column.variant.clone(),
        force_n: amplitude,
        max_sq_error: summary.max_sq_error,
        stable: verdict.stable,
        reason: verdict.reason,
        peak_tilt_deg: summary.peak_tilt_deg,
        time_s: verdict.time_s,
        final_position_error_m: verdict.final_position_error_m,
        final_orientation_error_rad: verdict.final_orientation_error_rad,
        summary: Some(summary),
    };
    Ok((row, recording.clone()))
}
