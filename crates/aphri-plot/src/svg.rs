//! The SVG backend of every figure: plotters' own, element by element,
//! with a `class` (and the series' name as `data-name`) on what belongs to
//! a series, a limit line, a phase, the region or the legend, so that a
//! test or a script can find them in the file.

use std::cell::RefCell;
use std::io;
use std::rc::Rc;

use plotters::prelude::SVGBackend;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// The `class` attribute of drawn elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// The line of a series.
    Series,
    /// A dashed limit line.
    Limit,
    /// The shading or the name of a phase.
    Phase,
    /// The interaction region's outline.
    Region,
    /// The legend box, its samples and labels.
    Legend,
    /// A cell of a heat map (`data-name` = `row / column`).
    Cell,
}

impl Class {
    /// The attribute's value.
    pub fn as_str(&self) -> &'static str {
        match self {
            Class::Series => "series",
            Class::Limit => "limit",
            Class::Phase => "phase",
            Class::Region => "region",
            Class::Legend => "legend",
            Class::Cell => "cell",
        }
    }
}

/// What the elements drawn next are tagged with (shared between the figure
/// code and the backend, which plotters owns while it draws): a class and
/// a name, and a dash (`stroke-dasharray`) the backend cannot draw itself.
#[derive(Debug, Clone, Default)]
pub(crate) struct Tagger(Rc<RefCell<Tag>>);

#[derive(Debug, Default)]
struct Tag {
    class: Option<(Class, String)>,
    dash: Option<(u32, u32)>,
}

impl Tagger {
    /// Tags what is drawn next with `class` and `name` (none when empty).
    pub(crate) fn set(&self, class: Class, name: &str) {
        self.0.borrow_mut().class = Some((class, name.to_owned()));
    }

    /// Dashes the lines drawn next (`stroke-dasharray`), until [`Tagger::clear`].
    pub(crate) fn dash(&self, dash: Option<(u32, u32)>) {
        self.0.borrow_mut().dash = dash;
    }

    /// Draws untagged and solid from now on.
    pub(crate) fn clear(&self) {
        *self.0.borrow_mut() = Tag::default();
    }

    fn attributes(&self) -> String {
        let tag = self.0.borrow();
        let mut out = match &tag.class {
            None => String::new(),
            Some((class, name)) if name.is_empty() => format!(" class=\"{}\"", class.as_str()),
            Some((class, name)) => {
                format!(
                    " class=\"{}\" data-name=\"{}\"",
                    class.as_str(),
                    escape(name)
                )
            }
        };
        if let Some((on, off)) = tag.dash {
            out.push_str(&format!(" stroke-dasharray=\"{on} {off}\""));
        }
        out
    }
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// An SVG document in memory, drawn through plotters' `SVGBackend`.
pub(crate) struct TaggedSvg {
    size: (u32, u32),
    out: Rc<RefCell<String>>,
    tagger: Tagger,
    closed: bool,
}

type Result<T = ()> = std::result::Result<T, DrawingErrorKind<io::Error>>;

impl TaggedSvg {
    /// A document of `size` px writing into `out`, tagged by `tagger`.
    pub(crate) fn new(size: (u32, u32), out: Rc<RefCell<String>>, tagger: Tagger) -> Self {
        out.borrow_mut().push_str(&format!(
            "<svg width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" xmlns=\"http://www.w3.org/2000/svg\">\n",
            size.0, size.1
        ));
        Self {
            size,
            out,
            tagger,
            closed: false,
        }
    }

    /// Draws with a fresh `SVGBackend` and appends its elements, tagged.
    fn element(&mut self, draw: impl FnOnce(&mut SVGBackend<'_>) -> Result) -> Result {
        let mut doc = String::new();
        {
            let mut svg = SVGBackend::with_string(&mut doc, self.size);
            draw(&mut svg)?;
            svg.present()?;
        }
        // `doc` is the `<svg ...>` line, the elements, `</svg>`.
        let body = doc.split_once('\n').map_or("", |(_, b)| b);
        let body = body.strip_suffix("</svg>\n").unwrap_or(body);
        let attributes = self.tagger.attributes();
        let mut out = self.out.borrow_mut();
        for line in body.split_inclusive('\n') {
            match line.find(' ') {
                Some(at)
                    if line.starts_with('<')
                        && !line.starts_with("</")
                        && !attributes.is_empty() =>
                {
                    out.push_str(&line[..at]);
                    out.push_str(&attributes);
                    out.push_str(&line[at..]);
                }
                _ => out.push_str(line),
            }
        }
        Ok(())
    }
}

impl DrawingBackend for TaggedSvg {
    type ErrorType = io::Error;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> Result {
        Ok(())
    }

    fn present(&mut self) -> Result {
        if !self.closed {
            self.out.borrow_mut().push_str("</svg>\n");
            self.closed = true;
        }
        Ok(())
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result {
        self.element(|b| b.draw_pixel(point, color))
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result {
        self.element(|b| b.draw_line(from, to, style))
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result {
        self.element(|b| b.draw_rect(upper_left, bottom_right, style, fill))
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result {
        self.element(|b| b.draw_path(path, style))
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result {
        self.element(|b| b.draw_circle(center, radius, style, fill))
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result {
        self.element(|b| b.fill_polygon(vert, style))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result {
        self.element(|b| b.draw_text(text, style, pos))
    }
}
