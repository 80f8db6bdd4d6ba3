//! Inner-loop formulations: how the QP handed to the solver is built from the
//! predicted acceleration `qdd = B u + h` (eq. 6) and the outputs of the outer
//! loop and of the redundancy resolution. The formulation decides what is given
//! up when the inputs saturate.
//!
//! Every built-in is a sum of least-squares terms `1/2 |E u + r|^2`, which add
//! `E'E` to `P` and `E'r` to `f`:
//! - `joint-space` (eq. 9 as printed): `E = B`, `r = h - a_q`;
//! - `weighted-joint-space`: `E = W_q B`, `r = W_q (h - a_q)`;
//! - `task-space`: `E = J B`, `r = J h + Jdot nu - a_e`, plus `mu` times the joint-space term;
//! - `prioritized`: a first stage on the base rows of `qdd` (what keeps the
//!   platform flyable), then the task-space problem with rows that hold the
//!   first stage's base accelerations.
//!
//! When no bound binds, each has the exact feedback-linearizing input as its
//! unique minimizer: `B u + h = a_q` zeroes every term (`J a_q + Jdot nu = a_e`
//! by eq. 14).

use aphri_model::{Configuration, Dims, Limits, Terms};
use aphri_qp::{InputQp, InputSolver, Solution, Status};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, ControlError, check_each, check_non_negative, check_positive};
use crate::linalg::{add_gram, copy_into, matmul_into};
use crate::objectives::{roll_pitch, roll_pitch_rate_rows};
use crate::prediction::Prediction;

/// Everything a formulation may use at one step.
#[derive(Debug, Clone, Copy)]
pub struct FormulationInput<'a> {
    /// Configuration.
    pub q: &'a Configuration,
    /// Velocity.
    pub nu: &'a DVector<f64>,
    /// Dynamics terms.
    pub terms: &'a Terms,
    /// `B`, `h` of `qdd = B u + h`.
    pub prediction: &'a Prediction,
    /// Desired joint-space acceleration from eq. (14).
    pub a_q: &'a DVector<f64>,
    /// Commanded EE acceleration from eqs. (11)-(12).
    pub a_e: &'a Vector6<f64>,
    /// Input bounds and joint limits.
    pub limits: &'a Limits,
}

/// How the inner loop's solves went at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnerStats {
    /// Status of the last stage solved.
    pub status: Status,
    /// Status of each stage (unused stages stay `Unsolved`).
    pub stage_status: [Status; 2],
    /// Solver iterations summed over the stages.
    pub iterations: usize,
    /// Active box bounds in the final solution.
    pub active_bounds: usize,
    /// Tilt-guard rows added to the QP.
    pub guard_rows: usize,
    /// The tilt-guard rows made a stage infeasible and were dropped for it.
    pub guard_dropped: bool,
    /// A later stage failed and the previous stage's input was used.
    pub fallback: bool,
    /// The step used the feedback-linearizing input without building or
    /// solving a QP (see `ShortcutSettings`); the statuses then read optimal
    /// with no iterations.
    pub shortcut: bool,
}

impl Default for InnerStats {
    fn default() -> Self {
        Self {
            status: Status::Unsolved,
            stage_status: [Status::Unsolved; 2],
            iterations: 0,
            active_bounds: 0,
            guard_rows: 0,
            guard_dropped: false,
            fallback: false,
            shortcut: false,
        }
    }
}

/// The inputs a formulation chose and how its solves went.
#[derive(Debug, Clone, PartialEq)]
pub struct InnerSolution {
    /// Inputs `u = (rotor thrusts, joint efforts)`.
    pub u: DVector<f64>,
    /// How the solves went.
    pub stats: InnerStats,
}

impl InnerSolution {
    /// Zeroed, for `n_u` inputs.
    pub fn new(n_u: usize) -> Self {
        Self {
            u: DVector::zeros(n_u),
            stats: InnerStats::default(),
        }
    }
}

/// How the QP of the inner loop is built and solved; implement this to plug in your own.
///
/// A formulation with `stages() == k` receives `k` solvers, one per stage, so
/// that each stage warm-starts from the same stage of the previous step.
pub trait Formulation<S: InputSolver>: Send {
    /// Name for diagnostics.
    fn name(&self) -> &str;

    /// Number of QPs solved per step.
    fn stages(&self) -> usize;

    /// General rows the QP of `stage` may carry.
    fn row_capacity(&self, stage: usize) -> usize;

    /// Builds and solves the QPs of one step. Must not allocate.
    fn solve(
        &mut self,
        input: &FormulationInput<'_>,
        solvers: &mut [S],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError>;

    /// The QP of `stage` as last solved, for recording (`None` if not kept).
    fn last_qp(&self, _stage: usize) -> Option<&InputQp> {
        None
    }

    /// Whether, at this step, the feedback-linearizing input `u_fl`
    /// (`B u + h = a_q`, eq. 10) is the unique optimum of this formulation
    /// whenever it lies inside the input bounds. If so (and the shortcut is
    /// enabled), the controller uses `u_fl` without calling [`Self::solve`]
    /// and calls [`Self::skipped`] instead. Default: `false` (always solve).
    fn feedback_linearizing(&self, _ctx: &ShortcutContext<'_>) -> bool {
        false
    }

    /// The step used `u` (the feedback-linearizing input) without calling
    /// [`Self::solve`]; the controller restarts the solvers cold at the
    /// next solve. Must not allocate. Default: nothing.
    fn skipped(&mut self, _u: &DVector<f64>) {}
}

/// What [`Formulation::feedback_linearizing`] may look at.
#[derive(Debug, Clone, Copy)]
pub struct ShortcutContext<'a> {
    /// Configuration.
    pub q: &'a Configuration,
    /// Velocity.
    pub nu: &'a DVector<f64>,
    /// The redundancy resolution was damped, so that `J a_q + Jdot nu` is
    /// not exactly `a_e` (a task-space objective then prefers another input).
    pub damped: bool,
}

/// The tilt guard: once roll or pitch passes `threshold`, a row on the
/// predicted Euler acceleration forces the angle back, `sign(x) xdd <=
/// -kp (|x| - threshold) - kd sign(x) xd` for `x` = roll, pitch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TiltGuardSettings {
    /// Off by default.
    pub enabled: bool,
    /// Tilt above which the guard acts, rad. Default 0.35.
    pub threshold: f64,
    /// Stiffness of the return, 1/s^2. Default 20.
    pub kp: f64,
    /// Damping of the return, 1/s. Default 6.
    pub kd: f64,
}

impl Default for TiltGuardSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            threshold: 0.35,
            kp: 20.0,
            kd: 6.0,
        }
    }
}

/// Serde form of the built-in formulations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FormulationConfig {
    /// `min |qdd - a_q|^2` (eq. 9 as printed).
    JointSpace {
        /// Tilt guard.
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// `lambda` of `lambda/2 |u - u_prev|^2`; needed when `n_u > nv`. Default 0.
        #[serde(default)]
        regularization: f64,
    },
    /// `min |W_q (qdd - a_q)|^2` with a diagonal `W_q`.
    WeightedJointSpace {
        /// Diagonal of `W_q` on (base translation, base rotation, joints).
        weights: WeightRows,
        /// Tilt guard.
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// See `joint-space`.
        #[serde(default)]
        regularization: f64,
    },
    /// `min |J qdd + Jdot nu - a_e|^2 + mu |qdd - a_q|^2`.
    TaskSpace {
        /// `mu`, positive. Default 1e-3.
        #[serde(default = "default_mu")]
        mu: f64,
        /// Tilt guard.
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// See `joint-space`.
        #[serde(default)]
        regularization: f64,
    },
    /// Stage 1: `min |S (qdd - a_q)_base|^2 + mu_1 |qdd - a_q|^2`; stage 2: the
    /// task-space problem subject to `|(B u)_i - (B u_1)_i| <= hold_tolerance`
    /// for every base row `i` of positive weight in `S`.
    Prioritized {
        /// Weights of the six base rows (linear, angular) in stage 1. Default: angular only.
        #[serde(default = "default_stage1")]
        stage1_weights: [f64; 6],
        /// `mu_1`. Default 1e-3.
        #[serde(default = "default_mu")]
        mu1: f64,
        /// `mu` of the second (task-space) stage. Default 1e-3.
        #[serde(default = "default_mu")]
        mu2: f64,
        /// Half-width of the band that holds stage 1's base accelerations. Default 1e-6.
        #[serde(default = "default_hold")]
        hold_tolerance: f64,
        /// Tilt guard (both stages).
        #[serde(default)]
        tilt_guard: TiltGuardSettings,
        /// See `joint-space`.
        #[serde(default)]
        regularization: f64,
    },
}

fn default_mu() -> f64 {
    1e-3
}

fn default_stage1() -> [f64; 6] {
    [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
}

fn default_hold() -> f64 {
    1e-6
}

impl FormulationConfig {
    /// One of each built-in with its documented defaults (weighted
    /// joint-space: base rotation weighted 10, the rest 1) and the given tilt
    /// guard: the set an experiment sweeps to compare formulations.
    pub fn builtins(tilt_guard: &TiltGuardSettings) -> [Self; 4] {
        [
            Self::JointSpace {
                tilt_guard: tilt_guard.clone(),
                regularization: 0.0,
            },
            Self::WeightedJointSpace {
                weights: WeightRows {
                    base_translation: 1.0,
                    base_rotation: 10.0,
                    arm: 1.0,
                },
                tilt_guard: tilt_guard.clone(),
                regularization: 0.0,
            },
            Self::TaskSpace {
                mu: default_mu(),
                tilt_guard: tilt_guard.clone(),
                regularization: 0.0,
            },
            Self::Prioritized {
                stage1_weights: default_stage1(),
                mu1: default_mu(),
                mu2: default_mu(),
                hold_tolerance: default_hold(),
                tilt_guard: tilt_guard.clone(),
                regularization: 0.0,
            },
        ]
    }
}

impl Default for FormulationConfig {
    fn default() -> Self {
        Self::JointSpace {
            tilt_guard: TiltGuardSettings::default(),
            regularization: 0.0,
        }
    }
}

/// Weights of `W_q` by block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightRows {
    /// Base translation rows.
    pub base_translation: f64,
    /// Base rotation rows.
    pub base_rotation: f64,
    /// Joint rows.
    pub arm: f64,
}

/// Stage-independent parts shared by the built-ins: the QP buffers and the tilt guard.
#[derive(Debug, Clone)]
struct Common {
    guard: TiltGuardSettings,
    regularization: f64,
    qp: InputQp,
    solution: Solution,
    p: DMatrix<f64>,
    f: DVector<f64>,
    /// Residual buffer of length `nv`.
    r: DVector<f64>,
    /// `E` buffer, `nv x n_u`.
    e: DMatrix<f64>,
    /// `J B`, `6 x n_u`.
    jb: DMatrix<f64>,
    /// General rows and their bounds, `capacity x n_u`.
    rows: DMatrix<f64>,
    rows_lower: DVector<f64>,
    rows_upper: DVector<f64>,
    u_prev: DVector<f64>,
}

impl Common {
    fn new(
        dims: Dims,
        limits: &Limits,
        guard: &TiltGuardSettings,
        regularization: f64,
        row_capacity: usize,
        path: &str,
    ) -> Result<Self, ConfigError> {
        check_non_negative(&format!("{path}.regularization"), regularization)?;
        if dims.n_u() > dims.nv() && regularization <= 0.0 {
            return Err(ConfigError::Invalid {
                path: format!("{path}.regularization"),
                reason: format!(
                    "{} inputs exceed {} velocities, so P is only semidefinite: set a positive regularization",
                    dims.n_u(),
                    dims.nv()
                ),
            });
        }
        if guard.enabled {
            check_positive(&format!("{path}.tilt_guard.threshold"), guard.threshold)?;
            check_non_negative(&format!("{path}.tilt_guard.kp"), guard.kp)?;
            check_non_negative(&format!("{path}.tilt_guard.kd"), guard.kd)?;
        }
        let (n_u, nv) = (dims.n_u(), dims.nv());
        let mut qp = InputQp::with_capacity(n_u, row_capacity);
        qp.set_bounds(limits.input_lower.as_slice(), limits.input_upper.as_slice())
            .map_err(|e| ConfigError::Invalid {
                path: "model.limits".into(),
                reason: e.to_string(),
            })?;
        // Start the input-smoothing reference at the middle of the box.
        let u_prev = DVector::from_fn(n_u, |i, _| {
            let (l, u) = (limits.input_lower[i], limits.input_upper[i]);
            if l.is_finite() && u.is_finite() {
                0.5 * (l + u)
            } else {
                0.0
            }
        });
        Ok(Self {
            guard: guard.clone(),
            regularization,
            qp,
            solution: Solution::new(n_u, row_capacity),
            p: DMatrix::zeros(n_u, n_u),
            f: DVector::zeros(n_u),
            r: DVector::zeros(nv),
            e: DMatrix::zeros(nv, n_u),
            jb: DMatrix::zeros(6, n_u),
            rows: DMatrix::zeros(row_capacity, n_u),
            rows_lower: DVector::zeros(row_capacity),
            rows_upper: DVector::zeros(row_capacity),
            u_prev,
        })
    }

    fn clear_objective(&mut self) {
        // On the slices: nalgebra's element iterator does not vectorize.
        self.p.as_mut_slice().fill(0.0);
        self.f.as_mut_slice().fill(0.0);
    }

    /// Adds `weight/2 |E u + r|^2` with `E` = the first `k` rows of `self.e`
    /// and `r` = the first `k` entries of `self.r`.
    fn add_least_squares(&mut self, k: usize, weight: f64) {
        let ld = self.e.nrows();
        add_gram(
            &mut self.p,
            &mut self.f,
            self.e.as_slice(),
            ld,
            k,
            self.r.as_slice(),
            weight,
        );
    }

    /// Adds the joint-space term `weight/2 |B u + h - a_q|^2`.
    fn add_joint_space(&mut self, input: &FormulationInput<'_>, weight: f64) {
        let b = &input.prediction.b;
        copy_into(&mut self.r, &input.prediction.h);
        self.r -= input.a_q;
        add_gram(
            &mut self.p,
            &mut self.f,
            b.as_slice(),
            b.nrows(),
            b.nrows(),
            self.r.as_slice(),
            weight,
        );
    }

    /// Adds the task-space term `1/2 |J (B u + h) + Jdot nu - a_e|^2`.
    fn add_task_space(&mut self, input: &FormulationInput<'_>) {
        matmul_into(&input.terms.jacobian, &input.prediction.b, &mut self.jb);
        let mut r6 = Vector6::zeros();
        matmul_into(&input.terms.jacobian, &input.prediction.h, &mut r6);
        r6 += input.terms.jdot_nu - input.a_e;
        add_gram(
            &mut self.p,
            &mut self.f,
            self.jb.as_slice(),
            6,
            6,
            r6.as_slice(),
            1.0,
        );
    }

    /// Adds `lambda/2 |u - u_prev|^2`.
    fn add_regularization(&mut self) {
        if self.regularization > 0.0 {
            let lambda = self.regularization;
            for i in 0..self.p.nrows() {
                self.p[(i, i)] += lambda;
            }
            self.f.axpy(-lambda, &self.u_prev, 1.0);
        }
    }

    /// `u_fl` is the optimum of this stage's objective when it is feasible:
    /// no regularization pulls toward `u_prev` and no tilt-guard row is
    /// written at `q`.
    fn plain_at(&self, q: &Configuration) -> bool {
        if self.regularization > 0.0 {
            return false;
        }
        if !self.guard.enabled {
            return true;
        }
        let (roll, pitch) = base_roll_pitch(q);
        !self.guard_acts_on(roll) && !self.guard_acts_on(pitch)
    }

    /// The tilt guard writes a row for an angle past its threshold.
    fn guard_acts_on(&self, angle: f64) -> bool {
        angle.abs() > self.guard.threshold
    }

    /// Writes the tilt-guard rows (from row `start`) and returns how many.
    fn write_guard_rows(&mut self, input: &FormulationInput<'_>, start: usize) -> usize {
        if !self.guard.enabled {
            return 0;
        }
        let (roll, pitch) = base_roll_pitch(input.q);
        let omega = Vector3::new(input.nu[3], input.nu[4], input.nu[5]);
        let (a, b) = roll_pitch_rate_rows(roll, pitch);
        let (roll_rate, pitch_rate) = (a.dot(&omega), b.dot(&omega));
        // Time derivatives of the rows a(roll, pitch), b(roll): the
        // velocity-product part of the Euler accelerations.
        let (sr, cr) = roll.sin_cos();
        let cp = pitch.cos().max(1e-6);
        let tp = pitch.sin() / cp;
        let a_dot = Vector3::new(
            0.0,
            cr * roll_rate * tp + sr * pitch_rate / (cp * cp),
            -sr * roll_rate * tp + cr * pitch_rate / (cp * cp),
        );
        let b_dot = Vector3::new(0.0, -sr * roll_rate, -cr * roll_rate);
        let pred = input.prediction;
        let mut count = 0;
        for (angle, rate, row, row_dot) in
            [(roll, roll_rate, a, a_dot), (pitch, pitch_rate, b, b_dot)]
        {
            if !self.guard_acts_on(angle) || start + count >= self.rows.nrows() {
                continue;
            }
            let sign = angle.signum();
            // sign * (row . (B_w u + h_w) + row_dot . omega) <= limit
            let limit =
                -self.guard.kp * (angle.abs() - self.guard.threshold) - self.guard.kd * sign * rate;
            let mut constant = row_dot.dot(&omega);
            for k in 0..3 {
                constant += row[k] * pred.h[3 + k];
            }
            let i = start + count;
            for c in 0..self.rows.ncols() {
                let mut coeff = 0.0;
                for k in 0..3 {
                    coeff += row[k] * pred.b[(3 + k, c)];
                }
                self.rows[(i, c)] = sign * coeff;
            }
            self.rows_lower[i] = f64::NEG_INFINITY;
            self.rows_upper[i] = limit - sign * constant;
            count += 1;
        }
        count
    }

    /// Loads `P`, `f` and the first `m` rows into the QP and solves it with
    /// `solver`; if the guard rows (the last `guard` of the `m`) make it
    /// infeasible, solves again without them.
    fn solve_stage<S: InputSolver>(
        &mut self,
        solver: &mut S,
        m: usize,
        guard: usize,
    ) -> Result<(Status, bool), ControlError> {
        // P is exactly symmetric: add_gram gives P_ij and P_ji the same value.
        self.qp.set_quadratic_columns(self.p.as_slice())?;
        self.qp.set_linear(self.f.as_slice())?;
        self.load_rows(m)?;
        solver.solve(&self.qp, &mut self.solution)?;
        let mut dropped = false;
        if guard > 0 && self.solution.status == Status::Infeasible {
            self.load_rows(m - guard)?;
            solver.solve(&self.qp, &mut self.solution)?;
            dropped = true;
        }
        Ok((self.solution.status, dropped))
    }

    fn load_rows(&mut self, m: usize) -> Result<(), ControlError> {
        if m == 0 {
            self.qp.clear_rows();
        } else {
            self.qp.set_rows(
                self.rows.rows(0, m),
                &self.rows_lower.as_slice()[..m],
                &self.rows_upper.as_slice()[..m],
            )?;
        }
        Ok(())
    }

    fn qp(&self) -> &InputQp {
        &self.qp
    }

    fn usable(status: Status) -> bool {
        matches!(
            status,
            Status::Optimal | Status::Clipped | Status::IterationLimit
        )
    }

    fn finish(&mut self, out: &mut InnerSolution) -> Result<(), ControlError> {
        if !self.solution.u.as_slice().iter().all(|v| v.is_finite()) {
            return Err(ControlError::Diverged { what: "u" });
        }
        copy_into(&mut out.u, &self.solution.u);
        out.stats.active_bounds = self.solution.active_bounds();
        copy_into(&mut self.u_prev, &self.solution.u);
        Ok(())
    }
}

/// Roll and pitch of the base at `q` (the angles the tilt guard watches).
fn base_roll_pitch(q: &Configuration) -> (f64, f64) {
    roll_pitch(q.quat_b.to_rotation_matrix().matrix())
}

/// Which single-stage objective a [`SingleStage`] formulation builds.
#[derive(Debug, Clone, PartialEq)]
enum SingleObjective {
    Joint,
    Weighted(DVector<f64>),
    Task { mu: f64 },
}

/// `joint-space`, `weighted-joint-space` or `task-space`: one QP per step.
#[derive(Debug, Clone)]
pub struct SingleStage {
    objective: SingleObjective,
    common: Common,
}

impl SingleStage {
    fn name(&self) -> &'static str {
        match self.objective {
            SingleObjective::Joint => "joint-space",
            SingleObjective::Weighted(_) => "weighted-joint-space",
            SingleObjective::Task { .. } => "task-space",
        }
    }

    fn solve<S: InputSolver>(
        &mut self,
        input: &FormulationInput<'_>,
        solver: &mut S,
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        let c = &mut self.common;
        c.clear_objective();
        match &self.objective {
            SingleObjective::Joint => c.add_joint_space(input, 1.0),
            SingleObjective::Weighted(w) => {
                copy_into(&mut c.e, &input.prediction.b);
                copy_into(&mut c.r, &input.prediction.h);
                c.r -= input.a_q;
                for (i, wi) in w.iter().enumerate() {
                    c.e.row_mut(i).scale_mut(*wi);
                    c.r[i] *= wi;
                }
                let nv = input.a_q.len();
                c.add_least_squares(nv, 1.0);
            }
            SingleObjective::Task { mu } => {
                c.add_task_space(input);
                c.add_joint_space(input, *mu);
            }
        }
        c.add_regularization();
        let guard = c.write_guard_rows(input, 0);
        let (status, dropped) = c.solve_stage(solver, guard, guard)?;
        out.stats.status = status;
        out.stats.stage_status = [status, Status::Unsolved];
        out.stats.iterations = c.solution.iterations;
        out.stats.guard_rows = guard;
        out.stats.guard_dropped = dropped;
        out.stats.fallback = false;
        c.finish(out)
    }
}

/// `prioritized`: base rows first, then the EE task in what is left.
#[derive(Debug, Clone)]
pub struct Prioritized {
    stage1_weights: [f64; 6],
    mu1: f64,
    mu2: f64,
    hold_tolerance: f64,
    /// Stage 1: base rows (tilt-guard rows only).
    first: Common,
    /// Stage 2: the EE task, with the hold rows and the tilt-guard rows.
    second: Common,
}

impl Prioritized {
    fn solve<S: InputSolver>(
        &mut self,
        input: &FormulationInput<'_>,
        solvers: &mut [S],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        let pred = input.prediction;
        let (solver1, solver2) = solvers.split_at_mut(1);

        // Stage 1: sum_i w_i/2 ((B u + h - a_q)_i)^2 over the base rows, + mu_1 joint-space.
        let c = &mut self.first;
        c.clear_objective();
        copy_into(&mut c.e, &pred.b);
        copy_into(&mut c.r, &pred.h);
        c.r -= input.a_q;
        for i in 0..6 {
            let w = self.stage1_weights[i].sqrt();
            c.e.row_mut(i).scale_mut(w);
            c.r[i] *= w;
        }
        c.add_least_squares(6, 1.0);
        c.add_joint_space(input, self.mu1);
        c.add_regularization();
        let guard = c.write_guard_rows(input, 0);
        let (status1, dropped1) = c.solve_stage(&mut solver1[0], guard, guard)?;
        out.stats.stage_status = [status1, Status::Unsolved];
        out.stats.iterations = c.solution.iterations;
        out.stats.guard_rows = guard;
        out.stats.guard_dropped = dropped1;
        out.stats.fallback = false;
        out.stats.status = status1;
        c.finish(out)?;
        if !Common::usable(status1) {
            return Ok(());
        }
        let u1 = &c.solution.u;

        // Stage 2: task space, holding (B u)_i within the band around (B u_1)_i.
        let c2 = &mut self.second;
        c2.clear_objective();
        c2.add_task_space(input);
        c2.add_joint_space(input, self.mu2);
        c2.add_regularization();
        let mut m = 0;
        for i in 0..6 {
            if self.stage1_weights[i] > 0.0 {
                let target: f64 = pred
                    .b
                    .row(i)
                    .iter()
                    .zip(u1.iter())
                    .map(|(b, u)| b * u)
                    .sum();
                c2.rows.row_mut(m).copy_from(&pred.b.row(i));
                c2.rows_lower[m] = target - self.hold_tolerance;
                c2.rows_upper[m] = target + self.hold_tolerance;
                m += 1;
            }
        }
        let guard2 = if dropped1 {
            0
        } else {
            c2.write_guard_rows(input, m)
        };
        let (status2, dropped2) = c2.solve_stage(&mut solver2[0], m + guard2, guard2)?;
        out.stats.stage_status[1] = status2;
        out.stats.iterations += c2.solution.iterations;
        out.stats.guard_dropped |= dropped2;
        if Common::usable(status2) {
            out.stats.status = status2;
            c2.finish(out)
        } else {
            // Stage 2 failed (it should not: u_1 is feasible); out keeps stage 1's input.
            out.stats.fallback = true;
            Ok(())
        }
    }
}

/// The built-in formulations, dispatched statically.
// One per controller, kept inline: no indirection on the hot path.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum BuiltinFormulation {
    /// `joint-space`, `weighted-joint-space` or `task-space`.
    Single(SingleStage),
    /// `prioritized`.
    Prioritized(Prioritized),
}

impl BuiltinFormulation {
    /// QPs per step of the formulation `config` describes.
    pub fn stages_of(config: &FormulationConfig) -> usize {
        match config {
            FormulationConfig::Prioritized { .. } => 2,
            _ => 1,
        }
    }

    /// Builds a built-in formulation for a model.
    pub fn new(
        config: &FormulationConfig,
        dims: Dims,
        limits: &Limits,
    ) -> Result<Self, ConfigError> {
        let path = "formulation";
        let guard_capacity = 2;
        Ok(match config {
            FormulationConfig::JointSpace {
                tilt_guard,
                regularization,
            } => Self::Single(SingleStage {
                objective: SingleObjective::Joint,
                common: Common::new(
                    dims,
                    limits,
                    tilt_guard,
                    *regularization,
                    guard_capacity,
                    path,
                )?,
            }),
            FormulationConfig::WeightedJointSpace {
                weights,
                tilt_guard,
                regularization,
            } => {
                check_positive(
                    &format!("{path}.weights.base_translation"),
                    weights.base_translation,
                )?;
                check_positive(
                    &format!("{path}.weights.base_rotation"),
                    weights.base_rotation,
                )?;
                check_positive(&format!("{path}.weights.arm"), weights.arm)?;
                let w = DVector::from_fn(dims.nv(), |i, _| match i {
                    0..3 => weights.base_translation,
                    3..6 => weights.base_rotation,
                    _ => weights.arm,
                });
                Self::Single(SingleStage {
                    objective: SingleObjective::Weighted(w),
                    common: Common::new(
                        dims,
                        limits,
                        tilt_guard,
                        *regularization,
                        guard_capacity,
                        path,
                    )?,
                })
            }
            FormulationConfig::TaskSpace {
                mu,
                tilt_guard,
                regularization,
            } => {
                check_positive(&format!("{path}.mu"), *mu)?;
                Self::Single(SingleStage {
                    objective: SingleObjective::Task { mu: *mu },
                    common: Common::new(
                        dims,
                        limits,
                        tilt_guard,
                        *regularization,
                        guard_capacity,
                        path,
                    )?,
                })
            }
            FormulationConfig::Prioritized {
                stage1_weights,
                mu1,
                mu2,
                hold_tolerance,
                tilt_guard,
                regularization,
            } => {
                check_each(
                    &format!("{path}.stage1_weights"),
                    stage1_weights,
                    check_non_negative,
                )?;
                if stage1_weights.iter().all(|w| *w == 0.0) {
                    return Err(ConfigError::Invalid {
                        path: format!("{path}.stage1_weights"),
                        reason: "at least one base row must have a positive weight".into(),
                    });
                }
                check_positive(&format!("{path}.mu1"), *mu1)?;
                check_positive(&format!("{path}.mu2"), *mu2)?;
                check_positive(&format!("{path}.hold_tolerance"), *hold_tolerance)?;
                let hold = stage1_weights.iter().filter(|w| **w > 0.0).count();
                Self::Prioritized(Prioritized {
                    stage1_weights: *stage1_weights,
                    mu1: *mu1,
                    mu2: *mu2,
                    hold_tolerance: *hold_tolerance,
                    first: Common::new(
                        dims,
                        limits,
                        tilt_guard,
                        *regularization,
                        guard_capacity,
                        path,
                    )?,
                    second: Common::new(
                        dims,
                        limits,
                        tilt_guard,
                        *regularization,
                        hold + guard_capacity,
                        path,
                    )?,
                })
            }
        })
    }
}

impl<S: InputSolver> Formulation<S> for BuiltinFormulation {
    fn name(&self) -> &str {
        match self {
            Self::Single(s) => s.name(),
            Self::Prioritized(_) => "prioritized",
        }
    }

    fn stages(&self) -> usize {
        match self {
            Self::Single(_) => 1,
            Self::Prioritized(_) => 2,
        }
    }

    fn row_capacity(&self, stage: usize) -> usize {
        match self {
            Self::Single(s) => s.common.rows.nrows(),
            Self::Prioritized(p) if stage == 0 => p.first.rows.nrows(),
            Self::Prioritized(p) => p.second.rows.nrows(),
        }
    }

    fn last_qp(&self, stage: usize) -> Option<&InputQp> {
        match (self, stage) {
            (Self::Single(s), 0) => Some(s.common.qp()),
            (Self::Prioritized(p), 0) => Some(p.first.qp()),
            (Self::Prioritized(p), 1) => Some(p.second.qp()),
            _ => None,
        }
    }

    fn feedback_linearizing(&self, ctx: &ShortcutContext<'_>) -> bool {
        match self {
            Self::Single(s) => {
                let task = matches!(s.objective, SingleObjective::Task { .. });
                s.common.plain_at(ctx.q) && !(task && ctx.damped)
            }
            // Stage 1 is zero at u_fl; stage 2 holds it and its task-space
            // term is zero there only if the resolution was exact.
            Self::Prioritized(p) => {
                p.first.plain_at(ctx.q) && p.second.plain_at(ctx.q) && !ctx.damped
            }
        }
    }

    fn skipped(&mut self, u: &DVector<f64>) {
        match self {
            Self::Single(s) => copy_into(&mut s.common.u_prev, u),
            Self::Prioritized(p) => {
                copy_into(&mut p.first.u_prev, u);
                copy_into(&mut p.second.u_prev, u);
            }
        }
    }

    fn solve(
        &mut self,
        input: &FormulationInput<'_>,
        solvers: &mut [S],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        let needed = <Self as Formulation<S>>::stages(self);
        if solvers.len() < needed {
            return Err(ControlError::Custom {
                part: "formulation",
                reason: format!("{needed} solvers needed, {} given", solvers.len()),
            });
        }
        match self {
            Self::Single(s) => s.solve(input, &mut solvers[0], out),
            Self::Prioritized(p) => p.solve(input, solvers, out),
        }
    }
}
