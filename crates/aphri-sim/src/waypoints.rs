//! Waypoint trajectories: EE poses at given times, joined by rest-to-rest
//! minimum-jerk segments in position and along the SO(3) geodesic in
//! orientation.
//!
//! Between waypoints `a` and `b` (times `t_a < t_b`, `T = t_b - t_a`,
//! `tau = (t - t_a) / T`):
//!
//! ```text
//! s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5
//! p = p_a + s (p_b - p_a)                 v = sdot (p_b - p_a)        a = sddot (p_b - p_a)
//! R = R_a exp(s phi), phi = log(R_a' R_b)  omega = sdot R_a phi        alpha = sddot R_a phi
//! ```
//!
//! (`omega`, `alpha` in the world frame; `sdot = s'(tau) / T`,
//! `sddot = s''(tau) / T^2`). Velocity and acceleration vanish at every
//! waypoint; before the first and after the last the trajectory holds still.

use aphri_control::{TrajectorySample, so3};
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::desired::DesiredTrajectory;
use crate::error::{SimError, finite, non_negative};

/// The `[trajectory]` section: timed EE waypoints.
///
/// ```toml
/// relative = false                     # default: positions are world positions
/// [[waypoints]]
/// t = 2.0                              # s; the start pose is held from t = 0
/// position = [0.5, 0.0, 1.5]           # m
/// rpy = [0.0, 0.0, 0.3]                # rad, optional
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSettings {
    /// The waypoints, times strictly increasing; at least one.
    pub waypoints: Vec<Waypoint>,
    /// `false` (default): positions are world positions; `true`: offsets
    /// from the start position. Orientations are always world orientations.
    #[serde(default)]
    pub relative: bool,
}

/// One EE pose at a time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time, s from the start of the run (finite, >= 0).
    pub t: f64,
    /// EE position, m (world, or an offset when `relative`).
    pub position: [f64; 3],
    /// EE orientation as roll, pitch, yaw (rad): `R = Rz(yaw) Ry(pitch)
    /// Rx(roll)`. Omitted: the previous waypoint's orientation (the start
    /// orientation for the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<[f64; 3]>,
}

impl WaypointSettings {
    /// Checks the list: not empty, every number finite, times >= 0 and
    /// strictly increasing. Keys are relative to the section
    /// (`waypoints[2].t`).
    pub fn validate(&self) -> Result<(), SimError> {
        if self.waypoints.is_empty() {
            return Err(SimError::invalid(
                "waypoints",
                "needs at least one waypoint",
            ));
        }
        let mut previous = f64::NEG_INFINITY;
        for (i, w) in self.waypoints.iter().enumerate() {
            non_negative(&format!("waypoints[{i}].t"), w.t)?;
            if w.t <= previous {
                return Err(SimError::invalid(
                    format!("waypoints[{i}].t"),
                    format!("times must increase strictly: {} follows {previous}", w.t),
                ));
            }
            previous = w.t;
            finite(&format!("waypoints[{i}].position"), &w.position)?;
            if let Some(rpy) = &w.rpy {
                finite(&format!("waypoints[{i}].rpy"), rpy)?;
            }
        }
        Ok(())
    }
}

/// The rotation `Rz(yaw) Ry(pitch) Rx(roll)` of `[roll, pitch, yaw]`.
pub fn rotation_from_rpy(rpy: &[f64; 3]) -> Rotation3<f64> {
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// The minimum-jerk time law and its first two derivatives in `tau`.
pub fn minimum_jerk(tau: f64) -> (f64, f64, f64) {
    let t2 = tau * tau;
    let t3 = t2 * tau;
    (
        t3 * (10.0 + tau * (-15.0 + 6.0 * tau)),
        30.0 * t2 * (1.0 - tau) * (1.0 - tau),
        60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)),
    )
}

/// A pose the trajectory passes through at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Knot {
    t: f64,
    position: Vector3<f64>,
    rotation: Rotation3<f64>,
    /// From this knot to the next: `p_b - p_a` and `R_a phi` (world frame).
    step: Vector3<f64>,
    turn: Vector3<f64>,
    /// `log(R_a' R_b)`, body frame of this knot.
    phi: Vector3<f64>,
}

/// A waypoint trajectory, built from [`WaypointSettings`] and the start pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints {
    knots: Vec<Knot>,
}

impl Waypoints {
    /// Builds the trajectory from the settings (validated here) and the
    /// start pose (the EE pose at t = 0; its velocities are not used). When
    /// the first waypoint is later than t = 0 the trajectory starts at rest
    /// at the start pose.
    pub fn new(settings: &WaypointSettings, start: &TrajectorySample) -> Result<Self, SimError> {
        settings.validate()?;
        finite("start.position", start.position.as_slice())?;
        finite("start.rotation", start.rotation.matrix().as_slice())?;
        let (start_position, start_rotation) = (&start.position, &start.rotation);
        let origin = if settings.relative {
            *start_position
        } else {
            Vector3::zeros()
        };
        let mut knots = Vec::with_capacity(settings.waypoints.len() + 1);
        let mut rotation = *start_rotation;
        if settings.waypoints[0].t > 0.0 {
            knots.push(Knot::at(0.0, *start_position, rotation));
        }
        for w in &settings.waypoints {
            if let Some(rpy) = &w.rpy {
                rotation = rotation_from_rpy(rpy);
            }
            knots.push(Knot::at(w.t, origin + Vector3::from(w.position), rotation));
        }
        for i in 1..knots.len() {
            let (a, b) = (knots[i - 1], knots[i]);
            let phi = so3::log(&(a.rotation.inverse() * b.rotation));
            let k = &mut knots[i - 1];
            k.step = b.position - a.position;
            k.phi = phi;
            k.turn = a.rotation * phi;
        }
        Ok(Self { knots })
    }

    /// The times of the knots: the waypoints', after t = 0 when the start
    /// pose was added.
    pub fn times(&self) -> impl Iterator<Item = f64> + '_ {
        self.knots.iter().map(|k| k.t)
    }

    /// Time of the last waypoint, s: the trajectory holds from then on.
    pub fn end_time(&self) -> f64 {
        self.knots.last().map_or(0.0, |k| k.t)
    }
}

impl Knot {
    fn at(t: f64, position: Vector3<f64>, rotation: Rotation3<f64>) -> Self {
        Self {
            t,
            position,
            rotation,
            step: Vector3::zeros(),
            turn: Vector3::zeros(),
            phi: Vector3::zeros(),
        }
    }
}

impl DesiredTrajectory for Waypoints {
    /// Allocation-free; O(log n) in the number of waypoints. A non-finite
    /// `t` gives a sample of NaNs (which the controller rejects) rather than
    /// a plausible pose.
    fn sample(&self, t: f64, out: &mut TrajectorySample) {
        if t.is_nan() {
            let nan = Vector3::repeat(f64::NAN);
            *out = TrajectorySample {
                position: nan,
                rotation: Rotation3::from_matrix_unchecked(nalgebra::Matrix3::repeat(f64::NAN)),
                linear_velocity: nan,
                angular_velocity: nan,
                linear_acceleration: nan,
                angular_acceleration: nan,
            };
            return;
        }
        // The knot that starts the segment holding `t` (the last knot when
        // `t` is at or past it, the first when before it).
        let i = self.knots.partition_point(|k| k.t <= t).saturating_sub(1);
        let a = &self.knots[i];
        let Some(b) = self.knots.get(i + 1).filter(|_| t > a.t) else {
            *out = TrajectorySample::at_rest(a.position, a.rotation);
            return;
        };
        let duration = b.t - a.t;
        let (s, ds, dds) = minimum_jerk((t - a.t) / duration);
        let (sdot, sddot) = (ds / duration, dds / (duration * duration));
        out.position = a.position + a.step * s;
        out.rotation = a.rotation * so3::exp(&(a.phi * s));
        out.linear_velocity = a.step * sdot;
        out.angular_velocity = a.turn * sdot;
        out.linear_acceleration = a.step * sddot;
        out.angular_acceleration = a.turn * sddot;
    }
}
