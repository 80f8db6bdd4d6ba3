//! Post-saturated feedback linearization (PSFL), the paper's baseline
//! (Sec. IV-A): the unconstrained minimizer of eq. (9a), `-P^{-1} f`, clipped
//! to the box (9b).
//!
//! With `P = B'B`, `f = B'(h - a_q)` and `B = M^{-1} G` invertible,
//! `-P^{-1} f = B^{-1}(a_q - h) = G^{-1}(M a_q + c + g - w_ext)`: the
//! feedback-linearizing input, saturated afterwards as the actuators would.
//! General rows are ignored by definition ([`Solution::rows_ignored`]).
//!
//! Reported multipliers: zero when nothing is clipped (then `u` is the exact
//! optimum and the KKT conditions hold). For a clipped variable `j`,
//! `y_box[j] = -(P u + f)_j` at the clipped point, the multiplier that would
//! make the stationarity row `j` hold; the free rows are not re-optimized, so
//! stationarity fails there and the sign of `y_box[j]` may be wrong: the KKT
//! residual measures how far PSFL is from the QP optimum.

use serde::{Deserialize, Serialize};

use aphri_linalg::{cholesky, dot, same_bits};

use crate::core::shared::{all_finite, check_solution, definite, objective};
use crate::{Active, InputQp, InputSolver, QpError, Solution, Status};

/// Settings of [`Psfl`] (none yet; kept for a uniform configuration).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PsflSettings {}

impl PsflSettings {
    /// Checks that the settings are usable (always true).
    pub fn validate(&self) -> Result<(), QpError> {
        Ok(())
    }
}

/// The PSFL baseline; see the module documentation.
#[derive(Debug, Clone, Default)]
pub struct Psfl {
    n: usize,
    p: Vec<f64>,
    /// All variables, `0..n` (the gathered kernels' index list).
    all: Vec<usize>,
    l: Vec<f64>,
    dinv: Vec<f64>,
    /// The unit form of the factor ([`cholesky::unit_form`]).
    m: Vec<f64>,
    d2: Vec<f64>,
    x: Vec<f64>,
    factored: bool,
}

impl Psfl {
    /// A PSFL solver (call [`InputSolver::setup`] before solving).
    pub fn new(_settings: PsflSettings) -> Self {
        Self::default()
    }
}

impl InputSolver for Psfl {
    fn name(&self) -> &str {
        "psfl"
    }

    fn setup(&mut self, n: usize, _row_capacity: usize) -> Result<(), QpError> {
        self.n = n;
        self.p = vec![0.0; n * n];
        self.all = (0..n).collect();
        self.l = vec![0.0; n * n];
        self.dinv = vec![0.0; n];
        self.m = vec![0.0; n * n];
        self.d2 = vec![0.0; n];
        self.x = vec![0.0; n];
        self.factored = false;
        Ok(())
    }

    fn solve(&mut self, qp: &InputQp, sol: &mut Solution) -> Result<(), QpError> {
        let n = self.n;
        if qp.n() != n {
            return Err(QpError::dimension("psfl: n", n, qp.n()));
        }
        check_solution(sol, n, qp.m())?;
        let p = qp.p().as_slice();
        if !self.factored || !same_bits(p, &self.p) {
            self.p.copy_from_slice(p);
            let (l, dinv) = (&mut self.l, &mut self.dinv);
            self.factored = false;
            self.factored = definite(cholesky::factor_gathered(&self.p, n, &self.all, l, n, dinv))?;
            if self.factored {
                cholesky::unit_form(&self.l, n, &self.dinv, n, &mut self.m, &mut self.d2)?;
            }
        }
        sol.y_rows.as_mut_slice().fill(0.0);
        sol.rows_active.fill(Active::Inactive);
        sol.rows_ignored = qp.m() > 0;
        sol.iterations = 0;
        if !self.factored {
            sol.status = Status::NumericalFailure;
            return Ok(());
        }
        let f = qp.f().as_slice();
        // x = -P^{-1} f.
        cholesky::solve_gathered_neg(&self.m, n, &self.d2, &self.all, f, &mut self.x)?;
        let (lower, upper) = (qp.lower().as_slice(), qp.upper().as_slice());
        let mut clipped = false;
        let (lower, upper, u) = (&lower[..n], &upper[..n], &mut sol.u.as_mut_slice()[..n]);
        for j in 0..n {
            let x = self.x[j];
            let (value, active) = if lower[j] == upper[j] {
                (lower[j], Active::Equal)
            } else if x < lower[j] {
                (lower[j], Active::Lower)
            } else if x > upper[j] {
                (upper[j], Active::Upper)
            } else {
                (x, Active::Inactive)
            };
            clipped |= value != x;
            u[j] = value;
            sol.box_active[j] = active;
        }
        let (u, y_box) = (sol.u.as_slice(), sol.y_box.as_mut_slice());
        for j in 0..n {
            y_box[j] = if clipped && sol.box_active[j] != Active::Inactive {
                -(dot(&self.p[j * n..j * n + n], u) + f[j])
            } else {
                0.0
            };
        }
        sol.objective = objective(&self.p, f, u);
        sol.status = if clipped {
            Status::Clipped
        } else {
            Status::Optimal
        };
        if !all_finite(sol) {
            sol.status = Status::NumericalFailure;
        }
        Ok(())
    }

    fn reset(&mut self) {}
}
