//! The interior-point solver Clarabel as an [`InputSolver`].
//!
//! The box and the rows become conic constraints `A_c u + s = b_c`:
//! `[I; -I; A; -A] u <= [upper; -lower; upper_a; -lower_a]` in a nonnegative
//! cone, except that a bound with `lower == upper` (a fixed input, or an
//! equality row) becomes one row `e_j' u = lower_j` in a zero cone: two
//! opposite inequalities would leave the interior-point method no strictly
//! feasible point. Infinite bounds are left out (Clarabel needs finite `b`
//! once presolve is off). The solver is persistent: it is built once for a
//! structure (which bounds are finite or equal, how many rows) with presolve
//! off, and later solves of the same structure refresh `P`, `q`, `A_c` and
//! `b_c` in place (`update_P`, `update_q`, `update_A`, `update_b`). A change of
//! structure rebuilds it (that allocates; a control loop with fixed limits
//! and a fixed number of rows never does). Clarabel has no warm start: every
//! solve starts from its own initial point.
//!
//! Multipliers: Clarabel's stationarity is `P u + q + A_c' z = 0` with
//! `z >= 0` on the nonnegative cone, so the signed multiplier of a bound is
//! `z_upper - z_lower` (and `z` itself on the zero cone).

use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use serde::{Deserialize, Serialize};

use crate::core::shared::{check_sizes, objective};
use crate::{InputQp, InputSolver, KktWorkspace, QpError, Solution, Status, kkt_residual_with};

/// Settings of [`Clarabel`]. The tolerances are tighter than Clarabel's
/// defaults (1e-8). Clarabel measures them on its equilibrated data: with
/// 1e-10 the unscaled KKT residual of [`crate::kkt_residual`] still reached
/// 2e-8 on rare problems with condition number 1e6, and 1e-12 everywhere
/// makes other ill-conditioned problems stall ("almost solved"). So each
/// solve is checked against `kkt_tol` and retried once at `retry_tol`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClarabelSettings {
    /// Interior-point iteration cap (default 200).
    pub max_iter: u32,
    /// Absolute duality-gap tolerance (default 1e-10).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance (default 1e-10).
    pub tol_gap_rel: f64,
    /// Feasibility tolerance (default 1e-10).
    pub tol_feas: f64,
    /// KT-ratio tolerance (default 1e-8).
    pub tol_ktratio: f64,
    /// Ruiz equilibration of the data in the primary solver (default false:
    /// on the recorded sequences it needed retries on about half of the
    /// solves, while without it none did). When a solve misses `kkt_tol` even at
    /// `retry_tol`, a second solver with the opposite setting is tried: some
    /// ill-conditioned or fully fixed problems stall with equilibration,
    /// some benign ones without it.
    pub equilibrate: bool,
    /// A bound is reported active when `u` is within
    /// `active_tol * (1 + |bound|)` of it (default 1e-7).
    pub active_tol: f64,
    /// A solve counts as [`Status::Optimal`] only if the scaled KKT residual
    /// of [`crate::kkt_residual`] is at most this (default 1e-9).
    pub kkt_tol: f64,
    /// Gap and feasibility tolerance of the one retry made when the first
    /// solve misses `kkt_tol` (default 1e-12).
    pub retry_tol: f64,
    /// Clarabel's static regularization of its KKT system (default 1e-8,
    /// Clarabel's own).
    pub static_regularization: f64,
    /// The static regularization of the retry (default 1e-12). When the
    /// smallest eigenvalue of `P` is near the regularization (condition
    /// numbers beyond about 1e7 at unit scale), the regularized problem
    /// can stall with "insufficient progress" under either equilibration
    /// setting; a smaller one then converges.
    pub retry_static_regularization: f64,
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        Self {
            max_iter: 200,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            tol_ktratio: 1e-8,
            equilibrate: false,
            active_tol: 1e-7,
            kkt_tol: 1e-9,
            retry_tol: 1e-12,
            static_regularization: 1e-8,
            retry_static_regularization: 1e-12,
        }
    }
}

impl ClarabelSettings {
    /// Checks that the settings are usable.
    pub fn validate(&self) -> Result<(), QpError> {
        let bad = |field: &'static str| {
            Err(QpError::Setting {
                solver: "clarabel",
                field,
                reason: "must be positive and finite".to_string(),
            })
        };
        if self.max_iter == 0 {
            return bad("max_iter");
        }
        for (field, v) in [
            ("tol_gap_abs", self.tol_gap_abs),
            ("tol_gap_rel", self.tol_gap_rel),
            ("tol_feas", self.tol_feas),
            ("tol_ktratio", self.tol_ktratio),
            ("active_tol", self.active_tol),
            ("kkt_tol", self.kkt_tol),
            ("retry_tol", self.retry_tol),
            ("static_regularization", self.static_regularization),
            (
                "retry_static_regularization",
                self.retry_static_regularization,
            ),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(field);
            }
        }
        Ok(())
    }

    /// These settings at the retry's tolerances and regularization.
    fn retry(&self) -> Self {
        Self {
            tol_gap_abs: self.retry_tol,
            tol_gap_rel: self.retry_tol,
            tol_feas: self.retry_tol,
            static_regularization: self.retry_static_regularization,
            ..self.clone()
        }
    }

    fn to_clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_iter: self.max_iter,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            tol_ktratio: self.tol_ktratio,
            equilibrate_enable: self.equilibrate,
            static_regularization_constant: self.static_regularization,
            ..DefaultSettings::default()
        }
    }
}

/// What one conic row of Clarabel stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    /// Box bound of variable `j`.
    Box(usize),
    /// General row `i`.
    Row(usize),
}

/// Kind of a bound pair, the structure key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Free,
    Upper,
    Lower,
    Both,
    Equal,
}

fn kind(lo: f64, hi: f64) -> Kind {
    match (lo == hi, lo.is_finite(), hi.is_finite()) {
        (true, _, _) => Kind::Equal,
        (false, true, true) => Kind::Both,
        (false, true, false) => Kind::Lower,
        (false, false, true) => Kind::Upper,
        (false, false, false) => Kind::Free,
    }
}

/// Clarabel behind the [`InputSolver`] trait; see the module documentation.
pub struct Clarabel {
    settings: ClarabelSettings,
    n: usize,
    cap: usize,
    key: Vec<Kind>,
    /// Conic rows: what each stands for and its sign (+1 upper/equal, -1 lower).
    rows: Vec<(Target, f64)>,
    n_zero: usize,
    p_vals: Vec<f64>,
    a_vals: Vec<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
    ws: KktWorkspace,
    backup: Solution,
    /// `[primary, fallback]`: built with equilibration on and off (the
    /// primary as configured); the fallback is built only when needed.
    solvers: [Option<DefaultSolver<f64>>; 2],
    /// Whether each solver holds the current problem's data.
    current: [bool; 2],
    /// Which solver produced the last result.
    last: usize,
}

impl std::fmt::Debug for Clarabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Clarabel")
            .field("settings", &self.settings)
            .field("n", &self.n)
            .field("rows", &self.rows.len())
            .finish()
    }
}

impl Default for Clarabel {
    fn default() -> Self {
        Self::new(ClarabelSettings::default())
    }
}

impl Clarabel {
    /// A Clarabel solver with the given settings (call [`InputSolver::setup`] first).
    pub fn new(settings: ClarabelSettings) -> Self {
        Self {
            settings,
            n: 0,
            cap: 0,
            key: Vec::new(),
            rows: Vec::new(),
            n_zero: 0,
            p_vals: Vec::new(),
            a_vals: Vec::new(),
            b: Vec::new(),
            q: Vec::new(),
            ws: KktWorkspace::default(),
            backup: Solution::new(0, 0),
            solvers: [None, None],
            current: [false; 2],
            last: 0,
        }
    }

    /// Clarabel's own status of the last solve (for diagnostics).
    pub fn raw_status(&self) -> Option<String> {
        self.solvers[self.last]
            .as_ref()
            .map(|s| format!("{:?}", s.solution.status))
    }

    /// The structure of `qp` as seen by Clarabel.
    fn structure_matches(&self, qp: &InputQp) -> bool {
        let n = self.n;
        if self.solvers[0].is_none() || self.key.len() != n + qp.m() {
            return false;
        }
        let (lo, hi) = (qp.lower(), qp.upper());
        let (lo_a, hi_a) = (qp.lower_a(), qp.upper_a());
        (0..n).all(|j| self.key[j] == kind(lo[j], hi[j]))
            && (0..qp.m()).all(|i| self.key[n + i] == kind(lo_a[i], hi_a[i]))
    }

    /// Lays out the conic rows for the structure of `qp`.
    fn layout(&mut self, qp: &InputQp) {
        let n = self.n;
        let m = qp.m();
        let (lo, hi) = (qp.lower(), qp.upper());
        let (lo_a, hi_a) = (qp.lower_a(), qp.upper_a());
        self.key.clear();
        self.key.extend((0..n).map(|j| kind(lo[j], hi[j])));
        self.key.extend((0..m).map(|i| kind(lo_a[i], hi_a[i])));
        let target = |c: usize| {
            if c < n {
                Target::Box(c)
            } else {
                Target::Row(c - n)
            }
        };
        self.rows.clear();
        for (c, k) in self.key.iter().enumerate() {
            if *k == Kind::Equal {
                self.rows.push((target(c), 1.0));
            }
        }
        self.n_zero = self.rows.len();
        for (c, k) in self.key.iter().enumerate() {
            if matches!(k, Kind::Upper | Kind::Both) {
                self.rows.push((target(c), 1.0));
            }
        }
        for (c, k) in self.key.iter().enumerate() {
            if matches!(k, Kind::Lower | Kind::Both) {
                self.rows.push((target(c), -1.0));
            }
        }
    }

    /// Values of the upper triangle of `P`, column by column.
    fn fill_p(&mut self, qp: &InputQp) {
        let p = qp.p();
        self.p_vals.clear();
        for j in 0..self.n {
            for i in 0..=j {
                self.p_vals.push(p[(i, j)]);
            }
        }
    }

    /// Values of `A_c` column by column in the pattern of [`Self::pattern`]
    /// (rows of general constraints are dense, explicit zeros kept).
    fn fill_a(&mut self, qp: &InputQp) {
        let a = qp.a();
        self.a_vals.clear();
        for j in 0..self.n {
            for &(t, s) in &self.rows {
                match t {
                    Target::Box(jj) if jj == j => self.a_vals.push(s),
                    Target::Box(_) => {}
                    Target::Row(i) => self.a_vals.push(s * a[(i, j)]),
                }
            }
        }
    }

    fn pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..self.n {
            for (r, &(t, _)) in self.rows.iter().enumerate() {
                match t {
                    Target::Box(jj) if jj != j => {}
                    _ => rowval.push(r),
                }
            }
            colptr.push(rowval.len());
        }
        (colptr, rowval)
    }

    fn fill_b(&mut self, qp: &InputQp) {
        let (lo, hi) = (qp.lower(), qp.upper());
        let (lo_a, hi_a) = (qp.lower_a(), qp.upper_a());
        self.b.clear();
        for (r, &(t, s)) in self.rows.iter().enumerate() {
            let (l, h) = match t {
                Target::Box(j) => (lo[j], hi[j]),
                Target::Row(i) => (lo_a[i], hi_a[i]),
            };
            self.b.push(if r < self.n_zero || s > 0.0 { h } else { -l });
        }
    }

    /// Builds solver `which` (0 primary, 1 fallback) for the data filled in.
    fn build(&mut self, qp: &InputQp, which: usize) -> Result<(), QpError> {
        let n = self.n;
        let mut p_colptr = vec![0];
        let mut p_rowval = Vec::with_capacity(self.p_vals.len());
        for j in 0..n {
            p_rowval.extend(0..=j);
            p_colptr.push(p_rowval.len());
        }
        let p = CscMatrix::new(n, n, p_colptr, p_rowval, self.p_vals.clone());
        let (colptr, rowval) = self.pattern();
        let a = CscMatrix::new(self.rows.len(), n, colptr, rowval, self.a_vals.clone());
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        if self.n_zero > 0 {
            cones.push(ZeroConeT(self.n_zero));
        }
        if self.rows.len() > self.n_zero {
            cones.push(NonnegativeConeT(self.rows.len() - self.n_zero));
        }
        let mut settings = self.settings.to_clarabel();
        if which == 1 {
            settings.equilibrate_enable = !settings.equilibrate_enable;
        }
        let solver = DefaultSolver::new(&p, qp.f().as_slice(), &a, &self.b, &cones, settings)
            .map_err(|e| QpError::Backend {
                solver: "clarabel",
                reason: e.to_string(),
            })?;
        self.solvers[which] = Some(solver);
        self.current[which] = true;
        Ok(())
    }

    /// Copies Clarabel's last result into `sol`; returns the mapped status
    /// (`Optimal` or `NumericalFailure` for Clarabel's solved and almost
    /// solved, judged afterwards by the KKT check).
    fn read_result(&self, qp: &InputQp, sol: &mut Solution, which: usize) -> Status {
        let n = self.n;
        let Some(solver) = self.solvers[which].as_ref() else {
            return Status::NumericalFailure;
        };
        let res = &solver.solution;
        let mut status = map_status(res.status);
        let finite = res.x.iter().all(|x| x.is_finite()) && res.z.iter().all(|x| x.is_finite());
        let (lo, hi) = (qp.lower(), qp.upper());
        for j in 0..n {
            sol.u[j] = if finite {
                res.x[j]
            } else {
                0.0_f64.clamp(lo[j], hi[j])
            };
        }
        sol.y_box.fill(0.0);
        sol.y_rows.fill(0.0);
        if finite {
            for (&(t, s), &z) in self.rows.iter().zip(&res.z) {
                match t {
                    Target::Box(j) => sol.y_box[j] += s * z,
                    Target::Row(i) => sol.y_rows[i] += s * z,
                }
            }
        } else if status != Status::Infeasible {
            status = Status::NumericalFailure;
        }
        sol.classify_active(qp, self.settings.active_tol);
        sol.objective = objective(qp.p().as_slice(), qp.f().as_slice(), sol.u.as_slice());
        sol.iterations = res.iterations as usize;
        sol.rows_ignored = false;
        sol.status = status;
        status
    }

    /// Refreshes solver `which` with the data filled in (`P`, `q`, `A`, `b`).
    fn update(&mut self, qp: &InputQp, which: usize) -> Result<(), QpError> {
        let backend =
            |e: ::clarabel::solver::implementations::default::DataUpdateError| QpError::Backend {
                solver: "clarabel",
                reason: e.to_string(),
            };
        if let Some(s) = self.solvers[which].as_mut() {
            s.update_P(&self.p_vals).map_err(backend)?;
            self.q.clear();
            self.q.extend_from_slice(qp.f().as_slice());
            s.update_q(&self.q).map_err(backend)?;
            if !self.a_vals.is_empty() {
                s.update_A(&self.a_vals).map_err(backend)?;
                s.update_b(&self.b).map_err(backend)?;
            }
        }
        self.current[which] = true;
        Ok(())
    }

    /// Solves with solver `which` (built or refreshed as needed), at the
    /// retry tolerance if `tight`; reads the result into `sol` and returns
    /// Clarabel's mapped status and the scaled KKT residual.
    fn attempt(
        &mut self,
        qp: &InputQp,
        sol: &mut Solution,
        which: usize,
        tight: bool,
    ) -> Result<(Status, f64), QpError> {
        if self.solvers[which].is_none() {
            self.build(qp, which)?;
        } else if !self.current[which] {
            self.update(qp, which)?;
        }
        // The settings solver `which` was built with, and the retry's.
        let mut normal = self.settings.clone();
        normal.equilibrate = self.settings.equilibrate != (which == 1);
        if let Some(solver) = self.solvers[which].as_mut() {
            let changed = tight && solver.update_settings(normal.retry().to_clarabel()).is_ok();
            solver.solve();
            if changed {
                let _ = solver.update_settings(normal.to_clarabel());
            }
        }
        self.last = which;
        let status = self.read_result(qp, sol, which);
        let r = kkt_residual_with(qp, sol, &mut self.ws).max();
        Ok((status, if r.is_nan() { f64::INFINITY } else { r }))
    }
}

fn map_status(s: SolverStatus) -> Status {
    match s {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Status::Optimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Status::Infeasible,
        SolverStatus::MaxIterations | SolverStatus::MaxTime => Status::IterationLimit,
        // Dual infeasibility (unbounded, impossible for a definite P),
        // numerical errors and lack of progress; the solve is judged by the
        // KKT check afterwards.
        _ => Status::NumericalFailure,
    }
}

impl InputSolver for Clarabel {
    fn name(&self) -> &str {
        "clarabel"
    }

    fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
        self.settings.validate()?;
        self.n = n;
        self.cap = row_capacity;
        self.solvers = [None, None];
        self.current = [false; 2];
        self.key.clear();
        self.ws = KktWorkspace::new(n, row_capacity);
        self.backup = Solution::new(n, row_capacity);
        Ok(())
    }

    fn solve(&mut self, qp: &InputQp, sol: &mut Solution) -> Result<(), QpError> {
        let n = self.n;
        check_sizes("clarabel: n", n, self.cap, qp, sol)?;
        if !self.structure_matches(qp) {
            self.layout(qp);
            self.solvers = [None, None];
        }
        self.fill_p(qp);
        self.fill_a(qp);
        self.fill_b(qp);
        self.current = [false; 2];
        // Accept only what passes our own unscaled KKT check. Otherwise try
        // again at the tighter tolerance, then with the other equilibration
        // setting (each helps on problems where the other stalls), and keep
        // the best answer.
        let kkt_tol = self.settings.kkt_tol;
        let mut iterations = 0;
        let mut best: Option<(Status, f64)> = None;
        let mut infeasible = false;
        for (which, tight) in [(0, false), (0, true), (1, false)] {
            let (status, r) = self.attempt(qp, sol, which, tight)?;
            iterations += sol.iterations;
            if status == Status::Infeasible {
                infeasible = true;
                if which == 0 && !tight {
                    break;
                }
            }
            let ok = status == Status::Optimal && r <= kkt_tol;
            if best.is_none_or(|(_, rb)| r < rb) {
                self.backup.clone_from(sol);
                best = Some((status, r));
            }
            if ok {
                break;
            }
        }
        sol.clone_from(&self.backup);
        sol.iterations = iterations;
        sol.status = match best {
            Some((Status::Optimal, r)) if r <= kkt_tol => Status::Optimal,
            _ if infeasible => Status::Infeasible,
            Some((Status::IterationLimit, _)) => Status::IterationLimit,
            _ => Status::NumericalFailure,
        };
        Ok(())
    }

    fn reset(&mut self) {}
}
