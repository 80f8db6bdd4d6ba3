//! A phased script: named, non-overlapping time windows (navigation,
//! interaction, collision, ...), each with its own input.
//!
//! Phase `i` is active on `[start_i, end_i)`; there its input is evaluated
//! at the local time `t - start_i` (so a pulse train's `start` or a hand's
//! `grab` count from the phase's start). Outside every phase the wrench is
//! zero.

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

use super::{BuildContext, EeState, Human, HumanInput, HumanSettings, nested};
use crate::error::{SimError, non_negative};

/// `kind = "phased"`.
///
/// ```toml
/// kind = "phased"
/// [[phases]]
/// name = "interaction"
/// start = 5.0                 # s
/// end = 15.0                  # s (may be `inf`)
/// input = { kind = "pulse-train", amplitude = 5.0, direction = [1.0, 0.0, 0.0], start = 1.0, width = 1.0, gap = 1.0, count = 3 }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhasedSettings {
    /// The phases in time order; at least one.
    pub phases: Vec<PhaseSettings>,
}

/// One phase of a [`PhasedSettings`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSettings {
    /// A name for plots and logs; not empty, unique in the script.
    pub name: String,
    /// Start, s (finite, >= 0, at or after the previous phase's end).
    pub start: f64,
    /// End, s (> start; `inf` for a phase that lasts to the end of the run).
    pub end: f64,
    /// The input during the phase, on the phase's local clock.
    pub input: HumanSettings,
}

impl PhasedSettings {
    /// Checks order, overlap, names and every phase's input (keys like
    /// `phases[1].input.amplitude`).
    pub fn validate(&self) -> Result<(), SimError> {
        if self.phases.is_empty() {
            return Err(SimError::invalid("phases", "needs at least one phase"));
        }
        let mut previous_end = 0.0;
        for (i, phase) in self.phases.iter().enumerate() {
            let key = format!("phases[{i}]");
            if phase.name.trim().is_empty() {
                return Err(SimError::invalid(
                    format!("{key}.name"),
                    "must not be empty",
                ));
            }
            if let Some(j) = self.phases[..i].iter().position(|p| p.name == phase.name) {
                return Err(SimError::invalid(
                    format!("{key}.name"),
                    format!("`{}` is already the name of phases[{j}]", phase.name),
                ));
            }
            non_negative(&format!("{key}.start"), phase.start)?;
            if i > 0 && phase.start < previous_end {
                return Err(SimError::invalid(
                    format!("{key}.start"),
                    format!(
                        "phases must be in time order without overlap: starts at {} before the previous phase ends at {previous_end}",
                        phase.start
                    ),
                ));
            }
            if phase.end.is_nan() || phase.end <= phase.start {
                return Err(SimError::invalid(
                    format!("{key}.end"),
                    format!(
                        "must be greater than start = {}, got {}",
                        phase.start, phase.end
                    ),
                ));
            }
            previous_end = phase.end;
            phase
                .input
                .validate()
                .map_err(|e| nested(e, &format!("{key}.input")))?;
        }
        Ok(())
    }
}

/// A phase's name and time window, s.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseSpan {
    /// The phase's name.
    pub name: String,
    /// Start, s.
    pub start: f64,
    /// End, s (may be infinite).
    pub end: f64,
}

/// A built phased script.
#[derive(Debug, Clone, PartialEq)]
pub struct Phased {
    spans: Vec<PhaseSpan>,
    inputs: Vec<Human>,
}

impl Phased {
    /// Validates the settings and builds every phase's input.
    pub fn new(settings: &PhasedSettings, ctx: &BuildContext) -> Result<Self, SimError> {
        settings.validate()?;
        let mut spans = Vec::with_capacity(settings.phases.len());
        let mut inputs = Vec::with_capacity(settings.phases.len());
        for (i, phase) in settings.phases.iter().enumerate() {
            spans.push(PhaseSpan {
                name: phase.name.clone(),
                start: phase.start,
                end: phase.end,
            });
            inputs.push(
                phase
                    .input
                    .build(ctx)
                    .map_err(|e| nested(e, &format!("phases[{i}].input")))?,
            );
        }
        Ok(Self { spans, inputs })
    }

    /// The phases, in time order.
    pub fn phases(&self) -> &[PhaseSpan] {
        &self.spans
    }

    /// The index of the phase active at `t`, if any.
    pub fn active(&self, t: f64) -> Option<usize> {
        let i = self
            .spans
            .partition_point(|p| p.start <= t)
            .checked_sub(1)?;
        (t < self.spans[i].end).then_some(i)
    }
}

impl HumanInput for Phased {
    fn wrench(&mut self, t: f64, ee: &EeState) -> Vector6<f64> {
        if t.is_nan() {
            return Vector6::repeat(f64::NAN);
        }
        match self.active(t) {
            Some(i) => self.inputs[i].wrench(t - self.spans[i].start, ee),
            None => Vector6::zeros(),
        }
    }

    fn reads_ee_state(&self) -> bool {
        self.inputs.iter().any(|i| i.reads_ee_state())
    }
}
