//! The generalized input map `G(q)` of eq. (6)-(7).

use nalgebra::DMatrix;

use crate::kinematics::{check_matrix, check_state};
use crate::model::Model;
use crate::{Configuration, ModelError};

/// Writes `G(q)` (`nv x (n_p + n_a)`) for the model's velocity coordinates:
///
/// `G = [[R_b G_w,f, 0], [G_w,t, 0], [0, I]]`
///
/// where `G_w,f` and `G_w,t` are the force and torque rows of the constant
/// allocation matrix `G_w` (eq. 4, base frame). The force rows are rotated
/// into the world frame because the base velocity `v_b` is a world-frame
/// quantity, so `G` depends on the attitude (unlike eq. 7 read literally).
pub fn input_map(model: &Model, q: &Configuration, g: &mut DMatrix<f64>) -> Result<(), ModelError> {
    check_state(model, q, None)?;
    let dims = model.dims();
    check_matrix(g, dims.nv(), dims.n_u(), "input map")?;
    let rot = q.quat_b.to_rotation_matrix().into_inner();
    input_map_with_rotation(model, &rot, g);
    Ok(())
}

pub(crate) fn input_map_with_rotation(
    model: &Model,
    rot: &nalgebra::Matrix3<f64>,
    g: &mut DMatrix<f64>,
) {
    // On the slice: nalgebra's element iterator does not vectorize.
    g.as_mut_slice().fill(0.0);
    let gw = &model.allocation;
    let n_p = gw.ncols();
    for c in 0..n_p {
        for r in 0..3 {
            g[(r, c)] =
                rot[(r, 0)] * gw[(0, c)] + rot[(r, 1)] * gw[(1, c)] + rot[(r, 2)] * gw[(2, c)];
            g[(3 + r, c)] = gw[(3 + r, c)];
        }
    }
    for k in 0..model.n_a() {
        g[(6 + k, n_p + k)] = 1.0;
    }
}
