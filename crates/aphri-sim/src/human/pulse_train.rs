//! A train of force pulses along a fixed direction: the campaign of the
//! paper's Table I (five 1 s pulses along `x_W`).
//!
//! Pulse `k` (`k = 0 .. count`) starts at `t_k = start + k (width + gap)`
//! and is active on `[t_k, t_k + width)`. Its profile is 1 inside; with
//! `edge > 0` it rises over `[t_k, t_k + edge]` and falls over
//! `[t_k + width - edge, t_k + width]` along raised-cosine ramps
//! `(1 - cos(pi u)) / 2`, so each pulse's impulse is
//! `amplitude (width - edge)`. Force `amplitude * direction * profile`,
//! torque zero.

use std::f64::consts::PI;

use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::{EeState, HumanInput, finite_number};
use crate::error::{SimError, finite, non_negative, positive};

/// `kind = "pulse-train"`.
///
/// ```toml
/// kind = "pulse-train"
/// amplitude = 10.0             # N
/// direction = [1.0, 0.0, 0.0]  # normalized when built
/// start = 2.0                  # s, onset of the first pulse
/// width = 1.0                  # s
/// gap = 4.0                    # s between the end of a pulse and the next
/// count = 5
/// edge = 0.0                   # s, default 0 (sharp)
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseTrainSettings {
    /// Force magnitude, N (finite; negative reverses the direction).
    pub amplitude: f64,
    /// Direction of the force, world frame; not zero.
    pub direction: [f64; 3],
    /// Onset of the first pulse, s (>= 0).
    pub start: f64,
    /// Duration of one pulse, s (> 0).
    pub width: f64,
    /// Pause between pulses, s (>= 0).
    pub gap: f64,
    /// Number of pulses (>= 1).
    pub count: usize,
    /// Length of each raised-cosine ramp, s: default 0 (sharp edges), at
    /// most `width / 2`.
    #[serde(default)]
    pub edge: f64,
}

impl PulseTrainSettings {
    /// Checks the values (keys relative to the section).
    pub fn validate(&self) -> Result<(), SimError> {
        finite_number("amplitude", self.amplitude)?;
        finite("direction", &self.direction)?;
        if Vector3::from(self.direction).norm() == 0.0 {
            return Err(SimError::invalid("direction", "must not be zero"));
        }
        non_negative("start", self.start)?;
        positive("width", self.width)?;
        non_negative("gap", self.gap)?;
        if self.count == 0 {
            return Err(SimError::invalid("count", "must be at least 1"));
        }
        non_negative("edge", self.edge)?;
        if self.edge > 0.5 * self.width {
            return Err(SimError::invalid(
                "edge",
                format!(
                    "must be at most width / 2 = {}, got {}",
                    0.5 * self.width,
                    self.edge
                ),
            ));
        }
        Ok(())
    }
}

/// A built pulse train.
#[derive(Debug, Clone, PartialEq)]
pub struct PulseTrain {
    force: Vector3<f64>,
    start: f64,
    width: f64,
    period: f64,
    count: usize,
    edge: f64,
}

impl PulseTrain {
    /// Validates the settings and normalizes the direction.
    pub fn new(settings: &PulseTrainSettings) -> Result<Self, SimError> {
        settings.validate()?;
        let direction = Vector3::from(settings.direction);
        Ok(Self {
            force: direction / direction.norm() * settings.amplitude,
            start: settings.start,
            width: settings.width,
            period: settings.width + settings.gap,
            count: settings.count,
            edge: settings.edge,
        })
    }

    /// Onset of pulse `k`, s.
    pub fn onset(&self, k: usize) -> f64 {
        self.start + k as f64 * self.period
    }

    /// The profile in `[0, 1]` at time `t`.
    pub fn profile(&self, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t < self.start {
            return 0.0;
        }
        // The pulse whose onset is the last at or before `t`; the guess by
        // division is corrected against `onset` itself so the boundaries
        // are exactly those of `onset(k)`.
        let guess = ((t - self.start) / self.period).floor();
        let mut k = if guess.is_finite() {
            (guess as usize).min(self.count - 1)
        } else {
            self.count - 1
        };
        if k + 1 < self.count && t >= self.onset(k + 1) {
            k += 1;
        } else if k > 0 && t < self.onset(k) {
            k -= 1;
        }
        let u = t - self.onset(k);
        if u >= self.width {
            0.0
        } else if u < self.edge {
            ramp(u / self.edge)
        } else if u > self.width - self.edge {
            ramp((self.width - u) / self.edge)
        } else {
            1.0
        }
    }
}

/// The raised-cosine ramp from 0 at `x = 0` to 1 at `x = 1`.
fn ramp(x: f64) -> f64 {
    0.5 * (1.0 - (PI * x).cos())
}

impl HumanInput for PulseTrain {
    fn wrench(&mut self, t: f64, _ee: &EeState) -> Vector6<f64> {
        if t.is_nan() {
            return Vector6::repeat(f64::NAN);
        }
        let f = self.force * self.profile(t);
        Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
    }
}
