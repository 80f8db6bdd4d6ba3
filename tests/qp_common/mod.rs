//! Shared helpers of the QP integration tests: random problems and checks.
#![allow(dead_code, clippy::unwrap_used)]

use aphri::qp::{InputQp, InputSolver, Solution, Status, kkt_residual};
use nalgebra::{DMatrix, DVector};

/// A small deterministic generator (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }
}

/// A random orthogonal matrix (Gram-Schmidt of a Gaussian matrix).
pub fn orthogonal(rng: &mut Rng, n: usize) -> DMatrix<f64> {
    let g = DMatrix::from_fn(n, n, |_, _| rng.normal());
    g.qr().q()
}

/// Symmetric positive definite with eigenvalues log-spaced in [1/cond, 1] * scale.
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

/// Options of [`random_qp`].
#[derive(Debug, Clone, Copy)]
pub struct Shape {
    pub n: usize,
    pub m: usize,
    /// log10 of the condition number of P.
    pub log_cond: f64,
    /// Put the unconstrained optimum inside the box (and satisfy the rows).
    pub inside: bool,
    /// Fraction of fixed variables (lower == upper).
    pub fixed: f64,
    /// Fraction of infinite bound sides.
    pub infinite: f64,
    /// Fraction of equality rows.
    pub equal_rows: f64,
    /// Make the rows infeasible.
    pub infeasible: bool,
}

/// A random problem of the given shape; feasible unless `shape.infeasible`.
pub fn random_qp(rng: &mut Rng, s: Shape) -> InputQp {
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
    let qp = InputQp::new(p, f, lower.clone(), upper.clone()).unwrap();
    if s.m == 0 {
        return qp;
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
    qp.with_rows(a, lower_a, upper_a).unwrap()
}

/// Solves `qp` with `solver` (set up for it) into a fresh solution.
pub fn solve(solver: &mut dyn InputSolver, qp: &InputQp) -> Solution {
    let mut sol = Solution::new(qp.n(), qp.row_capacity());
    solver.solve(qp, &mut sol).unwrap();
    sol
}

/// A freshly set-up solver's solution.
pub fn solve_cold<S: InputSolver>(mut solver: S, qp: &InputQp) -> Solution {
    solver.setup(qp.n(), qp.row_capacity()).unwrap();
    solve(&mut solver, qp)
}

/// Asserts optimality with KKT residual below `tol`.
pub fn assert_kkt(name: &str, qp: &InputQp, sol: &Solution, tol: f64) {
    assert_eq!(
        sol.status,
        Status::Optimal,
        "{name}: status {:?}",
        sol.status
    );
    let r = kkt_residual(qp, sol);
    assert!(r.max() <= tol, "{name}: KKT residual {r:?} above {tol}");
}

/// Relative difference of two objectives.
pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}

/// `||a - b||_inf / (1 + ||b||_inf)`.
pub fn rel_dist(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}
