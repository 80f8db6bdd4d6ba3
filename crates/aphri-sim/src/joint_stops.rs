//! The arm's actuators and joint stops.
//!
//! The commanded joint torques are clipped to the URDF efforts (when
//! `torque_limits` is on). At a URDF joint limit a stiff, damped unilateral
//! stop acts: with the penetration `pen = q - q_upper > 0` the stop torque is
//! `min(0, -k pen - d dq)`, with `pen = q_lower - q > 0` it is
//! `max(0, k pen - d dq)`: a spring and damper that push out of the stop and
//! never pull into it. The defaults `k = 1000 N m/rad`, `d = 5 N m s/rad`
//! let a joint into its stop by 6 mrad at the arm's 6 N m torque limit; on
//! the bundled arm the stop's period is 21 to 62 ms (joint-space inertias
//! 0.012 to 0.099 kg m^2 at home) with damping ratios 0.25 to 0.74, far
//! slower than the 0.5 ms physics step (`omega h < 0.15`).

use serde::{Deserialize, Serialize};

use crate::error::{SimError, positive};

/// `[plant.arm]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmSettings {
    /// Clip joint torques to the URDF effort limits. Default `true`.
    pub torque_limits: bool,
    /// Unilateral stops at the URDF position limits. Default `true`.
    pub joint_stops: bool,
    /// Stop stiffness `k`, N m/rad (N/m for a prismatic joint). Default 1000.
    pub stop_stiffness: f64,
    /// Stop damping `d`, N m s/rad. Default 5.
    pub stop_damping: f64,
}

impl Default for ArmSettings {
    fn default() -> Self {
        Self {
            torque_limits: true,
            joint_stops: true,
            stop_stiffness: 1000.0,
            stop_damping: 5.0,
        }
    }
}

impl ArmSettings {
    /// Checks the constants.
    pub fn validate(&self) -> Result<(), SimError> {
        positive("stop_stiffness", self.stop_stiffness)?;
        crate::error::non_negative("stop_damping", self.stop_damping)
    }
}

/// The stop torque of one joint at position `q` and rate `dq`.
pub fn stop_torque(settings: &ArmSettings, lower: f64, upper: f64, q: f64, dq: f64) -> f64 {
    let (k, d) = (settings.stop_stiffness, settings.stop_damping);
    if q > upper {
        (-k * (q - upper) - d * dq).min(0.0)
    } else if q < lower {
        (k * (lower - q) - d * dq).max(0.0)
    } else {
        0.0
    }
}
