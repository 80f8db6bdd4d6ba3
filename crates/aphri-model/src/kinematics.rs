//! Forward kinematics, the end-effector Jacobian `J` of eq. (1), the classical
//! bias `Jdot nu` of eq. (2), and momentum and kinetic energy.

use nalgebra::{DMatrix, DVector, Vector3, Vector6};

use crate::data::Data;
use crate::joint_placement::{JointPlacement, PlaneRotation, Rotation};
use crate::model::{Body, JointKind, Model};
use crate::spatial::{Force, Motion, Transform, axis_angle};
use crate::state::check_vector;
use crate::{Configuration, ModelError};

/// Placement of a body in its parent at joint position `q`.
#[inline]
pub(crate) fn joint_placement(body: &Body, q: f64) -> JointPlacement {
    let trans = body.placement.trans;
    match body.kind {
        JointKind::Revolute => match body.plane_axis {
            Some((k, sign)) => JointPlacement {
                rot: Rotation::Plane(PlaneRotation::new(k, sign * q)),
                trans,
            },
            None => JointPlacement {
                rot: Rotation::General(if body.placement_rot_identity {
                    axis_angle(&body.axis, q)
                } else {
                    body.placement.rot * axis_angle(&body.axis, q)
                }),
                trans,
            },
        },
        JointKind::Prismatic => JointPlacement {
            rot: Rotation::General(body.placement.rot),
            trans: trans + body.placement.rot * (body.axis * q),
        },
    }
}

/// Motion subspace `S` of a one-DoF joint, in the body frame.
#[inline]
pub(crate) fn motion_subspace(body: &Body) -> Motion {
    match body.kind {
        JointKind::Revolute => Motion::new(Vector3::zeros(), body.axis),
        JointKind::Prismatic => Motion::new(body.axis, Vector3::zeros()),
    }
}

/// `S^T f` for a one-DoF joint.
#[inline]
pub(crate) fn project_force(body: &Body, f: &Force) -> f64 {
    match body.kind {
        JointKind::Revolute => body.axis.dot(&f.ang),
        JointKind::Prismatic => body.axis.dot(&f.lin),
    }
}

/// Checks `q` and `nu` against the model without allocating.
pub(crate) fn check_state(
    model: &Model,
    q: &Configuration,
    nu: Option<&DVector<f64>>,
) -> Result<(), ModelError> {
    q.validate(model.n_a())?;
    if let Some(nu) = nu {
        check_vector(nu, model.nv(), "nu")?;
    }
    Ok(())
}

pub(crate) fn check_matrix(
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
    what: &'static str,
) -> Result<(), ModelError> {
    if m.nrows() != rows {
        return Err(ModelError::Dimension {
            what,
            expected: rows,
            got: m.nrows(),
        });
    }
    if m.ncols() != cols {
        return Err(ModelError::Dimension {
            what,
            expected: cols,
            got: m.ncols(),
        });
    }
    Ok(())
}

pub(crate) fn check_len(v: &DVector<f64>, n: usize, what: &'static str) -> Result<(), ModelError> {
    if v.len() != n {
        return Err(ModelError::Dimension {
            what,
            expected: n,
            got: v.len(),
        });
    }
    Ok(())
}

/// Body placements (local and world) at `q`; no checks.
pub(crate) fn body_placements(model: &Model, data: &mut Data, q: &Configuration) {
    let rot_b = q.quat_b.to_rotation_matrix().into_inner();
    data.rot_b = rot_b;
    data.world[0] = Transform::new(rot_b, q.p_b);
    for (i, body) in model.bodies.iter().enumerate().skip(1) {
        let local = joint_placement(body, q.q_a[i - 1]);
        data.world[i] = local.placed_under(&data.world[body.parent_index]);
        data.local[i] = local;
    }
}

/// Forward kinematics of every body and every frame (eq. 1's pose level).
/// Results: [`Data::body_placement`] and [`Data::frame_placement`].
pub fn forward_kinematics(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
) -> Result<(), ModelError> {
    check_state(model, q, None)?;
    body_placements(model, data, q);
    for (k, frame) in model.frames.iter().enumerate() {
        data.frames[k] = if frame.identity {
            data.world[frame.body]
        } else {
            data.world[frame.body].compose(&frame.placement)
        };
    }
    Ok(())
}

/// World placement of the end effector at `q` (position and rotation EE to world).
pub fn ee_pose(model: &Model, data: &mut Data, q: &Configuration) -> Result<Transform, ModelError> {
    check_state(model, q, None)?;
    body_placements(model, data, q);
    let frame = &model.frames[model.ee_frame];
    let pose = data.world[frame.body].compose(&frame.placement);
    data.frames[model.ee_frame] = pose;
    Ok(pose)
}

/// World placement and world-frame twist (origin velocity, angular velocity)
/// of `frame` at `(q, nu)`: one placement pass and one velocity pass, no
/// Jacobian (the same twist as `J(q) nu`).
pub fn frame_velocity(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    frame: usize,
) -> Result<(Transform, Motion), ModelError> {
    check_state(model, q, Some(nu))?;
    check_frame(model, frame)?;
    body_placements(model, data, q);
    velocity_pass(model, data, nu);
    let f = &model.frames[frame];
    let body = &data.world[f.body];
    let v = &data.v[f.body];
    let pose = if f.identity {
        *body
    } else {
        body.compose(&f.placement)
    };
    // The frame origin moves with v_lin + omega x p (body coordinates).
    let lin = v.lin + v.ang.cross(&f.placement.trans);
    Ok((pose, Motion::new(body.rot * lin, body.rot * v.ang)))
}

/// Body twists in body coordinates: the base twist is `(R_b^T v_b, omega_b)`.
pub(crate) fn velocity_pass(model: &Model, data: &mut Data, nu: &DVector<f64>) {
    let v_lin = Vector3::new(nu[0], nu[1], nu[2]);
    let w = Vector3::new(nu[3], nu[4], nu[5]);
    data.v[0] = Motion::new(data.rot_b.tr_mul(&v_lin), w);
    for (i, body) in model.bodies.iter().enumerate().skip(1) {
        let s = motion_subspace(body);
        let dq = nu[5 + i];
        let vj = Motion::new(s.lin * dq, s.ang * dq);
        let vp = data.local[i].inv_act_motion(&data.v[body.parent_index]);
        data.v[i] = vp + vj;
        data.c[i] = data.v[i].cross_motion(&vj);
    }
}

/// Writes column `col` of a `6 x nv` column-major Jacobian.
#[inline]
fn write_column(jac: &mut [f64], col: usize, lin: &Vector3<f64>, ang: &Vector3<f64>) {
    let c = &mut jac[6 * col..6 * col + 6];
    c[0] = lin.x;
    c[1] = lin.y;
    c[2] = lin.z;
    c[3] = ang.x;
    c[4] = ang.y;
    c[5] = ang.z;
}

/// World Jacobian of `frame` at the placements in `data` (see [`jacobian`]),
/// given the world joint axes in `data.axes` (see [`world_axes`]).
pub(crate) fn jacobian_from_axes(model: &Model, data: &Data, frame: usize, jac: &mut DMatrix<f64>) {
    let s = jac.as_mut_slice();
    s.fill(0.0);
    let f = &model.frames[frame];
    let p_e = data.world[f.body].act_point(&f.placement.trans);
    let rot_b = &data.world[0].rot;
    let d = p_e - data.world[0].trans;
    for k in 0..3 {
        s[6 * k + k] = 1.0;
        let rk: Vector3<f64> = rot_b.column(k).into();
        write_column(s, 3 + k, &rk.cross(&d), &rk);
    }
    let mut j = f.body;
    while j != 0 {
        let body = &model.bodies[j];
        let axis = data.axes[j];
        match body.kind {
            JointKind::Revolute => {
                let lin = axis.cross(&(p_e - data.world[j].trans));
                write_column(s, 5 + j, &lin, &axis);
            }
            JointKind::Prismatic => write_column(s, 5 + j, &axis, &Vector3::zeros()),
        }
        j = body.parent_index;
    }
}

/// World-frame joint axes `R_i a_i` into `data.axes`.
#[inline]
pub(crate) fn world_axes(model: &Model, data: &mut Data) {
    for (i, body) in model.bodies.iter().enumerate().skip(1) {
        data.axes[i] = data.world[i].rot * body.axis;
    }
}

/// World Jacobian of `frame` at the placements in `data` (see [`jacobian`]).
pub(crate) fn jacobian_from_placements(
    model: &Model,
    data: &mut Data,
    frame: usize,
    jac: &mut DMatrix<f64>,
) {
    world_axes(model, data);
    jacobian_from_axes(model, data, frame, jac);
}

/// Geometric Jacobian `J(q)` of eq. (1) for `frame`, `6 x nv`: rows are the
/// world-frame linear velocity of the frame origin and the world-frame angular
/// velocity, for `nu = (v_b world, omega_b body, dq_A)`.
pub fn jacobian(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    frame: usize,
    jac: &mut DMatrix<f64>,
) -> Result<(), ModelError> {
    check_state(model, q, None)?;
    check_frame(model, frame)?;
    check_matrix(jac, 6, model.nv(), "jacobian")?;
    body_placements(model, data, q);
    jacobian_from_placements(model, data, frame, jac);
    Ok(())
}

fn check_frame(model: &Model, frame: usize) -> Result<(), ModelError> {
    if frame >= model.frames.len() {
        return Err(ModelError::BadIndex {
            what: "frame",
            index: frame,
        });
    }
    Ok(())
}

/// Classical EE bias `Jdot nu` of `frame` from `data.v`, `data.a` and placements.
pub(crate) fn frame_bias_from_passes(
    model: &Model,
    data: &Data,
    frame: usize,
) -> (Vector6<f64>, Vector6<f64>) {
    let f = &model.frames[frame];
    let vb = f.placement.inv_act_motion(&data.v[f.body]);
    let ab = f.placement.inv_act_motion(&data.a[f.body]);
    let rot = data.world[f.body].rot * f.placement.rot;
    let lin = rot * (ab.lin + vb.ang.cross(&vb.lin));
    let ang = rot * ab.ang;
    let twist_lin = rot * vb.lin;
    let twist_ang = rot * vb.ang;
    (
        Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z),
        Vector6::new(
            twist_lin.x,
            twist_lin.y,
            twist_lin.z,
            twist_ang.x,
            twist_ang.y,
            twist_ang.z,
        ),
    )
}

/// `J` and the classical `Jdot nu` of `frame` in one world-frame sweep,
/// from the placements in `data` (a second, independent route to the bias:
/// [`Dynamics::terms`](crate::Dynamics::terms) uses the spatial RNEA
/// accelerations instead). Returns `(Jdot nu, J nu)`.
///
/// With world angular velocities `w_i` and origin velocities `pd_i` of the
/// bodies, the time derivative of each column of `J` at constant `nu`
/// gives: base angular columns `w_0 x (pd_E - v_b)`; a revolute joint `j`
/// with world axis `a_j`: `((w_p x a_j) x (p_E - p_j) + a_j x (pd_E - pd_j)) dq_j`
/// (linear) and `(w_p x a_j) dq_j` (angular), `w_p` the parent's angular
/// velocity; a prismatic joint: `(w_p x a_j) dq_j` (linear).
pub(crate) fn jacobian_and_bias_from_placements(
    model: &Model,
    data: &mut Data,
    nu: &DVector<f64>,
    frame: usize,
    jac: &mut DMatrix<f64>,
) -> (Vector6<f64>, Vector6<f64>) {
    world_axes(model, data);
    jacobian_from_axes(model, data, frame, jac);
    let f = &model.frames[frame];
    let p_e = data.world[f.body].act_point(&f.placement.trans);
    // World-frame (origin velocity, angular velocity) of each body in data.v_world
    // (not data.v, which holds body-frame twists),
    // world joint axes in data.axes.
    let v_b = Vector3::new(nu[0], nu[1], nu[2]);
    let w0 = data.rot_b * Vector3::new(nu[3], nu[4], nu[5]);
    data.v_world[0] = Motion::new(v_b, w0);
    for (i, body) in model.bodies.iter().enumerate().skip(1) {
        let parent = data.v_world[body.parent_index];
        let w = &data.world[i];
        let axis = data.axes[i];
        let dq = nu[5 + i];
        let mut lin = parent.lin
            + parent
                .ang
                .cross(&(w.trans - data.world[body.parent_index].trans));
        let mut ang = parent.ang;
        match body.kind {
            JointKind::Revolute => ang += axis * dq,
            JointKind::Prismatic => lin += axis * dq,
        }
        data.v_world[i] = Motion::new(lin, ang);
    }
    let vk = data.v_world[f.body];
    let pk = data.world[f.body].trans;
    let pd_e = vk.lin + vk.ang.cross(&(p_e - pk));
    let mut lin = w0.cross(&(pd_e - v_b));
    let mut ang = Vector3::zeros();
    let mut j = f.body;
    while j != 0 {
        let body = &model.bodies[j];
        let axis = data.axes[j];
        let dq = nu[5 + j];
        let da = data.v_world[body.parent_index].ang.cross(&axis) * dq;
        match body.kind {
            JointKind::Revolute => {
                let pj = data.world[j].trans;
                lin += da.cross(&(p_e - pj)) + axis.cross(&(pd_e - data.v_world[j].lin)) * dq;
                ang += da;
            }
            JointKind::Prismatic => lin += da,
        }
        j = body.parent_index;
    }
    (
        Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z),
        Vector6::new(pd_e.x, pd_e.y, pd_e.z, vk.ang.x, vk.ang.y, vk.ang.z),
    )
}

/// `J(q)` and the classical bias `Jdot(q, nu) nu` of eq. (2) for `frame`
/// (linear part: acceleration of the frame origin at `qdd = 0`, i.e. spatial
/// acceleration plus `omega x v`), world frame. Returns the frame twist `J nu`.
#[cfg_attr(not(feature = "oracles"), allow(dead_code))]
pub fn jacobian_and_bias(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    frame: usize,
    jac: &mut DMatrix<f64>,
    jdot_nu: &mut Vector6<f64>,
) -> Result<Vector6<f64>, ModelError> {
    check_state(model, q, Some(nu))?;
    check_frame(model, frame)?;
    check_matrix(jac, 6, model.nv(), "jacobian")?;
    body_placements(model, data, q);
    let (bias, twist) = jacobian_and_bias_from_placements(model, data, nu, frame, jac);
    *jdot_nu = bias;
    Ok(twist)
}

/// Total momentum in the world frame: linear momentum and angular momentum
/// about the world origin, ordered (linear, angular).
pub fn momentum(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
) -> Result<Vector6<f64>, ModelError> {
    check_state(model, q, Some(nu))?;
    body_placements(model, data, q);
    velocity_pass(model, data, nu);
    let mut h = Force::zero();
    for (i, body) in model.bodies.iter().enumerate() {
        let hi = body.inertia.mul_motion(&data.v[i]);
        h += data.world[i].act_force(&hi);
    }
    Ok(h.to_vector())
}

/// Kinetic energy `1/2 sum v_i^T I_i v_i`, computed body by body (not from `M`).
pub fn kinetic_energy(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
) -> Result<f64, ModelError> {
    check_state(model, q, Some(nu))?;
    body_placements(model, data, q);
    velocity_pass(model, data, nu);
    let mut e = 0.0;
    for (i, body) in model.bodies.iter().enumerate() {
        e += 0.5 * data.v[i].dot(&body.inertia.mul_motion(&data.v[i]));
    }
    Ok(e)
}
