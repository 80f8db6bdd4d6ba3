//! `REPORT.md` and Table I's max-error figure from a quick Table I run: the
//! report opens with the "Key results" box (five lines computed from the
//! run's results, saying what was not run and which figure is missing) and
//! the glossary of every scheme name before any table; the figure draws a
//! panel per scheme family with no colour twice in a panel, its legends
//! inside the figure and log ticks over the whole data range.
#![allow(clippy::unwrap_used)]

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use aphri_experiments::framework::report::{RunInfo, StudyReport, report};
use aphri_experiments::framework::study::{run_units, write_all};
use aphri_experiments::studies::table1::tables::limit_text;
use aphri_experiments::{ColumnResult, Section, Study, Table1Study};
use aphri_testkit::svg::{self, Element};
use common::out_dir;

/// The quick Table I run, once for every test: its folder's parent, the
/// study, its results and its section.
fn quick() -> &'static (PathBuf, Table1Study, Vec<ColumnResult>, Section) {
    static RUN: OnceLock<(PathBuf, Table1Study, Vec<ColumnResult>, Section)> = OnceLock::new();
    RUN.get_or_init(|| {
        let root = out_dir("report-quick");
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("table1.toml");
        let study = Table1Study::load(&config, true).unwrap();
        let units = study.units();
        let all: Vec<usize> = (0..units.len()).collect();
        let results = run_units(&study, &units, &all, false).unwrap();
        let section = write_all(&study, &units, &results, &root.join("table1")).unwrap();
        (root, study, results, section)
    })
}

fn report_of(out: &Path) -> String {
    let (_, study, _, section) = quick();
    let studies = [StudyReport {
        folder: "table1".into(),
        section: section.clone(),
        wall_time_s: 1.0,
        units: study.units().len(),
    }];
    let info = RunInfo {
        wall_time_s: 1.0,
        threads: 1,
        command: "reproduce --quick".into(),
    };
    report(&studies, &info, true, out)
}

/// The best main QP column of `variant` (the first on a tie) and PSFL's.
fn best_and_psfl<'a>(
    results: &'a [ColumnResult],
    variant: &str,
) -> (&'a ColumnResult, &'a ColumnResult) {
    let main = || {
        results
            .iter()
            .filter(move |c| c.variant == variant && !c.solver_check)
    };
    let key = |c: &ColumnResult| c.limit.limit.unwrap_or(f64::NEG_INFINITY);
    let mut best: Option<&ColumnResult> = None;
    for c in main().filter(|c| c.base_scheme != "psfl") {
        if best.is_none_or(|b| key(c) > key(b)) {
            best = Some(c);
        }
    }
    let psfl = main().find(|c| c.base_scheme == "psfl").unwrap();
    (best.unwrap(), psfl)
}

#[test]
fn the_report_opens_with_the_key_results_and_the_glossary() {
    let (root, study, results, _) = quick();
    let md = report_of(root);
    let lines: Vec<&str> = md.lines().collect();
    let headings: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].starts_with("## "))
        .collect();
    assert_eq!(lines[headings[0]], "## Key results", "{md}");
    assert_eq!(lines[headings[1]], "## Glossary of the scheme names");
    // Five lines, in their order, then a blank line.
    let key: Vec<&str> = lines[headings[0] + 1..headings[1]]
        .iter()
        .copied()
        .filter(|l| !l.is_empty())
        .collect();
    let titles = [
        "Table I",
        "Lag plant",
        "The paper's QP",
        "Mismatch",
        "Figures",
    ];
    assert_eq!(key.len(), 5, "{key:#?}");
    for (line, title) in key.iter().zip(titles) {
        assert!(line.starts_with(&format!("> - **{title}**: ")), "{line}");
    }
    // Computed from this run: the best scheme's limit, PSFL's, the ratio.
    for (line, variant) in [(key[0], "ideal"), (key[1], "lag")] {
        let (best, psfl) = best_and_psfl(results, variant);
        let amplitudes = &study.plan.amplitudes;
        for c in [best, psfl] {
            let limit = format!("`{}` {} N", c.scheme, limit_text(c, amplitudes));
            assert!(line.contains(&limit), "{limit} not in {line}");
        }
        if let (Some(b), Some(p)) = (best.limit.limit, psfl.limit.limit) {
            let ratio = format!("ratio {:.2}", b / p);
            assert!(line.contains(&ratio), "{ratio} not in {line}");
        }
    }
    assert!(key[0].contains("the paper: its QP 25 N, its PSFL 9 N, ratio 2.78"));
    let qp = results
        .iter()
        .find(|c| c.scheme == "joint-space" && c.variant == "ideal")
        .unwrap();
    assert!(key[2].contains(&format!(
        "`joint-space` {} N",
        limit_text(qp, &study.plan.amplitudes)
    )));
    // What was not run says so; every figure named is there.
    assert!(key[3].contains("not run"), "{}", key[3]);
    assert!(key[4].contains("[max_error_ideal.svg](table1/max_error_ideal.svg)"));
    assert!(key[4].contains("none missing"), "{}", key[4]);
    // The glossary: every part of every scheme's name, before any table.
    let first_table = lines.iter().position(|l| l.starts_with('|')).unwrap();
    assert!(
        headings[2] <= first_table,
        "a table before the glossary ends"
    );
    let glossary = &lines[headings[1]..headings[2]];
    for c in results {
        let mut parts = c.scheme.split('+');
        let base = parts.next().unwrap().to_owned();
        for part in std::iter::once(base).chain(parts.map(|p| format!("+{p}"))) {
            assert!(
                glossary
                    .iter()
                    .any(|l| l.starts_with(&format!("- `{part}`: "))),
                "`{part}` of {} not in the glossary",
                c.scheme
            );
        }
    }
    // A figure named but not written is reported missing.
    let empty = out_dir("report-missing");
    let md = report_of(&empty);
    assert!(
        md.contains("MISSING (named but not written): table1/max_error_ideal.svg"),
        "{md}"
    );
}

fn num(e: &Element, key: &str) -> f64 {
    e.attr(key).unwrap().parse().unwrap()
}

#[test]
fn the_max_error_figure_has_a_panel_per_family_its_legends_inside_and_ticks_over_the_range() {
    let (root, _, results, _) = quick();
    let path = root.join("table1").join("max_error_ideal.svg");
    let el = svg::read(&path);
    let (w, h) = (num(&el[0], "width"), num(&el[0], "height"));
    let family = |name: &str| name.split(['+', ' ']).next().unwrap().to_owned();
    // The series drawn, with their strokes, grouped by family.
    let mut families: Vec<(String, Vec<(String, String)>)> = Vec::new();
    for e in el.iter().filter(|e| e.attr("class") == Some("series")) {
        let name = e.attr("data-name").unwrap().to_owned();
        // A line's colour is its stroke, a single point's dot its fill.
        let stroke = match e.name.as_str() {
            "circle" => e.attr("fill"),
            _ => e.attr("stroke"),
        };
        let stroke = stroke.unwrap().to_owned();
        match families.iter_mut().find(|(f, _)| *f == family(&name)) {
            Some((_, s)) => s.push((name, stroke)),
            None => families.push((family(&name), vec![(name, stroke)])),
        }
    }
    let stable: Vec<&ColumnResult> = results
        .iter()
        .filter(|c| c.variant == "ideal" && c.grid.iter().any(|g| g.stable))
        .collect();
    assert_eq!(
        families.iter().map(|(_, s)| s.len()).sum::<usize>(),
        stable.len()
    );
    for (f, series) in &families {
        for (i, (name, stroke)) in series.iter().enumerate() {
            assert!(
                series[..i].iter().all(|(_, s)| s != stroke),
                "{name} has the colour {stroke} of another series of panel {f}: {series:?}"
            );
        }
    }
    // A legend box per panel, inside the figure, its labels inside it.
    let boxes: Vec<_> = el
        .iter()
        .filter(|e| e.attr("class") == Some("legend") && e.name == "rect")
        .collect();
    assert_eq!(boxes.len(), families.len());
    for b in &boxes {
        let (x, y, bw, bh) = (num(b, "x"), num(b, "y"), num(b, "width"), num(b, "height"));
        assert!(x >= 0.0 && y >= 0.0 && x + bw <= w && y + bh <= h);
        for t in el
            .iter()
            .filter(|e| e.attr("class") == Some("legend") && e.name == "text")
        {
            let (tx, ty) = (num(t, "x"), num(t, "y"));
            if ty < y || ty > y + bh {
                continue;
            }
            assert!(!t.text.is_empty(), "{:?} has no text", t.attributes);
            let chars = t.text.chars().count() as f64;
            assert!(
                tx + 0.62 * 14.0 * chars <= x + bw,
                "{:?} overflows",
                t.attributes
            );
        }
    }
    // The log ticks reach within 5 decades (the figure's tick step at
    // most) of the smallest and the largest value drawn.
    let values: Vec<f64> = stable
        .iter()
        .flat_map(|c| c.grid.iter().filter(|g| g.stable))
        .map(|g| g.max_sq_error.max(1e-30))
        .collect();
    let ticks: Vec<f64> = el
        .iter()
        .filter(|e| e.name == "text" && e.attr("class").is_none())
        .map(|e| e.text.as_str())
        .filter(|t| t.contains('e'))
        .filter_map(|t| t.parse::<f64>().ok())
        .collect();
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(min(&ticks) <= min(&values) * 1e5, "ticks {ticks:?}");
    assert!(max(&ticks) >= max(&values) / 1e5, "ticks {ticks:?}");
}

#[test]
fn a_scheme_name_the_glossary_does_not_explain_is_refused_naming_it() {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("table1.toml");
    let text = std::fs::read_to_string(&config).unwrap();
    let bad = format!("{text}\n[[schemes]]\nname = \"joint-space+foo\"\nsolver = \"active-set\"\n");
    let e = aphri_experiments::Table1Settings::from_str(&bad, &config)
        .unwrap_err()
        .to_string();
    assert!(e.contains("table1.toml"), "{e}");
    assert!(e.contains("schemes["), "{e}");
    assert!(
        e.contains("\"joint-space+foo\": `+foo` has no entry in report.glossary"),
        "{e}"
    );
    // The settings as they are explain every name.
    aphri_experiments::Table1Settings::from_str(&text, &config).unwrap();
}
