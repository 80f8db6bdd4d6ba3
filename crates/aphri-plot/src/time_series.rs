//! Signals against time: one or several stacked panels sharing the time
//! axis, each with its series, dashed limit lines and an optional log-scale
//! ordinate (a tick every decade or every few, over the whole range); named
//! phases shaded behind the series, each its own tint, their names above the
//! top panel's plot. A linear ordinate spans at least the panel's
//! [`Panel::min_span`], so that round-off is not drawn as motion; the
//! targets of a tracked signal ([`style::DASHED`]) are dashed, above the rest;
//! a series of one point is a dot.

use plotters::chart::{ChartBuilder, ChartContext};
use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::drawing::DrawingArea;
use plotters::element::{Circle, EmptyElement, Rectangle, Text};
use plotters::prelude::{BindKeyPoints, DashedLineSeries, IntoLogRange, LineSeries};
use plotters::style::{Color, IntoFont, TRANSPARENT};

use crate::axis::Axis;
use crate::downsample::min_max_indices;
use crate::error::PlotError;
use crate::figure::{DrawError, Figure, GRID, check_title, padded, render, tick_label};
use crate::legend::{self, Entry, limit_style, series_style};
use crate::series::Series;
use crate::style::{self, Colour, FONT, LABEL_SIZE, LIMIT_DASH, PHASE_OPACITY, TITLE_SIZE};
use crate::svg::{Class, TaggedSvg, Tagger};

/// A horizontal dashed line at a bound (a thrust bound, a joint limit).
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// The legend entry (`thrust max`).
    pub label: String,
    /// Where the line is, in the panel's unit.
    pub value: f64,
}

impl Limit {
    /// A limit line at `value` labelled `label`.
    pub fn new(label: impl Into<String>, value: f64) -> Self {
        Self {
            label: label.into(),
            value,
        }
    }
}

/// A named time window, shaded behind the series of every panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// Its name, written in the top panel; also picks its tint.
    pub name: String,
    /// Start, s.
    pub start: f64,
    /// End, s (`f64::INFINITY`: to the end of the figure).
    pub end: f64,
}

impl Phase {
    /// The phase `name` over `[start, end)`.
    pub fn new(name: impl Into<String>, start: f64, end: f64) -> Self {
        Self {
            name: name.into(),
            start,
            end,
        }
    }
}

/// One panel: its ordinate, series and limit lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The ordinate: what it shows, in which unit.
    pub y: Axis,
    /// The signals; at least one.
    pub series: Vec<Series>,
    /// Dashed horizontal lines, in the legend by their labels.
    pub limits: Vec<Limit>,
    /// A logarithmic ordinate (every value and limit must be > 0). Default `false`.
    pub log_y: bool,
    /// The smallest span of a linear ordinate, in its unit: values that
    /// vary less are drawn as a flat line in a range this wide. Default
    /// [`MIN_SPAN`].
    pub min_span: f64,
}

/// The default [`Panel::min_span`]: a millionth of the unit.
pub const MIN_SPAN: f64 = 1e-6;

/// The most tick labels of a logarithmic ordinate.
const LOG_TICKS: usize = 8;

impl Panel {
    /// An empty panel with ordinate `y`.
    pub fn new(y: Axis) -> Self {
        Self {
            y,
            series: Vec::new(),
            limits: Vec::new(),
            log_y: false,
            min_span: MIN_SPAN,
        }
    }

    /// Sets the smallest span of the (linear) ordinate, in its unit.
    pub fn min_span(mut self, span: f64) -> Self {
        self.min_span = span;
        self
    }

    /// Adds a series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a dashed limit line.
    pub fn limit(mut self, label: impl Into<String>, value: f64) -> Self {
        self.limits.push(Limit::new(label, value));
        self
    }

    /// Makes the ordinate logarithmic.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    fn check(&self, figure: &str, k: usize) -> Result<(), PlotError> {
        self.y.check(figure, &format!("panel {k}'s y"))?;
        if !(self.min_span.is_finite() && self.min_span >= 0.0) {
            return Err(PlotError::invalid(
                figure,
                format!(
                    "panel {k} (`{}`) has a minimum span of {}, not a finite number >= 0",
                    self.y.name, self.min_span
                ),
            ));
        }
        if self.series.is_empty() {
            return Err(PlotError::invalid(
                figure,
                format!("panel {k} (`{}`) has no series", self.y.name),
            ));
        }
        for s in &self.series {
            s.check()?;
            let not_positive = s.y.iter().enumerate().find(|(_, v)| **v <= 0.0);
            if let (true, Some((index, &value))) = (self.log_y, not_positive) {
                return Err(PlotError::NotPositive {
                    series: s.name.clone(),
                    index,
                    value,
                });
            }
        }
        for l in &self.limits {
            if !l.value.is_finite() || (self.log_y && l.value <= 0.0) {
                return Err(PlotError::invalid(
                    figure,
                    format!(
                        "limit `{}` is at {}, not a finite{} number",
                        l.label,
                        l.value,
                        if self.log_y { " positive" } else { "" }
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The ordinate's range: every value and limit, widened to
    /// [`Panel::min_span`] about its middle (linear), padded.
    fn y_range(&self) -> (f64, f64) {
        let values = self
            .series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .chain(self.limits.iter().map(|l| l.value));
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if self.log_y {
            let (lo, hi) = padded(lo.ln(), hi.ln(), 0.05);
            (lo.exp(), hi.exp())
        } else if hi - lo < self.min_span {
            let mid = 0.5 * (lo + hi);
            padded(mid - 0.5 * self.min_span, mid + 0.5 * self.min_span, 0.05)
        } else {
            padded(lo, hi, 0.05)
        }
    }

    /// The legend's entries.
    fn entries<'a>(&'a self, colours: &[Colour]) -> Vec<Entry<'a>> {
        let mut entries: Vec<Entry<'_>> = self
            .series
            .iter()
            .zip(colours)
            .map(|(s, &c)| Entry::Series(&s.name, c))
            .collect();
        entries.extend(self.limits.iter().map(|l| Entry::Limit(&l.label)));
        entries
    }
}

/// The ticks of a logarithmic axis over `[lo, hi]` (both > 0): every
/// `k`-th decade, `k` the least that gives at most [`LOG_TICKS`]; with
/// fewer than two decades inside, 1, 2 and 5 times the powers of ten.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
    if b - a >= 1 {
        let count = (b - a + 1) as usize;
        let step = count.div_ceil(LOG_TICKS) as i32;
        return (a..=b)
            .filter(|e| e.rem_euclid(step) == 0)
            .map(|e| 10f64.powi(e))
            .collect();
    }
    (a - 1..=b)
        .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
        .filter(|v| (lo..=hi).contains(v))
        .collect()
}

/// A figure of signals against time.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    /// The title.
    pub title: String,
    /// The abscissa. Default [`Axis::time`] (`time [s]`).
    pub time: Axis,
    /// The panels, top to bottom; at least one.
    pub panels: Vec<Panel>,
    /// Phases shaded in every panel.
    pub phases: Vec<Phase>,
    /// Width, px. Default 1000.
    pub width: u32,
    /// Height of a panel, px. Default 260.
    pub panel_height: u32,
    /// Points drawn per series at most (min and max per run of samples,
    /// [`crate::downsample::min_max_indices`]). Default 2000.
    pub max_points: usize,
    /// The abscissa's range `(start, end)`; default none: the series'
    /// extent (a grid's whole range when some of it has no point).
    pub x_range: Option<(f64, f64)>,
}

impl TimeSeries {
    /// A figure titled `title`, without panels yet.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            time: Axis::time(),
            panels: Vec::new(),
            phases: Vec::new(),
            width: 1000,
            panel_height: 260,
            max_points: 2000,
            x_range: None,
        }
    }

    /// Adds a panel below the others.
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Adds a shaded phase.
    pub fn phase(mut self, phase: Phase) -> Self {
        self.phases.push(phase);
        self
    }

    /// Checks everything [`Figure::to_svg`] needs; the first problem found
    /// is the error.
    pub fn check(&self) -> Result<(), PlotError> {
        check_title(&self.title)?;
        let t = &self.title;
        self.time.check(t, "time")?;
        if self.panels.is_empty() {
            return Err(PlotError::invalid(t, "the figure has no panel"));
        }
        for (k, p) in self.panels.iter().enumerate() {
            p.check(t, k)?;
        }
        if let Some((a, b)) = self.x_range
            && !(a.is_finite() && b.is_finite() && a < b)
        {
            return Err(PlotError::invalid(
                t,
                format!(
                    "the abscissa's range runs from {a} to {b}: it must be finite and increasing"
                ),
            ));
        }
        for p in &self.phases {
            if p.name.trim().is_empty() {
                return Err(PlotError::invalid(t, "a phase has no name"));
            }
            if !p.start.is_finite() || p.end.is_nan() || p.end <= p.start {
                return Err(PlotError::invalid(
                    t,
                    format!(
                        "phase `{}` runs from {} to {}: the start must be finite and before the end",
                        p.name, p.start, p.end
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The time range: every series of every panel.
    fn time_range(&self) -> (f64, f64) {
        if let Some(range) = self.x_range {
            return range;
        }
        let (lo, hi) = self
            .panels
            .iter()
            .flat_map(|p| &p.series)
            .flat_map(|s| s.x.iter().copied())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        padded(lo, hi, 0.0)
    }
}

impl Figure for TimeSeries {
    fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        let names: Vec<Vec<&str>> = self
            .panels
            .iter()
            .map(|p| p.series.iter().map(|s| s.name.as_str()).collect())
            .collect();
        let names: Vec<&[&str]> = names.iter().map(Vec::as_slice).collect();
        let colours = style::assign_panels(&names);
        let phase_names: Vec<&str> = self.phases.iter().map(|p| p.name.as_str()).collect();
        let tints = style::assign(&phase_names);
        let entries: Vec<Vec<Entry<'_>>> = self
            .panels
            .iter()
            .zip(&colours)
            .map(|(p, c)| p.entries(c))
            .collect();
        let strip = entries.iter().map(|e| legend::width(e)).max().unwrap_or(0);
        // Every panel as high as the tallest legend needs.
        let panel_height = entries
            .iter()
            .map(|e| legend::height(e.len()) + 10)
            .fold(self.panel_height, u32::max);
        let n = self.panels.len() as u32;
        let size = (self.width, 40 + n * panel_height);
        render(&self.title, size, |canvas, tagger| {
            canvas.fill(&plotters::style::WHITE)?;
            let body = canvas.titled(&self.title, (FONT, TITLE_SIZE).into_font())?;
            let areas = body.split_evenly((self.panels.len(), 1));
            let time = self.time_range();
            for (k, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
                let place = Place {
                    top: k == 0,
                    bottom: k + 1 == self.panels.len(),
                };
                let (chart_area, legend_area) = legend::split(area, strip);
                let look = PanelStyle {
                    colours: &colours[k],
                    tints: &tints,
                    place,
                };
                draw_panel(self, panel, &chart_area, tagger, time, &look)?;
                legend::draw(&legend_area, tagger, &entries[k])?;
            }
            Ok(())
        })
    }
}

/// Where a panel sits in its figure.
#[derive(Clone, Copy)]
struct Place {
    top: bool,
    bottom: bool,
}

/// How a panel is drawn: its series' colours, the phases' tints, its place.
struct PanelStyle<'a> {
    colours: &'a [Colour],
    tints: &'a [Colour],
    place: Place,
}

/// The radius of the dot a series of one point is drawn as, px.
const DOT: u32 = 4;

/// The room above the top panel's plot for the phases' names, px.
const PHASE_NAMES: u32 = LABEL_SIZE + 12;

fn draw_panel(
    fig: &TimeSeries,
    panel: &Panel,
    chart_area: &DrawingArea<TaggedSvg, Shift>,
    tagger: &Tagger,
    time: (f64, f64),
    look: &PanelStyle<'_>,
) -> Result<(), DrawError> {
    let place = look.place;
    let mut builder = ChartBuilder::on(chart_area);
    builder
        .margin(8)
        .x_label_area_size(if place.bottom { 45 } else { 25 })
        .y_label_area_size(105);
    if place.top && !fig.phases.is_empty() {
        builder.margin_top(PHASE_NAMES);
    }
    let (y0, y1) = panel.y_range();
    let x = time.0..time.1;
    if panel.log_y {
        let ticks = log_ticks(y0, y1);
        if ticks.len() >= 2 {
            let chart =
                builder.build_cartesian_2d(x, (y0..y1).log_scale().with_key_points(ticks))?;
            fill(fig, panel, chart, tagger, time, (y0, y1), look)
        } else {
            let chart = builder.build_cartesian_2d(x, (y0..y1).log_scale())?;
            fill(fig, panel, chart, tagger, time, (y0, y1), look)
        }
    } else {
        let chart = builder.build_cartesian_2d(x, y0..y1)?;
        fill(fig, panel, chart, tagger, time, (y0, y1), look)
    }
}

fn fill<Y>(
    fig: &TimeSeries,
    panel: &Panel,
    mut chart: ChartContext<'_, TaggedSvg, Cartesian2d<RangedCoordf64, Y>>,
    tagger: &Tagger,
    time: (f64, f64),
    (y0, y1): (f64, f64),
    look: &PanelStyle<'_>,
) -> Result<(), DrawError>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let place = look.place;
    let font = (FONT, LABEL_SIZE).into_font();
    let time_label = fig.time.label();
    let y_label = panel.y.label();
    let x_format = |v: &f64| tick_label(*v, time.1 - time.0);
    let y_format = |v: &f64| {
        if panel.log_y {
            format!("{v:.0e}")
        } else {
            tick_label(*v, y1 - y0)
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_label.as_str())
        .label_style(font.clone())
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT);
    if place.bottom {
        mesh.x_desc(time_label.as_str());
    }
    mesh.draw()?;

    for (phase, tint) in fig.phases.iter().zip(look.tints) {
        let (s, e) = (phase.start.max(time.0), phase.end.min(time.1));
        if s >= e {
            continue;
        }
        tagger.set(Class::Phase, &phase.name);
        let tint = tint.rgb().mix(PHASE_OPACITY).filled();
        chart.draw_series(std::iter::once(Rectangle::new([(s, y0), (e, y1)], tint)))?;
        if place.top {
            // Above the plot, clear of the curves.
            let up = -(PHASE_NAMES as i32) + 4;
            let name =
                EmptyElement::at((s, y1)) + Text::new(phase.name.clone(), (4, up), font.clone());
            chart.draw_series(std::iter::once(name))?;
        }
    }
    tagger.clear();

    for limit in &panel.limits {
        tagger.set(Class::Limit, &limit.label);
        chart.draw_series(DashedLineSeries::new(
            [(time.0, limit.value), (time.1, limit.value)],
            LIMIT_DASH.0 as i32,
            LIMIT_DASH.1 as i32,
            limit_style(),
        ))?;
    }

    // The solid lines, then the dashed targets above them.
    let drawn = panel.series.iter().zip(look.colours);
    let (dashed, solid): (Vec<_>, Vec<_>) =
        drawn.partition(|(s, _)| style::dash(&s.name).is_some());
    for (series, &colour) in solid.into_iter().chain(dashed) {
        let keep = min_max_indices(&series.y, fig.max_points);
        tagger.set(Class::Series, &series.name);
        if let [i] = keep[..] {
            // A single point has no line to draw: a dot.
            let dot = Circle::new((series.x[i], series.y[i]), DOT, colour.rgb().filled());
            chart.draw_series(std::iter::once(dot))?;
            continue;
        }
        tagger.dash(style::dash(&series.name));
        chart.draw_series(LineSeries::new(
            keep.iter().map(|&i| (series.x[i], series.y[i])),
            series_style(colour),
        ))?;
    }
    tagger.clear();
    Ok(())
}
