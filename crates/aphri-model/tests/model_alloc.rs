//! A counting global allocator shows that, after construction, no dynamics
//! call allocates: `Dynamics::terms`, `Dynamics::forward_dynamics`,
//! `Dynamics::solve_input_map` and each
//! algorithm (FK, J, J + Jdot nu, CRBA, RNEA, c + g, ABA, G(q), momentum,
//! energy, integrate in place).
#![allow(clippy::unwrap_used, missing_docs)]

mod model_common;

use std::sync::Arc;

use aphri_model::oracles::jacobian_and_bias;
use aphri_model::{
    Data, Dynamics, RigidBodyDynamics, Terms, aba, bias, crba, ee_pose, forward_kinematics,
    input_map, jacobian, kinetic_energy, momentum, rnea,
};
use aphri_testkit::{CountingAllocator, allocations_in};
use nalgebra::{DMatrix, DVector, Vector6};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn dynamics_calls_do_not_allocate() {
    for model in [model_common::bundled(), model_common::random_model(3)] {
        let nv = model.nv();
        let mut rng = model_common::Rng::new(1);
        let (mut q, nu) = model_common::random_state(&model, &mut rng);
        let mut data = Data::new(&model);
        let mut dynamics = RigidBodyDynamics::new(Arc::new(model.clone()));
        let mut terms = Terms::new(dynamics.dims());
        let tau = DVector::from_element(nv, 1.0);
        let acc = DVector::from_element(nv, 0.5);
        let mut out = DVector::zeros(nv);
        let mut out2 = DVector::zeros(nv);
        let mut mass = DMatrix::zeros(nv, nv);
        let mut jac = DMatrix::zeros(6, nv);
        let mut g_map = DMatrix::zeros(nv, model.dims().n_u());
        let mut jdn = Vector6::zeros();
        let ee = model.ee_frame();
        // The sanity check that the counter works at all.
        assert!(allocations_in(|| vec![1u8; 16]) >= 1);
        let mut u = DVector::zeros(model.dims().n_u());
        let checks: [(&str, usize); 15] = [
            (
                "solve_input_map",
                allocations_in(|| dynamics.solve_input_map(&q, &tau, &mut u).unwrap()),
            ),
            (
                "terms",
                allocations_in(|| dynamics.terms(&q, &nu, &mut terms).unwrap()),
            ),
            (
                "forward_dynamics",
                allocations_in(|| dynamics.forward_dynamics(&q, &nu, &tau, &mut out).unwrap()),
            ),
            (
                "forward_kinematics",
                allocations_in(|| forward_kinematics(&model, &mut data, &q).unwrap()),
            ),
            (
                "ee_pose",
                allocations_in(|| ee_pose(&model, &mut data, &q).unwrap()),
            ),
            (
                "jacobian",
                allocations_in(|| jacobian(&model, &mut data, &q, ee, &mut jac).unwrap()),
            ),
            (
                "jacobian_and_bias",
                allocations_in(|| {
                    jacobian_and_bias(&model, &mut data, &q, &nu, ee, &mut jac, &mut jdn).unwrap()
                }),
            ),
            (
                "crba",
                allocations_in(|| crba(&model, &mut data, &q, &mut mass).unwrap()),
            ),
            (
                "rnea",
                allocations_in(|| rnea(&model, &mut data, &q, &nu, &acc, &mut out).unwrap()),
            ),
            (
                "bias",
                allocations_in(|| bias(&model, &mut data, &q, &nu, &mut out, &mut out2).unwrap()),
            ),
            (
                "aba",
                allocations_in(|| aba(&model, &mut data, &q, &nu, &tau, &mut out).unwrap()),
            ),
            (
                "input_map",
                allocations_in(|| input_map(&model, &q, &mut g_map).unwrap()),
            ),
            (
                "momentum",
                allocations_in(|| momentum(&model, &mut data, &q, &nu).unwrap()),
            ),
            (
                "kinetic_energy",
                allocations_in(|| kinetic_energy(&model, &mut data, &q, &nu).unwrap()),
            ),
            (
                "integrate_in_place",
                allocations_in(|| q.integrate_in_place(&nu, 1e-3).unwrap()),
            ),
        ];
        for (name, n) in checks {
            assert_eq!(n, 0, "{name} allocated {n} times on model {}", model.name());
        }
        // The results are real (not skipped work).
        assert!(terms.mass.iter().all(|x| x.is_finite()) && terms.mass[(0, 0)] > 0.0);
    }
}
