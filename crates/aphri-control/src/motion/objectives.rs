//! Null-space objectives of eqs. (15)-(16) and the null-space acceleration
//! `a_z = s grad H - K_n nu`, with `grad H = -sum_i grad (k_i H_i)`.
//!
//! Gradients are taken in velocity coordinates: `grad H` is the vector with
//! `dH/dt = grad H . nu` for the velocity `nu = (v_b, omega_b, dq_A)`, so that
//! `a_z` is an acceleration of the same coordinates as `nu`. The scale `s`
//! defaults to the paper's `1 / (2 + n_a)`.

use aphri_model::{Dims, Limits};
use nalgebra::{DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::choice::{BuiltinKinds, Choice};
use crate::config_error::{
    ConfigError, check_each, check_finite, check_non_negative, check_positive,
};
pub use crate::motion::objective::{Objective, ObjectiveContext};
pub use crate::motion::thrust_vectoring::{ThrustVectoring, ThrustVectoringSettings};
pub use crate::so3::{roll_pitch, roll_pitch_rate_rows};

/// `H_r(x) = 1/2 ((x - xbar) / (x_u - x_l))^2` of eq. (15) and its derivative.
pub fn mid_range(x: f64, lower: f64, upper: f64) -> (f64, f64) {
    let span = upper - lower;
    let offset = x - 0.5 * (upper + lower);
    (
        0.5 * (offset / span) * (offset / span),
        offset / (span * span),
    )
}

/// Scalar or per-joint gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Gains {
    /// The same gain for every joint.
    Scalar(f64),
    /// One gain per joint, in model order.
    PerJoint(Vec<f64>),
}

impl Gains {
    pub(crate) fn expand(&self, path: &str, n: usize) -> Result<DVector<f64>, ConfigError> {
        let values = match self {
            Self::Scalar(k) => vec![*k; n],
            Self::PerJoint(v) if v.len() == n => v.clone(),
            Self::PerJoint(v) => {
                return Err(ConfigError::Length {
                    path: path.to_owned(),
                    expected: n,
                    got: v.len(),
                });
            }
        };
        check_each(path, &values, check_non_negative)?;
        Ok(DVector::from_vec(values))
    }
}

/// Serde form of the built-in objectives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ObjectiveConfig {
    /// Every joint near the middle of its range (eq. 15 on `q_A,i`), gains `k_i`.
    JointMidRange {
        /// `k_i`, scalar or per joint.
        gain: Gains,
    },
    /// Roll and pitch of the base near the middle of `range` (eq. 15 on the
    /// ZYX Euler angles `phi`, `theta` of `R_b`), gains `k_1`, `k_2`.
    BaseTilt {
        /// `k_1`.
        gain_roll: f64,
        /// `k_2`.
        gain_pitch: f64,
        /// Operating range `[x_l, x_u]` of both angles, rad.
        range: [f64; 2],
    },
    /// Tilts the base against the push so that the rotors can oppose it
    /// (see [`ThrustVectoring`]); holds the yaw.
    ThrustVectoring {
        /// `k` on roll and pitch. Default 300 (a base pitch bandwidth near
        /// 8 rad/s with the default null-space scale).
        #[serde(default = "tv_gain")]
        gain: f64,
        /// `k_psi` on yaw. Default 20.
        #[serde(default = "tv_yaw_gain")]
        yaw_gain: f64,
        /// Largest target tilt, rad. Default 0.35 (20 deg).
        #[serde(default = "tv_tilt")]
        max_tilt: f64,
        /// Largest rate of the target, rad/s. Default 2.
        #[serde(default = "tv_rate")]
        max_rate: f64,
        /// Candidate tilts searched. Default 15.
        #[serde(default = "tv_candidates")]
        candidates: usize,
        /// Margin to the thrust bounds that is enough, N: the least tilt
        /// with it is the target. Default 0.25.
        #[serde(default = "tv_margin")]
        min_margin: f64,
    },
    /// Keeps the EE outside spheres around the rotors (the worked example of
    /// the book): `H = k/2 sum_i max(0, radius - |r_E - c_i|)^2`, with `r_E`
    /// and the centres `c_i` in the base frame.
    RotorClearance {
        /// `k`.
        gain: f64,
        /// Sphere centres in the base frame, m.
        centres: Vec<[f64; 3]>,
        /// Clearance radius, m.
        radius: f64,
    },
}

impl BuiltinKinds for ObjectiveConfig {
    const WHAT: &'static str = "objective";
    const KINDS: &'static [&'static str] = &[
        "joint-mid-range",
        "base-tilt",
        "thrust-vectoring",
        "rotor-clearance",
    ];
}

/// An entry of `[[null_space.objectives]]`: a built-in
/// ([`ObjectiveConfig`]) or a user's objective registered by name
/// (`Registry::register_objective`).
pub type ObjectiveChoice = Choice<ObjectiveConfig>;

/// Joint mid-range objective, eq. (15) on each joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMidRange {
    gains: DVector<f64>,
}

impl JointMidRange {
    /// Gains `k_i` per joint; the ranges come from the model's limits, which must be finite.
    pub fn new(gains: DVector<f64>, limits: &Limits, path: &str) -> Result<Self, ConfigError> {
        for (i, (l, u)) in limits
            .joint_lower
            .iter()
            .zip(limits.joint_upper.iter())
            .enumerate()
        {
            if !(l.is_finite() && u.is_finite() && u > l) {
                return Err(ConfigError::Invalid {
                    path: path.to_owned(),
                    reason: format!("joint {i} has no finite range ({l}, {u})"),
                });
            }
        }
        Ok(Self { gains })
    }
}

impl Objective for JointMidRange {
    fn name(&self) -> &str {
        "joint-mid-range"
    }

    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        (0..self.gains.len())
            .map(|i| {
                let (h, _) = mid_range(
                    ctx.q.q_a[i],
                    ctx.limits.joint_lower[i],
                    ctx.limits.joint_upper[i],
                );
                self.gains[i] * h
            })
            .sum()
    }

    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64 {
        let mut value = 0.0;
        for i in 0..self.gains.len() {
            let (h, dh) = mid_range(
                ctx.q.q_a[i],
                ctx.limits.joint_lower[i],
                ctx.limits.joint_upper[i],
            );
            grad[6 + i] += scale * self.gains[i] * dh;
            value += self.gains[i] * h;
        }
        value
    }
}

/// Base tilt objective: eq. (15) on roll and pitch.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseTilt {
    gain_roll: f64,
    gain_pitch: f64,
    lower: f64,
    upper: f64,
}

impl BaseTilt {
    /// Gains `k_1`, `k_2` and the range `[x_l, x_u]` of both angles.
    pub fn new(gain_roll: f64, gain_pitch: f64, range: [f64; 2]) -> Self {
        Self {
            gain_roll,
            gain_pitch,
            lower: range[0],
            upper: range[1],
        }
    }
}

impl Objective for BaseTilt {
    fn name(&self) -> &str {
        "base-tilt"
    }

    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        let (roll, pitch) = roll_pitch(ctx.q.quat_b.to_rotation_matrix().matrix());
        self.gain_roll * mid_range(roll, self.lower, self.upper).0
            + self.gain_pitch * mid_range(pitch, self.lower, self.upper).0
    }

    /// `dH/dt = dH/dphi phi_dot + dH/dtheta theta_dot`, and the Euler rates are
    /// linear in `omega_b` ([`roll_pitch_rate_rows`]), so the gradient in the
    /// body angular-velocity coordinates is `dH/dphi a + dH/dtheta b`.
    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64 {
        let (roll, pitch) = roll_pitch(ctx.q.quat_b.to_rotation_matrix().matrix());
        let (a, b) = roll_pitch_rate_rows(roll, pitch);
        let (hr, dr) = mid_range(roll, self.lower, self.upper);
        let (hp, dp) = mid_range(pitch, self.lower, self.upper);
        let g = (a * (self.gain_roll * dr) + b * (self.gain_pitch * dp)) * scale;
        for k in 0..3 {
            grad[3 + k] += g[k];
        }
        self.gain_roll * hr + self.gain_pitch * hp
    }
}

/// Rotor clearance objective (the book's worked example).
#[derive(Debug, Clone, PartialEq)]
pub struct RotorClearance {
    gain: f64,
    centres: Vec<Vector3<f64>>,
    radius: f64,
}

impl RotorClearance {
    /// Gain `k`, sphere centres in the base frame, clearance radius.
    pub fn new(gain: f64, centres: Vec<Vector3<f64>>, radius: f64) -> Self {
        Self {
            gain,
            centres,
            radius,
        }
    }

    /// EE position in the base frame, `r_E = R_b' (p_E - p_b)`.
    fn ee_in_base(ctx: &ObjectiveContext<'_>) -> (Matrix3<f64>, Vector3<f64>) {
        let r = *ctx.q.quat_b.to_rotation_matrix().matrix();
        let rel = r.transpose() * (ctx.terms.ee_position - ctx.q.p_b);
        (r, rel)
    }
}

impl Objective for RotorClearance {
    fn name(&self) -> &str {
        "rotor-clearance"
    }

    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        let (_, rel) = Self::ee_in_base(ctx);
        self.centres
            .iter()
            .map(|c| {
                let gap = (self.radius - (rel - c).norm()).max(0.0);
                0.5 * self.gain * gap * gap
            })
            .sum()
    }

    /// With `g = dH/dr_E`, `dr_E/dt = R_b' (J_v nu - v_b) + [r_E]x omega_b`, so
    /// `grad H = J_v' R_b g - (R_b g, 0, 0) + (0, g x r_E, 0)`; the base terms
    /// cancel exactly, leaving only joint components.
    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64 {
        let (r, rel) = Self::ee_in_base(ctx);
        let mut g = Vector3::zeros();
        let mut value = 0.0;
        for c in &self.centres {
            let d = rel - c;
            let dist = d.norm();
            let gap = (self.radius - dist).max(0.0);
            value += 0.5 * self.gain * gap * gap;
            if gap > 0.0 && dist > 0.0 {
                g -= d * (self.gain * gap / dist);
            }
        }
        if g == Vector3::zeros() {
            return value;
        }
        let world = r * g;
        let j = &ctx.terms.jacobian;
        for k in 0..grad.len() {
            let col = j.fixed_view::<3, 1>(0, k);
            grad[k] += scale * col.dot(&world);
        }
        let twist = g.cross(&rel);
        for k in 0..3 {
            grad[k] -= scale * world[k];
            grad[3 + k] += scale * twist[k];
        }
        value
    }
}

/// A null-space objective: a built-in (static dispatch) or your own.
// Built once, kept inline: no indirection on the hot path (thrust vectoring
// holds the LU of its allocation).
#[allow(clippy::large_enum_variant)]
pub enum NullSpaceObjective {
    /// Joint mid-range.
    JointMidRange(JointMidRange),
    /// Base roll and pitch.
    BaseTilt(BaseTilt),
    /// Rotor clearance.
    RotorClearance(RotorClearance),
    /// Thrust vectoring.
    ThrustVectoring(ThrustVectoring),
    /// A user's objective.
    Custom(Box<dyn Objective>),
}

impl std::fmt::Debug for NullSpaceObjective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl NullSpaceObjective {
    /// Whether [`Objective::update`] may do something.
    pub(crate) fn may_update(&self) -> bool {
        matches!(self, Self::ThrustVectoring(_) | Self::Custom(_))
    }

    fn inner(&self) -> &dyn Objective {
        match self {
            Self::JointMidRange(o) => o,
            Self::BaseTilt(o) => o,
            Self::RotorClearance(o) => o,
            Self::ThrustVectoring(o) => o,
            Self::Custom(o) => o.as_ref(),
        }
    }

    /// Builds a built-in objective; `path` names it in errors.
    pub fn from_config(
        config: &ObjectiveConfig,
        dims: Dims,
        limits: &Limits,
        path: &str,
    ) -> Result<Self, ConfigError> {
        Ok(match config {
            ObjectiveConfig::JointMidRange { gain } => {
                let gains = gain.expand(&format!("{path}.gain"), dims.n_a)?;
                Self::JointMidRange(JointMidRange::new(gains, limits, path)?)
            }
            ObjectiveConfig::BaseTilt {
                gain_roll,
                gain_pitch,
                range,
            } => {
                check_non_negative(&format!("{path}.gain_roll"), *gain_roll)?;
                check_non_negative(&format!("{path}.gain_pitch"), *gain_pitch)?;
                check_each(&format!("{path}.range"), range, check_finite)?;
                if range[1] <= range[0] {
                    return Err(ConfigError::Invalid {
                        path: format!("{path}.range"),
                        reason: format!("upper {} must exceed lower {}", range[1], range[0]),
                    });
                }
                Self::BaseTilt(BaseTilt::new(*gain_roll, *gain_pitch, *range))
            }
            ObjectiveConfig::ThrustVectoring {
                gain,
                yaw_gain,
                max_tilt,
                max_rate,
                candidates,
                min_margin,
            } => {
                check_non_negative(&format!("{path}.min_margin"), *min_margin)?;
                check_non_negative(&format!("{path}.gain"), *gain)?;
                check_non_negative(&format!("{path}.yaw_gain"), *yaw_gain)?;
                check_positive(&format!("{path}.max_tilt"), *max_tilt)?;
                check_positive(&format!("{path}.max_rate"), *max_rate)?;
                if *max_tilt >= std::f64::consts::FRAC_PI_2 || *candidates < 2 {
                    return Err(ConfigError::Invalid {
                        path: path.to_owned(),
                        reason: format!(
                            "max_tilt must be below pi/2 (got {max_tilt}) and candidates at least 2 (got {candidates})"
                        ),
                    });
                }
                Self::ThrustVectoring(ThrustVectoring::new(
                    ThrustVectoringSettings {
                        gain: *gain,
                        yaw_gain: *yaw_gain,
                        max_tilt: *max_tilt,
                        max_rate: *max_rate,
                        candidates: *candidates,
                        min_margin: *min_margin,
                    },
                    dims,
                ))
            }
            ObjectiveConfig::RotorClearance {
                gain,
                centres,
                radius,
            } => {
                check_non_negative(&format!("{path}.gain"), *gain)?;
                check_positive(&format!("{path}.radius"), *radius)?;
                for (i, c) in centres.iter().enumerate() {
                    check_each(&format!("{path}.centres[{i}]"), c, check_finite)?;
                }
                Self::RotorClearance(RotorClearance::new(
                    *gain,
                    centres.iter().map(|c| Vector3::from(*c)).collect(),
                    *radius,
                ))
            }
        })
    }
}

impl Objective for NullSpaceObjective {
    fn name(&self) -> &str {
        self.inner().name()
    }

    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        match self {
            Self::JointMidRange(o) => o.value(ctx),
            Self::BaseTilt(o) => o.value(ctx),
            Self::RotorClearance(o) => o.value(ctx),
            Self::ThrustVectoring(o) => o.value(ctx),
            Self::Custom(o) => o.value(ctx),
        }
    }

    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64 {
        match self {
            Self::JointMidRange(o) => o.add_gradient(ctx, scale, grad),
            Self::BaseTilt(o) => o.add_gradient(ctx, scale, grad),
            Self::RotorClearance(o) => o.add_gradient(ctx, scale, grad),
            Self::ThrustVectoring(o) => o.add_gradient(ctx, scale, grad),
            Self::Custom(o) => o.add_gradient(ctx, scale, grad),
        }
    }

    fn update(&mut self, ctx: &ObjectiveContext<'_>) {
        match self {
            Self::ThrustVectoring(o) => o.update(ctx),
            Self::Custom(o) => o.update(ctx),
            _ => {}
        }
    }
}

fn tv_gain() -> f64 {
    300.0
}

fn tv_yaw_gain() -> f64 {
    20.0
}

fn tv_tilt() -> f64 {
    0.35
}

fn tv_rate() -> f64 {
    2.0
}

fn tv_candidates() -> usize {
    15
}

fn tv_margin() -> f64 {
    0.25
}
