//! Model mismatch: the plant's parameters may differ from the controller's.
//!
//! The controller keeps the nominal model; the plant is built from a copy
//! with every body's mass scaled, its rotational inertia about its centre of
//! mass scaled (independently of the mass), its centre of mass shifted, a
//! payload (a point mass) added at the end effector, and the rotors' thrust
//! coefficient scaled (see [`crate::rotors`]).

use aphri_model::Model;
use aphri_model::spatial::Inertia;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{SimError, finite, non_negative, positive};

/// `[plant.mismatch]` (all defaults: the nominal model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MismatchSettings {
    /// Scale of every body's mass. Default 1.
    pub mass_scale: f64,
    /// Scale of every body's rotational inertia about its centre of mass. Default 1.
    pub inertia_scale: f64,
    /// Scale of the rotors' thrust coefficient `c_f`. Default 1.
    pub thrust_coefficient_scale: f64,
    /// Per-link changes, applied after the global scales.
    pub links: Vec<LinkMismatch>,
    /// A point mass rigidly attached at the end effector.
    pub payload: Payload,
}

impl Default for MismatchSettings {
    fn default() -> Self {
        Self {
            mass_scale: 1.0,
            inertia_scale: 1.0,
            thrust_coefficient_scale: 1.0,
            links: Vec::new(),
            payload: Payload::default(),
        }
    }
}

/// `[[plant.mismatch.links]]`: one body's change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkMismatch {
    /// The body's URDF link (a moving body: the base link or an arm link;
    /// links on fixed joints are part of the body they hang from).
    pub name: String,
    /// Mass scale. Default 1.
    #[serde(default = "one")]
    pub mass_scale: f64,
    /// Scale of the rotational inertia about the centre of mass. Default 1.
    #[serde(default = "one")]
    pub inertia_scale: f64,
    /// Shift of the centre of mass in the body frame, m. Default zero.
    #[serde(default)]
    pub com_shift: [f64; 3],
}

fn one() -> f64 {
    1.0
}

/// `[plant.mismatch.payload]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Payload {
    /// Mass, kg. Default 0 (none).
    pub mass: f64,
    /// Position in the EE frame, m. Default the EE origin.
    pub offset: [f64; 3],
}

impl MismatchSettings {
    /// Checks every number.
    pub fn validate(&self) -> Result<(), SimError> {
        positive("mass_scale", self.mass_scale)?;
        positive("inertia_scale", self.inertia_scale)?;
        positive("thrust_coefficient_scale", self.thrust_coefficient_scale)?;
        for (i, l) in self.links.iter().enumerate() {
            let key = |k: &str| format!("links[{i}].{k}");
            positive(&key("mass_scale"), l.mass_scale)?;
            positive(&key("inertia_scale"), l.inertia_scale)?;
            finite(&key("com_shift"), &l.com_shift)?;
        }
        non_negative("payload.mass", self.payload.mass)?;
        finite("payload.offset", &self.payload.offset)
    }

    /// Whether the plant is the nominal model.
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }

    /// The plant's model: a copy of `nominal` with the changes applied.
    pub fn apply(&self, nominal: &Model) -> Result<Model, SimError> {
        self.validate()?;
        let mut model = nominal.clone();
        for b in 0..model.bodies().len() {
            let mut scales = (self.mass_scale, self.inertia_scale, Vector3::zeros());
            for l in self
                .links
                .iter()
                .filter(|l| l.name == model.bodies()[b].link)
            {
                scales.0 *= l.mass_scale;
                scales.1 *= l.inertia_scale;
                scales.2 += Vector3::from(l.com_shift);
            }
            if scales != (1.0, 1.0, Vector3::zeros()) {
                let perturbed = perturb(&model.bodies()[b].inertia, scales.0, scales.1, scales.2);
                model.set_body_inertia(b, perturbed)?;
            }
        }
        for (i, l) in self.links.iter().enumerate() {
            if !model.bodies().iter().any(|b| b.link == l.name) {
                let names: Vec<&str> = model.bodies().iter().map(|b| b.link.as_str()).collect();
                return Err(SimError::invalid(
                    format!("links[{i}].name"),
                    format!(
                        "`{}` is not a moving body of the model (links on fixed joints belong to \
                         the body they hang from); the bodies are: {}",
                        l.name,
                        names.join(", ")
                    ),
                ));
            }
        }
        if self.payload.mass > 0.0 {
            let frame = &model.frames()[model.ee_frame()];
            let body = frame.body;
            let at = frame
                .placement
                .act_point(&Vector3::from(self.payload.offset));
            let point = Inertia::from_com(self.payload.mass, at, Matrix3::zeros());
            let merged = model.bodies()[body].inertia.add(&point);
            model.set_body_inertia(body, merged)?;
        }
        Ok(model)
    }
}

/// `inertia` with its mass scaled by `mass`, its rotational inertia about the
/// centre of mass by `rot`, and its centre of mass moved by `shift`.
fn perturb(inertia: &Inertia, mass: f64, rot: f64, shift: Vector3<f64>) -> Inertia {
    let com = inertia.com();
    let cc = com * com.transpose() - Matrix3::identity() * com.norm_squared();
    let about_com = inertia.rot + cc * inertia.mass;
    Inertia::from_com(inertia.mass * mass, com + shift, about_com * rot)
}
