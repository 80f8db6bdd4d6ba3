//! The controller of Fig. 2: supervisor -> admittance -> outer loop ->
//! redundancy resolution -> formulation -> inner solver, one call per step.

use std::time::Instant;

use aphri_model::{Dims, Dynamics, Limits, State, Terms};
use aphri_qp::{InputSolver, Solver, Status};
use nalgebra::{DVector, Matrix3, Vector3, Vector6};

use crate::TrajectorySample;
use crate::config::ControllerConfig;
use crate::config_error::ConfigError;
use crate::error::ControlError;
use crate::inner::Prediction;
use crate::inner::feedback_linearization::FeedbackLinearization;
use crate::inner::{
    BuiltinFormulation, FallbackContext, Formulation, FormulationChoice, FormulationInput,
    InnerSolution, InnerStats, Safeguard, ShortcutContext,
};
use crate::interaction::admittance::Admittance;
use crate::interaction::supervisor::{Supervisor, SupervisorOutput};
use crate::linalg::copy_into;
use crate::motion::null_space::NullSpace;
use crate::motion::objective::{Objective, ObjectiveContext};
use crate::motion::outer_loop::{EeMeasurement, OuterLoop};
use crate::motion::redundancy::{Redundancy, RedundancyReport};
use crate::motion::weighting::{JointWeighting, WeightingContext};
use crate::registry::Registry;

/// How far a desired rotation may be from orthonormal (a planner's
/// rotations are exact to rounding; this leaves room for accumulated
/// products).
const ROTATION_TOL: f64 = 1e-6;

/// Everything one step computed, for logging and plots.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Inputs `u = (rotor thrusts, joint efforts)`.
    pub u: DVector<f64>,
    /// Commanded EE acceleration `a_e` (eqs. 11-12), world frame.
    pub a_e: Vector6<f64>,
    /// Null-space acceleration `a_z` (eq. 16).
    pub a_z: DVector<f64>,
    /// Desired joint-space acceleration `a_q` (eq. 14).
    pub a_q: DVector<f64>,
    /// The desired sample the step received.
    pub desired: TrajectorySample,
    /// The reference the admittance filter produced.
    pub reference: TrajectorySample,
    /// Measured EE position.
    pub ee_position: Vector3<f64>,
    /// Measured EE orientation.
    pub ee_rotation: Matrix3<f64>,
    /// `(p_r - p_e, e_R)` (eq. 13 in the world frame).
    pub pose_error: Vector6<f64>,
    /// `(v_r - v_e, omega_r - omega_e)`.
    pub twist_error: Vector6<f64>,
    /// Supervisor output: stiffness, anchor, signed distance, injected power.
    pub supervisor: SupervisorOutput,
    /// Conditioning of the task and whether damping was used.
    pub redundancy: RedundancyReport,
    /// Total weighted null-space objective `sum k_i H_i`.
    pub objective: f64,
    /// How the inner-loop solves went (statuses, iterations, active bounds,
    /// tilt-guard rows) and whether a fallback input replaced the
    /// formulation's answer (and why).
    pub inner: InnerStats,
    /// Wall time of the inner loop, ns: the shortcut's test and, when the QP
    /// is built, `B` and `h` (unless the weighting needed them earlier), the
    /// formulation and its solves.
    pub solve_time_ns: u64,
    /// The run-time failures the step absorbed (see [`Controller::step`]).
    pub faults: StepFaults,
}

/// The run-time failures a step absorbed instead of returning `Err`: each
/// names the error and the field's doc says what the step did instead. All
/// `None` at a step that went as designed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepFaults {
    /// The supervisor (its region or stiffness law) or the admittance filter
    /// failed: the reference was held where it was (the filter did not
    /// advance), and [`StepReport::supervisor`] keeps the last evaluation
    /// that succeeded (when only the filter failed, this step's; before any,
    /// a zero spring).
    pub reference: Option<ControlError>,
    /// An objective's value or gradient was not finite: the step used
    /// `a_z = -K_n nu` (eq. 16 without the objectives) and reports
    /// [`StepReport::objective`] as zero.
    pub null_space: Option<ControlError>,
    /// The redundancy resolution failed with the configured weighting (a
    /// user weighting's `Err`, or a `W^-1` that made `a_q` non-finite): the
    /// step resolved eq. (14) with `W = I`.
    pub weighting: Option<ControlError>,
    /// The inner loop's solve returned an error (a solver's `Err`, a QP
    /// built from non-finite data): [`InnerStats::fallback`] says which
    /// input replaced the answer, with [`FallbackReason::Error`](crate::FallbackReason::Error).
    pub inner: Option<ControlError>,
}

impl StepFaults {
    /// Whether any part failed.
    pub fn any(&self) -> bool {
        self.parts().next().is_some()
    }

    /// The parts that failed, each named by its field (`reference`,
    /// `null_space`, `weighting`, `inner`), in the order of the step.
    pub fn parts(&self) -> impl Iterator<Item = (&'static str, &ControlError)> {
        [
            ("reference", &self.reference),
            ("null_space", &self.null_space),
            ("weighting", &self.weighting),
            ("inner", &self.inner),
        ]
        .into_iter()
        .filter_map(|(name, e)| e.as_ref().map(|e| (name, e)))
    }
}

/// The whole controller on a dynamics model `D` with solvers of type `S`.
pub struct Controller<D: Dynamics, S: InputSolver> {
    dynamics: D,
    dims: Dims,
    limits: Limits,
    supervisor: Supervisor,
    admittance: Admittance,
    outer: OuterLoop,
    null_space: NullSpace,
    redundancy: Redundancy,
    formulation: FormulationChoice<S>,
    solvers: Vec<S>,
    terms: Terms,
    prediction: Prediction,
    feedback: FeedbackLinearization,
    safeguard: Safeguard,
    /// The last desired rotation found to be a rotation.
    checked_rotation: Matrix3<f64>,
    shortcut: bool,
    /// A shortcut step happened since the solvers last ran: restart them cold.
    solvers_stale: bool,
    inner: InnerSolution,
    report: StepReport,
    started: bool,
}

impl<D: Dynamics> Controller<D, Solver> {
    /// Builds a controller with the solver named in `config.solver`, one
    /// instance per stage of the formulation; every name in `config` is
    /// resolved against the built-ins ([`Registry::with_builtins`]).
    pub fn new(dynamics: D, config: &ControllerConfig) -> Result<Self, ConfigError> {
        Self::from_registry(dynamics, config, &Registry::with_builtins())
    }

    /// As [`Controller::new`], resolving the solver, objectives, weighting
    /// and stiffness law named in `config` against `registry` (a user's
    /// parts registered next to the built-ins).
    pub fn from_registry(
        dynamics: D,
        config: &ControllerConfig,
        registry: &Registry,
    ) -> Result<Self, ConfigError> {
        let stages = BuiltinFormulation::stages_of(&config.formulation);
        let solvers = (0..stages)
            .map(|_| registry.build_solver(&config.solver))
            .collect::<Result<Vec<_>, _>>()?;
        Self::with_solvers_and_registry(dynamics, config, solvers, registry)
    }
}

impl<D: Dynamics, S: InputSolver> Controller<D, S> {
    /// Builds a controller from a validated configuration and one solver per
    /// stage of the configured formulation (each solver is set up here).
    ///
    /// The `solver` section of `config` is not used: the solvers are given.
    /// Named objectives, weighting and stiffness law are resolved against
    /// the built-ins ([`Registry::with_builtins`]).
    pub fn with_solvers(
        dynamics: D,
        config: &ControllerConfig,
        solvers: Vec<S>,
    ) -> Result<Self, ConfigError> {
        Self::with_solvers_and_registry(dynamics, config, solvers, &Registry::with_builtins())
    }

    /// As [`Controller::with_solvers`], resolving the named parts of
    /// `config` against `registry`.
    pub fn with_solvers_and_registry(
        dynamics: D,
        config: &ControllerConfig,
        solvers: Vec<S>,
        registry: &Registry,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        let dims = dynamics.dims();
        let limits = dynamics.limits().clone();
        let formulation = FormulationChoice::Builtin(BuiltinFormulation::new(
            &config.formulation,
            dims,
            &limits,
        )?);
        let mut controller = Self {
            supervisor: Supervisor::with_registry(&config.supervisor, registry)?,
            admittance: Admittance::new(&config.admittance)?,
            outer: OuterLoop::new(&config.outer_loop)?,
            null_space: NullSpace::with_registry(&config.null_space, dims, &limits, registry)?,
            redundancy: Redundancy::with_registry(&config.redundancy, dims, registry)?,
            formulation,
            solvers,
            terms: Terms::new(dims),
            prediction: Prediction::new(dims),
            feedback: FeedbackLinearization::new(dims.nv(), dims.n_u()),
            safeguard: Safeguard::new(&config.fallback, &limits, dims.nv())?,
            checked_rotation: Matrix3::identity(),
            shortcut: config.shortcut.enabled,
            solvers_stale: false,
            inner: InnerSolution::new(dims.n_u()),
            report: empty_report(dims),
            started: false,
            dims,
            limits,
            dynamics,
        };
        controller.setup_solvers()?;
        Ok(controller)
    }

    fn setup_solvers(&mut self) -> Result<(), ConfigError> {
        let stages = self.formulation.get_ref().stages();
        if stages == 0 {
            return Err(ConfigError::Invalid {
                path: "formulation".into(),
                reason: format!(
                    "the formulation `{}` declares zero stages: it must solve at least one QP per step",
                    self.formulation.get_ref().name()
                ),
            });
        }
        if self.solvers.len() < stages {
            return Err(ConfigError::Invalid {
                path: "solver".into(),
                reason: format!(
                    "the formulation solves {stages} QPs per step but {} solvers were given",
                    self.solvers.len()
                ),
            });
        }
        for (stage, solver) in self.solvers.iter_mut().enumerate() {
            let capacity = self
                .formulation
                .get_ref()
                .row_capacity(stage.min(stages - 1));
            solver
                .setup(self.dims.n_u(), capacity)
                .map_err(|e| ConfigError::Invalid {
                    path: "solver".into(),
                    reason: e.to_string(),
                })?;
        }
        Ok(())
    }

    /// Replaces the weighting of eq. (14) by a user's own (the settings
    /// are validated as [`Redundancy::with_weighting`] does).
    pub fn with_weighting(
        mut self,
        weighting: JointWeighting,
        settings: &crate::motion::redundancy::RedundancySettings,
    ) -> Result<Self, ConfigError> {
        self.redundancy = Redundancy::with_weighting(settings, weighting, self.dims)?;
        Ok(self)
    }

    /// Adds a user's null-space objective.
    pub fn with_objective(mut self, objective: Box<dyn Objective>) -> Self {
        self.null_space.push(objective);
        self
    }

    /// Replaces the inner-loop formulation by a user's own; `solvers` holds
    /// one solver per stage of it.
    pub fn with_formulation(
        mut self,
        formulation: Box<dyn Formulation<S>>,
        solvers: Vec<S>,
    ) -> Result<Self, ConfigError> {
        self.formulation = FormulationChoice::Custom(formulation);
        self.solvers = solvers;
        self.setup_solvers()?;
        Ok(self)
    }

    /// The dynamics model.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// Input bounds and joint limits the controller respects.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The dynamics terms of the last step.
    pub fn terms(&self) -> &Terms {
        &self.terms
    }

    /// The QP of `stage` as last solved (for recording with
    /// `aphri_qp::QpRecorder`); `None` for stages the formulation does not keep.
    pub fn last_qp(&self, stage: usize) -> Option<&aphri_qp::InputQp> {
        self.formulation.get_ref().last_qp(stage)
    }

    /// The last step's report.
    pub fn report(&self) -> &StepReport {
        &self.report
    }

    /// The null-space objectives.
    pub fn null_space(&self) -> &NullSpace {
        &self.null_space
    }

    /// Forgets the admittance state and the solvers' warm starts; the next
    /// step starts the reference at the desired sample.
    pub fn reset(&mut self) {
        self.started = false;
        self.safeguard.reset();
        for s in &mut self.solvers {
            s.reset();
        }
    }

    /// One control step: from the measured state, the measured human wrench
    /// `w_h` (force, torque at the EE, world frame) and the planner's desired
    /// sample, to the inputs `u` (in the returned report). Allocation-free.
    ///
    /// `Err` only for what the caller passed wrong: a non-finite wrench,
    /// desired sample or state, a desired rotation that is not one, a bad
    /// `dt`, a state of the wrong size, or a state the model refuses (the
    /// dynamics terms, the factor of `M` and the solve with `G` are the
    /// model's, given at construction). A part that fails at run time does
    /// not end the step: the step returns `Ok` with an input that is finite
    /// and inside the input bounds and names the error in
    /// [`StepReport::faults`]:
    /// - the supervisor (a region or stiffness law returning NaN) or the
    ///   admittance filter (an invalid spring, a diverged state): the
    ///   reference is held;
    /// - an objective whose value or gradient is not finite: `a_z = -K_n nu`;
    /// - a weighting that fails: eq. (14) with `W = I`;
    /// - the formulation or its solver returning `Err` (a user solver's, a QP
    ///   built from NaN, a back end's): the fallback input, as for a failed
    ///   status ([`FallbackReason::Error`](crate::FallbackReason::Error); for
    ///   `prioritized`, an error of stage 2 keeps stage 1's input).
    pub fn step(
        &mut self,
        state: &State,
        w_h: &Vector6<f64>,
        desired: &TrajectorySample,
        dt: f64,
    ) -> Result<&StepReport, ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::TimeStep { dt });
        }
        if !w_h.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NotFinite {
                what: "human wrench",
            });
        }
        if !desired.is_finite() {
            return Err(ControlError::NotFinite {
                what: "desired sample",
            });
        }
        // A planner sends the same rotation for many steps: check a new one only.
        if desired.rotation.matrix().as_slice() != self.checked_rotation.as_slice() {
            let error = crate::so3::orthonormality_error(&desired.rotation);
            let det = desired.rotation.matrix().determinant();
            if error > ROTATION_TOL || (det - 1.0).abs() > ROTATION_TOL {
                return Err(ControlError::NotARotation {
                    what: "desired rotation",
                    error,
                    det,
                });
            }
            self.checked_rotation = *desired.rotation.matrix();
        }
        state.validate(self.dims.n_a)?;

        // Dynamics terms; the input-to-acceleration map of eq. (6) here only
        // if the weighting reads it, otherwise when the QP is built.
        self.dynamics.terms(&state.q, &state.nu, &mut self.terms)?;
        let early = self.redundancy.needs_prediction();
        if early {
            self.prediction.update(&self.terms, w_h)?;
        }

        // Supervisor and admittance (eqs. 17-18).
        // The supervisor evaluates the filter's current reference (see the
        // chapter "Interaction-region supervisor").
        // A failed part holds the reference (the filter keeps its state).
        if !self.started {
            self.admittance.reset(desired);
            self.started = true;
        }
        let mut faults = StepFaults::default();
        let current = self.admittance.reference();
        let supervisor = self.supervisor.evaluate(
            &current.position,
            &current.linear_velocity,
            &desired.position,
        );
        match &supervisor {
            Ok(out) => {
                if let Err(e) = self.admittance.step(desired, w_h, &out.spring, dt) {
                    faults.reference = Some(e.into());
                }
            }
            Err(e) => faults.reference = Some((*e).into()),
        }
        let reference = self.admittance.reference();

        // Outer loop (eqs. 11-13).
        let outer = self.outer.evaluate(
            reference,
            &EeMeasurement {
                position: &self.terms.ee_position,
                rotation: &self.terms.ee_rotation,
                twist: &self.terms.ee_twist,
            },
        );

        // Null space (eq. 16) and redundancy resolution (eq. 14).
        let objective_ctx = ObjectiveContext {
            q: &state.q,
            nu: &state.nu,
            terms: &self.terms,
            limits: &self.limits,
            w_h,
            dt,
        };
        self.null_space.update(&objective_ctx);
        let mut objective = self
            .null_space
            .acceleration(&objective_ctx, &mut self.report.a_z);
        if !(objective.is_finite() && self.report.a_z.iter().all(|v| v.is_finite())) {
            faults.null_space = Some(ControlError::Diverged {
                what: "null-space objective (value or gradient)",
            });
            self.null_space
                .damping_acceleration(&state.nu, &mut self.report.a_z);
            objective = 0.0;
        }
        let weighting_ctx = WeightingContext {
            terms: &self.terms,
            prediction: &self.prediction,
        };
        let redundancy = match self.redundancy.resolve(
            &weighting_ctx,
            &outer.a_e,
            &self.report.a_z,
            &mut self.report.a_q,
        ) {
            Ok(report) => report,
            Err(e) => {
                faults.weighting = Some(e);
                // With W = I only the model's terms can fail it.
                self.redundancy.resolve_unweighted(
                    &weighting_ctx,
                    &outer.a_e,
                    &self.report.a_z,
                    &mut self.report.a_q,
                )?
            }
        };

        // Inner loop: the feedback-linearizing input if it is the
        // formulation's optimum and feasible, else the QP.
        let start = Instant::now();
        let ctx = ShortcutContext {
            q: &state.q,
            nu: &state.nu,
            damped: redundancy.damped,
        };
        let shortcut = self.shortcut
            && self.formulation.get().feedback_linearizing(&ctx)
            && self.feedback.feasible(
                &mut self.dynamics,
                &state.q,
                &self.terms,
                w_h,
                &self.report.a_q,
                &self.limits,
            )?;
        if shortcut {
            copy_into(&mut self.inner.u, self.feedback.input());
            let second = if self.formulation.get_ref().stages() > 1 {
                Status::Optimal
            } else {
                Status::Unsolved
            };
            self.inner.stats = InnerStats {
                status: Status::Optimal,
                stage_status: [Status::Optimal, second],
                shortcut: true,
                ..InnerStats::default()
            };
            self.solvers_stale = true;
        } else {
            if !early {
                self.prediction.update(&self.terms, w_h)?;
            }
            if self.solvers_stale {
                // The skipped QPs had no active constraint: a cold start is
                // the warm start they would have left.
                for s in &mut self.solvers {
                    s.reset();
                }
                self.solvers_stale = false;
            }
            let input = FormulationInput {
                q: &state.q,
                nu: &state.nu,
                terms: &self.terms,
                prediction: &self.prediction,
                a_q: &self.report.a_q,
                a_e: &outer.a_e,
                limits: &self.limits,
            };
            // The fallback is the controller's to report: a formulation
            // only adds its own (a later stage that failed).
            self.inner.stats = InnerStats::default();
            self.inner.error = None;
            let failed =
                match self
                    .formulation
                    .get()
                    .solve(&input, &mut self.solvers, &mut self.inner)
                {
                    Ok(()) => None,
                    Err(e) => {
                        self.inner.error = Some(e);
                        // The stage that failed: the first one without a status.
                        let last = self.formulation.get_ref().stages() - 1;
                        let statuses = &self.inner.stats.stage_status;
                        let unsolved = statuses.iter().position(|s| *s == Status::Unsolved);
                        Some(unsolved.map_or(last, |i| i.min(last)))
                    }
                };
            // Whatever the formulation returned, the applied input is inside
            // the bounds: its own, or the fallback's.
            self.safeguard.enforce(
                &mut self.inner,
                failed,
                FallbackContext {
                    dynamics: &mut self.dynamics,
                    feedback: &mut self.feedback,
                    q: &state.q,
                    terms: &self.terms,
                    w_h,
                    a_q: &self.report.a_q,
                    limits: &self.limits,
                },
            )?;
            if self.inner.stats.fallback.is_some() {
                // A failed solve leaves no warm start worth keeping.
                self.solvers_stale = true;
            }
            faults.inner = self.inner.error.take();
        }
        self.safeguard.applied(&self.inner.u);
        self.formulation.get().applied(&self.inner.u);
        let solve_time_ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);

        let r = &mut self.report;
        copy_into(&mut r.u, &self.inner.u);
        r.a_e = outer.a_e;
        r.desired.clone_from(desired);
        r.reference.clone_from(reference);
        r.ee_position = self.terms.ee_position;
        r.ee_rotation = self.terms.ee_rotation;
        r.pose_error = outer.pose_error;
        r.twist_error = outer.twist_error;
        if let Ok(supervisor) = supervisor {
            r.supervisor = supervisor;
        }
        r.redundancy = redundancy;
        r.objective = objective;
        r.inner = self.inner.stats;
        r.solve_time_ns = solve_time_ns;
        r.faults = faults;
        Ok(&self.report)
    }
}

fn empty_report(dims: Dims) -> StepReport {
    let rest = TrajectorySample::at_rest(Vector3::zeros(), nalgebra::Rotation3::identity());
    StepReport {
        u: DVector::zeros(dims.n_u()),
        a_e: Vector6::zeros(),
        a_z: DVector::zeros(dims.nv()),
        a_q: DVector::zeros(dims.nv()),
        desired: rest.clone(),
        reference: rest,
        ee_position: Vector3::zeros(),
        ee_rotation: Matrix3::identity(),
        pose_error: Vector6::zeros(),
        twist_error: Vector6::zeros(),
        supervisor: SupervisorOutput {
            spring: crate::interaction::admittance::Spring::isotropic(0.0, Vector3::zeros()),
            signed_distance: 0.0,
            nearest: Vector3::zeros(),
            normal: Vector3::z(),
            stiffness: 0.0,
            stiffness_slope: 0.0,
            stiffness_rate: 0.0,
            injected_power: 0.0,
        },
        redundancy: RedundancyReport::default(),
        objective: 0.0,
        inner: InnerStats::default(),
        solve_time_ns: 0,
        faults: StepFaults::default(),
    }
}
