//! The static saturation onsets that the book's robot appendix quotes (the
//! 6.4 N along +x of Table I among them): holding the home configuration at
//! hover against a constant EE push `w`, the inputs are
//! `u = G^-1 (g(q) - J' w)` (eq. 6 with zero velocity and acceleration);
//! the onset is the smallest push at which one of them leaves its bounds.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;

use aphri_model::{Configuration, Dynamics, RigidBodyDynamics, State};
use nalgebra::{DVector, Vector3, Vector6};

/// The first input out of its bounds under a push of `force` along `dir`:
/// `(index, at the lower bound)`, or `None` when every input is inside.
fn violated(
    dynamics: &mut RigidBodyDynamics,
    state: &State,
    dir: Vector3<f64>,
    force: f64,
) -> Option<(usize, bool)> {
    let mut terms = dynamics.new_terms();
    dynamics.terms(&state.q, &state.nu, &mut terms).unwrap();
    let w = Vector6::new(dir.x, dir.y, dir.z, 0.0, 0.0, 0.0) * force;
    let tau = &terms.gravity - terms.jacobian.transpose() * w;
    let u = terms.input_map.clone().lu().solve(&tau).unwrap();
    let limits = dynamics.limits();
    (0..u.len()).find_map(|i| {
        if u[i] < limits.input_lower[i] {
            Some((i, true))
        } else if u[i] > limits.input_upper[i] {
            Some((i, false))
        } else {
            None
        }
    })
}

#[test]
fn the_static_onsets_of_the_book_hold() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/hexarotor_arm.toml");
    let mut dynamics = RigidBodyDynamics::from_manifest(path).unwrap();
    let model = dynamics.model().clone();
    let mut q = Configuration::home(&model);
    q.p_b = Vector3::new(0.0, 0.0, 1.5);
    let state = State {
        q,
        nu: DVector::zeros(model.nv()),
    };
    assert_eq!(violated(&mut dynamics, &state, Vector3::x(), 0.0), None);
    // (direction, onset in N to the book's two decimals, input index, lower bound):
    // rotors are numbered from 1 in the book, inputs from 0 here; input 7 is
    // the second arm joint.
    let table = [
        (Vector3::x(), 6.38, 5, true),
        (-Vector3::x(), 4.55, 4, true),
        (Vector3::y(), 4.91, 1, true),
        (-Vector3::y(), 5.23, 0, true),
        (Vector3::z(), 12.86, 0, true),
        (-Vector3::z(), 8.42, 7, true),
    ];
    for (dir, onset, input, lower) in table {
        // Bisection on the first violation.
        let (mut inside, mut outside) = (0.0, 50.0);
        assert!(violated(&mut dynamics, &state, dir, outside).is_some());
        for _ in 0..60 {
            let mid = 0.5 * (inside + outside);
            if violated(&mut dynamics, &state, dir, mid).is_some() {
                outside = mid;
            } else {
                inside = mid;
            }
        }
        assert!(
            (outside - onset).abs() <= 0.005,
            "push along {dir:?}: onset {outside:.3} N, the book says {onset} N"
        );
        assert_eq!(
            violated(&mut dynamics, &state, dir, outside + 1e-9),
            Some((input, lower)),
            "push along {dir:?}: which input saturates first"
        );
    }
}
