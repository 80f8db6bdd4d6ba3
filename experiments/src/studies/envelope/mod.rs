//! The stability envelope: Table I's limit search repeated along many push
//! directions, over the horizontal circle and a vertical half-circle, for
//! a few of Table I's schemes (settings: `experiments/envelope.toml`).
//!
//! A unit is one scheme along one direction: a limit search
//! ([`run::Search`]) with Table I's pulse train pointed that way.

pub mod run;
pub mod settings;

use std::fmt::Write;
use std::path::{Path, PathBuf};

use aphri_plot::{Axis, Figure as _, Polar, Series};
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::framework::section::Figure;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::tables::{self, CsvText};
use crate::studies::table1::columns::{Column, columns};
use crate::studies::table1::reference::Table1Ref;
use crate::studies::table1::run::run;
use crate::studies::table1::settings::{Criteria, Plan};
use run::Search;
use settings::EnvelopeSettings;

/// A plane of directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PlaneKind {
    /// The x_W-y_W plane; the angle is the azimuth from +x_W towards +y_W.
    Horizontal,
    /// The x_W-z_W plane, +x_W side; the angle is the elevation above x_W.
    Vertical,
}

impl PlaneKind {
    /// `horizontal` / `vertical`.
    pub fn name(&self) -> &'static str {
        match self {
            PlaneKind::Horizontal => "horizontal",
            PlaneKind::Vertical => "vertical",
        }
    }

    /// What the angle is.
    pub fn angle(&self) -> &'static str {
        match self {
            PlaneKind::Horizontal => "azimuth from +x_W towards +y_W",
            PlaneKind::Vertical => "elevation from +x_W towards +z_W",
        }
    }

    /// The angles of `count` directions, degrees.
    pub fn angles(&self, count: usize) -> Vec<f64> {
        match (self, count) {
            (_, 0) => Vec::new(),
            (PlaneKind::Horizontal, n) => (0..n).map(|k| 360.0 * k as f64 / n as f64).collect(),
            (PlaneKind::Vertical, 1) => vec![0.0],
            (PlaneKind::Vertical, n) => (0..n)
                .map(|k| -90.0 + 180.0 * k as f64 / (n - 1) as f64)
                .collect(),
        }
    }

    /// The unit vector at `angle` degrees, components rounded to 1e-12.
    pub fn direction(&self, angle: f64) -> [f64; 3] {
        let (c, s) = (angle.to_radians().cos(), angle.to_radians().sin());
        let r = |v: f64| (v * 1e12).round() / 1e12;
        match self {
            PlaneKind::Horizontal => [r(c), r(s), 0.0],
            PlaneKind::Vertical => [r(c), 0.0, r(s)],
        }
    }
}

/// One unit: a scheme along a direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// The plane.
    pub plane: PlaneKind,
    /// The direction's angle in its plane, deg.
    pub angle_deg: f64,
    /// The push's direction, world frame, unit.
    pub direction: [f64; 3],
    /// Index of the scheme among the study's.
    pub scheme: usize,
}

/// One amplitude tried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// The amplitude, N.
    pub force_n: f64,
    /// The verdict.
    pub stable: bool,
    /// Why it is unstable (empty when stable).
    pub reason: String,
}

/// A unit's result: the limit along the direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectionLimit {
    /// The limit, N (none: the first amplitude failed and there is no floor).
    pub limit_n: Option<f64>,
    /// The smallest amplitude found unstable, N (none: stable up to the cap).
    pub failure_n: Option<f64>,
    /// The runs, in order.
    pub probes: Vec<Probe>,
}

impl DirectionLimit {
    /// Why the run at the smallest unstable amplitude failed.
    pub fn failure_reason(&self) -> &str {
        self.failure_n
            .and_then(|f| self.probes.iter().find(|p| p.force_n == f && !p.stable))
            .map_or("", |p| p.reason.as_str())
    }
}

/// The envelope study, loaded.
#[derive(Debug)]
pub struct Envelope {
    quick: bool,
    settings: EnvelopeSettings,
    columns: Vec<Column>,
    plan: Plan,
    criteria: Criteria,
    search: Search,
    text: String,
}

impl Envelope {
    /// The schemes' names, in order.
    pub fn schemes(&self) -> Vec<&str> {
        self.columns
            .iter()
            .map(|c| c.base_scheme.as_str())
            .collect()
    }

    fn counts(&self) -> [(PlaneKind, usize); 2] {
        let (h, v) = if self.quick {
            (self.settings.quick.horizontal, self.settings.quick.vertical)
        } else {
            (self.settings.horizontal.count, self.settings.vertical.count)
        };
        [(PlaneKind::Horizontal, h), (PlaneKind::Vertical, v)]
    }
}

/// The columns of the settings' schemes on its variant, in its order.
fn select(
    all: &[Column],
    settings: &EnvelopeSettings,
    config: &Path,
) -> Result<Vec<Column>, ExperimentError> {
    settings
        .schemes
        .iter()
        .enumerate()
        .map(|(i, name)| {
            all.iter()
                .find(|c| {
                    !c.solver_check && c.base_scheme == *name && c.variant == settings.variant
                })
                .cloned()
                .ok_or_else(|| ExperimentError::Config {
                    file: config.display().to_string(),
                    line: None,
                    key: format!("schemes[{i}]"),
                    reason: format!(
                        "{name:?} is not a scheme of {} on the variant {:?}",
                        settings.table1.display(),
                        settings.variant
                    ),
                })
        })
        .collect()
}

/// The direction's limit as text ([`crate::shared::tables::limit_text`]).
pub fn limit_text(r: &DirectionLimit, from: f64) -> String {
    tables::limit_text(r.limit_n, r.failure_n, from)
}

/// The header of `envelope.csv`.
pub const ENVELOPE_HEADER: &str = "plane,angle_deg,direction_x,direction_y,direction_z,scheme,limit_n,failure_n,runs,failure_reason";
/// The header of `weakest.csv`.
pub const WEAKEST_HEADER: &str = "scheme,limit_n,plane,angle_deg";

impl Study for Envelope {
    type Unit = Unit;
    type Result = DirectionLimit;

    const NAME: &'static str = "envelope";

    /// Reads `config` and the Table I settings it names; `quick`: the
    /// `[quick]` directions with Table I's `[quick]` pulse train and
    /// resolution.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(config).map_err(|e| ExperimentError::io(config, e))?;
        let settings = EnvelopeSettings::from_str(&text, config)?;
        let t1 = Table1Ref::read(config, &settings.table1)?;
        let (table1, table1_file) = (&t1.settings, &t1.file);
        let (all, _) = columns(table1, table1_file)?;
        let chosen = select(&all, &settings, config)?;
        let plan = table1.plan(quick);
        let search = Search::from_plan(&plan, table1, &settings.search);
        let text = t1.record("envelope", quick, &text, &settings.table1);
        Ok(Self {
            quick,
            settings,
            columns: chosen,
            plan,
            criteria: table1.criteria.clone(),
            search,
            text,
        })
    }

    fn units(&self) -> Vec<Unit> {
        let mut out = Vec::new();
        for (plane, count) in self.counts() {
            for angle_deg in plane.angles(count) {
                for scheme in 0..self.columns.len() {
                    out.push(Unit {
                        plane,
                        angle_deg,
                        direction: plane.direction(angle_deg),
                        scheme,
                    });
                }
            }
        }
        out
    }

    fn run_unit(&self, unit: &Unit) -> Result<DirectionLimit, ExperimentError> {
        let column = &self.columns[unit.scheme];
        let mut pulses = self.plan.pulses.clone();
        pulses.direction = unit.direction;
        let mut probes = Vec::new();
        let found = self.search.run(|a| {
            let (row, _) = run(column, &pulses, a, &self.criteria)?;
            probes.push(Probe {
                force_n: a,
                stable: row.stable,
                reason: row.reason,
            });
            Ok::<_, ExperimentError>(row.stable)
        })?;
        Ok(DirectionLimit {
            limit_n: found.limit,
            failure_n: found.failure,
            probes,
        })
    }

    fn write(
        &self,
        units: &[Unit],
        results: &[DirectionLimit],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        let schemes = self.schemes();
        let from = self.search.from;
        let pairs: Vec<(&Unit, &DirectionLimit)> = units.iter().zip(results).collect();
        // envelope.csv
        let mut csv = CsvText::new(ENVELOPE_HEADER);
        for (u, r) in &pairs {
            let d = u.direction;
            csv.row(&[
                &u.plane.name(),
                &u.angle_deg,
                &format_args!("{:.6}", d[0]),
                &format_args!("{:.6}", d[1]),
                &format_args!("{:.6}", d[2]),
                &schemes[u.scheme],
                &opt(r.limit_n),
                &opt(r.failure_n),
                &r.probes.len(),
                &r.failure_reason(),
            ]);
        }
        // The weakest and the strongest directions per scheme. A missing
        // limit (no stable amplitude) counts as below every found one.
        let value = |r: &DirectionLimit| r.limit_n.unwrap_or(f64::NEG_INFINITY);
        let tie = 0.5 * self.search.resolution;
        let mut weakest_csv = CsvText::new(WEAKEST_HEADER);
        let mut summary = String::from(
            "| scheme | weakest limit (N) | weakest direction(s) | strongest limit (N) | \
             strongest direction(s) | along +x_W (N) | runs |\n|---|---:|---|---:|---|---:|---:|\n",
        );
        for (s, name) in schemes.iter().enumerate() {
            let mine: Vec<&(&Unit, &DirectionLimit)> =
                pairs.iter().filter(|(u, _)| u.scheme == s).collect();
            let Some(lo) = mine.iter().map(|(_, r)| value(r)).reduce(f64::min) else {
                continue;
            };
            let hi = mine
                .iter()
                .map(|(_, r)| value(r))
                .fold(f64::NEG_INFINITY, f64::max);
            let at = |target: f64| -> Vec<&(&Unit, &DirectionLimit)> {
                mine.iter()
                    .copied()
                    .filter(|(_, r)| (value(r) - target).abs() <= tie || value(r) == target)
                    .collect()
            };
            let weakest = at(lo);
            let strongest = at(hi);
            for (u, r) in &weakest {
                weakest_csv.row(&[&name, &opt(r.limit_n), &u.plane.name(), &u.angle_deg]);
            }
            let list = |v: &[&(&Unit, &DirectionLimit)]| {
                v.iter()
                    .map(|(u, _)| format!("{} {}°", u.plane.name(), u.angle_deg))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let along_x = mine
                .iter()
                .find(|(u, _)| u.direction == [1.0, 0.0, 0.0])
                .map_or("-".to_owned(), |(_, r)| limit_text(r, from));
            let runs: usize = mine.iter().map(|(_, r)| r.probes.len()).sum();
            let _ = writeln!(
                summary,
                "| {name} | {} | {} | {} | {} | {along_x} | {runs} |",
                limit_text(weakest[0].1, from),
                list(&weakest),
                limit_text(strongest[0].1, from),
                list(&strongest),
            );
        }
        // Per-plane tables and figures.
        let mut tables = String::new();
        let mut figures = Vec::new();
        for (plane, _) in self.counts() {
            let rows: Vec<&(&Unit, &DirectionLimit)> =
                pairs.iter().filter(|(u, _)| u.plane == plane).collect();
            if rows.is_empty() {
                continue;
            }
            let mut angles: Vec<f64> = Vec::new();
            for (u, _) in &rows {
                if !angles.contains(&u.angle_deg) {
                    angles.push(u.angle_deg);
                }
            }
            let _ = write!(
                tables,
                "\n### {} pushes\n\n| {} (deg) |",
                title_case(plane.name()),
                plane.angle()
            );
            for name in &schemes {
                let _ = write!(tables, " {name} |");
            }
            let _ = write!(tables, "\n|---:|");
            for _ in &schemes {
                let _ = write!(tables, "---:|");
            }
            tables.push('\n');
            for a in &angles {
                let _ = write!(tables, "| {a} |");
                for s in 0..schemes.len() {
                    let cell = rows
                        .iter()
                        .find(|(u, _)| u.angle_deg == *a && u.scheme == s)
                        .map_or(String::new(), |(_, r)| limit_text(r, from));
                    let _ = write!(tables, " {cell} |");
                }
                tables.push('\n');
            }
            let mut fig = Polar::new(
                format!(
                    "Stability limit against the push direction, {} plane",
                    plane.name()
                ),
                Axis::new("limit", "N"),
                plane.angle(),
            );
            if plane == PlaneKind::Vertical {
                fig = fig.sector(-90.0, 90.0);
                fig.spoke_step = 15.0;
            }
            for (s, name) in schemes.iter().enumerate() {
                let (x, y): (Vec<f64>, Vec<f64>) = rows
                    .iter()
                    .filter(|(u, _)| u.scheme == s)
                    .map(|(u, r)| (u.angle_deg, r.limit_n.unwrap_or(0.0).max(0.0)))
                    .unzip();
                fig = fig.series(Series::new(*name, x, y));
            }
            let file = format!("envelope_{}.svg", plane.name());
            std::fs::create_dir_all(out).map_err(|e| ExperimentError::io(out, e))?;
            fig.write(&out.join(&file))
                .map_err(|e| ExperimentError::Figures(e.to_string()))?;
            figures.push(Figure {
                path: PathBuf::from(&file),
                caption: format!(
                    "The stability limit of each scheme against the {} push direction ({}); \
                     a direction with no stable amplitude is drawn at 0, one stable up to {} N at {} N.",
                    plane.name(),
                    plane.angle(),
                    self.search.to,
                    self.search.to
                ),
            });
        }
        let p = &self.plan.pulses;
        let c = &self.criteria;
        let mut md = String::new();
        let _ = writeln!(md, "## Stability envelope\n");
        let _ = writeln!(
            md,
            "{} run. Table I's train of {} pulses of {} s, {} s apart (runs of {} s), pointed along \
             each direction; stable as in Table I (tilt under {} deg, EE within {} m and {} rad over \
             the last {} s). Per scheme and direction the limit is searched by a bracket rising from \
             {} N in steps of {} N growing {}-fold, capped at {} N, then bisection to {} N between the \
             last stable bracket amplitude and the first failure{}. The search assumes one change \
             of verdict inside that bracket.\n",
            if self.quick { "Quick" } else { "Full" },
            p.count,
            p.width,
            p.gap,
            p.duration(),
            c.max_tilt_deg,
            c.max_position_error,
            c.max_orientation_error,
            c.window,
            self.search.from,
            self.search.first_step,
            self.search.growth,
            self.search.to,
            self.search.resolution,
            match self.search.floor {
                Some(f) => format!(" (from {f} N, assumed stable, when the first fails)"),
                None => String::new(),
            }
        );
        for f in &figures {
            let _ = writeln!(md, "![{}]({})\n", f.caption, f.path.display());
        }
        let _ = writeln!(
            md,
            "### Weakest and strongest direction per scheme\n\n{summary}"
        );
        md.push_str(&tables);
        let files = [
            ("envelope.csv", csv.finish()),
            ("weakest.csv", weakest_csv.finish()),
            ("envelope.md", md.clone()),
        ];
        let written = crate::shared::files::write_each(out, files)?;
        Ok(Section {
            markdown: md,
            figures,
            files: written,
            ..Default::default()
        })
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

fn title_case(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_planes_directions_are_unit_and_in_their_plane() {
        let h = PlaneKind::Horizontal.angles(24);
        assert_eq!(h.len(), 24);
        assert_eq!((h[0], h[6]), (0.0, 90.0));
        let v = PlaneKind::Vertical.angles(25);
        assert_eq!((v[0], v[12], v[24]), (-90.0, 0.0, 90.0));
        assert_eq!(PlaneKind::Horizontal.direction(90.0), [0.0, 1.0, 0.0]);
        assert_eq!(PlaneKind::Vertical.direction(-90.0), [0.0, 0.0, -1.0]);
        assert_eq!(PlaneKind::Vertical.direction(0.0), [1.0, 0.0, 0.0]);
        assert!(PlaneKind::Vertical.angles(0).is_empty());
        assert_eq!(PlaneKind::Vertical.angles(1), [0.0]);
    }
}
