//! What can go wrong making a figure: every error names the series, figure
//! or file it is about.

use std::path::PathBuf;

/// An error of `aphri-plot`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// A series' coordinates have different lengths.
    #[error("series `{series}`: {lengths}")]
    LengthMismatch {
        /// The series.
        series: String,
        /// The lengths, named (`x has 3 points, y has 2`).
        lengths: String,
    },
    /// A coordinate is NaN or infinite.
    #[error("series `{series}`: {axis}[{index}] is {value}, not a finite number")]
    NotFinite {
        /// The series.
        series: String,
        /// The coordinate (`x`, `y`, `z`).
        axis: &'static str,
        /// Index of the point.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A series has no points.
    #[error("series `{series}` has no points")]
    Empty {
        /// The series.
        series: String,
    },
    /// A value that a logarithmic axis cannot show.
    #[error("series `{series}`: y[{index}] is {value}, not > 0 as a log-scale axis needs")]
    NotPositive {
        /// The series.
        series: String,
        /// Index of the point.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A figure is incomplete or inconsistent (no title, an axis without a
    /// unit, a panel without series, a phase that ends before it starts...).
    #[error("figure `{figure}`: {what}")]
    Invalid {
        /// The figure's title.
        figure: String,
        /// What is wrong.
        what: String,
    },
    /// plotters could not draw the figure.
    #[error("figure `{figure}`: drawing failed: {reason}")]
    Draw {
        /// The figure's title.
        figure: String,
        /// plotters' message.
        reason: String,
    },
    /// A figure could not be written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        reason: String,
    },
}

impl PlotError {
    pub(crate) fn invalid(figure: &str, what: impl Into<String>) -> Self {
        Self::Invalid {
            figure: figure.to_owned(),
            what: what.into(),
        }
    }
}
