//! A rigid transform as a rotation matrix and a translation.

use crate::error::{Error, Result};
use nalgebra::{Matrix3, Matrix4, Vector3};

/// A rigid transform `x -> r x + p` (the pose of a child frame in a parent frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Rotation (orthonormal, det +1).
    pub r: Matrix3<f64>,
    /// Translation, m.
    pub p: Vector3<f64>,
}

impl Frame {
    /// The identity transform.
    pub fn identity() -> Self {
        Frame {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }

    /// The pose at `xyz` (m) with roll, pitch, yaw `rpy` (rad, URDF's convention, see
    /// [`rpy_to_matrix`]).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Frame {
            r: rpy_to_matrix(rpy[0], rpy[1], rpy[2]),
            p: Vector3::from(xyz),
        }
    }

    /// Whether this is exactly the identity (what the frames of most models are: the
    /// algorithms then skip the product).
    #[inline]
    pub fn is_identity(&self) -> bool {
        self.r == Matrix3::identity() && self.p == Vector3::zeros()
    }

    /// `self * other`: the pose of `other`'s child in `self`'s parent.
    #[inline]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }

    /// The inverse transform.
    #[inline]
    pub fn inverse(&self) -> Frame {
        let rt = self.r.transpose();
        Frame {
            r: rt,
            p: -(rt * self.p),
        }
    }

    /// Applies the transform to a point: `r x + p`.
    #[inline]
    pub fn apply(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.r * x + self.p
    }

    /// The 4x4 homogeneous matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.r);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.p);
        m
    }

    /// Reads a 4x4 homogeneous matrix, checking that it is a rigid transform.
    ///
    /// # Errors
    /// [`Error::Input`] for non-finite entries, a last row other than `[0, 0, 0, 1]`, or a
    /// rotation part that is not orthonormal with determinant +1 (tolerance 1e-6).
    pub fn from_matrix(m: &Matrix4<f64>) -> Result<Frame> {
        if m.iter().any(|v| !v.is_finite()) {
            return Err(Error::Input("pose must be finite".into()));
        }
        let last = m.row(3);
        if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-9 {
            return Err(Error::Input(format!(
                "pose's last row must be [0, 0, 0, 1], got [{}, {}, {}, {}]",
                last[0], last[1], last[2], last[3]
            )));
        }
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
        let err = (r.transpose() * r - Matrix3::identity()).amax();
        if err > 1e-6 || r.determinant() < 0.0 {
            return Err(Error::Input(format!(
                "pose's rotation must be orthonormal with det +1 (|R^T R - I| = {err:.2e}, det = {:.6})",
                r.determinant()
            )));
        }
        Ok(Frame {
            r,
            p: m.fixed_view::<3, 1>(0, 3).into(),
        })
    }
}

/// Rotation from roll, pitch, yaw (rad): `Rz(yaw) Ry(pitch) Rx(roll)` (URDF's convention).
pub fn rpy_to_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Roll, pitch, yaw (rad) of a rotation, inverse of [`rpy_to_matrix`]; pitch in [-pi/2, pi/2].
/// At pitch = +-pi/2 roll is set to 0 and yaw carries the rotation.
pub fn matrix_to_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let sp = (-r[(2, 0)]).clamp(-1.0, 1.0);
    let cp = (r[(0, 0)].powi(2) + r[(1, 0)].powi(2)).sqrt();
    if cp < 1e-12 {
        // gimbal lock: Rz(yaw) Ry(+-pi/2); roll folded into yaw
        let yaw = (-r[(0, 1)]).atan2(r[(1, 1)]);
        return [0.0, sp.atan2(cp), yaw];
    }
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    [roll, sp.atan2(cp), yaw]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trip() {
        for &(r, p, y) in &[
            (0.1, 0.2, 0.3),
            (-2.0, 1.2, 3.0),
            (0.0, std::f64::consts::FRAC_PI_2, 0.4),
        ] {
            let m = rpy_to_matrix(r, p, y);
            let [r2, p2, y2] = matrix_to_rpy(&m);
            assert!((rpy_to_matrix(r2, p2, y2) - m).amax() < 1e-12);
        }
    }

    #[test]
    fn from_matrix_rejects_non_rigid() {
        let mut m = Matrix4::identity();
        m[(0, 0)] = 2.0;
        assert!(Frame::from_matrix(&m).is_err());
        m[(0, 0)] = f64::NAN;
        assert!(Frame::from_matrix(&m).is_err());
        assert!(Frame::from_matrix(&Matrix4::identity()).is_ok());
    }
}
