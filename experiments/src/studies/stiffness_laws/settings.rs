//! `experiments/stiffness_laws.toml`: the drag, the audit's tolerance, the
//! laws, anchors and regions, and the `[quick]` subset.

use std::path::{Path, PathBuf};

use aphri_control::interaction::region::RegionConfig;
use aphri_control::interaction::stiffness::StiffnessConfig;
use aphri_control::interaction::supervisor::AnchorMode;
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::settings::{non_negative, parse_settings, positive};

/// The whole settings file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// The base scenario, relative to the settings file.
    pub scenario: PathBuf,
    /// The hand and its path.
    pub drag: Drag,
    /// The passivity audit.
    pub audit: Audit,
    /// The derived figures.
    pub metrics: Metrics,
    /// The anchor modes, in the tables' order.
    pub anchors: Vec<AnchorMode>,
    /// The stiffness laws, in the tables' order.
    pub laws: Vec<Law>,
    /// The region shapes, in the tables' order.
    pub regions: Vec<Shape>,
    /// The hand's paths, in the tables' order.
    pub paths: Vec<HandPath>,
    /// What `--quick` runs.
    pub quick: Quick,
}

/// `[drag]`: a hand (spring-damper, force-limited) takes the EE at `grab`,
/// leads it along a path's waypoints and lets go at `release`; the run
/// ends `settle` seconds later.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drag {
    /// Hand spring, N/m.
    pub stiffness: f64,
    /// Hand damping, N s/m.
    pub damping: f64,
    /// Largest hand force, N.
    pub max_force: f64,
    /// When the hand takes the EE, s.
    pub grab: f64,
    /// When it lets go, s.
    pub release: f64,
    /// Time after the release, s.
    pub settle: f64,
}

/// `[[paths]]`: where the hand leads the EE.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandPath {
    /// Its name in the tables.
    pub name: String,
    /// The hand's targets: times (s, within `[grab, release]`, increasing)
    /// and offsets from the EE start (m), joined by minimum-jerk segments;
    /// the first is at `grab`.
    pub waypoints: Vec<PathPoint>,
}

/// One target of a hand path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathPoint {
    /// Time, s.
    pub t: f64,
    /// Offset from the EE start, m.
    pub position: [f64; 3],
}

/// `[audit]`: a run injects energy when the integral of the reported power
/// exceeds `relative * (integral of its magnitude) + absolute`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Audit {
    /// Relative to the energy exchanged, 1.
    pub relative: f64,
    /// Absolute, J.
    pub absolute: f64,
}

/// `[metrics]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// Returned: the EE's signed distance to the region at most this, m.
    pub return_distance: f64,
    /// Keep every k-th control step in the figures' traces.
    pub trace_every: usize,
}

/// `[[laws]]`: a built-in stiffness law with its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Law {
    /// Its name in the tables.
    pub name: String,
    /// `controller.supervisor.stiffness`.
    pub stiffness: StiffnessConfig,
}

/// `[[regions]]`: a built-in region shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shape {
    /// Its name in the tables.
    pub name: String,
    /// `controller.supervisor.region`.
    pub region: RegionConfig,
}

/// `[quick]`: subsets by name and a shorter settle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quick {
    /// Law names.
    pub laws: Vec<String>,
    /// Anchor modes.
    pub anchors: Vec<AnchorMode>,
    /// Region names.
    pub regions: Vec<String>,
    /// Time after the release, s.
    pub settle: f64,
}

/// The name of an anchor mode, as in the settings.
pub fn anchor_name(a: AnchorMode) -> &'static str {
    match a {
        AnchorMode::Desired => "desired",
        AnchorMode::Boundary => "boundary",
        AnchorMode::Blend => "blend",
    }
}

impl Settings {
    /// Reads, parses and checks the file.
    pub fn from_file(path: &Path) -> Result<(Self, String), ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::io(path, e))?;
        let settings = parse_settings(&text, path, Self::validate)?;
        Ok((settings, text))
    }

    /// Checks the values; an error is `(key path, reason)`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let err = |k: &str, r: String| Err((k.to_owned(), r));
        let d = &self.drag;
        non_negative("drag.stiffness", d.stiffness)?;
        non_negative("drag.damping", d.damping)?;
        positive("drag.max_force", d.max_force)?;
        non_negative("drag.grab", d.grab)?;
        if !(d.release.is_finite() && d.release > d.grab) {
            return err(
                "drag.release",
                format!(
                    "must be finite and after grab = {}, got {}",
                    d.grab, d.release
                ),
            );
        }
        positive("drag.settle", d.settle)?;
        if self.paths.is_empty() {
            return err("paths", "must not be empty".into());
        }
        for (i, p) in self.paths.iter().enumerate() {
            if self.paths[..i].iter().any(|o| o.name == p.name) {
                return err(&format!("paths[{i}].name"), format!("{:?} twice", p.name));
            }
            if p.waypoints.first().is_none_or(|w| w.t != d.grab) {
                return err(
                    &format!("paths[{i}].waypoints"),
                    format!("must start at grab = {} s", d.grab),
                );
            }
            let mut last = f64::NEG_INFINITY;
            for (j, w) in p.waypoints.iter().enumerate() {
                let key = format!("paths[{i}].waypoints[{j}]");
                if !(w.t.is_finite() && w.t > last && w.t <= d.release) {
                    return err(
                        &format!("{key}.t"),
                        format!(
                            "must increase and be at most release = {} s, got {}",
                            d.release, w.t
                        ),
                    );
                }
                if w.position.iter().any(|x| !x.is_finite()) {
                    return err(&format!("{key}.position"), "must be finite".into());
                }
                last = w.t;
            }
        }
        non_negative("audit.relative", self.audit.relative)?;
        non_negative("audit.absolute", self.audit.absolute)?;
        positive("metrics.return_distance", self.metrics.return_distance)?;
        if self.metrics.trace_every == 0 {
            return err("metrics.trace_every", "must be at least 1".into());
        }
        if self.anchors.is_empty() {
            return err("anchors", "must not be empty".into());
        }
        if self.laws.is_empty() {
            return err("laws", "must not be empty".into());
        }
        if self.regions.is_empty() {
            return err("regions", "must not be empty".into());
        }
        for (i, l) in self.laws.iter().enumerate() {
            if self.laws[..i].iter().any(|o| o.name == l.name) {
                return err(&format!("laws[{i}].name"), format!("{:?} twice", l.name));
            }
            l.stiffness
                .validate_at(&format!("laws[{i}].stiffness"))
                .map_err(|e| (format!("laws[{i}].stiffness"), e.to_string()))?;
        }
        for (i, r) in self.regions.iter().enumerate() {
            if self.regions[..i].iter().any(|o| o.name == r.name) {
                return err(&format!("regions[{i}].name"), format!("{:?} twice", r.name));
            }
            r.region
                .build_at(&format!("regions[{i}].region"))
                .map_err(|e| (format!("regions[{i}].region"), e.to_string()))?;
        }
        let q = &self.quick;
        for (i, n) in q.laws.iter().enumerate() {
            if !self.laws.iter().any(|l| &l.name == n) {
                return err(&format!("quick.laws[{i}]"), format!("{n:?} is not a law"));
            }
        }
        for (i, n) in q.regions.iter().enumerate() {
            if !self.regions.iter().any(|r| &r.name == n) {
                return err(
                    &format!("quick.regions[{i}]"),
                    format!("{n:?} is not a region"),
                );
            }
        }
        if q.laws.is_empty() || q.regions.is_empty() || q.anchors.is_empty() {
            return err(
                "quick",
                "laws, anchors and regions must not be empty".into(),
            );
        }
        positive("quick.settle", q.settle)?;
        Ok(())
    }
}
