//! One run of scenario 1: its verdict, its figures per phase (at the full
//! control rate) and its signals for the plots (thinned).

use aphri_sim::{Recording, Scenario, Summary};
use nalgebra::{Quaternion, UnitQuaternion};
use serde::{Deserialize, Serialize};

use super::settings::RecoveryCriteria;
use crate::shared::verdict::{Criterion, Errors, HeldTo, Verdict, nan_max};

/// A phase of the scenario: its name and window, s (the last one's end is
/// the run's duration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// The phase's name.
    pub name: String,
    /// Start, s.
    pub start: f64,
    /// End, s.
    pub end: f64,
}

/// What happened in one phase (every control step of it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseStats {
    /// The phase.
    pub name: String,
    /// Whether the run reached the phase (the figures below are zero when not).
    pub reached: bool,
    /// Largest `|p_r - p_e|`, m.
    pub max_position_error_m: f64,
    /// Largest angle between the EE's and the reference's orientation, rad.
    pub max_orientation_error_rad: f64,
    /// Largest `|p_d - p_e|`, the EE from the desired position, m.
    pub max_deviation_m: f64,
    /// Largest human force `|f_h|`, N.
    pub peak_force_n: f64,
    /// Largest base tilt, deg.
    pub peak_tilt_deg: f64,
    /// Largest signed distance of the supervisor's point outside the
    /// region, m (negative: it stayed inside).
    pub max_outside_m: f64,
    /// Rotors whose command reached a thrust bound at least once.
    pub rotors_at_bound: usize,
    /// Time with at least one rotor at a bound, s.
    pub any_rotor_at_bound_s: f64,
    /// Time each rotor spent at a bound, s, rotor 1 first.
    pub rotor_at_bound_s: Vec<f64>,
}

impl PhaseStats {
    /// The longest time one rotor spent at a bound, s.
    pub fn longest_rotor_s(&self) -> f64 {
        self.rotor_at_bound_s.iter().copied().fold(0.0, f64::max)
    }
}

/// A 3-vector signal, one `Vec` per axis (x, y, z).
pub type Xyz = [Vec<f64>; 3];

/// The signals the figures draw, every `every`-th control step, until the
/// first row with a non-finite value among them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Signals {
    /// Time, s.
    pub t: Vec<f64>,
    /// EE position, desired, m.
    pub desired: Xyz,
    /// EE position, the admittance filter's reference, m.
    pub reference: Xyz,
    /// EE position, actual, m.
    pub actual: Xyz,
    /// EE orientation relative to the start, desired: the rotation vector of
    /// `R R_0'`, world frame, rad.
    pub desired_rot: Xyz,
    /// The same, reference.
    pub reference_rot: Xyz,
    /// The same, actual.
    pub actual_rot: Xyz,
    /// Human force at the EE, world frame, N.
    pub force: Xyz,
    /// The supervisor's stiffness, N/m.
    pub stiffness: Vec<f64>,
    /// The supervisor's signed distance to the region's boundary, m.
    pub distance: Vec<f64>,
    /// `|p_r - p_e|`, m.
    pub position_error: Vec<f64>,
    /// Base tilt, deg.
    pub tilt: Vec<f64>,
    /// Rotor speeds, rev/s, one `Vec` per rotor.
    pub rotor_speed: Vec<Vec<f64>>,
    /// Commanded thrusts, smallest and largest over the rotors, N.
    pub thrust_min: Vec<f64>,
    /// See `thrust_min`.
    pub thrust_max: Vec<f64>,
}

/// The outcome of one run of a scheme.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutcome {
    /// The scheme (its name in table1.toml).
    pub scheme: String,
    /// Its solver.
    pub solver: String,
    /// The pushes' amplitude, N.
    pub amplitude_n: f64,
    /// Recovered or not: held to the admittance filter's reference.
    pub verdict: Verdict,
    /// Per phase, in the scenario's order.
    pub phases: Vec<PhaseStats>,
    /// The simulator's summary (holds wall times, which no table shows);
    /// none when a figure of it is not finite.
    pub summary: Option<Summary>,
    /// The signals, when asked for (the margin's runs keep none).
    pub signals: Option<Signals>,
}

/// Column indices of a recording, by name.
struct Cols<'a> {
    rec: &'a Recording,
}

impl Cols<'_> {
    fn get(&self, name: &str) -> Result<usize, String> {
        self.rec
            .column_index(name)
            .ok_or_else(|| format!("the recording has no column {name}"))
    }

    fn xyz(&self, prefix: &str, suffix: &str) -> Result<[usize; 3], String> {
        Ok([
            self.get(&format!("{prefix}x{suffix}"))?,
            self.get(&format!("{prefix}y{suffix}"))?,
            self.get(&format!("{prefix}z{suffix}"))?,
        ])
    }

    fn quat(&self, who: &str) -> Result<[usize; 4], String> {
        Ok([
            self.get(&format!("{who}_qw[1]"))?,
            self.get(&format!("{who}_qx[1]"))?,
            self.get(&format!("{who}_qy[1]"))?,
            self.get(&format!("{who}_qz[1]"))?,
        ])
    }
}

fn norm(row: &[f64], c: &[usize; 3]) -> f64 {
    (row[c[0]].powi(2) + row[c[1]].powi(2) + row[c[2]].powi(2)).sqrt()
}

fn quat(row: &[f64], c: &[usize; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(row[c[0]], row[c[1]], row[c[2]], row[c[3]]))
}

/// Runs `scenario` (the pushes already set) and reads its outcome. An error
/// is a scenario that does not build or a recording without a column the
/// study reads; a diverging run is an outcome.
pub fn run(
    scheme: &str,
    solver: &str,
    amplitude: f64,
    scenario: &Scenario,
    windows: &[Window],
    criteria: &RecoveryCriteria,
    signals_every: Option<usize>,
) -> Result<RunOutcome, String> {
    let mut scenario = scenario.clone();
    scenario.spec.record.enabled = true;
    scenario.spec.record.every = 1;
    scenario.validate().map_err(|e| e.to_string())?;
    let mut sim = scenario.build().map_err(|e| e.to_string())?;
    let n_p = sim.plant().model().n_p();
    let result = sim.run();
    let summary = sim.summary();
    let rec = sim.recording();
    let dt = 1.0 / scenario.spec.rates.control;
    let phases = phase_stats(&scenario, rec, windows, n_p, dt)?;
    let criterion = Criterion {
        held_to: HeldTo::Reference,
        max_tilt_deg: scenario.spec.stop.max_tilt_deg,
        window: criteria.window,
        max_position_error: criteria.max_position_error,
        max_orientation_error: criteria.max_orientation_error,
    };
    let verdict = criterion
        .judge(&scenario, &result, &summary, rec)
        .map_err(|e| e.to_string())?;
    let signals = signals_every
        .map(|every| signals(rec, n_p, every))
        .transpose()?;
    let finite = [
        summary.duration_s,
        summary.max_sq_error,
        summary.rms_position_error_m,
        summary.rms_orientation_error_rad,
        summary.saturation_fraction,
        summary.peak_tilt_deg,
        summary.timing.solve_time_median_ns,
        summary.timing.solve_time_p99_ns,
        summary.timing.realtime_factor,
    ]
    .iter()
    .all(|v| v.is_finite());
    Ok(RunOutcome {
        scheme: scheme.to_owned(),
        solver: solver.to_owned(),
        amplitude_n: amplitude,
        verdict,
        phases,
        summary: finite.then_some(summary),
        signals,
    })
}

/// The figures of each phase, from every recorded control step; the
/// errors to the reference are the verdict's.
fn phase_stats(
    scenario: &Scenario,
    rec: &Recording,
    windows: &[Window],
    n_p: usize,
    dt: f64,
) -> Result<Vec<PhaseStats>, String> {
    let c = Cols { rec };
    let t = c.get("t[s]")?;
    let mut errors = Errors::new(scenario, rec, HeldTo::Reference).map_err(|e| e.to_string())?;
    let ee = c.xyz("ee_", "[m]")?;
    let desired = c.xyz("desired_", "[m]")?;
    let force = c.xyz("w_h_f", "[N]")?;
    let tilt = c.get("tilt[deg]")?;
    let distance = c.get("signed_distance[m]")?;
    let sat = (1..=n_p)
        .map(|k| c.get(&format!("sat_{k}[1]")))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Vec::with_capacity(windows.len());
    for w in windows {
        let mut s = PhaseStats {
            name: w.name.clone(),
            reached: false,
            max_position_error_m: 0.0,
            max_orientation_error_rad: 0.0,
            max_deviation_m: 0.0,
            peak_force_n: 0.0,
            peak_tilt_deg: 0.0,
            max_outside_m: f64::NEG_INFINITY,
            rotors_at_bound: 0,
            any_rotor_at_bound_s: 0.0,
            rotor_at_bound_s: vec![0.0; n_p],
        };
        let mut steps = vec![0usize; n_p];
        let mut any = 0usize;
        for i in 0..rec.len() {
            let row = rec.row(i);
            if row[t] < w.start - 1e-9 || row[t] >= w.end - 1e-9 {
                continue;
            }
            s.reached = true;
            let (position, angle) = errors.at(i).map_err(|e| e.to_string())?;
            s.max_position_error_m = nan_max(s.max_position_error_m, position);
            s.max_orientation_error_rad = nan_max(s.max_orientation_error_rad, angle);
            let dev = ((row[ee[0]] - row[desired[0]]).powi(2)
                + (row[ee[1]] - row[desired[1]]).powi(2)
                + (row[ee[2]] - row[desired[2]]).powi(2))
            .sqrt();
            s.max_deviation_m = nan_max(s.max_deviation_m, dev);
            s.peak_force_n = nan_max(s.peak_force_n, norm(row, &force));
            s.peak_tilt_deg = nan_max(s.peak_tilt_deg, row[tilt]);
            s.max_outside_m = nan_max(s.max_outside_m, row[distance]);
            let mut hit = false;
            for (k, &col) in sat.iter().enumerate() {
                if row[col] > 0.5 {
                    steps[k] += 1;
                    hit = true;
                }
            }
            any += usize::from(hit);
        }
        if !s.reached {
            s.max_outside_m = 0.0;
        }
        s.rotors_at_bound = steps.iter().filter(|&&n| n > 0).count();
        s.any_rotor_at_bound_s = any as f64 * dt;
        s.rotor_at_bound_s = steps.iter().map(|&n| n as f64 * dt).collect();
        let values = [
            s.max_position_error_m,
            s.max_orientation_error_rad,
            s.max_deviation_m,
            s.peak_force_n,
            s.peak_tilt_deg,
            s.max_outside_m,
        ];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(format!("phase {}: a recorded value is not finite", w.name));
        }
        out.push(s);
    }
    Ok(out)
}

/// The signals, every `every`-th row, until the first row where one of them
/// is not finite.
fn signals(rec: &Recording, n_p: usize, every: usize) -> Result<Signals, String> {
    let c = Cols { rec };
    let t = c.get("t[s]")?;
    let pos = [
        c.xyz("desired_", "[m]")?,
        c.xyz("reference_", "[m]")?,
        c.xyz("ee_", "[m]")?,
    ];
    let rot = [c.quat("desired")?, c.quat("reference")?, c.quat("ee")?];
    let force = c.xyz("w_h_f", "[N]")?;
    let ep = c.xyz("e_p", "[m]")?;
    let stiffness = c.get("stiffness[N/m]")?;
    let distance = c.get("signed_distance[m]")?;
    let tilt = c.get("tilt[deg]")?;
    let speed = (1..=n_p)
        .map(|k| c.get(&format!("w_{k}[rev/s]")))
        .collect::<Result<Vec<_>, _>>()?;
    let thrust = (1..=n_p)
        .map(|k| c.get(&format!("u_{k}[N]")))
        .collect::<Result<Vec<_>, _>>()?;
    let mut s = Signals {
        rotor_speed: vec![Vec::new(); n_p],
        ..Signals::default()
    };
    if rec.is_empty() {
        return Ok(s);
    }
    let start = quat(rec.row(0), &rot[0]);
    let start_inv = start.inverse();
    for i in (0..rec.len()).step_by(every) {
        let row = rec.row(i);
        let rots = rot.map(|q| (quat(row, &q) * start_inv).scaled_axis());
        let u: Vec<f64> = thrust.iter().map(|&k| row[k]).collect();
        let lo = u.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = u.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut values: Vec<f64> = vec![
            row[t],
            row[stiffness],
            row[distance],
            row[tilt],
            norm(row, &ep),
            lo,
            hi,
        ];
        values.extend(pos.iter().flat_map(|p| p.iter().map(|&k| row[k])));
        values.extend(rots.iter().flat_map(|r| r.iter().copied()));
        values.extend(force.iter().map(|&k| row[k]));
        values.extend(speed.iter().map(|&k| row[k]));
        if values.iter().any(|v| !v.is_finite()) {
            break;
        }
        s.t.push(row[t]);
        s.stiffness.push(row[stiffness]);
        s.distance.push(row[distance]);
        s.tilt.push(row[tilt]);
        s.position_error.push(norm(row, &ep));
        s.thrust_min.push(lo);
        s.thrust_max.push(hi);
        for a in 0..3 {
            s.desired[a].push(row[pos[0][a]]);
            s.reference[a].push(row[pos[1][a]]);
            s.actual[a].push(row[pos[2][a]]);
            s.desired_rot[a].push(rots[0][a]);
            s.reference_rot[a].push(rots[1][a]);
            s.actual_rot[a].push(rots[2][a]);
            s.force[a].push(row[force[a]]);
        }
        for (k, &col) in speed.iter().enumerate() {
            s.rotor_speed[k].push(row[col]);
        }
    }
    Ok(s)
}
