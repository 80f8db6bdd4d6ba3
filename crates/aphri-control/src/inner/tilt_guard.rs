//! The tilt guard: once the base's roll or pitch passes `threshold`, a row
//! on the predicted Euler acceleration forces the angle back,
//! `sign(x) xdd <= -kp (|x| - threshold) - kd sign(x) xd` for `x` = roll,
//! pitch, with `xdd` affine in `u` through `qdd = B u + h`.

use aphri_model::Configuration;
use nalgebra::Vector3;

use super::rows::RowWriter;
use super::{FormulationInput, TiltGuardSettings};
use crate::config_error::{ConfigError, check_non_negative, check_positive};
use crate::so3::{roll_pitch, roll_pitch_rate_rows};

/// A validated tilt guard.
#[derive(Debug, Clone)]
pub(super) struct TiltGuard {
    settings: TiltGuardSettings,
}

impl TiltGuard {
    /// Validates `settings` (named `path` in errors) when the guard is on.
    pub(super) fn new(settings: &TiltGuardSettings, path: &str) -> Result<Self, ConfigError> {
        if settings.enabled {
            check_positive(&format!("{path}.threshold"), settings.threshold)?;
            check_non_negative(&format!("{path}.kp"), settings.kp)?;
            check_non_negative(&format!("{path}.kd"), settings.kd)?;
        }
        Ok(Self {
            settings: settings.clone(),
        })
    }

    /// Whether the guard writes a row at `q`.
    pub(super) fn acts_at(&self, q: &Configuration) -> bool {
        if !self.settings.enabled {
            return false;
        }
        let (roll, pitch) = base_roll_pitch(q);
        self.acts_on(roll) || self.acts_on(pitch)
    }

    /// The guard writes a row for an angle past its threshold.
    fn acts_on(&self, angle: f64) -> bool {
        angle.abs() > self.settings.threshold
    }

    /// Writes the rows of the angles past the threshold (as many as fit).
    pub(super) fn write_rows(&self, input: &FormulationInput<'_>, out: &mut RowWriter<'_>) {
        if !self.settings.enabled {
            return;
        }
        let g = &self.settings;
        let (roll, pitch) = base_roll_pitch(input.q);
        let omega = Vector3::new(input.nu[3], input.nu[4], input.nu[5]);
        let (a, b) = roll_pitch_rate_rows(roll, pitch);
        let (roll_rate, pitch_rate) = (a.dot(&omega), b.dot(&omega));
        // Time derivatives of the rows a(roll, pitch), b(roll): the
        // velocity-product part of the Euler accelerations.
        let (sr, cr) = roll.sin_cos();
        let cp = pitch.cos().max(1e-6);
        let tp = pitch.sin() / cp;
        let a_dot = Vector3::new(
            0.0,
            cr * roll_rate * tp + sr * pitch_rate / (cp * cp),
            -sr * roll_rate * tp + cr * pitch_rate / (cp * cp),
        );
        let b_dot = Vector3::new(0.0, -sr * roll_rate, -cr * roll_rate);
        let pred = input.prediction;
        for (angle, rate, row, row_dot) in
            [(roll, roll_rate, a, a_dot), (pitch, pitch_rate, b, b_dot)]
        {
            if !self.acts_on(angle) || out.is_full() {
                continue;
            }
            let sign = angle.signum();
            // sign * (row . (B_w u + h_w) + row_dot . omega) <= limit
            let limit = -g.kp * (angle.abs() - g.threshold) - g.kd * sign * rate;
            let mut constant = row_dot.dot(&omega);
            for k in 0..3 {
                constant += row[k] * pred.h[3 + k];
            }
            let coefficient = |c| {
                let mut coeff = 0.0;
                for k in 0..3 {
                    coeff += row[k] * pred.b[(3 + k, c)];
                }
                sign * coeff
            };
            out.push(coefficient, f64::NEG_INFINITY, limit - sign * constant);
        }
    }
}

/// Roll and pitch of the base at `q` (the angles the tilt guard watches).
fn base_roll_pitch(q: &Configuration) -> (f64, f64) {
    roll_pitch(q.quat_b.to_rotation_matrix().matrix())
}
