//! The plant: rigid-body forward dynamics by the articulated-body algorithm
//! with the plant's own actuators, joint stops and human wrench.
//!
//! The plant never uses the controller's route to the dynamics (CRBA for
//! `M`, RNEA for `c + g`, the input map `G` and the EE Jacobian): it forms
//! the rotor forces from each rotor's axis and position, applies the human
//! wrench as an external force on the EE's body, and solves for the
//! acceleration by ABA, an O(n) algorithm that never forms `M`. The two
//! routes agreeing is a test of both.

use std::sync::Arc;

use aphri_model::{Data, FrameWrench, Model, State, aba_with_wrench, frame_velocity};
use nalgebra::{DVector, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::human::EeState;
use crate::joint_stops::{ArmSettings, stop_torque};
use crate::mismatch::MismatchSettings;
use crate::rotors::{RotorSettings, Rotors};

/// `[plant]`: the actuator model and the plant's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSettings {
    /// Rotor lag and speed limits.
    pub rotors: RotorSettings,
    /// Joint torque limits and joint stops.
    pub arm: ArmSettings,
    /// How the plant's parameters differ from the controller's model.
    pub mismatch: MismatchSettings,
    /// Measurement noise (what the controller is told).
    pub noise: crate::noise::NoiseSettings,
}

impl PlantSettings {
    /// Checks every section; keys are relative to `[plant]`.
    pub fn validate(&self) -> Result<(), SimError> {
        self.arm
            .validate()
            .map_err(|e| e.in_file("<scenario>", "arm"))?;
        self.mismatch
            .validate()
            .map_err(|e| e.in_file("<scenario>", "mismatch"))?;
        self.noise
            .validate()
            .map_err(|e| e.in_file("<scenario>", "noise"))
    }
}

/// The plant's state: the rigid-body state and the rotor speeds (states of
/// the plant when the lag is on; the commanded speeds otherwise).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantState {
    /// Configuration and velocity.
    pub rigid: State,
    /// Rotor speeds, rev/s.
    pub rotor_speed: DVector<f64>,
}

/// The plant of one run.
#[derive(Debug, Clone)]
pub struct Plant {
    model: Arc<Model>,
    data: Data,
    rotors: Rotors,
    arm: ArmSettings,
    /// Arm torques after the torque limits (held between control steps).
    arm_torque: DVector<f64>,
    /// Human wrench (force, torque) at the EE, world frame (held over a physics step).
    human: Vector6<f64>,
    /// Generalized force of the rotors and arm (workspace).
    tau: DVector<f64>,
    /// Actual thrusts (workspace).
    thrust: Vec<f64>,
}

impl Plant {
    /// The plant for the nominal `model` with `settings` (the mismatch is
    /// applied to a copy; the nominal model is not changed).
    pub fn new(nominal: &Model, settings: &PlantSettings) -> Result<Self, SimError> {
        settings.validate()?;
        let model = if settings.mismatch.is_nominal() {
            nominal.clone()
        } else {
            settings
                .mismatch
                .apply(nominal)
                .map_err(|e| e.in_file("<scenario>", "plant.mismatch"))?
        };
        let n_p = model.n_p();
        let rotors = Rotors::new(
            settings.rotors.clone(),
            *model.rotor_params(),
            n_p,
            settings.mismatch.thrust_coefficient_scale,
        )?;
        Ok(Self {
            data: Data::new(&model),
            rotors,
            arm: settings.arm.clone(),
            arm_torque: DVector::zeros(model.n_a()),
            human: Vector6::zeros(),
            tau: DVector::zeros(model.nv()),
            thrust: vec![0.0; n_p],
            model: Arc::new(model),
        })
    }

    /// The plant's own model (the perturbed one under mismatch).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The rotor model.
    pub fn rotors(&self) -> &Rotors {
        &self.rotors
    }

    /// Takes the controller's input `u = (thrusts, joint torques)`, held
    /// until the next call: the rotors' commanded speeds, and the joint
    /// torques clipped to the effort limits when those are on.
    pub fn command(&mut self, u: &DVector<f64>) {
        let n_p = self.rotors.count();
        self.rotors.command(&u.as_slice()[..n_p]);
        let limits = self.model.limits();
        for k in 0..self.arm_torque.len() {
            let t = u[n_p + k];
            self.arm_torque[k] = if self.arm.torque_limits {
                t.clamp(limits.input_lower[n_p + k], limits.input_upper[n_p + k])
            } else {
                t
            };
        }
    }

    /// Sets the human wrench `(force, torque)` at the EE, world frame.
    pub fn set_human_wrench(&mut self, w: &Vector6<f64>) {
        self.human = *w;
    }

    /// The rotor speeds the held command asks for (the initial speeds of
    /// a run with lag, and the speeds of a run without).
    pub fn commanded_speed(&self) -> &[f64] {
        self.rotors.commanded_speed()
    }

    /// The applied inputs at `x`: actual thrusts, then the joint torques
    /// after the limits (stop torques not included).
    pub fn applied(&mut self, x: &PlantState, out: &mut DVector<f64>) {
        let n_p = self.rotors.count();
        self.rotors
            .thrust(x.rotor_speed.as_slice(), &mut out.as_mut_slice()[..n_p]);
        for k in 0..self.arm_torque.len() {
            out[n_p + k] = self.arm_torque[k];
        }
    }

    /// The time derivative at `x`: `acc = d nu / dt` by ABA, and the rotor
    /// speed rates (zero without lag). Allocation-free.
    pub fn derivative(
        &mut self,
        x: &PlantState,
        acc: &mut DVector<f64>,
        rotor_rate: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        let model = &*self.model;
        let q = &x.rigid.q;
        let nu = &x.rigid.nu;
        self.rotors
            .thrust(x.rotor_speed.as_slice(), &mut self.thrust);
        if self.rotors.has_lag() {
            self.rotors
                .speed_rate(x.rotor_speed.as_slice(), rotor_rate.as_mut_slice());
        } else {
            rotor_rate.fill(0.0);
        }
        // Rotor wrench on the base, base frame, about its origin; the
        // generalized base force is (R_b f, torque) for nu's convention.
        let c_d = self.rotors.drag_to_thrust();
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for (rotor, &f) in model.rotors().iter().zip(&self.thrust) {
            let thrust = rotor.axis * f;
            force += thrust;
            torque += rotor.position.cross(&thrust) - thrust * (rotor.spin.sign() * c_d);
        }
        let force_w = q.quat_b * force;
        for r in 0..3 {
            self.tau[r] = force_w[r];
            self.tau[3 + r] = torque[r];
        }
        let limits = model.limits();
        for k in 0..self.arm_torque.len() {
            let stop = if self.arm.joint_stops {
                stop_torque(
                    &self.arm,
                    limits.joint_lower[k],
                    limits.joint_upper[k],
                    q.q_a[k],
                    nu[6 + k],
                )
            } else {
                0.0
            };
            self.tau[6 + k] = self.arm_torque[k] + stop;
        }
        let h = &self.human;
        let wrench = FrameWrench {
            frame: model.ee_frame(),
            force: Vector3::new(h[0], h[1], h[2]),
            torque: Vector3::new(h[3], h[4], h[5]),
        };
        aba_with_wrench(model, &mut self.data, q, nu, &self.tau, &wrench, acc)?;
        Ok(())
    }

    /// The EE's pose and twist at `(q, nu)`, world frame.
    pub fn ee_state(&mut self, x: &State) -> Result<EeState, SimError> {
        let model = &*self.model;
        let (pose, twist) = frame_velocity(model, &mut self.data, &x.q, &x.nu, model.ee_frame())?;
        Ok(EeState {
            position: pose.trans,
            rotation: pose.rot,
            linear_velocity: twist.lin,
            angular_velocity: twist.ang,
        })
    }
}
