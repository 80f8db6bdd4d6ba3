//! The [`Dynamics`] trait: what controllers and simulators need from a model.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use crate::{Configuration, ModelError};

/// Sizes of a floating-base model with `n_a` joint DoFs and `n_p` rotors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Joint DoFs under the floating base (all actuated).
    pub n_a: usize,
    /// Number of rotors.
    pub n_p: usize,
}

impl Dims {
    /// Velocity dimension `nv = 6 + n_a`.
    pub fn nv(&self) -> usize {
        6 + self.n_a
    }

    /// Input dimension `n_u = n_p + n_a`: rotor thrusts, then joint efforts (eq. 6).
    pub fn n_u(&self) -> usize {
        self.n_p + self.n_a
    }
}

/// Bounds of eq. (8) and joint position limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Lower input bound `u_l`: rotor thrusts (N) then joint efforts (N m or N), length `n_u`.
    pub input_lower: DVector<f64>,
    /// Upper input bound `u_u`, length `n_u`.
    pub input_upper: DVector<f64>,
    /// Lower joint position limits, length `n_a`.
    pub joint_lower: DVector<f64>,
    /// Upper joint position limits, length `n_a`.
    pub joint_upper: DVector<f64>,
    /// Joint speed limits (URDF `velocity`, rad/s or m/s), length `n_a`;
    /// infinite when the URDF gives none.
    pub joint_velocity: DVector<f64>,
}

/// The dynamics terms at one state: eq. (1)-(7).
///
/// Twists and wrenches are ordered (linear, angular) and expressed in the
/// world frame; generalized quantities follow the velocity convention of
/// [`crate::State`], so the base-force rows of generalized forces are world-frame
/// forces and the base-torque rows are body-frame torques.
#[derive(Debug, Clone, PartialEq)]
pub struct Terms {
    /// Inertia matrix `M(q)`, `nv x nv`, symmetric positive definite.
    pub mass: DMatrix<f64>,
    /// Coriolis and centrifugal vector `c(q, nu)`, length `nv`.
    pub coriolis: DVector<f64>,
    /// Gravity vector `g(q)`, length `nv`.
    pub gravity: DVector<f64>,
    /// Geometric Jacobian of the end effector `J(q)`, `6 x nv`: rows are the
    /// linear velocity of the EE origin and the EE angular velocity, both in the world frame.
    pub jacobian: DMatrix<f64>,
    /// Classical bias acceleration `Jdot(q, nu) nu` of the EE (eq. 2), world frame.
    pub jdot_nu: Vector6<f64>,
    /// Input map `G(q)` of eq. (6)-(7), `nv x n_u`.
    pub input_map: DMatrix<f64>,
    /// End-effector position in the world frame.
    pub ee_position: Vector3<f64>,
    /// End-effector orientation, EE to world.
    pub ee_rotation: Matrix3<f64>,
    /// End-effector twist `J(q) nu`, world frame.
    pub ee_twist: Vector6<f64>,
}

impl Terms {
    /// Zeroed terms sized for `dims`; allocate once, reuse at every step.
    pub fn new(dims: Dims) -> Self {
        let nv = dims.nv();
        Self {
            mass: DMatrix::zeros(nv, nv),
            coriolis: DVector::zeros(nv),
            gravity: DVector::zeros(nv),
            jacobian: DMatrix::zeros(6, nv),
            jdot_nu: Vector6::zeros(),
            input_map: DMatrix::zeros(nv, dims.n_u()),
            ee_position: Vector3::zeros(),
            ee_rotation: Matrix3::identity(),
            ee_twist: Vector6::zeros(),
        }
    }
}

/// Outcome of [`Dynamics::solve_input_map`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputSolve {
    /// The output holds the unique `u` with `G(q) u = tau`.
    Solved,
    /// `G(q)` is not square or is singular: no unique input gives `tau`.
    Singular,
    /// The model does not provide this solve; factor [`Terms::input_map`] instead.
    Unavailable,
}

/// A dynamics model of a floating-base aerial manipulator.
///
/// Implementations must not allocate in [`Dynamics::terms`] or
/// [`Dynamics::forward_dynamics`] once constructed.
pub trait Dynamics {
    /// Sizes of the model.
    fn dims(&self) -> Dims;

    /// Input bounds and joint limits.
    fn limits(&self) -> &Limits;

    /// Computes every term of [`Terms`] at `(q, nu)`.
    fn terms(
        &mut self,
        q: &Configuration,
        nu: &DVector<f64>,
        out: &mut Terms,
    ) -> Result<(), ModelError>;

    /// Forward dynamics: the acceleration `qdd` solving `M qdd + c + g = tau`
    /// for a generalized force `tau` (length `nv`).
    fn forward_dynamics(
        &mut self,
        q: &Configuration,
        nu: &DVector<f64>,
        tau: &DVector<f64>,
        qdd: &mut DVector<f64>,
    ) -> Result<(), ModelError>;

    /// Solves `G(q) u = tau` for the inputs `u` (length `n_u`) that produce
    /// the generalized force `tau` (length `nv`); with
    /// `tau = M a + c + g - w_ext` this is the feedback-linearizing input of
    /// eq. (10). Models that know the structure of `G` override it (it must
    /// not allocate); the default returns [`InputSolve::Unavailable`].
    fn solve_input_map(
        &mut self,
        _q: &Configuration,
        _tau: &DVector<f64>,
        _u: &mut DVector<f64>,
    ) -> Result<InputSolve, ModelError> {
        Ok(InputSolve::Unavailable)
    }
}
