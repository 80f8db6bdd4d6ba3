//! `frame_velocity` (one placement and one velocity pass) against the
//! Jacobian route `J(q) nu` and the frame's placement from forward kinematics.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;

use aphri_model::{Configuration, Data, Model, frame_velocity, jacobian};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn model() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/hexarotor_arm.toml");
    Model::from_manifest(path).unwrap()
}

proptest! {
    #[test]
    fn frame_velocity_equals_the_jacobian_times_nu(
        v in prop::collection::vec(-2.0f64..2.0, 18),
    ) {
        let m = model();
        let mut q = Configuration::home(&m);
        q.p_b = Vector3::new(v[0], v[1], v[2]);
        q.quat_b = UnitQuaternion::from_euler_angles(v[3], v[4], v[5]);
        for k in 0..3 { q.q_a[k] = v[6 + k]; }
        let nu = DVector::from_column_slice(&v[9..18]);
        let mut data = Data::new(&m);
        for frame in [m.ee_frame(), m.rotors()[2].frame] {
            let (pose, twist) = frame_velocity(&m, &mut data, &q, &nu, frame).unwrap();
            let mut jac = DMatrix::zeros(6, 9);
            jacobian(&m, &mut data, &q, frame, &mut jac).unwrap();
            let expected = &jac * &nu;
            prop_assert!((twist.lin - expected.fixed_rows::<3>(0)).norm() < 1e-12);
            prop_assert!((twist.ang - expected.fixed_rows::<3>(3)).norm() < 1e-12);
            aphri_model::forward_kinematics(&m, &mut data, &q).unwrap();
            let fk = data.frame_placement(frame);
            prop_assert!((pose.trans - fk.trans).norm() < 1e-14);
            prop_assert!((pose.rot - fk.rot).norm() < 1e-14);
        }
    }
}
