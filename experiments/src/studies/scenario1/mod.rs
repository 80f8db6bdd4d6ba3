//! Scenario 1 of the paper (Sec. IV-B, Figs. 4-8): navigation, interaction
//! and collision. The scenario file (`experiments/scenarios/scenario1.toml`)
//! holds the phases; each scheme named in `experiments/scenario1.toml` (a
//! scheme of `table1.toml`, merged in as table1 does) runs it once with the
//! paper's pushes, keeping the signals of the paper's figures, and once per
//! amplitude of the margin sweep (the pushes scaled, the limit bisected).

pub mod run;
pub mod settings;
pub mod write;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use aphri_control::interaction::region::RegionConfig;
use aphri_sim::{HumanSettings, Scenario};
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::bisect::{Limit, find_limit};
use crate::studies::table1::columns::{load_base, scheme_scenario};
use crate::studies::table1::reference::Table1Ref;

use run::{RunOutcome, Window};
use settings::{PushVariant, Scenario1Settings};

/// A scheme as run here.
#[derive(Debug, Clone)]
pub struct SchemeRun {
    /// Its name in table1.toml.
    pub name: String,
    /// Its solver.
    pub solver: String,
    /// The scenario with the scheme merged into its controller.
    pub scenario: Scenario,
}

/// A unit of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// The scheme (an index into the schemes) at the scenario's own pushes,
    /// with its signals.
    Run(usize),
    /// The scheme's margin (scheme, push variant indices): the pushes'
    /// amplitude swept and bisected.
    Margin(usize, usize),
}

/// The margin of one scheme.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarginOutcome {
    /// The scheme.
    pub scheme: String,
    /// Its solver.
    pub solver: String,
    /// The push variant's name.
    pub variant: String,
    /// The sweep's runs, by amplitude, then the bisection's in the order
    /// they ran (no signals).
    pub runs: Vec<RunOutcome>,
    /// The grid scan and the bisected limit, N.
    pub limit: Limit,
}

/// A unit's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Scenario1Result {
    /// Of [`Unit::Run`] (boxed: it holds the signals).
    Run(Box<RunOutcome>),
    /// Of [`Unit::Margin`].
    Margin(MarginOutcome),
}

/// The region as the figures draw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RegionShape {
    /// A sphere: centre, radius, m.
    Sphere([f64; 3], f64),
    /// A vertical cylinder: centre (mid-height), radius, height, m.
    Cylinder([f64; 3], f64, f64),
}

/// The study.
#[derive(Debug, Clone)]
pub struct Scenario1 {
    /// The settings.
    pub settings: Scenario1Settings,
    text: String,
    /// `--quick`.
    pub quick: bool,
    /// The schemes, in the settings' order.
    pub schemes: Vec<SchemeRun>,
    /// The scenario's phases (the last ends at the duration).
    pub windows: Vec<Window>,
    /// The index of the collision phase in the scenario's phases.
    pub collision: usize,
    /// The scenario's own push amplitude, N.
    pub amplitude: f64,
    /// The pushes' start, end of the last and count, s (local to the run).
    pub pushes: (f64, f64, usize),
    /// The interaction region, when a sphere or a cylinder.
    pub region: Option<RegionShape>,
    /// The rotor speed limits, rev/s.
    pub speed_limits: (f64, f64),
    /// The controller's thrust bounds (the first rotor's), N.
    pub thrust_bounds: (f64, f64),
}

impl Scenario1 {
    /// The scheme's scenario with the pushes at `amplitude`, N, and the
    /// variant's direction and width.
    pub fn scenario_at(
        &self,
        scheme: usize,
        amplitude: f64,
        variant: Option<&PushVariant>,
    ) -> Scenario {
        let mut scenario = self.schemes[scheme].scenario.clone();
        if let HumanSettings::Phased(p) = &mut scenario.spec.human
            && let Some(phase) = p.phases.get_mut(self.collision)
            && let HumanSettings::PulseTrain(train) = &mut phase.input
        {
            train.amplitude = amplitude;
            if let Some(v) = variant {
                if let Some(d) = v.direction {
                    train.direction = d;
                }
                if let Some(w) = v.width {
                    train.width = w;
                }
            }
        }
        scenario
    }

    fn run_at(
        &self,
        scheme: usize,
        amplitude: f64,
        variant: Option<&PushVariant>,
        signals: bool,
    ) -> Result<RunOutcome, ExperimentError> {
        let s = &self.schemes[scheme];
        run::run(
            &s.name,
            &s.solver,
            amplitude,
            &self.scenario_at(scheme, amplitude, variant),
            &self.windows,
            &self.settings.criteria,
            signals.then_some(self.settings.signals.every),
        )
        .map_err(|reason| ExperimentError::Recording {
            scheme: format!("{} [{}]", s.name, s.solver),
            force_n: amplitude,
            reason,
        })
    }
}

impl Study for Scenario1 {
    type Unit = Unit;
    type Result = Scenario1Result;

    const NAME: &'static str = "scenario1";

    /// Reads the settings at `config`, the scenario and table1's schemes.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let (settings, mut text) = Scenario1Settings::from_file(config)?;
        let cfg = |key: &str, reason: String| ExperimentError::Config {
            file: config.display().to_string(),
            line: None,
            key: key.to_owned(),
            reason,
        };
        let dir = config
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let (base, base_name, base_dir) = load_base(&settings.scenario, config)?;
        let t1 = Table1Ref::read(config, &settings.table1)?;
        let (table1, table1_path) = (&t1.settings, &t1.file);
        let mut schemes = Vec::new();
        for (i, name) in settings.schemes.iter().enumerate() {
            let (index, scheme) = table1
                .schemes
                .iter()
                .enumerate()
                .find(|(_, s)| &s.name == name)
                .ok_or_else(|| {
                    cfg(
                        &format!("schemes[{i}]"),
                        format!("{name:?} is not a scheme of {}", table1_path.display()),
                    )
                })?;
            let scenario = scheme_scenario(
                &base,
                &base_name,
                &base_dir,
                table1_path,
                index,
                scheme,
                &scheme.solver,
                name,
            )?;
            scenario
                .validate()
                .map_err(|source| ExperimentError::Scenario {
                    scheme: format!("{name} [{}]", scheme.solver),
                    source,
                })?;
            schemes.push(SchemeRun {
                name: name.clone(),
                solver: scheme.solver.clone(),
                scenario,
            });
        }
        let Some(first) = schemes.first() else {
            return Err(cfg("schemes", "must not be empty".into()));
        };
        let spec = &first.scenario.spec;
        let HumanSettings::Phased(phased) = &spec.human else {
            return Err(cfg(
                "scenario",
                format!(
                    "{base_name}: [human] must be `phased` (navigation, interaction, collision)"
                ),
            ));
        };
        let windows: Vec<Window> = phased
            .phases
            .iter()
            .map(|p| Window {
                name: p.name.clone(),
                start: p.start.min(spec.duration),
                end: p.end.min(spec.duration),
            })
            .collect();
        let collision = phased
            .phases
            .iter()
            .position(|p| p.name == settings.collision_phase)
            .ok_or_else(|| {
                cfg(
                    "collision_phase",
                    format!(
                        "{:?} is not a phase of {base_name}",
                        settings.collision_phase
                    ),
                )
            })?;
        let phase = &phased.phases[collision];
        let HumanSettings::PulseTrain(train) = &phase.input else {
            return Err(cfg(
                "collision_phase",
                format!(
                    "the phase {:?} of {base_name} must have a pulse-train input",
                    phase.name
                ),
            ));
        };
        let push_start = phase.start + train.start;
        let push_end = |width: f64| {
            push_start
                + train.count as f64 * width
                + train.count.saturating_sub(1) as f64 * train.gap
        };
        for (i, v) in settings.margin.variants.iter().enumerate() {
            let end = push_end(v.width.unwrap_or(train.width));
            if end + settings.criteria.window > spec.duration {
                return Err(cfg(
                    &format!("margin.variants[{i}].width"),
                    format!(
                        "the last push ends at {end} s: the final window of {} s must fit in the run's {} s after it",
                        settings.criteria.window, spec.duration
                    ),
                ));
            }
            if 2.0 * train.edge > v.width.unwrap_or(train.width) {
                return Err(cfg(
                    &format!("margin.variants[{i}].width"),
                    format!("must be at least twice the pushes' edge, {} s", train.edge),
                ));
            }
        }
        let push_end = push_end(train.width);
        let region = match spec.controller.supervisor.region {
            RegionConfig::Sphere { center, radius } => Some(RegionShape::Sphere(center, radius)),
            RegionConfig::Cylinder {
                center,
                radius,
                height,
            } => Some(RegionShape::Cylinder(center, radius, height)),
            _ => None,
        };
        let model = first
            .scenario
            .load_model()
            .map_err(|source| ExperimentError::Scenario {
                scheme: first.name.clone(),
                source,
            })?;
        let p = model.rotor_params();
        if let crate::studies::table1::settings::BaseScenario::File(f) = &settings.scenario {
            let path = dir.join(f);
            let scenario_text =
                std::fs::read_to_string(&path).map_err(|e| ExperimentError::io(&path, e))?;
            // The scenario's numbers produce results too: fingerprint and
            // copy them with the settings (as comments, so that the file
            // stays this settings file).
            let _ = write!(text, "\n# The scenario file {} as read:\n", f.display());
            for line in scenario_text.lines() {
                let _ = writeln!(text, "#| {line}");
            }
        }
        Ok(Self {
            amplitude: train.amplitude,
            pushes: (push_start, push_end, train.count),
            windows,
            collision,
            region,
            speed_limits: (p.speed_min, p.speed_max),
            thrust_bounds: (p.thrust_min(), p.thrust_max()),
            settings,
            text,
            quick,
            schemes,
        })
    }

    fn units(&self) -> Vec<Unit> {
        let n = self.schemes.len();
        let v = self.settings.margin.variants.len();
        (0..n)
            .map(Unit::Run)
            .chain((0..n).flat_map(|i| (0..v).map(move |j| Unit::Margin(i, j))))
            .collect()
    }

    fn run_unit(&self, unit: &Unit) -> Result<Scenario1Result, ExperimentError> {
        match *unit {
            Unit::Run(i) => Ok(Scenario1Result::Run(Box::new(self.run_at(
                i,
                self.amplitude,
                None,
                true,
            )?))),
            Unit::Margin(i, j) => {
                let (amplitudes, resolution) = self.settings.margin(self.quick);
                let variant = self.settings.margin.variants.get(j);
                let mut runs = Vec::new();
                let limit = find_limit(&amplitudes, resolution, None, |a| {
                    let r = self.run_at(i, a, variant, false)?;
                    let stable = r.verdict.stable;
                    runs.push(r);
                    Ok::<_, ExperimentError>(stable)
                })?;
                let s = &self.schemes[i];
                Ok(Scenario1Result::Margin(MarginOutcome {
                    scheme: s.name.clone(),
                    solver: s.solver.clone(),
                    variant: variant.map(|v| v.name.clone()).unwrap_or_default(),
                    runs,
                    limit,
                }))
            }
        }
    }

    fn write(
        &self,
        units: &[Unit],
        results: &[Scenario1Result],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        write::write(self, units, results, out)
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
}
