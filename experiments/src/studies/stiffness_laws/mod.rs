//! `stiffness_laws`: a hand drags the EE out of the interaction region and
//! lets go, for every stiffness law x spring anchor x region shape; the
//! restoring force against the distance, the return time, the overshoot,
//! the peak force the person feels, and the passivity audit: the integral
//! of the power the supervisor reports for the stiffness variation
//! (`injected_power[W]` of the recording), each run that injects energy
//! flagged.

mod figures;
mod run;
pub mod settings;
mod write;

use std::path::Path;

use aphri_control::Choice;
use aphri_control::interaction::supervisor::{AnchorMode, SupervisorSettings};
use aphri_sim::{HandSettings, HumanSettings, Scenario, Waypoint, WaypointSettings};
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::settings::scenario_beside;
use crate::shared::verdict::stop_reason;
pub use run::{Trace, energy_trapezoid};
pub use settings::{Settings, anchor_name};

/// The study's name (binary, output folder).
pub const NAME: &str = "stiffness_laws";

/// One run: indices into the settings' laws and regions, and an anchor.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// Index into `laws`.
    pub law: usize,
    /// The anchor mode.
    pub anchor: AnchorMode,
    /// Index into `regions`.
    pub region: usize,
    /// Index into `paths`.
    pub path: usize,
}

/// What one drag-and-release gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The law's name.
    pub law: String,
    /// The anchor mode's name.
    pub anchor: String,
    /// The region's name.
    pub region: String,
    /// The hand path's name.
    pub path: String,
    /// Whether the run completed (no divergence).
    pub completed: bool,
    /// Why it stopped early (empty when completed).
    pub reason: String,
    /// Largest hand force over the run, N.
    pub peak_hand_force_n: f64,
    /// Largest signed distance of the EE outside the region, m.
    pub max_distance_m: f64,
    /// The EE's signed distance when the hand lets go, m.
    pub release_distance_m: Option<f64>,
    /// The spring force of the admittance filter when the hand lets go, N.
    pub release_force_n: Option<f64>,
    /// From the release until the EE's signed distance is at most
    /// `metrics.return_distance`, s (none: not within the run).
    pub return_time_s: Option<f64>,
    /// Largest excursion past the final EE position, opposite to where the
    /// EE was released from, m.
    pub overshoot_m: Option<f64>,
    /// The EE's signed distance at the end, m.
    pub final_distance_m: Option<f64>,
    /// The integral of the reported power, J (trapezoid at the control rate).
    pub energy_j: f64,
    /// The reference's signed distance at the end, m.
    pub final_reference_distance_m: f64,
    /// What a conservative edge spring of the law still holds at the end
    /// beyond its true potential, `G(d) = int_0^d K'(s) s^2 / 2 ds` at the
    /// reference's final distance (zero inside), J.
    pub stored_j: f64,
    /// `energy_j - stored_j`: the energy injected over the cycle, J.
    pub cycle_energy_j: f64,
    /// The integral of its positive part, J.
    pub energy_positive_j: f64,
    /// The integral of its magnitude, J.
    pub energy_abs_j: f64,
    /// The audit's tolerance for this run, J.
    pub tolerance_j: f64,
    /// `cycle_energy_j > tolerance_j`: the stiffness variation injected energy.
    pub injects: bool,
    /// The largest reported power, W.
    pub peak_power_w: f64,
    /// The figures' traces.
    pub trace: Trace,
}

/// The study.
#[derive(Debug)]
pub struct StiffnessLaws {
    settings: Settings,
    text: String,
    base: Scenario,
    quick: bool,
    laws: Vec<usize>,
    regions: Vec<usize>,
    anchors: Vec<AnchorMode>,
    settle: f64,
}

impl StiffnessLaws {
    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Whether this is the `--quick` study.
    pub fn quick(&self) -> bool {
        self.quick
    }

    /// The run's duration, s.
    pub fn duration(&self) -> f64 {
        self.settings.drag.release + self.settle
    }

    fn label(&self, unit: &Unit) -> String {
        format!(
            "{} / {} / {} / {}",
            self.settings.laws[unit.law].name,
            anchor_name(unit.anchor),
            self.settings.regions[unit.region].name,
            self.settings.paths[unit.path].name
        )
    }

    /// The scenario of `unit`: the base with the hand, the supervisor and
    /// the duration of the study.
    pub fn scenario(&self, unit: &Unit) -> Result<Scenario, ExperimentError> {
        let d = &self.settings.drag;
        let mut scenario = self.base.clone();
        let spec = &mut scenario.spec;
        spec.duration = self.duration();
        spec.record.enabled = true;
        spec.record.every = 1;
        let waypoint = |t: f64, p: [f64; 3]| Waypoint {
            t,
            position: p,
            rpy: None,
        };
        spec.human = HumanSettings::Hand(HandSettings {
            stiffness: d.stiffness,
            damping: d.damping,
            max_force: d.max_force,
            grab: d.grab,
            release: d.release,
            target: WaypointSettings {
                relative: true,
                waypoints: self.settings.paths[unit.path]
                    .waypoints
                    .iter()
                    .map(|w| waypoint(w.t, w.position))
                    .collect(),
            },
        });
        spec.controller.supervisor = SupervisorSettings {
            region: self.settings.regions[unit.region].region.clone(),
            stiffness: Choice::Builtin(self.settings.laws[unit.law].stiffness),
            anchor: unit.anchor,
        };
        scenario
            .validate()
            .map_err(|source| ExperimentError::Scenario {
                scheme: self.label(unit),
                source,
            })?;
        Ok(scenario)
    }
}

impl Study for StiffnessLaws {
    type Unit = Unit;
    type Result = RunResult;

    const NAME: &'static str = NAME;

    /// Reads the settings and the base scenario.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let (settings, text) = Settings::from_file(config)?;
        let base = scenario_beside(config, &settings.scenario, NAME)?;
        let pick = |names: &[String], all: &[String]| -> Vec<usize> {
            all.iter()
                .enumerate()
                .filter(|(_, n)| names.contains(n))
                .map(|(i, _)| i)
                .collect()
        };
        let law_names: Vec<String> = settings.laws.iter().map(|l| l.name.clone()).collect();
        let region_names: Vec<String> = settings.regions.iter().map(|r| r.name.clone()).collect();
        let (laws, regions, anchors, settle) = if quick {
            let q = &settings.quick;
            (
                pick(&q.laws, &law_names),
                pick(&q.regions, &region_names),
                settings
                    .anchors
                    .iter()
                    .copied()
                    .filter(|a| q.anchors.contains(a))
                    .collect(),
                q.settle,
            )
        } else {
            (
                (0..law_names.len()).collect(),
                (0..region_names.len()).collect(),
                settings.anchors.clone(),
                settings.drag.settle,
            )
        };
        Ok(Self {
            settings,
            text,
            base,
            quick,
            laws,
            regions,
            anchors,
            settle,
        })
    }

    /// Laws outer, then anchors, regions and paths, in the settings' order.
    fn units(&self) -> Vec<Unit> {
        let mut out = Vec::new();
        for &law in &self.laws {
            for &anchor in &self.anchors {
                for &region in &self.regions {
                    for path in 0..self.settings.paths.len() {
                        out.push(Unit {
                            law,
                            anchor,
                            region,
                            path,
                        });
                    }
                }
            }
        }
        out
    }

    fn run_unit(&self, unit: &Unit) -> Result<RunResult, ExperimentError> {
        let scenario = self.scenario(unit)?;
        let wrap = |source| ExperimentError::Scenario {
            scheme: self.label(unit),
            source,
        };
        let mut sim = scenario.build().map_err(wrap)?;
        let result = sim.run();
        let completed = result.status == aphri_sim::RunStatus::Completed;
        let reason = stop_reason(&result).unwrap_or_default();
        run::measure(self, unit, &scenario, sim.recording(), completed, reason)
    }

    fn write(
        &self,
        units: &[Unit],
        results: &[RunResult],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        let mut files = write::write_tables(self, results, out)?;
        let figures = figures::draw(self, units, results, out)?;
        files.sort();
        let markdown = write::section(self, results, &figures);
        Ok(Section {
            markdown,
            figures,
            files,
            ..Default::default()
        })
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
}
