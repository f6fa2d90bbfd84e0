//! The oriented bounding box of a point set (a mesh's vertices).
//!
//! Method: the smallest-volume box among a fixed list of candidate orientations, each box tight
//! on the points:
//! 1. the mesh's own axes (CAD parts are mostly modelled axis-aligned; that box is the one a
//!    person expects, and it wins every tie);
//! 2. the principal axes of the points (PCA, eigenvectors of their covariance);
//! 3. for each of the six axes above held fixed, the minimum-area rectangle of the points
//!    projected onto the plane across it (rotating calipers on the 2-D convex hull: exact for a
//!    fixed axis, since that rectangle has a side on a hull edge);
//! 4. then, from the best so far, each of its axes held fixed in turn and the other two re-fitted
//!    the same way, while the volume drops (at most 8 rounds).
//!
//! Why not PCA alone: its axes follow the vertex density, not the shape (a finely tessellated
//! fillet tilts them), and a PCA box can be far from tight. Why not the exact minimum-volume box
//! (O'Rourke 1985): O(n^3) in the hull size and fragile to implement; candidates 3 reach it
//! whenever one box axis is a mesh or principal axis, the usual case for robot links. The result
//! is deterministic: fixed candidate order, ties (within 1e-9 relative volume) to the earlier.
//!
//! Measured on the 58 STL collision meshes of the UR5, Panda, xArm7, Z1, SO-101 and TALOS arm
//! of example-robot-data, against trimesh's `oriented_bounds` (minimum volume over boxes with a
//! face on a convex-hull face): volume ratio max 1.003, median 1.000, min 0.861 (Panda link 4,
//! where ours is smaller); the mesh-axes box alone is up to 1.72 times larger (median 1.045).
//! Cost: one sort to drop repeated vertices, then a 2-D hull (a sort) per candidate: about
//! 50 ms for a 110k-vertex STL (so101's largest link, measured on the shared machine).

use nalgebra::{Matrix3, SymmetricEigen, Vector2, Vector3};

/// A box fitted to points: centre and rotation (columns are the box axes) in the points' frame,
/// full edge lengths along the box axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FittedBox {
    pub center: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    pub size: Vector3<f64>,
}

/// The oriented bounding box of `points`, or `None` when there are none.
pub(crate) fn oriented_box(points: &[Vector3<f64>]) -> Option<FittedBox> {
    if points.is_empty() {
        return None;
    }
    // meshes repeat each vertex in every triangle that has it (STL: ~6 times); the box depends
    // only on the distinct points (PCA too, better so: each point counts once)
    let mut unique = points.to_vec();
    unique.sort_unstable_by(|a, b| {
        a.x.total_cmp(&b.x)
            .then(a.y.total_cmp(&b.y))
            .then(a.z.total_cmp(&b.z))
    });
    unique.dedup();
    let points = unique.as_slice();
    let mut best = tight_box(points, Matrix3::identity());
    let consider = |r: Matrix3<f64>, best: &mut FittedBox| {
        let b = tight_box(points, r);
        if volume(&b) < volume(best) * (1.0 - 1e-9) {
            *best = b;
        }
    };
    let pca = principal_axes(points);
    consider(pca, &mut best);
    for k in 0..6 {
        let fixed = if k < 3 {
            Vector3::ith(k, 1.0)
        } else {
            pca.column(k - 3).into_owned()
        };
        consider(min_rectangle_axes(points, &fixed), &mut best);
    }
    // polish: hold each axis of the best box in turn and re-fit the other two, while that helps
    for _ in 0..8 {
        let before = volume(&best);
        for k in 0..3 {
            let fixed = best.rotation.column(k).into_owned();
            consider(min_rectangle_axes(points, &fixed), &mut best);
        }
        if volume(&best) >= before * (1.0 - 1e-9) {
            break;
        }
    }
    Some(best)
}

fn volume(b: &FittedBox) -> f64 {
    b.size.x * b.size.y * b.size.z
}

/// The box with axes `r` (orthonormal columns, made right-handed) tight on the points.
fn tight_box(points: &[Vector3<f64>], r: Matrix3<f64>) -> FittedBox {
    let mut r = r;
    if r.determinant() < 0.0 {
        r.set_column(2, &(-r.column(2)));
    }
    let rt = r.transpose();
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        let l = rt * p;
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    FittedBox {
        center: r * ((lo + hi) * 0.5),
        rotation: r,
        size: hi - lo,
    }
}

/// Eigenvectors of the points' covariance, largest variance first, each with its largest
/// component positive (so the result does not depend on the eigen solver's signs).
fn principal_axes(points: &[Vector3<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let mean = points.iter().sum::<Vector3<f64>>() / n;
    let cov = points
        .iter()
        .map(|p| (p - mean) * (p - mean).transpose())
        .sum::<Matrix3<f64>>()
        / n;
    let eig = SymmetricEigen::new(cov);
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let mut r = Matrix3::zeros();
    for (k, &i) in order.iter().enumerate() {
        let mut v = eig.eigenvectors.column(i).into_owned();
        let big = v.iamax();
        if v[big] < 0.0 {
            v = -v;
        }
        r.set_column(k, &v);
    }
    r
}

/// Axes `[u, v, fixed]` where `u`, `v` are the sides of the minimum-area rectangle of the
/// points projected onto the plane across `fixed`.
fn min_rectangle_axes(points: &[Vector3<f64>], fixed: &Vector3<f64>) -> Matrix3<f64> {
    let f = fixed.normalize();
    // a deterministic basis (b1, b2) of the plane across f
    let seed = if f.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let b1 = (seed - f * f.dot(&seed)).normalize();
    let b2 = f.cross(&b1);
    let flat: Vec<Vector2<f64>> = points
        .iter()
        .map(|p| Vector2::new(p.dot(&b1), p.dot(&b2)))
        .collect();
    let hull = convex_hull(flat);
    let mut best_area = f64::INFINITY;
    let mut best_dir = Vector2::new(1.0, 0.0);
    for i in 0..hull.len() {
        let e = hull[(i + 1) % hull.len()] - hull[i];
        let len = e.norm();
        if len == 0.0 {
            continue;
        }
        let u = e / len;
        let v = Vector2::new(-u.y, u.x);
        let (mut ulo, mut uhi, mut vlo, mut vhi) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in &hull {
            let (a, b) = (p.dot(&u), p.dot(&v));
            ulo = ulo.min(a);
            uhi = uhi.max(a);
            vlo = vlo.min(b);
            vhi = vhi.max(b);
        }
        let area = (uhi - ulo) * (vhi - vlo);
        if area < best_area * (1.0 - 1e-12) {
            best_area = area;
            best_dir = u;
        }
    }
    let u3 = b1 * best_dir.x + b2 * best_dir.y;
    let v3 = f.cross(&u3);
    Matrix3::from_columns(&[u3, v3, f])
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, without collinear points.
fn convex_hull(mut pts: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Vector2<f64>> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rpy_to_matrix;

    fn cuboid_corners(r: &Matrix3<f64>, c: &Vector3<f64>, s: &Vector3<f64>) -> Vec<Vector3<f64>> {
        let mut pts = Vec::new();
        for i in 0..8 {
            let sign = Vector3::new(
                if i & 1 == 0 { -0.5 } else { 0.5 },
                if i & 2 == 0 { -0.5 } else { 0.5 },
                if i & 4 == 0 { -0.5 } else { 0.5 },
            );
            pts.push(c + r * s.component_mul(&sign));
        }
        pts
    }

    #[test]
    fn a_rotated_cuboid_is_recovered_exactly() {
        // the corners of a box turned arbitrarily, plus points inside it
        let r = rpy_to_matrix(0.3, -0.7, 1.9);
        let (c, s) = (Vector3::new(0.1, -0.2, 0.05), Vector3::new(0.3, 0.12, 0.05));
        let mut pts = cuboid_corners(&r, &c, &s);
        for k in 0..50 {
            let t = k as f64 / 50.0;
            pts.push(
                c + r * Vector3::new(
                    (t - 0.5) * 0.2,
                    (t * 7.0).sin() * 0.05,
                    (t * 3.0).cos() * 0.02,
                ),
            );
        }
        let b = oriented_box(&pts).unwrap();
        assert!((b.center - c).amax() < 1e-12, "{:?}", b.center - c);
        assert!((volume(&b) - s.x * s.y * s.z).abs() < 1e-14);
        // the box's axes are the cuboid's up to order and sign
        let m = r.transpose() * b.rotation;
        for k in 0..3 {
            assert!((m.column(k).amax() - 1.0).abs() < 1e-12);
        }
        assert!((b.rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn axis_aligned_points_keep_the_mesh_axes() {
        let pts = cuboid_corners(
            &Matrix3::identity(),
            &Vector3::new(1.0, 2.0, 3.0),
            &Vector3::new(0.2, 0.1, 0.4),
        );
        let b = oriented_box(&pts).unwrap();
        assert_eq!(b.rotation, Matrix3::identity());
        assert!((b.size - Vector3::new(0.2, 0.1, 0.4)).amax() < 1e-15);
    }

    #[test]
    fn every_point_is_inside_and_the_box_beats_the_aabb_of_a_tilted_cylinder() {
        // a cylinder (r = 0.05, length 0.4) tilted 30 deg about x: the fitted box must hold every
        // vertex and be close to the exact 0.1 x 0.1 x 0.4 box, far below its axis-aligned box
        let r = rpy_to_matrix(0.5235987755982988, 0.0, 0.0);
        let mut pts = Vec::new();
        for k in 0..64 {
            let a = k as f64 * std::f64::consts::TAU / 64.0;
            for z in [-0.2, 0.2] {
                pts.push(r * Vector3::new(0.05 * a.cos(), 0.05 * a.sin(), z));
            }
        }
        let b = oriented_box(&pts).unwrap();
        for p in &pts {
            let l = b.rotation.transpose() * (p - b.center);
            assert!((0..3).all(|k| l[k].abs() <= b.size[k] / 2.0 + 1e-12));
        }
        assert!(volume(&b) <= 0.1 * 0.1 * 0.4 * 1.0001, "{}", volume(&b));
        let aabb = tight_box(&pts, Matrix3::identity());
        assert!(volume(&b) < 0.6 * volume(&aabb));
    }

    #[test]
    fn hull_drops_interior_and_collinear_points() {
        let pts = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(0.5, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(0.0, 1.0),
            Vector2::new(0.5, 0.5),
        ];
        assert_eq!(convex_hull(pts).len(), 4);
    }
}
