//! Scaled residuals of the KKT conditions of an [`InputQp`] at a [`Solution`].
//!
//! With the signed multipliers of [`Solution`] (`y > 0` at an upper bound,
//! `y < 0` at a lower one) the KKT conditions of eq. (9) plus rows are
//!
//! ```text
//!   P u + f + y_box + A' y_rows = 0                      (stationarity)
//!   lower <= u <= upper,  lower_a <= A u <= upper_a      (primal feasibility)
//!   y > 0 only at an upper bound, y < 0 only at a lower one   (complementarity, signs)
//! ```
//!
//! Each residual is made dimensionless by the size of the quantities it
//! compares; [`KktResidual::max`] is the largest of them:
//!
//! - stationarity: `||P u + f + y_box + A'y_rows||_inf / (1 + max(||P u||, ||f||, ||y_box||, ||A'y_rows||)_inf)`;
//! - primal: `max_j viol_j / (1 + ||u||_inf)` over the box, `max_i viol_i / (1 + ||A u||_inf)` over the rows;
//! - complementarity (with signs): for each multiplier `y_j`, let `gap_j` be the
//!   distance from `u_j` to the bound its sign points to (upper if `y_j > 0`,
//!   lower if `y_j < 0`; infinite if that bound is infinite); the term is
//!   `|y_j| / (1 + ||y||_inf) * min(1, gap_j / (1 + ||u||_inf))`, and the same for
//!   the rows with `A u`. A multiplier of the wrong sign points to the far
//!   bound and is counted in full.

use crate::{InputQp, Solution};

/// Scaled KKT residuals; see the module documentation for the definitions.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KktResidual {
    /// Scaled stationarity residual.
    pub stationarity: f64,
    /// Scaled primal infeasibility.
    pub primal: f64,
    /// Scaled complementarity and sign residual.
    pub complementarity: f64,
}

impl KktResidual {
    /// The largest of the three residuals (NaN if any is NaN).
    pub fn max(&self) -> f64 {
        let v = [self.stationarity, self.primal, self.complementarity];
        if v.iter().any(|x| x.is_nan()) {
            return f64::NAN;
        }
        v.into_iter().fold(0.0, f64::max)
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// Complementarity term of one multiplier `y` at value `x` between `lo` and `hi`.
fn comp_term(y: f64, x: f64, lo: f64, hi: f64, y_scale: f64, x_scale: f64) -> f64 {
    if y == 0.0 {
        return 0.0;
    }
    let gap = if y > 0.0 { hi - x } else { x - lo };
    let rel = if gap.is_finite() {
        (gap.abs() / x_scale).min(1.0)
    } else {
        1.0
    };
    y.abs() / y_scale * rel
}

/// Buffers of [`kkt_residual_with`], sized once.
#[derive(Debug, Clone, Default)]
pub struct KktWorkspace {
    p_u: Vec<f64>,
    at_y: Vec<f64>,
    a_u: Vec<f64>,
}

impl KktWorkspace {
    /// Buffers for `n` variables and up to `row_capacity` rows.
    pub fn new(n: usize, row_capacity: usize) -> Self {
        Self {
            p_u: vec![0.0; n],
            at_y: vec![0.0; n],
            a_u: vec![0.0; row_capacity],
        }
    }
}

/// The scaled KKT residuals of `solution` for `qp` (allocates its buffers).
pub fn kkt_residual(qp: &InputQp, solution: &Solution) -> KktResidual {
    let mut ws = KktWorkspace::new(qp.n(), qp.m());
    kkt_residual_with(qp, solution, &mut ws)
}

/// [`kkt_residual`] with caller-owned buffers: no allocation once they are
/// large enough (they grow if not).
pub fn kkt_residual_with(qp: &InputQp, solution: &Solution, ws: &mut KktWorkspace) -> KktResidual {
    let n = qp.n();
    let m = qp.m();
    ws.p_u.resize(n, 0.0);
    ws.at_y.resize(n, 0.0);
    ws.a_u.resize(ws.a_u.len().max(m), 0.0);
    let u = solution.u.as_slice();
    let p = qp.p().as_slice();
    let a = qp.a();
    let y_rows = &solution.y_rows.as_slice()[..m];
    for i in 0..n {
        // P is symmetric: row i = column i.
        ws.p_u[i] = p[i * n..i * n + n].iter().zip(u).map(|(x, y)| x * y).sum();
        ws.at_y[i] = (0..m).map(|r| a[(r, i)] * y_rows[r]).sum();
    }
    for r in 0..m {
        ws.a_u[r] = (0..n).map(|j| a[(r, j)] * u[j]).sum();
    }
    let f = qp.f().as_slice();
    let y_box = solution.y_box.as_slice();
    let mut r_max = 0.0_f64;
    for i in 0..n {
        let r = ws.p_u[i] + f[i] + y_box[i] + ws.at_y[i];
        r_max = r_max.max(r.abs());
    }
    let s_scale = 1.0
        + inf_norm(&ws.p_u)
            .max(inf_norm(f))
            .max(inf_norm(y_box))
            .max(inf_norm(&ws.at_y));
    let stationarity = r_max / s_scale;

    let a_u = &ws.a_u[..m];
    let u_scale = 1.0 + inf_norm(u);
    let au_scale = 1.0 + inf_norm(a_u);
    let (lower, upper) = (qp.lower().as_slice(), qp.upper().as_slice());
    let mut primal = 0.0_f64;
    for j in 0..n {
        let viol = (lower[j] - u[j]).max(u[j] - upper[j]).max(0.0);
        primal = primal.max(viol / u_scale);
    }
    let (lower_a, upper_a) = (qp.lower_a(), qp.upper_a());
    for i in 0..m {
        let viol = (lower_a[i] - a_u[i]).max(a_u[i] - upper_a[i]).max(0.0);
        primal = primal.max(viol / au_scale);
    }

    let y_scale = 1.0 + inf_norm(y_box).max(inf_norm(y_rows));
    let mut complementarity = 0.0_f64;
    for j in 0..n {
        let t = comp_term(y_box[j], u[j], lower[j], upper[j], y_scale, u_scale);
        complementarity = complementarity.max(t);
    }
    for i in 0..m {
        let t = comp_term(y_rows[i], a_u[i], lower_a[i], upper_a[i], y_scale, au_scale);
        complementarity = complementarity.max(t);
    }
    let any_nan = u.iter().chain(y_box).chain(y_rows).any(|x| x.is_nan());
    if any_nan {
        return KktResidual {
            stationarity: f64::NAN,
            primal: f64::NAN,
            complementarity: f64::NAN,
        };
    }
    KktResidual {
        stationarity,
        primal,
        complementarity,
    }
}
