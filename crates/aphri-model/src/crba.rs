//! Composite-rigid-body algorithm: the inertia matrix `M(q)` of eq. (3)/(6).

use nalgebra::DMatrix;

use crate::data::Data;
use crate::kinematics::{
    body_placements, check_matrix, check_state, motion_subspace, project_force,
};
use crate::model::Model;
use crate::{Configuration, ModelError};

/// Composite inertias and `M` from the placements already in `data`.
///
/// Runs in body coordinates with the base as a 6-DoF root joint
/// (`M_B`), then returns `M = T^T M_B T` with `T = diag(R_b^T, I, I)`, the
/// map from `nu` to body-frame velocities.
pub(crate) fn crba_from_placements(model: &Model, data: &mut Data, mass: &mut DMatrix<f64>) {
    let nb = model.bodies.len();
    for (ic, body) in data.ic.iter_mut().zip(&model.bodies) {
        *ic = body.inertia;
    }
    for i in (1..nb).rev() {
        let parent = model.parents[i];
        let moved = data.local[i].act_inertia(&data.ic[i]);
        data.ic[parent] = data.ic[parent].add(&moved);
    }
    let rot_b = data.rot_b;
    for i in (1..nb).rev() {
        let body = &model.bodies[i];
        let col = 5 + i;
        let mut f = data.ic[i].mul_motion(&motion_subspace(body));
        mass[(col, col)] = project_force(body, &f);
        let mut j = i;
        loop {
            f = data.local[j].act_force(&f);
            j = model.parents[j];
            if j == 0 {
                let fl = rot_b * f.lin;
                for r in 0..3 {
                    mass[(r, col)] = fl[r];
                    mass[(col, r)] = fl[r];
                    mass[(3 + r, col)] = f.ang[r];
                    mass[(col, 3 + r)] = f.ang[r];
                }
                break;
            }
            let val = project_force(&model.bodies[j], &f);
            mass[(5 + j, col)] = val;
            mass[(col, 5 + j)] = val;
        }
    }
    // Base block: [[m I, -R [h]x], [[h]x R^T, I_o]].
    let ic = &data.ic[0];
    let hx = crate::spatial::skew(&ic.h);
    let rh = rot_b * hx;
    for r in 0..3 {
        for c in 0..3 {
            mass[(r, c)] = if r == c { ic.mass } else { 0.0 };
            mass[(r, 3 + c)] = -rh[(r, c)];
            mass[(3 + c, r)] = -rh[(r, c)];
            mass[(3 + r, 3 + c)] = ic.rot[(r, c)];
        }
    }
    // Entries between joints that are not on one branch are zero.
    for i in 1..nb {
        for k in (i + 1)..nb {
            if !is_ancestor(model, i, k) {
                mass[(5 + i, 5 + k)] = 0.0;
                mass[(5 + k, 5 + i)] = 0.0;
            }
        }
    }
}

/// Whether body `a` is an ancestor of body `b` (`a < b`).
#[inline]
fn is_ancestor(model: &Model, a: usize, mut b: usize) -> bool {
    while b > a {
        b = model.parents[b];
    }
    b == a
}

/// The joint-space inertia matrix `M(q)` (full symmetric, `nv x nv`) in the
/// coordinates of `nu`, by the composite-rigid-body algorithm.
pub fn crba(
    model: &Model,
    data: &mut Data,
    q: &Configuration,
    mass: &mut DMatrix<f64>,
) -> Result<(), ModelError> {
    check_state(model, q, None)?;
    check_matrix(mass, model.nv(), model.nv(), "mass matrix")?;
    body_placements(model, data, q);
    crba_from_placements(model, data, mass);
    Ok(())
}
