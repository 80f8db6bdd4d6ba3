//! A value per (row, column) of two categories, as a grid of coloured
//! cells with the value written in each, and a colour bar for the scale.

use plotters::element::{Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{BLACK, Color, IntoFont, IntoTextStyle, RGBColor, TextStyle, WHITE};

use crate::axis::Axis;
use crate::error::PlotError;
use crate::figure::{Figure, check_title, render, tick_label};
use crate::style::{FONT, LABEL_SIZE, TITLE_SIZE};
use crate::svg::Class;

/// A heat map: `values[r][c]` for row `rows[r]` and column `columns[c]`,
/// coloured on one scale from the smallest to the largest value; a missing
/// value (`None`) is a grey cell marked `-`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// The title.
    pub title: String,
    /// What the rows are (`weighting`), written left of their names.
    pub row_label: String,
    /// What the columns are (`formulation`), written under their names.
    pub column_label: String,
    /// The rows' names, top to bottom; at least one.
    pub rows: Vec<String>,
    /// The columns' names, left to right; at least one.
    pub columns: Vec<String>,
    /// The values, one row of `columns.len()` per row.
    pub values: Vec<Vec<Option<f64>>>,
    /// What the colour shows, in which unit: the colour bar's label.
    pub colour: Axis,
    /// Width, px. Default 1000.
    pub width: u32,
    /// Height, px. Default 600.
    pub height: u32,
}

/// The colour scale, low to high (viridis, five stops).
const SCALE: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];
/// The colour of a missing value.
const MISSING: RGBColor = RGBColor(200, 200, 200);
/// Width of the row names' strip, px.
const ROW_NAMES: i32 = 190;
/// Height of the column names' strip, px.
const COLUMN_NAMES: i32 = 60;
/// Width of the colour bar's strip, px.
const BAR_STRIP: i32 = 210;
/// Width of the colour bar, px.
const BAR: i32 = 24;
/// Margin, px.
const MARGIN: i32 = 12;

/// The colour of `t` in `[0, 1]` on [`SCALE`].
fn shade(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0) * (SCALE.len() - 1) as f64;
    let i = (t.floor() as usize).min(SCALE.len() - 2);
    let f = t - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (SCALE[i], SCALE[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl HeatMap {
    /// An empty heat map titled `title`, coloured by `colour`.
    pub fn new(
        title: impl Into<String>,
        row_label: impl Into<String>,
        column_label: impl Into<String>,
        colour: Axis,
    ) -> Self {
        Self {
            title: title.into(),
            row_label: row_label.into(),
            column_label: column_label.into(),
            rows: Vec::new(),
            columns: Vec::new(),
            values: Vec::new(),
            colour,
            width: 1000,
            height: 600,
        }
    }

    /// Sets the columns' names.
    pub fn columns(mut self, columns: Vec<String>) -> Self {
        self.columns = columns;
        self
    }

    /// Adds a row: its name and one value per column.
    pub fn row(mut self, name: impl Into<String>, values: Vec<Option<f64>>) -> Self {
        self.rows.push(name.into());
        self.values.push(values);
        self
    }

    /// Checks everything [`Figure::to_svg`] needs.
    pub fn check(&self) -> Result<(), PlotError> {
        check_title(&self.title)?;
        self.colour.check(&self.title, "colour")?;
        if self.row_label.trim().is_empty() || self.column_label.trim().is_empty() {
            return Err(PlotError::invalid(
                &self.title,
                "the rows and the columns need a label",
            ));
        }
        if self.rows.is_empty() || self.columns.is_empty() {
            return Err(PlotError::invalid(
                &self.title,
                "the heat map needs a row and a column",
            ));
        }
        for (r, values) in self.rows.iter().zip(&self.values) {
            if values.len() != self.columns.len() {
                return Err(PlotError::LengthMismatch {
                    series: r.clone(),
                    lengths: format!("{} values for {} columns", values.len(), self.columns.len()),
                });
            }
            if let Some((index, value)) = values
                .iter()
                .enumerate()
                .find_map(|(i, v)| v.filter(|v| !v.is_finite()).map(|v| (i, v)))
            {
                return Err(PlotError::NotFinite {
                    series: r.clone(),
                    axis: "value",
                    index,
                    value,
                });
            }
        }
        Ok(())
    }

    /// The smallest and the largest value (none when every one is missing).
    fn range(&self) -> Option<(f64, f64)> {
        let mut values = self.values.iter().flatten().flatten().copied();
        let first = values.next()?;
        Some(values.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))))
    }
}

impl Figure for HeatMap {
    fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        let range = self.range();
        let place = |v: f64| match range {
            Some((lo, hi)) if hi > lo => (v - lo) / (hi - lo),
            _ => 0.5,
        };
        render(&self.title, (self.width, self.height), |canvas, tagger| {
            canvas.fill(&WHITE)?;
            let body = canvas.titled(&self.title, (FONT, TITLE_SIZE).into_font())?;
            let (w, h) = body.dim_in_pixel();
            let (w, h) = (w as i32, h as i32);
            let font: TextStyle = (FONT, LABEL_SIZE).into_font().into_text_style(&body);
            let grid_w = (w - ROW_NAMES - BAR_STRIP - 2 * MARGIN).max(1);
            let grid_h = (h - COLUMN_NAMES - 2 * MARGIN).max(1);
            let (n_r, n_c) = (self.rows.len() as i32, self.columns.len() as i32);
            let (cell_w, cell_h) = (grid_w / n_c, grid_h / n_r);
            let (left, top) = (MARGIN + ROW_NAMES, MARGIN);
            let span = range.map_or(1.0, |(lo, hi)| (hi - lo).max(1e-12));
            for (r, (name, values)) in self.rows.iter().zip(&self.values).enumerate() {
                let y0 = top + r as i32 * cell_h;
                body.draw(&Text::new(
                    name.clone(),
                    (left - 8, y0 + cell_h / 2),
                    font.clone().pos(Pos::new(HPos::Right, VPos::Center)),
                ))?;
                for (c, value) in values.iter().enumerate() {
                    let x0 = left + c as i32 * cell_w;
                    let fill = value.map_or(MISSING, |v| shade(place(v)));
                    tagger.set(Class::Cell, &format!("{name} / {}", self.columns[c]));
                    body.draw(&Rectangle::new(
                        [(x0, y0), (x0 + cell_w, y0 + cell_h)],
                        fill.filled(),
                    ))?;
                    tagger.clear();
                    let light = value.is_some_and(|v| place(v) < 0.6);
                    let ink = if light { WHITE } else { BLACK };
                    let text = value.map_or_else(|| "-".to_owned(), |v| tick_label(v, span));
                    body.draw(&Text::new(
                        text,
                        (x0 + cell_w / 2, y0 + cell_h / 2),
                        font.clone()
                            .color(&ink)
                            .pos(Pos::new(HPos::Center, VPos::Center)),
                    ))?;
                }
            }
            let bottom = top + n_r * cell_h;
            for (c, name) in self.columns.iter().enumerate() {
                body.draw(&Text::new(
                    name.clone(),
                    (left + c as i32 * cell_w + cell_w / 2, bottom + 8),
                    font.clone().pos(Pos::new(HPos::Center, VPos::Top)),
                ))?;
            }
            body.draw(&Text::new(
                format!(
                    "{} (columns) / {} (rows)",
                    self.column_label, self.row_label
                ),
                (left + n_c * cell_w / 2, bottom + COLUMN_NAMES - 14),
                font.clone().pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
            // The colour bar: 50 bands from the smallest value (bottom) to the largest.
            let bar_x = left + n_c * cell_w + 30;
            let bands = 50;
            tagger.set(Class::Legend, "");
            for k in 0..bands {
                let t = f64::from(k) / f64::from(bands - 1);
                let y1 = bottom - k * (bottom - top) / bands;
                let y0 = bottom - (k + 1) * (bottom - top) / bands;
                body.draw(&Rectangle::new(
                    [(bar_x, y0), (bar_x + BAR, y1)],
                    shade(t).filled(),
                ))?;
            }
            body.draw(&Rectangle::new(
                [(bar_x, top), (bar_x + BAR, bottom)],
                BLACK.stroke_width(1),
            ))?;
            let label = |v: f64| tick_label(v, span);
            let (lo_text, hi_text) = match range {
                Some((lo, hi)) => (label(lo), label(hi)),
                None => ("-".to_owned(), "-".to_owned()),
            };
            let side = font.clone().pos(Pos::new(HPos::Left, VPos::Center));
            body.draw(&Text::new(hi_text, (bar_x + BAR + 6, top), side.clone()))?;
            body.draw(&Text::new(lo_text, (bar_x + BAR + 6, bottom), side.clone()))?;
            body.draw(&Text::new(
                self.colour.label(),
                (bar_x, bottom + 24),
                font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
            if self.values.iter().flatten().any(Option::is_none) {
                body.draw(&Rectangle::new(
                    [(bar_x, bottom + 40), (bar_x + BAR, bottom + 52)],
                    MISSING.filled(),
                ))?;
                body.draw(&Text::new("no value", (bar_x + BAR + 6, bottom + 46), side))?;
            }
            tagger.clear();
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_runs_from_its_first_stop_to_its_last() {
        let RGBColor(r, g, b) = shade(0.0);
        assert_eq!((r, g, b), SCALE[0]);
        let RGBColor(r, g, b) = shade(1.0);
        assert_eq!((r, g, b), SCALE[4]);
        let RGBColor(r, g, b) = shade(0.5);
        assert_eq!((r, g, b), SCALE[2]);
    }
}
