//! Human input: the wrench a person applies at the end effector.
//!
//! [`HumanInput`] is the trait; [`HumanSettings`] the scenario section that
//! builds one of the built-in models ([`Human`]).

use nalgebra::{Matrix3, Vector3, Vector6};

/// The end effector's state, world frame, as the human model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EeState {
    /// Position, m.
    pub position: Vector3<f64>,
    /// Orientation, EE to world.
    pub rotation: Matrix3<f64>,
    /// Linear velocity, m/s.
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
}

/// A model of the person: the wrench `(force, torque)` applied at the EE,
/// world frame, at time `t` (s from the start of the run). Implementations
/// must not allocate in [`HumanInput::wrench`].
pub trait HumanInput {
    /// The wrench at time `t` with the EE in state `ee`.
    fn wrench(&mut self, t: f64, ee: &EeState) -> Vector6<f64>;

    /// Whether [`HumanInput::wrench`] reads `ee`. A model that depends on
    /// time alone returns `false`, and the simulator then skips the EE's
    /// kinematics between control steps (it passes the last state it has).
    /// Default `true`.
    fn reads_ee_state(&self) -> bool {
        true
    }
}

pub mod hand;
pub mod phased;
pub mod pulse_train;
pub mod replay;
pub mod sum;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::SimError;

pub use hand::{Hand, HandSettings};
pub use phased::{PhaseSettings, PhaseSpan, Phased, PhasedSettings};
pub use pulse_train::{PulseTrain, PulseTrainSettings};
pub use replay::{Replay, ReplaySettings};
pub use sum::{Sum, SumSettings};

/// The `[human]` section: one of the built-in models, chosen by `kind`.
///
/// ```toml
/// kind = "pulse-train"   # none | pulse-train | phased | hand | replay | sum
/// amplitude = 10.0
/// direction = [1.0, 0.0, 0.0]
/// start = 2.0
/// width = 1.0
/// gap = 4.0
/// count = 5
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum HumanSettings {
    /// Nobody touches the robot: a zero wrench (the default).
    None(NoneSettings),
    /// Force pulses along a fixed direction ([`PulseTrain`]).
    PulseTrain(PulseTrainSettings),
    /// Named phases, each with its own input ([`Phased`]).
    Phased(PhasedSettings),
    /// A spring-damper toward a moving hand ([`Hand`]).
    Hand(HandSettings),
    /// A recorded wrench from a CSV file ([`Replay`]).
    Replay(ReplaySettings),
    /// The sum of several inputs ([`Sum`]).
    Sum(SumSettings),
}

/// The settings of `kind = "none"`: there are none (any other key is an error).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoneSettings {}

impl Default for HumanSettings {
    fn default() -> Self {
        HumanSettings::None(NoneSettings {})
    }
}

/// What building a human model may need from the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildContext<'a> {
    /// The scenario file's directory: relative paths resolve against it.
    pub base_dir: &'a Path,
    /// The EE position at the start of the run, m (world).
    pub ee_start: Vector3<f64>,
}

impl HumanSettings {
    /// Checks every value that can be checked without reading files. Keys
    /// are relative to the section (`phases[1].input.amplitude`).
    pub fn validate(&self) -> Result<(), SimError> {
        match self {
            HumanSettings::None(_) => Ok(()),
            HumanSettings::PulseTrain(s) => s.validate(),
            HumanSettings::Phased(s) => s.validate(),
            HumanSettings::Hand(s) => s.validate(),
            HumanSettings::Replay(s) => s.validate(),
            HumanSettings::Sum(s) => s.validate(),
        }
    }

    /// Every file path of the settings (a replay's `file`, also inside a
    /// phased script or a sum), with its key path below the section
    /// (`phases[1].input.file`), in document order: for resolving relative
    /// paths and naming a missing file by its key.
    pub fn paths_mut(&mut self) -> Vec<(String, &mut std::path::PathBuf)> {
        match self {
            HumanSettings::Replay(s) => vec![("file".into(), &mut s.file)],
            HumanSettings::Phased(s) => s
                .phases
                .iter_mut()
                .enumerate()
                .flat_map(|(i, p)| {
                    p.input
                        .paths_mut()
                        .into_iter()
                        .map(move |(k, f)| (format!("phases[{i}].input.{k}"), f))
                })
                .collect(),
            HumanSettings::Sum(s) => s
                .terms
                .iter_mut()
                .enumerate()
                .flat_map(|(i, t)| {
                    t.paths_mut()
                        .into_iter()
                        .map(move |(k, f)| (format!("terms[{i}].{k}"), f))
                })
                .collect(),
            HumanSettings::None(_) | HumanSettings::PulseTrain(_) | HumanSettings::Hand(_) => {
                Vec::new()
            }
        }
    }

    /// Validates and builds the model (reading a replay's file).
    pub fn build(&self, ctx: &BuildContext) -> Result<Human, SimError> {
        Ok(match self {
            HumanSettings::None(_) => Human::None,
            HumanSettings::PulseTrain(s) => Human::PulseTrain(PulseTrain::new(s)?),
            HumanSettings::Phased(s) => Human::Phased(Phased::new(s, ctx)?),
            HumanSettings::Hand(s) => Human::Hand(Hand::new(s, ctx)?),
            HumanSettings::Replay(s) => Human::Replay(Replay::new(s, ctx)?),
            HumanSettings::Sum(s) => Human::Sum(Sum::new(s, ctx)?),
        })
    }
}

/// The built-in human models, dispatched statically.
#[derive(Debug, Clone, PartialEq)]
pub enum Human {
    /// A zero wrench.
    None,
    /// See [`PulseTrain`].
    PulseTrain(PulseTrain),
    /// See [`Phased`].
    Phased(Phased),
    /// See [`Hand`].
    Hand(Hand),
    /// See [`Replay`].
    Replay(Replay),
    /// See [`Sum`].
    Sum(Sum),
}

impl Human {
    /// The named phases of a phased script (for shading plots); empty for
    /// every other model.
    pub fn phases(&self) -> &[PhaseSpan] {
        match self {
            Human::Phased(p) => p.phases(),
            _ => &[],
        }
    }
}

impl HumanInput for Human {
    fn wrench(&mut self, t: f64, ee: &EeState) -> Vector6<f64> {
        match self {
            Human::None => Vector6::zeros(),
            Human::PulseTrain(h) => h.wrench(t, ee),
            Human::Phased(h) => h.wrench(t, ee),
            Human::Hand(h) => h.wrench(t, ee),
            Human::Replay(h) => h.wrench(t, ee),
            Human::Sum(h) => h.wrench(t, ee),
        }
    }

    fn reads_ee_state(&self) -> bool {
        match self {
            Human::None | Human::PulseTrain(_) | Human::Replay(_) => false,
            Human::Phased(h) => h.reads_ee_state(),
            Human::Hand(_) => true,
            Human::Sum(h) => h.reads_ee_state(),
        }
    }
}

/// Prefixes the key path of a [`SimError::Scenario`] with `prefix` (a
/// nested setting's place in its parent), keeping its file; other errors
/// pass unchanged.
pub(crate) fn nested(error: SimError, prefix: &str) -> SimError {
    match error {
        SimError::Scenario {
            file,
            line,
            key,
            reason,
        } => SimError::Scenario {
            file,
            line,
            key: if key.is_empty() {
                prefix.into()
            } else {
                format!("{prefix}.{key}")
            },
            reason,
        },
        other => other,
    }
}

/// Checks that the single number `value` (at `key`) is finite.
pub(crate) fn finite_number(key: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SimError::invalid(
            key,
            format!("must be finite, got {value}"),
        ))
    }
}
