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

/// `[lo, hi]` widened by `pad` of its span on each side; a span of zero
/// becomes one of `1e-3 (1 + |lo|)` about the value.
pub(crate) fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let span = hi - lo;
    if span <= 0.0 {
        let half = 0.5e-3 * (1.0 + lo.abs());
        return (lo - half, hi + half);
    }
    (lo - pad * span, hi + pad * span)
}

/// A tick label of a linear axis spanning `span`: zero as `0`, decimals for
/// the span, scientific notation for very small or large numbers.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span {
        return "0".into();
    }
    if span < 1e-3 || v.abs() >= 1e5 {
        return format!("{v:.2e}");
    }
    let decimals = (2.0 - span.log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}
