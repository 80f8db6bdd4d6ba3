//! Time integration of the plant on the configuration manifold
//! `R^3 x SO(3) x R^n_a` (plus the rotor speeds).
//!
//! The attitude is advanced by the exact exponential map, `R <- R exp(xi)`
//! with `xi` a body-frame rotation vector, as a product of unit quaternions:
//! it stays a rotation without renormalization. [`Rk4`] is the
//! Runge-Kutta-Munthe-Kaas method of order four: the classical RK4 tableau
//! applied in the tangent coordinates `xi` of the step's start, where
//! `dxi/dt = Jr(xi)^-1 omega` (the inverse right Jacobian of SO(3)), so the
//! order is four on the manifold too. [`SemiImplicitEuler`] is the
//! first-order symplectic Euler method, for comparisons.

use nalgebra::{DVector, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::plant::{Plant, PlantState};

/// A one-step method for the plant.
pub trait Integrator {
    /// Advances `x` by `h` seconds with the plant's held inputs. Allocation-free.
    fn step(&mut self, plant: &mut Plant, x: &mut PlantState, h: f64) -> Result<(), SimError>;
}

/// The integrators a scenario can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// [`Rk4`] (default).
    #[default]
    Rk4,
    /// [`SemiImplicitEuler`].
    SemiImplicitEuler,
}

/// A built-in integrator chosen at run time (one per run: the size
/// difference between the variants does not matter).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum IntegratorChoice {
    /// Runge-Kutta-Munthe-Kaas, order 4.
    Rk4(Rk4),
    /// Semi-implicit Euler, order 1.
    SemiImplicitEuler(SemiImplicitEuler),
}

impl IntegratorChoice {
    /// The integrator `kind` sized for a plant state like `x`.
    pub fn new(kind: IntegratorKind, x: &PlantState) -> Self {
        match kind {
            IntegratorKind::Rk4 => Self::Rk4(Rk4::new(x)),
            IntegratorKind::SemiImplicitEuler => Self::SemiImplicitEuler(SemiImplicitEuler::new(x)),
        }
    }
}

impl Integrator for IntegratorChoice {
    fn step(&mut self, plant: &mut Plant, x: &mut PlantState, h: f64) -> Result<(), SimError> {
        match self {
            Self::Rk4(i) => i.step(plant, x, h),
            Self::SemiImplicitEuler(i) => i.step(plant, x, h),
        }
    }
}

/// `Jr(xi)^-1 w`: the rate of the tangent coordinates `xi` of `R = R0 exp(xi)`
/// under the body angular velocity `w`:
/// `w + xi x w / 2 + (1/theta^2 - (1 + cos theta) / (2 theta sin theta)) xi x (xi x w)`.
pub fn inverse_right_jacobian(xi: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let t2 = xi.norm_squared();
    // The coefficient's series below theta = 1e-3: its next term is ~theta^4 / 30240.
    let coef = if t2 < 1e-6 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    let xw = xi.cross(w);
    w + xw * 0.5 + xi.cross(&xw) * coef
}

/// Copies `src` into `dst` without allocating (same sizes).
fn copy_state(dst: &mut PlantState, src: &PlantState) {
    dst.rigid.q.p_b = src.rigid.q.p_b;
    dst.rigid.q.quat_b = src.rigid.q.quat_b;
    dst.rigid.q.q_a.copy_from(&src.rigid.q.q_a);
    dst.rigid.nu.copy_from(&src.rigid.nu);
    dst.rotor_speed.copy_from(&src.rotor_speed);
}

fn angular(nu: &DVector<f64>) -> Vector3<f64> {
    Vector3::new(nu[3], nu[4], nu[5])
}

fn linear(nu: &DVector<f64>) -> Vector3<f64> {
    Vector3::new(nu[0], nu[1], nu[2])
}

/// Stage derivatives of [`Rk4`].
#[derive(Debug, Clone)]
struct Stage {
    /// Velocity `nu` at the stage point.
    nu: DVector<f64>,
    /// `d nu / dt`.
    acc: DVector<f64>,
    /// Rotor speed rate.
    rotor: DVector<f64>,
    /// `d xi / dt`.
    dxi: Vector3<f64>,
}

/// Runge-Kutta-Munthe-Kaas of order 4 (the classical tableau).
#[derive(Debug, Clone)]
pub struct Rk4 {
    x0: PlantState,
    stages: [Stage; 4],
}

impl Rk4 {
    /// Buffers sized for states like `x`.
    pub fn new(x: &PlantState) -> Self {
        let nv = x.rigid.nu.len();
        let stage = Stage {
            nu: DVector::zeros(nv),
            acc: DVector::zeros(nv),
            rotor: DVector::zeros(x.rotor_speed.len()),
            dxi: Vector3::zeros(),
        };
        Self {
            x0: x.clone(),
            stages: [stage.clone(), stage.clone(), stage.clone(), stage],
        }
    }

    /// Sets `x` to the stage point `x0 + dt K_prev` with rotation `R0 exp(xi)`.
    fn stage_point(x0: &PlantState, prev: &Stage, dt: f64, xi: &Vector3<f64>, x: &mut PlantState) {
        let c = dt;
        x.rigid.q.p_b = x0.rigid.q.p_b + linear(&prev.nu) * c;
        x.rigid.q.quat_b = x0.rigid.q.quat_b * UnitQuaternion::from_scaled_axis(*xi);
        let n_a = x.rigid.q.q_a.len();
        for k in 0..n_a {
            x.rigid.q.q_a[k] = x0.rigid.q.q_a[k] + c * prev.nu[6 + k];
        }
        for k in 0..x.rigid.nu.len() {
            x.rigid.nu[k] = x0.rigid.nu[k] + c * prev.acc[k];
        }
        for k in 0..x.rotor_speed.len() {
            x.rotor_speed[k] = x0.rotor_speed[k] + c * prev.rotor[k];
        }
    }
}

impl Integrator for Rk4 {
    fn step(&mut self, plant: &mut Plant, x: &mut PlantState, h: f64) -> Result<(), SimError> {
        copy_state(&mut self.x0, x);
        let x0 = &self.x0;
        let [s1, s2, s3, s4] = &mut self.stages;
        // Stage 1 at x0 (xi = 0).
        plant.derivative(x0, &mut s1.acc, &mut s1.rotor)?;
        s1.nu.copy_from(&x0.rigid.nu);
        s1.dxi = angular(&s1.nu);
        // Stages 2-4: xi_j = c_j h dxi_{j-1}.
        let xi2 = s1.dxi * (h * 0.5);
        Self::stage_point(x0, s1, h * 0.5, &xi2, x);
        plant.derivative(x, &mut s2.acc, &mut s2.rotor)?;
        s2.nu.copy_from(&x.rigid.nu);
        s2.dxi = inverse_right_jacobian(&xi2, &angular(&s2.nu));
        let xi3 = s2.dxi * (h * 0.5);
        Self::stage_point(x0, s2, h * 0.5, &xi3, x);
        plant.derivative(x, &mut s3.acc, &mut s3.rotor)?;
        s3.nu.copy_from(&x.rigid.nu);
        s3.dxi = inverse_right_jacobian(&xi3, &angular(&s3.nu));
        let xi4 = s3.dxi * h;
        Self::stage_point(x0, s3, h, &xi4, x);
        plant.derivative(x, &mut s4.acc, &mut s4.rotor)?;
        s4.nu.copy_from(&x.rigid.nu);
        s4.dxi = inverse_right_jacobian(&xi4, &angular(&s4.nu));
        // Combination with weights (1, 2, 2, 1) / 6.
        let w = h / 6.0;
        let xi = (s1.dxi + (s2.dxi + s3.dxi) * 2.0 + s4.dxi) * w;
        let dp = (linear(&s1.nu) + (linear(&s2.nu) + linear(&s3.nu)) * 2.0 + linear(&s4.nu)) * w;
        x.rigid.q.p_b = x0.rigid.q.p_b + dp;
        x.rigid.q.quat_b = x0.rigid.q.quat_b * UnitQuaternion::from_scaled_axis(xi);
        let combine = |a: f64, b: f64, c: f64, d: f64| (a + 2.0 * (b + c) + d) * w;
        for k in 0..x.rigid.q.q_a.len() {
            let j = 6 + k;
            x.rigid.q.q_a[k] = x0.rigid.q.q_a[k] + combine(s1.nu[j], s2.nu[j], s3.nu[j], s4.nu[j]);
        }
        for k in 0..x.rigid.nu.len() {
            x.rigid.nu[k] = x0.rigid.nu[k] + combine(s1.acc[k], s2.acc[k], s3.acc[k], s4.acc[k]);
        }
        for k in 0..x.rotor_speed.len() {
            x.rotor_speed[k] =
                x0.rotor_speed[k] + combine(s1.rotor[k], s2.rotor[k], s3.rotor[k], s4.rotor[k]);
        }
        Ok(())
    }
}

/// Semi-implicit (symplectic) Euler: `nu <- nu + h a(x)`, then
/// `q <- q exp(h nu_new)`.
#[derive(Debug, Clone)]
pub struct SemiImplicitEuler {
    acc: DVector<f64>,
    rotor: DVector<f64>,
}

impl SemiImplicitEuler {
    /// Buffers sized for states like `x`.
    pub fn new(x: &PlantState) -> Self {
        Self {
            acc: DVector::zeros(x.rigid.nu.len()),
            rotor: DVector::zeros(x.rotor_speed.len()),
        }
    }
}

impl Integrator for SemiImplicitEuler {
    fn step(&mut self, plant: &mut Plant, x: &mut PlantState, h: f64) -> Result<(), SimError> {
        plant.derivative(x, &mut self.acc, &mut self.rotor)?;
        x.rigid.nu.axpy(h, &self.acc, 1.0);
        x.rotor_speed.axpy(h, &self.rotor, 1.0);
        let nu = &x.rigid.nu;
        x.rigid.q.p_b += linear(nu) * h;
        x.rigid.q.quat_b *= UnitQuaternion::from_scaled_axis(angular(nu) * h);
        for k in 0..x.rigid.q.q_a.len() {
            x.rigid.q.q_a[k] += h * nu[6 + k];
        }
        Ok(())
    }
}
