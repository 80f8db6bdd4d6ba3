//! The legend of a chart, in a strip right of it: one entry per series and
//! per limit line, with its sample; and the line styles the samples share
//! with what they stand for.

use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::{DashedPathElement, PathElement, Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{BLACK, Color, IntoFont, IntoTextStyle, ShapeStyle, TextStyle};

use crate::figure::DrawError;
use crate::style::{
    self, Colour, FONT, LABEL_SIZE, LIMIT_COLOUR, LIMIT_DASH, LIMIT_WIDTH, SERIES_WIDTH,
};
use crate::svg::{Class, TaggedSvg, Tagger};

/// Width of the legend strip right of a chart at least, px.
pub(crate) const STRIP: u32 = 190;
/// Width of a character of the legend's font at most, on average over a
/// label, as a fraction of its size (sans-serif fonts run at 0.5 to 0.6).
pub(crate) const CHAR_WIDTH: f64 = 0.62;

/// Length of a legend sample, px.
const SAMPLE: i32 = 24;
/// Height of a legend line, px.
const LINE: i32 = 20;
/// Gap between the chart and the legend box, and padding inside the box, px.
const PAD: i32 = 8;
/// Top of the legend box, px below the strip's top.
const TOP: i32 = 10;

/// One legend entry.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Entry<'a> {
    /// A series: a solid line in its colour.
    Series(&'a str, Colour),
    /// A limit line (or the region's outline): dashed.
    Limit(&'a str),
}

/// The line style of a series.
pub(crate) fn series_style(colour: Colour) -> ShapeStyle {
    colour.rgb().stroke_width(SERIES_WIDTH)
}

/// The line style of a limit line.
pub(crate) fn limit_style() -> ShapeStyle {
    LIMIT_COLOUR.rgb().stroke_width(LIMIT_WIDTH)
}

impl Entry<'_> {
    fn label(&self) -> &str {
        match *self {
            Entry::Series(name, _) | Entry::Limit(name) => name,
        }
    }
}

/// The width of a label in the legend's font, px (an upper estimate).
pub(crate) fn label_width(label: &str) -> u32 {
    (label.chars().count() as f64 * CHAR_WIDTH * f64::from(LABEL_SIZE)).ceil() as u32
}

/// The width of the strip that holds `entries` (at least [`STRIP`]), px.
pub(crate) fn width(entries: &[Entry<'_>]) -> u32 {
    let longest = entries.iter().map(|e| label_width(e.label())).max();
    // Box at PAD, sample from 2 PAD, label PAD after it, PAD inside and outside.
    let needed = (5 * PAD + SAMPLE) as u32 + longest.unwrap_or(0);
    needed.max(STRIP)
}

/// The height the legend box of `n` entries reaches from its strip's top, px.
pub(crate) fn height(n: usize) -> u32 {
    (TOP + LINE * n as i32 + PAD) as u32
}

/// Splits a panel's area into the chart's and a legend strip `strip` px
/// wide ([`width`]).
pub(crate) fn split(
    area: &DrawingArea<TaggedSvg, Shift>,
    strip: u32,
) -> (DrawingArea<TaggedSvg, Shift>, DrawingArea<TaggedSvg, Shift>) {
    let (w, _) = area.dim_in_pixel();
    area.split_horizontally(w.saturating_sub(strip))
}

/// Draws `entries` in a box in the legend strip `area`, tagged
/// [`Class::Legend`].
pub(crate) fn draw(
    area: &DrawingArea<TaggedSvg, Shift>,
    tagger: &Tagger,
    entries: &[Entry<'_>],
) -> Result<(), DrawError> {
    let (w, _) = area.dim_in_pixel();
    let font: TextStyle = (FONT, LABEL_SIZE)
        .into_font()
        .into_text_style(area)
        .pos(Pos::new(HPos::Left, VPos::Center));
    tagger.set(Class::Legend, "");
    let drawn = (|| {
        let bottom = TOP + LINE * entries.len() as i32 + PAD;
        area.draw(&Rectangle::new(
            [(PAD, TOP), (w as i32 - PAD, bottom)],
            BLACK.stroke_width(1),
        ))?;
        for (k, entry) in entries.iter().enumerate() {
            let y = TOP + PAD / 2 + LINE * k as i32 + LINE / 2;
            let (x0, x1) = (2 * PAD, 2 * PAD + SAMPLE);
            let label = match *entry {
                Entry::Series(name, colour) => {
                    tagger.dash(style::dash(name));
                    area.draw(&PathElement::new(
                        vec![(x0, y), (x1, y)],
                        series_style(colour),
                    ))?;
                    tagger.dash(None);
                    name
                }
                Entry::Limit(label) => {
                    area.draw(&DashedPathElement::new(
                        vec![(x0, y), (x1, y)],
                        LIMIT_DASH.0 as i32,
                        LIMIT_DASH.1 as i32,
                        limit_style(),
                    ))?;
                    label
                }
            };
            area.draw(&Text::new(label.to_owned(), (x1 + PAD, y), font.clone()))?;
        }
        Ok(())
    })();
    tagger.clear();
    drawn
}
