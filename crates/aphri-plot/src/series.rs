//! A named signal: points `(x[i], y[i])`, checked before it is drawn.

use crate::error::PlotError;

/// A named series of points `(x[i], y[i])`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry; also picks the colour ([`crate::style::colour`]).
    pub name: String,
    /// Abscissae (time, s, in a [`crate::TimeSeries`]).
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

impl Series {
    /// A series named `name`.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
        }
    }

    /// Checks that the series has points, that `x` and `y` have the same
    /// length and that every value is finite.
    pub fn check(&self) -> Result<(), PlotError> {
        check_coordinates(&self.name, &[("x", &self.x), ("y", &self.y)])
    }
}

/// Checks coordinates of one series: the same non-zero length, finite values.
pub(crate) fn check_coordinates(
    name: &str,
    coords: &[(&'static str, &[f64])],
) -> Result<(), PlotError> {
    let n = coords.first().map_or(0, |(_, c)| c.len());
    if coords.iter().any(|(_, c)| c.len() != n) {
        let lengths = coords
            .iter()
            .map(|(a, c)| format!("{a} has {} points", c.len()))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(PlotError::LengthMismatch {
            series: name.to_owned(),
            lengths,
        });
    }
    if n == 0 {
        return Err(PlotError::Empty {
            series: name.to_owned(),
        });
    }
    for (axis, c) in coords {
        if let Some((index, &value)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(PlotError::NotFinite {
                series: name.to_owned(),
                axis,
                index,
                value,
            });
        }
    }
    Ok(())
}
