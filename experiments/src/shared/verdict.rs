//! The verdict on one run: stable or not, and why.
//!
//! One chain, the first failing link gives the reason:
//! 1. the simulator stopped the run (a bound of its `[stop]` crossed, a
//!    non-finite state): its reason and time;
//! 2. the peak base tilt is not under `max_tilt_deg`;
//! 3. the largest EE position error over the final `window` is not under
//!    `max_position_error`;
//! 4. the largest EE orientation error there is not under
//!    `max_orientation_error`.
//!
//! Otherwise the run is stable. The errors are to what the EE is held to
//! ([`HeldTo`]): the desired pose (Table I and the studies built on it) or
//! the admittance filter's reference (scenario 1). A NaN is never under a
//! bound, so it fails its link.

use aphri_control::TrajectorySample;
use aphri_model::{Configuration, State};
use aphri_sim::{
    Desired, DesiredTrajectory, Plant, Recording, RunResult, RunStatus, Scenario, SimError, Summary,
};
use nalgebra::{DVector, Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// What the EE is held to over the final window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeldTo {
    /// The desired pose. The EE pose is recomputed from the recorded state
    /// (`p_b`, `quat_b`, `q_a`) through the plant's kinematics and compared
    /// with the scenario's desired trajectory at the row's time, so the
    /// verdict does not rest on the simulator's recorded pose columns.
    DesiredPose,
    /// The admittance filter's reference: the norm of the recorded `e_p`
    /// and the angle between the recorded reference and EE orientations.
    Reference,
}

/// The parameters of the verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criterion {
    /// What the EE is held to.
    pub held_to: HeldTo,
    /// Largest base tilt, deg.
    pub max_tilt_deg: f64,
    /// The final window, s: the last `window` seconds of the scenario's
    /// duration.
    pub window: f64,
    /// Largest EE position error in the window, m.
    pub max_position_error: f64,
    /// Largest EE orientation error in the window, rad.
    pub max_orientation_error: f64,
}

/// Whether a run is stable, and why not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// Every link of the chain held.
    pub stable: bool,
    /// Why not (empty when stable).
    pub reason: String,
    /// Simulated time reached, s.
    pub time_s: f64,
    /// Largest EE position error in the final window, m (none when the run
    /// did not reach the window's links: stopped early or tilted).
    pub final_position_error_m: Option<f64>,
    /// Largest EE orientation error in the final window, rad.
    pub final_orientation_error_rad: Option<f64>,
}

/// What the verdict could not read.
#[derive(Debug, thiserror::Error)]
pub enum VerdictError {
    /// The scenario's model, initial state, desired trajectory or plant
    /// (read for [`HeldTo::DesiredPose`]).
    #[error(transparent)]
    Scenario(#[from] SimError),
    /// The recording lacks a column, or a row in the window.
    #[error("{0}")]
    Recording(String),
}

/// Which error a window link bounds.
#[derive(Debug, Clone, Copy)]
enum Error {
    Position,
    Orientation,
}

impl HeldTo {
    /// The error of the reason text, `value` in its unit.
    fn error_text(self, error: Error, value: f64) -> String {
        match (self, error) {
            (HeldTo::DesiredPose, Error::Position) => format!("EE position error {value:.4} m"),
            (HeldTo::DesiredPose, Error::Orientation) => {
                format!("EE orientation error {value:.4} rad")
            }
            (HeldTo::Reference, Error::Position) => format!("EE {value:.4} m from the reference"),
            (HeldTo::Reference, Error::Orientation) => {
                format!("EE {value:.4} rad from the reference")
            }
        }
    }
}

impl Criterion {
    /// The verdict on the run of `scenario` that ended with `result`,
    /// `summary` and `recording`. An error is a recording without what the
    /// window's links read (or, held to the desired pose, a scenario whose
    /// desired pose cannot be built); a diverging run is a verdict.
    pub fn judge(
        &self,
        scenario: &Scenario,
        result: &RunResult,
        summary: &Summary,
        recording: &Recording,
    ) -> Result<Verdict, VerdictError> {
        let mut verdict = Verdict {
            stable: false,
            reason: String::new(),
            time_s: summary.duration_s,
            final_position_error_m: None,
            final_orientation_error_rad: None,
        };
        if result.status == RunStatus::Unstable {
            verdict.reason = stop_reason(result).unwrap_or_else(|| "stopped early".into());
        } else if !under(summary.peak_tilt_deg, self.max_tilt_deg) {
            verdict.reason = format!(
                "peak base tilt {:.1} deg, not under {} deg",
                summary.peak_tilt_deg, self.max_tilt_deg
            );
        } else {
            let from = scenario.spec.duration - self.window;
            let (p, r) = final_errors(scenario, recording, from, self.held_to)?;
            verdict.final_position_error_m = Some(p);
            verdict.final_orientation_error_rad = Some(r);
            if !under(p, self.max_position_error) {
                verdict.reason = self.window_reason(Error::Position, p, self.max_position_error);
            } else if !under(r, self.max_orientation_error) {
                verdict.reason =
                    self.window_reason(Error::Orientation, r, self.max_orientation_error);
            } else {
                verdict.stable = true;
            }
        }
        Ok(verdict)
    }

    fn window_reason(&self, error: Error, value: f64, bound: f64) -> String {
        let unit = match error {
            Error::Position => "m",
            Error::Orientation => "rad",
        };
        format!(
            "{} in the last {} s, not under {bound} {unit}",
            self.held_to.error_text(error, value),
            self.window
        )
    }
}

/// Why the simulator stopped `result`, and when (none when it completed).
pub fn stop_reason(result: &RunResult) -> Option<String> {
    result
        .reason
        .as_ref()
        .map(|r| format!("{r} at t = {:.3} s", result.time))
}

/// The EE's errors to what it is held to, row by row of a recording: the
/// position error, m, and the orientation error, rad (an angle in
/// `[0, pi]`).
pub struct Errors<'r> {
    recording: &'r Recording,
    t: usize,
    reader: Reader,
}

/// The columns and the state [`Errors`] reads with.
enum Reader {
    DesiredPose(Box<PoseReader>),
    Reference {
        e_p: [usize; 3],
        reference: [usize; 4],
        ee: [usize; 4],
    },
}

/// The plant and the desired trajectory the EE pose is recomputed with.
struct PoseReader {
    plant: Plant,
    desired: Desired,
    p_b: [usize; 3],
    quat_b: [usize; 4],
    q_a: Vec<usize>,
    state: State,
    sample: TrajectorySample,
}

impl<'r> Errors<'r> {
    /// The reader of `recording`, a run of `scenario`, held to `held_to`.
    pub fn new(
        scenario: &Scenario,
        recording: &'r Recording,
        held_to: HeldTo,
    ) -> Result<Self, VerdictError> {
        let col = |name: &str| {
            recording.column_index(name).ok_or_else(|| {
                VerdictError::Recording(format!("the recording has no column {name}"))
            })
        };
        let quat = |who: &str| -> Result<[usize; 4], VerdictError> {
            Ok([
                col(&format!("{who}_qw[1]"))?,
                col(&format!("{who}_qx[1]"))?,
                col(&format!("{who}_qy[1]"))?,
                col(&format!("{who}_qz[1]"))?,
            ])
        };
        let t = col("t[s]")?;
        let reader = match held_to {
            HeldTo::DesiredPose => {
                let model = scenario.load_model()?;
                let initial = scenario.initial_state(&model)?;
                let desired = scenario.desired(&model, &initial)?;
                let plant = Plant::new(&model, &scenario.spec.plant)?;
                let p_b = [col("p_b_x[m]")?, col("p_b_y[m]")?, col("p_b_z[m]")?];
                let quat_b = [
                    col("quat_b_w[1]")?,
                    col("quat_b_x[1]")?,
                    col("quat_b_y[1]")?,
                    col("quat_b_z[1]")?,
                ];
                let n_a = plant.model().n_a();
                let q_a = (1..=n_a)
                    .map(|k| col(&format!("q_a_{k}[rad]")))
                    .collect::<Result<Vec<_>, _>>()?;
                let state = State {
                    q: Configuration {
                        p_b: Vector3::zeros(),
                        quat_b: UnitQuaternion::identity(),
                        q_a: DVector::zeros(n_a),
                    },
                    nu: DVector::zeros(plant.model().nv()),
                };
                Reader::DesiredPose(Box::new(PoseReader {
                    plant,
                    desired,
                    p_b,
                    quat_b,
                    q_a,
                    state,
                    sample: TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity()),
                }))
            }
            HeldTo::Reference => Reader::Reference {
                e_p: [col("e_px[m]")?, col("e_py[m]")?, col("e_pz[m]")?],
                reference: quat("reference")?,
                ee: quat("ee")?,
            },
        };
        Ok(Self {
            recording,
            t,
            reader,
        })
    }

    /// The time of row `i`, s.
    pub fn time(&self, i: usize) -> f64 {
        self.recording.row(i)[self.t]
    }

    /// The position and orientation errors of row `i`.
    pub fn at(&mut self, i: usize) -> Result<(f64, f64), VerdictError> {
        let row = self.recording.row(i);
        match &mut self.reader {
            Reader::DesiredPose(r) => {
                r.state.q.p_b = Vector3::new(row[r.p_b[0]], row[r.p_b[1]], row[r.p_b[2]]);
                r.state.q.quat_b = quat(row, &r.quat_b);
                for (k, &c) in r.q_a.iter().enumerate() {
                    r.state.q.q_a[k] = row[c];
                }
                let ee = r
                    .plant
                    .ee_state(&r.state)
                    .map_err(|e| VerdictError::Recording(e.to_string()))?;
                r.desired.sample(row[self.t], &mut r.sample);
                let p = (ee.position - r.sample.position).norm();
                let angle = orientation_error(r.sample.rotation.matrix(), &ee.rotation);
                Ok((p, angle))
            }
            Reader::Reference { e_p, reference, ee } => {
                let p = (row[e_p[0]].powi(2) + row[e_p[1]].powi(2) + row[e_p[2]].powi(2)).sqrt();
                // The angle of the relative quaternion (nalgebra's
                // `2 atan2(|v|, |w|)`, accurate at every size); not the norm
                // of the recorded `e_R`, the controller's error of eq. 13,
                // whose magnitude is the sine of the angle.
                let angle = (quat(row, reference).inverse() * quat(row, ee)).angle();
                Ok((p, angle))
            }
        }
    }
}

fn quat(row: &[f64], c: &[usize; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(row[c[0]], row[c[1]], row[c[2]], row[c[3]]))
}

/// The largest EE position error (m) and orientation error (rad) to what
/// the EE is held to over the recorded rows from time `from` on; an error
/// when there is no such row.
pub fn final_errors(
    scenario: &Scenario,
    recording: &Recording,
    from: f64,
    held_to: HeldTo,
) -> Result<(f64, f64), VerdictError> {
    let mut errors = Errors::new(scenario, recording, held_to)?;
    let (mut p_max, mut r_max, mut rows) = (0.0_f64, 0.0_f64, 0);
    for i in 0..recording.len() {
        if errors.time(i) < from - 1e-9 {
            continue;
        }
        let (p, r) = errors.at(i)?;
        p_max = nan_max(p_max, p);
        r_max = nan_max(r_max, r);
        rows += 1;
    }
    if rows == 0 {
        return Err(VerdictError::Recording(format!(
            "no recorded row from t = {from} s"
        )));
    }
    Ok((p_max, r_max))
}

/// The angle of `R_d' R`, rad, by way of a quaternion (robust near the
/// identity, where `acos` of the trace is not; the controller's `e_R` of
/// eq. 13 has the magnitude `sin` of the angle).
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
fn under(value: f64, bound: f64) -> bool {
    value < bound
}
