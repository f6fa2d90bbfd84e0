//! The separating axis test between two oriented boxes.

use super::Obb;

/// Added to `|R_ij|` (cosines between the two boxes' axes) in the 9 edge-edge axis tests of
/// [`intersect_obb_obb`], as FCL's `boxBox2` does: when two edges are (nearly) parallel their
/// cross product vanishes, both sides of that axis's test are rounding noise, and this term keeps
/// the noise from reporting a false separation. The 6 face-normal tests use the exact `|R_ij|`
/// (a face axis is never degenerate), so face and vertex contacts are exact to rounding; an
/// earlier 1e-6 on every axis reported pairs up to 1e-5 m apart as touching, edge to edge.
pub const SAT_EPSILON: f64 = 1e-15;

/// Whether two oriented boxes come closer than `margin`: the separating axis test with the 15
/// candidate axes (3 face normals of each box and the 9 cross products of their edges,
/// Gottschalk 1996; Ericson, *Real-Time Collision Detection*, 4.4.1).
///
/// The margin is applied by growing **each** box by `margin / 2` on every half extent. Every pair
/// whose true distance is below `margin` is reported (a point halfway between their two closest
/// points lies in both grown boxes). The test is conservative near edges and corners: growing a
/// box's half extents also grows its corners, so pairs up to `sqrt(2) * margin` apart (edge to
/// edge) or `sqrt(3) * margin` (corner to corner) may be reported too. Boxes that touch exactly
/// (distance 0, or distance `margin` face to face) count as colliding (closed sets).
///
/// # Arguments
/// * `a`, `b` - the boxes, in one frame, m.
/// * `margin` - clearance below which the boxes collide, m. Negative values are taken as 0; NaN
///   as infinite (every pair collides: fail safe).
///
/// # Returns
/// `true` if no separating axis exists between the grown boxes (they overlap or touch),
/// `false` if one does. NaN coordinates give `true`.
///
/// # Example
/// ```
/// use cubearm::collision::{intersect_obb_obb, Obb};
/// use nalgebra::Vector3;
/// let a = Obb::axis_aligned(Vector3::zeros(), Vector3::repeat(0.5));
/// let b = Obb::axis_aligned(Vector3::new(1.1, 0.0, 0.0), Vector3::repeat(0.5));
/// assert!(!intersect_obb_obb(&a, &b, 0.0)); // 0.1 m apart
/// assert!(!intersect_obb_obb(&a, &b, 0.09));
/// assert!(intersect_obb_obb(&a, &b, 0.11));
/// ```
#[inline]
pub fn intersect_obb_obb(a: &Obb, b: &Obb, margin: f64) -> bool {
    let g = if margin.is_nan() {
        f64::INFINITY
    } else {
        0.5 * margin.max(0.0)
    };
    let ea = [
        a.half_extents.x + g,
        a.half_extents.y + g,
        a.half_extents.z + g,
    ];
    let eb = [
        b.half_extents.x + g,
        b.half_extents.y + g,
        b.half_extents.z + g,
    ];
    let ra_m = &a.rotation;
    let rb_m = &b.rotation;
    // t: b's centre in a's frame; r[i][j] = a_i . b_j: b's axes in a's frame, a row at a time so
    // that an early separation along a's axes skips the rest.
    let d = b.center - a.center;
    let mut r = [[0.0f64; 3]; 3];
    let mut abs_r = [[0.0f64; 3]; 3];
    let mut abs_re = [[0.0f64; 3]; 3]; // abs_r + SAT_EPSILON, for the edge-edge axes
    let mut t = [0.0f64; 3];
    // `x > y` is false for NaN: NaN never proves a separation.
    macro_rules! separated {
        ($dist:expr, $sum:expr) => {
            if $dist > $sum {
                return false;
            }
        };
    }
    // a's face normals
    for i in 0..3 {
        let (ax, ay, az) = (ra_m[(0, i)], ra_m[(1, i)], ra_m[(2, i)]);
        t[i] = ax * d.x + ay * d.y + az * d.z;
        for j in 0..3 {
            let v = ax * rb_m[(0, j)] + ay * rb_m[(1, j)] + az * rb_m[(2, j)];
            r[i][j] = v;
            abs_r[i][j] = v.abs();
            abs_re[i][j] = v.abs() + SAT_EPSILON;
        }
        let rb = eb[0] * abs_r[i][0] + eb[1] * abs_r[i][1] + eb[2] * abs_r[i][2];
        separated!(t[i].abs(), ea[i] + rb);
    }
    // b's face normals
    for j in 0..3 {
        let ra = ea[0] * abs_r[0][j] + ea[1] * abs_r[1][j] + ea[2] * abs_r[2][j];
        let tb = t[0] * r[0][j] + t[1] * r[1][j] + t[2] * r[2][j];
        separated!(tb.abs(), ra + eb[j]);
    }
    // a_i x b_j
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            let ra = ea[i1] * abs_re[i2][j] + ea[i2] * abs_re[i1][j];
            let rb = eb[j1] * abs_re[i][j2] + eb[j2] * abs_re[i][j1];
            let tl = t[i2] * r[i1][j] - t[i1] * r[i2][j];
            separated!(tl.abs(), ra + rb);
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rpy_to_matrix;
    use nalgebra::{Matrix3, Rotation3, Vector3};
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_4, SQRT_2};

    fn aabb(c: [f64; 3], h: [f64; 3]) -> Obb {
        Obb::axis_aligned(Vector3::from(c), Vector3::from(h))
    }

    fn rz(angle: f64) -> Matrix3<f64> {
        *Rotation3::from_axis_angle(&Vector3::z_axis(), angle).matrix()
    }

    /// Interval overlap, the exact answer for axis-aligned boxes.
    fn aabb_overlap(a: &Obb, b: &Obb, margin: f64) -> bool {
        (0..3).all(|i| {
            (a.center[i] - b.center[i]).abs() <= a.half_extents[i] + b.half_extents[i] + margin
        })
    }

    #[test]
    fn axis_aligned_touching_and_apart() {
        let a = aabb([0.0; 3], [0.5, 0.2, 0.1]);
        // face to face at exactly 0.3 m along y
        let b = aabb([0.0, 0.2 + 0.3 + 0.3, 0.0], [0.5, 0.3, 0.1]);
        assert!(!intersect_obb_obb(&a, &b, 0.0));
        assert!(!intersect_obb_obb(&a, &b, 0.2999));
        assert!(intersect_obb_obb(&a, &b, 0.3001));
        // touching faces collide
        let c = aabb([0.0, 0.5, 0.0], [0.5, 0.3, 0.1]);
        assert!(intersect_obb_obb(&a, &c, 0.0));
        // one inside the other
        let d = aabb([0.1, 0.0, 0.0], [0.01; 3]);
        assert!(intersect_obb_obb(&a, &d, 0.0) && intersect_obb_obb(&d, &a, 0.0));
    }

    #[test]
    fn rotated_45_degrees_exact_touching_distances() {
        // Unit cube at the origin; a second unit cube turned 45 deg about z, its vertical edge
        // pointing at a's +x face. That edge is sqrt(2)/2 from b's centre.
        let a = aabb([0.0; 3], [0.5; 3]);
        let touch = 0.5 + SQRT_2 / 2.0;
        for (gap, expect) in [(-1e-4, true), (1e-4, false), (0.05, false)] {
            let b = Obb::new(
                Vector3::new(touch + gap, 0.0, 0.0),
                rz(FRAC_PI_4),
                Vector3::repeat(0.5),
            );
            assert_eq!(intersect_obb_obb(&a, &b, 0.0), expect, "gap {gap}");
            assert_eq!(intersect_obb_obb(&b, &a, 0.0), expect, "gap {gap} swapped");
        }
        // edge to face at 0.05 m: margin 0.05 is the boundary (face of a grown by 0.025,
        // b's edge by 0.025 along its face normals, i.e. by 0.025*sqrt(2) towards a).
        let b = Obb::new(
            Vector3::new(touch + 0.05, 0.0, 0.0),
            rz(FRAC_PI_4),
            Vector3::repeat(0.5),
        );
        let reach = 0.025 + 0.025 * SQRT_2; // how far the grown boxes close the gap
        assert!(!intersect_obb_obb(&a, &b, 0.05 * 0.05 / reach * 0.999));
        assert!(intersect_obb_obb(&a, &b, 0.05 * 0.05 / reach * 1.001));
        assert!(intersect_obb_obb(&a, &b, 0.05001)); // distance < margin: always reported
    }

    /// A long bar whose edge passes `delta` over the cube's edge {x = z = 0.5}, skew to it: only
    /// the cross axis of the two edges, n = (1, 0, 1)/sqrt2, separates them (no face normal of
    /// either box does), and the distance is exactly `delta`.
    fn edge_over_edge(delta: f64) -> (Obb, Obb) {
        let a = aabb([0.0; 3], [0.5; 3]);
        let u = Vector3::new(-1.0, 2f64.sqrt(), 1.0) / 2.0; // bar axis, u . n = 0, y x u || n
        let n = Vector3::new(1.0, 0.0, 1.0) / 2f64.sqrt();
        let e3 = u.cross(&n);
        // cross-section turned 45 deg about u: its vertex points along -n
        let e2 = (n + e3) / 2f64.sqrt();
        let e3 = (e3 - n) / 2f64.sqrt();
        let rot = Matrix3::from_columns(&[u, e2, e3]);
        let w = 0.05;
        let c = Vector3::new(0.5, 0.0, 0.5) + n * (delta + w * 2f64.sqrt());
        (a, Obb::new(c, rot, Vector3::new(1.0, w, w)))
    }

    #[test]
    fn edge_edge_needs_a_cross_axis() {
        let (a, b) = edge_over_edge(0.01);
        assert!((b.rotation.determinant() - 1.0).abs() < 1e-12);
        assert!(!intersect_obb_obb(&a, &b, 0.0));
        // no face normal separates them: this pair exercises the cross axes
        for k in 0..3 {
            for bx in [&a, &b] {
                let n = bx.rotation.column(k);
                let pa: Vec<f64> = a.vertices().iter().map(|v| v.dot(&n)).collect();
                let pb: Vec<f64> = b.vertices().iter().map(|v| v.dot(&n)).collect();
                let gap = (pb.iter().cloned().fold(f64::INFINITY, f64::min)
                    - pa.iter().cloned().fold(f64::NEG_INFINITY, f64::max))
                .max(
                    pa.iter().cloned().fold(f64::INFINITY, f64::min)
                        - pb.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                );
                assert!(gap < 0.0, "face axis separates: {gap}");
            }
        }
        assert!(intersect_obb_obb(&a, &edge_over_edge(0.0).1, 0.0));
        assert!(intersect_obb_obb(&a, &edge_over_edge(-1e-4).1, 0.0));
        assert!(!intersect_obb_obb(&a, &edge_over_edge(1e-4).1, 0.0));
        // margin: each grown box closes the gap by (margin / 2) sqrt(2) along n, so the grown
        // boxes meet at margin = delta / sqrt(2) (edge-edge conservativeness)
        let m0 = 0.01 / 2f64.sqrt();
        assert!(!intersect_obb_obb(&a, &b, m0 * 0.999));
        assert!(intersect_obb_obb(&a, &b, m0 * 1.001));
        assert!(intersect_obb_obb(&a, &b, 0.0101)); // distance < margin: always reported
    }

    #[test]
    fn parallel_edges_do_not_fool_the_cross_axes() {
        // identical orientation (all cross products degenerate), slightly overlapping and slightly
        // apart along each axis
        let rot = rpy_to_matrix(0.3, -0.2, 0.9);
        let h = Vector3::new(0.1, 0.2, 0.3);
        for axis in 0..3 {
            let dir = rot.column(axis).into_owned();
            let sum = 2.0 * h[axis];
            for (gap, expect) in [(-1e-9, true), (0.0, true), (1e-5, false)] {
                let a = Obb::new(Vector3::zeros(), rot, h);
                let b = Obb::new(dir * (sum + gap), rot, h);
                assert_eq!(
                    intersect_obb_obb(&a, &b, 0.0),
                    expect,
                    "axis {axis} gap {gap}"
                );
            }
        }
        // parallel up to 1e-12 rad
        let rot2 = rot * rpy_to_matrix(1e-12, 0.0, 0.0);
        let a = Obb::new(Vector3::zeros(), rot, h);
        let b = Obb::new(rot.column(2) * 0.5999, rot2, h);
        assert!(intersect_obb_obb(&a, &b, 0.0));
    }

    #[test]
    fn margin_at_exact_distances() {
        let a = aabb([0.0; 3], [0.1; 3]);
        let b = aabb([0.3, 0.0, 0.0], [0.1; 3]); // 0.1 m apart face to face
        assert!(!intersect_obb_obb(&a, &b, 0.1 - 1e-6));
        assert!(intersect_obb_obb(&a, &b, 0.1 + 1e-6));
        // corner to corner 0.1 m apart along the diagonal: grown boxes meet at margin
        // 0.1 / sqrt(3) (the conservative side of growing half extents)
        let d = 0.1 / 3f64.sqrt();
        let c = aabb([0.2 + d, 0.2 + d, 0.2 + d], [0.1; 3]);
        assert!(!intersect_obb_obb(&a, &c, d * 0.999));
        assert!(intersect_obb_obb(&a, &c, d * 1.001));
        assert!(intersect_obb_obb(&a, &c, 0.1));
        // negative margins are 0, NaN collides
        assert!(!intersect_obb_obb(&a, &b, -1.0));
        assert!(intersect_obb_obb(&a, &b, f64::NAN));
        let mut n = b;
        n.center.y = f64::NAN;
        assert!(intersect_obb_obb(&a, &n, 0.0));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Axis-aligned pairs: SAT agrees with interval overlap away from the boundary.
        #[test]
        fn sat_matches_intervals(
            c in prop::array::uniform3(-1.0f64..1.0),
            ha in prop::array::uniform3(0.01f64..0.5),
            hb in prop::array::uniform3(0.01f64..0.5),
            margin in 0.0f64..0.2,
        ) {
            let a = aabb([0.0; 3], ha);
            let b = aabb(c, hb);
            let slack = (0..3).map(|i| (c[i].abs() - ha[i] - hb[i] - margin).abs()).fold(f64::INFINITY, f64::min);
            prop_assume!(slack > 1e-5);
            prop_assert_eq!(intersect_obb_obb(&a, &b, margin), aabb_overlap(&a, &b, margin));
            prop_assert_eq!(intersect_obb_obb(&b, &a, margin), aabb_overlap(&a, &b, margin));
        }

        /// Arbitrary pairs: symmetric, invariant under a common rigid motion, and consistent with
        /// two exact certificates: a vertex of one inside the other proves overlap; a separating
        /// plane found among the 15 axes by projecting the 16 vertices proves separation.
        #[test]
        fn sat_is_consistent_with_certificates(
            c in prop::array::uniform3(-0.6f64..0.6),
            ra in prop::array::uniform3(-3.2f64..3.2),
            rb in prop::array::uniform3(-3.2f64..3.2),
            ha in prop::array::uniform3(0.02f64..0.4),
            hb in prop::array::uniform3(0.02f64..0.4),
            motion in prop::array::uniform3(-3.2f64..3.2),
        ) {
            let a = Obb::new(Vector3::zeros(), rpy_to_matrix(ra[0], ra[1], ra[2]), Vector3::from(ha));
            let b = Obb::new(Vector3::from(c), rpy_to_matrix(rb[0], rb[1], rb[2]), Vector3::from(hb));
            let hit = intersect_obb_obb(&a, &b, 0.0);
            prop_assert_eq!(hit, intersect_obb_obb(&b, &a, 0.0));
            let f = crate::Frame { r: rpy_to_matrix(motion[0], motion[1], motion[2]), p: Vector3::new(0.3, -0.2, 0.1) };
            prop_assert_eq!(hit, intersect_obb_obb(&a.transformed(&f), &b.transformed(&f), 0.0));
            let inside = b.vertices().iter().any(|v| a.contains_point(v, -1e-9))
                || a.vertices().iter().any(|v| b.contains_point(v, -1e-9));
            if inside {
                prop_assert!(hit);
            }
            // the exact oracle: the 12 half-space constraints of the two boxes have a common point
            if lp_feasible(&a, &b, -1e-7) {
                prop_assert!(hit, "LP finds a common point, SAT says apart");
            }
            if !lp_feasible(&a, &b, 1e-5) {
                prop_assert!(!hit, "LP finds no common point even 10 um out, SAT says overlap");
            }
            if let Some(gap) = vertex_projection_gap(&a, &b) {
                if gap > 1e-6 {
                    prop_assert!(!hit);
                }
                if !hit {
                    prop_assert!(gap > 0.0);
                }
            }
        }
    }

    /// Exact intersection test by linear programming in 3D: the two boxes (each grown by `grow`,
    /// m) share a point iff the 12 inequalities `|axis_k . (x - c)| <= h_k` have a common
    /// solution; that solution set, if not empty, is a bounded polytope, so one of its vertices
    /// is the intersection of 3 of the 12 planes. Enumerates the 220 triples.
    fn lp_feasible(a: &Obb, b: &Obb, grow: f64) -> bool {
        let mut planes: Vec<(Vector3<f64>, f64)> = Vec::new(); // n . x <= off
        for bx in [a, b] {
            for k in 0..3 {
                let n = bx.rotation.column(k).into_owned();
                let h = bx.half_extents[k] + grow;
                planes.push((n, h + n.dot(&bx.center)));
                planes.push((-n, h - n.dot(&bx.center)));
            }
        }
        let m = planes.len();
        for i in 0..m {
            for j in i + 1..m {
                for k in j + 1..m {
                    let mat = Matrix3::from_rows(&[
                        planes[i].0.transpose(),
                        planes[j].0.transpose(),
                        planes[k].0.transpose(),
                    ]);
                    let Some(inv) = mat.try_inverse() else {
                        continue;
                    };
                    if mat.determinant().abs() < 1e-9 {
                        continue;
                    }
                    let x = inv * Vector3::new(planes[i].1, planes[j].1, planes[k].1);
                    if planes.iter().all(|(n, off)| n.dot(&x) <= off + 1e-9) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Largest gap between the projections of the two boxes' vertices over the 15 SAT axes (an
    /// independent computation: projections of explicit vertices, no rotation algebra).
    fn vertex_projection_gap(a: &Obb, b: &Obb) -> Option<f64> {
        let (va, vb) = (a.vertices(), b.vertices());
        let mut axes = Vec::new();
        for i in 0..3 {
            axes.push(a.rotation.column(i).into_owned());
            axes.push(b.rotation.column(i).into_owned());
            for j in 0..3 {
                let x = a.rotation.column(i).cross(&b.rotation.column(j));
                if x.norm() > 1e-3 {
                    axes.push(x.normalize());
                }
            }
        }
        axes.iter()
            .map(|n| {
                let pa: Vec<f64> = va.iter().map(|v| v.dot(n)).collect();
                let pb: Vec<f64> = vb.iter().map(|v| v.dot(n)).collect();
                let (amin, amax) = pa.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |m, &x| {
                    (m.0.min(x), m.1.max(x))
                });
                let (bmin, bmax) = pb.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |m, &x| {
                    (m.0.min(x), m.1.max(x))
                });
                (bmin - amax).max(amin - bmax)
            })
            .fold(None, |m: Option<f64>, g| Some(m.map_or(g, |m| m.max(g))))
    }
}
