//! Articulated-body algorithm: forward dynamics `qdd = M^-1 (tau - c - g)`
//! computed in O(n) without forming `M` (an algorithm independent of CRBA/RNEA).

use nalgebra::{Cholesky, DVector, Vector3, Vector6};

use crate::data::Data;
use crate::kinematics::{
    body_placements, check_len, check_state, motion_subspace, project_force, velocity_pass,
};
use crate::model::{GRAVITY, JointKind, Model};
use crate::spatial::{Force, Motion};
use crate::{Configuration, ModelError};

/// Forward dynamics: the `qdd = d/dt nu` solving `M qdd + c + g = tau`
/// (eq. 3 with `tau` the total generalized force, e.g. `G u + J^T w_h` of eq. 6),
/// by Featherstone's articulated-body algorithm with a floating root.
pub fn aba(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    tau: &DVector<f64>,
    qdd: &mut DVector<f64>,
) -> Result<(), ModelError> {
    aba_impl(model, data, q, nu, tau, None, qdd)
}

/// A wrench applied at a frame's origin: force and torque in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameWrench {
    /// Index of the frame (e.g. [`Model::ee_frame`]).
    pub frame: usize,
    /// Force at the frame origin, world frame, N.
    pub force: Vector3<f64>,
    /// Torque, world frame, N m.
    pub torque: Vector3<f64>,
}

/// [`aba`] with a wrench at a frame: solves
/// `M qdd + c + g = tau + J_frame^T (force, torque)` without forming the
/// Jacobian; the wrench enters the bias force of the frame's body, moved into
/// that body's coordinates once the bodies are placed.
pub fn aba_with_wrench(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    tau: &DVector<f64>,
    wrench: &FrameWrench,
    qdd: &mut DVector<f64>,
) -> Result<(), ModelError> {
    if wrench.frame >= model.frames.len() {
        return Err(ModelError::BadIndex {
            what: "frame",
            index: wrench.frame,
        });
    }
    if !(wrench.force.iter().chain(wrench.torque.iter())).all(|v| v.is_finite()) {
        return Err(ModelError::NotFinite { what: "wrench" });
    }
    aba_impl(model, data, q, nu, tau, Some(wrench), qdd)
}

#[inline(always)]
fn aba_impl(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    tau: &DVector<f64>,
    wrench: Option<&FrameWrench>,
    qdd: &mut DVector<f64>,
) -> Result<(), ModelError> {
    check_state(model, q, Some(nu))?;
    crate::state::check_vector(tau, model.nv(), "tau")?;
    check_len(qdd, model.nv(), "qdd")?;
    body_placements(model, data, q);
    velocity_pass(model, data, nu);
    let nb = model.bodies.len();
    for i in 0..nb {
        let inertia = &model.bodies[i].inertia;
        data.ia[i] = inertia.to_articulated();
        let iv = inertia.mul_motion(&data.v[i]);
        data.f[i] = data.v[i].cross_force(&iv);
    }
    if let Some(w) = wrench {
        // Body coordinates about the body origin: R^T f at the frame's
        // point p (in the body), and R^T torque + p x R^T f.
        let frame = &model.frames[w.frame];
        let rot = &data.world[frame.body].rot;
        let f = rot.tr_mul(&w.force);
        let n = rot.tr_mul(&w.torque) + frame.placement.trans.cross(&f);
        data.f[frame.body] = data.f[frame.body] - Force::new(f, n);
    }
    for i in (1..nb).rev() {
        let body = &model.bodies[i];
        // U = I^A S without multiplying by the zero half of S.
        let ia_i = &data.ia[i];
        let u = match body.kind {
            JointKind::Revolute => Force::new(ia_i.b * body.axis, ia_i.d * body.axis),
            JointKind::Prismatic => Force::new(ia_i.a * body.axis, ia_i.b.tr_mul(&body.axis)),
        };
        let d = project_force(body, &u);
        let d_inv = 1.0 / d;
        let uu = tau[5 + i] - project_force(body, &data.f[i]);
        let mut ia = data.ia[i];
        ia.sub_rank_one(&u, d_inv);
        let pa = data.f[i]
            + ia.mul_motion(&data.c[i])
            + Force::new(u.lin * (uu * d_inv), u.ang * (uu * d_inv));
        let local = data.local[i];
        let ia_p = local.act_articulated(&ia);
        let pa_p = local.act_force(&pa);
        data.ia[body.parent_index].add_assign(&ia_p);
        data.f[body.parent_index] += pa_p;
        data.u[i] = u;
        data.d_inv[i] = d_inv;
        data.uu[i] = uu;
    }
    // Root: the body-frame wrench is (R^T f_world, n_body).
    let rot_b = data.rot_b;
    let f_root = rot_b.tr_mul(&Vector3::new(tau[0], tau[1], tau[2]));
    let rhs = Force::new(f_root, Vector3::new(tau[3], tau[4], tau[5])) - data.f[0];
    let chol = Cholesky::new(data.ia[0].to_matrix()).ok_or(ModelError::NotFinite {
        what: "articulated inertia of the base (not positive definite)",
    })?;
    let a0: Vector6<f64> = chol.solve(&rhs.to_vector());
    // a' = a - a_gravity: the primed accelerations carry the gravity offset.
    data.a[0] = Motion::new(
        Vector3::new(a0[0], a0[1], a0[2]),
        Vector3::new(a0[3], a0[4], a0[5]),
    );
    for i in 1..nb {
        let body = &model.bodies[i];
        let ap = data.local[i].inv_act_motion(&data.a[body.parent_index]) + data.c[i];
        let u = &data.u[i];
        let ddq = (data.uu[i] - (u.lin.dot(&ap.lin) + u.ang.dot(&ap.ang))) * data.d_inv[i];
        let s = motion_subspace(body);
        data.a[i] = ap + Motion::new(s.lin * ddq, s.ang * ddq);
        qdd[5 + i] = ddq;
    }
    // Undo the offset on the base: a_0 = a'_0 + a_g, a_g = (R^T g, 0).
    let up = rot_b.tr_mul(&Vector3::new(0.0, 0.0, GRAVITY));
    let v0 = data.v[0];
    let a_lin_body = data.a[0].lin - up + v0.ang.cross(&v0.lin);
    let acc_w = rot_b * a_lin_body;
    for r in 0..3 {
        qdd[r] = acc_w[r];
        qdd[3 + r] = data.a[0].ang[r];
    }
    Ok(())
}
