//! The distribution of samples (solve times, errors): one step outline per
//! named sample set over shared bins, linear or logarithmic in the value,
//! the height the fraction of the set's samples in each bin (so sets of
//! different sizes compare), with dashed markers at given values.

use plotters::chart::ChartBuilder;
use plotters::prelude::{DashedLineSeries, IntoLogRange, LineSeries};
use plotters::style::{IntoFont, TRANSPARENT};

use crate::axis::Axis;
use crate::error::PlotError;
use crate::figure::{Figure, GRID, check_title, padded, render, tick_label};
use crate::legend::{self, Entry, limit_style, series_style};
use crate::style::{self, FONT, LABEL_SIZE, LIMIT_DASH, TITLE_SIZE};
use crate::svg::Class;
use crate::time_series::Limit;

/// A named set of samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// The legend name (it also picks the colour, [`style`]).
    pub name: String,
    /// The values; at least one, all finite (and positive on a log axis).
    pub values: Vec<f64>,
}

impl Samples {
    /// A set named `name`.
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            values,
        }
    }
}

/// A histogram of one or several sample sets.
///
/// ```
/// use aphri_plot::{Axis, Figure, Histogram, Samples};
///
/// let fast: Vec<f64> = (1..=200).map(|i| 2.0 + (i % 7) as f64 * 0.1).collect();
/// let slow: Vec<f64> = (1..=50).map(|i| 20.0 + (i % 5) as f64).collect();
/// let svg = Histogram::new("Solve times", Axis::new("solve time", "us"))
///     .samples(Samples::new("active-set", fast))
///     .samples(Samples::new("clarabel", slow))
///     .log_x()
///     .to_svg()?;
/// assert!(svg.contains("data-name=\"clarabel\""));
/// # Ok::<(), aphri_plot::PlotError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// The title.
    pub title: String,
    /// The value axis (the abscissa).
    pub x: Axis,
    /// The sample sets.
    pub sets: Vec<Samples>,
    /// Dashed vertical markers (a deadline, a budget).
    pub markers: Vec<Limit>,
    /// Number of bins over the shared range. Default 40.
    pub bins: usize,
    /// Bins of equal width in `log10` of the value. Default `false`.
    pub log_x: bool,
    /// Width, px. Default 1000.
    pub width: u32,
    /// Height, px. Default 420.
    pub height: u32,
}

impl Histogram {
    /// A histogram titled `title` of values on axis `x`, without sets yet.
    pub fn new(title: impl Into<String>, x: Axis) -> Self {
        Self {
            title: title.into(),
            x,
            sets: Vec::new(),
            markers: Vec::new(),
            bins: 40,
            log_x: false,
            width: 1000,
            height: 420,
        }
    }

    /// Adds a sample set.
    pub fn samples(mut self, set: Samples) -> Self {
        self.sets.push(set);
        self
    }

    /// Adds a dashed vertical marker at `value`.
    pub fn marker(mut self, label: impl Into<String>, value: f64) -> Self {
        self.markers.push(Limit::new(label, value));
        self
    }

    /// Logarithmic bins and axis.
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }

    /// Checks everything [`Figure::to_svg`] needs; the first problem found
    /// is the error.
    pub fn check(&self) -> Result<(), PlotError> {
        check_title(&self.title)?;
        let t = &self.title;
        self.x.check(t, "x")?;
        if self.sets.is_empty() {
            return Err(PlotError::invalid(t, "the histogram has no sample set"));
        }
        if self.bins == 0 {
            return Err(PlotError::invalid(t, "the histogram has no bins"));
        }
        for s in &self.sets {
            if s.values.is_empty() {
                return Err(PlotError::Empty {
                    series: s.name.clone(),
                });
            }
            for (index, &value) in s.values.iter().enumerate() {
                if !value.is_finite() {
                    return Err(PlotError::NotFinite {
                        series: s.name.clone(),
                        axis: "x",
                        index,
                        value,
                    });
                }
                if self.log_x && value <= 0.0 {
                    return Err(PlotError::invalid(
                        t,
                        format!(
                            "set `{}`: value[{index}] is {value}, not > 0 as a log-scale axis needs",
                            s.name
                        ),
                    ));
                }
            }
        }
        for m in &self.markers {
            if !m.value.is_finite() || (self.log_x && m.value <= 0.0) {
                return Err(PlotError::invalid(
                    t,
                    format!("marker `{}` is at {}", m.label, m.value),
                ));
            }
        }
        Ok(())
    }

    /// The bin edges (`bins + 1`, increasing) over every value and marker.
    pub fn edges(&self) -> Vec<f64> {
        let warp = |v: f64| if self.log_x { v.log10() } else { v };
        let unwarp = |v: f64| if self.log_x { 10f64.powf(v) } else { v };
        let (lo, hi) = self
            .sets
            .iter()
            .flat_map(|s| s.values.iter().copied())
            .chain(self.markers.iter().map(|m| m.value))
            .map(warp)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let (lo, hi) = padded(lo, hi, 0.02);
        let step = (hi - lo) / self.bins as f64;
        (0..=self.bins)
            .map(|k| unwarp(lo + step * k as f64))
            .collect()
    }

    /// The fraction of `set`'s values in each bin of `edges` (a value on
    /// an inner edge goes to the bin above it).
    pub fn fractions(edges: &[f64], set: &Samples) -> Vec<f64> {
        let bins = edges.len().saturating_sub(1);
        let mut counts = vec![0usize; bins];
        for &v in &set.values {
            let k = edges.partition_point(|e| *e <= v);
            let k = k.saturating_sub(1).min(bins.saturating_sub(1));
            if let Some(c) = counts.get_mut(k) {
                *c += 1;
            }
        }
        let n = set.values.len().max(1) as f64;
        counts.into_iter().map(|c| c as f64 / n).collect()
    }
}

impl Figure for Histogram {
    fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        let names: Vec<&str> = self.sets.iter().map(|s| s.name.as_str()).collect();
        let colours = style::assign(&names);
        let edges = self.edges();
        let outlines: Vec<Vec<(f64, f64)>> = self
            .sets
            .iter()
            .map(|s| {
                let f = Self::fractions(&edges, s);
                let mut pts = vec![(edges[0], 0.0)];
                for (k, h) in f.iter().enumerate() {
                    pts.push((edges[k], *h));
                    pts.push((edges[k + 1], *h));
                }
                pts.push((edges[edges.len() - 1], 0.0));
                pts
            })
            .collect();
        let top = outlines
            .iter()
            .flatten()
            .map(|p| p.1)
            .fold(0.0_f64, f64::max)
            .max(1e-3)
            * 1.05;
        let (x0, x1) = (edges[0], edges[edges.len() - 1]);
        render(&self.title, (self.width, self.height), |canvas, tagger| {
            canvas.fill(&plotters::style::WHITE)?;
            let body = canvas.titled(&self.title, (FONT, TITLE_SIZE).into_font())?;
            let mut entries: Vec<Entry<'_>> = self
                .sets
                .iter()
                .zip(&colours)
                .map(|(s, &c)| Entry::Series(&s.name, c))
                .collect();
            entries.extend(self.markers.iter().map(|m| Entry::Limit(&m.label)));
            let (chart_area, legend_area) = legend::split(&body, legend::width(&entries));
            let mut builder = ChartBuilder::on(&chart_area);
            builder
                .margin(8)
                .x_label_area_size(45)
                .y_label_area_size(105);
            let font = (FONT, LABEL_SIZE).into_font();
            let x_label = self.x.label();
            let y_label = Axis::new("fraction of samples", "1").label();
            let y_format = |v: &f64| tick_label(*v, top);
            macro_rules! draw {
                ($chart:expr, $x_format:expr) => {{
                    let mut chart = $chart;
                    chart
                        .configure_mesh()
                        .x_desc(x_label.as_str())
                        .y_desc(y_label.as_str())
                        .label_style(font.clone())
                        .x_label_formatter(&$x_format)
                        .y_label_formatter(&y_format)
                        .bold_line_style(GRID)
                        .light_line_style(TRANSPARENT)
                        .draw()?;
                    for m in &self.markers {
                        tagger.set(Class::Limit, &m.label);
                        chart.draw_series(DashedLineSeries::new(
                            [(m.value, 0.0), (m.value, top)],
                            LIMIT_DASH.0 as i32,
                            LIMIT_DASH.1 as i32,
                            limit_style(),
                        ))?;
                    }
                    for ((set, pts), &c) in self.sets.iter().zip(&outlines).zip(&colours) {
                        tagger.set(Class::Series, &set.name);
                        chart.draw_series(LineSeries::new(pts.iter().copied(), series_style(c)))?;
                    }
                    tagger.clear();
                }};
            }
            if self.log_x {
                let x_format = |v: &f64| format!("{v:.2e}");
                draw!(
                    builder.build_cartesian_2d((x0..x1).log_scale(), 0.0..top)?,
                    x_format
                );
            } else {
                let x_format = |v: &f64| tick_label(*v, x1 - x0);
                draw!(builder.build_cartesian_2d(x0..x1, 0.0..top)?, x_format);
            }
            legend::draw(&legend_area, tagger, &entries)
        })
    }
}
