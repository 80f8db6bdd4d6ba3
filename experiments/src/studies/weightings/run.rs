//! One unit of the weightings study: a run of a pair at one amplitude and
//! its metrics, or the pair's limit search.

use aphri_sim::Recording;

use super::{Outcome, PairLimit, RunMetrics, Unit, Weightings};
use crate::framework::error::ExperimentError;
use crate::studies::table1::run::run;

/// Runs one unit: a run of a pair at one amplitude, or its limit search.
pub fn run_unit(w: &Weightings, unit: &Unit) -> Result<Outcome, ExperimentError> {
    let column = &w.columns[unit.column()];
    match *unit {
        Unit::Run { force_n, .. } => {
            let (row, recording) = run(column, &w.plan.pulses, force_n, &w.criteria)?;
            let (base, arm) = excursions(&recording);
            let summary = row.summary.as_ref();
            let saturation = summary.map(|s| s.saturation_fraction * s.duration_s);
            Ok(Outcome::Run(RunMetrics {
                force_n,
                stable: row.stable,
                reason: row.reason.clone(),
                rms_position_error_m: summary.and_then(|s| finite(s.rms_position_error_m)),
                base_displacement_m: base,
                arm_excursion_rad: arm,
                saturation_time_s: saturation.and_then(finite),
                peak_tilt_deg: finite(row.peak_tilt_deg),
                time_s: row.time_s,
            }))
        }
        Unit::Limit { .. } => {
            let mut reasons: Vec<(f64, String)> = Vec::new();
            let found = w.search.run(|a| {
                let (row, _) = run(column, &w.plan.pulses, a, &w.criteria)?;
                reasons.push((a, row.reason));
                Ok::<_, ExperimentError>(row.stable)
            })?;
            let failure_reason = found
                .failure
                .and_then(|f| reasons.iter().find(|(a, _)| *a == f))
                .map(|(_, r)| r.clone())
                .unwrap_or_default();
            Ok(Outcome::Limit(PairLimit {
                limit_n: found.limit,
                failure_n: found.failure,
                runs: found.probes.len(),
                failure_reason,
            }))
        }
    }
}

/// The largest distance of the base from its first recorded position, m,
/// and the largest angle of an arm joint from its first recorded angle,
/// rad; none when the recording lacks the columns or is empty.
fn excursions(recording: &Recording) -> (Option<f64>, Option<f64>) {
    let p: Option<Vec<usize>> = ["p_b_x[m]", "p_b_y[m]", "p_b_z[m]"]
        .iter()
        .map(|c| recording.column_index(c))
        .collect();
    let q: Vec<usize> = (1..)
        .map_while(|k| recording.column_index(&format!("q_a_{k}[rad]")))
        .collect();
    if recording.is_empty() {
        return (None, None);
    }
    let first = recording.row(0);
    let mut base = p.as_ref().map(|_| 0.0_f64);
    let mut arm = (!q.is_empty()).then_some(0.0_f64);
    for i in 0..recording.len() {
        let row = recording.row(i);
        if let (Some(p), Some(b)) = (&p, base.as_mut()) {
            let d = p
                .iter()
                .map(|&c| (row[c] - first[c]).powi(2))
                .sum::<f64>()
                .sqrt();
            *b = if d.is_nan() { f64::NAN } else { b.max(d) };
        }
        if let Some(a) = arm.as_mut() {
            for &c in &q {
                let d = (row[c] - first[c]).abs();
                *a = if d.is_nan() { f64::NAN } else { a.max(d) };
            }
        }
    }
    (
        base.filter(|v| v.is_finite()),
        arm.filter(|v| v.is_finite()),
    )
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}
