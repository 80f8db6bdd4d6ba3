//! Serde forms of the built-in formulations and of the tilt guard, with
//! their documented defaults.

use serde::{Deserialize, Serialize};

pub use super::joint_limits::JointLimitSettings;

/// The tilt guard: once roll or pitch passes `threshold`, a row on the
/// predicted Euler acceleration forces the angle back, `sign(x) xdd <=
/// -kp (|x| - threshold) - kd sign(x) xd` for `x` = roll, pitch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TiltGuardSettings {
    /// Off by default.
    pub enabled: bool,
    /// Tilt above which the guard acts, rad. Default 0.35.
    pub threshold: f64,
    /// Stiffness of the return, 1/s^2. Default 20.
    pub kp: f64,
    /// Damping of the return, 1/s. Default 6.
    pub kd: f64,
}

impl Default for TiltGuardSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            threshold: 0.35,
            kp: 20.0,
            kd: 6.0,
        }
    }
}

/// Serde form of the built-in formulations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FormulationConfig {
    /// `min |qdd - a_q|^2` (eq. 9 as printed).
    JointSpace {
        /// Tilt guard.
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// Acceleration-level joint-limit rows.
        #[serde(default)]
        joint_limits: JointLimitSettings,
        /// `lambda` of `lambda/2 |u - u_prev|^2`; needed when `n_u > nv`. Default 0.
        #[serde(default)]
        regularization: f64,
    },
    /// `min |W_q (qdd - a_q)|^2` with a diagonal `W_q`.
    WeightedJointSpace {
        /// Diagonal of `W_q` on (base translation, base rotation, joints).
        weights: WeightRows,
        /// Tilt guard.
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// Acceleration-level joint-limit rows.
        #[serde(default)]
        joint_limits: JointLimitSettings,
        /// See `joint-space`.
        #[serde(default)]
        regularization: f64,
    },
    /// `min |J qdd + Jdot nu - a_e|^2 + mu |qdd - a_q|^2`.
    TaskSpace {
        /// `mu`, positive. Default 1e-3.
        #[serde(default = "default_mu")]
        mu: f64,
        /// Tilt guard.
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// Acceleration-level joint-limit rows.
        #[serde(default)]
        joint_limits: JointLimitSettings,
        /// See `joint-space`.
        #[serde(default)]
        regularization: f64,
    },
    /// Stage 1: `min |S (qdd - a_q)_base|^2 + mu_1 |qdd - a_q|^2`; stage 2: the
    /// task-space problem subject to `|(B u)_i - (B u_1)_i| <= hold_tolerance`
    /// for every base row `i` of positive weight in `S`.
    Prioritized {
        /// Weights of the six base rows (linear, angular) in stage 1. Default: angular only.
        #[serde(default = "default_stage1")]
        stage1_weights: [f64; 6],
        /// `mu_1`. Default 1e-3.
        #[serde(default = "default_mu")]
        mu1: f64,
        /// `mu` of the second (task-space) stage. Default 1e-3.
        #[serde(default = "default_mu")]
        mu2: f64,
        /// Half-width of the band that holds stage 1's base accelerations. Default 1e-6.
        #[serde(default = "default_hold")]
        hold_tolerance: f64,
        /// Tilt guard (both stages).
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// Acceleration-level joint-limit rows.
        #[serde(default)]
        joint_limits: JointLimitSettings,
        /// See `joint-space`.
        #[serde(default)]
        regularization: f64,
    },
}

fn default_mu() -> f64 {
    1e-3
}

fn default_stage1() -> [f64; 6] {
    [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
}

fn default_hold() -> f64 {
    1e-6
}

impl FormulationConfig {
    /// The settings every stage of the formulation shares: its tilt guard,
    /// its joint-limit rows and its regularization weight.
    pub fn stage_settings(&self) -> (&TiltGuardSettings, &JointLimitSettings, f64) {
        match self {
            Self::JointSpace {
                tilt_guard,
                joint_limits,
                regularization,
            }
            | Self::WeightedJointSpace {
                tilt_guard,
                joint_limits,
                regularization,
                ..
            }
            | Self::TaskSpace {
                tilt_guard,
                joint_limits,
                regularization,
                ..
            }
            | Self::Prioritized {
                tilt_guard,
                joint_limits,
                regularization,
                ..
            } => (tilt_guard, joint_limits, *regularization),
        }
    }

    /// One of each built-in with its documented defaults (weighted
    /// joint-space: base rotation weighted 10, the rest 1) and the given tilt
    /// guard: the set an experiment sweeps to compare formulations.
    pub fn builtins(tilt_guard: &TiltGuardSettings) -> [Self; 4] {
        [
            Self::JointSpace {
                tilt_guard: tilt_guard.clone(),
                joint_limits: JointLimitSettings::default(),
                regularization: 0.0,
            },
            Self::WeightedJointSpace {
                weights: WeightRows {
                    base_translation: 1.0,
                    base_rotation: 10.0,
                    arm: 1.0,
                },
                tilt_guard: tilt_guard.clone(),
                joint_limits: JointLimitSettings::default(),
                regularization: 0.0,
            },
            Self::TaskSpace {
                mu: default_mu(),
                tilt_guard: tilt_guard.clone(),
                joint_limits: JointLimitSettings::default(),
                regularization: 0.0,
            },
            Self::Prioritized {
                stage1_weights: default_stage1(),
                mu1: default_mu(),
                mu2: default_mu(),
                hold_tolerance: default_hold(),
                tilt_guard: tilt_guard.clone(),
                joint_limits: JointLimitSettings::default(),
                regularization: 0.0,
            },
        ]
    }
}

impl Default for FormulationConfig {
    fn default() -> Self {
        Self::JointSpace {
            tilt_guard: TiltGuardSettings::default(),
            joint_limits: JointLimitSettings::default(),
            regularization: 0.0,
        }
    }
}

/// Weights of `W_q` by block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightRows {
    /// Base translation rows.
    pub base_translation: f64,
    /// Base rotation rows.
    pub base_rotation: f64,
    /// Joint rows.
    pub arm: f64,
}
