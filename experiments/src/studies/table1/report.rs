//! Table I's part of `REPORT.md`: its section (the table, the limits, the
//! paper's Table I beside ours and a reading of the results whose every
//! number comes from the run), its key results and its glossary.

use std::fmt::Write;

use crate::framework::section::{Figure, figure_list};
use crate::framework::section::{KeyResult, Topic};
use crate::shared::tables::amplitude_list;
use crate::studies::table1::campaign::{Campaign, ColumnResult, Table1Results};
use crate::studies::table1::paper;
use crate::studies::table1::quasi_static::{Capacity, capacities_md};
use crate::studies::table1::settings::{ReportSettings, Table1Settings};
use crate::studies::table1::tables::{cell, limit_text, table1_md, variant_columns};

/// What the names of `settings`' schemes mean: its glossary, then each
/// variant's suffix with the variant's description.
pub fn table1_glossary(settings: &Table1Settings) -> Vec<(String, String)> {
    let g = settings
        .report
        .glossary
        .iter()
        .map(|e| (e.name.clone(), e.meaning.clone()));
    let v = settings
        .variants
        .iter()
        .filter(|v| !v.suffix.is_empty())
        .map(|v| {
            (
                v.suffix.clone(),
                format!("on the plant `{}`: {}", v.name, v.description),
            )
        });
    g.chain(v).collect()
}

/// `name limit N`, or that the run has no such column.
fn limit_of(c: Option<&ColumnResult>, r: &Table1Results, what: &str) -> String {
    match c {
        Some(c) => format!("`{}` {} N", c.scheme, limit_text(c, &r.amplitudes)),
        None => format!("no {what} column in this run"),
    }
}

/// Table I's lines of the "Key results" box, from this run's results.
pub fn table1_key_results(r: &Table1Results, s: &ReportSettings) -> Vec<KeyResult> {
    let paper_ratio = paper::QP_LIMIT_N / paper::PSFL_LIMIT_N;
    let quick = if r.quick {
        " (quick run: a coarse grid and bisection)"
    } else {
        ""
    };
    let lim = |c: Option<&ColumnResult>| c.and_then(|c| c.limit.limit);
    let v = &s.paper_variant;
    let psfl = main_column(r, &s.paper_psfl, v);
    let best = best_qp(r, v, &s.paper_psfl);
    let qp = main_column(r, &s.paper_qp, v);
    let mut out = vec![KeyResult {
        topic: Topic::TableI,
        text: format!(
            "plant `{v}`{quick}: the best QP scheme {} against {}: ratio {} (the paper: its QP {} N, \
             its PSFL {} N, ratio {paper_ratio:.2}).",
            limit_of(best, r, "QP"),
            limit_of(psfl, r, "PSFL"),
            ratio(lim(best), lim(psfl)),
            paper::QP_LIMIT_N,
            paper::PSFL_LIMIT_N,
        ),
    }];
    let lagged: Vec<String> = r
        .variants
        .iter()
        .filter(|w| w.rotor_lag)
        .map(|w| {
            let psfl = main_column(r, &s.paper_psfl, &w.name);
            let best = best_qp(r, &w.name, &s.paper_psfl);
            format!(
                "plant `{}` ({}): the best QP scheme {} against {}: ratio {}",
                w.name,
                w.description,
                limit_of(best, r, "QP"),
                limit_of(psfl, r, "PSFL"),
                ratio(lim(best), lim(psfl))
            )
        })
        .collect();
    out.push(KeyResult {
        topic: Topic::LagPlant,
        text: if lagged.is_empty() {
            "not run (no plant variant of this run has rotor lag)".to_owned()
        } else {
            format!("{}{quick}.", lagged.join("; "))
        },
    });
    out.push(KeyResult {
        topic: Topic::PaperQp,
        text: format!(
            "plant `{v}`: {} against {}: ratio {} (the paper: {paper_ratio:.2}).",
            limit_of(qp, r, "paper's QP"),
            limit_of(psfl, r, "PSFL"),
            ratio(lim(qp), lim(psfl)),
        ),
    });
    out
}

/// The Table I section: the table, the limits, the paper's Table I beside
/// ours, the reading and the figures (links relative to the study's folder).
pub fn table1_section(
    table1: &Campaign,
    settings: &ReportSettings,
    figures: &[Figure],
    quasi_static: &[Capacity],
    step_deg: f64,
) -> String {
    let r = &table1.results;
    let mut out = String::new();
    out.push_str(&table1_md(r, "##"));
    let _ = writeln!(
        out,
        "{} simulations. The settings that produced every number: `settings.toml`; every run: \
         [table1.csv](table1.csv), [bisection.csv](bisection.csv), `results.json`.\n",
        r.runs()
    );
    limits(&mut out, r);
    let _ = writeln!(out, "### The quasi-static picture\n");
    out.push_str(&capacities_md(quasi_static, r.pulses.direction, step_deg));
    out.push('\n');
    beside_paper(&mut out, r, settings);
    reading(&mut out, r, settings);
    let _ = writeln!(out, "### Figures\n");
    if figures.is_empty() {
        let _ = writeln!(out, "None in the quick campaign.\n");
    }
    figure_list(&mut out, figures);
    out
}

fn limits(out: &mut String, r: &Table1Results) {
    let _ = writeln!(out, "### Limits\n");
    let _ = writeln!(
        out,
        "| scheme | solver | variant | limit (N) | first failure (N) | stable above the first failure (N) | bisection runs |\n|---|---|---|---:|---:|---|---:|"
    );
    for c in &r.columns {
        let above = &c.limit.scan.stable_above_failure;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            c.scheme,
            c.solver,
            c.variant,
            limit_text(c, &r.amplitudes),
            c.limit
                .scan
                .first_failure
                .map(|f| f.to_string())
                .unwrap_or_else(|| "none".into()),
            amplitude_list(above),
            c.bisection.len()
        );
    }
    out.push('\n');
}

fn main_column<'a>(r: &'a Table1Results, base: &str, variant: &str) -> Option<&'a ColumnResult> {
    r.columns
        .iter()
        .find(|c| c.base_scheme == base && c.variant == variant && !c.solver_check)
}

/// The QP column of `variant` with the highest limit (the first on a tie),
/// PSFL and the solver check left out.
fn best_qp<'a>(r: &'a Table1Results, variant: &'a str, psfl: &str) -> Option<&'a ColumnResult> {
    let mut best: Option<&ColumnResult> = None;
    for c in variant_columns(r, variant) {
        if c.solver_check || c.base_scheme == psfl {
            continue;
        }
        let key = |c: &ColumnResult| c.limit.limit.unwrap_or(f64::NEG_INFINITY);
        if best.is_none_or(|b| key(c) > key(b)) {
            best = Some(c);
        }
    }
    best
}

fn at(c: Option<&ColumnResult>, force: f64) -> String {
    c.and_then(|c| c.grid.iter().find(|g| g.force_n == force))
        .map(cell)
        .unwrap_or_else(|| "not run".into())
}

fn beside_paper(out: &mut String, r: &Table1Results, s: &ReportSettings) {
    let v = &s.paper_variant;
    let psfl = main_column(r, &s.paper_psfl, v);
    let qp = main_column(r, &s.paper_qp, v);
    let best = best_qp(r, v, &s.paper_psfl);
    let name = |c: Option<&ColumnResult>| c.map(|c| c.scheme.clone()).unwrap_or("-".into());
    let _ = writeln!(out, "### The paper's Table I beside ours\n");
    let _ = writeln!(
        out,
        "The paper's numbers are quoted from its Table I (its platform, not ours: the shape is \
         what compares). Ours: plant variant `{v}`; `{}` is the paper's own QP scheme, `{}` our \
         QP scheme with the highest limit.\n",
        name(qp),
        name(best)
    );
    let _ = writeln!(
        out,
        "| force | paper: PSFL | paper: QP | ours: {} | ours: {} | ours: {} |\n|---:|---:|---:|---:|---:|---:|",
        name(psfl),
        name(qp),
        name(best)
    );
    for row in paper::TABLE_I {
        let _ = writeln!(
            out,
            "| {} N | {:.1} | {:.1} | {} | {} | {} |",
            row.force_n,
            row.psfl,
            row.qp,
            at(psfl, row.force_n),
            at(qp, row.force_n),
            at(best, row.force_n)
        );
    }
    let (f, p, q) = paper::TABLE_I_LAST;
    let lim = |c: Option<&ColumnResult>| {
        c.map(|c| format!("limit {} N", limit_text(c, &r.amplitudes)))
            .unwrap_or("-".into())
    };
    let _ = writeln!(
        out,
        "| {f} | {p} | {q} | {} | {} | {} |\n",
        lim(psfl),
        lim(qp),
        lim(best)
    );
}

fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:.2}", a / b),
        _ => "undefined".into(),
    }
}

fn reading(out: &mut String, r: &Table1Results, s: &ReportSettings) {
    let _ = writeln!(out, "### Reading\n");
    let _ = writeln!(
        out,
        "Generated from this run's results. The paper: PSFL stable up to {} N, its QP up to {} N \
         (ratio {:.2}).\n",
        paper::PSFL_LIMIT_N,
        paper::QP_LIMIT_N,
        paper::QP_LIMIT_N / paper::PSFL_LIMIT_N
    );
    for v in &r.variants {
        let cols: Vec<&ColumnResult> = variant_columns(r, &v.name).collect();
        if cols.is_empty() {
            continue;
        }
        let _ = writeln!(out, "Plant `{}`:\n", v.name);
        // Exact tracking: the amplitudes up to which every column is exact.
        let mut exact_to = None;
        for (i, a) in r.amplitudes.iter().enumerate() {
            if cols.iter().all(|c| {
                c.grid
                    .get(i)
                    .is_some_and(|g| g.stable && g.max_sq_error < s.exact)
            }) {
                exact_to = Some(*a);
            } else {
                break;
            }
        }
        match exact_to {
            Some(a) => {
                let _ = writeln!(
                    out,
                    "- Every scheme tracks exactly (max e_E'e_E under {:e}) up to {a} N.",
                    s.exact
                );
            }
            None => {
                let first: Vec<_> = cols.iter().filter_map(|c| c.grid.first()).collect();
                let unstable = first.iter().filter(|g| !g.stable).count();
                let worst = first
                    .iter()
                    .filter(|g| g.stable)
                    .map(|g| g.max_sq_error)
                    .fold(0.0_f64, f64::max);
                let _ = writeln!(
                    out,
                    "- Tracking is not exact at the first amplitude, {} N: {unstable} of {} schemes \
                     are unstable there; the largest max e_E'e_E of the stable ones is {worst:.2e}.",
                    r.amplitudes.first().copied().unwrap_or(f64::NAN),
                    first.len()
                );
            }
        }
        let psfl = main_column(r, &s.paper_psfl, &v.name);
        let best = best_qp(r, &v.name, &s.paper_psfl);
        let lim = |c: Option<&ColumnResult>| {
            c.map(|c| limit_text(c, &r.amplitudes))
                .unwrap_or("-".into())
        };
        if let (Some(p), Some(b)) = (psfl, best) {
            let _ = writeln!(
                out,
                "- Limits: {} {} N; the best QP scheme, {}, {} N: ratio {} (the paper: {:.2}).",
                p.scheme,
                lim(psfl),
                b.scheme,
                lim(best),
                ratio(b.limit.limit, p.limit.limit),
                paper::QP_LIMIT_N / paper::PSFL_LIMIT_N
            );
        }
        if let Some(q) = main_column(r, &s.paper_qp, &v.name) {
            let _ = writeln!(
                out,
                "- The paper's scheme, {}: limit {} N.",
                q.scheme,
                lim(Some(q))
            );
        }
        if let Some(p) = psfl {
            let (mut both, mut lower) = (0, 0);
            for c in &cols {
                if c.solver_check || c.base_scheme == s.paper_psfl {
                    continue;
                }
                for (g, h) in c.grid.iter().zip(&p.grid) {
                    if g.stable && h.stable && h.max_sq_error >= s.exact {
                        both += 1;
                        lower += usize::from(g.max_sq_error <= h.max_sq_error);
                    }
                }
            }
            if both == 0 {
                let _ = writeln!(
                    out,
                    "- No amplitude of the grid where a QP scheme and {} are both stable and {} \
                     does not track exactly: no error to compare.",
                    p.scheme, p.scheme
                );
            } else {
                let _ = writeln!(
                    out,
                    "- Where a QP scheme and {} are both stable and {} does not track exactly: the \
                     QP error is at most {}'s in {lower} of {both} (scheme, amplitude) pairs.",
                    p.scheme, p.scheme, p.scheme
                );
            }
        }
        let odd: Vec<String> = cols
            .iter()
            .filter(|c| !c.limit.scan.stable_above_failure.is_empty())
            .map(|c| {
                format!(
                    "{} (fails at {} N, stable again at {} N)",
                    c.label,
                    c.limit.scan.first_failure.unwrap_or(f64::NAN),
                    amplitude_list(&c.limit.scan.stable_above_failure)
                )
            })
            .collect();
        if odd.is_empty() {
            let _ = writeln!(
                out,
                "- Stability is monotone in the amplitude for every scheme."
            );
        } else {
            let _ = writeln!(out, "- Not monotone: {}.", odd.join("; "));
        }
        for c in cols.iter().filter(|c| c.solver_check) {
            let Some(m) = cols
                .iter()
                .find(|m| !m.solver_check && m.base_scheme == c.base_scheme)
            else {
                continue;
            };
            let (mut agree, mut both, mut rel) = (0, 0, 0.0_f64);
            for (g, h) in c.grid.iter().zip(&m.grid) {
                agree += usize::from(g.stable == h.stable);
                if g.stable && h.stable {
                    both += 1;
                    let d =
                        (g.max_sq_error - h.max_sq_error).abs() / h.max_sq_error.abs().max(s.exact);
                    rel = rel.max(d);
                }
            }
            let errors = if both == 0 {
                "no amplitude of the grid is stable for both".to_owned()
            } else {
                format!(
                    "max e_E'e_E differs by at most {rel:.2e} (relative) at the {both} amplitudes stable for both"
                )
            };
            let _ = writeln!(
                out,
                "- Solver check, {} with {} against {}: same verdict at {agree} of {} amplitudes, \
                 {errors}; limits {} and {} N.",
                c.scheme,
                c.solver,
                m.solver,
                c.grid.len(),
                lim(Some(c)),
                lim(Some(m))
            );
        }
        out.push('\n');
    }
}
