//! A quantity against a direction in a plane: each series a line through
//! the points at `(angle, radius)`, drawn over rings of constant radius and
//! spokes of constant angle, on a full circle or a sector of it.

use plotters::chart::ChartBuilder;
use plotters::element::{PathElement, Text};
use plotters::prelude::LineSeries;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{IntoFont, IntoTextStyle, TextStyle};

use crate::axis::Axis;
use crate::error::PlotError;
use crate::figure::{Figure, GRID, check_title, render, tick_label};
use crate::legend::{self, Entry, series_style};
use crate::series::Series;
use crate::style::{self, FONT, LABEL_SIZE, TITLE_SIZE};
use crate::svg::Class;

/// A polar figure: series of `(angle in degrees, radius)` points
/// ([`Series`] with `x` the angle, `y` the radius, `y >= 0`), the angle
/// counted counter-clockwise from the right-pointing spoke.
#[derive(Debug, Clone, PartialEq)]
pub struct Polar {
    /// The title.
    pub title: String,
    /// What the radius shows, in which unit.
    pub radius: Axis,
    /// What the angle is (`azimuth from +x_W towards +y_W`): written under
    /// the chart with the unit `deg`.
    pub angle: String,
    /// The sector shown, degrees `(from, to)`, `from < to`, at most 360
    /// apart. Default `(0, 360)`: the full circle.
    pub sector: (f64, f64),
    /// The series; at least one.
    pub series: Vec<Series>,
    /// Join each series' last point to its first (a closed curve around
    /// the full circle). Default true.
    pub closed: bool,
    /// Degrees between two spokes. Default 30.
    pub spoke_step: f64,
    /// Width, px. Default 900.
    pub width: u32,
    /// Height, px. Default 700.
    pub height: u32,
}

/// Points per ring (on the full circle).
const RING_POINTS: usize = 180;
/// Margin around the chart, px.
const MARGIN: u32 = 36;
/// Height of the strip under the chart for the angle's label, px.
const CAPTION: u32 = 30;

impl Polar {
    /// A full-circle figure titled `title` whose radius shows `radius`.
    pub fn new(title: impl Into<String>, radius: Axis, angle: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            radius,
            angle: angle.into(),
            sector: (0.0, 360.0),
            series: Vec::new(),
            closed: true,
            spoke_step: 30.0,
            width: 900,
            height: 700,
        }
    }

    /// Shows only the sector `from..=to` degrees; its series are open lines.
    pub fn sector(mut self, from: f64, to: f64) -> Self {
        self.sector = (from, to);
        self.closed = false;
        self
    }

    /// Adds a series: `x` the angles, degrees; `y` the radii, `>= 0`.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Checks everything [`Figure::to_svg`] needs.
    pub fn check(&self) -> Result<(), PlotError> {
        check_title(&self.title)?;
        self.radius.check(&self.title, "radial")?;
        if self.angle.trim().is_empty() {
            return Err(PlotError::invalid(&self.title, "the angle has no name"));
        }
        let (from, to) = self.sector;
        if !(from.is_finite() && to.is_finite() && from < to && to - from <= 360.0 + 1e-9) {
            return Err(PlotError::invalid(
                &self.title,
                format!("the sector {from}..{to} deg is not an increasing span of at most 360 deg"),
            ));
        }
        if !(self.spoke_step.is_finite() && self.spoke_step > 0.0) {
            return Err(PlotError::invalid(
                &self.title,
                format!("the spoke step {} deg is not positive", self.spoke_step),
            ));
        }
        if self.series.is_empty() {
            return Err(PlotError::invalid(&self.title, "the figure has no series"));
        }
        for s in &self.series {
            s.check()?;
            if let Some((i, &r)) = s.y.iter().enumerate().find(|(_, r)| **r < 0.0) {
                return Err(PlotError::invalid(
                    &self.title,
                    format!("series `{}`: radius y[{i}] is {r}, not >= 0", s.name),
                ));
            }
        }
        Ok(())
    }

    /// The outermost ring and the ring step: a round step (1, 2 or 5 times
    /// a power of ten) giving 3 to 6 rings up to the largest radius.
    fn rings(&self) -> (f64, f64) {
        let top = self
            .series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .fold(0.0_f64, f64::max);
        let top = if top > 0.0 { top } else { 1.0 };
        let raw = top / 4.0;
        let power = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * power)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * power);
        ((top / step).ceil() * step, step)
    }

    /// The bounding box of the sector at radius `r` (with the origin), as
    /// `((x0, x1), (y0, y1))`.
    fn bounds(&self, r: f64) -> ((f64, f64), (f64, f64)) {
        let (from, to) = self.sector;
        let mut xs = vec![0.0, r * cos_deg(from), r * cos_deg(to)];
        let mut ys = vec![0.0, r * sin_deg(from), r * sin_deg(to)];
        let mut k = (from / 90.0).ceil() as i64;
        while (k as f64) * 90.0 <= to {
            xs.push(r * cos_deg(k as f64 * 90.0));
            ys.push(r * sin_deg(k as f64 * 90.0));
            k += 1;
        }
        let span = |v: &[f64]| {
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                })
        };
        (span(&xs), span(&ys))
    }

    /// The angles of the spokes, degrees: multiples of the step in the sector.
    fn spokes(&self) -> Vec<f64> {
        let (from, to) = self.sector;
        let full = to - from >= 360.0 - 1e-9;
        let mut k = (from / self.spoke_step).ceil() as i64;
        let mut out = Vec::new();
        while (k as f64) * self.spoke_step <= to + 1e-9 {
            let a = k as f64 * self.spoke_step;
            if !(full && a >= from + 360.0 - 1e-9) {
                out.push(a);
            }
            k += 1;
        }
        out
    }
}

fn cos_deg(a: f64) -> f64 {
    a.to_radians().cos()
}

fn sin_deg(a: f64) -> f64 {
    a.to_radians().sin()
}

/// An angle label in degrees: `90`, `-45`, `7.5`.
fn degrees(a: f64) -> String {
    let s = format!("{a:.1}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

impl Figure for Polar {
    fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        let names: Vec<&str> = self.series.iter().map(|s| s.name.as_str()).collect();
        let colours = style::assign(&names);
        let entries: Vec<Entry<'_>> = names
            .iter()
            .zip(&colours)
            .map(|(n, &c)| Entry::Series(n, c))
            .collect();
        let (outer, step) = self.rings();
        let ((x0, x1), (y0, y1)) = self.bounds(outer);
        render(&self.title, (self.width, self.height), |canvas, tagger| {
            canvas.fill(&plotters::style::WHITE)?;
            let body = canvas.titled(&self.title, (FONT, TITLE_SIZE).into_font())?;
            let (chart_area, legend_area) = legend::split(&body, legend::width(&entries));
            let (w, h) = chart_area.dim_in_pixel();
            let (caption_area_top, caption_area) =
                chart_area.split_vertically(h.saturating_sub(CAPTION));
            // One scale on both axes: the larger of the two, centred.
            let px = (
                f64::from(w.saturating_sub(2 * MARGIN).max(1)),
                f64::from(h.saturating_sub(2 * MARGIN + CAPTION).max(1)),
            );
            let scale = ((x1 - x0) / px.0).max((y1 - y0) / px.1);
            let centred = |lo: f64, hi: f64, n: f64| {
                let mid = 0.5 * (lo + hi);
                (mid - 0.5 * scale * n, mid + 0.5 * scale * n)
            };
            let (u0, u1) = centred(x0, x1, px.0);
            let (v0, v1) = centred(y0, y1, px.1);
            let mut chart = ChartBuilder::on(&caption_area_top)
                .margin(MARGIN)
                .build_cartesian_2d(u0..u1, v0..v1)?;
            let font: TextStyle = (FONT, LABEL_SIZE).into_font().into_text_style(&chart_area);
            let (from, to) = self.sector;
            let arc = |r: f64| -> Vec<(f64, f64)> {
                let n = (((to - from) / 360.0) * RING_POINTS as f64).ceil().max(2.0) as usize;
                (0..=n)
                    .map(|k| {
                        let a = from + (to - from) * k as f64 / n as f64;
                        (r * cos_deg(a), r * sin_deg(a))
                    })
                    .collect()
            };
            // Rings, with their radius written along the first spoke.
            let rings = (outer / step).round() as usize;
            let spokes = self.spokes();
            let label_angle = spokes.first().copied().unwrap_or(from) + 0.5 * self.spoke_step;
            let label_angle = label_angle.min(to);
            for k in 1..=rings {
                let r = step * k as f64;
                chart.draw_series(std::iter::once(PathElement::new(arc(r), GRID)))?;
                chart.draw_series(std::iter::once(Text::new(
                    tick_label(r, outer),
                    (r * cos_deg(label_angle), r * sin_deg(label_angle)),
                    font.clone().pos(Pos::new(HPos::Center, VPos::Center)),
                )))?;
            }
            for &a in &spokes {
                let (c, s) = (cos_deg(a), sin_deg(a));
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, 0.0), (outer * c, outer * s)],
                    GRID,
                )))?;
                let h = if c > 0.3 {
                    HPos::Left
                } else if c < -0.3 {
                    HPos::Right
                } else {
                    HPos::Center
                };
                let v = if s > 0.3 {
                    VPos::Bottom
                } else if s < -0.3 {
                    VPos::Top
                } else {
                    VPos::Center
                };
                let r = outer * 1.03;
                chart.draw_series(std::iter::once(Text::new(
                    format!("{}°", degrees(a)),
                    (r * c, r * s),
                    font.clone().pos(Pos::new(h, v)),
                )))?;
            }
            for (s, &colour) in self.series.iter().zip(&colours) {
                let mut points: Vec<(f64, f64)> =
                    s.x.iter()
                        .zip(&s.y)
                        .map(|(&a, &r)| (r * cos_deg(a), r * sin_deg(a)))
                        .collect();
                if self.closed && points.len() > 1 {
                    points.push(points[0]);
                }
                tagger.set(Class::Series, &s.name);
                chart.draw_series(LineSeries::new(points, series_style(colour)))?;
            }
            tagger.clear();
            caption_area.draw(&Text::new(
                format!(
                    "radius: {}; angle: {} [deg]",
                    self.radius.label(),
                    self.angle
                ),
                ((w / 2) as i32, (CAPTION / 2) as i32),
                font.clone().pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
            legend::draw(&legend_area, tagger, &entries)?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure() -> Polar {
        Polar::new("t", Axis::new("limit", "N"), "azimuth").series(Series::new(
            "a",
            vec![0.0, 90.0],
            vec![3.0, 17.4],
        ))
    }

    #[test]
    fn the_rings_are_round_and_reach_past_the_largest_radius() {
        let (outer, step) = figure().rings();
        assert_eq!((outer, step), (20.0, 5.0));
    }

    #[test]
    fn a_half_circle_bounds_only_its_side() {
        let f = figure().sector(-90.0, 90.0);
        let ((x0, x1), (y0, y1)) = f.bounds(2.0);
        assert!(x0.abs() < 1e-12 && (x1 - 2.0).abs() < 1e-12);
        assert!((y0 + 2.0).abs() < 1e-12 && (y1 - 2.0).abs() < 1e-12);
        assert_eq!(f.spokes().len(), 7);
        assert_eq!(figure().spokes().len(), 12);
    }
}
