//! The fast RNEA (planar MDH rotations, origin inertias, four-lane batches) against the
//! textbook recursion it replaced, kept here verbatim as the reference: generic 3x3 products
//! with `mdh_transform`, link inertia about the centre of mass.
use cubearm::dynamics::{rnea_batch, rnea_batch_with, rnea_with};
use cubearm::kinematics::mdh_transform;
use cubearm::model::{Inertial, JointKind, MdhRow, Model};
use cubearm::Robot;
use nalgebra::{Matrix3, Vector3};

mod arms;

/// Craig's recursion (eqs. 6.45-6.53) over the robot's public fields: the implementation before
/// the fast one, unchanged but for the last link's payload, merged here, the base frame's
/// rotation of gravity, and prismatic joints (their variable adds to `d`, the link's
/// acceleration gains `2 w x qd z + qdd z`, the joint takes the force's z).
fn reference(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
    with_friction: bool,
) -> Vec<f64> {
    let n = robot.dof();
    let last = robot.joints[n - 1].link;
    let last_with_payload = robot.payload.map_or(last, |p| last.combine(&p));
    let body = |i: usize| -> Inertial {
        if i == n - 1 {
            last_with_payload
        } else {
            robot.joints[i].link
        }
    };
    let z = Vector3::z();
    let mut rot = vec![Matrix3::zeros(); n];
    let mut pos = vec![Vector3::zeros(); n];
    let mut force = vec![Vector3::zeros(); n];
    let mut moment = vec![Vector3::zeros(); n];
    let mut w = Vector3::zeros();
    let mut wd = Vector3::zeros();
    let mut vd = if with_gravity {
        -(robot.base.r.transpose() * robot.gravity)
    } else {
        Vector3::zeros()
    };
    for i in 0..n {
        let joint = &robot.joints[i];
        let t = mdh_transform(&joint.mdh, joint.kind, q[i]);
        let rt = t.r.transpose();
        vd = rt * (wd.cross(&t.p) + w.cross(&w.cross(&t.p)) + vd);
        let w_parent = rt * w;
        if joint.kind == JointKind::Prismatic {
            w = w_parent;
            wd = rt * wd;
            vd += 2.0 * w.cross(&(z * qd[i])) + z * qdd[i];
        } else {
            w = w_parent + z * qd[i];
            wd = rt * wd + w_parent.cross(&(z * qd[i])) + z * qdd[i];
        }
        let b = body(i);
        let vdc = wd.cross(&b.com) + w.cross(&w.cross(&b.com)) + vd;
        force[i] = b.mass * vdc;
        moment[i] = b.inertia * wd + w.cross(&(b.inertia * w));
        rot[i] = t.r;
        pos[i] = t.p;
    }
    let mut tau = vec![0.0; n];
    let mut f = Vector3::zeros();
    let mut nm = Vector3::zeros();
    for i in (0..n).rev() {
        let b = body(i);
        let (f_child, n_child) = if i + 1 < n {
            (
                rot[i + 1] * f,
                rot[i + 1] * nm + pos[i + 1].cross(&(rot[i + 1] * f)),
            )
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        nm = moment[i] + n_child + b.com.cross(&force[i]);
        f = f_child + force[i];
        tau[i] = if robot.joints[i].kind == JointKind::Prismatic {
            f.z
        } else {
            nm.z
        };
        if with_friction {
            let fr = &robot.joints[i].friction;
            let sign = if qd[i] > 0.0 {
                1.0
            } else if qd[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            tau[i] += fr.viscous * qd[i] + fr.coulomb * sign;
        }
    }
    tau
}

/// The built-in arms, one with a payload, one with everything the fast path special-cases
/// made general (a tilted base row (alpha 25 deg, a and d non-zero), alpha 180 deg at joint 3,
/// angle offsets, full inertia tensors, friction, a tilted gravity vector and a rotated base),
/// the test arms of `tests/robots/` (1 to 10 joints, prismatic ones, base and tool frames), and
/// random arms of 1 to 10 joints.
fn robots() -> Vec<Robot> {
    let pc = Robot::powercube6();
    let payload = Inertial {
        mass: 0.8,
        com: Vector3::new(0.01, -0.02, 0.06),
        inertia: Matrix3::from_diagonal(&Vector3::new(2e-3, 3e-3, 1.5e-3)),
    };
    let mut general: Model = pc.model().clone();
    general.name = "general".into();
    general.payload = Some(payload);
    general.gravity = Vector3::new(0.8, -1.2, -9.7);
    general.base = cubearm::Frame::from_xyz_rpy([0.1, 0.2, 0.3], [0.4, -0.3, 1.0]);
    let joints = &mut general.joints;
    joints[0].mdh = MdhRow::new(25f64.to_radians(), 0.05, 0.3, 0.2);
    joints[2].mdh = MdhRow::new(std::f64::consts::PI, joints[2].mdh.a, 0.04, -0.4);
    for (k, j) in joints.iter_mut().enumerate() {
        let r = j.mdh;
        if k != 0 && k != 2 {
            j.mdh = MdhRow::new(r.alpha, r.a, r.d, 0.1 * k as f64 - 0.2);
        }
        let i = j.link.inertia;
        let off = 0.1 * i[(0, 0)].min(i[(1, 1)]).min(i[(2, 2)]);
        j.link.inertia =
            i + Matrix3::new(0.0, off, -off, off, 0.0, 0.5 * off, -off, 0.5 * off, 0.0);
        j.friction.viscous = 0.3 + 0.1 * k as f64;
        j.friction.coulomb = 0.5 + 0.2 * k as f64;
    }
    let mut out = vec![
        pc.clone(),
        Robot::puma560(),
        pc.with_payload(payload).unwrap(),
        Robot::new(general).expect("a valid robot"),
    ];
    out.extend(arms::test_arms());
    for dof in 1..=10 {
        out.push(arms::random_arm(dof, 100 + dof as u64));
    }
    out
}

/// `n` states of `dof` joints from a 64-bit LCG: joint values in +-2 pi (rad, or m for a
/// slide), velocities in +-3, accelerations in +-10, with a few exact zeros (the friction
/// sign's case).
fn states(dof: usize, n: usize, seed: u64) -> Vec<[Vec<f64>; 3]> {
    let mut s = seed;
    let mut unit = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    (0..n)
        .map(|k| {
            let mut x = [vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]];
            for (row, scale) in x.iter_mut().zip([std::f64::consts::TAU, 3.0, 10.0]) {
                for v in row.iter_mut() {
                    *v = scale * unit();
                }
            }
            if k % 7 == 0 {
                x[1][k % dof] = 0.0;
            }
            x
        })
        .collect()
}

const SWITCHES: [(bool, bool); 4] = [(true, true), (true, false), (false, true), (false, false)];

#[test]
fn fast_rnea_equals_the_reference() {
    let mut worst = 0.0f64;
    for r in robots() {
        for [q, qd, qdd] in states(r.dof(), 2000, 7) {
            for (g, f) in SWITCHES {
                let fast = rnea_with(&r, &q, &qd, &qdd, g, f);
                let slow = reference(&r, &q, &qd, &qdd, g, f);
                let scale = slow.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for i in 0..r.dof() {
                    let e = (fast[i] - slow[i]).abs() / scale;
                    worst = worst.max(e);
                    assert!(
                        e < 1e-12,
                        "{} joint {i}: {} vs {} at q {q:?} qd {qd:?} qdd {qdd:?}",
                        r.name,
                        fast[i],
                        slow[i]
                    );
                }
            }
        }
    }
    // the two differ by rounding only
    assert!(worst < 1e-13, "worst relative difference {worst:e}");
}

#[test]
fn batch_is_bit_for_bit_the_single_calls() {
    for r in robots() {
        // lengths around the four-lane blocks, and a long one
        let dof = r.dof();
        for n in (0..=9).chain([1001]) {
            let st = states(dof, n, 11 + n as u64);
            let flat = |k: usize| -> Vec<f64> { st.iter().flat_map(|s| s[k].clone()).collect() };
            let (q, qd, qdd) = (flat(0), flat(1), flat(2));
            for (g, f) in SWITCHES {
                let mut tau = vec![f64::NAN; n * dof];
                rnea_batch_with(&r, &q, &qd, &qdd, g, f, &mut tau);
                for (k, [q, qd, qdd]) in st.iter().enumerate() {
                    let one = rnea_with(&r, q, qd, qdd, g, f);
                    for i in 0..dof {
                        assert_eq!(
                            tau[k * dof + i].to_bits(),
                            one[i].to_bits(),
                            "{} n {n} state {k} joint {i}",
                            r.name
                        );
                    }
                }
            }
            let mut tau = vec![0.0; n * dof];
            rnea_batch(&r, &q, &qd, &qdd, &mut tau);
            for (k, [q, qd, qdd]) in st.iter().enumerate() {
                assert_eq!(
                    tau[k * dof..(k + 1) * dof],
                    rnea_with(&r, q, qd, qdd, true, true)[..]
                );
            }
        }
    }
}

#[test]
#[should_panic(expected = "same length")]
fn batch_rejects_ragged_slices() {
    let r = Robot::powercube6();
    let mut tau = [0.0; 12];
    rnea_batch(&r, &[0.0; 12], &[0.0; 12], &[0.0; 6], &mut tau);
}
