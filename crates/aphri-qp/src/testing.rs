//! A conformance harness for [`InputSolver`] implementations, and the
//! seeded problem generator it (and this crate's own tests) use.
//!
//! [`check_solver`] runs a solver on deterministic random problems of four
//! [`Family`]s (box only; box and general rows, some equalities; rows no
//! point of the box satisfies; ill-conditioned `P` with weakly active fixed
//! inputs) and checks, on every solve:
//!
//! - **honest statuses**: [`Status::Optimal`] means the scaled KKT residual
//!   ([`kkt_residual`]) is within [`ConformanceSettings::kkt_tol`] and the
//!   reported objective is the objective at `u`; [`Status::Clipped`] only
//!   where the settings allow it, with `u` inside the box; `u` finite
//!   unless the status is [`Status::NumericalFailure`];
//! - **feasibility decided right**: a feasible problem (every generated
//!   problem is feasible by construction, unless made infeasible) is never
//!   called [`Status::Infeasible`], and below
//!   [`ConformanceSettings::must_converge_log_cond`] it must be solved; a
//!   problem with infeasible rows must be reported [`Status::Infeasible`],
//!   unless the solver says it ignored the rows ([`Solution::rows_ignored`],
//!   as PSFL does), in which case it is judged on the box-only problem;
//! - **warm start equals cold start**: after solving another problem (a
//!   perturbation of this one, or an unrelated one), the warm-started answer
//!   equals the answer after [`InputSolver::reset`], to
//!   [`ConformanceSettings::warm_tol`] (where the solver must converge).
//!
//! The first failure stops the run; a [`ConformanceFailure`] names the case
//! (family, seed, shape), which solve failed, what failed and the numbers.
//! [`Case::problem`] regenerates the problem, and [`check_case`] re-runs one
//! case. A passing run returns a [`ConformanceReport`] with the status counts
//! and the worst residuals seen.
//!
//! # Checking your own solver
//!
//! A solver written outside this crate is checked the same way as the
//! built-in ones. Here a user's solver is a newtype around [`ActiveSet`] that
//! adds a call counter:
//!
//! ```
//! use aphri_qp::testing::{ConformanceSettings, check_solver};
//! use aphri_qp::{ActiveSet, InputQp, InputSolver, QpError, Solution};
//!
//! /// The user's solver: the active set, counting its solves.
//! struct Counted {
//!     inner: ActiveSet,
//!     solves: usize,
//! }
//!
//! impl InputSolver for Counted {
//!     fn name(&self) -> &str {
//!         "counted-active-set"
//!     }
//!     fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
//!         self.inner.setup(n, row_capacity)
//!     }
//!     fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
//!         self.solves += 1;
//!         self.inner.solve(qp, solution)
//!     }
//!     fn reset(&mut self) {
//!         self.inner.reset();
//!     }
//! }
//!
//! let mut solver = Counted { inner: ActiveSet::default(), solves: 0 };
//! let settings = ConformanceSettings { cases_per_family: 8, ..ConformanceSettings::default() };
//! let report = check_solver(&mut solver, &settings)?;
//! assert_eq!(report.cases, 32); // 8 cases of each of the four families
//! assert_eq!(solver.solves, 3 * report.cases); // previous, warm and cold solves
//! assert!(report.max_kkt_residual <= settings.kkt_tol);
//! # Ok::<(), aphri_qp::testing::ConformanceFailure>(())
//! ```
//!
//! A solver that breaks a rule is caught, and the failure says where. This
//! one claims [`Status::Optimal`] for whatever the inner solver found:
//!
//! ```
//! use aphri_qp::testing::{ConformanceSettings, FailureKind, check_solver};
//! use aphri_qp::{InputQp, InputSolver, Psfl, QpError, Solution, Status};
//!
//! struct Boastful(Psfl);
//!
//! impl InputSolver for Boastful {
//!     fn name(&self) -> &str {
//!         "boastful"
//!     }
//!     fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), QpError> {
//!         self.0.setup(n, row_capacity)
//!     }
//!     fn solve(&mut self, qp: &InputQp, solution: &mut Solution) -> Result<(), QpError> {
//!         self.0.solve(qp, solution)?;
//!         solution.status = Status::Optimal; // even where PSFL clipped
//!         Ok(())
//!     }
//! }
//!
//! let failure = check_solver(&mut Boastful(Psfl::default()), &ConformanceSettings::default())
//!     .unwrap_err();
//! assert!(matches!(failure.kind, FailureKind::OptimalWithoutKkt { .. }));
//! println!("{failure}"); // names the family, seed, shape, solve and residuals
//! ```
//!
//! [`ActiveSet`]: crate::ActiveSet

use std::fmt;
use std::ops::RangeInclusive;

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use crate::{InputQp, InputSolver, KktResidual, QpError, Solution, Status, kkt_residual};

// ---------------------------------------------------------------------------
// The generator
// ---------------------------------------------------------------------------

/// A small deterministic generator (SplitMix64): the same seed gives the
/// same problems on every machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// One of `options`, uniformly (`options` not empty).
    fn pick<T: Copy>(&mut self, options: &[T]) -> T {
        options[self.below(options.len())]
    }
}

/// A random orthogonal `n x n` matrix (QR of a Gaussian matrix).
pub fn orthogonal(rng: &mut Rng, n: usize) -> DMatrix<f64> {
    let g = DMatrix::from_fn(n, n, |_, _| rng.normal());
    g.qr().q()
}

/// A symmetric positive definite `n x n` matrix with eigenvalues log-spaced
/// in `[scale / cond, scale]`.
pub fn spd(rng: &mut Rng, n: usize, cond: f64, scale: f64) -> DMatrix<f64> {
    let q = orthogonal(rng, n);
    let d = DVector::from_fn(n, |i, _| {
        let t = if n > 1 {
            i as f64 / (n - 1) as f64
        } else {
            0.0
        };
        scale * cond.powf(-t)
    });
    let p = &q * DMatrix::from_diagonal(&d) * q.transpose();
    (&p + p.transpose()) * 0.5
}

/// The shape of a [`random_qp`] problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Variables.
    pub n: usize,
    /// General rows (0: box only).
    pub m: usize,
    /// log10 of the condition number of `P`.
    pub log_cond: f64,
    /// Put the unconstrained optimum inside the box (and satisfy the rows).
    pub inside: bool,
    /// Fraction of fixed variables (lower == upper).
    pub fixed: f64,
    /// Fraction of infinite bound sides.
    pub infinite: f64,
    /// Fraction of equality rows.
    pub equal_rows: f64,
    /// Make row 0 infeasible over the box (needs `m >= 1`).
    pub infeasible: bool,
}

impl Shape {
    /// A well-conditioned box-only problem of `n` variables, optimum outside
    /// the box, no fixed or infinite bounds.
    pub fn box_only(n: usize) -> Self {
        Self {
            n,
            m: 0,
            log_cond: 1.0,
            inside: false,
            fixed: 0.0,
            infinite: 0.0,
            equal_rows: 0.0,
            infeasible: false,
        }
    }
}

/// A random problem of the given shape, the same for the same generator
/// state. It is feasible (a random point `x0` satisfies the box and every
/// row) unless `shape.infeasible`, which moves row 0 beyond what any point
/// of the box reaches.
pub fn random_qp(rng: &mut Rng, s: Shape) -> Result<InputQp, QpError> {
    let n = s.n;
    let scale = rng.range(0.5, 5.0);
    let p = spd(rng, n, 10f64.powf(s.log_cond), scale);
    // A feasible point x0 in the box, and the box around it.
    let x0 = DVector::from_fn(n, |_, _| rng.range(-2.0, 2.0));
    let mut lower = DVector::zeros(n);
    let mut upper = DVector::zeros(n);
    for j in 0..n {
        if rng.chance(s.fixed) {
            lower[j] = x0[j];
            upper[j] = x0[j];
            continue;
        }
        lower[j] = x0[j] - rng.range(0.0, 1.5);
        upper[j] = x0[j] + rng.range(0.0, 1.5);
        if !s.infeasible && rng.chance(s.infinite) {
            lower[j] = f64::NEG_INFINITY;
        }
        if !s.infeasible && rng.chance(s.infinite) {
            upper[j] = f64::INFINITY;
        }
    }
    // f = -P x_u puts the unconstrained optimum at x_u: at x0 (inside the
    // box), or at a random point a few units away (so that u stays of order
    // one even when P is ill conditioned and some bounds are infinite).
    let x_u = if s.inside {
        x0.clone()
    } else {
        DVector::from_fn(n, |j, _| x0[j] + 3.0 * rng.normal())
    };
    let f = -(&p * &x_u);
    let qp = InputQp::new(p, f, lower.clone(), upper.clone())?;
    if s.m == 0 {
        return Ok(qp);
    }
    let m = s.m;
    let a = DMatrix::from_fn(m, n, |_, _| rng.normal());
    let ax0 = &a * &x0;
    let mut lower_a = DVector::zeros(m);
    let mut upper_a = DVector::zeros(m);
    for i in 0..m {
        if rng.chance(s.equal_rows) {
            lower_a[i] = ax0[i];
            upper_a[i] = ax0[i];
        } else {
            lower_a[i] = ax0[i] - rng.range(0.0, 1.0);
            upper_a[i] = ax0[i] + rng.range(0.0, 1.0);
            if rng.chance(s.infinite) {
                lower_a[i] = f64::NEG_INFINITY;
            } else if rng.chance(s.infinite) {
                upper_a[i] = f64::INFINITY;
            }
        }
    }
    if s.infeasible {
        // Row 0 asks for more than the box allows.
        let i = 0;
        let max: f64 = (0..n)
            .map(|j| (a[(i, j)] * lower[j]).max(a[(i, j)] * upper[j]))
            .sum();
        lower_a[i] = max + rng.range(0.1, 1.0);
        upper_a[i] = if rng.chance(0.5) {
            lower_a[i]
        } else {
            lower_a[i] + 1.0
        };
    }
    qp.with_rows(a, lower_a, upper_a)
}

/// Relative difference of two objectives, `|a - b| / (1 + max(|a|, |b|))`.
pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}

/// Relative distance of two points, `||a - b||_inf / (1 + ||b||_inf)`.
pub fn rel_dist(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}

// ---------------------------------------------------------------------------
// The harness
// ---------------------------------------------------------------------------

/// The kinds of generated problems.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Box constraints only.
    BoxOnly,
    /// Box and 1 to [`ConformanceSettings::max_rows`] general rows, some of
    /// them equalities.
    Rows,
    /// Rows that no point of the box satisfies.
    InfeasibleRows,
    /// `P` with a condition number in [`ConformanceSettings::ill_log_cond`],
    /// half the inputs fixed and the unconstrained optimum at the fixed
    /// values (weakly active bounds), with or without rows.
    IllConditioned,
}

impl Family {
    /// Every family, in the order [`check_solver`] runs them.
    pub const ALL: [Family; 4] = [
        Family::BoxOnly,
        Family::Rows,
        Family::InfeasibleRows,
        Family::IllConditioned,
    ];
}

/// What [`check_solver`] runs and what it requires.
#[derive(Debug, Clone, PartialEq)]
pub struct ConformanceSettings {
    /// Seed of the whole run (default fixed, so that a run is repeatable).
    pub seed: u64,
    /// Cases of each [`Family`] (default 32).
    pub cases_per_family: usize,
    /// Numbers of variables, drawn uniformly (default `1..=24`).
    pub sizes: RangeInclusive<usize>,
    /// Most general rows (default 6; never more than `n + 2`).
    pub max_rows: usize,
    /// Largest log10 condition number of `P` outside the ill-conditioned
    /// family (default 6).
    pub max_log_cond: f64,
    /// Range of log10 condition numbers of the ill-conditioned family
    /// (default 6 to 8).
    pub ill_log_cond: (f64, f64),
    /// Largest KKT residual ([`KktResidual::max`]) allowed where the solver
    /// says [`Status::Optimal`] (default 1e-8).
    pub kkt_tol: f64,
    /// Largest relative distance ([`rel_dist`]) between the warm-started and
    /// the cold answer (default 1e-8).
    pub warm_tol: f64,
    /// Feasible problems with `P` conditioned up to `10^must_converge_log_cond`
    /// must be solved, not stop at an iteration limit or a numerical failure,
    /// and only there are the warm and cold `u` compared (default: all
    /// problems). Beyond it a solver is only held to honest statuses: with a
    /// condition number of 1e7 an answer within a KKT tolerance of 1e-5 may
    /// move by 1e-3 along the flat directions of `P`.
    pub must_converge_log_cond: f64,
    /// Whether that requirement covers problems with rows (default true).
    pub must_converge_with_rows: bool,
    /// Whether [`Status::Clipped`] is an acceptable answer (default false:
    /// only a solver that clips by design, as PSFL, says it).
    pub allow_clipped: bool,
}

impl Default for ConformanceSettings {
    fn default() -> Self {
        Self {
            seed: 0x5eed_a9b1,
            cases_per_family: 32,
            sizes: 1..=24,
            max_rows: 6,
            max_log_cond: 6.0,
            ill_log_cond: (6.0, 8.0),
            kkt_tol: 1e-8,
            warm_tol: 1e-8,
            must_converge_log_cond: f64::INFINITY,
            must_converge_with_rows: true,
            allow_clipped: false,
        }
    }
}

/// One generated case: its problem is `random_qp(&mut Rng(seed), shape)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Position in the run (0-based).
    pub index: usize,
    /// The family it was drawn from.
    pub family: Family,
    /// Seed of its problem.
    pub seed: u64,
    /// Shape of its problem.
    pub shape: Shape,
}

impl Case {
    /// Draws case `index` of `family` from a seed (the shape and the problem
    /// both follow from `seed`).
    pub fn generate(
        index: usize,
        family: Family,
        seed: u64,
        settings: &ConformanceSettings,
    ) -> Self {
        let mut rng = Rng(seed ^ 0x0005_4a9e_c0de_5eed);
        let (lo, hi) = (*settings.sizes.start(), *settings.sizes.end());
        let n = (lo + rng.below(hi.saturating_sub(lo) + 1)).max(1);
        let rows = |rng: &mut Rng| (1 + rng.below(settings.max_rows.max(1))).min(n + 2);
        let mut shape = Shape {
            n,
            m: 0,
            log_cond: rng.range(0.0, settings.max_log_cond),
            inside: rng.chance(0.3),
            fixed: rng.pick(&[0.0, 0.0, 0.2, 0.5]),
            infinite: rng.pick(&[0.0, 0.2, 0.5]),
            equal_rows: rng.pick(&[0.0, 0.3]),
            infeasible: false,
        };
        match family {
            Family::BoxOnly => shape.equal_rows = 0.0,
            Family::Rows => shape.m = rows(&mut rng),
            Family::InfeasibleRows => {
                shape.m = rows(&mut rng);
                shape.infeasible = true;
                shape.fixed = shape.fixed.min(0.2);
            }
            Family::IllConditioned => {
                let (a, b) = settings.ill_log_cond;
                shape.log_cond = rng.range(a, b);
                shape.inside = true;
                shape.fixed = 0.5;
                shape.m = if rng.chance(0.5) { rows(&mut rng) } else { 0 };
            }
        }
        Self {
            index,
            family,
            seed,
            shape,
        }
    }

    /// The case's problem.
    pub fn problem(&self) -> Result<InputQp, QpError> {
        random_qp(&mut Rng(self.seed), self.shape)
    }

    /// The problem solved before it, to warm-start from, and the log10 of
    /// (a bound on) its condition number: for an even seed a perturbation of
    /// this problem (objective changed a little), for an odd one an
    /// unrelated problem of the same size, rows and family.
    pub fn previous_problem(&self) -> Result<(InputQp, f64), QpError> {
        let mut rng = Rng(self.seed.rotate_left(29) ^ 0x9e3b_0f5c_1d2a_4b6d);
        if self.seed.is_multiple_of(2) {
            // Adding a positive definite term only improves the conditioning.
            let mut qp = self.problem()?;
            let p = qp.p() + spd(&mut rng, self.shape.n, 10.0, 0.05);
            let f = qp.f().map(|v| v + 0.3 * rng.normal());
            qp.set_objective(p.as_view(), f.as_slice())?;
            Ok((qp, self.shape.log_cond))
        } else {
            let mut shape = self.shape;
            shape.log_cond = (shape.log_cond + 1.0) % 8.0;
            Ok((random_qp(&mut rng, shape)?, shape.log_cond))
        }
    }
}

impl fmt::Display for Case {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.shape;
        write!(
            f,
            "case {} ({:?}): seed {}, n {}, m {}, log10 cond {}, inside {}, fixed {}, \
             infinite {}, equal_rows {}, infeasible {}",
            self.index,
            self.family,
            self.seed,
            s.n,
            s.m,
            s.log_cond,
            s.inside,
            s.fixed,
            s.infinite,
            s.equal_rows,
            s.infeasible
        )
    }
}

/// Which solve of a case failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solve {
    /// The solve of [`Case::previous_problem`], right after `setup` and `reset`.
    Previous,
    /// The case's problem, warm-started from the previous one.
    Warm,
    /// The case's problem again, after [`InputSolver::reset`].
    Cold,
}

/// What went wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FailureKind {
    /// The generator could not build the problem (a harness defect).
    #[error("the generator failed: {0}")]
    Generator(QpError),
    /// `setup` or `solve` returned an error.
    #[error("the solver returned an error: {0}")]
    Solver(QpError),
    /// The solve left the status [`Status::Unsolved`].
    #[error("status is still Unsolved after solve")]
    Unsolved,
    /// `Optimal`, but the KKT conditions do not hold to the tolerance.
    #[error(
        "status Optimal but the KKT residual is {max:e} (stationarity {stat:e}, \
         primal {primal:e}, complementarity {comp:e}), above {tol:e}",
        max = .residual.max(),
        stat = .residual.stationarity,
        primal = .residual.primal,
        comp = .residual.complementarity
    )]
    OptimalWithoutKkt {
        /// The residuals at the returned solution.
        residual: KktResidual,
        /// [`ConformanceSettings::kkt_tol`].
        tol: f64,
    },
    /// `Optimal`, but [`Solution::objective`] is not the objective at `u`.
    #[error("reported objective {reported} but the objective at u is {actual}")]
    WrongObjective {
        /// As reported.
        reported: f64,
        /// `1/2 u'Pu + f'u`.
        actual: f64,
    },
    /// `Clipped` where the settings do not allow it.
    #[error("status Clipped, not allowed for this solver")]
    ClippedNotAllowed,
    /// `Clipped` with `u` outside the box.
    #[error("status Clipped but u violates the box by {violation:e}")]
    ClippedOutsideTheBox {
        /// Largest bound violation.
        violation: f64,
    },
    /// A non-finite `u` without [`Status::NumericalFailure`].
    #[error("status {status:?} with a non-finite u")]
    NotFinite {
        /// The status reported.
        status: Status,
    },
    /// A problem feasible by construction reported `Infeasible`.
    #[error("the problem is feasible (by construction) but was reported Infeasible")]
    FeasibleReportedInfeasible,
    /// A feasible problem the solver must solve was not solved.
    #[error("status {status:?} on a feasible problem that must be solved")]
    NotSolved {
        /// The status reported.
        status: Status,
    },
    /// Infeasible rows not reported (and not declared ignored).
    #[error("the rows are infeasible but the status is {status:?} (rows not declared ignored)")]
    InfeasibilityMissed {
        /// The status reported.
        status: Status,
    },
    /// The warm-started answer differs from the cold one.
    #[error(
        "warm start gave {warm:?} and cold start {cold:?}; u differs by {distance:e} \
         (relative, allowed {tol:e})"
    )]
    WarmDiffersFromCold {
        /// Status of the warm-started solve.
        warm: Status,
        /// Status of the cold solve.
        cold: Status,
        /// [`rel_dist`] of the two `u` (infinite if the statuses differ).
        distance: f64,
        /// [`ConformanceSettings::warm_tol`].
        tol: f64,
    },
}

/// A failed check: the case, the solve and what failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{solver}: {case}; {solve:?} solve: {kind}")]
pub struct ConformanceFailure {
    /// Name of the solver checked.
    pub solver: String,
    /// The case (regenerate it with [`Case::problem`]).
    pub case: Case,
    /// The solve that failed.
    pub solve: Solve,
    /// What failed, with the numbers.
    pub kind: FailureKind,
}

/// What a passing run saw.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConformanceReport {
    /// Cases checked.
    pub cases: usize,
    /// Solves made (three per case).
    pub solves: usize,
    /// Solves that ended [`Status::Optimal`].
    pub optimal: usize,
    /// ... [`Status::Clipped`].
    pub clipped: usize,
    /// ... [`Status::Infeasible`].
    pub infeasible: usize,
    /// ... [`Status::IterationLimit`].
    pub iteration_limit: usize,
    /// ... [`Status::NumericalFailure`].
    pub numerical_failure: usize,
    /// Solves of problems with rows where the solver declared it ignored them.
    pub rows_ignored: usize,
    /// Largest KKT residual over the `Optimal` solves.
    pub max_kkt_residual: f64,
    /// Largest relative distance between a warm and a cold answer.
    pub max_warm_cold_distance: f64,
}

impl ConformanceReport {
    fn count(&mut self, sol: &Solution, m: usize) {
        self.solves += 1;
        match sol.status {
            Status::Optimal => self.optimal += 1,
            Status::Clipped => self.clipped += 1,
            Status::Infeasible => self.infeasible += 1,
            Status::IterationLimit => self.iteration_limit += 1,
            Status::NumericalFailure => self.numerical_failure += 1,
            Status::Unsolved => {}
        }
        if m > 0 && sol.rows_ignored {
            self.rows_ignored += 1;
        }
    }
}

/// `value <= tol`, false for a NaN `value`.
fn within(value: f64, tol: f64) -> bool {
    matches!(
        value.partial_cmp(&tol),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

/// Runs `solver` on [`ConformanceSettings::cases_per_family`] cases of every
/// [`Family`] and checks each solve (see the module documentation). The
/// solver is set up anew for each case.
// The failure is returned once, at the end of a run, and carries the whole
// case so that it can be reported and re-run: its size does not matter.
#[allow(clippy::result_large_err)]
pub fn check_solver<S: InputSolver + ?Sized>(
    solver: &mut S,
    settings: &ConformanceSettings,
) -> Result<ConformanceReport, ConformanceFailure> {
    let mut report = ConformanceReport::default();
    let mut seeds = Rng(settings.seed);
    let mut index = 0;
    for family in Family::ALL {
        for _ in 0..settings.cases_per_family {
            let case = Case::generate(index, family, seeds.next_u64(), settings);
            check_case_into(solver, settings, &case, &mut report)?;
            index += 1;
        }
    }
    Ok(report)
}

/// Checks one case (as [`check_solver`] does for each), e.g. to re-run a
/// failure.
#[allow(clippy::result_large_err)]
pub fn check_case<S: InputSolver + ?Sized>(
    solver: &mut S,
    settings: &ConformanceSettings,
    case: &Case,
) -> Result<ConformanceReport, ConformanceFailure> {
    let mut report = ConformanceReport::default();
    check_case_into(solver, settings, case, &mut report)?;
    Ok(report)
}

#[allow(clippy::result_large_err)]
fn check_case_into<S: InputSolver + ?Sized>(
    solver: &mut S,
    settings: &ConformanceSettings,
    case: &Case,
    report: &mut ConformanceReport,
) -> Result<(), ConformanceFailure> {
    let name = solver.name().to_string();
    let fail = |solve: Solve, kind: FailureKind| ConformanceFailure {
        solver: name.clone(),
        case: *case,
        solve,
        kind,
    };
    let generated = case
        .problem()
        .and_then(|qp| Ok((qp, case.previous_problem()?)));
    let (qp, (previous, previous_log_cond)) =
        generated.map_err(|e| fail(Solve::Previous, FailureKind::Generator(e)))?;
    let n = qp.n();
    let cap = qp.m().max(previous.m());
    solver
        .setup(n, cap)
        .map_err(|e| fail(Solve::Previous, FailureKind::Solver(e)))?;
    solver.reset();
    let mut sol = Solution::new(n, cap);
    for (solve, problem, log_cond) in [
        (Solve::Previous, &previous, previous_log_cond),
        (Solve::Warm, &qp, case.shape.log_cond),
    ] {
        solver
            .solve(problem, &mut sol)
            .map_err(|e| fail(solve, FailureKind::Solver(e)))?;
        report.count(&sol, problem.m());
        check_one(settings, case, problem, log_cond, &sol, report).map_err(|k| fail(solve, k))?;
    }
    // Cold: the solver forgets its state, and the solution buffer is fresh
    // (a solver may start from the `u` it is given).
    solver.reset();
    let mut cold = Solution::new(n, cap);
    solver
        .solve(&qp, &mut cold)
        .map_err(|e| fail(Solve::Cold, FailureKind::Solver(e)))?;
    report.count(&cold, qp.m());
    check_one(settings, case, &qp, case.shape.log_cond, &cold, report)
        .map_err(|k| fail(Solve::Cold, k))?;
    if case.shape.log_cond <= settings.must_converge_log_cond {
        compare_warm_cold(settings, &sol, &cold, report).map_err(|k| fail(Solve::Warm, k))?;
    }
    report.cases += 1;
    Ok(())
}

/// The checks of one solve of `qp` (the case's problem or its predecessor,
/// which share the family's feasibility).
fn check_one(
    settings: &ConformanceSettings,
    case: &Case,
    qp: &InputQp,
    log_cond: f64,
    sol: &Solution,
    report: &mut ConformanceReport,
) -> Result<(), FailureKind> {
    let ignored = sol.rows_ignored && qp.m() > 0;
    // A solver that ignores the rows is judged on the problem it solved.
    let box_only;
    let judged = if ignored {
        let mut q = qp.clone();
        q.clear_rows();
        box_only = q;
        &box_only
    } else {
        qp
    };
    let infeasible = case.shape.infeasible && !ignored;
    let finite = sol.u.iter().all(|v| v.is_finite());
    if !finite && sol.status != Status::NumericalFailure {
        return Err(FailureKind::NotFinite { status: sol.status });
    }
    match sol.status {
        Status::Unsolved => return Err(FailureKind::Unsolved),
        Status::Optimal => {
            let residual = kkt_residual(judged, sol);
            if !within(residual.max(), settings.kkt_tol) {
                return Err(FailureKind::OptimalWithoutKkt {
                    residual,
                    tol: settings.kkt_tol,
                });
            }
            report.max_kkt_residual = report.max_kkt_residual.max(residual.max());
            let actual = judged.objective(&sol.u);
            let quad = 0.5 * (judged.p() * &sol.u).dot(&sol.u);
            let scale = 1.0 + quad.abs() + judged.f().dot(&sol.u).abs();
            if !within((sol.objective - actual).abs(), 1e-9 * scale) {
                return Err(FailureKind::WrongObjective {
                    reported: sol.objective,
                    actual,
                });
            }
        }
        Status::Clipped => {
            if !settings.allow_clipped {
                return Err(FailureKind::ClippedNotAllowed);
            }
            let violation = (0..qp.n())
                .map(|j| {
                    (qp.lower()[j] - sol.u[j])
                        .max(sol.u[j] - qp.upper()[j])
                        .max(0.0)
                })
                .fold(0.0, f64::max);
            if violation > 0.0 {
                return Err(FailureKind::ClippedOutsideTheBox { violation });
            }
        }
        Status::Infeasible | Status::IterationLimit | Status::NumericalFailure => {}
    }
    if infeasible {
        if sol.status != Status::Infeasible {
            return Err(FailureKind::InfeasibilityMissed { status: sol.status });
        }
        return Ok(());
    }
    if sol.status == Status::Infeasible {
        return Err(FailureKind::FeasibleReportedInfeasible);
    }
    let must_solve = log_cond <= settings.must_converge_log_cond
        && (judged.m() == 0 || settings.must_converge_with_rows);
    if must_solve && !matches!(sol.status, Status::Optimal | Status::Clipped) {
        return Err(FailureKind::NotSolved { status: sol.status });
    }
    Ok(())
}

/// Warm and cold answers of the same problem agree: the same status, and
/// where there is an answer (`Optimal`, `Clipped`) the same `u`.
fn compare_warm_cold(
    settings: &ConformanceSettings,
    warm: &Solution,
    cold: &Solution,
    report: &mut ConformanceReport,
) -> Result<(), FailureKind> {
    let decided = |s: Status| matches!(s, Status::Optimal | Status::Clipped | Status::Infeasible);
    let mismatch = |distance| FailureKind::WarmDiffersFromCold {
        warm: warm.status,
        cold: cold.status,
        distance,
        tol: settings.warm_tol,
    };
    if warm.status != cold.status {
        // An undecided solve (iteration limit, numerical failure) has already
        // passed or failed the convergence requirement on its own.
        if decided(warm.status) && decided(cold.status) {
            return Err(mismatch(f64::INFINITY));
        }
        return Ok(());
    }
    if matches!(cold.status, Status::Optimal | Status::Clipped) {
        let distance = rel_dist(&warm.u, &cold.u);
        if !within(distance, settings.warm_tol) {
            return Err(mismatch(distance));
        }
        report.max_warm_cold_distance = report.max_warm_cold_distance.max(distance);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_reproducible_from_their_seed() {
        let settings = ConformanceSettings::default();
        for family in Family::ALL {
            let a = Case::generate(3, family, 12345, &settings);
            let b = Case::generate(3, family, 12345, &settings);
            assert_eq!(a, b);
            assert_eq!(a.problem(), b.problem());
            assert_eq!(a.previous_problem(), b.previous_problem());
            assert!(settings.sizes.contains(&a.shape.n));
            assert_eq!(a.shape.infeasible, family == Family::InfeasibleRows);
            if matches!(family, Family::BoxOnly) {
                assert_eq!(a.shape.m, 0);
            }
            if matches!(family, Family::Rows | Family::InfeasibleRows) {
                assert!((1..=settings.max_rows).contains(&a.shape.m));
            }
        }
    }

    #[test]
    fn infeasible_rows_exclude_every_point_of_the_box() {
        // Row 0's lower side exceeds its maximum over the box.
        let mut rng = Rng(5);
        for n in 1..=10 {
            let shape = Shape {
                m: 2,
                infeasible: true,
                ..Shape::box_only(n)
            };
            let qp = random_qp(&mut rng, shape).expect("valid problem");
            let a = qp.a();
            let max: f64 = (0..n)
                .map(|j| (a[(0, j)] * qp.lower()[j]).max(a[(0, j)] * qp.upper()[j]))
                .sum();
            assert!(qp.lower_a()[0] > max, "n {n}");
        }
    }
}
