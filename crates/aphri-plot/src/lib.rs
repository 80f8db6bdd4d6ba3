//! aphri-plot: the figures of aphri's experiments and of `aphri simulate`,
//! as SVG through plotters, so that no experiment copies figure code.
//!
//! - [`TimeSeries`]: signals against time in stacked [`Panel`]s sharing the
//!   time axis, with dashed [`Limit`] lines, shaded [`Phase`]s and an
//!   optional log-scale ordinate;
//! - [`PathView`]: the top (x-y) and side (x-z) views of EE paths with the
//!   interaction [`Region`] drawn.
//! - [`Polar`]: a quantity against a direction, on a circle or a sector;
//! - [`HeatMap`]: a value per (row, column) of two categories, coloured.
//! - [`Histogram`]: the distribution of named [`Samples`] sets over shared
//!   (optionally logarithmic) bins, as fractions, with dashed markers.
//!
//! Every figure has a title, axes labelled with their units ([`Axis`]) and a
//! legend; a series' colour depends on its name only ([`style`]); a series
//! with a NaN, an infinity or unequal lengths is an error naming it
//! ([`PlotError`]). A figure renders to a `String` or a file ([`Figure`]).
//! The drawn elements carry a `class` ([`Class`]) and the series' name as
//! `data-name`.

mod axis;
mod box_plot;
pub mod downsample;
mod error;
mod figure;
mod heat_map;
mod histogram;
mod legend;
mod path_view;
mod polar;
mod series;
pub mod style;
mod svg;
mod time_series;

pub use axis::Axis;
pub use box_plot::{BoxGroup, BoxPlot, Quartiles, quantile};
pub use error::PlotError;
pub use figure::Figure;
pub use heat_map::HeatMap;
pub use histogram::{Histogram, Samples};
pub use path_view::{EePath, PathView, Region};
pub use polar::Polar;
pub use series::Series;
pub use style::Colour;
pub use svg::Class;
pub use time_series::{Limit, MIN_SPAN, Panel, Phase, TimeSeries, log_ticks};
