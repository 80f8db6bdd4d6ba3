//! Seeded measurement noise: the same seed gives the same run bit for bit.
//!
//! The generator is xoshiro256++ seeded through SplitMix64 (Blackman and
//! Vigna), normal deviates by the Box-Muller transform; both are a few lines,
//! fixed here so that a recorded seed means the same numbers in every future
//! version (a dependency's stream could change under a minor update).

use aphri_model::State;
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::{SimError, non_negative};

/// `[plant.noise]`: standard deviations of zero-mean Gaussian noise on what
/// the controller measures (all zero by default: exact measurements).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSettings {
    /// Base position, m.
    pub position: f64,
    /// Base attitude, rad (a body-frame rotation vector `R <- R exp(n)`).
    pub attitude: f64,
    /// Joint positions, rad.
    pub joints: f64,
    /// Base linear velocity, m/s.
    pub linear_velocity: f64,
    /// Base angular velocity, rad/s.
    pub angular_velocity: f64,
    /// Joint rates, rad/s.
    pub joint_velocity: f64,
    /// Measured human force, N.
    pub force: f64,
    /// Measured human torque, N m.
    pub torque: f64,
}

impl NoiseSettings {
    /// Checks that every deviation is finite and not negative.
    pub fn validate(&self) -> Result<(), SimError> {
        for (key, v) in [
            ("position", self.position),
            ("attitude", self.attitude),
            ("joints", self.joints),
            ("linear_velocity", self.linear_velocity),
            ("angular_velocity", self.angular_velocity),
            ("joint_velocity", self.joint_velocity),
            ("force", self.force),
            ("torque", self.torque),
        ] {
            non_negative(key, v)?;
        }
        Ok(())
    }

    /// Whether every deviation is zero.
    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }
}

/// xoshiro256++.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
    /// The second deviate of the last Box-Muller pair.
    spare: Option<f64>,
}

impl Rng {
    /// A generator from a seed (SplitMix64 fills the state).
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        Self {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform on `(0, 1]`.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let r = (-2.0 * self.uniform().ln()).sqrt();
        let phi = std::f64::consts::TAU * self.uniform();
        self.spare = Some(r * phi.sin());
        r * phi.cos()
    }

    fn vector3(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

/// The measurement noise of a run.
#[derive(Debug, Clone)]
pub struct Noise {
    settings: NoiseSettings,
    rng: Rng,
}

impl Noise {
    /// Noise with `settings` from `seed`.
    pub fn new(settings: NoiseSettings, seed: u64) -> Self {
        Self {
            settings,
            rng: Rng::new(seed),
        }
    }

    /// Writes the measured state (`truth` plus noise) into `out`, in place
    /// (no allocation). Draws nothing when every deviation is zero.
    pub fn measure_state(&mut self, truth: &State, out: &mut State) {
        out.q.p_b = truth.q.p_b;
        out.q.quat_b = truth.q.quat_b;
        out.q.q_a.copy_from(&truth.q.q_a);
        out.nu.copy_from(&truth.nu);
        let s = self.settings;
        if s.is_zero() {
            return;
        }
        out.q.p_b += self.rng.vector3(s.position);
        out.q.quat_b *= UnitQuaternion::from_scaled_axis(self.rng.vector3(s.attitude));
        for v in out.q.q_a.iter_mut() {
            *v += s.joints * self.rng.normal();
        }
        for k in 0..3 {
            out.nu[k] += s.linear_velocity * self.rng.normal();
        }
        for k in 3..6 {
            out.nu[k] += s.angular_velocity * self.rng.normal();
        }
        for k in 6..out.nu.len() {
            out.nu[k] += s.joint_velocity * self.rng.normal();
        }
    }

    /// The measured wrench: `truth` plus noise.
    pub fn measure_wrench(&mut self, truth: &Vector6<f64>) -> Vector6<f64> {
        let (f, t) = (self.settings.force, self.settings.torque);
        if f == 0.0 && t == 0.0 {
            return *truth;
        }
        let df = self.rng.vector3(f);
        let dt = self.rng.vector3(t);
        truth + Vector6::new(df.x, df.y, df.z, dt.x, dt.y, dt.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_deviates_have_unit_variance() {
        let mut rng = Rng::new(7);
        let n = 200_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n {
            let z = rng.normal();
            sum += z;
            sq += z * z;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) for the variance.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
    }

    #[test]
    fn same_seed_same_stream_other_seed_other_stream() {
        let a: Vec<u64> = (0..8)
            .scan(Rng::new(1), |r, _| Some(r.next_u64()))
            .collect();
        let b: Vec<u64> = (0..8)
            .scan(Rng::new(1), |r, _| Some(r.next_u64()))
            .collect();
        let c: Vec<u64> = (0..8)
            .scan(Rng::new(2), |r, _| Some(r.next_u64()))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
