//! The plant's rotors: commanded thrust -> commanded speed -> first-order
//! motor lag -> actual thrust and drag torque.
//!
//! With `f = c_f w^2` (w in rev/s) the motor controller turns a commanded
//! thrust `f_c` into the speed `w_c = sqrt(max(f_c, 0) / c_f)` with the
//! *nominal* `c_f` (what the controller believes), clipped to
//! `[speed_min, speed_max]`. The speed follows `dw/dt = (w_c - w) / T` with
//! `T = time_constant_up` when speeding up and `time_constant_down` when
//! slowing down; the thrust the propeller makes is `c_f' w^2` with the plant's
//! own coefficient `c_f' = thrust_coefficient_scale c_f`, and its reaction
//! torque is `c_d` times that thrust. Without lag the speed is the commanded
//! one at once, so the thrust is `f_c` clipped to the controller's bounds
//! `[c_f w_min^2, c_f w_max^2]` exactly (times the coefficient error).

use aphri_model::RotorParams;
use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// `[plant.rotors]`: which parts of the rotor model are on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RotorSettings {
    /// First-order motor lag with the manifest's time constants. Default
    /// `false` (the speed follows the command at once).
    pub lag: bool,
    /// Clip the commanded speed to the manifest's `[speed_min, speed_max]`
    /// (equivalently, the thrust to the controller's bounds). Default `true`.
    pub speed_limits: bool,
}

impl Default for RotorSettings {
    fn default() -> Self {
        Self {
            lag: false,
            speed_limits: true,
        }
    }
}

/// The rotor model of one plant (all rotors share the parameters).
#[derive(Debug, Clone)]
pub struct Rotors {
    settings: RotorSettings,
    params: RotorParams,
    /// `c_f'`, the plant's thrust coefficient.
    thrust_coefficient: f64,
    /// Commanded speeds `w_c`, rev/s (held between control steps).
    commanded: Vec<f64>,
    /// Commanded thrusts after clipping (the ideal actuator's thrust).
    clipped: Vec<f64>,
}

impl Rotors {
    /// Rotors with the manifest's `params` and the plant's coefficient error
    /// `thrust_coefficient_scale` (1 = nominal).
    pub fn new(
        settings: RotorSettings,
        params: RotorParams,
        count: usize,
        thrust_coefficient_scale: f64,
    ) -> Result<Self, SimError> {
        crate::error::positive(
            "mismatch.thrust_coefficient_scale",
            thrust_coefficient_scale,
        )?;
        if settings.lag {
            crate::error::positive("rotor time_constant_up", params.time_constant_up)?;
            crate::error::positive("rotor time_constant_down", params.time_constant_down)?;
        }
        Ok(Self {
            settings,
            params,
            thrust_coefficient: params.thrust_coefficient * thrust_coefficient_scale,
            commanded: vec![0.0; count],
            clipped: vec![0.0; count],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &RotorSettings {
        &self.settings
    }

    /// Number of rotors.
    pub fn count(&self) -> usize {
        self.commanded.len()
    }

    /// Whether the rotor speeds are states of the plant (lag on).
    pub fn has_lag(&self) -> bool {
        self.settings.lag
    }

    /// Takes a new command (thrusts, N), held until the next call.
    pub fn command(&mut self, thrust: &[f64]) {
        let p = &self.params;
        let (f_min, f_max) = (p.thrust_min(), p.thrust_max());
        for (i, &f) in thrust.iter().enumerate() {
            let fc = if self.settings.speed_limits {
                f.clamp(f_min, f_max)
            } else {
                f.max(0.0)
            };
            self.clipped[i] = fc;
            self.commanded[i] = (fc / p.thrust_coefficient).sqrt();
        }
    }

    /// Commanded speeds, rev/s.
    pub fn commanded_speed(&self) -> &[f64] {
        &self.commanded
    }

    /// The speed derivative `dw/dt` at speeds `w` (lag on).
    pub fn speed_rate(&self, w: &[f64], rate: &mut [f64]) {
        let p = &self.params;
        for i in 0..w.len() {
            let e = self.commanded[i] - w[i];
            let tc = if e > 0.0 {
                p.time_constant_up
            } else {
                p.time_constant_down
            };
            rate[i] = e / tc;
        }
    }

    /// Actual thrusts at speeds `w` (lag on) or from the held command (lag off).
    pub fn thrust(&self, w: &[f64], thrust: &mut [f64]) {
        let scale = self.thrust_coefficient / self.params.thrust_coefficient;
        for i in 0..thrust.len() {
            thrust[i] = if self.settings.lag {
                self.thrust_coefficient * w[i] * w[i]
            } else {
                scale * self.clipped[i]
            };
        }
    }

    /// The rotor speeds at actual thrusts from the plant's coefficient (for
    /// logs without lag): `sqrt(f / c_f')`.
    pub fn speed_of_thrust(&self, f: f64) -> f64 {
        (f.max(0.0) / self.thrust_coefficient).sqrt()
    }

    /// Drag-to-thrust ratio `c_d`, m.
    pub fn drag_to_thrust(&self) -> f64 {
        self.params.drag_to_thrust
    }
}
