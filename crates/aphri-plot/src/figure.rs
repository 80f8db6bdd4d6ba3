//! What every figure does: render to an SVG string and to a file.

use std::cell::RefCell;
use std::io;
use std::path::Path;
use std::rc::Rc;

use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, DrawingAreaErrorKind, IntoDrawingArea};

use crate::error::PlotError;
use crate::svg::{TaggedSvg, Tagger};

/// A figure: rendered as an SVG document.
pub trait Figure {
    /// The SVG document.
    fn to_svg(&self) -> Result<String, PlotError>;

    /// Writes the SVG document to `path` (its directory must exist).
    fn write(&self, path: &Path) -> Result<(), PlotError> {
        let svg = self.to_svg()?;
        std::fs::write(path, svg).map_err(|e| PlotError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    }
}

/// The colour of grid lines.
pub(crate) const GRID: plotters::style::RGBColor = plotters::style::RGBColor(225, 225, 225);

/// The drawing area of a figure's whole canvas.
pub(crate) type Canvas = DrawingArea<TaggedSvg, Shift>;

/// plotters' error while drawing.
pub(crate) type DrawError = DrawingAreaErrorKind<io::Error>;

/// Renders a `size` px document with `draw`; a drawing error names `title`.
pub(crate) fn render(
    title: &str,
    size: (u32, u32),
    draw: impl FnOnce(&Canvas, &Tagger) -> Result<(), DrawError>,
) -> Result<String, PlotError> {
    let out = Rc::new(RefCell::new(String::new()));
    let tagger = Tagger::default();
    let drawn = {
        let canvas = TaggedSvg::new(size, Rc::clone(&out), tagger.clone()).into_drawing_area();
        draw(&canvas, &tagger).and_then(|()| canvas.present())
    };
    drawn.map_err(|e| PlotError::Draw {
        figure: title.to_owned(),
        reason: e.to_string(),
    })?;
    Ok(out.take())
}

/// Checks a figure's title.
pub(crate) fn check_title(title: &str) -> Result<(), PlotError> {
    if title.trim().is_empty() {
        return Err(PlotError::invalid(title, "the figure has no title"));
    }
    Ok(())
}

/// `[lo, hi]` widened by `pad` of its span on each side. A span below
/// `1e-6` of the largest magnitude (rounding noise on a constant) is first
/// widened to that, and a span of zero at zero to `1e-3`.
pub(crate) fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let floor = 1e-6 * lo.abs().max(hi.abs());
    let (lo, hi) = if hi - lo > floor {
        (lo, hi)
    } else {
        let mid = 0.5 * (lo + hi);
        let half = if floor > 0.0 { 0.5 * floor } else { 0.5e-3 };
        (mid - half, mid + half)
    };
    let span = hi - lo;
    (lo - pad * span, hi + pad * span)
}

/// A tick label of a linear axis spanning `span`: zero as `0`; decimals
/// for the span between `1e-3` and `1e5`; outside, scientific notation with
/// the digits the span needs.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let mag = v.abs();
    if mag <= 1e-9 * span {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&mag) {
        let digits = ((mag / span).log10().ceil() + 1.0).clamp(1.0, 8.0) as usize;
        return format!("{v:.digits$e}");
    }
    let decimals = (2.0 - span.log10().floor()).clamp(0.0, 12.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_tell_the_ticks_apart() {
        assert_eq!(tick_label(0.25, 1.0), "0.25");
        assert_eq!(tick_label(1e-17, 1.0), "0");
        assert_eq!(tick_label(2.0, 10.0), "2");
        assert_eq!(tick_label(6e-15, 7e-15), "6.0e-15");
        assert_eq!(tick_label(1.5e6, 1e6), "1.50e6");
        let (lo, hi) = padded(0.462, 0.462 + 1e-16, 0.0);
        assert!(hi - lo >= 0.462e-6 * 0.999);
        assert_ne!(tick_label(lo, hi - lo), tick_label(hi, hi - lo));
    }
}
