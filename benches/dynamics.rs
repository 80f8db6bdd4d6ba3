//! Dynamics benches on the bundled 9-DoF model (`models/hexarotor_arm.toml`):
//! FK of every body and frame, the EE Jacobian (the route `Dynamics::terms`
//! takes, and the separate J + Jdot nu sweep), CRBA, c + g, ABA, and all of
//! `terms`.
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;

use aphri::model::oracles::jacobian_and_bias;
use aphri::model::{
    Configuration, Data, Dynamics, Model, RigidBodyDynamics, Terms, aba, bias, crba,
    forward_kinematics, jacobian,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};

fn setup() -> (Model, Data, Configuration, DVector<f64>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/hexarotor_arm.toml");
    let model = Model::from_manifest(path).unwrap();
    let data = Data::new(&model);
    let q = Configuration {
        p_b: Vector3::new(0.3, -0.2, 1.5),
        quat_b: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7),
        q_a: DVector::from_vec(vec![0.3, -0.6, -0.9]),
    };
    let nu = DVector::from_vec(vec![0.5, -0.3, 0.2, 0.4, -0.2, 0.3, 0.8, -0.5, 0.6]);
    (model, data, q, nu)
}

fn bench_fk(c: &mut Criterion) {
    let (model, mut data, q, _) = setup();
    c.bench_function("fk", |b| {
        b.iter(|| forward_kinematics(&model, &mut data, black_box(&q)).unwrap())
    });
}

/// The EE Jacobian as `RigidBodyDynamics::terms` computes it: `jacobian`
/// runs the same placements pass and `jacobian_from_placements` (world joint
/// axes, then the columns). `terms` takes `Jdot nu` from the accelerations of
/// the RNEA pass it already makes for `c` (a few products more), so that part
/// is timed inside `bias` and `terms`, not here.
fn bench_jacobian(c: &mut Criterion) {
    let (model, mut data, q, _) = setup();
    let mut jac = DMatrix::zeros(6, model.nv());
    let ee = model.ee_frame();
    c.bench_function("jacobian", |b| {
        b.iter(|| jacobian(&model, &mut data, black_box(&q), ee, &mut jac).unwrap())
    });
}

/// `jacobian_and_bias`: J and the classical `Jdot nu` in one world-frame
/// sweep, the route independent of `terms` (the tests check one against the
/// other); not on the controller's path.
fn bench_jacobian_and_bias(c: &mut Criterion) {
    let (model, mut data, q, nu) = setup();
    let mut jac = DMatrix::zeros(6, model.nv());
    let mut jdn = Vector6::zeros();
    let ee = model.ee_frame();
    c.bench_function("jacobian_and_bias", |b| {
        b.iter(|| {
            jacobian_and_bias(
                &model,
                &mut data,
                black_box(&q),
                black_box(&nu),
                ee,
                &mut jac,
                &mut jdn,
            )
            .unwrap()
        })
    });
}

fn bench_crba(c: &mut Criterion) {
    let (model, mut data, q, _) = setup();
    let mut mass = DMatrix::zeros(model.nv(), model.nv());
    c.bench_function("crba", |b| {
        b.iter(|| crba(&model, &mut data, black_box(&q), &mut mass).unwrap())
    });
}

fn bench_bias(c: &mut Criterion) {
    let (model, mut data, q, nu) = setup();
    let mut cor = DVector::zeros(model.nv());
    let mut grav = DVector::zeros(model.nv());
    c.bench_function("bias", |b| {
        b.iter(|| {
            bias(
                &model,
                &mut data,
                black_box(&q),
                black_box(&nu),
                &mut cor,
                &mut grav,
            )
            .unwrap()
        })
    });
}

fn bench_aba(c: &mut Criterion) {
    let (model, mut data, q, nu) = setup();
    let tau = DVector::from_fn(model.nv(), |i, _| 0.1 * i as f64);
    let mut qdd = DVector::zeros(model.nv());
    c.bench_function("aba", |b| {
        b.iter(|| {
            aba(
                &model,
                &mut data,
                black_box(&q),
                black_box(&nu),
                black_box(&tau),
                &mut qdd,
            )
            .unwrap()
        })
    });
}

/// Everything the controller needs per step (not one of the goals).
fn bench_terms(c: &mut Criterion) {
    let (model, _, q, nu) = setup();
    let mut dynamics = RigidBodyDynamics::new(std::sync::Arc::new(model));
    let mut terms = Terms::new(dynamics.dims());
    c.bench_function("terms", |b| {
        b.iter(|| {
            dynamics
                .terms(black_box(&q), black_box(&nu), &mut terms)
                .unwrap()
        })
    });
}

criterion_group!(
    benches,
    bench_fk,
    bench_jacobian,
    bench_jacobian_and_bias,
    bench_crba,
    bench_bias,
    bench_aba,
    bench_terms
);
criterion_main!(benches);
