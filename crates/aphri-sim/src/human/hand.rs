//! A hand guiding the EE: a spring-damper from the EE to a moving hand
//! target, with a force limit (a stand-in for a person leading the robot).
//!
//! On `[grab, release)`:
//!
//! ```text
//! F = K (p_hand(t) - p_e) + D (v_hand(t) - v_e),   scaled to |F| = max_force when larger
//! ```
//!
//! torque zero; outside the window the wrench is zero. The hand moves along
//! a [`Waypoints`] trajectory (positions only).

use aphri_control::TrajectorySample;
use nalgebra::{Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::{BuildContext, EeState, HumanInput, nested};
use crate::desired::DesiredTrajectory;
use crate::error::{SimError, non_negative, positive};
use crate::waypoints::{WaypointSettings, Waypoints};

/// `kind = "hand"`.
///
/// ```toml
/// kind = "hand"
/// stiffness = 200.0      # N/m
/// damping = 20.0         # N s/m
/// max_force = 15.0       # N
/// grab = 1.0             # s, default 0
/// release = 9.0          # s, default inf (never)
/// [target]               # the hand's path (rpy is ignored)
/// relative = true        # offsets from the EE start position
/// waypoints = [{ t = 1.0, position = [0.0, 0.0, 0.0] }, { t = 5.0, position = [0.3, 0.0, 0.0] }]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandSettings {
    /// Spring constant K, N/m (>= 0).
    pub stiffness: f64,
    /// Damping D, N s/m (>= 0).
    pub damping: f64,
    /// Largest force norm, N (> 0).
    pub max_force: f64,
    /// When the hand takes hold, s. Default 0.
    #[serde(default)]
    pub grab: f64,
    /// When it lets go, s (> grab). Default `inf`: never.
    #[serde(default = "never")]
    pub release: f64,
    /// The hand's path; `relative = true` means offsets from the EE start.
    pub target: WaypointSettings,
}

fn never() -> f64 {
    f64::INFINITY
}

impl HandSettings {
    /// Checks the values (keys relative to the section, `target.waypoints[0].t`).
    pub fn validate(&self) -> Result<(), SimError> {
        non_negative("stiffness", self.stiffness)?;
        non_negative("damping", self.damping)?;
        positive("max_force", self.max_force)?;
        non_negative("grab", self.grab)?;
        if self.release.is_nan() || self.release <= self.grab {
            return Err(SimError::invalid(
                "release",
                format!(
                    "must be greater than grab = {}, got {}",
                    self.grab, self.release
                ),
            ));
        }
        self.target.validate().map_err(|e| nested(e, "target"))
    }
}

/// A built hand model.
#[derive(Debug, Clone, PartialEq)]
pub struct Hand {
    stiffness: f64,
    damping: f64,
    max_force: f64,
    grab: f64,
    release: f64,
    target: Waypoints,
}

impl Hand {
    /// Validates the settings; the hand's path starts at `ctx.ee_start`.
    pub fn new(settings: &HandSettings, ctx: &BuildContext) -> Result<Self, SimError> {
        settings.validate()?;
        let start = TrajectorySample::at_rest(ctx.ee_start, Rotation3::identity());
        let target = Waypoints::new(&settings.target, &start).map_err(|e| nested(e, "target"))?;
        Ok(Self {
            stiffness: settings.stiffness,
            damping: settings.damping,
            max_force: settings.max_force,
            grab: settings.grab,
            release: settings.release,
            target,
        })
    }

    /// The hand's position and velocity at `t`, world frame.
    pub fn hand(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let mut s = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
        self.target.sample(t, &mut s);
        (s.position, s.linear_velocity)
    }
}

impl HumanInput for Hand {
    fn wrench(&mut self, t: f64, ee: &EeState) -> Vector6<f64> {
        if t.is_nan() {
            return Vector6::repeat(f64::NAN);
        }
        if t < self.grab || t >= self.release {
            return Vector6::zeros();
        }
        let (p, v) = self.hand(t);
        let mut f = (p - ee.position) * self.stiffness + (v - ee.linear_velocity) * self.damping;
        let norm = f.norm();
        if norm > self.max_force {
            f *= self.max_force / norm;
        }
        Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
    }
}
