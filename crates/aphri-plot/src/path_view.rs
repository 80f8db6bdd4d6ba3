//! EE paths seen from above (x-y) and from the side (x-z), with the
//! interaction region drawn as its section.

use plotters::chart::ChartBuilder;
use plotters::prelude::{DashedLineSeries, LineSeries};
use plotters::style::{IntoFont, TRANSPARENT};

use crate::axis::Axis;
use crate::downsample::every_kth_indices;
use crate::error::PlotError;
use crate::figure::{Figure, GRID, check_title, padded, render, tick_label};
use crate::legend::{self, Entry, limit_style, series_style};
use crate::series::check_coordinates;
use crate::style::{self, FONT, LABEL_SIZE, LIMIT_DASH, TITLE_SIZE};
use crate::svg::Class;

/// A named EE path, world frame, m.
#[derive(Debug, Clone, PartialEq)]
pub struct EePath {
    /// The legend entry (`desired`, `reference`, `actual`); picks the colour.
    pub name: String,
    /// x, m.
    pub x: Vec<f64>,
    /// y, m.
    pub y: Vec<f64>,
    /// z, m.
    pub z: Vec<f64>,
}

impl EePath {
    /// The path `name` through the points `(x[i], y[i], z[i])`.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>, z: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            z,
        }
    }

    /// Coordinate `k` (0: x, 1: y, 2: z).
    fn coordinate(&self, k: usize) -> &[f64] {
        match k {
            0 => &self.x,
            1 => &self.y,
            _ => &self.z,
        }
    }

    /// Checks that the path has points, equal lengths and finite values.
    pub fn check(&self) -> Result<(), PlotError> {
        check_coordinates(
            &self.name,
            &[("x", &self.x), ("y", &self.y), ("z", &self.z)],
        )
    }
}

/// The interaction region, by its numbers (world frame, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// A ball: a circle in both views.
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius, > 0.
        radius: f64,
    },
    /// A vertical cylinder, `centre` at mid-height: a circle seen from
    /// above, a rectangle from the side.
    Cylinder {
        /// Centre, mid-height on the axis.
        centre: [f64; 3],
        /// Radius, > 0.
        radius: f64,
        /// Full height, > 0.
        height: f64,
    },
}

/// Points on the circle of a region's outline.
const CIRCLE_POINTS: usize = 128;

impl Region {
    fn check(&self, figure: &str) -> Result<(), PlotError> {
        let (centre, radius, height) = match *self {
            Region::Sphere { centre, radius } => (centre, radius, 1.0),
            Region::Cylinder {
                centre,
                radius,
                height,
            } => (centre, radius, height),
        };
        let ok = centre.iter().all(|c| c.is_finite())
            && radius.is_finite()
            && radius > 0.0
            && height.is_finite()
            && height > 0.0;
        if !ok {
            return Err(PlotError::invalid(
                figure,
                format!(
                    "the region {self:?} needs a finite centre and a finite positive radius and height"
                ),
            ));
        }
        Ok(())
    }

    /// The outline in the plane of world axes `(a, b)` (0: x, 1: y, 2: z).
    fn outline(&self, (a, b): (usize, usize)) -> Vec<(f64, f64)> {
        let circle = |c: [f64; 3], r: f64| {
            (0..=CIRCLE_POINTS)
                .map(|k| {
                    let phi = std::f64::consts::TAU * k as f64 / CIRCLE_POINTS as f64;
                    (c[a] + r * phi.cos(), c[b] + r * phi.sin())
                })
                .collect()
        };
        match *self {
            Region::Sphere { centre, radius } => circle(centre, radius),
            Region::Cylinder { centre, radius, .. } if b != 2 => circle(centre, radius),
            Region::Cylinder {
                centre,
                radius,
                height,
            } => {
                let (u0, u1) = (centre[a] - radius, centre[a] + radius);
                let (v0, v1) = (centre[2] - 0.5 * height, centre[2] + 0.5 * height);
                vec![(u0, v0), (u1, v0), (u1, v1), (u0, v1), (u0, v0)]
            }
        }
    }
}

/// A figure of EE paths: the top view (x-y) left, the side view (x-z) right.
#[derive(Debug, Clone, PartialEq)]
pub struct PathView {
    /// The title.
    pub title: String,
    /// The paths; at least one.
    pub paths: Vec<EePath>,
    /// The interaction region, drawn dashed. Default none.
    pub region: Option<Region>,
    /// Width, px. Default 1200.
    pub width: u32,
    /// Height, px. Default 520.
    pub height: u32,
    /// Points drawn per path at most (every k-th, with the last). Default 2000.
    pub max_points: usize,
}

/// The label of the region's legend entry.
pub const REGION_LABEL: &str = "interaction region";

impl PathView {
    /// A figure titled `title`, without paths yet.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            paths: Vec::new(),
            region: None,
            width: 1200,
            height: 520,
            max_points: 2000,
        }
    }

    /// Adds a path.
    pub fn path(mut self, path: EePath) -> Self {
        self.paths.push(path);
        self
    }

    /// Draws the interaction region.
    pub fn region(mut self, region: Region) -> Self {
        self.region = Some(region);
        self
    }

    /// Checks everything [`Figure::to_svg`] needs.
    pub fn check(&self) -> Result<(), PlotError> {
        check_title(&self.title)?;
        if self.paths.is_empty() {
            return Err(PlotError::invalid(&self.title, "the figure has no path"));
        }
        for p in &self.paths {
            p.check()?;
        }
        if let Some(r) = &self.region {
            r.check(&self.title)?;
        }
        Ok(())
    }

    /// The ranges of the view `(a, b)` for a plotting area of `px` pixels:
    /// every path point and the region, padded, with one scale on both
    /// axes so that a circle is round.
    fn ranges(&self, (a, b): (usize, usize), px: (u32, u32)) -> ((f64, f64), (f64, f64)) {
        let bounds = |k: usize, which: fn((f64, f64)) -> f64| {
            let mut values: Vec<f64> = self
                .paths
                .iter()
                .flat_map(|p| p.coordinate(k).iter().copied())
                .collect();
            if let Some(r) = &self.region {
                values.extend(r.outline((a, b)).into_iter().map(which));
            }
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            padded(lo, hi, 0.08)
        };
        let (u0, u1) = bounds(a, |p| p.0);
        let (v0, v1) = bounds(b, |p| p.1);
        let (w, h) = (f64::from(px.0.max(1)), f64::from(px.1.max(1)));
        // metres per pixel: the larger of the two, on both axes
        let scale = ((u1 - u0) / w).max((v1 - v0) / h);
        let centred = |lo: f64, hi: f64, n: f64| {
            let mid = 0.5 * (lo + hi);
            (mid - 0.5 * scale * n, mid + 0.5 * scale * n)
        };
        (centred(u0, u1, w), centred(v0, v1, h))
    }
}

/// Margin around a view's chart, px.
const MARGIN: u32 = 8;
/// Height of the x label area, px.
const X_LABELS: u32 = 45;
/// Width of the y label area, px.
const Y_LABELS: u32 = 90;

impl Figure for PathView {
    fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        let names: Vec<&str> = self.paths.iter().map(|p| p.name.as_str()).collect();
        let colours = style::assign(&names);
        let mut entries: Vec<Entry<'_>> = names
            .iter()
            .zip(&colours)
            .map(|(n, &c)| Entry::Series(n, c))
            .collect();
        if self.region.is_some() {
            entries.push(Entry::Limit(REGION_LABEL));
        }
        render(&self.title, (self.width, self.height), |canvas, tagger| {
            canvas.fill(&plotters::style::WHITE)?;
            let body = canvas.titled(&self.title, (FONT, TITLE_SIZE).into_font())?;
            let views = body.split_evenly((1, 2));
            let font = (FONT, LABEL_SIZE).into_font();
            for (view, (caption, plane)) in views
                .iter()
                .zip([("top view", (0, 1)), ("side view", (0, 2))])
            {
                let (chart_area, legend_area) = legend::split(view, legend::width(&entries));
                let chart_area = chart_area.titled(caption, font.clone())?;
                let (w, h) = chart_area.dim_in_pixel();
                let px = (
                    w.saturating_sub(2 * MARGIN + Y_LABELS),
                    h.saturating_sub(2 * MARGIN + X_LABELS),
                );
                let ((u0, u1), (v0, v1)) = self.ranges(plane, px);
                let mut chart = ChartBuilder::on(&chart_area)
                    .margin(MARGIN)
                    .x_label_area_size(X_LABELS)
                    .y_label_area_size(Y_LABELS)
                    .build_cartesian_2d(u0..u1, v0..v1)?;
                let axes = ["x", "y", "z"].map(|a| Axis::new(a, "m").label());
                let u_format = |v: &f64| tick_label(*v, u1 - u0);
                let v_format = |v: &f64| tick_label(*v, v1 - v0);
                chart
                    .configure_mesh()
                    .x_desc(axes[plane.0].as_str())
                    .y_desc(axes[plane.1].as_str())
                    .x_label_formatter(&u_format)
                    .y_label_formatter(&v_format)
                    .label_style(font.clone())
                    .bold_line_style(GRID)
                    .light_line_style(TRANSPARENT)
                    .draw()?;
                if let Some(region) = &self.region {
                    tagger.set(Class::Region, REGION_LABEL);
                    chart.draw_series(DashedLineSeries::new(
                        region.outline(plane),
                        LIMIT_DASH.0 as i32,
                        LIMIT_DASH.1 as i32,
                        limit_style(),
                    ))?;
                }
                for (path, &colour) in self.paths.iter().zip(&colours) {
                    let (u, v) = (path.coordinate(plane.0), path.coordinate(plane.1));
                    let keep = every_kth_indices(u.len(), self.max_points);
                    tagger.set(Class::Series, &path.name);
                    tagger.dash(style::dash(&path.name));
                    chart.draw_series(LineSeries::new(
                        keep.iter().map(|&i| (u[i], v[i])),
                        series_style(colour),
                    ))?;
                }
                tagger.clear();
                legend::draw(&legend_area, tagger, &entries)?;
            }
            Ok(())
        })
    }
}
