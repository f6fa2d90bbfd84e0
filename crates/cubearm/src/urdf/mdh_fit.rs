//! Modified DH (Craig) frames for a chain of joint axes given as lines in space, with a base
//! transform (MDH frame 0 in the world) and a tool transform (the tip in the last MDH frame).
//!
//! `T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)`; z_i is joint i's
//! axis pointing as the URDF axis does (so q has the URDF's sign and zero), x_i the common normal
//! from z_i to z_{i+1}. The choices the convention leaves open, made so that the result is
//! deterministic:
//! * **Frame 0** is the world frame when that is a valid MDH frame for axis 1 (axis 1 crosses
//!   the world x axis at a right angle, e.g. a vertical first axis through the origin): then
//!   the base is the identity and row 1 carries `alpha_0, a_0, d_1`. Otherwise frame 0 is frame
//!   1 at q = 0, row 1 is all zero and the base is that frame's pose.
//! * **Skew axes**: x_i is the unique common normal, `a_i > 0`.
//! * **Intersecting axes** (distance below 1e-13 m): origin at the intersection, `a_i = 0`,
//!   x_i = ±(z_i × z_{i+1}) with the sign that keeps `x_i · x_{i-1} > 0` (so `|theta_i| < 90°`),
//!   `+` when they are perpendicular (within 1e-9).
//! * **Parallel axes** (sin of the angle below 1e-6 rad): the common normal is not unique; it is
//!   taken through the origin of frame i as placed by the previous row, so `d_i = 0`;
//!   `alpha_i` is 0 or 180°. Axes that are parallel only within the tolerance are made exactly
//!   parallel (MDH cannot place nearly parallel axes without offsets of size distance / angle):
//!   a note gives the angle and the FK error it implies. Coincident axes (distance below
//!   1e-13 m): `a_i = 0`, x_i = x_{i-1}.
//! * **Prismatic joints** slide along the line through their URDF joint origin.
//! * **The last frame** has its origin at the point of the last axis nearest to the tip and its
//!   x along the tip's x projected across the axis (the tip's y when x is within 1e-6 of the
//!   axis): a tip on the last axis, z along it, gets a tool rotation-free and along z only.
//!
//! Lengths within 1e-13 m of 0 are set to 0 and angles within 1e-13 rad of a multiple of 90°
//! to it, so files read `90`, not `90.00000000000001`; this moves no point by more than about
//! 1e-13 m per metre of reach.

use crate::kinematics::Frame;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

const SNAP: f64 = 1e-13;
const PARALLEL: f64 = 1e-6;
const PERPENDICULAR: f64 = 1e-9;

/// One joint axis at q = 0: the URDF joint frame in the world and the unit axis in that frame.
#[derive(Debug, Clone)]
pub(crate) struct AxisLine {
    pub name: String,
    pub frame: Frame,
    pub axis: Vector3<f64>,
}

/// MDH parameters of one row: `alpha_{i-1}` (rad), `a_{i-1}` (m), `d_i` (m, at q = 0 for a
/// prismatic joint), `theta_i` offset (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Row {
    pub alpha: f64,
    pub a: f64,
    pub d: f64,
    pub theta: f64,
}

/// The fitted chain.
#[derive(Debug, Clone)]
pub(crate) struct Fit {
    /// MDH frame 0 in the world.
    pub base: Frame,
    pub rows: Vec<Row>,
    /// MDH frame i in the world at q = 0 (the product of the rows after `base`).
    pub frames: Vec<Frame>,
    /// What was made exact, for the user.
    pub notes: Vec<String>,
}

fn snap_len(v: f64) -> f64 {
    if v.abs() < SNAP {
        0.0
    } else {
        v
    }
}

/// The angle in (-pi, pi], set to a multiple of 90 degrees when within `SNAP` of it.
fn snap_angle(v: f64) -> f64 {
    let mut v = v % (2.0 * PI);
    if v > PI {
        v -= 2.0 * PI;
    } else if v <= -PI {
        v += 2.0 * PI;
    }
    let k = (v / FRAC_PI_2).round();
    if (v - k * FRAC_PI_2).abs() < SNAP {
        return match k as i64 {
            0 => 0.0,
            1 => FRAC_PI_2,
            -1 => -FRAC_PI_2,
            _ => PI,
        };
    }
    v
}

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = exact_sin_cos(a);
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = exact_sin_cos(a);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// sin and cos, exact at multiples of 90 degrees (as `MdhRow::new` makes them for alpha).
fn exact_sin_cos(a: f64) -> (f64, f64) {
    if a == 0.0 {
        (0.0, 1.0)
    } else if a == FRAC_PI_2 {
        (1.0, 0.0)
    } else if a == -FRAC_PI_2 {
        (-1.0, 0.0)
    } else if a == PI {
        (0.0, -1.0)
    } else {
        a.sin_cos()
    }
}

/// `RotX(alpha) TransX(a)`.
fn x_step(alpha: f64, a: f64) -> Frame {
    Frame {
        r: rot_x(alpha),
        p: Vector3::new(a, 0.0, 0.0),
    }
}

/// `RotZ(theta) TransZ(d)`.
fn z_step(theta: f64, d: f64) -> Frame {
    Frame {
        r: rot_z(theta),
        p: Vector3::new(0.0, 0.0, d),
    }
}

/// Signed angle from `from` to `to` about `axis` (all unit, both across the axis).
fn angle_about(from: &Vector3<f64>, to: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    from.cross(to).dot(axis).atan2(from.dot(to))
}

/// A unit vector across `z` from `v`, or from `w` when `v` is within `PARALLEL` of `z`.
fn across(z: &Vector3<f64>, v: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let pv = v - z * z.dot(v);
    if pv.norm() > PARALLEL {
        return pv.normalize();
    }
    (w - z * z.dot(w)).normalize()
}

/// The rows of a chain whose URDF joint frames already are MDH frames (every axis is +z and
/// every joint origin, from joint 1's parent link on, has the form
/// `RotX(alpha) TransX(a) RotZ(theta) TransZ(d)` within 1e-12): those frames are kept, the base
/// is joint 1's parent link and the tool the tip in joint n's frame. A file cubearm exported, or
/// one written from a DH table, comes back with its own rows. `None` when any joint is not so.
///
/// `first_parent` is the world pose of joint 1's parent link.
pub(crate) fn native_fit(axes: &[AxisLine], first_parent: &Frame) -> Option<Fit> {
    const TOL: f64 = 1e-12;
    let mut rows = Vec::with_capacity(axes.len());
    let mut frames: Vec<Frame> = Vec::with_capacity(axes.len());
    let mut prev_urdf = *first_parent;
    for a in axes {
        if (a.axis - Vector3::z()).amax() > TOL {
            return None;
        }
        let t = prev_urdf.inverse().compose(&a.frame);
        let (r, p) = (&t.r, &t.p);
        if r[(0, 2)].abs() > TOL {
            return None;
        }
        let alpha = snap_angle((-r[(1, 2)]).atan2(r[(2, 2)]));
        let theta = snap_angle((-r[(0, 1)]).atan2(r[(0, 0)]));
        let (sa, ca) = exact_sin_cos(alpha);
        let a_len = snap_len(p.x);
        let d = snap_len(-sa * p.y + ca * p.z);
        let rebuilt = x_step(alpha, a_len).compose(&z_step(theta, d));
        if (rebuilt.r - t.r).amax() > TOL || (rebuilt.p - t.p).amax() > TOL {
            return None;
        }
        rows.push(Row {
            alpha,
            a: a_len,
            d,
            theta,
        });
        let before = frames.last().copied().unwrap_or(*first_parent);
        frames.push(before.compose(&rebuilt));
        prev_urdf = a.frame;
    }
    Some(Fit {
        base: *first_parent,
        rows,
        frames,
        notes: vec!["the URDF's joint frames are MDH frames already: kept as they are".into()],
    })
}

/// Fits MDH rows to `axes` (base to tip, at least one) and the tip frame (world, q = 0).
pub(crate) fn fit(axes: &[AxisLine], tip: &Frame) -> Fit {
    assert!(!axes.is_empty(), "fit needs at least one axis");
    let lines: Vec<(Vector3<f64>, Vector3<f64>)> = axes
        .iter()
        .map(|a| (a.frame.p, (a.frame.r * a.axis).normalize()))
        .collect();
    let mut notes = Vec::new();
    let reach: f64 = lines
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).norm())
        .sum::<f64>()
        + (tip.p - lines[lines.len() - 1].0).norm();

    // frame 0: the world when it is a valid MDH frame for axis 1
    let (p1, u1) = lines[0];
    let world_ok = u1.x.abs() < SNAP && p1.dot(&u1.cross(&Vector3::x())).abs() < SNAP;
    let (mut pre, mut alpha_prev, mut a_prev) = if world_ok {
        let alpha = snap_angle((-u1.y).atan2(u1.z));
        let a = snap_len(p1.x);
        (x_step(alpha, a), alpha, a)
    } else {
        let x = across(
            &u1,
            &axes[0].frame.r.column(0).into(),
            &axes[0].frame.r.column(1).into(),
        );
        let r = Matrix3::from_columns(&[x, u1.cross(&x), u1]);
        (Frame { r, p: p1 }, 0.0, 0.0)
    };

    let mut rows = Vec::with_capacity(axes.len());
    let mut frames = Vec::with_capacity(axes.len());
    for i in 0..axes.len() {
        let z: Vector3<f64> = pre.r.column(2).into();
        let xref: Vector3<f64> = pre.r.column(0).into();
        let origin = pre.p;
        let (d, x, alpha_next, a_next) = if i + 1 < axes.len() {
            let (p, u) = lines[i + 1];
            let c = z.cross(&u);
            let s = c.norm();
            let w = p - origin;
            if s < PARALLEL {
                if s > SNAP {
                    notes.push(format!(
                        "the axes of {} and {} are parallel within {s:.1e} rad and were made exactly parallel \
                         (FK differs from the URDF by up to about {:.1e} m)",
                        axes[i].name,
                        axes[i + 1].name,
                        2.0 * s * reach
                    ));
                }
                let perp = w - z * z.dot(&w);
                let alpha = if z.dot(&u) > 0.0 { 0.0 } else { PI };
                if perp.norm() < SNAP {
                    (0.0, xref, alpha, 0.0)
                } else {
                    (0.0, perp.normalize(), alpha, perp.norm())
                }
            } else {
                let zu = z.dot(&u);
                let t = (w.dot(&z) - zu * w.dot(&u)) / (1.0 - zu * zu);
                let sv = (zu * w.dot(&z) - w.dot(&u)) / (1.0 - zu * zu);
                // the common normal is along z x u; the feet only give its sign and length (their
                // difference is inaccurate in direction when the axes nearly meet)
                let g = (p + u * sv) - (origin + z * t);
                let n = c / s;
                let dist = g.dot(&n);
                let (x, a) = if dist.abs() < SNAP {
                    let dot = n.dot(&xref);
                    (if dot < -PERPENDICULAR { -n } else { n }, 0.0)
                } else if dist > 0.0 {
                    (n, dist)
                } else {
                    (-n, -dist)
                };
                (t, x, angle_about(&z, &u, &x), a)
            }
        } else {
            let x = across(&z, &tip.r.column(0).into(), &tip.r.column(1).into());
            ((tip.p - origin).dot(&z), x, 0.0, 0.0)
        };
        let theta = snap_angle(angle_about(&xref, &x, &z));
        let d = snap_len(d);
        let frame = pre.compose(&z_step(theta, d));
        rows.push(Row {
            alpha: alpha_prev,
            a: a_prev,
            d,
            theta,
        });
        frames.push(frame);
        alpha_prev = snap_angle(alpha_next);
        a_prev = snap_len(a_next);
        pre = frame.compose(&x_step(alpha_prev, a_prev));
    }
    let base = if world_ok {
        Frame::identity()
    } else {
        // frame 0 is frame 1 at q = 0: row 1 becomes zero, its d and theta go into the base
        let b = frames[0];
        rows[0] = Row {
            alpha: 0.0,
            a: 0.0,
            d: 0.0,
            theta: 0.0,
        };
        b
    };
    Fit {
        base,
        rows,
        frames,
        notes,
    }
}

/// The transform of one row at joint value `q` (rad for revolute, m for prismatic).
#[cfg(test)]
pub(crate) fn row_transform(row: &Row, q: f64, prismatic: bool) -> Frame {
    let (theta, d) = if prismatic {
        (row.theta, row.d + q)
    } else {
        (row.theta + q, row.d)
    };
    x_step(row.alpha, row.a).compose(&z_step(theta, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rpy_to_matrix;

    fn line(name: &str, p: [f64; 3], rpy: [f64; 3], axis: [f64; 3]) -> AxisLine {
        AxisLine {
            name: name.into(),
            frame: Frame {
                r: rpy_to_matrix(rpy[0], rpy[1], rpy[2]),
                p: Vector3::from(p),
            },
            axis: Vector3::from(axis).normalize(),
        }
    }

    fn check_frames(axes: &[AxisLine], fit: &Fit) {
        // every MDH frame's z is its axis, and its origin is on the axis
        let mut f = fit.base;
        for (i, a) in axes.iter().enumerate() {
            f = f.compose(&row_transform(&fit.rows[i], 0.0, false));
            assert!(
                (f.r - fit.frames[i].r).amax() < 1e-14 && (f.p - fit.frames[i].p).amax() < 1e-14
            );
            let u = a.frame.r * a.axis;
            assert!((f.r.column(2) - u).amax() < 1e-12, "axis {i}");
            let w = f.p - a.frame.p;
            assert!((w - u * u.dot(&w)).amax() < 1e-12, "origin {i}");
        }
    }

    #[test]
    fn a_vertical_first_axis_gives_an_identity_base_and_the_textbook_rows() {
        // a UR-like arm: z up, then three parallel y axes, then z, then y
        let axes = [
            line("j1", [0.0, 0.0, 0.1], [0.0; 3], [0.0, 0.0, 1.0]),
            line("j2", [0.0, 0.1, 0.1], [0.0; 3], [0.0, 1.0, 0.0]),
            line("j3", [0.0, 0.0, 0.5], [0.0; 3], [0.0, 1.0, 0.0]),
            line("j4", [0.0, 0.0, 0.9], [0.0; 3], [0.0, 1.0, 0.0]),
        ];
        let tip = Frame {
            r: Matrix3::identity(),
            p: Vector3::new(0.0, 0.0, 1.0),
        };
        let fit = fit(&axes, &tip);
        check_frames(&axes, &fit);
        assert_eq!(fit.base, Frame::identity());
        assert_eq!(
            fit.rows[0],
            Row {
                alpha: 0.0,
                a: 0.0,
                d: 0.1,
                theta: 0.0
            }
        );
        // j1 and j2 intersect at (0, 0, 0.1): a_1 = 0, alpha_1 = -90 deg (x_1 = z1 x y = -x flips to +x)
        assert_eq!(fit.rows[1].a, 0.0);
        assert_eq!(fit.rows[1].alpha, -FRAC_PI_2);
        assert!((fit.rows[2].a - 0.4).abs() < 1e-15 && fit.rows[2].alpha == 0.0);
        assert!(fit.notes.is_empty());
    }

    #[test]
    fn skew_axes_get_their_common_normal() {
        // z1 along z through the origin, z2 along x at height 0.3 and y offset 0.2: skew, a_1 = 0.2
        let axes = [
            line("j1", [0.0, 0.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0]),
            line("j2", [0.7, 0.2, 0.3], [0.0; 3], [1.0, 0.0, 0.0]),
        ];
        let tip = Frame::identity();
        let f = fit(&axes, &tip);
        check_frames(&axes, &f);
        assert!((f.rows[1].a - 0.2).abs() < 1e-15);
        assert!((f.rows[0].d - 0.3).abs() < 1e-15);
        assert!((f.rows[1].alpha.abs() - FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn nearly_parallel_axes_are_made_parallel_with_a_note() {
        let axes = [
            line("j1", [0.0, 0.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0]),
            line("j2", [0.0, 0.0, 0.4], [0.0; 3], [0.0, 1.0, 1e-8]),
        ];
        let f = fit(&axes, &Frame::identity());
        assert_eq!(f.rows[1].alpha, 0.0);
        assert!((f.rows[1].a - 0.4).abs() < 1e-15);
        assert_eq!(f.notes.len(), 1);
        assert!(
            f.notes[0].contains("parallel within 1.0e-8 rad"),
            "{}",
            f.notes[0]
        );
    }

    #[test]
    fn a_tilted_first_axis_goes_into_the_base() {
        let axes = [
            line("j1", [0.1, 0.2, 0.3], [0.3, 0.2, 0.1], [0.0, 0.0, 1.0]),
            line("j2", [0.1, 0.2, 0.5], [0.3, 0.2, 0.1], [0.0, 1.0, 0.0]),
        ];
        let f = fit(&axes, &Frame::identity());
        check_frames(&axes, &f);
        assert_eq!(
            f.rows[0],
            Row {
                alpha: 0.0,
                a: 0.0,
                d: 0.0,
                theta: 0.0
            }
        );
        assert_eq!(f.base, f.frames[0]);
    }

    #[test]
    fn frames_that_are_mdh_already_are_kept() {
        // URDF joint frames built from an MDH table (a base offset, odd twists and offsets, a
        // right angle given with rounding): native_fit returns the table
        let table = [
            Row {
                alpha: 0.0,
                a: 0.0,
                d: 0.3,
                theta: 0.2,
            },
            Row {
                alpha: -FRAC_PI_2 + 1e-15,
                a: 0.05,
                d: -0.02,
                theta: -1.1,
            },
            Row {
                alpha: 0.7,
                a: 0.4,
                d: 0.0,
                theta: PI,
            },
            Row {
                alpha: FRAC_PI_2,
                a: 0.0,
                d: 0.35,
                theta: 0.0,
            },
        ];
        let parent = Frame {
            r: rpy_to_matrix(0.1, -0.2, 0.3),
            p: Vector3::new(0.5, 0.1, -0.2),
        };
        let mut f = parent;
        let axes: Vec<AxisLine> = table
            .iter()
            .enumerate()
            .map(|(i, row)| {
                f = f.compose(&row_transform(row, 0.0, false));
                AxisLine {
                    name: format!("j{i}"),
                    frame: f,
                    axis: Vector3::z(),
                }
            })
            .collect();
        let got = native_fit(&axes, &parent).unwrap();
        assert_eq!(got.base, parent);
        for (g, w) in got.rows.iter().zip(&table) {
            assert!(
                (g.alpha - w.alpha).abs() < 1e-14 && (g.theta - w.theta).abs() < 1e-14,
                "{g:?} {w:?}"
            );
            assert!(
                (g.a - w.a).abs() < 1e-15 && (g.d - w.d).abs() < 1e-15,
                "{g:?} {w:?}"
            );
        }
        assert_eq!(got.rows[1].alpha, -FRAC_PI_2, "snapped");
        // an axis other than +z, or an origin off the MDH form, is not native
        let mut bent = axes.clone();
        bent[2].axis = Vector3::y();
        assert!(native_fit(&bent, &parent).is_none());
        let mut shifted = axes.clone();
        let sideways = shifted[1].frame.r * Vector3::new(0.0, 0.01, 0.0);
        shifted[2].frame.p += sideways;
        assert!(native_fit(&shifted, &parent).is_none());
    }

    #[test]
    fn snapping() {
        assert_eq!(snap_angle(FRAC_PI_2 + 1e-15), FRAC_PI_2);
        assert_eq!(snap_angle(-PI), PI);
        assert_eq!(snap_angle(3.0 * PI), PI);
        assert_eq!(snap_angle(1e-14), 0.0);
        assert_eq!(snap_angle(0.3), 0.3);
        assert_eq!(snap_len(-5e-14), 0.0);
    }
}
