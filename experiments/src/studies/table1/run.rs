//! One run of a column at one amplitude, and its verdict.

use aphri_control::TrajectorySample;
use aphri_model::{Configuration, State};
use aphri_sim::{DesiredTrajectory, HumanSettings, Plant, Recording, RunStatus, Scenario, Summary};
use nalgebra::{DVector, Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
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
    let mut row = RunRow {
        scheme: column.scheme.clone(),
        solver: column.solver.clone(),
        variant: column.variant.clone(),
        force_n: amplitude,
        max_sq_error: summary.max_sq_error,
        stable: false,
        reason: String::new(),
        peak_tilt_deg: summary.peak_tilt_deg,
        time_s: summary.duration_s,
        final_position_error_m: None,
        final_orientation_error_rad: None,
        summary: None,
    };
    if result.status == RunStatus::Unstable {
        row.reason = result
            .reason
            .as_ref()
            .map(|r| format!("{r} at t = {:.3} s", result.time))
            .unwrap_or_else(|| "stopped early".into());
    } else if !under(summary.peak_tilt_deg, criteria.max_tilt_deg) {
        row.reason = format!(
            "peak base tilt {:.1} deg, not under {} deg",
            summary.peak_tilt_deg, criteria.max_tilt_deg
        );
    } else {
        let recording_error = |reason| ExperimentError::Recording {
            scheme: column.scheme.clone(),
            force_n: amplitude,
            reason,
        };
        let model = scenario.load_model().map_err(wrap)?;
        let initial = scenario.initial_state(&model).map_err(wrap)?;
        let desired = scenario.desired(&model, &initial).map_err(wrap)?;
        let mut plant = Plant::new(&model, &scenario.spec.plant).map_err(wrap)?;
        let (p, r) = final_errors(
            recording,
            pulses.duration() - criteria.window,
            &mut plant,
            &desired,
        )
        .map_err(recording_error)?;
        row.final_position_error_m = Some(p);
        row.final_orientation_error_rad = Some(r);
        if !under(p, criteria.max_position_error) {
            row.reason = format!(
                "EE position error {p:.4} m in the last {} s, not under {} m",
                criteria.window, criteria.max_position_error
            );
        } else if !under(r, criteria.max_orientation_error) {
            row.reason = format!(
                "EE orientation error {r:.4} rad in the last {} s, not under {} rad",
                criteria.window, criteria.max_orientation_error
            );
        } else {
            row.stable = true;
        }
    }
    let recording = recording.clone();
    row.summary = Some(summary);
    Ok((row, recording))
}

/// The largest EE position error (m) and orientation error (rad, the angle
/// of `R_d' R`) to the desired pose over the recorded rows from time `from`
/// on. The EE pose comes from the recorded state (`p_b`, `quat_b`, `q_a`)
/// through the plant's kinematics, the desired pose from `desired` at the
/// row's time, so the verdict does not rest on the simulator's recorded
/// pose columns; the angle is that of a quaternion, exact at any size (the
/// controller's `e_R` of eq. 13 has the magnitude `sin` of the angle).
pub fn final_errors(
    recording: &Recording,
    from: f64,
    plant: &mut Plant,
    desired: &impl DesiredTrajectory,
) -> Result<(f64, f64), String> {
    let col = |name: &str| {
        recording
            .column_index(name)
            .ok_or_else(|| format!("the recording has no column {name}"))
    };
    let t = col("t[s]")?;
    let p_b = [col("p_b_x[m]")?, col("p_b_y[m]")?, col("p_b_z[m]")?];
    let quat = [
        col("quat_b_w[1]")?,
        col("quat_b_x[1]")?,
        col("quat_b_y[1]")?,
        col("quat_b_z[1]")?,
    ];
    let n_a = plant.model().n_a();
    let q_a = (1..=n_a)
        .map(|k| col(&format!("q_a_{k}[rad]")))
        .collect::<Result<Vec<_>, _>>()?;
    let mut state = State {
        q: Configuration {
            p_b: Vector3::zeros(),
            quat_b: UnitQuaternion::identity(),
            q_a: DVector::zeros(n_a),
        },
        nu: DVector::zeros(plant.model().nv()),
    };
    let mut sample = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    let (mut p_max, mut r_max, mut rows) = (0.0_f64, 0.0_f64, 0);
    for i in 0..recording.len() {
        let row = recording.row(i);
        if row[t] < from - 1e-9 {
            continue;
        }
        state.q.p_b = Vector3::new(row[p_b[0]], row[p_b[1]], row[p_b[2]]);
        state.q.quat_b = UnitQuaternion::from_quaternion(Quaternion::new(
            row[quat[0]],
            row[quat[1]],
            row[quat[2]],
            row[quat[3]],
        ));
        for (k, &c) in q_a.iter().enumerate() {
            state.q.q_a[k] = row[c];
        }
        let ee = plant.ee_state(&state).map_err(|e| e.to_string())?;
        desired.sample(row[t], &mut sample);
        let p = (ee.position - sample.position).norm();
        let angle = orientation_error(sample.rotation.matrix(), &ee.rotation);
        p_max = nan_max(p_max, p);
        r_max = nan_max(r_max, angle);
        rows += 1;
    }
    if rows == 0 {
        return Err(format!("no recorded row from t = {from} s"));
    }
    Ok((p_max, r_max))
}

/// The angle of `R_d' R`, rad, by way of a quaternion (robust near the
/// identity, where `acos` of the trace is not).
pub fn orientation_error(r_d: &Matrix3<f64>, r: &Matrix3<f64>) -> f64 {
    let m = r_d.transpose() * r;
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m)).angle()
}

/// The larger of two errors; NaN when either is (a NaN fails the verdict).
pub(crate) fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Whether `value` is under `bound` (false for NaN).
pub(crate) fn under(value: f64, bound: f64) -> bool {
    value < bound
}
