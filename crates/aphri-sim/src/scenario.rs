//! Scenario files: one TOML file describes a run completely.
//!
//! Strict: unknown keys are errors, and every error names the file, the key
//! path, the value and what was expected. Relative paths (the model, a
//! replayed CSV) resolve against the scenario file's directory. The book's
//! chapter "Scenario files" is the reference, with an annotated example.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use aphri_control::{ConfigError, Controller, ControllerConfig, Registry, TrajectorySample};
use aphri_model::{Configuration, Model, RigidBodyDynamics, State};
use nalgebra::{DVector, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue};

use crate::desired::{DesiredTrajectory, Hold};
use crate::error::{SimError, finite};
use crate::human::{BuildContext, Human, HumanSettings};
use crate::integrator::IntegratorKind;
use crate::plant::PlantSettings;
use crate::record::RecordSettings;
use crate::simulation::{RunSettings, Simulation, StopSettings, ee_at_rest};
use crate::waypoints::{WaypointSettings, Waypoints};

/// The whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// The model manifest, relative to the scenario file.
    pub model: PathBuf,
    /// Simulated time, s. Default 10.
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Seed of the measurement noise. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Controller and physics rates, integrator.
    #[serde(default)]
    pub rates: Rates,
    /// The initial state.
    #[serde(default)]
    pub initial: Initial,
    /// Actuators, mismatch, noise.
    #[serde(default)]
    pub plant: PlantSettings,
    /// The controller (its own configuration format).
    #[serde(default)]
    pub controller: ControllerConfig,
    /// Desired EE waypoints; none: hold the initial EE pose.
    #[serde(default)]
    pub trajectory: Option<WaypointSettings>,
    /// The person. Default none.
    #[serde(default)]
    pub human: HumanSettings,
    /// What the controller is told.
    #[serde(default)]
    pub measurement: Measurement,
    /// When a run is declared unstable.
    #[serde(default)]
    pub stop: StopSettings,
    /// What is recorded.
    #[serde(default)]
    pub record: RecordSettings,
}

fn default_duration() -> f64 {
    10.0
}

/// `[rates]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rates {
    /// Controller rate, Hz. Default 1000.
    pub control: f64,
    /// Physics rate, Hz, an integer multiple of `control`. Default 2000.
    pub physics: f64,
    /// `rk4` (default) or `semi-implicit-euler`.
    pub integrator: IntegratorKind,
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            control: 1000.0,
            physics: 2000.0,
            integrator: IntegratorKind::Rk4,
        }
    }
}

/// `[initial]`: the plant's initial state, at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Initial {
    /// Base position, m. Default `[0, 0, 1.5]`.
    pub base_position: [f64; 3],
    /// Base roll, pitch, yaw, rad (`R = Rz(yaw) Ry(pitch) Rx(roll)`). Default zero.
    pub base_rpy: [f64; 3],
    /// Joint positions, rad. Default the manifest's home.
    pub joints: Option<Vec<f64>>,
}

impl Default for Initial {
    fn default() -> Self {
        Self {
            base_position: [0.0, 0.0, 1.5],
            base_rpy: [0.0; 3],
            joints: None,
        }
    }
}

/// `[measurement]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Measurement {
    /// The controller is told the human wrench (the paper's assumption;
    /// noise from `[plant.noise]`). `false`: it gets zero. Default `true`.
    pub wrench: bool,
}

impl Default for Measurement {
    fn default() -> Self {
        Self { wrench: true }
    }
}

/// A parsed, checked scenario and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file (for messages).
    pub file: PathBuf,
    /// Its directory (relative paths resolve against it).
    pub dir: PathBuf,
    /// The contents.
    pub spec: ScenarioSpec,
}

/// The desired trajectory of a scenario.
#[derive(Debug, Clone)]
pub enum Desired {
    /// Hold the initial EE pose.
    Hold(Hold),
    /// Waypoints.
    Waypoints(Waypoints),
}

impl DesiredTrajectory for Desired {
    fn sample(&self, t: f64, out: &mut TrajectorySample) {
        match self {
            Desired::Hold(h) => h.sample(t, out),
            Desired::Waypoints(w) => w.sample(t, out),
        }
    }
}

/// One key or array entry of a parsed TOML document: its key path
/// (`plant.mismatch.links[0].name`), the spans of its key (none for an array
/// entry) and of its value (for a table opened by a header, the header).
struct Node<'a, 'i> {
    path: String,
    key: Option<Range<usize>>,
    span: Range<usize>,
    value: &'a DeValue<'i>,
}

impl Node<'_, '_> {
    /// Where the node starts in the text (its key, else its value).
    fn start(&self) -> usize {
        self.key.as_ref().map_or(self.span.start, |k| k.start)
    }
}

/// Every key and array entry of a parsed TOML document, in document order.
fn nodes<'a, 'i>(doc: &'a DeTable<'i>) -> Vec<Node<'a, 'i>> {
    fn table<'a, 'i>(t: &'a DeTable<'i>, prefix: &str, out: &mut Vec<Node<'a, 'i>>) {
        for (k, v) in t.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            out.push(Node {
                path: path.clone(),
                key: Some(k.span()),
                span: v.span(),
                value: v.get_ref(),
            });
            children(v.get_ref(), &path, out);
        }
    }
    fn children<'a, 'i>(v: &'a DeValue<'i>, path: &str, out: &mut Vec<Node<'a, 'i>>) {
        match v {
            DeValue::Table(t) => table(t, path, out),
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    let path = format!("{path}[{i}]");
                    out.push(Node {
                        path: path.clone(),
                        key: None,
                        span: e.span(),
                        value: e.get_ref(),
                    });
                    children(e.get_ref(), &path, out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    table(doc, "", &mut out);
    out.sort_by_key(Node::start);
    out
}

/// The key path of the smallest key or value whose span holds `offset`.
fn path_at(nodes: &[Node], offset: usize) -> Option<String> {
    nodes
        .iter()
        .flat_map(|n| {
            n.key
                .iter()
                .chain(std::iter::once(&n.span))
                .map(move |s| (s, n))
        })
        .filter(|(s, _)| s.contains(&offset))
        .min_by_key(|(s, _)| s.len())
        .map(|(_, n)| n.path.clone())
}

/// Whether `path` is `prefix` or below it.
fn is_below(path: &str, prefix: &str) -> bool {
    prefix.is_empty()
        || path == prefix
        || path
            .strip_prefix(prefix)
            .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}

/// Whether `value` is the one serde describes as `unexpected` in an
/// "invalid type" message (`string "x"`, ``integer `5` ``, ``floating point
/// `1.5` ``, ``boolean `true` ``, `sequence`, `map`).
fn is_unexpected(unexpected: &str, value: &DeValue) -> bool {
    let quoted = |prefix: &str| {
        unexpected
            .strip_prefix(prefix)
            .and_then(|r| r.strip_prefix('`'))
            .and_then(|r| r.strip_suffix('`'))
    };
    match value {
        DeValue::String(s) => unexpected == format!("string {s:?}"),
        DeValue::Integer(i) => quoted("integer ").is_some_and(|n| {
            let digits = i.as_str().replace('_', "");
            match (n.parse::<i128>(), i128::from_str_radix(&digits, i.radix())) {
                (Ok(a), Ok(b)) => a == b,
                _ => false,
            }
        }),
        DeValue::Float(f) => quoted("floating point ").is_some_and(|n| {
            match (n.parse::<f64>(), f.as_str().replace('_', "").parse::<f64>()) {
                (Ok(a), Ok(b)) => a == b || (a.is_nan() && b.is_nan()),
                _ => false,
            }
        }),
        DeValue::Boolean(b) => quoted("boolean ").is_some_and(|v| v == b.to_string()),
        DeValue::Array(_) => unexpected == "sequence",
        DeValue::Table(_) => unexpected == "map",
        DeValue::Datetime(_) => false,
    }
}

/// A TOML error's key path and byte offset, sharpened where serde blurs it.
///
/// serde reads an internally tagged section (`[human]`, a phase's `input`)
/// as a whole before choosing its variant, so toml can only point at the
/// section: an unknown key or a wrong type anywhere in it is reported at the
/// section's header. The message still names the unknown key (or shows the
/// offending value), so the key is looked up below the section: the first
/// key of that name, or the only value that fits the message.
fn locate(text: &str, offset: usize, message: &str) -> (String, usize) {
    let Ok(doc) = DeTable::parse(text) else {
        return (key_path_at(text, offset), offset);
    };
    let nodes = nodes(doc.get_ref());
    let Some(path) = path_at(&nodes, offset) else {
        return (key_path_at(text, offset), offset);
    };
    let within = || nodes.iter().filter(|n| is_below(&n.path, &path));
    let found = if let Some(field) = message
        .strip_prefix("unknown field `")
        .and_then(|r| r.split('`').next())
    {
        within().find(|n| n.path.rsplit('.').next() == Some(field) && n.key.is_some())
    } else if let Some(unexpected) = message
        .strip_prefix("invalid type: ")
        .and_then(|r| r.rsplit_once(", expected "))
        .map(|(u, _)| u)
    {
        let mut fits = within().filter(|n| n.path != path && is_unexpected(unexpected, n.value));
        match (fits.next(), fits.next()) {
            (Some(only), None) => Some(only),
            _ => None,
        }
    } else {
        None
    };
    match found {
        Some(n) => (n.path.clone(), n.start()),
        None => (path, offset),
    }
}

/// The byte offset of `key` (a key path like `initial.base_position[1]`) in
/// a TOML text, or of its closest enclosing key that the text spells out.
fn offset_of(text: &str, key: &str) -> Option<usize> {
    let doc = DeTable::parse(text).ok()?;
    let nodes = nodes(doc.get_ref());
    let mut key = key;
    loop {
        if let Some(n) = nodes.iter().find(|n| n.path == key) {
            return Some(n.start());
        }
        key = &key[..key.rfind(['.', '['])?];
    }
}

/// 1-based line of byte `offset`.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The key path of the value at byte `offset` of a TOML text: the last
/// table header above it and the key on its line (`plant.rotors.lag`); the
/// fallback of [`locate`] for text that is not TOML.
fn key_path_at(text: &str, offset: usize) -> String {
    let before = &text[..offset.min(text.len())];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[line_start..]
        .find('\n')
        .map_or(text.len(), |i| line_start + i);
    let line = &text[line_start..line_end];
    let table = before[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
    let trimmed = line.trim();
    if trimmed.starts_with('[') {
        return trimmed
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_owned();
    }
    let key = line.split('=').next().unwrap_or("").trim();
    match (table, key.is_empty()) {
        (Some(t), false) => format!("{t}.{key}"),
        (Some(t), true) => t,
        (None, false) => key.to_owned(),
        (None, true) => String::new(),
    }
}

/// A controller configuration error as a scenario error under `controller.`.
fn controller_error(file: &str, e: ConfigError) -> SimError {
    let (path, reason) = match &e {
        ConfigError::NotFinite { path, .. }
        | ConfigError::NotPositive { path, .. }
        | ConfigError::Negative { path, .. }
        | ConfigError::Length { path, .. }
        | ConfigError::Invalid { path, .. } => (path.clone(), e.to_string()),
    };
    let reason = reason
        .strip_prefix(&format!("{path}: "))
        .map(str::to_owned)
        .unwrap_or(reason);
    SimError::Scenario {
        file: file.into(),
        key: format!("controller.{path}"),
        reason,
    }
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Self::from_str(&text, path, &dir)
    }

    /// Parses and checks scenario text; `file` names it in messages, `dir`
    /// is where relative paths resolve.
    pub fn from_str(text: &str, file: &Path, dir: &Path) -> Result<Self, SimError> {
        let name = file.display().to_string();
        let spec: ScenarioSpec = toml::from_str(text).map_err(|e| {
            let message = e.message().to_owned();
            let (key, file) = match e.span() {
                Some(span) => {
                    let (key, at) = locate(text, span.start, &message);
                    (key, format!("{name}:{}", line_of(text, at)))
                }
                None => (String::new(), name.clone()),
            };
            SimError::Scenario {
                file,
                key,
                reason: message,
            }
        })?;
        let scenario = Self {
            file: file.to_path_buf(),
            dir: dir.to_path_buf(),
            spec,
        };
        scenario.validate().map_err(|e| match e {
            SimError::Scenario { file, key, reason } => SimError::Scenario {
                file: match offset_of(text, &key) {
                    Some(at) => format!("{file}:{}", line_of(text, at)),
                    None => file,
                },
                key,
                reason,
            },
            other => other,
        })?;
        Ok(scenario)
    }

    fn name(&self) -> String {
        self.file.display().to_string()
    }

    /// Checks everything that can be checked without loading the model.
    pub fn validate(&self) -> Result<(), SimError> {
        let file = self.name();
        let s = &self.spec;
        self.run_settings()
            .validate()
            .map_err(|e| e.in_file(&file, ""))?;
        finite("initial.base_position", &s.initial.base_position)
            .and_then(|_| finite("initial.base_rpy", &s.initial.base_rpy))
            .map_err(|e| e.in_file(&file, ""))?;
        if let Some(j) = &s.initial.joints {
            finite("initial.joints", j).map_err(|e| e.in_file(&file, ""))?;
        }
        s.plant.validate().map_err(|e| e.in_file(&file, "plant"))?;
        s.controller
            .validate()
            .map_err(|e| controller_error(&file, e))?;
        // The controller is built from the built-ins: an unknown solver is
        // known now, without the model.
        Registry::with_builtins()
            .build_solver(&s.controller.solver)
            .map_err(|e| controller_error(&file, e))?;
        if let Some(t) = &s.trajectory {
            t.validate().map_err(|e| e.in_file(&file, "trajectory"))?;
        }
        s.human.validate().map_err(|e| e.in_file(&file, "human"))?;
        Ok(())
    }

    /// The model manifest's path, resolved.
    pub fn model_path(&self) -> PathBuf {
        self.dir.join(&self.spec.model)
    }

    /// The run settings of the scenario.
    pub fn run_settings(&self) -> RunSettings {
        let s = &self.spec;
        RunSettings {
            duration: s.duration,
            control_rate: s.rates.control,
            physics_rate: s.rates.physics,
            integrator: s.rates.integrator,
            stop: s.stop.clone(),
            measure_wrench: s.measurement.wrench,
            seed: s.seed,
            record: s.record.clone(),
        }
    }

    /// Loads the model.
    pub fn load_model(&self) -> Result<Arc<Model>, SimError> {
        let path = self.model_path();
        if !path.is_file() {
            return Err(SimError::Scenario {
                file: self.name(),
                key: "model".into(),
                reason: format!("no model manifest at {}", path.display()),
            });
        }
        Ok(Arc::new(Model::from_manifest(&path)?))
    }

    /// The initial state on `model`.
    pub fn initial_state(&self, model: &Model) -> Result<State, SimError> {
        let i = &self.spec.initial;
        let mut q = Configuration::home(model);
        q.p_b = Vector3::from(i.base_position);
        q.quat_b = UnitQuaternion::from_euler_angles(i.base_rpy[0], i.base_rpy[1], i.base_rpy[2]);
        if let Some(j) = &i.joints {
            if j.len() != model.n_a() {
                return Err(SimError::Scenario {
                    file: self.name(),
                    key: "initial.joints".into(),
                    reason: format!("expected {} joint positions, got {}", model.n_a(), j.len()),
                });
            }
            q.q_a = DVector::from_column_slice(j);
        }
        Ok(State {
            q,
            nu: DVector::zeros(model.nv()),
        })
    }

    /// The controller of the scenario on `model`.
    pub fn controller(
        &self,
        model: &Arc<Model>,
    ) -> Result<Controller<RigidBodyDynamics, aphri_qp::Solver>, SimError> {
        Controller::new(RigidBodyDynamics::new(model.clone()), &self.spec.controller)
            .map_err(|e| controller_error(&self.name(), e))
    }

    /// The desired trajectory starting from the EE pose of `initial`.
    pub fn desired(&self, model: &Arc<Model>, initial: &State) -> Result<Desired, SimError> {
        let start = ee_at_rest(&mut RigidBodyDynamics::new(model.clone()), initial)?;
        match &self.spec.trajectory {
            None => Ok(Desired::Hold(Hold(start))),
            Some(t) => Ok(Desired::Waypoints(
                Waypoints::new(t, &start).map_err(|e| e.in_file(&self.name(), "trajectory"))?,
            )),
        }
    }

    /// The human model, its relative paths resolved against the scenario's directory.
    pub fn human(&self, ee_start: Vector3<f64>) -> Result<Human, SimError> {
        let mut settings = self.spec.human.clone();
        for (key, file) in settings.paths_mut() {
            let path = self.dir.join(&*file);
            if !path.is_file() {
                return Err(SimError::Scenario {
                    file: self.name(),
                    key: format!("human.{key}"),
                    reason: format!(
                        "no replay file at {} (a relative path resolves against the scenario's directory {})",
                        path.display(),
                        self.dir.display()
                    ),
                });
            }
        }
        let ctx = BuildContext {
            base_dir: &self.dir,
            ee_start,
        };
        self.spec
            .human
            .build(&ctx)
            .map_err(|e| e.in_file(&self.name(), "human"))
    }

    /// Everything of the run, ready to step.
    pub fn build(&self) -> Result<Simulation<Human, Desired>, SimError> {
        let model = self.load_model()?;
        let initial = self.initial_state(&model)?;
        let controller = self.controller(&model)?;
        let desired = self.desired(&model, &initial)?;
        let human =
            self.human(ee_at_rest(&mut RigidBodyDynamics::new(model.clone()), &initial)?.position)?;
        Simulation::new(
            &model,
            &self.spec.plant,
            controller,
            initial,
            human,
            desired,
            self.run_settings(),
        )
        .map_err(|e| e.in_file(&self.name(), ""))
    }

    /// The scenario with every default written out and every path (the
    /// model, a replay's file) made absolute, so that it runs the same from
    /// any directory: the `scenario.toml` written beside a run's results.
    pub fn resolved_toml(&self) -> Result<String, SimError> {
        let mut spec = self.spec.clone();
        spec.model = absolute(&self.dir.join(&spec.model));
        for (_, file) in spec.human.paths_mut() {
            *file = absolute(&self.dir.join(&*file));
        }
        toml::to_string(&spec).map_err(|e| SimError::Scenario {
            file: self.name(),
            key: String::new(),
            reason: format!("cannot write the resolved scenario: {e}"),
        })
    }
}

/// `path` absolute: canonical when it exists, else against the working directory.
fn absolute(path: &Path) -> PathBuf {
    std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf())
}
