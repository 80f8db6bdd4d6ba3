//! The quasi-static picture behind Table I: up to which steady push each
//! attitude rule keeps every input inside its bounds.
//!
//! Held at rest, the robot needs `G(q) u = g(q) - J(q)' w_h`: nine equations
//! in the nine inputs (six thrusts, three joint torques), so at a given
//! configuration `u` is unique and affine in the push `F` along `d`:
//! `u(F) = u_0 + F u_1`. Each bound `u_l <= u(F) <= u_u` is then an interval
//! of `F`, and their intersection is the interval of pushes the robot can
//! hold at that attitude, found exactly. An attitude rule is a set of base
//! tilts (the base turned about `z x d`, the arm at its initial joint
//! angles, the yaw kept); its capacity is the end of the union of its
//! attitudes' intervals that starts at `F = 0`. The arm is not re-solved
//! to hold the EE: the picture is the wrench capacity at each attitude, not
//! a trajectory.

use std::fmt::Write as _;

use aphri_model::{Dynamics, Model, RigidBodyDynamics, State};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;

/// An attitude rule: tilts in `[-max_tilt, max_tilt]` (`0` only for the
/// level base).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// The rule's name in the table.
    pub name: String,
    /// What it stands for.
    pub description: String,
    /// Largest tilt, deg (0: level).
    pub max_tilt_deg: f64,
}

/// The capacity of one rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Capacity {
    /// The rule.
    pub rule: Rule,
    /// The largest push held with every input inside its bounds, N.
    pub capacity_n: f64,
    /// The tilt at which the capacity is reached, deg (negative: the base's
    /// `z` axis leans against the push).
    pub tilt_deg: f64,
    /// The input that bounds the capacity at that tilt (`thrust 3`, `joint 2`).
    pub binding: String,
}

/// The rules of the table: the level base; the thrust-vectoring objective's
/// bound (its `max_tilt`); the tilt the stability criterion allows.
pub fn rules(vectoring_max_tilt_rad: f64, criterion_tilt_deg: f64) -> Vec<Rule> {
    vec![
        Rule {
            name: "level".into(),
            description: "the base held level (every scheme without thrust vectoring, ideally)"
                .into(),
            max_tilt_deg: 0.0,
        },
        Rule {
            name: "thrust vectoring".into(),
            description: "any tilt up to the thrust-vectoring objective's `max_tilt`".into(),
            max_tilt_deg: vectoring_max_tilt_rad.to_degrees(),
        },
        Rule {
            name: "up to the criterion".into(),
            description: "any tilt the stability criterion allows".into(),
            max_tilt_deg: criterion_tilt_deg,
        },
    ]
}

/// The interval of pushes `F` (along `direction`, N) held at `tilt` (rad)
/// from `state`, with the index of the input bounding its upper end; `None`
/// when no push is held there or the input map is singular.
fn interval(
    dynamics: &mut RigidBodyDynamics,
    t: &mut aphri_model::Terms,
    state: &State,
    direction: &Vector3<f64>,
    tilt: f64,
) -> Result<Option<(f64, f64, usize)>, ExperimentError> {
    let axis = Vector3::z().cross(direction);
    let axis = if axis.norm() > 1e-12 {
        axis.normalize()
    } else {
        Vector3::y()
    };
    let mut q = state.q.clone();
    q.quat_b = UnitQuaternion::from_scaled_axis(axis * tilt) * q.quat_b;
    let nu = DVector::zeros(state.nu.len());
    dynamics
        .terms(&q, &nu, t)
        .map_err(|e| ExperimentError::Figures(format!("quasi-static terms: {e}")))?;
    let w1 = Vector6::new(direction.x, direction.y, direction.z, 0.0, 0.0, 0.0);
    let g: &DMatrix<f64> = &t.input_map;
    let Some(lu) = g.clone().lu().try_inverse() else {
        return Ok(None);
    };
    let u0 = &lu * &t.gravity;
    let u1 = -(&lu * (t.jacobian.transpose() * w1));
    let limits = dynamics.limits();
    let (mut lo, mut hi, mut binding) = (f64::NEG_INFINITY, f64::INFINITY, 0);
    for i in 0..u0.len() {
        let (l, u) = (limits.input_lower[i], limits.input_upper[i]);
        if u1[i].abs() < 1e-12 {
            if u0[i] < l || u0[i] > u {
                return Ok(None);
            }
            continue;
        }
        let (a, b) = ((l - u0[i]) / u1[i], (u - u0[i]) / u1[i]);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        lo = lo.max(a);
        if b < hi {
            hi = b;
            binding = i;
        }
    }
    Ok((lo <= hi).then_some((lo, hi, binding)))
}

/// The capacity of each rule along `direction` from `state` (its arm
/// angles and yaw kept), on tilts `step_deg` apart.
pub fn capacities(
    model: &std::sync::Arc<Model>,
    state: &State,
    direction: [f64; 3],
    rules: &[Rule],
    step_deg: f64,
) -> Result<Vec<Capacity>, ExperimentError> {
    let d = Vector3::from(direction);
    let norm = d.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(ExperimentError::Figures(
            "quasi-static: the push direction is zero or not finite".into(),
        ));
    }
    let d = d / norm;
    let mut dynamics = RigidBodyDynamics::new(model.clone());
    let mut terms = dynamics.new_terms();
    let n_p = model.dims().n_p;
    let mut out = Vec::new();
    for rule in rules {
        let n = (rule.max_tilt_deg / step_deg).round() as i64;
        let mut intervals = Vec::new();
        for j in -n..=n {
            let tilt = (j as f64 * step_deg).to_radians();
            if let Some((lo, hi, b)) = interval(&mut dynamics, &mut terms, state, &d, tilt)? {
                intervals.push((lo, hi, b, tilt));
            }
        }
        // The union's component that holds F = 0, grown to the right.
        intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut reach: Option<(f64, f64, usize)> = None;
        for &(lo, hi, b, tilt) in &intervals {
            match reach {
                None if lo <= 0.0 && hi >= 0.0 => reach = Some((hi, tilt, b)),
                Some((r, _, _)) if lo <= r && hi > r => reach = Some((hi, tilt, b)),
                _ => {}
            }
        }
        let (capacity_n, tilt, b) = reach.unwrap_or((0.0, 0.0, 0));
        let binding = if b < n_p {
            format!("thrust {}", b + 1)
        } else {
            format!("joint {}", b - n_p + 1)
        };
        out.push(Capacity {
            rule: rule.clone(),
            capacity_n,
            tilt_deg: tilt.to_degrees(),
            binding,
        });
    }
    Ok(out)
}

/// The table as markdown (no heading).
pub fn capacities_md(caps: &[Capacity], direction: [f64; 3], step_deg: f64) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Held at rest at the initial configuration, pushed along {direction:?} at the EE: the \
         largest steady push each attitude rule holds with every thrust and joint torque inside \
         its bounds (exact per attitude, tilts {step_deg} deg apart; negative tilt leans the \
         base against the push).\n"
    );
    let _ = writeln!(
        out,
        "| rule | tilts allowed (deg) | capacity (N) | at tilt (deg) | bound that ends it |\n|---|---:|---:|---:|---|"
    );
    for c in caps {
        let _ = writeln!(
            out,
            "| {} | ±{:.1} | {:.2} | {:.1} | {} |",
            c.rule.name, c.rule.max_tilt_deg, c.capacity_n, c.tilt_deg, c.binding
        );
    }
    out
}

/// The table as CSV: `rule,max_tilt_deg,capacity_n,tilt_deg,binding`.
pub fn capacities_csv(caps: &[Capacity]) -> String {
    let mut out =
        crate::shared::tables::CsvText::new("rule,max_tilt_deg,capacity_n,tilt_deg,binding");
    for c in caps {
        out.row(&[
            &c.rule.name,
            &c.rule.max_tilt_deg,
            &c.capacity_n,
            &c.tilt_deg,
            &c.binding,
        ]);
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> (std::sync::Arc<Model>, State) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join("pulses.toml");
        let scenario = aphri_sim::Scenario::from_file(&path).unwrap();
        let model = scenario.load_model().unwrap();
        let state = scenario.initial_state(&model).unwrap();
        (model, state)
    }

    /// The level base's capacity is the saturation onset the book quotes
    /// (6.4 N along +x), tilting only adds, and at the capacity the bounding
    /// input is exactly at its bound (checked by an independent solve).
    #[test]
    fn level_capacity_is_the_onset_and_tilt_only_adds() {
        let (model, state) = robot();
        let caps = capacities(&model, &state, [1.0, 0.0, 0.0], &rules(0.35, 60.0), 0.1).unwrap();
        assert!((caps[0].capacity_n - 6.38).abs() < 0.01, "{caps:?}");
        assert_eq!(caps[0].tilt_deg, 0.0);
        assert!(caps[1].capacity_n > caps[0].capacity_n);
        assert!(caps[2].capacity_n >= caps[1].capacity_n);
        // Independent check at the level capacity: solve G u = g - J' w.
        let mut d = RigidBodyDynamics::new(model.clone());
        let mut t = d.new_terms();
        d.terms(&state.q, &DVector::zeros(9), &mut t).unwrap();
        let w = Vector6::new(caps[0].capacity_n, 0.0, 0.0, 0.0, 0.0, 0.0);
        let u = t
            .input_map
            .clone()
            .lu()
            .solve(&(&t.gravity - t.jacobian.transpose() * w))
            .unwrap();
        let l = model.limits();
        let margin = (0..9)
            .map(|i| (u[i] - l.input_lower[i]).min(l.input_upper[i] - u[i]))
            .fold(f64::INFINITY, f64::min);
        assert!(margin.abs() < 1e-9, "margin {margin}");
    }
}
