//! What a study wrote: its report section, its figures, its lines of the
//! report's "Key results" box and its glossary.

use std::fmt::Write;
use std::path::PathBuf;

/// A figure a study wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Its file, relative to the output directory.
    pub path: PathBuf,
    /// One line on what it shows.
    pub caption: String,
}

/// Appends the markdown list of `figures` to `md`, a line each:
/// `- [path](path): caption`.
pub fn figure_list(md: &mut String, figures: &[Figure]) {
    for f in figures {
        let path = f.path.display();
        let _ = writeln!(md, "- [{path}]({path}): {}", f.caption);
    }
}

/// What a study wrote: its report section and its figures (paths relative
/// to the study's output directory).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Section {
    /// The section's markdown, headed by `## <title>` (the report adds
    /// nothing to it but the figure paths' prefix).
    pub markdown: String,
    /// The figures, in the order the section shows them.
    pub figures: Vec<Figure>,
    /// The files written (tables, settings), relative to the output directory.
    pub files: Vec<PathBuf>,
    /// The study's lines of the report's "Key results" box, from its results.
    pub key_results: Vec<KeyResult>,
    /// The scheme names it defines and what each means (name, meaning).
    pub glossary: Vec<(String, String)>,
}

/// What a line of the report's "Key results" box is about: the report
/// shows one line per topic, in this order, and says when no study of the
/// run gave it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// The best scheme's Table I limit against PSFL's, and the paper's ratio.
    TableI,
    /// Table I on the plant with rotor lag.
    LagPlant,
    /// The paper's own QP scheme (its eq. 9) in our Table I.
    PaperQp,
    /// The limits on the perturbed plants (the mismatch study).
    Mismatch,
}

impl Topic {
    /// Every topic, in the box's order.
    pub const ALL: [Topic; 4] = [
        Topic::TableI,
        Topic::LagPlant,
        Topic::PaperQp,
        Topic::Mismatch,
    ];

    /// The line's lead-in.
    pub fn title(&self) -> &'static str {
        match self {
            Topic::TableI => "Table I",
            Topic::LagPlant => "Lag plant",
            Topic::PaperQp => "The paper's QP",
            Topic::Mismatch => "Mismatch",
        }
    }

    /// The study that gives it.
    pub fn study(&self) -> &'static str {
        match self {
            Topic::TableI | Topic::LagPlant | Topic::PaperQp => "table1",
            Topic::Mismatch => "mismatch",
        }
    }
}

/// One line of the "Key results" box.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyResult {
    /// What it is about.
    pub topic: Topic,
    /// The line, computed from the study's results (markdown, links
    /// relative to the study's folder).
    pub text: String,
}
