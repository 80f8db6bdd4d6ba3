//! An axis label: a quantity and its unit, written `name [unit]`.

use crate::error::PlotError;

/// What an axis shows and in which unit (`1` for a pure number).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Axis {
    /// The quantity (`time`, `thrust`).
    pub name: String,
    /// Its unit (`s`, `N`), never empty.
    pub unit: String,
}

impl Axis {
    /// The axis of `name` in `unit`.
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
        }
    }

    /// Time in seconds, the abscissa of every time series.
    pub fn time() -> Self {
        Self::new("time", "s")
    }

    /// The label drawn: `name [unit]`.
    pub fn label(&self) -> String {
        format!("{} [{}]", self.name, self.unit)
    }

    /// Checks that both the name and the unit are given.
    pub(crate) fn check(&self, figure: &str, which: &str) -> Result<(), PlotError> {
        if self.name.trim().is_empty() {
            return Err(PlotError::invalid(
                figure,
                format!("the {which} axis has no name"),
            ));
        }
        if self.unit.trim().is_empty() {
            return Err(PlotError::invalid(
                figure,
                format!(
                    "the {which} axis `{}` has no unit (use `1` for a pure number)",
                    self.name
                ),
            ));
        }
        Ok(())
    }
}
