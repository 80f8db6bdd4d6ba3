//! The settings of the Table I campaign (`experiments/table1.toml`): strict
//! TOML, every field documented with its default, checked by
//! [`Table1Settings::validate`].

use std::path::{Path, PathBuf};

use aphri_sim::PulseTrainSettings;
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::settings::{non_negative, parse_settings, positive, round_nano};

/// The whole `table1.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table1Settings {
    /// The base scenario: a scenario file (relative to `table1.toml`) or an
    /// inline scenario table. Required.
    pub scenario: BaseScenario,
    /// The pulse train (its amplitude is swept).
    #[serde(default)]
    pub pulses: PulseSettings,
    /// The amplitudes and the bisection's resolution.
    #[serde(default)]
    pub amplitudes: AmplitudeSettings,
    /// When a run is stable.
    #[serde(default)]
    pub criteria: Criteria,
    /// The plant variants; every scheme runs on each. Default: `ideal`
    /// (rotors ideal) and `lag` (rotor lag, suffix `+lag`), joint stops on.
    #[serde(default = "default_variants")]
    pub variants: Vec<Variant>,
    /// The schemes (the table's columns), in the table's order. Required, not empty.
    pub schemes: Vec<Scheme>,
    /// One scheme rerun with other solvers. Default none.
    #[serde(default)]
    pub solver_check: Option<SolverCheck>,
    /// The shortened campaign of `--quick`.
    #[serde(default)]
    pub quick: QuickSettings,
    /// Which columns the report sets beside the paper's.
    #[serde(default)]
    pub report: ReportSettings,
    /// What is written besides the tables.
    #[serde(default)]
    pub output: OutputSettings,
    /// The quasi-static capacity table.
    #[serde(default)]
    pub quasi_static: QuasiStaticSettings,
}

/// `[quasi_static]`: the table of the largest steady push each attitude
/// rule holds inside the input bounds (`crate::studies::table1::quasi_static`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuasiStaticSettings {
    /// The thrust-vectoring rule's largest tilt, rad: the schemes'
    /// `max_tilt`. Default 0.35.
    pub vectoring_max_tilt: f64,
    /// Spacing of the tilts tried, deg. Default 0.1.
    pub step_deg: f64,
}

impl Default for QuasiStaticSettings {
    fn default() -> Self {
        Self {
            vectoring_max_tilt: 0.35,
            step_deg: 0.1,
        }
    }
}

/// `scenario`: a path or an inline table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BaseScenario {
    /// A scenario file, relative to the settings file.
    File(PathBuf),
    /// A scenario written in place (`[scenario]`); its relative paths
    /// resolve against the settings file's directory.
    Inline(toml::Table),
}

/// `[pulses]`: the train of force pulses at the EE.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PulseSettings {
    /// Number of pulses. Default 5.
    pub count: usize,
    /// Duration of one pulse, s. Default 1.
    pub width: f64,
    /// Pause between pulses, s. Default 1.
    pub gap: f64,
    /// Onset of the first pulse, s. Default 1.
    pub start: f64,
    /// Direction of the force, world frame. Default `[1, 0, 0]` (x_W).
    pub direction: [f64; 3],
    /// Raised-cosine ramp of each edge, s. Default 0 (sharp edges).
    pub edge: f64,
    /// The run ends this long after the last pulse, s. Default 5.
    pub settle: f64,
}

impl Default for PulseSettings {
    fn default() -> Self {
        Self {
            count: 5,
            width: 1.0,
            gap: 1.0,
            start: 1.0,
            direction: [1.0, 0.0, 0.0],
            edge: 0.0,
            settle: 5.0,
        }
    }
}

impl PulseSettings {
    /// The end of the last pulse, s.
    pub fn end(&self) -> f64 {
        self.start + self.count as f64 * self.width + self.count.saturating_sub(1) as f64 * self.gap
    }

    /// The run's duration: the end of the last pulse plus `settle`, s.
    pub fn duration(&self) -> f64 {
        self.end() + self.settle
    }

    /// The simulator's pulse train at `amplitude`, N.
    pub fn train(&self, amplitude: f64) -> PulseTrainSettings {
        PulseTrainSettings {
            amplitude,
            direction: self.direction,
            start: self.start,
            width: self.width,
            gap: self.gap,
            count: self.count,
            edge: self.edge,
        }
    }
}

/// `[amplitudes]`: the swept amplitudes `from, from + step, ..., to`, N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AmplitudeSettings {
    /// First amplitude, N. Default 5.
    pub from: f64,
    /// Last amplitude, N (included). Default 30.
    pub to: f64,
    /// Step, N. Default 1.
    pub step: f64,
    /// The bisection stops when the limit is known to this, N. Default 0.1.
    pub resolution: f64,
    /// When the first amplitude fails, bisect between this (assumed
    /// stable, not run) and it, N. Default none: the limit is then
    /// "below the first amplitude".
    pub floor: Option<f64>,
}

impl Default for AmplitudeSettings {
    fn default() -> Self {
        Self {
            from: 5.0,
            to: 30.0,
            step: 1.0,
            resolution: 0.1,
            floor: None,
        }
    }
}

impl AmplitudeSettings {
    /// The grid, each value rounded to 1e-9 N (so 0.1-steps print as such).
    pub fn grid(&self) -> Vec<f64> {
        let n = ((self.to - self.from) / self.step + 1e-9).floor() as usize;
        (0..=n)
            .map(|i| round_nano(self.from + i as f64 * self.step))
            .collect()
    }
}

/// `[criteria]`: a run is stable when it completed (the state stayed
/// finite and the base tilt under `max_tilt_deg` throughout) and, over the
/// last `window` seconds, the EE stayed within `max_position_error` and
/// `max_orientation_error` of the desired pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Criteria {
    /// Largest base tilt, deg (also the simulator's stop bound). Default 60.
    pub max_tilt_deg: f64,
    /// The final window, s. Default 1.
    pub window: f64,
    /// Largest EE position error to the desired pose in the window, m. Default 0.01.
    pub max_position_error: f64,
    /// Largest EE orientation error (angle of `R_d' R`) in the window, rad. Default 0.05.
    pub max_orientation_error: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Self {
            max_tilt_deg: 60.0,
            window: 1.0,
            max_position_error: 0.01,
            max_orientation_error: 0.05,
        }
    }
}

/// `[[variants]]`: a plant variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Its name (`ideal`, `lag`). Required.
    pub name: String,
    /// Appended to every scheme's name on this variant (`+lag`). Default empty.
    #[serde(default)]
    pub suffix: String,
    /// A sentence for the table's heading. Default empty.
    #[serde(default)]
    pub description: String,
    /// `plant.rotors.lag`: the manifest's first-order rotor lag. Default false.
    #[serde(default)]
    pub rotor_lag: bool,
    /// `plant.arm.joint_stops`: the arm's stops at its position limits. Default true.
    #[serde(default = "yes")]
    pub joint_stops: bool,
}

fn yes() -> bool {
    true
}

fn default_variants() -> Vec<Variant> {
    vec![
        Variant {
            name: "ideal".into(),
            suffix: String::new(),
            description: "rotors ideal, joint stops on".into(),
            rotor_lag: false,
            joint_stops: true,
        },
        Variant {
            name: "lag".into(),
            suffix: "+lag".into(),
            description: "the manifest's rotor lag, joint stops on".into(),
            rotor_lag: true,
            joint_stops: true,
        },
    ]
}

/// `[[schemes]]`: a column of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scheme {
    /// Its name (`psfl`, `joint-space`, `prioritized+guard`). Required, unique.
    pub name: String,
    /// The inner-loop solver (`controller.solver.kind`). Required.
    pub solver: String,
    /// Merged into the scenario's `[controller]` table: a table is merged
    /// key by key, except a table with a `kind` key (a tagged choice such as
    /// `formulation`), which replaces the base's. Default empty.
    #[serde(default)]
    pub controller: toml::Table,
}

/// `[solver_check]`: one scheme rerun with other solvers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverCheck {
    /// The scheme's name (without a variant suffix). Required.
    pub scheme: String,
    /// The solvers; one the build does not have (`osqp` without the
    /// feature) is skipped with a note. Required.
    pub solvers: Vec<String>,
    /// The variants it runs on. Default: all.
    #[serde(default)]
    pub variants: Option<Vec<String>>,
}

/// `[quick]`: what `--quick` changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuickSettings {
    /// The amplitudes, N, increasing. Default `[5, 8, 12]`.
    pub amplitudes: Vec<f64>,
    /// Number of pulses. Default 2.
    pub count: usize,
    /// Pulse width, s. Default 0.5.
    pub width: f64,
    /// Pause between pulses, s. Default 0.5.
    pub gap: f64,
    /// Time after the last pulse, s. Default 2.
    pub settle: f64,
    /// Bisection resolution, N. Default 1.
    pub resolution: f64,
}

impl Default for QuickSettings {
    fn default() -> Self {
        Self {
            amplitudes: vec![5.0, 8.0, 12.0],
            count: 2,
            width: 0.5,
            gap: 0.5,
            settle: 2.0,
            resolution: 1.0,
        }
    }
}

/// `[report]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReportSettings {
    /// Our scheme set beside the paper's PSFL column. Default `psfl`.
    pub paper_psfl: String,
    /// Our scheme set beside the paper's QP column (the paper's own
    /// scheme, eq. 9). Default `joint-space`.
    pub paper_qp: String,
    /// The variant of the comparison with the paper. Default `ideal`.
    pub paper_variant: String,
    /// Below this max `e_E' e_E` tracking counts as exact. Default 1e-6.
    pub exact: f64,
    /// What the parts of the schemes' names mean: a base name (`psfl`,
    /// `joint-space`) or a modifier (`+guard`); every scheme's name must be
    /// a base name followed by modifiers of this list (a variant's suffix is
    /// explained by its description). The report's glossary. Default empty:
    /// no glossary, the names unchecked.
    pub glossary: Vec<GlossaryEntry>,
}

/// `[[report.glossary]]`: one part of the schemes' names and its meaning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GlossaryEntry {
    /// The name (`joint-space`) or the modifier with its `+` (`+tv`).
    pub name: String,
    /// What it means, one line of markdown.
    pub meaning: String,
}

impl Default for ReportSettings {
    fn default() -> Self {
        Self {
            paper_psfl: "psfl".into(),
            paper_qp: "joint-space".into(),
            paper_variant: "ideal".into(),
            exact: 1e-6,
            glossary: Vec::new(),
        }
    }
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSettings {
    /// Write `runs/<scheme>@<solver>/<force>/summary.json` for every run
    /// (these hold wall times, unlike the tables). Default true.
    pub runs: bool,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self { runs: true }
    }
}

/// The campaign as run: the full one or `--quick`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The pulse train.
    pub pulses: PulseSettings,
    /// The amplitudes, N, increasing.
    pub amplitudes: Vec<f64>,
    /// The bisection's resolution, N.
    pub resolution: f64,
    /// Below the first amplitude, assumed stable (`amplitudes.floor`), N.
    pub floor: Option<f64>,
}

impl Table1Settings {
    /// Reads, parses and checks a settings file.
    pub fn from_file(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::io(path, e))?;
        Self::from_str(&text, path)
    }

    /// Parses and checks settings text; `file` names it in messages.
    pub fn from_str(text: &str, file: &Path) -> Result<Self, ExperimentError> {
        parse_settings(text, file, Self::validate)
    }

    /// The first part of the scheme name `name` (its base name, then each
    /// `+modifier`) without an entry in `report.glossary`; none when every
    /// part has one or there is no glossary.
    pub fn unexplained(&self, name: &str) -> Option<String> {
        let g = &self.report.glossary;
        if g.is_empty() {
            return None;
        }
        let mut parts = name.split('+');
        let base = parts.next().unwrap_or_default().to_owned();
        std::iter::once(base)
            .chain(parts.map(|p| format!("+{p}")))
            .find(|part| !g.iter().any(|e| &e.name == part))
    }

    /// Checks the values; an error is `(key path, reason)`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let err = |k: &str, r: String| Err((k.to_owned(), r));
        positive(
            "quasi_static.vectoring_max_tilt",
            self.quasi_static.vectoring_max_tilt,
        )?;
        positive("quasi_static.step_deg", self.quasi_static.step_deg)?;
        let p = &self.pulses;
        if p.count == 0 {
            return err("pulses.count", "must be at least 1".into());
        }
        positive("pulses.width", p.width)?;
        non_negative("pulses.gap", p.gap)?;
        non_negative("pulses.start", p.start)?;
        non_negative("pulses.edge", p.edge)?;
        positive("pulses.settle", p.settle)?;
        if p.direction.iter().any(|v| !v.is_finite()) || p.direction.iter().all(|v| *v == 0.0) {
            return err(
                "pulses.direction",
                format!("must be finite and not zero, got {:?}", p.direction),
            );
        }
        let a = &self.amplitudes;
        if !a.from.is_finite() {
            return err("amplitudes.from", format!("must be finite, got {}", a.from));
        }
        positive("amplitudes.step", a.step)?;
        positive("amplitudes.resolution", a.resolution)?;
        if !(a.to.is_finite() && a.to >= a.from) {
            return err(
                "amplitudes.to",
                format!("must be finite and >= from = {}, got {}", a.from, a.to),
            );
        }
        if let Some(f) = a.floor
            && !(f.is_finite()
                && f < a.from
                && self.quick.amplitudes.first().is_none_or(|q| f < *q))
        {
            return err(
                "amplitudes.floor",
                format!("must be finite and below the first amplitude, got {f}"),
            );
        }
        let c = &self.criteria;
        positive("criteria.max_tilt_deg", c.max_tilt_deg)?;
        positive("criteria.window", c.window)?;
        positive("criteria.max_position_error", c.max_position_error)?;
        positive("criteria.max_orientation_error", c.max_orientation_error)?;
        if c.window > p.duration() {
            return err(
                "criteria.window",
                format!(
                    "must be at most the run's duration {} s, got {}",
                    p.duration(),
                    c.window
                ),
            );
        }
        if self.variants.is_empty() {
            return err("variants", "must not be empty".into());
        }
        for (i, v) in self.variants.iter().enumerate() {
            if v.name.is_empty() {
                return err(&format!("variants[{i}].name"), "must not be empty".into());
            }
            if self.variants[..i].iter().any(|w| w.name == v.name) {
                return err(
                    &format!("variants[{i}].name"),
                    format!("{:?} appears twice", v.name),
                );
            }
            if self.variants[..i].iter().any(|w| w.suffix == v.suffix) {
                return err(
                    &format!("variants[{i}].suffix"),
                    format!("{:?} is another variant's suffix too", v.suffix),
                );
            }
        }
        if self.schemes.is_empty() {
            return err("schemes", "must not be empty".into());
        }
        for (i, s) in self.schemes.iter().enumerate() {
            if s.name.is_empty() {
                return err(&format!("schemes[{i}].name"), "must not be empty".into());
            }
            if s.solver.is_empty() {
                return err(&format!("schemes[{i}].solver"), "must not be empty".into());
            }
            if self.schemes[..i].iter().any(|t| t.name == s.name) {
                return err(
                    &format!("schemes[{i}].name"),
                    format!("{:?} appears twice", s.name),
                );
            }
            if let Some(part) = self.unexplained(&s.name) {
                return err(
                    &format!("schemes[{i}].name"),
                    format!("{:?}: `{part}` has no entry in report.glossary", s.name),
                );
            }
        }
        if let Some(check) = &self.solver_check {
            if !self.schemes.iter().any(|s| s.name == check.scheme) {
                return err(
                    "solver_check.scheme",
                    format!("{:?} is not one of the schemes", check.scheme),
                );
            }
            for v in check.variants.iter().flatten() {
                if !self.variants.iter().any(|w| &w.name == v) {
                    return err(
                        "solver_check.variants",
                        format!("{v:?} is not one of the variants"),
                    );
                }
            }
        }
        let q = &self.quick;
        if q.amplitudes.is_empty() {
            return err("quick.amplitudes", "must not be empty".into());
        }
        if q.amplitudes.iter().any(|v| !v.is_finite())
            || q.amplitudes.windows(2).any(|w| w[1] <= w[0])
        {
            return err(
                "quick.amplitudes",
                format!("must be finite and increasing, got {:?}", q.amplitudes),
            );
        }
        if q.count == 0 {
            return err("quick.count", "must be at least 1".into());
        }
        positive("quick.width", q.width)?;
        non_negative("quick.gap", q.gap)?;
        positive("quick.settle", q.settle)?;
        positive("quick.resolution", q.resolution)?;
        if p.edge > 0.5 * q.width.min(p.width) {
            return err(
                "pulses.edge",
                "must be at most half of pulses.width and of quick.width".into(),
            );
        }
        if c.window > self.plan(true).pulses.duration() {
            return err(
                "criteria.window",
                "must be at most the quick run's duration".into(),
            );
        }
        if !(self.report.exact.is_finite() && self.report.exact > 0.0) {
            return err("report.exact", "must be finite and positive".into());
        }
        Ok(())
    }

    /// The campaign to run: the full one, or the quick one.
    pub fn plan(&self, quick: bool) -> Plan {
        if quick {
            let q = &self.quick;
            Plan {
                pulses: PulseSettings {
                    count: q.count,
                    width: q.width,
                    gap: q.gap,
                    settle: q.settle,
                    ..self.pulses.clone()
                },
                amplitudes: q.amplitudes.clone(),
                resolution: q.resolution,
                floor: self.amplitudes.floor,
            }
        } else {
            Plan {
                pulses: self.pulses.clone(),
                amplitudes: self.amplitudes.grid(),
                resolution: self.amplitudes.resolution,
                floor: self.amplitudes.floor,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_includes_both_ends_and_prints_clean_steps() {
        let a = AmplitudeSettings {
            from: 5.0,
            to: 6.0,
            step: 0.1,
            resolution: 0.1,
            floor: None,
        };
        let g = a.grid();
        assert_eq!(g.len(), 11);
        assert_eq!(g[3].to_string(), "5.3");
        assert_eq!(*g.last().unwrap(), 6.0);
        assert_eq!(AmplitudeSettings::default().grid().len(), 26);
    }

    #[test]
    fn the_duration_ends_settle_after_the_last_pulse() {
        let p = PulseSettings::default();
        assert_eq!(p.end(), 10.0);
        assert_eq!(p.duration(), 15.0);
    }

    #[test]
    fn an_unknown_key_names_the_line_and_the_key() {
        let text = "scenario = \"s.toml\"\n[[schemes]]\nname = \"psfl\"\nsolver = \"psfl\"\n[pulses]\ncuont = 3\n";
        let e = Table1Settings::from_str(text, Path::new("t.toml")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml:6: pulses.cuont: unknown field `cuont`, expected one of `count`, `width`, `gap`, `start`, `direction`, `edge`, `settle`"
        );
    }

    #[test]
    fn a_bad_value_names_its_line_and_key() {
        let text = "scenario = \"s.toml\"\n[[schemes]]\nname = \"psfl\"\nsolver = \"psfl\"\n[amplitudes]\nresolution = 0.0\n";
        let e = Table1Settings::from_str(text, Path::new("t.toml")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml:6: amplitudes.resolution: must be finite and positive, got 0"
        );
    }

    #[test]
    fn a_missing_key_is_named_by_its_path() {
        let text = "scenario = \"s.toml\"\n[[schemes]]\nname = \"psfl\"\nsolver = \"psfl\"\n[[schemes]]\nname = \"qp\"\n";
        let e = Table1Settings::from_str(text, Path::new("t.toml")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml:5: schemes[1].solver: required, but missing"
        );
        let e = Table1Settings::from_str("", Path::new("t.toml")).unwrap_err();
        assert_eq!(e.to_string(), "t.toml: scenario: required, but missing");
    }

    #[test]
    fn the_solver_check_must_name_a_scheme() {
        let text = "scenario = \"s.toml\"\n[[schemes]]\nname = \"psfl\"\nsolver = \"psfl\"\n[solver_check]\nscheme = \"qp\"\nsolvers = [\"clarabel\"]\n";
        let e = Table1Settings::from_str(text, Path::new("t.toml")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml:6: solver_check.scheme: \"qp\" is not one of the schemes"
        );
    }
}
