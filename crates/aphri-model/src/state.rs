//! Configuration and state of a floating-base system, and the manifold maps
//! `integrate` and `difference` on `R^3 x SO(3) x R^n_a`.

use nalgebra::{DVector, UnitQuaternion, Vector3};

use crate::{Model, ModelError};

/// Tolerance on `| |quat| - 1 |` accepted by the validation helpers.
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

/// Configuration `q = (p_b, R_b, q_A)` of eq. (1)-(3).
///
/// `p_b` is the position of the base origin (its centre of mass) in the world
/// frame, `quat_b` the base attitude `R_b` (body to world), `q_a` the joint
/// positions of the arm (or of any tree under the base) in model order.
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    /// Base position in the world frame, m.
    pub p_b: Vector3<f64>,
    /// Base attitude, body to world.
    pub quat_b: UnitQuaternion<f64>,
    /// Joint positions, rad or m, in model order.
    pub q_a: DVector<f64>,
}

/// Configuration and velocity `nu = (v_b, omega_b, dq_A)`.
///
/// `v_b` is the base velocity in the world frame, `omega_b` the base angular
/// velocity in the body frame, `dq_A` the joint rates (the convention of the
/// paper and of MuJoCo's free joint).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Configuration.
    pub q: Configuration,
    /// Velocity, length `nv = 6 + n_a`.
    pub nu: DVector<f64>,
}

/// Checks that `v` has length `expected` and only finite entries.
pub fn check_vector(
    v: &DVector<f64>,
    expected: usize,
    what: &'static str,
) -> Result<(), ModelError> {
    if v.len() != expected {
        return Err(ModelError::Dimension {
            what,
            expected,
            got: v.len(),
        });
    }
    if v.as_slice().iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NotFinite { what });
    }
    Ok(())
}

impl Configuration {
    /// The neutral configuration: base at the origin, level, joints at zero.
    pub fn neutral(model: &Model) -> Self {
        Self {
            p_b: Vector3::zeros(),
            quat_b: UnitQuaternion::identity(),
            q_a: DVector::zeros(model.n_a()),
        }
    }

    /// Base at the origin, level, joints at the model's home configuration.
    pub fn home(model: &Model) -> Self {
        Self {
            p_b: Vector3::zeros(),
            quat_b: UnitQuaternion::identity(),
            q_a: model.home().clone(),
        }
    }

    /// Checks length of `q_a`, finiteness and the unit norm of the quaternion.
    pub fn validate(&self, n_a: usize) -> Result<(), ModelError> {
        if self.p_b.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::NotFinite { what: "p_b" });
        }
        let q = self.quat_b.as_ref();
        if q.coords.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::NotFinite { what: "quat_b" });
        }
        let norm = q.norm();
        if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
            return Err(ModelError::NotUnitQuaternion {
                what: "quat_b",
                norm,
            });
        }
        check_vector(&self.q_a, n_a, "q_a")
    }

    /// `integrate(q, nu, dt)`: `p_b += v_b dt`, `R_b <- R_b exp(omega_b dt)`
    /// (exact exponential map, `omega_b` in the body frame), `q_A += dq_A dt`.
    pub fn integrate(&self, nu: &DVector<f64>, dt: f64) -> Result<Self, ModelError> {
        let mut q = self.clone();
        q.integrate_in_place(nu, dt)?;
        Ok(q)
    }

    /// In-place, allocation-free [`Configuration::integrate`].
    pub fn integrate_in_place(&mut self, nu: &DVector<f64>, dt: f64) -> Result<(), ModelError> {
        check_vector(nu, 6 + self.q_a.len(), "nu")?;
        if !dt.is_finite() {
            return Err(ModelError::NotFinite { what: "dt" });
        }
        self.p_b += nu.fixed_rows::<3>(0) * dt;
        let w: Vector3<f64> = nu.fixed_rows::<3>(3) * dt;
        let q = self.quat_b * UnitQuaternion::from_scaled_axis(w);
        // Renormalise against round-off drift over many steps.
        self.quat_b = UnitQuaternion::new_normalize(q.into_inner());
        for (k, qa) in self.q_a.iter_mut().enumerate() {
            *qa += nu[6 + k] * dt;
        }
        Ok(())
    }

    /// The tangent vector `d` with `integrate(self, d, 1) = other`:
    /// `(p2 - p1, log(R1^T R2), q2 - q1)`, the rotation part in the body frame of `self`.
    pub fn difference(&self, other: &Configuration) -> Result<DVector<f64>, ModelError> {
        if self.q_a.len() != other.q_a.len() {
            return Err(ModelError::Dimension {
                what: "q_a",
                expected: self.q_a.len(),
                got: other.q_a.len(),
            });
        }
        let mut d = DVector::zeros(6 + self.q_a.len());
        let dp = other.p_b - self.p_b;
        let dr = (self.quat_b.inverse() * other.quat_b).scaled_axis();
        d.fixed_rows_mut::<3>(0).copy_from(&dp);
        d.fixed_rows_mut::<3>(3).copy_from(&dr);
        for k in 0..self.q_a.len() {
            d[6 + k] = other.q_a[k] - self.q_a[k];
        }
        Ok(d)
    }
}

impl State {
    /// Checks the configuration and that `nu` has length `6 + n_a` and is finite.
    pub fn validate(&self, n_a: usize) -> Result<(), ModelError> {
        self.q.validate(n_a)?;
        check_vector(&self.nu, 6 + n_a, "nu")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrate_then_difference_round_trips() {
        let q = Configuration {
            p_b: Vector3::new(0.1, 0.2, 0.3),
            quat_b: UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0),
            q_a: DVector::from_vec(vec![0.1, -0.4]),
        };
        let nu = DVector::from_vec(vec![1.0, -2.0, 0.5, 0.3, -0.7, 1.1, 0.2, -0.3]);
        let q2 = q.integrate(&nu, 0.5).unwrap();
        let d = q.difference(&q2).unwrap();
        assert!((d - &nu * 0.5).norm() < 1e-12);
        // Body-frame angular velocity: R2 = R1 exp(w dt).
        let expected = q.quat_b * UnitQuaternion::from_scaled_axis(Vector3::new(0.15, -0.35, 0.55));
        assert!(q2.quat_b.angle_to(&expected) < 1e-12);
    }

    #[test]
    fn validation_rejects_bad_input() {
        let mut q = Configuration {
            p_b: Vector3::zeros(),
            quat_b: UnitQuaternion::identity(),
            q_a: DVector::zeros(3),
        };
        assert!(q.validate(3).is_ok());
        assert!(matches!(q.validate(2), Err(ModelError::Dimension { .. })));
        q.p_b.x = f64::NAN;
        assert_eq!(q.validate(3), Err(ModelError::NotFinite { what: "p_b" }));
        q.p_b.x = 0.0;
        q.quat_b = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(2.0, 0.0, 0.0, 0.0));
        assert!(matches!(
            q.validate(3),
            Err(ModelError::NotUnitQuaternion { .. })
        ));
        let nu = DVector::from_element(8, 0.0);
        assert!(matches!(
            Configuration::integrate(&q, &nu, 0.1),
            Err(ModelError::Dimension { .. })
        ));
    }
}
