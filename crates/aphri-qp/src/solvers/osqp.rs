//! The ADMM solver OSQP (crate `osqp` 0.6, bundled C sources, cargo feature
//! `osqp`) as an [`InputSolver`]. The settings are always compiled so that a
//! configuration naming `osqp` parses in every build.
//!
//! The structure is fixed at the first solve: `P` as a dense upper triangle
//! and `A_o = [I; A]` with `row_capacity` dense rows (unused rows are zero
//! with bounds `(-inf, inf)`), so that `update_P`, `update_A`,
//! `update_lin_cost` and `update_bounds` refresh the data in place and OSQP
//! warm-starts from its previous iterate. Infinite bounds are passed as
//! `+-1e30` (OSQP's infinity). OSQP's stationarity `P u + q + A_o' y = 0` with
//! `y > 0` at an upper bound is already the signed convention of
//! [`crate::Solution`]. The data scaling is computed from the first problem.

use serde::{Deserialize, Serialize};

use crate::QpError;

/// Settings of the OSQP solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OsqpSettings {
    /// Absolute tolerance (default 1e-6).
    pub eps_abs: f64,
    /// Relative tolerance (default 1e-6).
    pub eps_rel: f64,
    /// ADMM iteration cap (default 10000).
    pub max_iter: u32,
    /// Solution polishing (default true): an equality-constrained solve on
    /// the guessed active set, which makes the result accurate when it succeeds.
    pub polish: bool,
    /// Warm start from the previous solution (default true).
    pub warm_start: bool,
    /// Adaptive step `rho` (default true).
    pub adaptive_rho: bool,
    /// ADMM iterations between adaptations of `rho` (default 25). `0` is
    /// OSQP's automatic choice, a fraction of the measured set-up time: the
    /// iterates then depend on the machine's speed and load, and the same
    /// sequence of problems gave 67 or 82 mean iterations in two runs.
    pub adaptive_rho_interval: u32,
    /// A bound is reported active when `u` is within
    /// `active_tol * (1 + |bound|)` of it (default 1e-6).
    pub active_tol: f64,
}

impl Default for OsqpSettings {
    fn default() -> Self {
        Self {
            eps_abs: 1e-6,
            eps_rel: 1e-6,
            max_iter: 10_000,
            polish: true,
            warm_start: true,
            adaptive_rho: true,
            adaptive_rho_interval: 25,
            active_tol: 1e-6,
        }
    }
}

impl OsqpSettings {
    /// Checks that the settings are usable.
    pub fn validate(&self) -> Result<(), QpError> {
        let bad = |field: &'static str| {
            Err(QpError::Setting {
                solver: "osqp",
                field,
                reason: "must be positive and finite".to_string(),
            })
        };
        if self.max_iter == 0 {
            return bad("max_iter");
        }
        for (field, v) in [
            ("eps_abs", self.eps_abs),
            ("eps_rel", self.eps_rel),
            ("active_tol", self.active_tol),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(field);
            }
        }
        Ok(())
    }
}

#[cfg(feature = "osqp")]
pub use solver::Osqp;

#[cfg(feature = "osqp")]
mod solver {
    use std::borrow::Cow;

    use ::osqp::{CscMatrix, Problem, Settings, Status as OStatus};

    use super::OsqpSettings;
    use crate::core::shared::{check_sizes, objective};
    use crate::{InputQp, InputSolver, QpError, Solution, Status};

    /// OSQP's infinity.
    const INFTY: f64 = 1e30;

    /// OSQP behind the [`InputSolver`] trait; see the module documentation.
    pub struct Osqp {
        settings: OsqpSettings,
        n: usize,
        cap: usize,
        p_indptr: Vec<usize>,
        p_indices: Vec<usize>,
        p_vals: Vec<f64>,
        a_indptr: Vec<usize>,
        a_indices: Vec<usize>,
        a_vals: Vec<f64>,
        p_cache: Vec<f64>,
        a_cache: Vec<f64>,
        l: Vec<f64>,
        u: Vec<f64>,
        zeros: Vec<f64>,
        problem: Option<Problem>,
        raw: &'static str,
    }

    impl std::fmt::Debug for Osqp {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.debug_struct("Osqp")
                .field("settings", &self.settings)
                .field("n", &self.n)
                .field("row_capacity", &self.cap)
                .finish()
        }
    }

    impl Default for Osqp {
        fn default() -> Self {
            Self::new(OsqpSettings::default())
        }
    }

    impl Osqp {
        /// An OSQP solver with the given settings (call [`InputSolver::setup`] first).
        pub fn new(settings: OsqpSettings) -> Self {
            Self {
                settings,
                n: 0,
                cap: 0,
                p_indptr: Vec::new(),
                p_indices: Vec::new(),
                p_vals: Vec::new(),
                a_indptr: Vec::new(),
                a_indices: Vec::new(),
                a_vals: Vec::new(),
                p_cache: Vec::new(),
                a_cache: Vec::new(),
                l: Vec::new(),
                u: Vec::new(),
                zeros: Vec::new(),
                problem: None,
                raw: "unsolved",
            }
        }

        fn osqp_settings(&self) -> Settings {
            Settings::default()
                .eps_abs(self.settings.eps_abs)
                .eps_rel(self.settings.eps_rel)
                .max_iter(self.settings.max_iter)
                .polish(self.settings.polish)
                .warm_start(self.settings.warm_start)
                .adaptive_rho(self.settings.adaptive_rho)
                .adaptive_rho_interval(match self.settings.adaptive_rho_interval {
                    0 => None,
                    k => Some(k),
                })
                .verbose(false)
        }

        /// OSQP's own status of the last solve (for diagnostics).
        pub fn raw_status(&self) -> &'static str {
            self.raw
        }

        /// Fills the value arrays from `qp`; returns whether `P` and `A` changed.
        fn fill(&mut self, qp: &InputQp) -> (bool, bool) {
            let n = self.n;
            let p = qp.p();
            let mut k = 0;
            for j in 0..n {
                for i in 0..=j {
                    self.p_vals[k] = p[(i, j)];
                    k += 1;
                }
            }
            let a = qp.a();
            let m = qp.m();
            let mut k = 0;
            for j in 0..n {
                self.a_vals[k] = 1.0;
                k += 1;
                for i in 0..self.cap {
                    self.a_vals[k] = if i < m { a[(i, j)] } else { 0.0 };
                    k += 1;
                }
            }
            let clamp = |x: f64| x.clamp(-INFTY, INFTY);
            let (lo, hi) = (qp.lower(), qp.upper());
            for j in 0..n {
                self.l[j] = clamp(lo[j]);
                self.u[j] = clamp(hi[j]);
            }
            let (lo_a, hi_a) = (qp.lower_a(), qp.upper_a());
            for i in 0..self.cap {
                let (l, u) = if i < m {
                    (clamp(lo_a[i]), clamp(hi_a[i]))
                } else {
                    (-INFTY, INFTY)
                };
                self.l[n + i] = l;
                self.u[n + i] = u;
            }
            let p_changed = self.p_vals != self.p_cache;
            let a_changed = self.a_vals != self.a_cache;
            if p_changed {
                self.p_cache.copy_from_slice(&self.p_vals);
            }
            if a_changed {
                self.a_cache.copy_from_slice(&self.a_vals);
            }
            (p_changed, a_changed)
        }
    }

    fn raw_name(s: &OStatus<'_>) -> &'static str {
        match s {
            OStatus::Solved(_) => "solved",
            OStatus::SolvedInaccurate(_) => "solved inaccurate",
            OStatus::MaxIterationsReached(_) => "maximum iterations reached",
            OStatus::TimeLimitReached(_) => "time limit reached",
            OStatus::PrimalInfeasible(_) => "primal infeasible",
            OStatus::PrimalInfeasibleInaccurate(_) => "primal infeasible inaccurate",
            OStatus::DualInfeasible(_) => "dual infeasible",
            OStatus::DualInfeasibleInaccurate(_) => "dual infeasible inaccurate",
            OStatus::NonConvex(_) => "non-convex",
            _ => "unknown",
        }
    }

    fn map_status(s: &OStatus<'_>) -> Status {
        match s {
            OStatus::Solved(_) => Status::Optimal,
            OStatus::MaxIterationsReached(_) | OStatus::TimeLimitReached(_) => {
                Status::IterationLimit
            }
            OStatus::PrimalInfeasible(_) | OStatus::PrimalInfeasibleInaccurate(_) => {
                Status::Infeasible
            }
            // Reduced accuracy, dual infeasibility, non-convexity.
            _ => Status::NumericalFailure,
        }
    }

    impl InputSolver for Osqp {
        fn name(&self) -> &str {
            "osqp"
        }

        fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
            self.settings.validate()?;
            let cap = row_capacity;
            self.n = n;
            self.cap = cap;
            self.p_indptr = (0..=n).map(|j| j * (j + 1) / 2).collect();
            self.p_indices = (0..n).flat_map(|j| 0..=j).collect();
            self.p_vals = vec![0.0; n * (n + 1) / 2];
            let rows = 1 + cap;
            self.a_indptr = (0..=n).map(|j| j * rows).collect();
            self.a_indices = (0..n)
                .flat_map(|j| std::iter::once(j).chain(n..n + cap))
                .collect();
            self.a_vals = vec![0.0; n * rows];
            self.p_cache = vec![f64::NAN; self.p_vals.len()];
            self.a_cache = vec![f64::NAN; self.a_vals.len()];
            self.l = vec![0.0; n + cap];
            self.u = vec![0.0; n + cap];
            self.zeros = vec![0.0; n + cap];
            self.problem = None;
            Ok(())
        }

        fn solve(&mut self, qp: &InputQp, sol: &mut Solution) -> Result<(), QpError> {
            let n = self.n;
            check_sizes("osqp: n", n, self.cap, qp, sol)?;
            let (p_changed, a_changed) = self.fill(qp);
            let p_csc = CscMatrix {
                nrows: n,
                ncols: n,
                indptr: Cow::Borrowed(&self.p_indptr),
                indices: Cow::Borrowed(&self.p_indices),
                data: Cow::Borrowed(&self.p_vals),
            };
            let a_csc = CscMatrix {
                nrows: n + self.cap,
                ncols: n,
                indptr: Cow::Borrowed(&self.a_indptr),
                indices: Cow::Borrowed(&self.a_indices),
                data: Cow::Borrowed(&self.a_vals),
            };
            match self.problem.as_mut() {
                None => {
                    let settings = self.osqp_settings();
                    let problem =
                        Problem::new(p_csc, qp.f().as_slice(), a_csc, &self.l, &self.u, &settings)
                            .map_err(|e| QpError::Backend {
                                solver: "osqp",
                                reason: format!("{e:?}"),
                            })?;
                    self.problem = Some(problem);
                }
                Some(problem) => {
                    match (p_changed, a_changed) {
                        (true, true) => problem.update_P_A(p_csc, a_csc),
                        (true, false) => problem.update_P(p_csc),
                        (false, true) => problem.update_A(a_csc),
                        (false, false) => {}
                    }
                    problem.update_lin_cost(qp.f().as_slice());
                    problem.update_bounds(&self.l, &self.u);
                }
            }
            let Some(problem) = self.problem.as_mut() else {
                return Err(QpError::Backend {
                    solver: "osqp",
                    reason: "not built".to_string(),
                });
            };
            let result = problem.solve();
            let mut status = map_status(&result);
            self.raw = raw_name(&result);
            sol.iterations = result.iter() as usize;
            let (lo, hi) = (qp.lower(), qp.upper());
            let solution = match &result {
                OStatus::Solved(s)
                | OStatus::SolvedInaccurate(s)
                | OStatus::MaxIterationsReached(s)
                | OStatus::TimeLimitReached(s) => Some((s.x(), s.y())),
                _ => None,
            };
            let m = qp.m();
            sol.y_rows.fill(0.0);
            match solution {
                Some((x, y)) if x.iter().chain(y).all(|v| v.is_finite()) => {
                    sol.u.as_mut_slice().copy_from_slice(x);
                    sol.y_box.as_mut_slice().copy_from_slice(&y[..n]);
                    sol.y_rows.as_mut_slice()[..m].copy_from_slice(&y[n..n + m]);
                }
                other => {
                    if other.is_some() {
                        status = Status::NumericalFailure;
                    }
                    for j in 0..n {
                        sol.u[j] = 0.0_f64.clamp(lo[j], hi[j]);
                    }
                    sol.y_box.fill(0.0);
                }
            }
            sol.classify_active(qp, self.settings.active_tol);
            sol.objective = objective(qp.p().as_slice(), qp.f().as_slice(), sol.u.as_slice());
            sol.rows_ignored = false;
            sol.status = status;
            Ok(())
        }

        fn reset(&mut self) {
            if let Some(problem) = self.problem.as_mut() {
                problem.warm_start(&self.zeros[..self.n], &self.zeros);
            }
        }
    }
}
