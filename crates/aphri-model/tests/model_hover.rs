//! The static hover numbers of the book's robot appendix (Hover and
//! saturation), held still, level, at the home configuration: the inputs of
//! `G u = g(q)` against the balance of the whole robot written from the
//! rotor geometry and the bodies' centres of mass alone (no `G`, no RNEA),
//! the thrust capability and the vehicle's lateral authority. The table of
//! first saturations is `saturation_onset.rs`. `--nocapture` prints them.
#![allow(clippy::unwrap_used, missing_docs)]

mod model_common;

use aphri_model::{Configuration, Data, GRAVITY, Model, forward_kinematics, input_map, rnea};
use nalgebra::{DMatrix, DVector, Vector3};

/// Inputs holding the robot still at `q` against gravity: `G u = g(q)`,
/// unique for `n_p = 6`.
fn hover_inputs(m: &Model, q: &Configuration) -> DVector<f64> {
    let mut d = Data::new(m);
    let zero = DVector::zeros(m.nv());
    let mut g = DVector::zeros(m.nv());
    rnea(m, &mut d, q, &zero, &zero, &mut g).unwrap();
    let mut gm = DMatrix::zeros(m.nv(), m.dims().n_u());
    input_map(m, q, &mut gm).unwrap();
    gm.lu().solve(&g).unwrap()
}

/// World centres of mass and masses of the bodies that descend from body
/// `top` (itself included) at `q`.
fn subtree_masses(m: &Model, d: &Data, top: usize) -> Vec<(Vector3<f64>, f64)> {
    (0..m.bodies().len())
        .filter(|&b| {
            let mut k = Some(b);
            while let Some(i) = k {
                if i == top {
                    return true;
                }
                k = m.bodies()[i].parent();
            }
            false
        })
        .map(|b| {
            let body = &m.bodies()[b];
            let com = d.body_placement(b).act_point(&body.inertia.com());
            (com, body.inertia.mass)
        })
        .collect()
}

fn close(got: &[f64], book: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), book.len(), "{what}");
    for (g, b) in got.iter().zip(book) {
        assert!(
            (g - b).abs() <= tol,
            "{what}: {got:.3?}, the book says {book:?}"
        );
    }
}

#[test]
fn the_hover_inputs_balance_gravity_by_newton_euler() {
    let m = model_common::bundled();
    let q = Configuration::home(&m);
    let u = hover_inputs(&m, &q);
    let (n_p, n_a) = (m.n_p(), m.n_a());
    let thrusts = u.rows(0, n_p);
    let torques = u.rows(n_p, n_a);
    eprintln!("hover at home: rotor thrusts {:.3?} N", thrusts.as_slice());
    eprintln!(
        "hover at home: joint torques {:.3?} N m",
        torques.as_slice()
    );

    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &q).unwrap();
    let all = subtree_masses(&m, &d, 0);
    let mass: f64 = all.iter().map(|(_, mass)| mass).sum();
    let weight = mass * GRAVITY;
    let com = all.iter().map(|(c, mass)| c * *mass).sum::<Vector3<f64>>() / mass;
    eprintln!("weight {weight:.2} N, centre of mass {com:.3?} m");

    // The whole robot: the rotors' thrusts carry its weight, and their
    // moments about its centre of mass (lever arms and drag reactions)
    // cancel; the joint torques are internal.
    let base = d.body_placement(0);
    let p = m.rotor_params();
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    for (r, f) in m.rotors().iter().zip(thrusts.iter()) {
        let axis = base.rot * r.axis;
        force += axis * *f;
        moment += (base.act_point(&r.position) - com).cross(&(axis * *f))
            - axis * (r.spin.sign() * p.drag_to_thrust * f);
    }
    assert!(
        (force - Vector3::new(0.0, 0.0, weight)).norm() <= 1e-9 * weight,
        "total thrust {force:?} against the weight {weight} N"
    );
    assert!(
        moment.norm() <= 1e-9 * weight,
        "moment about the centre of mass {moment:?}"
    );

    // Each joint: its torque holds the bodies beyond it against gravity
    // about its axis (joint k moves body k + 1, whose frame is on the axis).
    for k in 0..n_a {
        let placement = d.body_placement(k + 1);
        let axis = placement.rot * m.bodies()[k + 1].axis;
        let gravity_moment: f64 = subtree_masses(&m, &d, k + 1)
            .iter()
            .map(|(c, mass)| axis.dot(&(c - placement.trans).cross(&(m.gravity() * *mass))))
            .sum();
        assert!(
            (torques[k] + gravity_moment).abs() <= 1e-9 * weight,
            "joint {}: torque {} N m, gravity's moment about its axis {gravity_moment} N m",
            k + 1,
            torques[k]
        );
    }

    // Every input inside its bounds, as the appendix quotes them.
    let lim = m.limits();
    for i in 0..u.len() {
        assert!(
            u[i] > lim.input_lower[i] && u[i] < lim.input_upper[i],
            "input {i} = {} outside [{}, {}]",
            u[i],
            lim.input_lower[i],
            lim.input_upper[i]
        );
    }
    close(&[weight], &[34.73], 0.005, "weight (N)");
    close(
        thrusts.as_slice(),
        &[8.11, 7.14, 5.18, 4.21, 5.18, 7.14],
        0.005,
        "hover thrusts (N)",
    );
    close(
        torques.as_slice(),
        &[0.0, -2.11, -0.67],
        0.005,
        "hover joint torques (N m)",
    );
}

#[test]
fn thrust_capability_and_lateral_authority_are_the_books() {
    let m = model_common::bundled();
    let weight = m.total_mass() * GRAVITY;
    let p = m.rotor_params();
    let fmax = p.thrust_max();
    // Level attitude: the vertical part of each rotor's thrust is its axis's z.
    let vertical: f64 = m.rotors().iter().map(|r| r.axis.z * fmax).sum();
    eprintln!(
        "thrust bounds [{:.3}, {fmax:.2}] N per rotor; at most {:.1} N in all, {vertical:.1} N vertical: {:.2} times the weight",
        p.thrust_min(),
        m.n_p() as f64 * fmax,
        vertical / weight
    );
    close(&[fmax], &[15.73], 0.005, "maximum thrust per rotor (N)");
    close(
        &[m.n_p() as f64 * fmax],
        &[94.4],
        0.05,
        "maximum total thrust (N)",
    );
    close(&[vertical], &[88.7], 0.05, "its vertical part (N)");
    close(
        &[vertical / weight],
        &[2.55],
        0.005,
        "thrust-to-weight ratio",
    );

    // Lateral authority of the vehicle alone: the whole weight and a
    // horizontal force at the base origin, no moment, solved on G_w, to
    // the first rotor at a bound.
    let base_only = m.allocation().clone().lu();
    let hover = base_only
        .solve(&DVector::from_vec(vec![0.0, 0.0, weight, 0.0, 0.0, 0.0]))
        .unwrap();
    let mut lateral = Vec::new();
    for (k, name) in ["+x", "-x", "+y", "-y"].iter().enumerate() {
        let mut w = DVector::zeros(6);
        w[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
        let per_newton = base_only.solve(&w).unwrap();
        let mut most = f64::INFINITY;
        for i in 0..m.n_p() {
            if per_newton[i].abs() > 1e-12 {
                let bound = if per_newton[i] > 0.0 {
                    fmax
                } else {
                    p.thrust_min()
                };
                most = most.min((bound - hover[i]) / per_newton[i]);
            }
        }
        eprintln!("lateral force at hover on the base (no moment) along {name}_b: {most:.2} N");
        lateral.push(most);
    }
    close(
        &lateral,
        &[6.9, 6.9, 6.0, 9.8],
        0.05,
        "lateral force along +-x, +-y (N)",
    );
}
