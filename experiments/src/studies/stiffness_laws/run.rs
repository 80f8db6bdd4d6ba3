//! The figures of one drag-and-release, from its recording.

use aphri_control::interaction::stiffness::StiffnessLaw;
use aphri_control::interaction::supervisor::Supervisor;
use aphri_sim::{Recording, Scenario};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{RunResult, StiffnessLaws, Unit, anchor_name};
use crate::framework::error::ExperimentError;

/// Every `metrics.trace_every`-th control step of a run, for the figures.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Trace {
    /// Time, s.
    pub t: Vec<f64>,
    /// Signed distance of the EE to the region, m.
    pub ee_distance: Vec<f64>,
    /// Signed distance of the admittance reference (where the spring acts), m.
    pub reference_distance: Vec<f64>,
    /// The spring force on the reference, N.
    pub spring_force: Vec<f64>,
    /// The integral of the reported power from the start, J.
    pub energy: Vec<f64>,
    /// The hand's force, N.
    pub hand_force: Vec<f64>,
}

/// The running integral of `p` over `t` by the trapezoid rule, starting at
/// zero: `E_0 = 0`, `E_{k+1} = E_k + (p_k + p_{k+1}) (t_{k+1} - t_k) / 2`.
pub fn energy_trapezoid(t: &[f64], p: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(p.len());
    let mut e = 0.0;
    for k in 0..p.len().min(t.len()) {
        if k > 0 {
            e += 0.5 * (p[k - 1] + p[k]) * (t[k] - t[k - 1]);
        }
        out.push(e);
    }
    out
}

/// `G(d) = int_0^d K'(s) s^2 / 2 ds` (zero for `d <= 0`): how much the
/// naive energy `K(d) d^2 / 2` of an edge spring stretched by `d` exceeds
/// its true potential `int_0^d K(s) s ds`. For an anchor whose varying
/// spring is stretched by `d` (boundary outside, blend's edge spring), the
/// reported power is `dG/dt`, so its integral from inside to `d` is `G(d)`
/// on any path. Composite Simpson on 2000 intervals of the law's slope
/// (the built-ins' slopes are smooth but for a cap, where they drop to
/// zero: an error of one interval's share, far below the audit's tolerance).
pub fn stored_energy(law: &dyn StiffnessLaw, d: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    let n = 2000;
    let h = d / n as f64;
    let f = |s: f64| 0.5 * law.evaluate(s).slope * s * s;
    let mut sum = f(0.0) + f(d);
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * f(i as f64 * h);
    }
    sum * h / 3.0
}

fn columns(rec: &Recording, names: &[&str]) -> Result<Vec<Vec<f64>>, String> {
    names
        .iter()
        .map(|n| {
            rec.column(n)
                .map(|c| c.collect())
                .ok_or_else(|| format!("the recording has no column {n}"))
        })
        .collect()
}

fn v3(c: &[Vec<f64>], k: usize) -> Vector3<f64> {
    Vector3::new(c[0][k], c[1][k], c[2][k])
}

/// Measures a run of `unit` from its recording.
pub(super) fn measure(
    study: &StiffnessLaws,
    unit: &Unit,
    scenario: &Scenario,
    rec: &Recording,
    completed: bool,
    mut reason: String,
) -> Result<RunResult, ExperimentError> {
    let s = study.settings();
    let err = |reason: String| ExperimentError::Recording {
        scheme: format!(
            "{} / {} / {} / {}",
            s.laws[unit.law].name,
            anchor_name(unit.anchor),
            s.regions[unit.region].name,
            s.paths[unit.path].name
        ),
        force_n: s.drag.max_force,
        reason,
    };
    let scalar = |n: &str| -> Result<Vec<f64>, ExperimentError> {
        Ok(columns(rec, &[n]).map_err(err)?.remove(0))
    };
    let t = scalar("t[s]")?;
    let power = scalar("injected_power[W]")?;
    let ee = columns(rec, &["ee_x[m]", "ee_y[m]", "ee_z[m]"]).map_err(err)?;
    let r = columns(rec, &["reference_x[m]", "reference_y[m]", "reference_z[m]"]).map_err(err)?;
    let rv = columns(
        rec,
        &[
            "reference_vx[m/s]",
            "reference_vy[m/s]",
            "reference_vz[m/s]",
        ],
    )
    .map_err(err)?;
    let pd = columns(rec, &["desired_x[m]", "desired_y[m]", "desired_z[m]"]).map_err(err)?;
    let wh = columns(rec, &["w_h_fx[N]", "w_h_fy[N]", "w_h_fz[N]"]).map_err(err)?;

    let supervisor = Supervisor::new(&scenario.spec.controller.supervisor)
        .map_err(|e| err(format!("the supervisor does not build: {e}")))?;
    let region = supervisor.region();

    // The rows up to the first non-finite one (a diverging run's last rows).
    let finite_row = |k: usize| {
        power[k].is_finite()
            && [&ee, &r, &rv, &pd, &wh]
                .iter()
                .all(|c| c.iter().all(|col| col[k].is_finite()))
    };
    let mut n = t.len();
    if let Some(k) = (0..n).find(|&k| !finite_row(k)) {
        n = k;
        if reason.is_empty() {
            reason = format!("a non-finite recorded value at t = {:.3} s", t[k]);
        }
    }
    let completed = completed && n == t.len();

    let energy = energy_trapezoid(&t[..n], &power[..n]);
    let abs: Vec<f64> = power[..n].iter().map(|p| p.abs()).collect();
    let positive: Vec<f64> = power[..n].iter().map(|p| p.max(0.0)).collect();
    let total = |v: &[f64]| energy_trapezoid(&t[..n], v).last().copied().unwrap_or(0.0);
    let energy_j = energy.last().copied().unwrap_or(0.0);
    let energy_abs_j = total(&abs);
    let energy_positive_j = total(&positive);
    let tolerance_j = s.audit.relative * energy_abs_j + s.audit.absolute;
    // The point the supervisor evaluated at the last recorded step.
    let evaluated = scalar("signed_distance[m]")?;
    let final_reference_distance_m = if n > 0 { evaluated[n - 1] } else { 0.0 };
    let stored_j = stored_energy(supervisor.law(), final_reference_distance_m);
    let cycle_energy_j = energy_j - stored_j;

    let mut ee_d = Vec::with_capacity(n);
    let mut ref_d = Vec::with_capacity(n);
    let mut spring = Vec::with_capacity(n);
    let mut hand = Vec::with_capacity(n);
    for k in 0..n {
        let p = v3(&r, k);
        let o = supervisor
            .evaluate(&p, &v3(&rv, k), &v3(&pd, k))
            .map_err(|e| err(format!("the supervisor refuses row {k}: {e}")))?;
        ee_d.push(region.signed_distance(&v3(&ee, k)));
        ref_d.push(o.signed_distance);
        spring.push((o.spring.stiffness * (o.spring.anchor - p)).norm());
        hand.push(v3(&wh, k).norm());
    }

    let release = s.drag.release;
    let k_rel = (0..n).find(|&k| t[k] >= release - 1e-9);
    let (mut release_distance_m, mut release_force_n) = (None, None);
    let (mut return_time_s, mut overshoot_m, mut final_distance_m) = (None, None, None);
    if let Some(kr) = k_rel {
        release_distance_m = Some(ee_d[kr]);
        release_force_n = Some(spring[kr]);
        let tol = s.metrics.return_distance;
        return_time_s = (kr..n).find(|&k| ee_d[k] <= tol).map(|k| t[k] - t[kr]);
        if completed {
            let end = v3(&ee, n - 1);
            final_distance_m = Some(ee_d[n - 1]);
            let away = v3(&ee, kr) - end;
            let norm = away.norm();
            overshoot_m = Some(if norm > 0.0 {
                let u = away / norm;
                (kr..n)
                    .map(|k| -(v3(&ee, k) - end).dot(&u))
                    .fold(0.0, f64::max)
            } else {
                0.0
            });
        }
    }

    let every = s.metrics.trace_every;
    let thin = |v: &[f64]| -> Vec<f64> {
        (0..n)
            .filter(|k| k % every == 0 || *k + 1 == n)
            .map(|k| v[k])
            .collect()
    };
    let trace = Trace {
        t: thin(&t[..n]),
        ee_distance: thin(&ee_d),
        reference_distance: thin(&ref_d),
        spring_force: thin(&spring),
        energy: thin(&energy),
        hand_force: thin(&hand),
    };
    Ok(RunResult {
        law: s.laws[unit.law].name.clone(),
        anchor: anchor_name(unit.anchor).to_owned(),
        region: s.regions[unit.region].name.clone(),
        path: s.paths[unit.path].name.clone(),
        completed,
        reason,
        peak_hand_force_n: hand.iter().copied().fold(0.0, f64::max),
        max_distance_m: ee_d.iter().copied().reduce(f64::max).unwrap_or(0.0),
        release_distance_m,
        release_force_n,
        return_time_s,
        overshoot_m,
        final_distance_m,
        energy_j,
        final_reference_distance_m,
        stored_j,
        cycle_energy_j,
        energy_positive_j,
        energy_abs_j,
        tolerance_j,
        injects: cycle_energy_j > tolerance_j,
        peak_power_w: power[..n].iter().copied().fold(0.0, f64::max),
        trace,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use aphri_control::interaction::stiffness::{ConstantLaw, ExponentialLaw, PaperLaw};

    #[test]
    fn the_trapezoid_integrates_a_line_exactly() {
        let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        let p: Vec<f64> = t.iter().map(|t| 2.0 * t + 1.0).collect();
        let e = energy_trapezoid(&t, &p);
        assert_eq!(e.len(), t.len());
        assert_eq!(e[0], 0.0);
        assert!((e[10] - 2.0).abs() < 1e-12, "{}", e[10]);
    }

    #[test]
    fn the_stored_energy_is_the_naive_minus_the_true_potential() {
        // Paper law: K = k_in + a d^2, K' = 2 a d: G = a d^4 / 4.
        let law = PaperLaw {
            k_in: 1.0,
            gain: 200.0,
            k_max: None,
        };
        let d: f64 = 0.0456;
        let g = stored_energy(&law, d);
        assert!(
            (g - 200.0 * d.powi(4) / 4.0).abs() < 1e-12 * g.max(1.0),
            "{g}"
        );
        assert_eq!(stored_energy(&law, -0.1), 0.0);
        assert_eq!(stored_energy(&ConstantLaw { k: 15.0 }, 0.3), 0.0);
        // Exponential: G = K d^2 / 2 - int_0^d K s ds, by parts.
        let e = ExponentialLaw::default();
        let d = 0.05;
        let k = |s: f64| e.evaluate(s).stiffness;
        let n = 20_000;
        let h = d / n as f64;
        let potential: f64 = (0..n)
            .map(|i| {
                let s = (i as f64 + 0.5) * h;
                k(s) * s * h
            })
            .sum();
        let by_parts = 0.5 * k(d) * d * d - potential;
        assert!((stored_energy(&e, d) - by_parts).abs() < 1e-9, "{by_parts}");
    }
}
