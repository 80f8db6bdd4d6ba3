//! [`RigidBodyDynamics`]: the [`Dynamics`] implementation of a loaded [`Model`].

use std::sync::Arc;

use nalgebra::{DVector, LU, Matrix6, U6, Vector6};

use crate::actuation::input_map_with_rotation;
use crate::crba::crba_from_placements;
use crate::data::Data;
use crate::kinematics::{
    body_placements, check_len, check_matrix, check_state, frame_bias_from_passes,
    jacobian_from_placements, velocity_pass,
};
use crate::model::Model;
use crate::rnea::bias_from_passes;
use crate::{Configuration, Dims, Dynamics, InputSolve, Limits, ModelError, Terms};

/// Rigid-body dynamics of a [`Model`] with its own [`Data`] workspace.
#[derive(Debug, Clone)]
pub struct RigidBodyDynamics {
    model: Arc<Model>,
    data: Data,
    /// LU factors of the allocation matrix `G_w` (eq. 4) when it is square
    /// (six rotors) and nonsingular: `G(q)` is then invertible.
    allocation_lu: Option<LU<f64, U6, U6>>,
}

impl RigidBodyDynamics {
    /// Wraps a model (shared) with a fresh workspace.
    pub fn new(model: Arc<Model>) -> Self {
        let data = Data::new(&model);
        let gw = model.allocation();
        let allocation_lu = (gw.shape() == (6, 6))
            .then(|| Matrix6::from_fn(|r, c| gw[(r, c)]).lu())
            .filter(|lu| lu.is_invertible());
        Self {
            model,
            data,
            allocation_lu,
        }
    }

    /// Loads a model from its manifest (see [`Model::from_manifest`]) and wraps it.
    pub fn from_manifest(path: impl AsRef<std::path::Path>) -> Result<Self, ModelError> {
        Ok(Self::new(Arc::new(Model::from_manifest(path)?)))
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The workspace (placements and velocities of the last call).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Fresh [`Terms`] sized for this model.
    pub fn new_terms(&self) -> Terms {
        Terms::new(self.model.dims())
    }
}

impl Dynamics for RigidBodyDynamics {
    fn dims(&self) -> Dims {
        self.model.dims()
    }

    fn limits(&self) -> &Limits {
        self.model.limits()
    }

    /// Everything in one sweep: FK, velocities, CRBA, one RNEA pass for `c`
    /// and `g`, `J` and `Jdot nu` (reusing the RNEA bias accelerations) and `G(q)`.
    fn terms(
        &mut self,
        q: &Configuration,
        nu: &DVector<f64>,
        out: &mut Terms,
    ) -> Result<(), ModelError> {
        let model = &*self.model;
        let data = &mut self.data;
        let dims = model.dims();
        let nv = dims.nv();
        check_state(model, q, Some(nu))?;
        check_matrix(&out.mass, nv, nv, "terms.mass")?;
        check_len(&out.coriolis, nv, "terms.coriolis")?;
        check_len(&out.gravity, nv, "terms.gravity")?;
        check_matrix(&out.jacobian, 6, nv, "terms.jacobian")?;
        check_matrix(&out.input_map, nv, dims.n_u(), "terms.input_map")?;
        body_placements(model, data, q);
        velocity_pass(model, data, nu);
        crba_from_placements(model, data, &mut out.mass);
        bias_from_passes(model, data, &mut out.coriolis, &mut out.gravity);
        // bias_from_passes leaves the qdd = 0, gravity-free accelerations in data.a.
        let ee = model.ee_frame();
        jacobian_from_placements(model, data, ee, &mut out.jacobian);
        let (bias, twist) = frame_bias_from_passes(model, data, ee);
        out.jdot_nu = bias;
        out.ee_twist = twist;
        let frame = &model.frames()[ee];
        let pose = data.world[frame.body].compose(&frame.placement);
        out.ee_position = pose.trans;
        out.ee_rotation = pose.rot;
        input_map_with_rotation(model, &data.rot_b, &mut out.input_map);
        Ok(())
    }

    fn forward_dynamics(
        &mut self,
        q: &Configuration,
        nu: &DVector<f64>,
        tau: &DVector<f64>,
        qdd: &mut DVector<f64>,
    ) -> Result<(), ModelError> {
        crate::aba::aba(&self.model, &mut self.data, q, nu, tau, qdd)
    }

    /// With `G = [[R_b G_w,f, 0], [G_w,t, 0], [0, I]]` (see
    /// [`crate::input_map`]): the joint efforts are the joint rows of `tau`
    /// and the thrusts solve `G_w u_p = (R_b' tau_f, tau_t)` with the factors
    /// of `G_w` computed once.
    fn solve_input_map(
        &mut self,
        q: &Configuration,
        tau: &DVector<f64>,
        u: &mut DVector<f64>,
    ) -> Result<InputSolve, ModelError> {
        let model = &*self.model;
        let dims = model.dims();
        check_state(model, q, None)?;
        check_len(tau, dims.nv(), "solve_input_map: tau")?;
        check_len(u, dims.n_u(), "solve_input_map: u")?;
        let Some(lu) = &self.allocation_lu else {
            return Ok(InputSolve::Singular);
        };
        let rot = q.quat_b.to_rotation_matrix().into_inner();
        let force = rot.transpose() * tau.fixed_rows::<3>(0);
        let rhs = Vector6::new(force[0], force[1], force[2], tau[3], tau[4], tau[5]);
        let Some(thrust) = lu.solve(&rhs) else {
            return Ok(InputSolve::Singular);
        };
        u.as_mut_slice()[..6].copy_from_slice(thrust.as_slice());
        u.as_mut_slice()[6..].copy_from_slice(&tau.as_slice()[6..]);
        Ok(InputSolve::Solved)
    }
}
