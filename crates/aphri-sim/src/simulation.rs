//! A run: the plant, the controller at its own rate, the human, the desired
//! trajectory, measurement, recording and the divergence checks.
//!
//! Timeline of control step `k` (time `t_k = k / control_rate`): the human
//! wrench is evaluated at `t_k` from the true EE state; the controller gets
//! the measured state and wrench (noise added, the wrench zeroed when it is
//! not measured) and the desired sample at `t_k`; its input is held for the
//! `physics_rate / control_rate` physics steps that follow, the human wrench
//! being evaluated again at the start of each physics step and held over it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use aphri_control::{Controller, TrajectorySample};
use aphri_model::{Dynamics, Model, RigidBodyDynamics, State};
use aphri_qp::{InputSolver, Solver};
use nalgebra::{DVector, Rotation3, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::desired::DesiredTrajectory;
use crate::error::{SimError, positive};
use crate::human::{EeState, HumanInput};
use crate::integrator::{Integrator, IntegratorChoice, IntegratorKind};
use crate::noise::Noise;
use crate::plant::{Plant, PlantSettings, PlantState};
use crate::record::{CsvLog, RecordSettings, Recording, columns, status_code};
use crate::summary::{Stats, Summary};

/// Re-exported where they were first defined: a run returns them.
pub use crate::outcome::{RunResult, RunStatus, StopReason};

/// Most control steps of a run, `round(duration × rates.control)` (27.8 h
/// at 1 kHz).
pub const MAX_CONTROL_STEPS: u64 = 100_000_000;
/// Most physics steps of a run, `duration × rates.physics`.
pub const MAX_PHYSICS_STEPS: u64 = 1_000_000_000;
/// Highest control rate, Hz.
pub const MAX_CONTROL_RATE: f64 = 1e6;
/// Highest physics rate, Hz.
pub const MAX_PHYSICS_RATE: f64 = 1e7;
/// Most numbers a run records, rows × columns (`log.csv` spends at most 24
/// bytes on one, about 20 on average: 20 GB). One hour at 1 kHz on the
/// bundled robot (119 columns) is 0.43e9.
pub const MAX_RECORDED_VALUES: u64 = 1_000_000_000;
/// Rows a run keeps in memory ([`Simulation::recording`]) unless
/// [`Simulation::keep_rows`] says otherwise: 65 s at 1 kHz row by row, a
/// longer run at a stride of 2, 4, ... (62 MB on the bundled robot).
pub const MEMORY_ROWS: usize = 1 << 16;

/// `[stop]`: when a run is declared unstable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StopSettings {
    /// Largest base tilt (angle between `z_B` and `z_W`), deg, in `(0, 180]`
    /// (180: never). Default 60.
    pub max_tilt_deg: f64,
    /// Largest distance between the desired and the actual EE position, m. Default 2.
    pub max_ee_distance: f64,
}

impl Default for StopSettings {
    fn default() -> Self {
        Self {
            max_tilt_deg: 60.0,
            max_ee_distance: 2.0,
        }
    }
}

/// The timing and bookkeeping of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Simulated time, s.
    pub duration: f64,
    /// Controller rate, Hz.
    pub control_rate: f64,
    /// Physics rate, Hz: an integer multiple of the control rate.
    pub physics_rate: f64,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Divergence bounds.
    pub stop: StopSettings,
    /// Whether the controller is told the human wrench (the paper's
    /// assumption) or gets zero.
    pub measure_wrench: bool,
    /// Seed of the measurement noise.
    pub seed: u64,
    /// What is recorded.
    pub record: RecordSettings,
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            duration: 10.0,
            control_rate: 1000.0,
            physics_rate: 2000.0,
            integrator: IntegratorKind::Rk4,
            stop: StopSettings::default(),
            measure_wrench: true,
            seed: 0,
            record: RecordSettings::default(),
        }
    }
}

impl RunSettings {
    /// Checks the rates, the duration and the bounds; returns the number of
    /// physics steps per control step.
    pub fn validate(&self) -> Result<usize, SimError> {
        positive("duration", self.duration)?;
        positive("rates.control", self.control_rate)?;
        at_most("rates.control", self.control_rate, MAX_CONTROL_RATE, "Hz")?;
        positive("rates.physics", self.physics_rate)?;
        at_most("rates.physics", self.physics_rate, MAX_PHYSICS_RATE, "Hz")?;
        positive("stop.max_tilt_deg", self.stop.max_tilt_deg)?;
        at_most("stop.max_tilt_deg", self.stop.max_tilt_deg, 180.0, "deg")?;
        positive("stop.max_ee_distance", self.stop.max_ee_distance)?;
        self.record
            .validate()
            .map_err(|e| e.in_file("<scenario>", "record"))?;
        let ratio = self.physics_rate / self.control_rate;
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
            return Err(SimError::invalid(
                "rates.physics",
                format!(
                    "must be an integer multiple of rates.control ({} Hz), got {} Hz",
                    self.control_rate, self.physics_rate
                ),
            ));
        }
        let steps = (self.duration * self.control_rate).round();
        if steps < 1.0 {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "{} s at rates.control = {} Hz is no control step (a run has \
                     round(duration × rates.control)); at least {} s is one",
                    self.duration,
                    self.control_rate,
                    0.5 / self.control_rate
                ),
            ));
        }
        if steps > MAX_CONTROL_STEPS as f64 {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "{} s at rates.control = {} Hz is {steps:.3e} control steps, over the \
                     limit of {MAX_CONTROL_STEPS:.0e} per run",
                    self.duration, self.control_rate
                ),
            ));
        }
        let physics = self.duration * self.physics_rate;
        if physics > MAX_PHYSICS_STEPS as f64 {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "{} s at rates.physics = {} Hz is {physics:.3e} physics steps, over the \
                     limit of {MAX_PHYSICS_STEPS:.0e} per run",
                    self.duration, self.physics_rate
                ),
            ));
        }
        Ok(n as usize)
    }

    /// Rows a completed run records (0 when recording is off).
    pub fn recorded_rows(&self) -> usize {
        if self.record.enabled {
            self.control_steps().div_ceil(self.record.every)
        } else {
            0
        }
    }

    /// Number of control steps of the run.
    pub fn control_steps(&self) -> usize {
        (self.duration * self.control_rate).round() as usize
    }
}

/// Checks that `value` (at `key`) is at most `max` (in `unit`).
fn at_most(key: &str, value: f64, max: f64, unit: &str) -> Result<(), SimError> {
    if value <= max {
        Ok(())
    } else {
        Err(SimError::invalid(
            key,
            format!("must be at most {max} {unit}, got {value}"),
        ))
    }
}

/// One run of the closed loop.
pub struct Simulation<H: HumanInput, T: DesiredTrajectory, S: InputSolver = Solver> {
    controller: Controller<RigidBodyDynamics, S>,
    plant: Plant,
    integrator: IntegratorChoice,
    human: H,
    desired: T,
    noise: Noise,
    settings: RunSettings,
    substeps: usize,
    x: PlantState,
    measured: State,
    sample: TrajectorySample,
    applied: DVector<f64>,
    /// The row of the step being recorded (as wide as the columns).
    row: Vec<f64>,
    recording: Recording,
    /// Where rows are streamed as CSV, if anywhere.
    log: Option<CsvLog>,
    stats: Stats,
    step: usize,
    result: Option<RunResult>,
    started: bool,
    /// The last recorded EE, desired and reference orientations (the sign
    /// of the next row's quaternions follows them).
    last_quaternions: [UnitQuaternion<f64>; 3],
}

/// The tilt of a base attitude: the angle between `z_B` and `z_W`, deg.
pub fn tilt_deg(quat: &UnitQuaternion<f64>) -> f64 {
    let z = quat * Vector3::z();
    z.z.clamp(-1.0, 1.0).acos().to_degrees()
}

impl<H: HumanInput, T: DesiredTrajectory, S: InputSolver> Simulation<H, T, S> {
    /// A run from `initial` of the plant built from `nominal` with `plant`
    /// settings, driven by `controller` (on the nominal model).
    pub fn new(
        nominal: &Model,
        plant: &PlantSettings,
        controller: Controller<RigidBodyDynamics, S>,
        initial: State,
        human: H,
        desired: T,
        settings: RunSettings,
    ) -> Result<Self, SimError> {
        let substeps = settings.validate()?;
        initial.validate(nominal.n_a())?;
        let plant_model = Plant::new(nominal, plant)?;
        let x = PlantState {
            rigid: initial.clone(),
            rotor_speed: DVector::zeros(nominal.n_p()),
        };
        let integrator = IntegratorChoice::new(settings.integrator, &x);
        let names = columns(nominal.n_a(), nominal.n_p(), settings.record.solve_times);
        let rows = settings.recorded_rows();
        let values = rows as f64 * names.len() as f64;
        if values > MAX_RECORDED_VALUES as f64 {
            // The smallest `every` that fits.
            let fits = |every: usize| {
                settings.control_steps().div_ceil(every) as f64 * names.len() as f64
                    <= MAX_RECORDED_VALUES as f64
            };
            let mut every = settings.record.every;
            while !fits(every) {
                every += 1;
            }
            return Err(SimError::invalid(
                "record.every",
                format!(
                    "the run would record {rows} rows of {} columns, {values:.3e} numbers, \
                     over the limit of {MAX_RECORDED_VALUES:.0e}: set record.every to {every} or \
                     more, or shorten duration",
                    names.len()
                ),
            ));
        }
        let row = vec![f64::NAN; names.len()];
        let recording = Recording::new(names, rows.min(MEMORY_ROWS));
        let mut sample = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
        desired.sample(0.0, &mut sample);
        Ok(Self {
            controller,
            plant: plant_model,
            integrator,
            human,
            desired,
            noise: Noise::new(plant.noise, settings.seed),
            stats: Stats::new(),
            substeps,
            measured: initial,
            x,
            sample,
            applied: DVector::zeros(nominal.n_p() + nominal.n_a()),
            row,
            recording,
            log: None,
            settings,
            step: 0,
            result: None,
            started: false,
            last_quaternions: [UnitQuaternion::identity(); 3],
        })
    }

    /// The run's settings.
    pub fn settings(&self) -> &RunSettings {
        &self.settings
    }

    /// The plant's current state.
    pub fn state(&self) -> &PlantState {
        &self.x
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<RigidBodyDynamics, S> {
        &self.controller
    }

    /// What was recorded so far and kept in memory: every recorded row up
    /// to [`MEMORY_ROWS`] (or [`Simulation::keep_rows`]), past it a uniform
    /// subset ([`Recording::stride`]).
    pub fn recording(&self) -> &Recording {
        &self.recording
    }

    /// Keeps at most `rows` rows in memory (at least 2): reallocates the
    /// recording, so call it before the first step.
    pub fn keep_rows(&mut self, rows: usize) {
        let names = self.recording.names().to_vec();
        self.recording = Recording::new(names, rows.min(self.settings.recorded_rows()));
    }

    /// Streams every row recorded from now on (call it before the first
    /// step) as CSV into `out`, `path` naming it in messages; replaces a log
    /// set before. The header goes out at once.
    pub fn log_to(&mut self, out: Box<dyn Write + Send>, path: PathBuf) -> Result<(), SimError> {
        self.log = Some(CsvLog::new(out, path, self.recording.names())?);
        Ok(())
    }

    /// [`Simulation::log_to`] the file `path` (created, or truncated).
    pub fn log_to_file(&mut self, path: &Path) -> Result<(), SimError> {
        self.log = Some(CsvLog::create(path, self.recording.names())?);
        Ok(())
    }

    /// The first error writing the log, if any (the run goes on; the log
    /// stops).
    pub fn log_error(&self) -> Option<SimError> {
        self.log.as_ref().and_then(CsvLog::error)
    }

    /// Flushes and closes the log: the rows written, none without a log,
    /// or the first write error.
    pub fn finish_log(&mut self) -> Result<Option<usize>, SimError> {
        self.log.take().map(CsvLog::finish).transpose()
    }

    /// The result, once the run has ended.
    pub fn result(&self) -> Option<&RunResult> {
        self.result.as_ref()
    }

    /// Statistics of the run so far.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.step as f64 / self.settings.control_rate
    }

    fn stop(&mut self, reason: StopReason) -> RunResult {
        let r = RunResult {
            status: RunStatus::Unstable,
            reason: Some(reason),
            time: self.time(),
            steps: self.step,
        };
        self.result = Some(r.clone());
        r
    }

    /// The human wrench at `t`; a non-finite one ends the run.
    fn human_wrench(&mut self, t: f64, ee: &EeState) -> Result<Vector6<f64>, StopReason> {
        let w = self.human.wrench(t, ee);
        if w.iter().all(|v| v.is_finite()) {
            Ok(w)
        } else {
            Err(StopReason::NonFiniteState(format!(
                "the human model returned a non-finite wrench at t = {t} s"
            )))
        }
    }

    fn ee_state(&mut self) -> Result<EeState, StopReason> {
        let ee = self
            .plant
            .ee_state(&self.x.rigid)
            .map_err(|e| StopReason::NonFiniteState(e.to_string()))?;
        Ok(ee)
    }

    /// One control step and the physics steps it holds its input over.
    /// Returns the result once the run has ended (then further calls return
    /// it again without stepping).
    pub fn step(&mut self) -> Option<RunResult> {
        if let Some(r) = &self.result {
            return Some(r.clone());
        }
        let t = self.time();
        let ee = match self.ee_state() {
            Ok(ee) => ee,
            Err(reason) => return Some(self.stop(reason)),
        };
        self.desired.sample(t, &mut self.sample);
        // Divergence checks on the state at t.
        let tilt = tilt_deg(&self.x.rigid.q.quat_b);
        self.stats.observe_tilt(tilt);
        if tilt > self.settings.stop.max_tilt_deg {
            return Some(self.stop(StopReason::Tilt { deg: tilt }));
        }
        let distance = (ee.position - self.sample.position).norm();
        if distance > self.settings.stop.max_ee_distance {
            return Some(self.stop(StopReason::EeDistance { m: distance }));
        }
        if self.step >= self.settings.control_steps() {
            let r = RunResult {
                status: RunStatus::Completed,
                reason: None,
                time: t,
                steps: self.step,
            };
            self.result = Some(r.clone());
            return Some(r);
        }

        let w_h = match self.human_wrench(t, &ee) {
            Ok(w) => w,
            Err(reason) => return Some(self.stop(reason)),
        };
        self.noise.measure_state(&self.x.rigid, &mut self.measured);
        let w_meas = if self.settings.measure_wrench {
            self.noise.measure_wrench(&w_h)
        } else {
            Vector6::zeros()
        };
        let dt = 1.0 / self.settings.control_rate;
        if let Err(e) = self
            .controller
            .step(&self.measured, &w_meas, &self.sample, dt)
        {
            return Some(self.stop(StopReason::Controller(e.to_string())));
        }
        let report = self.controller.report();
        self.plant.command(&report.u);
        if !self.started {
            // The rotors start spun up to the first command.
            let w0 = self.plant.commanded_speed();
            self.x.rotor_speed.as_mut_slice().copy_from_slice(w0);
            self.started = true;
        }
        if !self.plant.rotors().has_lag() {
            let w = self.plant.commanded_speed();
            self.x.rotor_speed.as_mut_slice().copy_from_slice(w);
        }
        self.plant.applied(&self.x, &mut self.applied);

        // Statistics and the row of this step.
        let limits = self.controller.limits();
        let sat = saturated(&report.u, limits);
        self.stats.add(report, sat != 0);
        if self.settings.record.enabled && self.step.is_multiple_of(self.settings.record.every) {
            let x = &self.x;
            let sample = &self.sample;
            let applied = &self.applied;
            let last_quaternions = &mut self.last_quaternions;
            {
                let mut w = RowWriter {
                    row: &mut self.row,
                    i: 0,
                };
                w.push(t);
                write_state(&mut w, &x.rigid);
                let ee_twist = [ee.linear_velocity, ee.angular_velocity];
                let [q_ee, q_desired, q_reference] = last_quaternions;
                write_pose(&mut w, &ee.position, &ee.rotation, &ee_twist, q_ee);
                write_sample(&mut w, sample, q_desired);
                write_sample(&mut w, &report.reference, q_reference);
                w.extend(report.pose_error.iter().copied());
                w.push(report.pose_error.norm_squared());
                w.push(tilt);
                w.extend(report.u.iter().copied());
                w.extend(applied.iter().copied());
                w.extend(x.rotor_speed.iter().copied());
                for k in 0..report.u.len() {
                    w.push(((sat >> k) & 1) as f64);
                }
                w.extend(w_h.iter().copied());
                w.extend(w_meas.iter().copied());
                w.push(report.supervisor.stiffness);
                w.push(report.supervisor.signed_distance);
                w.push(report.supervisor.injected_power);
                w.push(status_code(report.inner.status));
                w.push(report.inner.iterations as f64);
                w.push(if report.inner.shortcut { 1.0 } else { 0.0 });
                w.push(if report.inner.fallback.is_some() {
                    1.0
                } else {
                    0.0
                });
                if self.settings.record.solve_times {
                    w.push(report.solve_time_ns as f64);
                }
                debug_assert_eq!(w.i, w.row.len(), "row width");
            }
            self.recording.push(&self.row);
            if let Some(log) = &mut self.log {
                log.write_row(&self.row);
            }
        }

        // Physics steps with the input held.
        let h = 1.0 / self.settings.physics_rate;
        for s in 0..self.substeps {
            let w = if s == 0 {
                w_h
            } else {
                // The EE's kinematics only for a model that reads them.
                let ee = if self.human.reads_ee_state() {
                    match self.ee_state() {
                        Ok(ee) => ee,
                        Err(reason) => return Some(self.stop(reason)),
                    }
                } else {
                    ee
                };
                match self.human_wrench(t + s as f64 * h, &ee) {
                    Ok(w) => w,
                    Err(reason) => return Some(self.stop(reason)),
                }
            };
            self.plant.set_human_wrench(&w);
            if let Err(e) = self.integrator.step(&mut self.plant, &mut self.x, h) {
                return Some(self.stop(StopReason::NonFiniteState(e.to_string())));
            }
        }
        self.step += 1;
        if let Err(e) = self.x.rigid.validate(self.plant.model().n_a()) {
            return Some(self.stop(StopReason::NonFiniteState(e.to_string())));
        }
        None
    }

    /// Runs to the end (or to the first instability), timing it.
    pub fn run(&mut self) -> RunResult {
        let start = Instant::now();
        let result = loop {
            if let Some(r) = self.step() {
                break r;
            }
        };
        self.stats.set_wall_time(start.elapsed().as_secs_f64());
        result
    }

    /// The summary of the run so far (of the whole run after [`Simulation::run`]).
    pub fn summary(&self) -> Summary {
        let result = self.result.clone().unwrap_or(RunResult {
            status: RunStatus::Completed,
            reason: None,
            time: self.time(),
            steps: self.step,
        });
        self.stats.summary(&result)
    }
}

/// Which inputs are saturated, as a bit mask (bit `k` for input `k`; a
/// model with more than 64 inputs has the rest unflagged): the controller's
/// input at or beyond a bound, within `1e-9 (1 + |bound|)`. (A lagging
/// rotor's thrust differs from its command without being saturated.)
fn saturated(u: &DVector<f64>, limits: &aphri_model::Limits) -> u64 {
    let tol = |b: f64| 1e-9 * (1.0 + b.abs());
    let (lower, upper) = (&limits.input_lower, &limits.input_upper);
    let mut mask = 0;
    for k in 0..u.len().min(64) {
        if u[k] <= lower[k] + tol(lower[k]) || u[k] >= upper[k] - tol(upper[k]) {
            mask |= 1 << k;
        }
    }
    mask
}

/// Fills a row in column order.
struct RowWriter<'a> {
    row: &'a mut [f64],
    i: usize,
}

impl RowWriter<'_> {
    fn push(&mut self, v: f64) {
        if let Some(slot) = self.row.get_mut(self.i) {
            *slot = v;
        }
        self.i += 1;
    }

    fn extend(&mut self, values: impl Iterator<Item = f64>) {
        for v in values {
            self.push(v);
        }
    }
}

fn write_state(w: &mut RowWriter<'_>, s: &State) {
    w.extend(s.q.p_b.iter().copied());
    let q = s.q.quat_b.as_ref();
    w.extend([q.w, q.i, q.j, q.k].into_iter());
    w.extend(s.q.q_a.iter().copied());
    w.extend(s.nu.iter().copied());
}

fn write_pose(
    w: &mut RowWriter<'_>,
    p: &Vector3<f64>,
    r: &nalgebra::Matrix3<f64>,
    twist: &[Vector3<f64>; 2],
    previous: &mut UnitQuaternion<f64>,
) {
    w.extend(p.iter().copied());
    let mut q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    // q and -q are the same rotation: keep the one nearer the last row's.
    if q.coords.dot(&previous.coords) < 0.0 {
        q = UnitQuaternion::new_unchecked(-q.into_inner());
    }
    *previous = q;
    let c = q.as_ref();
    w.extend([c.w, c.i, c.j, c.k].into_iter());
    w.extend(twist[0].iter().copied());
    w.extend(twist[1].iter().copied());
}

fn write_sample(w: &mut RowWriter<'_>, s: &TrajectorySample, previous: &mut UnitQuaternion<f64>) {
    write_pose(
        w,
        &s.position,
        s.rotation.matrix(),
        &[s.linear_velocity, s.angular_velocity],
        previous,
    );
}

/// The EE pose of `state` on `dynamics`'s model, at rest: the desired
/// sample of a run that holds its start.
pub fn ee_at_rest(
    dynamics: &mut RigidBodyDynamics,
    state: &State,
) -> Result<TrajectorySample, SimError> {
    let mut terms = dynamics.new_terms();
    dynamics.terms(&state.q, &state.nu, &mut terms)?;
    Ok(TrajectorySample::at_rest(
        terms.ee_position,
        Rotation3::from_matrix_unchecked(terms.ee_rotation),
    ))
}
