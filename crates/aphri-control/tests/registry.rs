//! Parts by name: a user's solver, objective, weighting and stiffness law
//! registered in a `Registry` and selected from TOML like the built-ins.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use aphri_control::error::ControlError;
use aphri_control::interaction::stiffness::{StiffnessConfig, StiffnessLaw, StiffnessValue};
use aphri_control::motion::objectives::{
    NullSpaceObjective, Objective, ObjectiveConfig, ObjectiveContext,
};
use aphri_control::motion::weighting::{
    JointWeighting, Weighting, WeightingConfig, WeightingContext,
};
use aphri_control::registry::{BuiltinKinds, Choice, Registry, RegistryError, parse_params};
use aphri_control::{ConfigError, Controller, ControllerConfig, TrajectorySample};
use aphri_model::{Configuration, Dynamics, Model, RigidBodyDynamics, State};
use aphri_qp::{ActiveSet, InputQp, InputSolver, QpError, Solution, Solver, SolverSettings};
use nalgebra::{DMatrix, DVector, Rotation3, Vector3, Vector6};
use serde::Deserialize;

fn model() -> Arc<Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/hexarotor_arm.toml");
    Arc::new(Model::from_manifest(path).unwrap())
}

fn hover(model: &Model) -> State {
    let mut q = Configuration::home(model);
    q.p_b = Vector3::new(0.0, 0.0, 1.5);
    State {
        q,
        nu: DVector::zeros(model.nv()),
    }
}

fn desired_at(model: &Arc<Model>, state: &State) -> TrajectorySample {
    let mut dynamics = RigidBodyDynamics::new(model.clone());
    let mut terms = dynamics.new_terms();
    dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
    TrajectorySample::at_rest(
        terms.ee_position,
        Rotation3::from_matrix_unchecked(terms.ee_rotation),
    )
}

// --- A user's parts, each leaving a trace ------------------------------------

/// The active-set solver, counting its solves.
struct Counting {
    inner: ActiveSet,
    solves: Arc<AtomicUsize>,
}

impl InputSolver for Counting {
    fn name(&self) -> &str {
        "counting"
    }
    fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
        self.inner.setup(n, row_capacity)
    }
    fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
        self.solves.fetch_add(1, Ordering::Relaxed);
        self.inner.solve(qp, solution)
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// `[solver.settings.counting]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CountingSettings {
    /// Added to the solve counter when the solver is built.
    offset: usize,
}

/// `H = k q_1`: a constant gradient `k` on the first joint.
struct PushFirstJoint {
    gain: f64,
}

impl Objective for PushFirstJoint {
    fn name(&self) -> &str {
        "push-first-joint"
    }
    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        self.gain * ctx.q.q_a[0]
    }
    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64 {
        grad[6] += scale * self.gain;
        self.value(ctx)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GainParams {
    gain: f64,
}

/// `W = c I` (the same pseudoinverse as the identity), counting its calls.
struct ScaledIdentity {
    inverse: f64,
    calls: Arc<AtomicUsize>,
}

impl Weighting for ScaledIdentity {
    fn apply_inverse(
        &mut self,
        _ctx: &WeightingContext<'_>,
        x: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        x.scale_mut(self.inverse);
        Ok(())
    }
}

/// `K = k` everywhere.
struct Fixed {
    k: f64,
}

impl StiffnessLaw for Fixed {
    fn evaluate(&self, _d: f64) -> StiffnessValue {
        StiffnessValue {
            stiffness: self.k,
            slope: 0.0,
        }
    }
}

struct Traces {
    solves: Arc<AtomicUsize>,
    weightings: Arc<AtomicUsize>,
}

fn user_registry() -> (Registry, Traces) {
    let traces = Traces {
        solves: Arc::new(AtomicUsize::new(0)),
        weightings: Arc::new(AtomicUsize::new(0)),
    };
    let mut registry = Registry::with_builtins();
    let solves = traces.solves.clone();
    registry
        .register_solver("counting", move |settings: &SolverSettings| {
            let own: CountingSettings = settings.section_as("counting")?;
            solves.fetch_add(own.offset, Ordering::Relaxed);
            Ok(Solver::custom(Box::new(Counting {
                inner: ActiveSet::new(settings.active_set.clone()),
                solves: solves.clone(),
            })))
        })
        .unwrap();
    registry
        .register_objective("push-first-joint", |params, ctx| {
            let p: GainParams = parse_params(params, ctx.path)?;
            Ok(NullSpaceObjective::Custom(Box::new(PushFirstJoint {
                gain: p.gain,
            })))
        })
        .unwrap();
    let calls = traces.weightings.clone();
    registry
        .register_weighting("scaled-identity", move |params, ctx| {
            let c = params
                .get("c")
                .and_then(toml::Value::as_float)
                .filter(|c| *c > 0.0)
                .ok_or_else(|| ConfigError::Invalid {
                    path: format!("{}.c", ctx.path),
                    reason: "a positive number is required".into(),
                })?;
            Ok(JointWeighting::Custom(Box::new(ScaledIdentity {
                inverse: 1.0 / c,
                calls: calls.clone(),
            })))
        })
        .unwrap();
    registry
        .register_stiffness("fixed", |params, path| {
            #[derive(Deserialize)]
            #[serde(deny_unknown_fields)]
            struct P {
                k: f64,
            }
            let p: P = parse_params(params, path)?;
            Ok(Box::new(Fixed { k: p.k }))
        })
        .unwrap();
    (registry, traces)
}

const USER: &str = r#"
[redundancy]
weighting = { kind = "scaled-identity", c = 4.0 }

[null_space]
gradient_scale = 1.0
damping = 0.0
[[null_space.objectives]]
kind = "push-first-joint"
gain = 0.25

[supervisor.stiffness]
kind = "fixed"
k = 7.5

[solver]
kind = "counting"
[solver.settings.counting]
offset = 1000

[shortcut]
enabled = false
"#;

#[test]
fn a_users_parts_selected_from_toml_are_the_ones_used() {
    let (registry, traces) = user_registry();
    let config = ControllerConfig::from_toml_str(USER).unwrap();
    let m = model();
    let mut controller =
        Controller::from_registry(RigidBodyDynamics::new(m.clone()), &config, &registry).unwrap();
    // One solver per stage was built, each reading its section.
    assert_eq!(traces.solves.load(Ordering::Relaxed), 1000);
    let state = hover(&m);
    let desired = desired_at(&m, &state);
    let steps = 5;
    for _ in 0..steps {
        let report = controller
            .step(&state, &Vector6::zeros(), &desired, 0.002)
            .unwrap();
        // a_z = -s grad H - K_n nu with s = 1, K_n = 0, grad H = 0.25 e_7.
        assert_eq!(report.a_z[6], -0.25);
        assert!(
            report
                .a_z
                .iter()
                .enumerate()
                .all(|(i, v)| i == 6 || *v == 0.0)
        );
        assert_eq!(report.supervisor.stiffness, 7.5);
    }
    assert_eq!(traces.solves.load(Ordering::Relaxed), 1000 + steps);
    assert_eq!(traces.weightings.load(Ordering::Relaxed), steps);
    assert_eq!(
        controller.null_space().objectives()[0].name(),
        "push-first-joint"
    );
}

/// The built-ins are inserted without a check of their own: each kind of
/// each part's `KINDS` is there once, and nothing else.
#[test]
fn the_builtins_registry_holds_every_builtin_kind_once() {
    fn sorted(kinds: &[&str]) -> Vec<String> {
        let mut v: Vec<String> = kinds.iter().map(|k| (*k).to_owned()).collect();
        v.sort();
        v
    }
    let registry = Registry::with_builtins();
    let names = |it: &mut dyn Iterator<Item = &str>| it.map(str::to_owned).collect::<Vec<_>>();
    assert_eq!(
        names(&mut registry.objective_names()),
        sorted(ObjectiveConfig::KINDS)
    );
    assert_eq!(
        names(&mut registry.weighting_names()),
        sorted(WeightingConfig::KINDS)
    );
    assert_eq!(
        names(&mut registry.stiffness_names()),
        sorted(StiffnessConfig::KINDS)
    );
    assert_eq!(ObjectiveConfig::KINDS.len(), 4);
    assert_eq!(WeightingConfig::KINDS.len(), 3);
    assert_eq!(StiffnessConfig::KINDS.len(), 4);
}

#[test]
fn duplicate_and_empty_names_are_refused() {
    let (mut registry, _) = user_registry();
    let e = registry
        .register_objective("push-first-joint", |_, _| unreachable!())
        .unwrap_err();
    assert_eq!(
        e,
        RegistryError::Duplicate {
            what: "objective",
            name: "push-first-joint".into()
        }
    );
    // Built-in names are taken too.
    assert!(matches!(
        registry.register_objective("base-tilt", |_, _| unreachable!()),
        Err(RegistryError::Duplicate { .. })
    ));
    assert!(matches!(
        registry.register_weighting("inertia", |_, _| unreachable!()),
        Err(RegistryError::Duplicate { .. })
    ));
    assert!(matches!(
        registry.register_stiffness("paper", |_, _| unreachable!()),
        Err(RegistryError::Duplicate { .. })
    ));
    assert!(matches!(
        registry.register_stiffness("", |_, _| unreachable!()),
        Err(RegistryError::EmptyName { .. })
    ));
    let e = registry
        .register_solver("active-set", |_: &SolverSettings| unreachable!())
        .unwrap_err();
    assert!(
        matches!(e, RegistryError::Solver(QpError::SolverName { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("active-set"), "{e}");
}

fn build_error(registry: &Registry, text: &str) -> ConfigError {
    let config = ControllerConfig::from_toml_str(text).unwrap();
    Controller::from_registry(RigidBodyDynamics::new(model()), &config, registry)
        .err()
        .expect("the configuration should be refused")
}

fn path_of(e: &ConfigError) -> &str {
    match e {
        ConfigError::NotFinite { path, .. }
        | ConfigError::NotPositive { path, .. }
        | ConfigError::Negative { path, .. }
        | ConfigError::Length { path, .. }
        | ConfigError::Invalid { path, .. } => path,
    }
}

#[test]
fn unknown_names_are_errors_at_their_key_path() {
    let (registry, _) = user_registry();
    let cases = [
        ("[solver]\nkind = \"gurobi\"", "solver.kind", "counting"),
        (
            "[solver.settings.nobody]\nx = 1",
            "solver.settings.nobody",
            "counting",
        ),
        (
            "[[null_space.objectives]]\nkind = \"joint-mid-range\"\ngain = 1.0\n[[null_space.objectives]]\nkind = \"yaw-hold\"",
            "null_space.objectives[1].kind",
            "push-first-joint",
        ),
        (
            "[redundancy]\nweighting = { kind = \"heavy-arm\" }",
            "redundancy.weighting.kind",
            "scaled-identity",
        ),
        (
            "[supervisor.stiffness]\nkind = \"cubic\"",
            "supervisor.stiffness.kind",
            "fixed",
        ),
    ];
    for (text, path, listed) in cases {
        let e = build_error(&registry, text);
        assert_eq!(path_of(&e), path, "{e}");
        // The message lists what is registered: built-ins and the user's.
        assert!(e.to_string().contains(listed), "{e}");
    }
    // Without the user's registrations, their names are unknown too (the
    // solver's section is the first one checked).
    let e = build_error(&Registry::with_builtins(), USER);
    assert_eq!(path_of(&e), "solver.settings.counting", "{e}");
    let e = build_error(
        &Registry::with_builtins(),
        &USER.replace("[solver.settings.counting]\noffset = 1000", ""),
    );
    assert_eq!(path_of(&e), "solver.kind", "{e}");
    // A user's builder names its own keys.
    let e = build_error(
        &registry,
        "[redundancy]\nweighting = { kind = \"scaled-identity\", c = -1.0 }",
    );
    assert_eq!(path_of(&e), "redundancy.weighting.c");
    let e = build_error(
        &registry,
        "[[null_space.objectives]]\nkind = \"push-first-joint\"\ngian = 1.0",
    );
    assert_eq!(path_of(&e), "null_space.objectives[0]");
    assert!(e.to_string().contains("gian"), "{e}");
    let e = build_error(
        &registry,
        "[solver]\nkind = \"counting\"\n[solver.settings.counting]\nofset = 1",
    );
    assert_eq!(path_of(&e), "solver.settings.counting");
    assert!(e.to_string().contains("ofset"), "{e}");
}

#[test]
fn built_in_kinds_stay_strict() {
    let text = "[[null_space.objectives]]\nkind = \"base-tilt\"\ngain_roll = 1.0\ngain_pitch = 1.0\nrange = [-0.5, 0.5]\ngian = 2.0";
    let e = ControllerConfig::from_toml_str(text).unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains("gian") && message.contains("base-tilt"),
        "{message}"
    );
    let e = ControllerConfig::from_toml_str("[redundancy]\nweighting = { kind = 3 }").unwrap_err();
    assert!(e.to_string().contains("kind"), "{e}");
    let e = ControllerConfig::from_toml_str("[supervisor.stiffness]\nk_in = 1.0").unwrap_err();
    assert!(e.to_string().contains("missing `kind`"), "{e}");
    let e =
        ControllerConfig::from_toml_str("[solver.settings.active-set]\nmax_iter = 3").unwrap_err();
    assert!(e.to_string().contains("max_iter"), "{e}");
}

fn table(text: &str) -> toml::Table {
    toml::from_str(text).unwrap()
}

#[test]
fn built_ins_resolved_by_name_match_the_typed_configuration() {
    let typed = ControllerConfig::from_toml_str(
        r#"
[redundancy]
weighting = { kind = "diagonal", base_translation = 10.0, base_rotation = 5.0, arm = 1.0 }
[[null_space.objectives]]
kind = "joint-mid-range"
gain = [1.0, 1.0, 0.5]
[[null_space.objectives]]
kind = "base-tilt"
gain_roll = 1.0
gain_pitch = 2.0
range = [-0.5, 0.5]
[supervisor.stiffness]
kind = "smoothstep"
k_in = 2.0
k_out = 50.0
width = 0.1
[solver]
kind = "psfl"
"#,
    )
    .unwrap();
    assert!(typed.redundancy.weighting.builtin().is_some());
    let mut named = typed.clone();
    named.redundancy.weighting = Choice::named(
        "diagonal",
        table("base_translation = 10.0\nbase_rotation = 5.0\narm = 1.0"),
    );
    named.null_space.objectives = vec![
        Choice::named("joint-mid-range", table("gain = [1.0, 1.0, 0.5]")),
        Choice::named(
            "base-tilt",
            table("gain_roll = 1.0\ngain_pitch = 2.0\nrange = [-0.5, 0.5]"),
        ),
    ];
    named.supervisor.stiffness =
        Choice::named("smoothstep", table("k_in = 2.0\nk_out = 50.0\nwidth = 0.1"));
    assert_ne!(named, typed);
    // A named config survives a trip through TOML.
    let text = toml::to_string(&named).unwrap();
    assert_eq!(toml::from_str::<ControllerConfig>(&text).unwrap(), typed);

    let m = model();
    let registry = Registry::with_builtins();
    let mut a = Controller::new(RigidBodyDynamics::new(m.clone()), &typed).unwrap();
    let mut b =
        Controller::from_registry(RigidBodyDynamics::new(m.clone()), &named, &registry).unwrap();
    let mut state = hover(&m);
    state.q.q_a[0] += 0.3;
    state.nu[1] = 0.05;
    let mut desired = desired_at(&m, &state);
    desired.position += Vector3::new(0.3, 0.0, 0.0);
    let w_h = Vector6::new(1.0, -2.0, 0.5, 0.0, 0.1, 0.0);
    for _ in 0..5 {
        let ra = a.step(&state, &w_h, &desired, 0.002).unwrap().clone();
        let rb = b.step(&state, &w_h, &desired, 0.002).unwrap();
        assert_eq!(ra.u, rb.u);
        assert_eq!(ra.a_z, rb.a_z);
        assert_eq!(ra.a_q, rb.a_q);
        assert_eq!(ra.supervisor, rb.supervisor);
        assert!(ra.a_z.iter().any(|v| *v != 0.0));
    }
    // And an error of a built-in resolved by name keeps its key path.
    named.null_space.objectives[1] = Choice::named(
        "base-tilt",
        table("gain_roll = 1.0\ngain_pitch = 2.0\nrange = [0.5, -0.5]"),
    );
    let e = Controller::from_registry(RigidBodyDynamics::new(m), &named, &registry)
        .err()
        .unwrap();
    assert_eq!(path_of(&e), "null_space.objectives[1].range");
}
