//! Box plots: the distribution of a quantity per named group (a scheme),
//! side by side. A box spans the quartiles with a line at the median, the
//! whiskers reach the smallest and the largest value (no outlier rule:
//! every value is also drawn as a dot), and an optional reference value
//! per group (the nominal case) is a dashed mark across its box. Quartiles
//! interpolate linearly between order statistics ([`quantile`]).

use plotters::chart::ChartBuilder;
use plotters::element::{Circle, EmptyElement, PathElement, Rectangle, Text};
use plotters::prelude::DashedLineSeries;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, IntoFont, IntoTextStyle, TRANSPARENT};

use crate::axis::Axis;
use crate::error::PlotError;
use crate::figure::{Figure, GRID, check_title, padded, render, tick_label};
use crate::legend::{self, Entry, limit_style, series_style};
use crate::series::check_coordinates;
use crate::style::{self, FONT, LABEL_SIZE, LIMIT_DASH, TITLE_SIZE};
use crate::svg::Class;
use crate::time_series::Limit;

/// The `p`-quantile (`0 <= p <= 1`) of `sorted` (increasing, finite),
/// interpolated linearly between the order statistics at `p (n - 1)` (the
/// default of R and NumPy). None for no values or `p` outside `[0, 1]`.
pub fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() || !(0.0..=1.0).contains(&p) {
        return None;
    }
    let h = p * (sorted.len() - 1) as f64;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The five numbers a box shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quartiles {
    /// The smallest value.
    pub min: f64,
    /// The first quartile.
    pub q1: f64,
    /// The median.
    pub median: f64,
    /// The third quartile.
    pub q3: f64,
    /// The largest value.
    pub max: f64,
}

impl Quartiles {
    /// The quartiles of `values` (any order; NaN sorts last, so check
    /// finiteness first). None for no values.
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        Some(Self {
            min: *v.first()?,
            q1: quantile(&v, 0.25)?,
            median: quantile(&v, 0.5)?,
            q3: quantile(&v, 0.75)?,
            max: *v.last()?,
        })
    }
}

/// One box: a named group of values.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxGroup {
    /// The legend entry and the label under the box; picks the colour.
    pub name: String,
    /// The values; at least one, finite.
    pub values: Vec<f64>,
    /// A reference value drawn as a dashed mark across the box. Default none.
    pub reference: Option<f64>,
}

impl BoxGroup {
    /// The group `name` of `values`.
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            values,
            reference: None,
        }
    }

    /// Marks `value` across the box.
    pub fn reference(mut self, value: f64) -> Self {
        self.reference = Some(value);
        self
    }
}

/// A figure of boxes side by side.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxPlot {
    /// The title.
    pub title: String,
    /// What the groups are (`scheme`), written under their labels.
    pub groups_label: String,
    /// The ordinate.
    pub y: Axis,
    /// The boxes, left to right; at least one.
    pub groups: Vec<BoxGroup>,
    /// Dashed horizontal lines across the chart.
    pub limits: Vec<Limit>,
    /// The legend entry of the groups' reference marks. Default `reference`.
    pub reference_label: String,
    /// Width, px. Default 900.
    pub width: u32,
    /// Height, px. Default 520.
    pub height: u32,
}

impl BoxPlot {
    /// A figure titled `title` with ordinate `y`, without boxes yet.
    pub fn new(title: impl Into<String>, groups_label: impl Into<String>, y: Axis) -> Self {
        Self {
            title: title.into(),
            groups_label: groups_label.into(),
            y,
            groups: Vec::new(),
            limits: Vec::new(),
            reference_label: "reference".into(),
            width: 900,
            height: 520,
        }
    }

    /// Adds a box right of the others.
    pub fn group(mut self, group: BoxGroup) -> Self {
        self.groups.push(group);
        self
    }

    /// Adds a dashed limit line.
    pub fn limit(mut self, label: impl Into<String>, value: f64) -> Self {
        self.limits.push(Limit::new(label, value));
        self
    }

    /// Names the reference marks in the legend.
    pub fn reference_label(mut self, label: impl Into<String>) -> Self {
        self.reference_label = label.into();
        self
    }

    /// Checks everything [`Figure::to_svg`] needs.
    pub fn check(&self) -> Result<(), PlotError> {
        check_title(&self.title)?;
        let t = &self.title;
        self.y.check(t, "y")?;
        if self.groups_label.trim().is_empty() {
            return Err(PlotError::invalid(t, "the groups have no label"));
        }
        if self.groups.is_empty() {
            return Err(PlotError::invalid(t, "the figure has no group"));
        }
        for (k, g) in self.groups.iter().enumerate() {
            if g.name.trim().is_empty() {
                return Err(PlotError::invalid(t, format!("group {k} has no name")));
            }
            if self.groups[..k].iter().any(|h| h.name == g.name) {
                return Err(PlotError::invalid(
                    t,
                    format!("group `{}` appears twice", g.name),
                ));
            }
            check_coordinates(&g.name, &[("y", &g.values)])?;
            if let Some(r) = g.reference
                && !r.is_finite()
            {
                return Err(PlotError::invalid(
                    t,
                    format!("group `{}`: the reference is {r}, not finite", g.name),
                ));
            }
        }
        for l in &self.limits {
            if !l.value.is_finite() {
                return Err(PlotError::invalid(
                    t,
                    format!("limit `{}` is at {}, not finite", l.label, l.value),
                ));
            }
        }
        Ok(())
    }

    fn y_range(&self) -> (f64, f64) {
        let values = self
            .groups
            .iter()
            .flat_map(|g| g.values.iter().copied().chain(g.reference))
            .chain(self.limits.iter().map(|l| l.value));
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        padded(lo, hi, 0.06)
    }
}

/// Half the width of a box, in group units (a group is 1 wide).
const HALF_BOX: f64 = 0.3;
/// Half the width of a whisker's cap, in group units.
const HALF_CAP: f64 = 0.12;
/// Radius of a value's dot, px.
const DOT: u32 = 3;
/// Opacity of a box's fill.
const FILL_OPACITY: f64 = 0.25;

impl Figure for BoxPlot {
    fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        let names: Vec<&str> = self.groups.iter().map(|g| g.name.as_str()).collect();
        let colours = style::assign(&names);
        let mut entries: Vec<Entry<'_>> = names
            .iter()
            .zip(&colours)
            .map(|(n, &c)| Entry::Series(n, c))
            .collect();
        if self.groups.iter().any(|g| g.reference.is_some()) {
            entries.push(Entry::Limit(&self.reference_label));
        }
        entries.extend(self.limits.iter().map(|l| Entry::Limit(&l.label)));
        let n = self.groups.len() as f64;
        let (y0, y1) = self.y_range();
        render(&self.title, (self.width, self.height), |canvas, tagger| {
            canvas.fill(&plotters::style::WHITE)?;
            let body = canvas.titled(&self.title, (FONT, TITLE_SIZE).into_font())?;
            let (chart_area, legend_area) = legend::split(&body, legend::width(&entries));
            let font = (FONT, LABEL_SIZE).into_font();
            let mut chart = ChartBuilder::on(&chart_area)
                .margin(8)
                .x_label_area_size(60)
                .y_label_area_size(90)
                .build_cartesian_2d(0.0..n, y0..y1)?;
            let y_label = self.y.label();
            let y_format = |v: &f64| tick_label(*v, y1 - y0);
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .y_desc(y_label.as_str())
                .y_label_formatter(&y_format)
                .label_style(font.clone())
                .bold_line_style(GRID)
                .light_line_style(TRANSPARENT)
                .draw()?;
            // The group labels under the boxes and what they are, centred.
            let centred = font
                .clone()
                .into_text_style(&chart_area)
                .pos(Pos::new(HPos::Center, VPos::Top));
            for (k, g) in self.groups.iter().enumerate() {
                let at = EmptyElement::at((k as f64 + 0.5, y0))
                    + Text::new(g.name.clone(), (0, 8), centred.clone());
                chart.plotting_area().draw(&at)?;
            }
            let below = EmptyElement::at((0.5 * n, y0))
                + Text::new(self.groups_label.clone(), (0, 32), centred.clone());
            chart.plotting_area().draw(&below)?;

            for limit in &self.limits {
                tagger.set(Class::Limit, &limit.label);
                chart.draw_series(DashedLineSeries::new(
                    [(0.0, limit.value), (n, limit.value)],
                    LIMIT_DASH.0 as i32,
                    LIMIT_DASH.1 as i32,
                    limit_style(),
                ))?;
            }
            for (k, (g, &colour)) in self.groups.iter().zip(&colours).enumerate() {
                let Some(q) = Quartiles::of(&g.values) else {
                    continue;
                };
                let c = k as f64 + 0.5;
                let line = series_style(colour);
                tagger.set(Class::Series, &g.name);
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(c - HALF_BOX, q.q1), (c + HALF_BOX, q.q3)],
                    colour.rgb().mix(FILL_OPACITY).filled(),
                )))?;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(c - HALF_BOX, q.q1), (c + HALF_BOX, q.q3)],
                    line,
                )))?;
                let segments = [
                    [(c - HALF_BOX, q.median), (c + HALF_BOX, q.median)],
                    [(c, q.q3), (c, q.max)],
                    [(c, q.q1), (c, q.min)],
                    [(c - HALF_CAP, q.max), (c + HALF_CAP, q.max)],
                    [(c - HALF_CAP, q.min), (c + HALF_CAP, q.min)],
                ];
                chart.draw_series(
                    segments
                        .iter()
                        .map(|s| PathElement::new(s.to_vec(), line.stroke_width(2))),
                )?;
                // The values as dots, spread across half the box in their
                // order so that equal values stay apart.
                let m = g.values.len() as f64;
                chart.draw_series(g.values.iter().enumerate().map(|(i, &v)| {
                    let dx = ((i as f64 + 0.5) / m - 0.5) * HALF_BOX;
                    Circle::new((c + dx, v), DOT, colour.rgb().filled())
                }))?;
                if let Some(r) = g.reference {
                    tagger.set(Class::Limit, &self.reference_label);
                    chart.draw_series(DashedLineSeries::new(
                        [(c - HALF_BOX - 0.08, r), (c + HALF_BOX + 0.08, r)],
                        LIMIT_DASH.0 as i32,
                        LIMIT_DASH.1 as i32,
                        limit_style().stroke_width(2),
                    ))?;
                }
            }
            tagger.clear();
            legend::draw(&legend_area, tagger, &entries)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        assert_eq!(quantile(&v, 0.25), Some(1.75));
        assert_eq!(quantile(&v, 1.0), Some(4.0));
        assert_eq!(quantile(&[5.0], 0.75), Some(5.0));
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(quantile(&v, 1.5), None);
        let q = Quartiles::of(&[4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert_eq!(
            (q.min, q.q1, q.median, q.q3, q.max),
            (1.0, 2.0, 3.0, 4.0, 5.0)
        );
    }
}
