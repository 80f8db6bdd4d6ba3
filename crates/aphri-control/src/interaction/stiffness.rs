//! Stiffness laws of the interaction-region supervisor (Section III-B.2): the
//! translational stiffness `K(d) >= 0` of the admittance spring as a function
//! of the signed distance `d` of the EE to the region boundary (negative
//! inside), and its slope `dK/dd` (for the power that stiffness variation
//! injects, see the supervisor).
//!
//! Every built-in is constant inside (`k_in`), continuous at the boundary, and
//! non-decreasing outside.

use serde::{Deserialize, Serialize};

use crate::choice::{BuiltinKinds, Choice};
use crate::config_error::{ConfigError, check_finite, check_non_negative, check_positive};

/// A stiffness law as the supervisor holds it.
pub type BoxedLaw = Box<dyn StiffnessLaw + Send + Sync>;

/// The stiffness and its slope at one signed distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessValue {
    /// `K(d)`, N/m.
    pub stiffness: f64,
    /// `dK/dd`, N/m^2 (one-sided where `K` has a kink).
    pub slope: f64,
}

/// Maps the signed distance `d` (m, negative inside) to a stiffness.
///
/// Contract for implementors: `K(d)` finite and `>= 0`, continuous, and
/// non-decreasing for `d >= 0`; `slope` its derivative; no allocation.
///
/// ```
/// use aphri_control::interaction::stiffness::{StiffnessLaw, StiffnessValue};
///
/// /// Linear growth outside: K = k_in + c d.
/// struct Linear { k_in: f64, c: f64 }
///
/// impl StiffnessLaw for Linear {
///     fn evaluate(&self, d: f64) -> StiffnessValue {
///         if d <= 0.0 {
///             StiffnessValue { stiffness: self.k_in, slope: 0.0 }
///         } else {
///             StiffnessValue { stiffness: self.k_in + self.c * d, slope: self.c }
///         }
///     }
/// }
///
/// let law = Linear { k_in: 1.0, c: 100.0 };
/// assert_eq!(law.evaluate(0.5).stiffness, 51.0);
/// ```
pub trait StiffnessLaw {
    /// `K(d)` and `dK/dd`.
    fn evaluate(&self, signed_distance: f64) -> StiffnessValue;
}

/// The paper's law: very light inside, growing quadratically outside,
/// `K = k_in` for `d <= 0` and `K = min(k_in + gain d^2, k_max)` for `d > 0`.
/// Continuous with its slope at the boundary.
///
/// Defaults: `k_in = 1` N/m (a 5 N push would stretch the spring 5 m: the
/// human guides the EE freely across a region of a metre), `gain = 200` N/m^3
/// (51 N/m half a metre outside), no cap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PaperLaw {
    /// Stiffness inside, N/m, `>= 0`.
    pub k_in: f64,
    /// Quadratic gain outside, N/m^3, `>= 0`.
    pub gain: f64,
    /// Optional cap, N/m, `>= k_in`.
    pub k_max: Option<f64>,
}

impl Default for PaperLaw {
    fn default() -> Self {
        Self {
            k_in: 1.0,
            gain: 200.0,
            k_max: None,
        }
    }
}

impl StiffnessLaw for PaperLaw {
    fn evaluate(&self, d: f64) -> StiffnessValue {
        if d <= 0.0 {
            return StiffnessValue {
                stiffness: self.k_in,
                slope: 0.0,
            };
        }
        let k = self.k_in + self.gain * d * d;
        match self.k_max {
            Some(cap) if k >= cap => StiffnessValue {
                stiffness: cap,
                slope: 0.0,
            },
            _ => StiffnessValue {
                stiffness: k,
                slope: 2.0 * self.gain * d,
            },
        }
    }
}

/// A constant stiffness `K = k` everywhere (no region effect).
/// Default `k = 50` N/m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConstantLaw {
    /// Stiffness, N/m, `>= 0`.
    pub k: f64,
}

impl Default for ConstantLaw {
    fn default() -> Self {
        Self { k: 50.0 }
    }
}

impl StiffnessLaw for ConstantLaw {
    fn evaluate(&self, _d: f64) -> StiffnessValue {
        StiffnessValue {
            stiffness: self.k,
            slope: 0.0,
        }
    }
}

/// A smooth step from `k_in` (inside) to `k_out` over `0 <= d <= width`:
/// `K = k_in + (k_out - k_in)(3 s^2 - 2 s^3)`, `s = clamp(d / width, 0, 1)`;
/// continuous with its slope everywhere.
///
/// Defaults: `k_in = 1` N/m, `k_out = 100` N/m, `width = 0.2` m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SmoothstepLaw {
    /// Stiffness inside, N/m, `>= 0`.
    pub k_in: f64,
    /// Stiffness beyond the transition, N/m, `>= k_in`.
    pub k_out: f64,
    /// Width of the transition outside the boundary, m, `> 0`.
    pub width: f64,
}

impl Default for SmoothstepLaw {
    fn default() -> Self {
        Self {
            k_in: 1.0,
            k_out: 100.0,
            width: 0.2,
        }
    }
}

impl StiffnessLaw for SmoothstepLaw {
    fn evaluate(&self, d: f64) -> StiffnessValue {
        let s = (d / self.width).clamp(0.0, 1.0);
        let span = self.k_out - self.k_in;
        StiffnessValue {
            stiffness: self.k_in + span * s * s * (3.0 - 2.0 * s),
            slope: span * 6.0 * s * (1.0 - s) / self.width,
        }
    }
}

/// An exponential barrier outside: `K = k_in` for `d <= 0` and
/// `K = min(k_in + scale (exp(d / length) - 1), k_max)` for `d > 0`.
/// Continuous at the boundary, with a kink of slope `scale / length` there.
///
/// Defaults: `k_in = 1` N/m, `scale = 5` N/m, `length = 0.1` m,
/// `k_max = 1000` N/m (the exponential outgrows any actuator quickly).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExponentialLaw {
    /// Stiffness inside, N/m, `>= 0`.
    pub k_in: f64,
    /// Scale of the exponential term, N/m, `>= 0`.
    pub scale: f64,
    /// Length over which the term grows by e, m, `> 0`.
    pub length: f64,
    /// Optional cap, N/m, `>= k_in`.
    pub k_max: Option<f64>,
}

impl Default for ExponentialLaw {
    fn default() -> Self {
        Self {
            k_in: 1.0,
            scale: 5.0,
            length: 0.1,
            k_max: Some(1000.0),
        }
    }
}

impl StiffnessLaw for ExponentialLaw {
    fn evaluate(&self, d: f64) -> StiffnessValue {
        if d <= 0.0 {
            return StiffnessValue {
                stiffness: self.k_in,
                slope: 0.0,
            };
        }
        let growth = (d / self.length).exp();
        let k = self.k_in + self.scale * (growth - 1.0);
        match self.k_max {
            Some(cap) if k >= cap => StiffnessValue {
                stiffness: cap,
                slope: 0.0,
            },
            _ => StiffnessValue {
                stiffness: k,
                slope: self.scale * growth / self.length,
            },
        }
    }
}

/// A stiffness law in configuration, tagged by `kind`; omitted fields take the
/// documented defaults of each law.
///
/// ```toml
/// [supervisor.stiffness]
/// kind = "paper"        # "paper" | "constant" | "smoothstep" | "exponential"
/// k_in = 1.0
/// gain = 200.0
/// # k_max = 500.0
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StiffnessConfig {
    /// [`PaperLaw`].
    Paper(PaperLaw),
    /// [`ConstantLaw`].
    Constant(ConstantLaw),
    /// [`SmoothstepLaw`].
    Smoothstep(SmoothstepLaw),
    /// [`ExponentialLaw`].
    Exponential(ExponentialLaw),
}

impl Default for StiffnessConfig {
    /// The paper's law with its defaults.
    fn default() -> Self {
        Self::Paper(PaperLaw::default())
    }
}

impl StiffnessConfig {
    /// Validates with key paths rooted at `path` (e.g. `supervisor.stiffness`).
    pub fn validate_at(&self, path: &str) -> Result<(), ConfigError> {
        let key = |name: &str| format!("{path}.{name}");
        let cap = |k_max: Option<f64>, k_in: f64| -> Result<(), ConfigError> {
            if let Some(cap) = k_max {
                check_finite(&key("k_max"), cap)?;
                if cap < k_in {
                    return Err(ConfigError::Invalid {
                        path: key("k_max"),
                        reason: format!("{cap} is below k_in = {k_in}"),
                    });
                }
            }
            Ok(())
        };
        match self {
            Self::Paper(l) => {
                check_non_negative(&key("k_in"), l.k_in)?;
                check_non_negative(&key("gain"), l.gain)?;
                cap(l.k_max, l.k_in)
            }
            Self::Constant(l) => check_non_negative(&key("k"), l.k),
            Self::Smoothstep(l) => {
                check_non_negative(&key("k_in"), l.k_in)?;
                check_non_negative(&key("k_out"), l.k_out)?;
                check_positive(&key("width"), l.width)?;
                if l.k_out < l.k_in {
                    return Err(ConfigError::Invalid {
                        path: key("k_out"),
                        reason: format!(
                            "{} is below k_in = {}: the stiffness must not decrease outside",
                            l.k_out, l.k_in
                        ),
                    });
                }
                Ok(())
            }
            Self::Exponential(l) => {
                check_non_negative(&key("k_in"), l.k_in)?;
                check_non_negative(&key("scale"), l.scale)?;
                check_positive(&key("length"), l.length)?;
                cap(l.k_max, l.k_in)
            }
        }
    }

    /// Validates and builds the law.
    pub fn build_at(&self, path: &str) -> Result<Box<dyn StiffnessLaw + Send + Sync>, ConfigError> {
        self.validate_at(path)?;
        Ok(match *self {
            Self::Paper(l) => Box::new(l),
            Self::Constant(l) => Box::new(l),
            Self::Smoothstep(l) => Box::new(l),
            Self::Exponential(l) => Box::new(l),
        })
    }
}

impl BuiltinKinds for StiffnessConfig {
    const WHAT: &'static str = "stiffness law";
    const KINDS: &'static [&'static str] = &["paper", "constant", "smoothstep", "exponential"];
}

/// `supervisor.stiffness`: a built-in law ([`StiffnessConfig`]) or a
/// user's law registered by name (`Registry::register_stiffness`).
pub type StiffnessChoice = Choice<StiffnessConfig>;

impl StiffnessChoice {
    /// Validates a built-in law; a named law is checked by its builder.
    pub fn validate_at(&self, path: &str) -> Result<(), ConfigError> {
        match self {
            Choice::Builtin(config) => config.validate_at(path),
            Choice::Named { .. } => Ok(()),
        }
    }
}
