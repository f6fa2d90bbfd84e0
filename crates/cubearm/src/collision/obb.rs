//! An oriented box in the world (or any one) frame.

use super::CollisionError;
use crate::kinematics::Frame;
use crate::model;
use nalgebra::{Matrix3, Vector3};

/// An oriented bounding box: a centre, three orthonormal axes and half edge lengths.
///
/// Unlike [`crate::model::Obb`] (fixed in a link frame, full edge lengths, as written in the
/// robot file) this is the box the tests work on, usually in the base ("world") frame.
///
/// # Example
/// ```
/// use cubearm::collision::Obb;
/// use nalgebra::Vector3;
/// let b = Obb::axis_aligned(Vector3::new(0.0, 0.0, 0.5), Vector3::new(0.1, 0.2, 0.3));
/// assert!(b.contains_point(&Vector3::new(0.09, -0.19, 0.79), 0.0));
/// assert!((b.bounding_radius() - (0.14f64).sqrt()).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obb {
    /// Centre, m.
    pub center: Vector3<f64>,
    /// Rotation whose columns are the box axes (orthonormal, det +1).
    pub rotation: Matrix3<f64>,
    /// Half edge lengths along the three axes, m (>= 0).
    pub half_extents: Vector3<f64>,
}

impl Obb {
    /// A box from its parts, unchecked (see [`Obb::validate`]).
    ///
    /// # Arguments
    /// * `center` - centre, m.
    /// * `rotation` - columns are the box axes.
    /// * `half_extents` - half edge lengths, m.
    pub fn new(center: Vector3<f64>, rotation: Matrix3<f64>, half_extents: Vector3<f64>) -> Self {
        Obb {
            center,
            rotation,
            half_extents,
        }
    }

    /// An axis-aligned box (identity rotation).
    ///
    /// # Arguments
    /// * `center` - centre, m.
    /// * `half_extents` - half edge lengths, m.
    pub fn axis_aligned(center: Vector3<f64>, half_extents: Vector3<f64>) -> Self {
        Obb::new(center, Matrix3::identity(), half_extents)
    }

    /// The box of a robot file, in the frame it is attached to (full sizes halved).
    ///
    /// # Arguments
    /// * `b` - a box of [`crate::model::Model::base_boxes`] or [`crate::model::Joint::boxes`].
    pub fn from_model(b: &model::Obb) -> Self {
        Obb::new(b.center, b.rotation, 0.5 * b.size)
    }

    /// This box, given in a child frame, expressed in the parent frame.
    ///
    /// # Arguments
    /// * `frame` - the pose of the box's frame in the parent, e.g. a link pose from
    ///   [`crate::kinematics::link_poses`].
    ///
    /// # Returns
    /// The same box in the parent frame: centre `frame.r * center + frame.p`, axes
    /// `frame.r * rotation`, same half extents.
    ///
    /// # Example
    /// ```
    /// use cubearm::{collision::Obb, Frame};
    /// use nalgebra::Vector3;
    /// let mut f = Frame::identity();
    /// f.p = Vector3::new(1.0, 0.0, 0.0);
    /// let b = Obb::axis_aligned(Vector3::new(0.0, 2.0, 0.0), Vector3::repeat(0.1)).transformed(&f);
    /// assert_eq!(b.center, Vector3::new(1.0, 2.0, 0.0));
    /// ```
    #[inline]
    pub fn transformed(&self, frame: &Frame) -> Obb {
        Obb {
            center: frame.r * self.center + frame.p,
            rotation: frame.r * self.rotation,
            half_extents: self.half_extents,
        }
    }

    /// The same box with every half extent increased by `by`, m.
    pub fn grown(&self, by: f64) -> Obb {
        Obb {
            half_extents: self.half_extents.add_scalar(by),
            ..*self
        }
    }

    /// Radius of the sphere about the centre that holds the box (half its diagonal), m.
    pub fn bounding_radius(&self) -> f64 {
        self.half_extents.norm()
    }

    /// The eight corners, m.
    pub fn vertices(&self) -> [Vector3<f64>; 8] {
        std::array::from_fn(|k| {
            let s = Vector3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            self.center + self.rotation * self.half_extents.component_mul(&s)
        })
    }

    /// Whether a point lies in the box grown by `tol`.
    ///
    /// # Arguments
    /// * `p` - the point, in the box's frame of reference, m.
    /// * `tol` - added to every half extent, m.
    pub fn contains_point(&self, p: &Vector3<f64>, tol: f64) -> bool {
        let local = self.rotation.tr_mul(&(p - self.center));
        (0..3).all(|i| local[i].abs() <= self.half_extents[i] + tol)
    }

    /// Checks that the box is usable: finite numbers, half extents >= 0, rotation orthonormal
    /// with det +1 (tolerance 1e-6).
    ///
    /// # Errors
    /// [`CollisionError::InvalidBox`] with index 0 (callers checking a list put their index).
    pub fn validate(&self) -> Result<(), CollisionError> {
        let bad = |message| Err(CollisionError::InvalidBox { index: 0, message });
        if self.center.iter().any(|v| !v.is_finite())
            || self.rotation.iter().any(|v| !v.is_finite())
            || self.half_extents.iter().any(|v| !v.is_finite())
        {
            return bad("numbers must be finite");
        }
        if self.half_extents.iter().any(|&v| v < 0.0) {
            return bad("half extents must be >= 0");
        }
        let err = (self.rotation.transpose() * self.rotation - Matrix3::identity()).amax();
        if err > 1e-6 || self.rotation.determinant() < 0.0 {
            return bad("rotation must be orthonormal with det +1");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rpy_to_matrix;

    #[test]
    fn vertices_are_inside_and_at_the_radius() {
        let b = Obb::new(
            Vector3::new(0.1, -0.2, 0.3),
            rpy_to_matrix(0.3, -0.4, 1.1),
            Vector3::new(0.05, 0.1, 0.2),
        );
        for v in b.vertices() {
            assert!(b.contains_point(&v, 1e-12));
            assert!(((v - b.center).norm() - b.bounding_radius()).abs() < 1e-12);
        }
        assert!(!b.contains_point(
            &(b.center + b.rotation * Vector3::new(0.0, 0.0, 0.2001)),
            0.0
        ));
    }

    #[test]
    fn transformed_composes_like_frames() {
        let f = Frame {
            r: rpy_to_matrix(0.1, 0.2, 0.3),
            p: Vector3::new(1.0, 2.0, 3.0),
        };
        let g = Frame {
            r: rpy_to_matrix(-0.5, 0.7, 0.2),
            p: Vector3::new(-0.3, 0.1, 0.4),
        };
        let b = Obb::new(
            Vector3::new(0.1, 0.0, 0.2),
            rpy_to_matrix(1.0, 0.0, 0.0),
            Vector3::repeat(0.1),
        );
        let two = b.transformed(&g).transformed(&f);
        let one = b.transformed(&f.compose(&g));
        assert!((two.center - one.center).amax() < 1e-12);
        assert!((two.rotation - one.rotation).amax() < 1e-12);
    }

    #[test]
    fn validate_rejects_bad_boxes() {
        let ok = Obb::axis_aligned(Vector3::zeros(), Vector3::repeat(0.1));
        assert!(ok.validate().is_ok());
        assert!(ok.grown(-0.2).validate().is_err());
        let mut nan = ok;
        nan.center.x = f64::NAN;
        assert!(nan.validate().is_err());
        let mut skew = ok;
        skew.rotation[(0, 1)] = 0.5;
        assert!(skew.validate().is_err());
    }
}
