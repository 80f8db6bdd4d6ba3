//! Scenario files: one TOML file describes a run completely.
//!
//! Strict: unknown keys are errors, and every error names the file, the key
//! path, the value and what was expected. Relative paths (the model, a
//! replayed CSV) resolve against the scenario file's directory. The book's
//! chapter "Scenario files" is the reference, with an annotated example.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use aphri_control::{ConfigError, Controller, ControllerConfig, Registry, TrajectorySample};
use aphri_model::place::{key_line, parse_toml};
use aphri_model::{Configuration, Model, ModelError, RigidBodyDynamics, State};
use nalgebra::{DVector, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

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
    /// The text it was parsed from (for the lines of later messages).
    text: String,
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
        line: None,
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
        let spec: ScenarioSpec = parse_toml(text, "scenario").map_err(|e| SimError::Scenario {
            file: file.display().to_string(),
            line: e.line,
            key: e.key,
            reason: e.what,
        })?;
        let scenario = Self {
            file: file.to_path_buf(),
            dir: dir.to_path_buf(),
            spec,
            text: text.to_owned(),
        };
        scenario.validate().map_err(|e| scenario.at(e))?;
        Ok(scenario)
    }

    /// `error` with the line of its key in this scenario's text, when it
    /// is an error of this scenario without one.
    fn at(&self, error: SimError) -> SimError {
        match error {
            SimError::Scenario {
                file,
                line: None,
                key,
                reason,
            } if file == self.name() => SimError::Scenario {
                line: key_line(&self.text, &key),
                file,
                key,
                reason,
            },
            other => other,
        }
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
        let model = |reason: String| {
            self.at(SimError::Scenario {
                file: self.name(),
                line: None,
                key: "model".into(),
                reason,
            })
        };
        if !path.is_file() {
            return Err(model(format!("no model manifest at {}", path.display())));
        }
        match Model::from_manifest(&path) {
            Ok(m) => Ok(Arc::new(m)),
            Err(ModelError::NotToml { kind, .. }) => Err(model(format!(
                "{} is {kind}, not a model manifest (the TOML file that names the URDF, its base, end-effector and rotor links)",
                path.display()
            ))),
            Err(e) => Err(e.into()),
        }
    }

    /// The initial state on `model`.
    pub fn initial_state(&self, model: &Model) -> Result<State, SimError> {
        let i = &self.spec.initial;
        let mut q = Configuration::home(model);
        q.p_b = Vector3::from(i.base_position);
        q.quat_b = UnitQuaternion::from_euler_angles(i.base_rpy[0], i.base_rpy[1], i.base_rpy[2]);
        if let Some(j) = &i.joints {
            if j.len() != model.n_a() {
                return Err(self.at(SimError::Scenario {
                    file: self.name(),
                    line: None,
                    key: "initial.joints".into(),
                    reason: format!("expected {} joint positions, got {}", model.n_a(), j.len()),
                }));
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
            .map_err(|e| self.at(controller_error(&self.name(), e)))
    }

    /// The desired trajectory starting from the EE pose of `initial`.
    pub fn desired(&self, model: &Arc<Model>, initial: &State) -> Result<Desired, SimError> {
        let start = ee_at_rest(&mut RigidBodyDynamics::new(model.clone()), initial)?;
        match &self.spec.trajectory {
            None => Ok(Desired::Hold(Hold(start))),
            Some(t) => Ok(Desired::Waypoints(
                Waypoints::new(t, &start)
                    .map_err(|e| self.at(e.in_file(&self.name(), "trajectory")))?,
            )),
        }
    }

    /// The human model, its relative paths resolved against the scenario's directory.
    pub fn human(&self, ee_start: Vector3<f64>) -> Result<Human, SimError> {
        let mut settings = self.spec.human.clone();
        for (key, file) in settings.paths_mut() {
            let path = self.dir.join(&*file);
            if !path.is_file() {
                return Err(self.at(SimError::Scenario {
                    file: self.name(),
                    line: None,
                    key: format!("human.{key}"),
                    reason: format!(
                        "no replay file at {} (a relative path resolves against the scenario's directory {})",
                        path.display(),
                        self.dir.display()
                    ),
                }));
            }
        }
        let ctx = BuildContext {
            base_dir: &self.dir,
            ee_start,
        };
        self.spec
            .human
            .build(&ctx)
            .map_err(|e| self.at(e.in_file(&self.name(), "human")))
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
        .map_err(|e| self.at(e.in_file(&self.name(), "")))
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
            line: None,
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
