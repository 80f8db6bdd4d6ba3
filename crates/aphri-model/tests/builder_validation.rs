//! Every constructor path of `ModelBuilder` validates what it is given:
//! rotations are proper rotations, the home configuration respects the
//! joint limits, rotor axes are unit vectors, and the base has no parent.
#![allow(clippy::unwrap_used, missing_docs)]

use std::f64::consts::PI;

use aphri_model::spatial::{Inertia, Transform};
use aphri_model::{JointKind, JointSpec, ModelBuilder, ModelError, Spin};
use nalgebra::{DVector, Matrix3, Rotation3, Vector3};

fn box_inertia(m: f64) -> Inertia {
    Inertia::from_com(
        m,
        Vector3::zeros(),
        Matrix3::from_diagonal(&(Vector3::new(0.02, 0.02, 0.03) * m)),
    )
}

fn joint(placement: Transform) -> JointSpec {
    JointSpec {
        name: "shoulder".into(),
        link: "upper_arm".into(),
        parent: 0,
        kind: JointKind::Revolute,
        placement,
        axis: Vector3::y(),
        inertia: box_inertia(0.3),
        lower: -1.0,
        upper: 1.0,
        effort: 5.0,
        velocity: 5.0,
    }
}

/// A valid hexarotor with one arm joint, before `build`.
fn builder() -> ModelBuilder {
    let mut b = ModelBuilder::new("test", "base", box_inertia(2.0));
    b.add_joint(joint(Transform::new(
        Matrix3::identity(),
        Vector3::new(0.0, 0.0, -0.1),
    )))
    .unwrap();
    b.add_frame(
        "ee",
        1,
        Transform::new(Matrix3::identity(), Vector3::new(0.2, 0.0, 0.0)),
    )
    .unwrap();
    b.end_effector("ee");
    for i in 0..6 {
        let psi = 2.0 * PI * i as f64 / 6.0;
        let tilt = if i % 2 == 0 { 0.35 } else { -0.35 };
        let rot = Rotation3::from_euler_angles(tilt, 0.0, psi).into_inner();
        let name = format!("rotor{i}");
        let pos = Vector3::new(0.3 * psi.cos(), 0.3 * psi.sin(), 0.0);
        b.add_frame(&name, 0, Transform::new(rot, pos)).unwrap();
        b.add_rotor(&name, if i % 2 == 0 { Spin::Ccw } else { Spin::Cw })
            .unwrap();
    }
    b
}

#[test]
fn a_valid_model_builds_with_typed_parents_and_unit_rotor_axes() {
    let m = builder().build().unwrap();
    assert_eq!(m.bodies()[0].parent, None);
    assert_eq!(m.bodies()[1].parent, Some(0));
    for r in m.rotors() {
        assert!((r.axis.norm() - 1.0).abs() < 1e-15, "{}", r.axis.norm());
    }
}

#[test]
fn a_joint_rotation_that_is_not_a_rotation_is_refused() {
    let mut b = ModelBuilder::new("test", "base", box_inertia(2.0));
    let scaled = Transform::new(Matrix3::identity() * 1.001, Vector3::zeros());
    match b.add_joint(joint(scaled)) {
        Err(ModelError::NotARotation { element, .. }) => assert_eq!(element, "joint `shoulder`"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_reflected_frame_is_refused() {
    let mut b = builder();
    let mirror = Transform::new(
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)),
        Vector3::zeros(),
    );
    match b.add_frame("camera", 1, mirror) {
        Err(ModelError::NotARotation { element, det, .. }) => {
            assert_eq!(element, "frame `camera`");
            assert!((det + 1.0).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    // Orthonormal to rounding passes.
    let nearly = Rotation3::from_euler_angles(0.1, 0.2, 0.3).into_inner();
    b.add_frame("camera", 1, Transform::new(nearly, Vector3::zeros()))
        .unwrap();
}

#[test]
fn a_home_configuration_outside_the_joint_limits_is_refused() {
    let mut b = builder();
    b.home(DVector::from_vec(vec![1.5]));
    match b.build() {
        Err(ModelError::HomeOutsideLimits {
            joint,
            value,
            lower,
            upper,
        }) => {
            assert_eq!(joint, "shoulder");
            assert_eq!((value, lower, upper), (1.5, -1.0, 1.0));
        }
        other => panic!("{other:?}"),
    }
    let mut b = builder();
    b.home(DVector::from_vec(vec![f64::NAN]));
    assert!(matches!(
        b.build(),
        Err(ModelError::HomeOutsideLimits { .. })
    ));
    let mut b = builder();
    b.home(DVector::from_vec(vec![0.5]));
    assert_eq!(b.build().unwrap().home()[0], 0.5);
}
