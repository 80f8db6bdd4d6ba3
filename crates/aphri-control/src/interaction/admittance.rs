//! Admittance filter of eqs. (17)-(18): a 6-DoF mass-damper-spring between the
//! desired EE trajectory (from a planner) and the reference trajectory handed to
//! the outer loop (eqs. 11-12), integrated on R^3 x SO(3).
//!
//! # Equations as implemented
//!
//! Errors are *reference minus desired* (eq. 17 as printed uses desired minus
//! reference, which makes a push move the reference against the push; see the
//! chapter "Admittance filter" of the book for the derivation):
//!
//! - `e_p = p_r - p_d`, `e_v = v_r - v_d` (world frame);
//! - `R_e = R_r R_d'` (world frame), with angular velocity `w_e` defined by
//!   `dR_e/dt = [w_e]x R_e`, so `w_e = w_r - R_e w_d`;
//! - rotation error `e_R = log(R_e)` (world frame, angle in `[0, pi]`), the
//!   negative of eq. (18) to first order.
//!
//! With `v = (e_v, w_e)` and `a` the spring anchor, the filter integrates
//!
//! `M dv/dt + D v + f = w_h`, `f = (K_t (e_p + p_d - a), J_l^-T(e_R) K_rot e_R)`,
//!
//! with `w_h = (force, torque)` in the world frame at the EE, `K_t` from the
//! supervisor each step, `K_rot`, `M` and `D` from the settings. `f` is the
//! gradient of the spring energy `1/2 x_t' K_t x_t + 1/2 e_R' K_rot e_R`
//! (`J_l` the left Jacobian of SO(3)); for an isotropic `K_rot` the torque is
//! just `K_rot e_R`. At rest under a constant force `F`: `p_r = a + K_t^-1 F`,
//! along `F` for an isotropic `K_t`; under a torque `T` with an isotropic
//! `K_rot = k I`, the reference turns by `|T|/k` about `T`.
//!
//! The state is the error, not the reference: the reference is recomposed from
//! the desired sample each step, so the error dynamics are driven only by the
//! wrench (and the anchor offset), and with zero wrench and zero error the
//! reference is exactly the desired sample, moving or not.
//!
//! # Integrator
//!
//! Implicit midpoint (trapezoidal) rule, with the wrench and the spring held
//! over the step and the spring force linearized with the stiffness `K`:
//! `(M + dt/2 D + dt^2/4 K) dv = dt (w_h - f - D v - dt/2 K v)`. On the linear
//! part (translation; rotation about a fixed axis) it is the exact trapezoidal
//! rule: second order, A-stable (stable for any stiffness and `dt`), with the
//! exact discrete energy balance `E+ - E = dt v_m' (w_h - D v_m)`, `v_m` the
//! midpoint velocity, so the filter is passive for a constant stiffness. The
//! rotation is advanced by the exponential map of the midpoint angular
//! velocity, `R_e+ = exp(dt w_m) R_e`, then re-orthonormalized.

use aphri_linalg::FixedCholesky;
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::TrajectorySample;
use crate::config_error::{
    ConfigError, check_each, check_finite, check_non_negative, check_positive,
};
use crate::so3;

/// Relative tolerance on the symmetry of configured and per-step matrices.
const SYMMETRY_TOL: f64 = 1e-9;

/// A 6x6 matrix in configuration, rows and columns ordered (x, y, z, rx, ry, rz):
/// six numbers for a diagonal matrix, or six rows of six for a full one.
///
/// ```toml
/// mass = [2.0, 2.0, 2.0, 0.05, 0.05, 0.05]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Matrix6Config {
    /// The diagonal.
    Diagonal(Vec<f64>),
    /// The rows of a full symmetric matrix.
    Full(Vec<Vec<f64>>),
}

impl Matrix6Config {
    /// A diagonal matrix.
    pub fn diagonal(d: [f64; 6]) -> Self {
        Self::Diagonal(d.to_vec())
    }

    /// Checks that the matrix is finite, symmetric and positive definite, and
    /// returns it; errors name `path` (`path[i]` for a diagonal entry,
    /// `path[i][j]` for a full one).
    pub fn to_matrix(&self, path: &str) -> Result<Matrix6<f64>, ConfigError> {
        match self {
            Self::Diagonal(d) => {
                if d.len() != 6 {
                    return Err(ConfigError::Length {
                        path: path.to_owned(),
                        expected: 6,
                        got: d.len(),
                    });
                }
                check_each(path, d, check_positive)?;
                Ok(Matrix6::from_diagonal(&Vector6::from_column_slice(d)))
            }
            Self::Full(rows) => {
                if rows.len() != 6 {
                    return Err(ConfigError::Length {
                        path: path.to_owned(),
                        expected: 6,
                        got: rows.len(),
                    });
                }
                let mut m = Matrix6::zeros();
                for (i, row) in rows.iter().enumerate() {
                    let row_path = format!("{path}[{i}]");
                    if row.len() != 6 {
                        return Err(ConfigError::Length {
                            path: row_path,
                            expected: 6,
                            got: row.len(),
                        });
                    }
                    check_each(&row_path, row, check_finite)?;
                    for (j, &v) in row.iter().enumerate() {
                        m[(i, j)] = v;
                    }
                }
                if !is_symmetric(&m) {
                    return Err(ConfigError::Invalid {
                        path: path.to_owned(),
                        reason: "matrix is not symmetric".to_owned(),
                    });
                }
                if Factor6::new(&m).is_none() {
                    return Err(ConfigError::Invalid {
                        path: path.to_owned(),
                        reason: "matrix is not positive definite".to_owned(),
                    });
                }
                Ok(m)
            }
        }
    }
}

/// Settings of the admittance filter (eq. 17). Every matrix acts on world-frame
/// (translation, rotation) coordinates at the EE.
///
/// Defaults: mass `[2, 2, 2]` kg and `[0.05, 0.05, 0.05]` kg m^2; damping
/// `[10, 10, 10]` N s/m and `[0.5, 0.5, 0.5]` N m s/rad; rotational stiffness
/// `[1, 1, 1]` N m/rad. The translational stiffness is not here: the supervisor
/// gives it each step.
///
/// ```toml
/// [admittance]
/// mass = [2.0, 2.0, 2.0, 0.05, 0.05, 0.05]    # or six rows of six
/// damping = [10.0, 10.0, 10.0, 0.5, 0.5, 0.5]
/// stiffness_rot = [1.0, 1.0, 1.0]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdmittanceSettings {
    /// Apparent inertia `M_E`: symmetric positive definite.
    pub mass: Matrix6Config,
    /// Apparent damping `D_E`: symmetric positive definite.
    pub damping: Matrix6Config,
    /// Diagonal of the rotational stiffness (world axes), N m/rad, non-negative.
    pub stiffness_rot: [f64; 3],
    /// Whether the human wrench drives the filter (eq. 17's right-hand side).
    /// `false` keeps the reference on the desired trajectory whatever the
    /// push: the wrench is then only a disturbance that the inner loop
    /// compensates (the paper's Table I campaign, where the AM "remains still"
    /// under the measured pulses). Default `true`.
    pub wrench_input: bool,
}

impl Default for AdmittanceSettings {
    fn default() -> Self {
        Self {
            mass: Matrix6Config::diagonal([2.0, 2.0, 2.0, 0.05, 0.05, 0.05]),
            damping: Matrix6Config::diagonal([10.0, 10.0, 10.0, 0.5, 0.5, 0.5]),
            stiffness_rot: [1.0; 3],
            wrench_input: true,
        }
    }
}

impl AdmittanceSettings {
    /// Validates with key paths rooted at `admittance`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_at("admittance")
    }

    /// Validates with key paths rooted at `path` (e.g. `controller.admittance`).
    pub fn validate_at(&self, path: &str) -> Result<(), ConfigError> {
        self.mass.to_matrix(&format!("{path}.mass"))?;
        self.damping.to_matrix(&format!("{path}.damping"))?;
        check_each(
            &format!("{path}.stiffness_rot"),
            &self.stiffness_rot,
            check_non_negative,
        )
    }
}

/// The translational spring of eq. (17) for one step, as the supervisor gives
/// it: `force = -stiffness (p_r - anchor)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// Translational stiffness `K_t`, N/m: symmetric positive semi-definite,
    /// world frame.
    pub stiffness: Matrix3<f64>,
    /// Anchor point, world frame, m.
    pub anchor: Vector3<f64>,
}

impl Spring {
    /// A spring with a full stiffness matrix.
    pub fn new(stiffness: Matrix3<f64>, anchor: Vector3<f64>) -> Self {
        Self { stiffness, anchor }
    }

    /// An isotropic spring `k I`.
    pub fn isotropic(k: f64, anchor: Vector3<f64>) -> Self {
        Self::new(Matrix3::identity() * k, anchor)
    }

    /// True when the anchor and stiffness are finite and the stiffness is
    /// symmetric and positive semi-definite (all principal minors >= 0, up to
    /// rounding).
    pub fn is_valid(&self) -> bool {
        let k = &self.stiffness;
        if !(k.iter().all(|v| v.is_finite()) && self.anchor.iter().all(|v| v.is_finite())) {
            return false;
        }
        let scale = k.amax().max(f64::MIN_POSITIVE);
        if (k - k.transpose()).amax() > SYMMETRY_TOL * scale {
            return false;
        }
        let tol = 1e-12;
        let minor2 = |i: usize, j: usize| k[(i, i)] * k[(j, j)] - k[(i, j)] * k[(j, i)];
        (0..3).all(|i| k[(i, i)] >= -tol * scale)
            && minor2(0, 1) >= -tol * scale * scale
            && minor2(0, 2) >= -tol * scale * scale
            && minor2(1, 2) >= -tol * scale * scale
            && k.determinant() >= -tol * scale * scale * scale
    }
}

/// Why a step was refused; the filter state is left unchanged.
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum StepError {
    /// `dt` must be finite and positive.
    #[error("admittance: time step {0} must be finite and positive")]
    TimeStep(f64),
    /// The human wrench has a NaN or infinite entry.
    #[error("admittance: the human wrench is not finite")]
    Wrench,
    /// The desired sample has a NaN or infinite entry.
    #[error("admittance: the desired sample is not finite")]
    Desired,
    /// The spring is not finite, symmetric and positive semi-definite.
    #[error("admittance: the spring must be finite, symmetric and positive semi-definite")]
    Spring,
    /// The reference given to [`Admittance::reset_at`] is not finite.
    #[error("admittance: the reference sample is not finite")]
    Reference,
    /// The step produced a non-finite state (overflow).
    #[error("admittance: the step produced a non-finite state")]
    Diverged,
}

/// The filter state: the reference relative to the desired trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdmittanceState {
    /// `e_p = p_r - p_d`, m.
    pub position: Vector3<f64>,
    /// `e_v = v_r - v_d`, m/s.
    pub velocity: Vector3<f64>,
    /// `R_e = R_r R_d'`.
    pub rotation: Rotation3<f64>,
    /// `w_e = w_r - R_e w_d`, rad/s, world frame.
    pub angular_velocity: Vector3<f64>,
    /// `(de_v/dt, dw_e/dt)` at the end of the last step, from eq. (17).
    pub acceleration: Vector6<f64>,
}

impl AdmittanceState {
    fn zero() -> Self {
        Self {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            rotation: Rotation3::identity(),
            angular_velocity: Vector3::zeros(),
            acceleration: Vector6::zeros(),
        }
    }

    /// The rotation error `e_R = log(R_e)`, world frame, rad.
    pub fn rotation_error(&self) -> Vector3<f64> {
        so3::log(&self.rotation)
    }

    /// The error twist `(e_v, w_e)`.
    pub fn twist(&self) -> Vector6<f64> {
        stack(&self.velocity, &self.angular_velocity)
    }
}

/// The admittance filter. Allocation-free after construction.
///
/// ```
/// use aphri_control::interaction::admittance::{Admittance, AdmittanceSettings, Spring};
/// use aphri_control::TrajectorySample;
/// use nalgebra::{Rotation3, Vector3, Vector6};
///
/// let mut filter = Admittance::new(&AdmittanceSettings::default())?;
/// let desired = TrajectorySample::at_rest(Vector3::new(0.0, 0.0, 1.5), Rotation3::identity());
/// filter.reset(&desired);
/// // A 2 N push along +x on a 20 N/m spring anchored at the desired position.
/// let push = Vector6::new(2.0, 0.0, 0.0, 0.0, 0.0, 0.0);
/// let spring = Spring::isotropic(20.0, desired.position);
/// for _ in 0..20_000 {
///     filter.step(&desired, &push, &spring, 1e-3)?;
/// }
/// let moved = filter.reference().position - desired.position;
/// assert!((moved - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-6); // F/K along F
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Admittance {
    mass: Matrix6<f64>,
    mass_inv: Matrix6<f64>,
    damping: Matrix6<f64>,
    stiffness_rot: Matrix3<f64>,
    /// `K_rot = k I`: the torque is `k e_R`, no Jacobian needed.
    rot_isotropic: bool,
    state: AdmittanceState,
    /// The rotational spring torque at `state.rotation`.
    torque: Vector3<f64>,
    desired_position: Vector3<f64>,
    reference: TrajectorySample,
    /// Factor of `M + dt/2 D + dt^2/4 K` for the last (K_t, dt).
    factor: Option<(Matrix3<f64>, f64, Factor6)>,
    /// See [`AdmittanceSettings::wrench_input`].
    wrench_input: bool,
}

impl Admittance {
    /// Builds the filter from validated settings (key paths rooted at
    /// `admittance`). The error state starts at zero: the first step returns
    /// the desired sample plus the response to the wrench.
    pub fn new(settings: &AdmittanceSettings) -> Result<Self, ConfigError> {
        Self::new_at(settings, "admittance")
    }

    /// As [`Admittance::new`], with key paths rooted at `path`.
    pub fn new_at(settings: &AdmittanceSettings, path: &str) -> Result<Self, ConfigError> {
        settings.validate_at(path)?;
        let mass = settings.mass.to_matrix(&format!("{path}.mass"))?;
        let damping = settings.damping.to_matrix(&format!("{path}.damping"))?;
        let mass_inv = Factor6::new(&mass)
            .ok_or_else(|| ConfigError::Invalid {
                path: format!("{path}.mass"),
                reason: "matrix is not positive definite".to_owned(),
            })?
            .inverse();
        let [kx, ky, kz] = settings.stiffness_rot;
        Ok(Self {
            mass,
            mass_inv,
            damping,
            stiffness_rot: Matrix3::from_diagonal(&Vector3::new(kx, ky, kz)),
            rot_isotropic: kx == ky && ky == kz,
            state: AdmittanceState::zero(),
            torque: Vector3::zeros(),
            desired_position: Vector3::zeros(),
            reference: TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity()),
            factor: None,
            wrench_input: settings.wrench_input,
        })
    }

    /// Restarts with the reference on the desired sample (zero error).
    pub fn reset(&mut self, desired: &TrajectorySample) {
        self.state = AdmittanceState::zero();
        self.torque = Vector3::zeros();
        self.desired_position = desired.position;
        self.reference = desired.clone();
    }

    /// Restarts with the given reference (for example the measured EE pose):
    /// the error state is set so that the composition with `desired`
    /// reproduces `reference`.
    pub fn reset_at(
        &mut self,
        desired: &TrajectorySample,
        reference: &TrajectorySample,
    ) -> Result<(), StepError> {
        if !desired.is_finite() {
            return Err(StepError::Desired);
        }
        if !reference.is_finite() {
            return Err(StepError::Reference);
        }
        let rotation = so3::orthonormalize(&(reference.rotation * desired.rotation.inverse()));
        let rotated_w = rotation * desired.angular_velocity;
        let angular_velocity = reference.angular_velocity - rotated_w;
        let angular_acceleration = reference.angular_acceleration
            - angular_velocity.cross(&rotated_w)
            - rotation * desired.angular_acceleration;
        self.state = AdmittanceState {
            position: reference.position - desired.position,
            velocity: reference.linear_velocity - desired.linear_velocity,
            rotation,
            angular_velocity,
            acceleration: stack(
                &(reference.linear_acceleration - desired.linear_acceleration),
                &angular_acceleration,
            ),
        };
        self.torque = self.spring_torque(&self.state.rotation_error());
        self.desired_position = desired.position;
        self.reference = reference.clone();
        Ok(())
    }

    /// Advances the filter by `dt` and returns the reference at the end of the
    /// step, composed with `desired` (the desired sample at that time).
    ///
    /// `wrench_h` is the human wrench (force N, torque N m) in the world frame
    /// at the EE, and `spring` the supervisor's translational spring; both are
    /// held over the step. Non-finite inputs, `dt <= 0` and an invalid spring
    /// are refused with the state unchanged. No heap allocation.
    pub fn step(
        &mut self,
        desired: &TrajectorySample,
        wrench_h: &Vector6<f64>,
        spring: &Spring,
        dt: f64,
    ) -> Result<&TrajectorySample, StepError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::TimeStep(dt));
        }
        if !wrench_h.iter().all(|v| v.is_finite()) {
            return Err(StepError::Wrench);
        }
        if !desired.is_finite() {
            return Err(StepError::Desired);
        }
        if !spring.is_valid() {
            return Err(StepError::Spring);
        }
        let wrench_h = &if self.wrench_input {
            *wrench_h
        } else {
            Vector6::zeros()
        };
        let k = self.stiffness6(&spring.stiffness);
        let offset = desired.position - spring.anchor;
        let force = stack(
            &(spring.stiffness * (self.state.position + offset)),
            &self.torque,
        );
        let v = self.state.twist();

        // Trapezoidal step, the spring force linearized with the stiffness K:
        // (M + dt/2 D + dt^2/4 K) dv = dt (w - f(x) - D v - dt/2 K v).
        let factor = self.factor(&spring.stiffness, &k, dt)?;
        let rhs = (wrench_h - force - self.damping * v - k * v * (0.5 * dt)) * dt;
        let dv = factor.solve(&rhs);
        let v_new = v + dv;
        let v_mid = v + dv * 0.5;

        let position = self.state.position + v_mid.fixed_rows::<3>(0) * dt;
        let step_rotation = so3::exp(&(v_mid.fixed_rows::<3>(3) * dt));
        let rotation = so3::orthonormalize(&(step_rotation * self.state.rotation));
        let torque = self.spring_torque(&so3::log(&rotation));
        let force_new = stack(&(spring.stiffness * (position + offset)), &torque);
        let acceleration = self.mass_inv * (wrench_h - self.damping * v_new - force_new);

        if !(position.iter().all(|c| c.is_finite())
            && v_new.iter().all(|c| c.is_finite())
            && acceleration.iter().all(|c| c.is_finite())
            && rotation.matrix().iter().all(|c| c.is_finite()))
        {
            return Err(StepError::Diverged);
        }

        self.state = AdmittanceState {
            position,
            velocity: v_new.fixed_rows::<3>(0).into_owned(),
            rotation,
            angular_velocity: v_new.fixed_rows::<3>(3).into_owned(),
            acceleration,
        };
        self.torque = torque;
        self.desired_position = desired.position;
        self.compose(desired);
        Ok(&self.reference)
    }

    /// The reference at the end of the last step (or at the last reset).
    pub fn reference(&self) -> &TrajectorySample {
        &self.reference
    }

    /// The error state.
    pub fn state(&self) -> &AdmittanceState {
        &self.state
    }

    /// Energy stored in the filter for `spring`, J:
    /// `1/2 v'Mv + 1/2 x_t' K_t x_t + 1/2 e_R' K_rot e_R`, with
    /// `x_t = p_r - anchor` (using the desired position of the last step).
    /// For a constant spring it does not increase without input.
    pub fn energy(&self, spring: &Spring) -> f64 {
        let v = self.state.twist();
        let xt = self.state.position + self.desired_position - spring.anchor;
        let er = self.state.rotation_error();
        0.5 * v.dot(&(self.mass * v))
            + 0.5 * xt.dot(&(spring.stiffness * xt))
            + 0.5 * er.dot(&(self.stiffness_rot * er))
    }

    /// The apparent inertia `M_E`.
    pub fn mass(&self) -> &Matrix6<f64> {
        &self.mass
    }

    /// The apparent damping `D_E`.
    pub fn damping(&self) -> &Matrix6<f64> {
        &self.damping
    }

    /// The rotational stiffness `K_rot` (diagonal, world axes).
    pub fn stiffness_rot(&self) -> &Matrix3<f64> {
        &self.stiffness_rot
    }

    /// The rotational spring torque `J_l^-T(e_R) K_rot e_R`, the gradient of
    /// `1/2 e_R' K_rot e_R` on SO(3); `K_rot e_R` for an isotropic `K_rot`.
    fn spring_torque(&self, er: &Vector3<f64>) -> Vector3<f64> {
        let ke = self.stiffness_rot * er;
        if self.rot_isotropic {
            ke
        } else {
            so3::left_jacobian_inverse_transpose_mul(er, &ke)
        }
    }

    /// The spring wrench `(K_t x_t, J_l^-T(e_R) K_rot e_R)` of the current
    /// state for `spring` (the anchor as in [`Admittance::energy`]): the
    /// gradient of the spring energy; at rest it balances the human wrench.
    pub fn spring_wrench(&self, spring: &Spring) -> Vector6<f64> {
        let xt = self.state.position + self.desired_position - spring.anchor;
        stack(&(spring.stiffness * xt), &self.torque)
    }

    fn stiffness6(&self, kt: &Matrix3<f64>) -> Matrix6<f64> {
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0).copy_from(kt);
        k.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.stiffness_rot);
        k
    }

    /// The factor of `M + dt/2 D + dt^2/4 K`, reused while `K_t` and `dt` repeat.
    fn factor(
        &mut self,
        kt: &Matrix3<f64>,
        k: &Matrix6<f64>,
        dt: f64,
    ) -> Result<Factor6, StepError> {
        if let Some((last_k, last_dt, factor)) = &self.factor
            && last_k == kt
            && *last_dt == dt
        {
            return Ok(*factor);
        }
        let s = self.mass + self.damping * (0.5 * dt) + k * (0.25 * dt * dt);
        // Symmetric part only: the factorization reads the lower triangle.
        let s = (s + s.transpose()) * 0.5;
        let factor = Factor6::new(&s).ok_or(StepError::Spring)?;
        self.factor = Some((*kt, dt, factor));
        Ok(factor)
    }

    /// reference = desired (+) error.
    fn compose(&mut self, desired: &TrajectorySample) {
        let s = &self.state;
        let rotated_w = s.rotation * desired.angular_velocity;
        let r = &mut self.reference;
        r.position = desired.position + s.position;
        r.linear_velocity = desired.linear_velocity + s.velocity;
        r.linear_acceleration = desired.linear_acceleration + s.acceleration.fixed_rows::<3>(0);
        r.rotation = s.rotation * desired.rotation;
        r.angular_velocity = s.angular_velocity + rotated_w;
        // d/dt (R_e w_d) = [w_e]x R_e w_d + R_e dw_d/dt.
        r.angular_acceleration = s.acceleration.fixed_rows::<3>(3)
            + s.angular_velocity.cross(&rotated_w)
            + s.rotation * desired.angular_acceleration;
    }
}

/// Cholesky factor of a symmetric positive definite 6x6 matrix: the
/// size-fixed [`FixedCholesky`] of aphri-linalg, whose sizes are those of its
/// arrays, so that nothing is checked per call (nalgebra's generic `solve`
/// was a fifth of the step; the slice kernels' run-time size dispatch and
/// checks were an eighth).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Factor6(FixedCholesky<6>);

impl Factor6 {
    /// `None` unless every pivot is positive (NaN included); only the lower
    /// triangle of `s` is read.
    #[inline(always)]
    fn new(s: &Matrix6<f64>) -> Option<Self> {
        FixedCholesky::new(&s.data.0).ok().map(Self)
    }

    /// `S^-1 b`.
    fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let mut x = b.data.0[0];
        self.0.solve_in_place(&mut x);
        Vector6::from(x)
    }

    /// `S^-1`.
    fn inverse(&self) -> Matrix6<f64> {
        let mut x = Matrix6::identity();
        for col in &mut x.data.0 {
            self.0.solve_in_place(col);
        }
        x
    }
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

fn is_symmetric(m: &Matrix6<f64>) -> bool {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    (m - m.transpose()).amax() <= SYMMETRY_TOL * scale
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn factor6_matches_nalgebra() {
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let s = a * a.transpose() + Matrix6::identity() * 0.5;
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, 0.0, -1.0);
        let ours = Factor6::new(&s).unwrap();
        let theirs = nalgebra::Cholesky::new(s).unwrap();
        let l = Matrix6::from_fn(|i, j| ours.0.entry(i, j));
        assert!((l - theirs.l()).amax() < 1e-12);
        assert!((ours.solve(&b) - theirs.solve(&b)).amax() < 1e-12);
        assert!((s * ours.solve(&b) - b).amax() < 1e-12);
        assert!((ours.inverse() - theirs.inverse()).amax() < 1e-12);
        let mut indefinite = s;
        indefinite[(4, 4)] = -1.0;
        assert!(Factor6::new(&indefinite).is_none());
        let mut nan = s;
        nan[(2, 2)] = f64::NAN;
        assert!(Factor6::new(&nan).is_none());
    }
}
