//! `Data::body_velocity` has one meaning, the body's twist in its own
//! coordinates, whatever ran last: checked against finite differences of
//! the world placements, after RNEA and after the placement route to
//! `Jdot nu` (which once left world-frame velocities in the same buffer).
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;

use aphri_model::oracles::jacobian_and_bias;
use aphri_model::{Configuration, Data, Model, rnea};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};

fn model() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/hexarotor_arm.toml");
    Model::from_manifest(path).unwrap()
}

/// Body twists `(v, omega)` in body coordinates from central differences of
/// the world placements along `nu`.
fn finite_difference_twists(
    model: &Model,
    q: &Configuration,
    nu: &DVector<f64>,
) -> Vec<Vector6<f64>> {
    let h = 1e-6;
    let mut data = Data::new(model);
    let mut placements = |q: &Configuration| {
        aphri_model::forward_kinematics(model, &mut data, q).unwrap();
        (0..model.bodies().len())
            .map(|i| *data.body_placement(i))
            .collect::<Vec<_>>()
    };
    let now = placements(q);
    let plus = placements(&q.integrate(nu, h).unwrap());
    let minus = placements(&q.integrate(nu, -h).unwrap());
    (0..now.len())
        .map(|i| {
            let r = now[i].rot;
            let dp = (plus[i].trans - minus[i].trans) / (2.0 * h);
            let dr = (plus[i].rot - minus[i].rot) / (2.0 * h);
            // omega_body^ = R' dR/dt
            let w = r.transpose() * dr;
            let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            let v = r.transpose() * dp;
            Vector6::new(v.x, v.y, v.z, omega.x, omega.y, omega.z)
        })
        .collect()
}

#[test]
fn body_velocity_is_in_body_coordinates_after_every_algorithm() {
    let m = model();
    let mut q = Configuration::home(&m);
    q.p_b = Vector3::new(0.3, -0.2, 1.5);
    q.quat_b = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7);
    q.q_a = DVector::from_vec(vec![0.4, -0.5, -0.9]);
    let nu = DVector::from_vec(vec![0.5, -0.3, 0.2, 0.4, -0.6, 0.3, 0.8, -0.5, 0.7]);
    let expected = finite_difference_twists(&m, &q, &nu);

    let mut data = Data::new(&m);
    let check = |data: &Data, after: &str| {
        for (i, e) in expected.iter().enumerate() {
            let got = data.body_velocity(i).to_vector();
            assert!(
                (got - e).amax() < 1e-6,
                "after {after}: body {i}: {got} against finite differences {e}"
            );
        }
    };
    let mut tau = DVector::zeros(m.nv());
    rnea(&m, &mut data, &q, &nu, &DVector::zeros(m.nv()), &mut tau).unwrap();
    check(&data, "RNEA");
    let mut jac = DMatrix::zeros(6, m.nv());
    let mut jdot_nu = Vector6::zeros();
    let frame = m.ee_frame();
    jacobian_and_bias(&m, &mut data, &q, &nu, frame, &mut jac, &mut jdot_nu).unwrap();
    check(&data, "jacobian_and_bias");
}
