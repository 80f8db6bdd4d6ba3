//! Recursive Newton-Euler: inverse dynamics `M qdd + c + g` of eq. (3), and
//! the Coriolis vector `c(q, nu)` and gravity vector `g(q)` separately.

use nalgebra::{DVector, Vector3};

use crate::data::Data;
use crate::kinematics::{
    body_placements, check_len, check_state, motion_subspace, project_force, velocity_pass,
};
use crate::model::{GRAVITY, Model};
use crate::spatial::Motion;
use crate::{Configuration, ModelError};

/// Writes the generalized force of the root force `f` (body coordinates)
/// and the joint forces into `tau` in the coordinates of `nu`: the base force
/// rows are world-frame forces (`R_b f`), the torque rows body-frame torques.
#[inline]
fn write_root(data: &Data, tau: &mut DVector<f64>, lin: &Vector3<f64>, ang: &Vector3<f64>) {
    let fl = data.rot_b * lin;
    for r in 0..3 {
        tau[r] = fl[r];
        tau[3 + r] = ang[r];
    }
}

/// Inverse dynamics `tau = M(q) qdd + c(q, nu) + g(q)` (eq. 3 without inputs),
/// with `qdd = d/dt nu` (so `qdd[0..3]` is the world-frame acceleration of the
/// base origin).
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    qdd: &DVector<f64>,
    tau: &mut DVector<f64>,
) -> Result<(), ModelError> {
    check_state(model, q, Some(nu))?;
    crate::state::check_vector(qdd, model.nv(), "qdd")?;
    check_len(tau, model.nv(), "tau")?;
    body_placements(model, data, q);
    velocity_pass(model, data, nu);
    let rot_b = data.rot_b;
    let v0 = data.v[0];
    let acc_w = Vector3::new(qdd[0], qdd[1], qdd[2]);
    let up = rot_b.tr_mul(&Vector3::new(0.0, 0.0, GRAVITY));
    // Body-frame base acceleration, d/dt (R^T v_b) = R^T dv_b/dt - omega x R^T v_b,
    // shifted by -gravity (Featherstone's trick).
    data.a[0] = Motion::new(
        rot_b.tr_mul(&acc_w) - v0.ang.cross(&v0.lin) + up,
        Vector3::new(qdd[3], qdd[4], qdd[5]),
    );
    let nb = model.bodies.len();
    for i in 0..nb {
        let body = &model.bodies[i];
        if i > 0 {
            let s = motion_subspace(body);
            let ddq = qdd[5 + i];
            let ap = data.local[i].inv_act_motion(&data.a[model.parents[i]]);
            data.a[i] = ap + data.c[i] + Motion::new(s.lin * ddq, s.ang * ddq);
        }
        let iv = body.inertia.mul_motion(&data.v[i]);
        data.f[i] = body.inertia.mul_motion(&data.a[i]) + data.v[i].cross_force(&iv);
    }
    for i in (1..nb).rev() {
        let body = &model.bodies[i];
        tau[5 + i] = project_force(body, &data.f[i]);
        let fp = data.local[i].act_force(&data.f[i]);
        data.f[model.parents[i]] += fp;
    }
    let f0 = data.f[0];
    write_root(data, tau, &f0.lin, &f0.ang);
    Ok(())
}

/// Coriolis/centrifugal and gravity vectors from the placements and
/// velocities in `data` (one pass, two force sets).
pub(crate) fn bias_from_passes(
    model: &Model,
    data: &mut Data,
    coriolis: &mut DVector<f64>,
    gravity: &mut DVector<f64>,
) {
    let rot_b = data.rot_b;
    let v0 = data.v[0];
    data.a[0] = Motion::new(-v0.ang.cross(&v0.lin), Vector3::zeros());
    data.up[0] = rot_b.tr_mul(&Vector3::new(0.0, 0.0, GRAVITY));
    let nb = model.bodies.len();
    for i in 0..nb {
        let body = &model.bodies[i];
        if i > 0 {
            let local = &data.local[i];
            data.a[i] = local.inv_act_motion(&data.a[model.parents[i]]) + data.c[i];
            data.up[i] = local.r_tr_mul(&data.up[model.parents[i]]);
        }
        let inertia = &body.inertia;
        let iv = inertia.mul_motion(&data.v[i]);
        data.f[i] = inertia.mul_motion(&data.a[i]) + data.v[i].cross_force(&iv);
        data.fg[i] = inertia.mul_motion(&Motion::new(data.up[i], Vector3::zeros()));
    }
    for i in (1..nb).rev() {
        let body = &model.bodies[i];
        coriolis[5 + i] = project_force(body, &data.f[i]);
        gravity[5 + i] = project_force(body, &data.fg[i]);
        let local = data.local[i];
        let fc = local.act_force(&data.f[i]);
        let fg = local.act_force(&data.fg[i]);
        data.f[model.parents[i]] += fc;
        data.fg[model.parents[i]] += fg;
    }
    let f0 = data.f[0];
    let g0 = data.fg[0];
    write_root(data, coriolis, &f0.lin, &f0.ang);
    write_root(data, gravity, &g0.lin, &g0.ang);
}

/// `c(q, nu)` and `g(q)` of eq. (3) separately, so that
/// `rnea(q, nu, 0) = c + g`, `c(q, 0) = 0` and `g = rnea(q, 0, 0)`.
pub fn bias(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    coriolis: &mut DVector<f64>,
    gravity: &mut DVector<f64>,
) -> Result<(), ModelError> {
    check_state(model, q, Some(nu))?;
    check_len(coriolis, model.nv(), "coriolis")?;
    check_len(gravity, model.nv(), "gravity")?;
    body_placements(model, data, q);
    velocity_pass(model, data, nu);
    bias_from_passes(model, data, coriolis, gravity);
    Ok(())
}
