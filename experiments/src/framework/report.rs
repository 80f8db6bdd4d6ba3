//! `REPORT.md`: the "Key results" box, the glossary, how the report was
//! made, a table of contents and each study's section.

use std::fmt::Write;
use std::path::Path;

use crate::framework::section::{Section, Topic};

/// What the report says about how it was made.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// Wall time of the whole command, s.
    pub wall_time_s: f64,
    /// Threads of the rayon pool.
    pub threads: usize,
    /// The command line.
    pub command: String,
}

/// One study's part of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    /// The study's folder under the report's directory (its name).
    pub folder: String,
    /// What the study wrote; its links are relative to its folder.
    pub section: Section,
    /// Wall time of the study (its runs and its outputs), s.
    pub wall_time_s: f64,
    /// Its number of units.
    pub units: usize,
}

/// `REPORT.md`: the "Key results" box and the glossary of the scheme
/// names, then how it was made, a table of contents and each study's
/// section with its links made relative to the report's directory. `out`
/// is the report's directory: a figure a study names that is not there is
/// reported missing.
pub fn report(studies: &[StudyReport], info: &RunInfo, quick: bool, out_dir: &Path) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# aphri: reproduction report\n");
    key_results(&mut out, studies, out_dir);
    glossary(&mut out, studies);
    let _ = writeln!(out, "## How this report was made\n");
    let _ = writeln!(
        out,
        "`{}`: {} run of {} studies, {:.1} s of wall time on {} thread{}.\n",
        info.command,
        if quick { "quick (`--quick`)" } else { "full" },
        studies.len(),
        info.wall_time_s,
        info.threads,
        if info.threads == 1 { "" } else { "s" },
    );
    let _ = writeln!(
        out,
        "| study | units | wall time (s) | settings |\n|---|---:|---:|---|"
    );
    for s in studies {
        let _ = writeln!(
            out,
            "| [{0}]({0}/) | {1} | {2:.1} | `{0}/settings.toml` |",
            s.folder, s.units, s.wall_time_s
        );
    }
    let _ = writeln!(out, "\n## Contents\n");
    for s in studies {
        let title = s
            .section
            .markdown
            .lines()
            .next()
            .unwrap_or_default()
            .trim_start_matches('#')
            .trim();
        let _ = writeln!(out, "- [{title}](#{})", slug(title));
    }
    out.push('\n');
    for s in studies {
        out.push_str(&relink(&s.section.markdown, &s.folder));
        if !s.section.markdown.ends_with('\n') {
            out.push('\n');
        }
        out.push('\n');
    }
    out
}

/// The "Key results" box: one line per [`Topic`] from the study that gives
/// it (or that it was not run), then where the figures are.
fn key_results(out: &mut String, studies: &[StudyReport], out_dir: &Path) {
    let _ = writeln!(out, "## Key results\n");
    for topic in Topic::ALL {
        let given = studies.iter().find_map(|s| {
            s.section
                .key_results
                .iter()
                .find(|k| k.topic == topic)
                .map(|k| relink(&k.text, &s.folder))
        });
        let text = given.unwrap_or_else(|| {
            if studies.iter().any(|s| s.folder == topic.study()) {
                format!("the `{}` study gave no result on this", topic.study())
            } else {
                format!("not run (the `{}` study is not in this run)", topic.study())
            }
        });
        let _ = writeln!(out, "> - **{}**: {text}", topic.title());
    }
    let mut parts = Vec::new();
    let mut missing = Vec::new();
    for s in studies {
        if s.section.figures.is_empty() {
            parts.push(format!("[{0}/]({0}/) none", s.folder));
            continue;
        }
        let names: Vec<String> = s
            .section
            .figures
            .iter()
            .map(|f| {
                let path = format!("{}/{}", s.folder, f.path.display());
                if !out_dir.join(&path).is_file() {
                    missing.push(path.clone());
                }
                format!("[{}]({path})", f.path.display())
            })
            .collect();
        parts.push(format!("[{0}/]({0}/) {1}", s.folder, names.join(", ")));
    }
    let missing = if missing.is_empty() {
        "none missing".to_owned()
    } else {
        format!("MISSING (named but not written): {}", missing.join(", "))
    };
    let _ = writeln!(
        out,
        "> - **Figures**: in each study's folder, {missing}: {}.\n",
        if parts.is_empty() {
            "no study was run".to_owned()
        } else {
            parts.join("; ")
        }
    );
}

/// The glossary: every scheme name part the studies define, once, in the
/// order they come.
fn glossary(out: &mut String, studies: &[StudyReport]) {
    let _ = writeln!(out, "## Glossary of the scheme names\n");
    let mut seen: Vec<&str> = Vec::new();
    for (name, meaning) in studies.iter().flat_map(|s| &s.section.glossary) {
        if seen.contains(&name.as_str()) {
            continue;
        }
        seen.push(name);
        let _ = writeln!(out, "- `{name}`: {meaning}");
    }
    if seen.is_empty() {
        let _ = writeln!(
            out,
            "No study of this run defines scheme names (the `table1` study holds the glossary)."
        );
    }
    out.push('\n');
}

/// The anchor a markdown renderer (GitHub, mdBook) gives a heading: lower
/// case, spaces to `-`, only alphanumerics, `-` and `_` kept.
pub fn slug(heading: &str) -> String {
    heading
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c.to_ascii_lowercase()),
            _ => None,
        })
        .collect()
}

/// `markdown` with every relative link target `](path)` prefixed by
/// `folder/` (absolute paths, anchors and URLs unchanged).
pub fn relink(markdown: &str, folder: &str) -> String {
    let mut out = String::with_capacity(markdown.len());
    let mut rest = markdown;
    while let Some(i) = rest.find("](") {
        let (head, tail) = rest.split_at(i + 2);
        out.push_str(head);
        let target = &tail[..tail.find(')').unwrap_or(tail.len())];
        let absolute = target.starts_with('#') || target.starts_with('/') || target.contains("://");
        if !absolute {
            out.push_str(folder);
            out.push('/');
        }
        rest = tail;
    }
    out.push_str(rest);
    out
}
