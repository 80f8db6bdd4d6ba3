//! The sum of several inputs (a hand guiding the robot while a pulse train
//! disturbs it, ...): every term sees the same time and EE state.

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

use super::{BuildContext, EeState, Human, HumanInput, HumanSettings, nested};
use crate::error::SimError;

/// `kind = "sum"`.
///
/// ```toml
/// kind = "sum"
/// [[terms]]
/// kind = "pulse-train"
/// amplitude = 5.0
/// direction = [0.0, 1.0, 0.0]
/// start = 1.0
/// width = 0.5
/// gap = 0.5
/// count = 2
/// [[terms]]
/// kind = "replay"
/// file = "push.csv"
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SumSettings {
    /// The inputs to add; at least one.
    pub terms: Vec<HumanSettings>,
}

impl SumSettings {
    /// Checks every term (keys like `terms[0].amplitude`).
    pub fn validate(&self) -> Result<(), SimError> {
        if self.terms.is_empty() {
            return Err(SimError::invalid("terms", "needs at least one term"));
        }
        for (i, term) in self.terms.iter().enumerate() {
            term.validate()
                .map_err(|e| nested(e, &format!("terms[{i}]")))?;
        }
        Ok(())
    }
}

/// A built sum.
#[derive(Debug, Clone, PartialEq)]
pub struct Sum {
    terms: Vec<Human>,
}

impl Sum {
    /// Validates the settings and builds every term.
    pub fn new(settings: &SumSettings, ctx: &BuildContext) -> Result<Self, SimError> {
        settings.validate()?;
        let terms = settings
            .terms
            .iter()
            .enumerate()
            .map(|(i, term)| {
                term.build(ctx)
                    .map_err(|e| nested(e, &format!("terms[{i}]")))
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { terms })
    }

    /// The built terms.
    pub fn terms(&self) -> &[Human] {
        &self.terms
    }
}

impl HumanInput for Sum {
    fn wrench(&mut self, t: f64, ee: &EeState) -> Vector6<f64> {
        self.terms
            .iter_mut()
            .fold(Vector6::zeros(), |acc, term| acc + term.wrench(t, ee))
    }

    fn reads_ee_state(&self) -> bool {
        self.terms.iter().any(|t| t.reads_ee_state())
    }
}
