//! The controller's TOML configuration: a full file parses and builds a
//! controller on the bundled model; bad values are refused with their key path.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_control::{ConfigError, Controller, ControllerConfig};
use aphri_model::RigidBodyDynamics;
use aphri_testkit::plant::model;

/// Every section, as documented in the book's chapter "Controller".
const FULL: &str = r#"
[outer_loop]
kp_position = [36.0, 36.0, 36.0]
kd_position = [12.0, 12.0, 12.0]
kp_orientation = [25.0, 25.0, 25.0]
kd_orientation = [10.0, 10.0, 10.0]

[redundancy]
weighting = { kind = "diagonal", base_translation = 10.0, base_rotation = 10.0, arm = 1.0 }
singular_threshold = 0.01
max_damping = 0.1

[null_space]
damping = 2.0
[[null_space.objectives]]
kind = "joint-mid-range"
gain = [1.0, 1.0, 0.5]
[[null_space.objectives]]
kind = "base-tilt"
gain_roll = 1.0
gain_pitch = 1.0
range = [-0.5, 0.5]

[admittance]
mass = [2.0, 2.0, 2.0, 0.05, 0.05, 0.05]
damping = [10.0, 10.0, 10.0, 0.5, 0.5, 0.5]
stiffness_rot = [1.0, 1.0, 1.0]

[supervisor]
anchor = "boundary"
[supervisor.region]
kind = "sphere"
center = [0.5, 0.0, 1.0]
radius = 0.6
[supervisor.stiffness]
kind = "paper"
k_in = 1.0
gain = 200.0

[formulation]
kind = "prioritized"
stage1_weights = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
mu1 = 1e-3
mu2 = 1e-3
[formulation.tilt_guard]
enabled = true
threshold = 0.35

[solver]
kind = "active-set"

[shortcut]
enabled = true

[fallback]
policy = "psfl"
bound_tolerance = 1e-6
"#;

#[test]
fn full_configuration_builds_a_controller() {
    let config = ControllerConfig::from_toml_str(FULL).unwrap();
    let controller = Controller::new(RigidBodyDynamics::new(model()), &config).unwrap();
    assert_eq!(controller.null_space().objectives().len(), 2);
    // An empty file is the documented defaults.
    let defaults = ControllerConfig::from_toml_str("").unwrap();
    assert_eq!(defaults, ControllerConfig::default());
}

fn error_of(edit: (&str, &str)) -> ConfigError {
    assert!(FULL.contains(edit.0), "test edit not found: {}", edit.0);
    let text = FULL.replacen(edit.0, edit.1, 1);
    match ControllerConfig::from_toml_str(&text) {
        Err(e) => e,
        Ok(config) => Controller::new(RigidBodyDynamics::new(model()), &config)
            .err()
            .expect("the edited configuration should be refused"),
    }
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
fn bad_values_are_refused_with_their_key_path() {
    let cases = [
        (
            (
                "kd_position = [12.0, 12.0, 12.0]",
                "kd_position = [12.0, -1.0, 12.0]",
            ),
            "outer_loop.kd_position[1]",
        ),
        (
            (
                "base_rotation = 10.0, arm = 1.0",
                "base_rotation = 0.0, arm = 1.0",
            ),
            "redundancy.weighting.base_rotation",
        ),
        (
            ("gain = [1.0, 1.0, 0.5]", "gain = [1.0, 1.0]"),
            "null_space.objectives[0].gain",
        ),
        (
            ("range = [-0.5, 0.5]", "range = [0.5, -0.5]"),
            "null_space.objectives[1].range",
        ),
        (
            ("radius = 0.6", "radius = -0.6"),
            "supervisor.region.radius",
        ),
        (("mu1 = 1e-3", "mu1 = 0.0"), "formulation.mu1"),
        (
            ("threshold = 0.35", "threshold = -0.1"),
            "formulation.tilt_guard.threshold",
        ),
        (
            (
                "stage1_weights = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]",
                "stage1_weights = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
            ),
            "formulation.stage1_weights",
        ),
    ];
    for (edit, path) in cases {
        let e = error_of(edit);
        assert_eq!(path_of(&e), path, "{e}");
    }
}

#[test]
fn admittance_mass_must_be_positive_definite() {
    let e = error_of((
        "mass = [2.0, 2.0, 2.0, 0.05, 0.05, 0.05]",
        "mass = [2.0, 2.0, -2.0, 0.05, 0.05, 0.05]",
    ));
    assert!(path_of(&e).starts_with("admittance.mass"), "{e}");
}

#[test]
fn syntax_errors_and_unknown_keys_name_the_line() {
    let e = error_of(("max_damping = 0.1", "max_dampign = 0.1"));
    let text = e.to_string();
    assert!(text.contains("max_dampign"), "{text}");
    assert!(text.contains("line 11"), "{text}");
    let e = error_of(("kind = \"active-set\"", "kind = \"simplex\""));
    assert!(e.to_string().contains("simplex"), "{e}");
}

#[test]
fn osqp_without_the_feature_is_a_clear_error() {
    // Whether aphri-qp was built with OSQP, not this crate's feature: a
    // build may turn on `aphri-qp/osqp` alone.
    if aphri_qp::SolverKind::Osqp.available() {
        return;
    }
    let e = error_of(("kind = \"active-set\"", "kind = \"osqp\""));
    assert_eq!(path_of(&e), "solver");
    assert!(e.to_string().contains("feature"), "{e}");
}

#[test]
fn a_desired_rotation_that_is_not_a_rotation_is_refused() {
    use aphri_control::ControlError;
    use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
    let m = model();
    let mut controller = Controller::new(
        RigidBodyDynamics::new(m.clone()),
        &ControllerConfig::default(),
    )
    .unwrap();
    let mut q = aphri_model::Configuration::home(&m);
    q.p_b = Vector3::new(0.0, 0.0, 1.5);
    let state = aphri_model::State {
        q,
        nu: nalgebra::DVector::zeros(m.nv()),
    };
    let good = aphri_control::TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    for bad in [
        Matrix3::identity() * 1.01,
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)),
    ] {
        let mut desired = good.clone();
        desired.rotation = Rotation3::from_matrix_unchecked(bad);
        match controller.step(&state, &Vector6::zeros(), &desired, 1e-3) {
            Err(ControlError::NotARotation { what, .. }) => assert_eq!(what, "desired rotation"),
            other => panic!("{:?}", other.map(|r| r.u.clone())),
        }
    }
    // Rounding-sized errors pass, and the controller is still usable.
    let mut desired = good.clone();
    desired.rotation = Rotation3::from_matrix_unchecked(Matrix3::identity() * (1.0 + 1e-12));
    controller
        .step(&state, &Vector6::zeros(), &desired, 1e-3)
        .unwrap();
}
