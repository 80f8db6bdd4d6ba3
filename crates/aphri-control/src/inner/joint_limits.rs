//! Acceleration-level joint-limit rows: near a position limit, or fast, an
//! arm joint's predicted acceleration `qdd_k = (B u + h)_k` is bounded so that
//! over the horizon `T` it stops before its position limit and stays under
//! its speed limit:
//!
//! `max(2 (q_l - q - dq T) / T^2, (-v - dq) / T) <= qdd_k <=
//!  min(2 (q_u - q - dq T) / T^2, (v - dq) / T)`.
//!
//! A row is written only for a joint within `activation` of a position limit
//! or above `activation_speed` of its speed limit, so a QP far from the
//! limits keeps its box-only form (and its speed).

use aphri_model::Limits;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::FormulationInput;
use super::rows::RowWriter;
use crate::config_error::{ConfigError, check_positive};

/// `[formulation.joint_limits]`: off by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointLimitSettings {
    /// Write the rows. Default `false`.
    pub enabled: bool,
    /// Horizon `T`, s. Default 0.1.
    pub horizon: f64,
    /// Distance to a position limit below which a joint gets its row, rad.
    /// Default 0.3.
    pub activation: f64,
    /// Fraction of the speed limit above which a joint gets its row. Default 0.5.
    pub activation_speed: f64,
}

impl Default for JointLimitSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            horizon: 0.1,
            activation: 0.3,
            activation_speed: 0.5,
        }
    }
}

impl JointLimitSettings {
    /// Checks the numbers (when enabled), key paths rooted at `path`.
    pub fn validate_at(&self, path: &str) -> Result<(), ConfigError> {
        if self.enabled {
            check_positive(&format!("{path}.horizon"), self.horizon)?;
            check_positive(&format!("{path}.activation"), self.activation)?;
            check_positive(&format!("{path}.activation_speed"), self.activation_speed)?;
        }
        Ok(())
    }
}

/// The validated rows' settings.
#[derive(Debug, Clone)]
pub(super) struct JointLimitRows {
    settings: JointLimitSettings,
}

impl JointLimitRows {
    pub(super) fn new(settings: &JointLimitSettings, path: &str) -> Result<Self, ConfigError> {
        settings.validate_at(path)?;
        Ok(Self {
            settings: settings.clone(),
        })
    }

    /// Whether joint `k` at `(q, dq)` gets a row.
    fn acts(&self, limits: &Limits, k: usize, q: f64, dq: f64) -> bool {
        let s = &self.settings;
        let v = limits
            .joint_velocity
            .get(k)
            .copied()
            .unwrap_or(f64::INFINITY);
        q - limits.joint_lower[k] < s.activation
            || limits.joint_upper[k] - q < s.activation
            || dq.abs() > s.activation_speed * v
    }

    /// Whether any row is written at `(q_A, nu)`.
    #[inline]
    pub(super) fn acts_at(&self, limits: &Limits, q_a: &DVector<f64>, nu: &DVector<f64>) -> bool {
        self.settings.enabled && (0..q_a.len()).any(|k| self.acts(limits, k, q_a[k], nu[6 + k]))
    }

    /// Writes the rows of the joints that need one (as many as fit).
    pub(super) fn write_rows(&self, input: &FormulationInput<'_>, out: &mut RowWriter<'_>) {
        if !self.settings.enabled {
            return;
        }
        let t = self.settings.horizon;
        let pred = input.prediction;
        let l = input.limits;
        for k in 0..input.q.q_a.len() {
            let (q, dq) = (input.q.q_a[k], input.nu[6 + k]);
            if !self.acts(l, k, q, dq) || out.is_full() {
                continue;
            }
            let v = l.joint_velocity.get(k).copied().unwrap_or(f64::INFINITY);
            let mut lo = (2.0 * (l.joint_lower[k] - q - dq * t) / (t * t)).max((-v - dq) / t);
            let mut hi = (2.0 * (l.joint_upper[k] - q - dq * t) / (t * t)).min((v - dq) / t);
            if lo > hi {
                // Past a limit and too fast at once: ask for the stopping
                // acceleration of the position bound alone.
                let stop = if q > l.joint_upper[k] { hi } else { lo };
                lo = stop;
                hi = stop;
            }
            let r = 6 + k;
            out.push(|c| pred.b[(r, c)], lo - pred.h[r], hi - pred.h[r]);
        }
    }
}
