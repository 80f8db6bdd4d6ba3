//! Shared helpers of the model tests: the bundled model, random valid
//! models and random states (deterministic from a seed).
#![allow(dead_code, clippy::unwrap_used)]

use std::f64::consts::PI;
use std::path::PathBuf;

use aphri_model::spatial::{Inertia, Transform, axis_angle};
use aphri_model::{Configuration, JointKind, JointSpec, Model, ModelBuilder, Spin};
use nalgebra::{DVector, Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Path of the bundled manifest (in the workspace root's `models/`).
pub fn bundled_manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/hexarotor_arm.toml")
}

/// The bundled 9-DoF model.
pub fn bundled() -> Model {
    Model::from_manifest(bundled_manifest()).unwrap()
}

/// Random models and states, drawn from the test problems' generator
/// (`aphri_qp::testing::Rng`, SplitMix64).
pub struct Rng(aphri_qp::testing::Rng);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(aphri_qp::testing::Rng(seed ^ 0x9E37_79B9_7F4A_7C15))
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.range(lo, hi)
    }

    pub fn below(&mut self, n: usize) -> usize {
        self.0.below(n)
    }

    pub fn vector3(&mut self, s: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-s, s),
            self.uniform(-s, s),
            self.uniform(-s, s),
        )
    }

    pub fn unit3(&mut self) -> Vector3<f64> {
        loop {
            let v = self.vector3(1.0);
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }

    pub fn rotation(&mut self) -> Matrix3<f64> {
        let axis = self.unit3();
        axis_angle(&axis, self.uniform(-PI, PI))
    }

    /// A random valid rigid inertia: a box of random size and mass at a
    /// random centre of mass with a random orientation.
    pub fn inertia(&mut self) -> Inertia {
        let m = self.uniform(0.1, 2.0);
        let (a, b, c) = (
            self.uniform(0.02, 0.4),
            self.uniform(0.02, 0.4),
            self.uniform(0.02, 0.4),
        );
        let d = Matrix3::from_diagonal(&Vector3::new(
            m * (b * b + c * c) / 12.0,
            m * (a * a + c * c) / 12.0,
            m * (a * a + b * b) / 12.0,
        ));
        let r = self.rotation();
        Inertia::from_com(m, self.vector3(0.2), r * d * r.transpose())
    }

    pub fn transform(&mut self, s: f64) -> Transform {
        Transform::new(self.rotation(), self.vector3(s))
    }
}

/// A random valid model: a random tree of 1-5 revolute or prismatic joints
/// (parent index random), massive and massless fixed frames, 6-8 tilted
/// rotors on the base, the EE on a random body.
pub fn random_model(seed: u64) -> Model {
    let mut rng = Rng::new(seed);
    let base = {
        let m = rng.uniform(1.0, 3.0);
        let (a, b) = (rng.uniform(0.3, 0.6), rng.uniform(0.3, 0.6));
        let c = rng.uniform(0.05, 0.15);
        let d = Matrix3::from_diagonal(&Vector3::new(
            m * (b * b + c * c) / 12.0,
            m * (a * a + c * c) / 12.0,
            m * (a * a + b * b) / 12.0,
        ));
        Inertia::from_com(m, rng.vector3(0.02), d)
    };
    let mut b = ModelBuilder::new("random", "base", base);
    let n_a = 1 + rng.below(5);
    for k in 0..n_a {
        let parent = rng.below(k + 1);
        let kind = if rng.below(4) == 0 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        };
        // A third of the joints are about a coordinate axis of an unrotated
        // joint frame (the loader's fast path), the others fully general.
        let aligned = rng.below(3) == 0;
        let (placement, axis) = if aligned {
            let sign = if rng.below(2) == 0 { 1.0 } else { -1.0 };
            let placement = Transform::new(Matrix3::identity(), rng.vector3(0.3));
            (placement, Vector3::ith(rng.below(3), sign))
        } else {
            (rng.transform(0.3), rng.unit3() * rng.uniform(0.5, 2.0))
        };
        let spec = JointSpec {
            name: format!("j{k}"),
            link: format!("l{k}"),
            parent,
            kind,
            placement,
            axis,
            inertia: rng.inertia(),
            lower: -2.0,
            upper: 2.0,
            effort: 5.0,
            velocity: 5.0,
        };
        b.add_joint(spec).unwrap();
        if rng.below(2) == 0 {
            // A massive fixed link merged into the body.
            let x = rng.transform(0.2);
            let inertia = x.act_inertia(&rng.inertia());
            b.merge_inertia(k + 1, &inertia).unwrap();
            b.add_frame(&format!("fixed{k}"), k + 1, x).unwrap();
        }
    }
    let ee_body = 1 + rng.below(n_a);
    let ee_place = rng.transform(0.3);
    b.add_frame("ee", ee_body, ee_place).unwrap();
    b.end_effector("ee");
    let n_p = 6 + rng.below(3);
    let radius = rng.uniform(0.2, 0.5);
    for i in 0..n_p {
        let psi = 2.0 * PI * i as f64 / n_p as f64 + rng.uniform(-0.1, 0.1);
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let tilt = sign * rng.uniform(0.2, 0.6);
        let rot = Rotation3::from_euler_angles(tilt, 0.0, psi).into_inner();
        let pos = Vector3::new(
            radius * psi.cos(),
            radius * psi.sin(),
            rng.uniform(-0.05, 0.05),
        );
        let name = format!("rotor{i}");
        b.add_frame(&name, 0, Transform::new(rot, pos)).unwrap();
        b.add_rotor(&name, if i % 2 == 0 { Spin::Ccw } else { Spin::Cw })
            .unwrap();
    }
    b.build().unwrap()
}

/// A random configuration and velocity of moderate size.
pub fn random_state(model: &Model, rng: &mut Rng) -> (Configuration, DVector<f64>) {
    let axis = rng.unit3();
    let q = Configuration {
        p_b: rng.vector3(2.0),
        quat_b: UnitQuaternion::from_scaled_axis(axis * rng.uniform(-PI, PI)),
        q_a: DVector::from_fn(model.n_a(), |_, _| rng.uniform(-1.5, 1.5)),
    };
    let nu = DVector::from_fn(model.nv(), |_, _| rng.uniform(-2.0, 2.0));
    (q, nu)
}

/// Both the bundled model and a random one, by seed parity.
pub fn model_for(seed: u64) -> Model {
    if seed.is_multiple_of(4) {
        bundled()
    } else {
        random_model(seed)
    }
}
