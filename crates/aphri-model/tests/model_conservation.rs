//! A passive free-floating system without gravity conserves kinetic energy
//! and linear and angular momentum: 10 s of RK4 at 1 ms on the manifold
//! (Runge-Kutta-Munthe-Kaas: stages in the exponential chart at the step's
//! start, with the inverse right Jacobian of SO(3)), forward dynamics by ABA.
#![allow(clippy::unwrap_used, missing_docs)]

mod model_common;

use aphri_model::spatial::skew;
use aphri_model::{Configuration, Data, Model, aba, bias, crba, kinetic_energy, momentum};
use model_common::{Rng, bundled, random_model, random_state};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Accelerations of the system without gravity: `tau = g(q)` cancels the
/// gravity vector exactly, leaving `M qdd + c = 0`.
fn passive_acceleration(
    m: &Model,
    d: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    out: &mut DVector<f64>,
) {
    let nv = m.nv();
    let (mut c, mut g) = (DVector::zeros(nv), DVector::zeros(nv));
    bias(m, d, q, nu, &mut c, &mut g).unwrap();
    aba(m, d, q, nu, &g, out).unwrap();
}

/// Inverse of the right Jacobian of SO(3).
fn right_jacobian_inv(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t = phi.norm();
    let k = skew(phi);
    if t < 1e-6 {
        return Matrix3::identity() + k * 0.5 + k * k / 12.0;
    }
    let coef = 1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin());
    Matrix3::identity() + k * 0.5 + k * k * coef
}

/// Chart velocity `d/dt xi` from `nu` at `q0 (+) xi`.
fn chart_rate(xi: &DVector<f64>, nu: &DVector<f64>) -> DVector<f64> {
    let mut r = nu.clone();
    let w =
        right_jacobian_inv(&Vector3::new(xi[3], xi[4], xi[5])) * Vector3::new(nu[3], nu[4], nu[5]);
    r.fixed_rows_mut::<3>(3).copy_from(&w);
    r
}

fn rk4_step(m: &Model, d: &mut Data, q: &mut Configuration, nu: &mut DVector<f64>, h: f64) {
    let nv = m.nv();
    let mut acc = DVector::zeros(nv);
    let mut xi_k = Vec::with_capacity(4);
    let mut nu_k = Vec::with_capacity(4);
    let mut xi = DVector::zeros(nv);
    let mut nu_s = nu.clone();
    for stage in 0..4 {
        let qs = q.integrate(&xi, 1.0).unwrap();
        passive_acceleration(m, d, &qs, &nu_s, &mut acc);
        let k_xi = chart_rate(&xi, &nu_s);
        let k_nu = acc.clone();
        let c = if stage < 2 { 0.5 } else { 1.0 };
        if stage < 3 {
            xi = &k_xi * (h * c);
            nu_s = &*nu + &k_nu * (h * c);
        }
        xi_k.push(k_xi);
        nu_k.push(k_nu);
    }
    let dxi = (&xi_k[0] + &xi_k[1] * 2.0 + &xi_k[2] * 2.0 + &xi_k[3]) * (h / 6.0);
    let dnu = (&nu_k[0] + &nu_k[1] * 2.0 + &nu_k[2] * 2.0 + &nu_k[3]) * (h / 6.0);
    q.integrate_in_place(&dxi, 1.0).unwrap();
    *nu += dnu;
}

fn check_conservation(m: &Model, seed: u64) {
    let mut d = Data::new(m);
    let mut rng = Rng::new(seed);
    let (mut q, nu0) = random_state(m, &mut rng);
    let mut nu = nu0 * 0.5;
    let e0 = kinetic_energy(m, &mut d, &q, &nu).unwrap();
    let mut mm = DMatrix::zeros(m.nv(), m.nv());
    crba(m, &mut d, &q, &mut mm).unwrap();
    // Two independent energy computations agree.
    assert!((0.5 * nu.dot(&(&mm * &nu)) - e0).abs() < 1e-12 * e0);
    let h0 = momentum(m, &mut d, &q, &nu).unwrap();
    let (mut e_drift, mut h_drift) = (0.0_f64, 0.0_f64);
    let steps = 10_000;
    for step in 1..=steps {
        rk4_step(m, &mut d, &mut q, &mut nu, 1e-3);
        if step % 20 != 0 {
            continue;
        }
        let e = kinetic_energy(m, &mut d, &q, &nu).unwrap();
        let hm = momentum(m, &mut d, &q, &nu).unwrap();
        e_drift = e_drift.max((e - e0).abs() / e0);
        h_drift = h_drift.max((hm - h0).norm() / h0.norm());
    }
    // The system really moved.
    assert!(nu.norm() > 0.0 && e0 > 0.1, "e0 = {e0}");
    assert!(e_drift < 1e-6, "relative energy drift {e_drift:e}");
    assert!(h_drift < 1e-6, "relative momentum drift {h_drift:e}");
    eprintln!(
        "model {}: energy drift {e_drift:.2e}, momentum drift {h_drift:.2e}",
        m.name()
    );
}

#[test]
fn bundled_model_conserves_energy_and_momentum() {
    check_conservation(&bundled(), 11);
}

#[test]
fn random_model_conserves_energy_and_momentum() {
    check_conservation(&random_model(5), 12);
}
