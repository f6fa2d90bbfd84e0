//! Collision shapes as oriented boxes in their link's frame.
//!
//! * box: exact;
//! * cylinder (axis along its z): the box `2r x 2r x length` around it;
//! * sphere: the cube of edge `2r`, in the `<origin>` axes;
//! * capsule: the box `2r x 2r x (length + 2r)`;
//! * mesh: the oriented box of its vertices after `scale` (see [`super::mesh_box`]).
//!
//! The boxes contain the shapes, so a collision check on them is conservative: it never misses
//! a contact of the URDF's shapes, and may report one up to the box's corners away
//! (for a cylinder, `(sqrt 2 - 1) r` off its side).

use super::document::{CollisionEl, Geometry};
use super::mesh_box::oriented_box;
use super::mesh_file::{candidates, vertices};
use crate::kinematics::Frame;
use crate::model::Obb;
use nalgebra::Vector3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What to do with a `<mesh>` whose file is not found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MissingMesh {
    /// Fail, naming the link, the file and every path tried (the default: a link without its
    /// box would be invisible to the collision check).
    #[default]
    Error,
    /// Leave that shape out and add a note saying so.
    Skip,
}

/// Reads meshes once each, however many links use them.
pub(crate) struct MeshReader<'a> {
    pub urdf_dir: Option<&'a Path>,
    pub package_paths: &'a [PathBuf],
    pub missing: MissingMesh,
    cache: HashMap<PathBuf, Vec<Vector3<f64>>>,
}

impl<'a> MeshReader<'a> {
    pub fn new(
        urdf_dir: Option<&'a Path>,
        package_paths: &'a [PathBuf],
        missing: MissingMesh,
    ) -> Self {
        MeshReader {
            urdf_dir,
            package_paths,
            missing,
            cache: HashMap::new(),
        }
    }

    /// The box of one `<collision>` in its link's frame; `Ok(None)` for a skipped missing mesh
    /// (with the reason), `Err(message)` for a failure.
    pub fn collision_box(
        &mut self,
        c: &CollisionEl,
    ) -> Result<(Option<Obb>, Option<String>), String> {
        let local = match &c.geometry {
            Geometry::Box { size } => (Frame::identity(), *size),
            Geometry::Cylinder { radius, length } => (
                Frame::identity(),
                Vector3::new(2.0 * radius, 2.0 * radius, *length),
            ),
            Geometry::Sphere { radius } => (Frame::identity(), Vector3::repeat(2.0 * radius)),
            Geometry::Capsule { radius, length } => (
                Frame::identity(),
                Vector3::new(2.0 * radius, 2.0 * radius, length + 2.0 * radius),
            ),
            Geometry::Mesh { filename, scale } => {
                let tried = candidates(filename, self.urdf_dir, self.package_paths)?;
                let Some(path) = tried.iter().find(|p| p.is_file()) else {
                    let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
                    let msg = format!(
                        "mesh {filename:?} not found (tried {}); give its package directory as a package path{}",
                        if list.is_empty() { "nothing".to_string() } else { list.join(", ") },
                        if self.missing == MissingMesh::Error { ", or skip missing meshes" } else { "" }
                    );
                    return match self.missing {
                        MissingMesh::Error => Err(msg),
                        MissingMesh::Skip => Ok((None, Some(msg + "; left out"))),
                    };
                };
                if !self.cache.contains_key(path) {
                    self.cache.insert(path.clone(), vertices(path)?);
                }
                let pts: Vec<Vector3<f64>> = self.cache[path]
                    .iter()
                    .map(|v| v.component_mul(scale))
                    .collect();
                let b = oriented_box(&pts).expect("vertices() returns at least one");
                (
                    Frame {
                        r: b.rotation,
                        p: b.center,
                    },
                    b.size,
                )
            }
        };
        let (frame, mut size) = local;
        // a flat mesh (a plate modelled without thickness) gets a 1 um thick box
        for k in 0..3 {
            size[k] = size[k].max(1e-6);
        }
        let f = c.origin.compose(&frame);
        Ok((
            Some(Obb {
                center: f.p,
                rotation: f.r,
                size,
            }),
            None,
        ))
    }
}

/// The box `b` (in frame A) expressed in frame B, given A's pose in B.
pub(crate) fn moved(b: &Obb, a_in_b: &Frame) -> Obb {
    Obb {
        center: a_in_b.r * b.center + a_in_b.p,
        rotation: a_in_b.r * b.rotation,
        size: b.size,
    }
}
