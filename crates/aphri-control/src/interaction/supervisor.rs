//! Interaction-region supervisor (Section III-B.2, Fig. 2): from the position
//! of the EE with respect to the interaction region, the translational spring
//! (stiffness `K_E` and anchor) of the admittance filter, eq. (17).
//!
//! # Which point is evaluated
//!
//! The supervisor evaluates the point it is given; the controller passes the
//! admittance filter's current reference position and velocity (the
//! reference at the end of the previous step), not the measured EE. The spring
//! acts on the reference, so its stiffness and anchor then depend on the
//! filter's own state only: the supervisor-plus-filter pair behaves the same
//! whatever the tracking error, and in the `boundary` and `blend` modes the
//! spring force is the gradient of a potential (see the book chapter). With
//! good tracking the two points coincide.
//!
//! # Anchor modes
//!
//! - `desired` (eq. 17 as printed): anchor at the desired position, stiffness
//!   `K(d)`. Continuous everywhere.
//! - `boundary`: outside (`d > 0`) the anchor is the nearest boundary point,
//!   which brings the EE back to the edge of the region, within reach of the
//!   human; inside, the anchor is the desired position (eq. 17 with the light
//!   stiffness). The anchor jumps at the boundary, from the desired position
//!   to the boundary point: the spring force jumps by `K(0) (p - p_d)`,
//!   small for a light `k_in`, zero for `k_in = 0`. Released outside, the EE
//!   settles on the edge (approached from outside) and stays there until the
//!   human moves it back in.
//! - `blend`: the eq. (17) spring of stiffness `K(0)` to the desired position
//!   everywhere, plus outside an edge spring of stiffness `K(d) - K(0)`
//!   anchored at the nearest boundary point, summed into one equivalent spring
//!   (stiffness `K(d)`, anchor the stiffness-weighted mean of the two
//!   anchors). The force is continuous everywhere (the anchor too when
//!   `K(0) > 0`); released outside, the EE returns through the edge to the
//!   desired position.
//!
//! # Power report
//!
//! A time-varying stiffness can break passivity: the spring energy
//! `1/2 K |e|^2` changes by `1/2 dK/dt |e|^2` beyond the work of the spring
//! force, `e` the extension of the spring whose stiffness varies. The
//! supervisor reports `dK/dt = dK/dd (n . v)`, `n` the outward normal and `v`
//! the velocity of the evaluated point, and that power.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::config_error::ConfigError;
pub use crate::error::SupervisorError;
use crate::interaction::admittance::Spring;
use crate::interaction::region::{Region, RegionConfig};
use crate::interaction::stiffness::{StiffnessChoice, StiffnessLaw};
use crate::registry::Registry;

/// Where the spring of eq. (17) is anchored; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnchorMode {
    /// The desired position (eq. 17 as printed).
    #[default]
    Desired,
    /// The nearest boundary point outside, the desired position inside.
    Boundary,
    /// The continuous combination of an eq. (17) spring and an edge spring.
    Blend,
}

/// Settings of the supervisor.
///
/// Defaults: a sphere of radius 1 m at the origin, the paper's stiffness law
/// with its defaults, anchor `desired`.
///
/// ```toml
/// [supervisor]
/// anchor = "boundary"           # "desired" | "boundary" | "blend"
///
/// [supervisor.region]
/// kind = "cylinder"
/// center = [0.0, 0.0, 1.5]
/// radius = 0.8
/// height = 1.2
///
/// [supervisor.stiffness]
/// kind = "paper"
/// k_in = 1.0
/// gain = 200.0
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SupervisorSettings {
    /// The interaction region.
    pub region: RegionConfig,
    /// The stiffness law `K(d)`, built-in or registered by name.
    pub stiffness: StiffnessChoice,
    /// The anchor of the spring.
    pub anchor: AnchorMode,
}

impl SupervisorSettings {
    /// Validates with key paths rooted at `supervisor`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_at("supervisor")
    }

    /// Validates with key paths rooted at `path`.
    pub fn validate_at(&self, path: &str) -> Result<(), ConfigError> {
        self.region.validate_at(&format!("{path}.region"))?;
        self.stiffness.validate_at(&format!("{path}.stiffness"))
    }
}

/// What the supervisor gives the admittance filter, with diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorOutput {
    /// The translational spring for the filter: `K(d) I` and the anchor.
    pub spring: Spring,
    /// Signed distance of the evaluated point to the boundary, m.
    pub signed_distance: f64,
    /// Nearest boundary point, m.
    pub nearest: Vector3<f64>,
    /// Outward normal at the nearest point.
    pub normal: Vector3<f64>,
    /// `K(d)`, N/m.
    pub stiffness: f64,
    /// `dK/dd`, N/m^2.
    pub stiffness_slope: f64,
    /// `dK/dt = dK/dd (n . v)`, N/(m s).
    pub stiffness_rate: f64,
    /// Power injected by the stiffness variation, `1/2 dK/dt |e|^2`, W
    /// (positive: energy added to the filter).
    pub injected_power: f64,
}

/// The interaction-region supervisor. Allocation-free after construction.
///
/// ```
/// use aphri_control::interaction::supervisor::{Supervisor, SupervisorSettings};
/// use nalgebra::Vector3;
///
/// let settings: SupervisorSettings = toml::from_str(r#"
///     anchor = "boundary"
///     [region]
///     kind = "sphere"
///     center = [0.0, 0.0, 0.0]
///     radius = 1.0
///     [stiffness]
///     kind = "paper"
///     k_in = 1.0
///     gain = 200.0
/// "#)?;
/// let supervisor = Supervisor::new(&settings)?;
/// let desired = Vector3::zeros();
/// // Half a metre outside, moving outward at 0.1 m/s.
/// let out = supervisor.evaluate(&Vector3::new(1.5, 0.0, 0.0), &Vector3::new(0.1, 0.0, 0.0), &desired)?;
/// assert!((out.stiffness - 51.0).abs() < 1e-12);           // 1 + 200 * 0.5^2
/// assert!((out.spring.anchor - Vector3::x()).norm() < 1e-12); // back to the edge
/// assert!((out.stiffness_rate - 20.0).abs() < 1e-12);      // 2 * 200 * 0.5 * 0.1
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Supervisor {
    region: Box<dyn Region + Send + Sync>,
    law: Box<dyn StiffnessLaw + Send + Sync>,
    anchor: AnchorMode,
}

impl std::fmt::Debug for Supervisor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Supervisor")
            .field("anchor", &self.anchor)
            .finish_non_exhaustive()
    }
}

impl Supervisor {
    /// Builds the supervisor from settings (key paths rooted at `supervisor`).
    pub fn new(settings: &SupervisorSettings) -> Result<Self, ConfigError> {
        Self::new_at(settings, "supervisor")
    }

    /// As [`Supervisor::new`], with key paths rooted at `path`; a named
    /// stiffness law is resolved against the built-ins' registry.
    pub fn new_at(settings: &SupervisorSettings, path: &str) -> Result<Self, ConfigError> {
        Self::with_registry_at(settings, path, &Registry::with_builtins())
    }

    /// Builds the supervisor, resolving a named stiffness law against
    /// `registry` (key paths rooted at `supervisor`).
    pub fn with_registry(
        settings: &SupervisorSettings,
        registry: &Registry,
    ) -> Result<Self, ConfigError> {
        Self::with_registry_at(settings, "supervisor", registry)
    }

    /// As [`Supervisor::with_registry`], with key paths rooted at `path`.
    pub fn with_registry_at(
        settings: &SupervisorSettings,
        path: &str,
        registry: &Registry,
    ) -> Result<Self, ConfigError> {
        let region = settings.region.build_at(&format!("{path}.region"))?;
        let law = registry.resolve_stiffness(&settings.stiffness, &format!("{path}.stiffness"))?;
        Ok(Self::from_parts(region, law, settings.anchor))
    }

    /// A supervisor over any region and stiffness law (a user's own included).
    pub fn from_parts(
        region: Box<dyn Region + Send + Sync>,
        law: Box<dyn StiffnessLaw + Send + Sync>,
        anchor: AnchorMode,
    ) -> Self {
        Self {
            region,
            law,
            anchor,
        }
    }

    /// The region.
    pub fn region(&self) -> &(dyn Region + Send + Sync) {
        self.region.as_ref()
    }

    /// The stiffness law.
    pub fn law(&self) -> &(dyn StiffnessLaw + Send + Sync) {
        self.law.as_ref()
    }

    /// The anchor mode.
    pub fn anchor_mode(&self) -> AnchorMode {
        self.anchor
    }

    /// The spring for the next admittance step.
    ///
    /// `position` and `velocity` are those of the evaluated point (the
    /// filter's current reference, see the module documentation) and
    /// `desired_position` the desired EE position of the step. No heap
    /// allocation.
    pub fn evaluate(
        &self,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
        desired_position: &Vector3<f64>,
    ) -> Result<SupervisorOutput, SupervisorError> {
        let finite = |v: &Vector3<f64>| v.iter().all(|c| c.is_finite());
        if !(finite(position) && finite(velocity) && finite(desired_position)) {
            return Err(SupervisorError::Input);
        }
        let proj = self.region.project(position);
        if !(proj.signed_distance.is_finite() && finite(&proj.nearest) && finite(&proj.normal)) {
            return Err(SupervisorError::Region);
        }
        let d = proj.signed_distance;
        let value = self.law.evaluate(d);
        if !(value.stiffness.is_finite() && value.stiffness >= 0.0 && value.slope.is_finite()) {
            return Err(SupervisorError::Stiffness);
        }
        let k = value.stiffness;
        let rate = value.slope * proj.normal.dot(velocity);
        let to_desired = (position - desired_position).norm_squared();
        let (anchor, extension_sq) = match self.anchor {
            AnchorMode::Desired => (*desired_position, to_desired),
            AnchorMode::Boundary if d > 0.0 => (proj.nearest, d * d),
            AnchorMode::Boundary => (*desired_position, to_desired),
            AnchorMode::Blend if d > 0.0 => {
                let k0 = self.law.evaluate(0.0).stiffness;
                let anchor = if k > 0.0 {
                    (desired_position * k0 + proj.nearest * (k - k0)) / k
                } else {
                    *desired_position
                };
                // Only the edge spring, stretched by d, changes stiffness.
                (anchor, d * d)
            }
            AnchorMode::Blend => (*desired_position, to_desired),
        };
        Ok(SupervisorOutput {
            spring: Spring::isotropic(k, anchor),
            signed_distance: d,
            nearest: proj.nearest,
            normal: proj.normal,
            stiffness: k,
            stiffness_slope: value.slope,
            stiffness_rate: rate,
            injected_power: 0.5 * rate * extension_sq,
        })
    }
}
