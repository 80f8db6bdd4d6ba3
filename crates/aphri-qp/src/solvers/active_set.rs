//! The project's own solver: a dual active-set method (Goldfarb-Idnani, in the
//! form of DAQP) for the strictly convex inner-loop QP (eq. 9 plus rows).
//!
//! The working set `W` holds fixed variables `B` (a bound in `W` fixes its
//! variable at the bound, so no constraint row is ever formed for it) and
//! active general rows `R`. The equality-constrained subproblem on `W` is
//! solved on the free block `F`:
//!
//! ```text
//!   u_B = b_B,   P_FF u_F + A_RF' mu = -(f_F + P_FB u_B),   A_RF u_F = b_R - A_RB u_B,
//!   y_B = -(P u + f + A_R' mu)_B,
//! ```
//!
//! with `P_FF = L L'` (Cholesky of the free block, stored by columns), `V = L^{-1} A_RF'` and the
//! Schur complement `S = A_RF P_FF^{-1} A_RF' = V'V = Ls Ls'` (range-space
//! factor). When a bound enters, its variable leaves `F`: `L` loses a row and
//! column by Givens rotations, which also rotate `V` and downdate `Ls` by one
//! rank; when a bound leaves, `L` gains a row and `Ls` a rank-one update; a
//! row entering appends a column to `V` and a row to `Ls`; a row leaving
//! deletes them. Nothing is refactored inside a solve.
//!
//! The iteration starts from a dual-feasible working set (cold: the
//! equalities only, i.e. the unconstrained optimum on the free block; warm:
//! the previous working set after dropping, one at a time, constraints whose
//! multiplier has the wrong sign), adds the most violated constraint, and
//! walks the dual iterate toward the new subproblem's multipliers, dropping a
//! constraint whose multiplier would change sign (a partial step). If the
//! entering constraint is linearly dependent on `W`, the dual iterate moves
//! along the null direction of `W`'s normals until a multiplier reaches zero;
//! if no multiplier blocks, the dual is unbounded and the rows are infeasible.
//! See the book chapter "Inner loop" for the argument of finite termination.

use serde::{Deserialize, Serialize};

use aphri_linalg::{LinalgError, axpy, cholesky, dot, mul_add, same_bits};

use crate::core::shared::{all_finite, check_sizes, objective};
use crate::{Active, InputQp, InputSolver, QpError, Solution, Status};

/// Passes a kernel's `Ok` value through; records its error in `fault`
/// (out of line) and gives `default`. The kernels check their slices on
/// entry, inlined into the solver, and the solver's buffers are sized at
/// set-up, so an error is a bug of the solver: it is reported once, at the
/// end of the solve ([`ActiveSet::solve`]), instead of being carried
/// through every internal step as a `Result` (which comes back through
/// memory: the active set's `pf` solve was 6 % slower with it).
macro_rules! kernel {
    ($fault:expr, $call:expr, $default:expr) => {
        match $call {
            Ok(v) => v,
            Err(e) => {
                record(&mut $fault, e);
                $default
            }
        }
    };
    ($fault:expr, $call:expr) => {
        kernel!($fault, $call, ())
    };
}

/// Keeps the first kernel error of a solve.
#[cold]
#[inline(never)]
fn record(fault: &mut Option<LinalgError>, e: LinalgError) {
    fault.get_or_insert(e);
}

/// Settings of [`ActiveSet`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActiveSetSettings {
    /// Cap on working-set changes per solve (default 1000); reaching it gives
    /// [`Status::IterationLimit`].
    pub max_iterations: usize,
    /// A constraint counts as violated when it is violated by more than
    /// `primal_tol * (1 + |bound|)` (default 1e-9).
    pub primal_tol: f64,
    /// A multiplier counts as having the wrong sign when it is wrong by more
    /// than this (default 1e-12; absolute).
    pub dual_tol: f64,
    /// An entering constraint is linearly dependent on the working set when
    /// the part of its normal outside the span of the working set is below
    /// this fraction of the whole (squared norms; default 1e-10), measured in
    /// the `P^{-1}` metric and, if that says dependent, also in the Euclidean
    /// one (an ill-conditioned `P` distorts the first).
    ///
    /// Limitation: two equality rows nearly parallel over the free inputs,
    /// closer than this, count as dependent, and a feasible problem that
    /// needs both is reported `Infeasible` (a recorded case, whose rows
    /// differ by between 3.1e-11 and 1e-10 in this measure, is solved at
    /// `3e-11` and below; `tests/qp_conformance.rs`).
    pub dependency_tol: f64,
    /// Start each solve from the previous working set (default true).
    pub warm_start: bool,
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        Self {
            max_iterations: 1000,
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            dependency_tol: 1e-10,
            warm_start: true,
        }
    }
}

impl ActiveSetSettings {
    /// Checks that the settings are usable.
    pub fn validate(&self) -> Result<(), QpError> {
        let bad = |field: &'static str, reason: &str| {
            Err(QpError::Setting {
                solver: "active-set",
                field,
                reason: reason.to_string(),
            })
        };
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1");
        }
        if !(self.primal_tol > 0.0 && self.primal_tol.is_finite()) {
            return bad("primal_tol", "must be positive and finite");
        }
        if !(self.dual_tol >= 0.0 && self.dual_tol.is_finite()) {
            return bad("dual_tol", "must be non-negative and finite");
        }
        if !(self.dependency_tol > 0.0 && self.dependency_tol < 1.0) {
            return bad("dependency_tol", "must lie in (0, 1)");
        }
        Ok(())
    }
}

/// Active rows off by more than this (relative to `|b| + sum |a_j u_j|`)
/// trigger a step of iterative refinement.
const REFINE_TOL: f64 = 1e-13;

/// Outcome of trying to add a constraint to the working set.
enum Add {
    /// Added; the factors are updated.
    Added,
    /// Linearly dependent on the working set; the null direction is in `dir`.
    Dependent,
}

/// The dual active-set solver; see the module documentation.
#[derive(Debug, Clone)]
pub struct ActiveSet {
    settings: ActiveSetSettings,
    n: usize,
    cap: usize,
    /// Cached `P` (column-major) and rows (row-major, `m x n`) of the last solve.
    p: Vec<f64>,
    a: Vec<f64>,
    a_cm: Vec<f64>,
    a_norm: Vec<f64>,
    m: usize,
    cache_valid: bool,
    /// The factors describe the current working set, cached `P` and rows.
    factor_valid: bool,
    /// The next solve starts cold.
    cold: bool,
    /// The first error a kernel returned during this solve (a bug: see
    /// `kernel!`).
    fault: Option<LinalgError>,
    /// Box bounds (`lower` then `upper`) and row bounds (`lower_A` then
    /// `upper_A`, `2 m` entries) the working set was last prepared for.
    bounds: Vec<f64>,
    bounds_a: Vec<f64>,
    /// `bounds` and `bounds_a` hold the bounds of a prepared working set.
    bounds_valid: bool,
    bounds_m: usize,
    /// A free variable violates its bounds below `viol_lo` or above
    /// `viol_hi` (the bounds widened by the primal tolerance), from `bounds`.
    viol_lo: Vec<f64>,
    viol_hi: Vec<f64>,
    bound: Vec<Active>,
    row: Vec<Active>,
    free: Vec<usize>,
    /// The variables in the working set, ascending: the complement of
    /// `free` whenever the factors are valid. The scans over members run
    /// over this list (one or two entries, usually) instead of all `n`.
    fixed: Vec<usize>,
    rows_w: Vec<usize>,
    l: Vec<f64>,
    l_inv: Vec<f64>,
    /// The unit form of `L` ([`cholesky::unit_form`]) for the box-only
    /// solve, rebuilt lazily after `L` changes (`unit_valid`).
    l_unit: Vec<f64>,
    l_d2: Vec<f64>,
    unit_valid: bool,
    v: Vec<f64>,
    ls: Vec<f64>,
    ls_inv: Vec<f64>,
    u: Vec<f64>,
    lam: Vec<f64>,
    lam_star: Vec<f64>,
    dir: Vec<f64>,
    g: Vec<f64>,
    z: Vec<f64>,
    e: Vec<f64>,
    w: Vec<f64>,
    t: Vec<f64>,
    t2: Vec<f64>,
    list: Vec<usize>,
}

impl Default for ActiveSet {
    fn default() -> Self {
        Self::new(ActiveSetSettings::default())
    }
}

impl ActiveSet {
    /// A solver with the given settings (call [`InputSolver::setup`] before solving).
    pub fn new(settings: ActiveSetSettings) -> Self {
        Self {
            settings,
            n: 0,
            cap: 0,
            p: Vec::new(),
            a: Vec::new(),
            a_cm: Vec::new(),
            a_norm: Vec::new(),
            m: 0,
            cache_valid: false,
            factor_valid: false,
            cold: true,
            fault: None,
            bounds: Vec::new(),
            bounds_a: Vec::new(),
            bounds_valid: false,
            bounds_m: 0,
            viol_lo: Vec::new(),
            viol_hi: Vec::new(),
            bound: Vec::new(),
            row: Vec::new(),
            free: Vec::new(),
            fixed: Vec::new(),
            rows_w: Vec::new(),
            l: Vec::new(),
            l_inv: Vec::new(),
            l_unit: Vec::new(),
            l_d2: Vec::new(),
            unit_valid: false,
            v: Vec::new(),
            ls: Vec::new(),
            ls_inv: Vec::new(),
            u: Vec::new(),
            lam: Vec::new(),
            lam_star: Vec::new(),
            dir: Vec::new(),
            g: Vec::new(),
            z: Vec::new(),
            e: Vec::new(),
            w: Vec::new(),
            t: Vec::new(),
            t2: Vec::new(),
            list: Vec::new(),
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// Compares `P` and the rows with the cached copies; copies what changed.
    fn refresh_cache(&mut self, qp: &InputQp) {
        let n = self.n;
        let p_same = self.cache_valid && same_bits(qp.p().as_slice(), &self.p);
        if !p_same {
            self.p.copy_from_slice(qp.p().as_slice());
            self.factor_valid = false;
        }
        let m = qp.m();
        let ld = qp.row_capacity();
        let a = qp.a_storage();
        let mut a_same = self.cache_valid && m == self.m;
        if a_same && m > 0 {
            // Column by column (contiguous in both), stopping at a change.
            let cap = self.cap;
            a_same =
                (0..n).all(|j| same_bits(&a[j * ld..j * ld + m], &self.a_cm[j * cap..j * cap + m]));
        }
        if !a_same {
            if m > 0 {
                let cap = self.cap;
                for (j, col) in a.chunks_exact(ld).enumerate() {
                    let col = &col[..m];
                    self.a_cm[j * cap..j * cap + m].copy_from_slice(col);
                    for (i, x) in col.iter().enumerate() {
                        self.a[i * n + j] = *x;
                    }
                }
            }
            for i in 0..m {
                let row = &self.a[i * n..i * n + n];
                self.a_norm[i] = dot(row, row).sqrt();
            }
            self.m = m;
            self.factor_valid = false;
        }
        self.cache_valid = true;
    }

    /// `e <- S^{-1} e` on the first `nr` entries, with `S = Ls Ls'` the Schur
    /// complement of the active rows.
    #[inline]
    fn solve_schur(&mut self, nr: usize) {
        kernel!(
            self.fault,
            cholesky::forward(&self.ls, self.cap, &self.ls_inv, nr, &mut self.e)
        );
        kernel!(
            self.fault,
            cholesky::backward(&self.ls, self.cap, &self.ls_inv, nr, &mut self.e)
        );
    }

    /// Clears the working set (all variables free, no rows).
    fn clear_working_set(&mut self) {
        self.bound.fill(Active::Inactive);
        self.row.fill(Active::Inactive);
        self.lam.fill(0.0);
        self.factor_valid = false;
    }

    /// Makes the stored working set valid for `qp`: fixed variables where
    /// `lower == upper`, no member at an infinite bound, every equality row
    /// included. Invalidates the factors if membership changed.
    fn prepare_working_set(&mut self, qp: &InputQp) {
        if self.cold || !self.settings.warm_start {
            self.clear_working_set();
            self.cold = false;
            self.bounds_valid = false;
        }
        let (lower, upper) = (qp.lower().as_slice(), qp.upper().as_slice());
        let n = self.n;
        let m = qp.m();
        let (lower_a, upper_a) = (qp.lower_a(), qp.upper_a());
        // Same bounds as when the working set was last prepared: the solve
        // since then added members only at finite bounds, so it is still valid.
        if self.bounds_valid
            && m == self.bounds_m
            && same_bits(lower, &self.bounds[..n])
            && same_bits(upper, &self.bounds[n..])
            && same_bits(&lower_a[..m], &self.bounds_a[..m])
            && same_bits(&upper_a[..m], &self.bounds_a[m..2 * m])
        {
            return;
        }
        self.bounds[..n].copy_from_slice(lower);
        self.bounds[n..].copy_from_slice(upper);
        self.bounds_a[..m].copy_from_slice(&lower_a[..m]);
        self.bounds_a[m..2 * m].copy_from_slice(&upper_a[..m]);
        self.bounds_valid = true;
        self.bounds_m = m;
        let tol = self.settings.primal_tol;
        for (((vl, vh), &lo), &hi) in self
            .viol_lo
            .iter_mut()
            .zip(&mut self.viol_hi)
            .zip(lower)
            .zip(upper)
        {
            *vl = lo - tol * (1.0 + lo.abs());
            *vh = hi + tol * (1.0 + hi.abs());
        }
        let mut changed = false;
        let (lam_box, lam_rows) = self.lam.split_at_mut(n);
        for (j, state) in self.bound.iter_mut().enumerate() {
            let new = kept_side(*state, lower[j], upper[j]);
            changed |= set_side(state, new, &mut lam_box[j]);
        }
        for (i, state) in self.row.iter_mut().enumerate() {
            let new = if i >= m {
                Active::Inactive
            } else {
                kept_side(*state, lower_a[i], upper_a[i])
            };
            changed |= set_side(state, new, &mut lam_rows[i]);
        }
        if changed {
            self.factor_valid = false;
        }
    }

    /// Factors the working set from scratch: `L` of `P_FF`, then the rows one
    /// by one; a row dependent on those before it leaves the working set.
    fn refactor(&mut self) -> bool {
        let n = self.n;
        self.free.clear();
        self.fixed.clear();
        for (j, b) in self.bound.iter().enumerate() {
            if *b == Active::Inactive {
                self.free.push(j);
            } else {
                self.fixed.push(j);
            }
        }
        self.unit_valid = false;
        let (l, l_inv) = (&mut self.l, &mut self.l_inv);
        match cholesky::factor_gathered(&self.p, n, &self.free, l, n, l_inv) {
            Ok(()) => {}
            Err(LinalgError::NotPositiveDefinite { .. }) => return false,
            Err(e) => {
                record(&mut self.fault, e);
                return false;
            }
        }
        // Keep the previous order of the rows, then any new members.
        self.list.clear();
        self.list.extend(
            self.rows_w
                .iter()
                .copied()
                .filter(|&i| i < self.m && self.row[i] != Active::Inactive),
        );
        for i in 0..self.m {
            if self.row[i] != Active::Inactive && !self.list.contains(&i) {
                self.list.push(i);
            }
        }
        self.rows_w.clear();
        for c in 0..self.list.len() {
            let i = self.list[c];
            if let Add::Dependent = self.row_column(i) {
                self.row[i] = Active::Inactive;
                self.lam[n + i] = 0.0;
            } else {
                self.commit_row(i);
            }
        }
        self.factor_valid = true;
        true
    }

    /// Projects `z[..nf]` on the span of `V`'s columns: leaves
    /// `e = Ls^{-1} V' z`, `t = S^{-1} V' z` (with one step of
    /// re-orthogonalization) and returns `||z - V t||^2`, the squared part of
    /// `z` outside that span.
    fn project(&mut self) -> f64 {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        let ld = self.cap;
        let (v, z) = (&self.v[..], &self.z[..nf]);
        for (c, e_c) in self.e[..nr].iter_mut().enumerate() {
            *e_c = dot(&v[c * n..c * n + nf], z);
        }
        kernel!(
            self.fault,
            cholesky::forward(&self.ls, ld, &self.ls_inv, nr, &mut self.e)
        );
        self.t[..nr].copy_from_slice(&self.e[..nr]);
        kernel!(
            self.fault,
            cholesky::backward(&self.ls, ld, &self.ls_inv, nr, &mut self.t)
        );
        let (v, g) = (&self.v[..], &mut self.g[..nf]);
        g.copy_from_slice(&self.z[..nf]);
        for (c, &t_c) in self.t[..nr].iter().enumerate() {
            axpy(-t_c, &v[c * n..c * n + nf], g);
        }
        let d = dot(g, g);
        if nr == 0 || d > 1e-2 * dot(&self.z[..nf], &self.z[..nf]) {
            // Little cancellation: the first pass is accurate.
            return d;
        }
        let (v, g) = (&self.v[..], &self.g[..nf]);
        for (c, t2_c) in self.t2[..nr].iter_mut().enumerate() {
            *t2_c = dot(&v[c * n..c * n + nf], g);
        }
        kernel!(
            self.fault,
            cholesky::forward(&self.ls, ld, &self.ls_inv, nr, &mut self.t2)
        );
        kernel!(
            self.fault,
            cholesky::backward(&self.ls, ld, &self.ls_inv, nr, &mut self.t2)
        );
        let (v, g) = (&self.v[..], &mut self.g[..nf]);
        for (c, (t_c, &t2_c)) in self.t[..nr].iter_mut().zip(&self.t2[..nr]).enumerate() {
            axpy(-t2_c, &v[c * n..c * n + nf], g);
            *t_c += t2_c;
        }
        dot(g, g)
    }

    /// Computes `v = L^{-1} a_{i,F}` into `z`, `s = Ls^{-1} V' v` into `e`
    /// and `c = S^{-1} V' v` into `t`, and decides whether row `i` is
    /// independent of the rows in the working set (then the new pivot of
    /// `Ls` is left in `w[0]`).
    fn row_column(&mut self, i: usize) -> Add {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        let a_i = &self.a[i * n..i * n + n];
        for (zq, &j) in self.z.iter_mut().zip(&self.free) {
            *zq = a_i[j];
        }
        let aa = dot(&self.z[..nf], &self.z[..nf]);
        kernel!(
            self.fault,
            cholesky::forward(&self.l, n, &self.l_inv, nf, &mut self.z)
        );
        let vv = dot(&self.z[..nf], &self.z[..nf]);
        let d = self.project();
        if nr < nf && self.independent(d, vv, aa) {
            self.w[0] = d.sqrt();
            Add::Added
        } else {
            Add::Dependent
        }
    }

    /// Whether an entering normal is independent of the working set's rows,
    /// after [`Self::project`] left `d`, the squared part of `z = L^{-1} a_F`
    /// outside the span of `V`, of `vv = |z|^2`; `aa = |a_F|^2`. That
    /// measure is taken in the `P^{-1}` metric, which an ill-conditioned `P`
    /// distorts: two equality rows a thousandth of a radian apart looked
    /// parallel there at a condition number of 1.4e7, and a feasible problem
    /// was reported infeasible. When it says dependent, the Euclidean part
    /// outside the span, `a_F - A_RF' t = L g`, decides, against the same
    /// tolerance.
    fn independent(&self, d: f64, vv: f64, aa: f64) -> bool {
        let tol = self.settings.dependency_tol;
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        if d > tol * vv {
            return true;
        }
        let (n, nf) = (self.n, self.free.len());
        let g = &self.g[..nf];
        let mut rr = 0.0;
        for i in 0..nf {
            let r_i: f64 = (0..=i).map(|j| self.l[j * n + i] * g[j]).sum();
            rr += r_i * r_i;
        }
        rr > tol * aa
    }

    /// Appends row `i` after a successful [`Self::row_column`].
    fn commit_row(&mut self, i: usize) {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        self.v[nr * n..nr * n + nf].copy_from_slice(&self.z[..nf]);
        let ld = self.cap;
        kernel!(
            self.fault,
            cholesky::set_last_row(&mut self.ls, ld, nr, &self.e, self.w[0])
        );
        self.ls_inv[nr] = 1.0 / self.w[0];
        self.rows_w.push(i);
    }

    /// Solves the subproblem on the working set: `u`, and the multipliers of
    /// the members in `lam_star`.
    fn eqp(&mut self, qp: &InputQp) {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        let f = qp.f().as_slice();
        if nf == n && nr == 0 {
            // Nothing in the working set: u = -P^{-1} f (the gradient at 0 is f).
            self.unit_form();
            kernel!(
                self.fault,
                cholesky::solve_gathered_neg(
                    &self.l_unit,
                    n,
                    &self.l_d2,
                    &self.free,
                    f,
                    &mut self.u
                )
            );
            return;
        }
        let (lower, upper) = (qp.lower().as_slice(), qp.upper().as_slice());
        // u_B, and the gradient g = f + P u_B at u = (u_B, 0), over the
        // members in ascending order (u_F is written by the solve below).
        let (u, p, g) = (&mut self.u[..n], &self.p[..n * n], &mut self.g[..n]);
        for (c, &j) in self.fixed.iter().enumerate() {
            let b = if self.bound[j] == Active::Upper {
                upper[j]
            } else {
                lower[j]
            };
            u[j] = b;
            let p_j = &p[j * n..j * n + n];
            if c == 0 {
                // g = f + b p_j in one pass (the same rounding as a copy and an axpy).
                for ((g_i, &f_i), &p_ij) in g.iter_mut().zip(f).zip(p_j) {
                    *g_i = mul_add(b, p_ij, f_i);
                }
            } else {
                axpy(b, p_j, g);
            }
        }
        if self.fixed.is_empty() {
            g.copy_from_slice(f);
        }
        if nr == 0 {
            // Box only: u_F = -P_FF^{-1} g_F in one fused pass.
            self.unit_form();
            let (m, d2) = (&self.l_unit, &self.l_d2);
            kernel!(
                self.fault,
                cholesky::solve_gathered_neg(m, n, d2, &self.free, &self.g, &mut self.u)
            );
        } else {
            for &j in &self.free {
                u[j] = 0.0;
            }
            self.eqp_rows(qp);
        }
        // Bound multipliers from stationarity on B (P is symmetric: row j =
        // column j).
        let (u, p) = (&self.u[..n], &self.p[..n * n]);
        let lam_star = &mut self.lam_star[..n];
        for &j in &self.fixed {
            let mut grad = dot(&p[j * n..j * n + n], u) + f[j];
            for (&e_c, &i) in self.e.iter().zip(&self.rows_w) {
                grad += e_c * self.a[i * n + j];
            }
            lam_star[j] = -grad;
        }
    }

    /// Whether `fixed` (ascending) and `free` partition the variables as
    /// `bound` says; checked in debug builds after every solve.
    fn members_consistent(&self) -> bool {
        let member = |j: usize| self.bound[j] != Active::Inactive;
        self.fixed.windows(2).all(|w| w[0] < w[1])
            && self.fixed.iter().all(|&j| member(j))
            && self.free.iter().all(|&j| !member(j))
            && self.fixed.len() + self.free.len() == self.n
    }

    /// Brings the unit form of `L` up to date.
    fn unit_form(&mut self) {
        if !self.unit_valid {
            let (n, nf) = (self.n, self.free.len());
            kernel!(
                self.fault,
                cholesky::unit_form(
                    &self.l,
                    n,
                    &self.l_inv,
                    nf,
                    &mut self.l_unit,
                    &mut self.l_d2,
                )
            );
            self.unit_valid = true;
        }
    }

    /// The free-block part of [`Self::eqp`] with rows in the working set:
    /// `u_F` and the row multipliers (into `e` and `lam_star`) from the
    /// range-space factor, for the gradient `g` at `u = (u_B, 0)`.
    fn eqp_rows(&mut self, qp: &InputQp) {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        for (zq, &j) in self.z.iter_mut().zip(&self.free) {
            *zq = self.g[j];
        }
        kernel!(
            self.fault,
            cholesky::forward(&self.l, n, &self.l_inv, nf, &mut self.z)
        );
        let (lower_a, upper_a) = (qp.lower_a(), qp.upper_a());
        for c in 0..nr {
            let i = self.rows_w[c];
            let b = row_bound(self.row[i], lower_a, upper_a, i);
            // u holds u_B and zeros on F here.
            let a_b = dot(&self.a[i * n..i * n + n], &self.u);
            self.e[c] = b - a_b + dot(&self.v[c * n..c * n + nf], &self.z[..nf]);
        }
        self.solve_schur(nr);
        for c in 0..nr {
            let mu = -self.e[c];
            self.e[c] = mu;
            self.lam_star[n + self.rows_w[c]] = mu;
            axpy(mu, &self.v[c * n..c * n + nf], &mut self.z[..nf]);
        }
        kernel!(
            self.fault,
            cholesky::backward(&self.l, n, &self.l_inv, nf, &mut self.z)
        );
        for (zq, &j) in self.z.iter().zip(&self.free) {
            self.u[j] = -zq;
        }
    }

    /// One step of iterative refinement of the subproblem's solution (with
    /// rows only; the range-space solve loses accuracy when `P` is ill
    /// conditioned): solves the KKT system again for its residual and
    /// corrects `u`, the row multipliers in `lam` and the bound multipliers.
    fn refine(&mut self, qp: &InputQp) -> bool {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        if nr == 0 {
            return false;
        }
        let f = qp.f().as_slice();
        let (lower_a, upper_a) = (qp.lower_a(), qp.upper_a());
        // The computed (u, mu) satisfy stationarity to rounding (u comes from
        // a backward-stable solve); the range-space error shows in the rows.
        // Refine only if some active row is off by more than rounding.
        let mut needed = false;
        for c in 0..nr {
            let i = self.rows_w[c];
            let b = row_bound(self.row[i], lower_a, upper_a, i);
            let a_i = &self.a[i * n..i * n + n];
            let (ax, mag) = a_i
                .iter()
                .zip(&self.u)
                .fold((0.0, 0.0), |(s, m), (x, y)| (s + x * y, m + (x * y).abs()));
            let r2 = b - ax;
            self.t2[c] = r2;
            needed |= r2.abs() > REFINE_TOL * (b.abs() + mag);
        }
        if !needed {
            return false;
        }
        self.g.copy_from_slice(f);
        for j in 0..n {
            axpy(self.u[j], &self.p[j * n..j * n + n], &mut self.g);
        }
        for c in 0..nr {
            let i = self.rows_w[c];
            axpy(self.lam[n + i], &self.a[i * n..i * n + n], &mut self.g);
        }
        for (zq, &j) in self.z.iter_mut().zip(&self.free) {
            *zq = -self.g[j];
        }
        kernel!(
            self.fault,
            cholesky::forward(&self.l, n, &self.l_inv, nf, &mut self.z)
        );
        for c in 0..nr {
            self.e[c] = dot(&self.v[c * n..c * n + nf], &self.z[..nf]) - self.t2[c];
        }
        self.solve_schur(nr);
        for c in 0..nr {
            axpy(-self.e[c], &self.v[c * n..c * n + nf], &mut self.z[..nf]);
            self.lam[n + self.rows_w[c]] += self.e[c];
        }
        kernel!(
            self.fault,
            cholesky::backward(&self.l, n, &self.l_inv, nf, &mut self.z)
        );
        for (zq, &j) in self.z.iter().zip(&self.free) {
            self.u[j] += zq;
        }
        for &j in &self.fixed {
            let mut grad = dot(&self.p[j * n..j * n + n], &self.u) + f[j];
            for c in 0..nr {
                let i = self.rows_w[c];
                grad += self.lam[n + i] * self.a[i * n + j];
            }
            self.lam[j] = -grad;
        }
        true
    }

    /// Tries to fix variable `j` at `side`; `sgn` is the sign its multiplier
    /// moves with. On dependence, the null direction is left in `dir`.
    fn add_bound(&mut self, j: usize, side: Active, sgn: f64) -> Result<Add, ()> {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        let pos = self.free.iter().position(|&q| q == j).ok_or(())?;
        if nr > 0 {
            // z = L^{-1} e_pos (zero before pos); dependent if it lies in the span of V.
            let z = &mut self.z[..nf];
            z.fill(0.0);
            z[pos] = 1.0;
            kernel!(
                self.fault,
                cholesky::forward_from(&self.l, n, &self.l_inv, pos, nf, z)
            );
            let gg = dot(z, z);
            let d = self.project();
            // The normal e_pos has |a_F|^2 = 1.
            if nr >= nf || !self.independent(d, gg, 1.0) {
                // e_{j,F} = A_RF' c with c = S^{-1} V' z.
                self.dir[j] = sgn;
                for c in 0..nr {
                    self.dir[n + self.rows_w[c]] = -sgn * self.t[c];
                }
                for &b in &self.fixed {
                    let mut s = 0.0;
                    for c in 0..nr {
                        s += self.t[c] * self.a[self.rows_w[c] * n + b];
                    }
                    self.dir[b] = sgn * s;
                }
                return Ok(Add::Dependent);
            }
        }
        kernel!(
            self.fault,
            cholesky::delete(&mut self.l, n, nf, pos, Some((&mut self.v, n, nr)))
        );
        self.unit_valid = false;
        kernel!(
            self.fault,
            cholesky::reciprocals(&self.l, n, pos, nf - 1, &mut self.l_inv)
        );
        self.free.remove(pos);
        let at = self.fixed.partition_point(|&q| q < j);
        self.fixed.insert(at, j);
        self.bound[j] = side;
        if nr > 0 {
            for c in 0..nr {
                self.w[c] = self.v[c * n + nf - 1];
            }
            let downdated = match cholesky::rank1_downdate(&mut self.ls, self.cap, nr, &mut self.w)
            {
                Ok(()) => true,
                Err(LinalgError::NotPositiveDefinite { .. }) => false,
                Err(e) => {
                    record(&mut self.fault, e);
                    false
                }
            };
            if downdated {
                kernel!(
                    self.fault,
                    cholesky::reciprocals(&self.ls, self.cap, 0, nr, &mut self.ls_inv)
                );
            } else {
                // Borderline dependence that passed the test: refactor the rows.
                self.rebuild_rows();
            }
        }
        Ok(Add::Added)
    }

    /// Recomputes `V` and `Ls` from `L` for the rows in the working set,
    /// dropping rows that turn out dependent (a numerical fallback).
    fn rebuild_rows(&mut self) {
        self.list.clear();
        self.list.extend_from_slice(&self.rows_w);
        self.rows_w.clear();
        for c in 0..self.list.len() {
            let i = self.list[c];
            if let Add::Dependent = self.row_column(i) {
                self.row[i] = Active::Inactive;
                self.lam[self.n + i] = 0.0;
            } else {
                self.commit_row(i);
            }
        }
    }

    /// Tries to add row `i` at `side`; on dependence the null direction is in `dir`.
    fn add_row(&mut self, i: usize, side: Active, sgn: f64) -> Add {
        let n = self.n;
        match self.row_column(i) {
            Add::Added => {
                self.commit_row(i);
                self.row[i] = side;
                Add::Added
            }
            Add::Dependent => {
                let nr = self.rows_w.len();
                // a_{i,F} = A_RF' c with c = S^{-1} V' v (in t).
                self.dir[n + i] = sgn;
                for c in 0..nr {
                    self.dir[n + self.rows_w[c]] = -sgn * self.t[c];
                }
                let a_i = &self.a[i * n..i * n + n];
                for &b in &self.fixed {
                    let mut s = -a_i[b];
                    for c in 0..nr {
                        s += self.t[c] * self.a[self.rows_w[c] * n + b];
                    }
                    self.dir[b] = sgn * s;
                }
                Add::Dependent
            }
        }
    }

    /// Frees variable `j` (its bound leaves the working set).
    fn remove_bound(&mut self, j: usize) -> bool {
        let n = self.n;
        let nf = self.free.len();
        let nr = self.rows_w.len();
        let p_j = &self.p[j * n..j * n + n];
        for (zq, &q) in self.z.iter_mut().zip(&self.free) {
            *zq = p_j[q];
        }
        kernel!(
            self.fault,
            cholesky::forward(&self.l, n, &self.l_inv, nf, &mut self.z)
        );
        let d = p_j[j] - dot(&self.z[..nf], &self.z[..nf]);
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let djj = d.sqrt();
        kernel!(
            self.fault,
            cholesky::set_last_row(&mut self.l, n, nf, &self.z, djj)
        );
        self.unit_valid = false;
        self.l_inv[nf] = 1.0 / djj;
        if nr > 0 {
            for c in 0..nr {
                let a_cj = self.a[self.rows_w[c] * n + j];
                let wc = (a_cj - dot(&self.z[..nf], &self.v[c * n..c * n + nf])) / djj;
                self.v[c * n + nf] = wc;
                self.w[c] = wc;
            }
            kernel!(
                self.fault,
                cholesky::rank1_update(&mut self.ls, self.cap, nr, &mut self.w)
            );
            kernel!(
                self.fault,
                cholesky::reciprocals(&self.ls, self.cap, 0, nr, &mut self.ls_inv)
            );
        }
        self.free.push(j);
        if let Some(at) = self.fixed.iter().position(|&q| q == j) {
            self.fixed.remove(at);
        }
        self.bound[j] = Active::Inactive;
        self.lam[j] = 0.0;
        true
    }

    /// Removes the row at position `c` of the working set.
    fn remove_row(&mut self, c: usize) {
        let n = self.n;
        let nr = self.rows_w.len();
        self.v.copy_within((c + 1) * n..nr * n, c * n);
        kernel!(
            self.fault,
            cholesky::delete(&mut self.ls, self.cap, nr, c, None)
        );
        kernel!(
            self.fault,
            cholesky::reciprocals(&self.ls, self.cap, c, nr - 1, &mut self.ls_inv)
        );
        let i = self.rows_w.remove(c);
        self.row[i] = Active::Inactive;
        self.lam[n + i] = 0.0;
    }

    /// Removes constraint `id` (a variable `< n`, else row `id - n`).
    fn remove(&mut self, id: usize) -> bool {
        if id < self.n {
            self.remove_bound(id)
        } else {
            let i = id - self.n;
            match self.rows_w.iter().position(|&r| r == i) {
                Some(c) => {
                    self.remove_row(c);
                    true
                }
                None => false,
            }
        }
    }

    /// The inequality member whose candidate multiplier (`lam_star`) has the
    /// most wrong sign, if any is wrong by more than the dual tolerance.
    fn most_wrong_sign(&self) -> Option<usize> {
        let n = self.n;
        let tol = self.settings.dual_tol;
        let mut best: Option<(usize, f64)> = None;
        let mut consider = |id: usize, side: Active| {
            let sigma = sign(side) * self.lam_star[id];
            if side != Active::Equal && sigma < -tol && best.is_none_or(|(_, b)| sigma < b) {
                best = Some((id, sigma));
            }
        };
        for &j in &self.fixed {
            consider(j, self.bound[j]);
        }
        for &i in &self.rows_w {
            consider(n + i, self.row[i]);
        }
        best.map(|(id, _)| id)
    }

    /// The largest step `alpha in [0, 1)` along `lam_star - lam` that keeps
    /// the inequality members' multipliers of the right sign, and the member
    /// that blocks it; `None` if `lam_star` is dual feasible.
    fn blocking(&self) -> Option<(usize, f64)> {
        let tol = self.settings.dual_tol;
        self.first_blocking(|id, s| {
            let star = s * self.lam_star[id];
            (star < -tol).then(|| {
                let now = (s * self.lam[id]).max(0.0);
                now / (now - star)
            })
        })
    }

    /// Like [`Self::blocking`] for a step along `dir` (unbounded: `None`).
    fn blocking_ray(&self) -> Option<(usize, f64)> {
        self.first_blocking(|id, s| {
            let rate = s * self.dir[id];
            (rate < 0.0).then(|| {
                let now = (s * self.lam[id]).max(0.0);
                now / -rate
            })
        })
    }

    /// The inequality member that blocks first and its step: `step(id, s)`
    /// is the step at which the multiplier of member `id` (sign `s` at its
    /// side) reaches zero, `None` if it does not; ties go to the first
    /// member (variables, then rows, each ascending).
    #[inline(always)]
    fn first_blocking(&self, step: impl Fn(usize, f64) -> Option<f64>) -> Option<(usize, f64)> {
        let n = self.n;
        let mut best: Option<(usize, f64)> = None;
        let mut consider = |id: usize, side: Active| {
            if side == Active::Equal {
                return;
            }
            if let Some(alpha) = step(id, sign(side))
                && best.is_none_or(|(_, a)| alpha < a)
            {
                best = Some((id, alpha));
            }
        };
        for &j in &self.fixed {
            consider(j, self.bound[j]);
        }
        for &i in &self.rows_w {
            consider(n + i, self.row[i]);
        }
        best
    }

    /// `lam <- lam + alpha (lam_star - lam)` on the members.
    fn step_toward_star(&mut self, alpha: f64) {
        let n = self.n;
        for &j in &self.fixed {
            self.lam[j] += alpha * (self.lam_star[j] - self.lam[j]);
        }
        for &i in &self.rows_w {
            let id = n + i;
            self.lam[id] += alpha * (self.lam_star[id] - self.lam[id]);
        }
    }

    /// `lam <- lam + alpha dir` on the members and the entering constraint `k`.
    fn step_along_ray(&mut self, alpha: f64, k: usize) {
        let n = self.n;
        for &j in &self.fixed {
            self.lam[j] += alpha * self.dir[j];
        }
        for &i in &self.rows_w {
            self.lam[n + i] += alpha * self.dir[n + i];
        }
        self.lam[k] += alpha * self.dir[k];
    }

    /// `lam <- lam_star` on the members.
    fn accept_star(&mut self) {
        let n = self.n;
        for &j in &self.fixed {
            self.lam[j] = self.lam_star[j];
        }
        for &i in &self.rows_w {
            self.lam[n + i] = self.lam_star[n + i];
        }
    }

    /// The most violated constraint outside the working set at `u`:
    /// `(id, side, sign of its multiplier)`.
    fn most_violated(&self, qp: &InputQp) -> Option<(usize, Active, f64)> {
        let n = self.n;
        let tol = self.settings.primal_tol;
        let (lower, upper) = (qp.lower().as_slice(), qp.upper().as_slice());
        if self.m == 0 && !self.any_box_violation() {
            // The usual outcome, decided by one branch-free pass.
            return None;
        }
        let mut best: Option<(usize, Active, f64)> = None;
        let mut best_v = 0.0;
        // Over all variables in index order (zipped: no bounds checks),
        // against the widened bounds cached by `prepare_working_set`.
        let vars = self.bound.iter().zip(&self.u);
        let limits = self
            .viol_lo
            .iter()
            .zip(&self.viol_hi)
            .zip(lower.iter().zip(upper));
        for (j, ((&state, &x), ((&vl, &vh), (&lo, &hi)))) in vars.zip(limits).enumerate() {
            if state != Active::Inactive {
                continue;
            }
            if x < vl && lo - x > best_v {
                best_v = lo - x;
                best = Some((j, Active::Lower, -1.0));
            } else if x > vh && x - hi > best_v {
                best_v = x - hi;
                best = Some((j, Active::Upper, 1.0));
            }
        }
        let (lower_a, upper_a) = (qp.lower_a(), qp.upper_a());
        for i in 0..self.m {
            if self.row[i] != Active::Inactive {
                continue;
            }
            let ax = dot(&self.a[i * n..i * n + n], &self.u);
            let (lo, hi) = (lower_a[i], upper_a[i]);
            let scale = self.a_norm[i].max(f64::MIN_POSITIVE);
            let equal = lo == hi;
            if lo - ax > tol * (1.0 + lo.abs()) && (lo - ax) / scale > best_v {
                best_v = (lo - ax) / scale;
                let side = if equal { Active::Equal } else { Active::Lower };
                best = Some((n + i, side, -1.0));
            } else if ax - hi > tol * (1.0 + hi.abs()) && (ax - hi) / scale > best_v {
                best_v = (ax - hi) / scale;
                let side = if equal { Active::Equal } else { Active::Upper };
                best = Some((n + i, side, 1.0));
            }
        }
        best
    }

    /// Whether some variable lies outside its widened bounds. A member of
    /// the working set sits exactly at its (finite) bound, inside the widened
    /// one, so no mask is needed and the pass has no branches.
    fn any_box_violation(&self) -> bool {
        let limits = self.viol_lo.iter().zip(&self.viol_hi);
        self.u
            .iter()
            .zip(limits)
            .fold(false, |any, (&x, (&lo, &hi))| any | (x < lo) | (x > hi))
    }

    fn add(&mut self, id: usize, side: Active, sgn: f64) -> Result<Add, ()> {
        if id < self.n {
            self.add_bound(id, side, sgn)
        } else {
            Ok(self.add_row(id - self.n, side, sgn))
        }
    }

    /// The dual active-set iteration from the prepared working set.
    fn run(&mut self, qp: &InputQp, iterations: &mut usize) -> Status {
        if !self.factor_valid && !self.refactor() {
            return Status::NumericalFailure;
        }
        let max = self.settings.max_iterations;
        self.eqp(qp);
        // Warm-start recovery: drop wrong-sign members one at a time.
        while let Some(id) = self.most_wrong_sign() {
            if *iterations >= max {
                return Status::IterationLimit;
            }
            if !self.remove(id) {
                return Status::NumericalFailure;
            }
            *iterations += 1;
            self.eqp(qp);
        }
        self.accept_star();
        // Iterative refinement (with rows) is lazy: once the accepted
        // subproblem looks optimal, or before a dependent entering constraint
        // is declared unsatisfiable; both checks are then repeated.
        let mut refined = false;
        loop {
            if *iterations >= max {
                return Status::IterationLimit;
            }
            let Some((k, side, sgn)) = self.most_violated(qp) else {
                if !refined && self.refine(qp) {
                    refined = true;
                    continue;
                }
                return Status::Optimal;
            };
            self.lam[k] = 0.0;
            // Add k, stepping along null directions while it is dependent.
            let mut ray_steps = 0;
            let mut recheck = false;
            loop {
                match self.add(k, side, sgn) {
                    Err(()) => return Status::NumericalFailure,
                    Ok(Add::Added) => break,
                    Ok(Add::Dependent) => {
                        let Some((i, alpha)) = self.blocking_ray() else {
                            if ray_steps == 0 && !refined && !self.rows_w.is_empty() {
                                recheck = true;
                                break;
                            }
                            return Status::Infeasible;
                        };
                        self.step_along_ray(alpha, k);
                        if !self.remove(i) {
                            return Status::NumericalFailure;
                        }
                        ray_steps += 1;
                        *iterations += 1;
                        if *iterations >= max {
                            return Status::IterationLimit;
                        }
                    }
                }
            }
            if recheck {
                self.lam[k] = 0.0;
                if self.refine(qp) {
                    refined = true;
                    continue;
                }
                return Status::Infeasible;
            }
            *iterations += 1;
            // Walk toward the subproblem's multipliers, dropping blockers.
            loop {
                self.eqp(qp);
                match self.blocking() {
                    None => {
                        self.accept_star();
                        refined = false;
                        break;
                    }
                    Some((i, alpha)) => {
                        self.step_toward_star(alpha);
                        if !self.remove(i) {
                            return Status::NumericalFailure;
                        }
                        *iterations += 1;
                        if *iterations >= max {
                            self.eqp(qp);
                            return Status::IterationLimit;
                        }
                    }
                }
            }
        }
    }

    fn write_solution(&self, qp: &InputQp, sol: &mut Solution, status: Status, iterations: usize) {
        let n = self.n;
        let m = qp.m();
        sol.u.as_mut_slice().copy_from_slice(&self.u);
        // A member's multiplier is `lam`, a non-member's is zero.
        let (lam_box, lam_rows) = self.lam.split_at(n);
        sol.box_active.copy_from_slice(&self.bound);
        let y_box = sol.y_box.as_mut_slice();
        y_box.fill(0.0);
        for &j in &self.fixed {
            y_box[j] = lam_box[j];
        }
        let y_rows = sol.y_rows.as_mut_slice();
        sol.rows_active.fill(Active::Inactive);
        y_rows.fill(0.0);
        for (i, &side) in self.row[..m].iter().enumerate() {
            if side != Active::Inactive {
                sol.rows_active[i] = side;
                y_rows[i] = lam_rows[i];
            }
        }
        sol.objective = if status == Status::Optimal {
            // At a stationary point u'Pu = -(f'u + y'u + mu'A u) with A u = b on
            // the active rows: no n^2 product needed. (Non-finite u or
            // multipliers make it non-finite, which the caller checks.)
            let (lower_a, upper_a) = (qp.lower_a(), qp.upper_a());
            let mut yb = 0.0;
            for &j in &self.fixed {
                yb += lam_box[j] * self.u[j];
            }
            for &i in &self.rows_w {
                let b = row_bound(self.row[i], lower_a, upper_a, i);
                yb += lam_rows[i] * b;
            }
            0.5 * (dot(qp.f().as_slice(), &self.u) - yb)
        } else {
            objective(&self.p, qp.f().as_slice(), &self.u)
        };
        sol.status = status;
        sol.iterations = iterations;
        sol.rows_ignored = false;
    }
}

/// The bound an active row `i` holds: upper at [`Active::Upper`], else lower
/// (equal to upper for an equality).
#[inline]
fn row_bound(side: Active, lower_a: &[f64], upper_a: &[f64], i: usize) -> f64 {
    if side == Active::Upper {
        upper_a[i]
    } else {
        lower_a[i]
    }
}

/// The side of a bound or row for its new bounds `lo`, `hi`: fixed where
/// they are equal, kept where its bound is still finite, else out.
#[inline]
fn kept_side(side: Active, lo: f64, hi: f64) -> Active {
    if lo == hi {
        Active::Equal
    } else {
        match side {
            Active::Lower if lo.is_finite() => Active::Lower,
            Active::Upper if hi.is_finite() => Active::Upper,
            _ => Active::Inactive,
        }
    }
}

/// Sets a side to `new`; a constraint that enters or leaves the working set
/// starts from a zero multiplier `lam`. Whether it entered or left.
#[inline]
fn set_side(side: &mut Active, new: Active, lam: &mut f64) -> bool {
    let moved = (new == Active::Inactive) != (*side == Active::Inactive);
    if moved {
        *lam = 0.0;
    }
    *side = new;
    moved
}

/// `+1` at an upper bound, `-1` at a lower one, `0` for an equality.
#[inline]
fn sign(side: Active) -> f64 {
    match side {
        Active::Upper => 1.0,
        Active::Lower => -1.0,
        _ => 0.0,
    }
}

impl InputSolver for ActiveSet {
    fn name(&self) -> &str {
        "active-set"
    }

    fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
        self.settings.validate()?;
        let cap = row_capacity;
        self.n = n;
        self.cap = cap;
        self.p = vec![0.0; n * n];
        self.a = vec![0.0; cap * n];
        self.a_cm = vec![0.0; cap * n];
        self.a_norm = vec![0.0; cap];
        self.m = 0;
        self.cache_valid = false;
        self.factor_valid = false;
        self.cold = true;
        self.bounds = vec![0.0; 2 * n];
        self.bounds_a = vec![0.0; 2 * cap];
        self.bounds_valid = false;
        self.bounds_m = 0;
        self.viol_lo = vec![0.0; n];
        self.viol_hi = vec![0.0; n];
        self.bound = vec![Active::Inactive; n];
        self.row = vec![Active::Inactive; cap];
        self.free = Vec::with_capacity(n);
        self.fixed = Vec::with_capacity(n);
        self.rows_w = Vec::with_capacity(cap);
        self.l = vec![0.0; n * n];
        self.l_inv = vec![0.0; n];
        self.l_unit = vec![0.0; n * n];
        self.l_d2 = vec![0.0; n];
        self.unit_valid = false;
        self.v = vec![0.0; n * cap.max(1)];
        self.ls = vec![0.0; cap * cap];
        self.ls_inv = vec![0.0; cap];
        self.u = vec![0.0; n];
        self.lam = vec![0.0; n + cap];
        self.lam_star = vec![0.0; n + cap];
        self.dir = vec![0.0; n + cap];
        self.g = vec![0.0; n];
        self.z = vec![0.0; n];
        self.e = vec![0.0; cap];
        self.w = vec![0.0; cap.max(1)];
        self.t = vec![0.0; cap];
        self.t2 = vec![0.0; cap];
        self.list = Vec::with_capacity(cap);
        Ok(())
    }

    fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
        check_sizes("active-set: n", self.n, self.cap, qp, solution)?;
        self.refresh_cache(qp);
        self.prepare_working_set(qp);
        let mut iterations = 0;
        let status = self.run(qp, &mut iterations);
        if let Some(e) = self.fault.take() {
            // A kernel refused its buffers: reported, and nothing of this
            // solve's state is reused.
            self.cold = true;
            self.factor_valid = false;
            return Err(e.into());
        }
        debug_assert!(
            self.members_consistent(),
            "member lists out of step with the bounds"
        );
        self.write_solution(qp, solution, status, iterations);
        let finite = if status == Status::Optimal {
            solution.objective.is_finite()
        } else {
            all_finite(solution)
        };
        if status == Status::NumericalFailure || !finite {
            solution.status = Status::NumericalFailure;
            self.cold = true;
            self.factor_valid = false;
        } else if status != Status::Optimal {
            // Keep the working set for the warm start, but refactor it.
            self.factor_valid = false;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.cold = true;
        self.bounds_valid = false;
        self.factor_valid = false;
    }
}
