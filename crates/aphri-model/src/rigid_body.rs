//! [`RigidBodyDynamics`]: the [`Dynamics`] implementation of a loaded [`Model`].

use std::sync::Arc;

use nalgebra::DVector;

use crate::actuation::input_map_with_rotation;
use crate::crba::crba_from_placements;
use crate::data::Data;
use crate::kinematics::{
    body_placements, check_len, check_matrix, check_state, frame_bias_from_passes,
    jacobian_from_placements, velocity_pass,
};
use crate::model::Model;
use crate::rnea::bias_from_passes;
use crate::{Configuration, Dims, Dynamics, Limits, ModelError, Terms};

/// Rigid-body dynamics of a [`Model`] with its own [`Data`] workspace.
#[derive(Debug, Clone)]
pub struct RigidBodyDynamics {
    model: Arc<Model>,
    data: Data,
}

impl RigidBodyDynamics {
    /// Wraps a model (shared) with a fresh workspace.
    pub fn new(model: Arc<Model>) -> Self {
        let data = Data::new(&model);
        Self { model, data }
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
}
