//! Static hover analysis of the bundled model (printed with `--nocapture`,
//! and reported in the book): hover thrusts at home, thrust-to-weight,
//! lateral force capability, and the EE push that first saturates an input.
#![allow(clippy::unwrap_used, missing_docs)]

mod model_common;

use aphri_model::{Configuration, Data, Model, input_map, jacobian, rnea};
use nalgebra::{DMatrix, DVector};

/// Inputs holding the robot still at `q` against gravity and the EE wrench
/// `w` (world frame): `G u = g - J^T w`, unique for `n_p = 6`.
fn static_inputs(m: &Model, q: &Configuration, w: &DVector<f64>) -> DVector<f64> {
    let mut d = Data::new(m);
    let zero = DVector::zeros(m.nv());
    let mut g = DVector::zeros(m.nv());
    rnea(m, &mut d, q, &zero, &zero, &mut g).unwrap();
    let mut gm = DMatrix::zeros(m.nv(), m.dims().n_u());
    input_map(m, q, &mut gm).unwrap();
    let mut jac = DMatrix::zeros(6, m.nv());
    jacobian(m, &mut d, q, m.ee_frame(), &mut jac).unwrap();
    gm.lu().solve(&(g - jac.transpose() * w)).unwrap()
}

/// Smallest push magnitude along `dir` at which an input reaches a bound,
/// which input (index into u) and whether it is the upper bound.
fn first_saturation(m: &Model, q: &Configuration, dir: &DVector<f64>) -> (f64, usize, bool) {
    let u0 = static_inputs(m, q, &DVector::zeros(6));
    let du = static_inputs(m, q, dir) - &u0; // per newton
    let lim = m.limits();
    let mut best = (f64::INFINITY, usize::MAX, false);
    for i in 0..u0.len() {
        let bound = if du[i] > 0.0 {
            lim.input_upper[i]
        } else {
            lim.input_lower[i]
        };
        if du[i].abs() > 1e-12 {
            let f = (bound - u0[i]) / du[i];
            if f < best.0 {
                best = (f, i, du[i] > 0.0);
            }
        }
    }
    best
}

#[test]
fn hover_and_saturation_numbers() {
    let m = model_common::bundled();
    let q = Configuration::home(&m);
    let n_p = m.n_p();
    let u = static_inputs(&m, &q, &DVector::zeros(6));
    let weight = m.total_mass() * aphri_model::GRAVITY;
    let p = m.rotor_params();
    let fmax = p.thrust_max();
    eprintln!(
        "weight {weight:.2} N; thrust bounds [{:.3}, {fmax:.2}] N per rotor",
        p.thrust_min()
    );
    eprintln!(
        "max total thrust {:.1} N, vertical part {:.1} N, ratio to weight {:.2}",
        n_p as f64 * fmax,
        n_p as f64 * fmax * 20f64.to_radians().cos(),
        n_p as f64 * fmax * 20f64.to_radians().cos() / weight
    );
    eprintln!(
        "hover at home: rotor thrusts {:.3?} N",
        u.rows(0, n_p).as_slice()
    );
    eprintln!(
        "hover at home: joint torques {:.3?} N m",
        u.rows(n_p, m.n_a()).as_slice()
    );
    let lim = m.limits();
    for i in 0..u.len() {
        assert!(u[i] > lim.input_lower[i] && u[i] < lim.input_upper[i]);
    }
    // Lateral authority of the vehicle alone: the whole weight and a
    // horizontal force at the base centre of mass, no moment, solved on G_w.
    let gw = m.allocation();
    let base_only = gw.clone().lu();
    let hover = base_only
        .solve(&DVector::from_vec(vec![0.0, 0.0, weight, 0.0, 0.0, 0.0]))
        .unwrap();
    for (k, name) in ["+x", "-x", "+y", "-y"].iter().enumerate() {
        let mut w = DVector::zeros(6);
        w[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
        let side = base_only.solve(&w).unwrap();
        let mut lateral = f64::INFINITY;
        for i in 0..n_p {
            if side[i].abs() > 1e-12 {
                let b = if side[i] > 0.0 { fmax } else { p.thrust_min() };
                lateral = lateral.min((b - hover[i]) / side[i]);
            }
        }
        eprintln!(
            "lateral force at hover on the base CoM (no moment) along {name}_b: {lateral:.2} N"
        );
        assert!(lateral.is_finite() && lateral > 0.0);
    }
    let names = ["+x", "-x", "+y", "-y", "+z", "-z"];
    let mut first_x = 0.0;
    for (k, name) in names.iter().enumerate() {
        let mut dir = DVector::zeros(6);
        dir[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
        let (f, i, upper) = first_saturation(&m, &q, &dir);
        let bound = if upper { "upper" } else { "lower" };
        let what = if i < n_p {
            format!("rotor {} at its {bound} bound", i + 1)
        } else {
            format!("joint {} at its {bound} bound", i - n_p + 1)
        };
        eprintln!("static EE push along {name}: first saturation at {f:.2} N ({what})");
        if k == 0 {
            first_x = f;
        }
        assert!(f.is_finite() && f > 0.0);
    }
    assert!(first_x > 0.0);
}
