//! Mass, centre of mass and inertia of one rigid body.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Mass properties of a rigid body, expressed in the frame it is attached to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in body-frame axes, kg m^2.
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    /// A body with no mass and no inertia.
    pub fn zero() -> Self {
        Inertial {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// Checks physical consistency; returns a message for the first violation.
    ///
    /// The mass must be >= 0, the tensor symmetric and positive definite (positive semi-definite
    /// for a zero tensor), and its principal moments must satisfy the triangle inequality
    /// (I1 + I2 >= I3 for every ordering), which every real body does.
    pub fn check(&self) -> Result<(), String> {
        if self.mass < 0.0 {
            return Err(format!("mass must be >= 0 kg, got {}", self.mass));
        }
        let i = &self.inertia;
        if i.iter().all(|v| *v == 0.0) {
            return Ok(());
        }
        let eig = SymmetricEigen::new(*i).eigenvalues;
        let scale = eig.amax();
        let tol = 1e-12 * scale;
        if eig.min() <= tol {
            return Err(format!(
                "inertia must be positive definite, principal moments are {:.6e}, {:.6e}, {:.6e} kg m^2",
                eig[0], eig[1], eig[2]
            ));
        }
        for k in 0..3 {
            let (a, b, c) = (eig[k], eig[(k + 1) % 3], eig[(k + 2) % 3]);
            if a + b < c - tol {
                return Err(format!(
                    "inertia breaks the triangle inequality: principal moments {a:.6e} + {b:.6e} < {c:.6e} kg m^2"
                ));
            }
        }
        Ok(())
    }

    /// Combines two bodies given in the same frame (parallel axis theorem).
    pub fn combine(&self, other: &Inertial) -> Inertial {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return Inertial {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: self.inertia + other.inertia,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |b: &Inertial| {
            let r = b.com - com;
            b.inertia + b.mass * (Matrix3::identity() * r.dot(&r) - r * r.transpose())
        };
        Inertial {
            mass: m,
            com,
            inertia: shift(self) + shift(other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_inequality_is_checked() {
        let mut b = Inertial {
            mass: 1.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.066, 0.0125, 0.086)),
        };
        assert!(b.check().unwrap_err().contains("triangle"));
        b.inertia[(0, 0)] = 0.074;
        assert!(b.check().is_ok());
        b.mass = -1.0;
        assert!(b.check().unwrap_err().contains("mass"));
    }

    #[test]
    fn combine_matches_parallel_axis() {
        // two unit point masses at x = +-1: I_yy = I_zz = 2, I_xx = 0 about the middle
        let p = |x: f64| Inertial {
            mass: 1.0,
            com: Vector3::new(x, 0.0, 0.0),
            inertia: Matrix3::zeros(),
        };
        let c = p(1.0).combine(&p(-1.0));
        assert_eq!(c.mass, 2.0);
        assert!(c.com.norm() < 1e-15);
        let expect = Matrix3::from_diagonal(&Vector3::new(0.0, 2.0, 2.0));
        assert!((c.inertia - expect).norm() < 1e-15);
    }
}
