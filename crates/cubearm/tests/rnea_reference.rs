//! The fast RNEA (planar MDH rotations, origin inertias, four-lane batches) against the
//! textbook recursion it replaced, kept here verbatim as the reference: generic 3x3 products
//! with `mdh_transform`, link inertia about the centre of mass.
use cubearm::dynamics::{rnea_batch, rnea_batch_with, rnea_with};
use cubearm::kinematics::mdh_transform;
use cubearm::model::{Inertial, MdhRow};
use cubearm::{Robot, DOF};
use nalgebra::{Matrix3, Vector3};

/// Craig's recursion (eqs. 6.45-6.53) over the robot's public fields: the implementation before
/// the fast one, unchanged but for link 6's payload, merged here.
fn reference(
    robot: &Robot,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
    with_gravity: bool,
    with_friction: bool,
) -> [f64; DOF] {
    let link6 = robot.joints[DOF - 1].link;
    let link6_with_payload = robot.payload.map_or(link6, |p| link6.combine(&p));
    let body = |i: usize| -> Inertial {
        if i == DOF - 1 {
            link6_with_payload
        } else {
            robot.joints[i].link
        }
    };
    let z = Vector3::z();
    let mut rot = [Matrix3::zeros(); DOF];
    let mut pos = [Vector3::zeros(); DOF];
    let mut force = [Vector3::zeros(); DOF];
    let mut moment = [Vector3::zeros(); DOF];
    let mut w = Vector3::zeros();
    let mut wd = Vector3::zeros();
    let mut vd = if with_gravity {
        -robot.gravity
    } else {
        Vector3::zeros()
    };
    for i in 0..DOF {
        let t = mdh_transform(&robot.joints[i].mdh, q[i]);
        let rt = t.r.transpose();
        vd = rt * (wd.cross(&t.p) + w.cross(&w.cross(&t.p)) + vd);
        let w_parent = rt * w;
        w = w_parent + z * qd[i];
        wd = rt * wd + w_parent.cross(&(z * qd[i])) + z * qdd[i];
        let b = body(i);
        let vdc = wd.cross(&b.com) + w.cross(&w.cross(&b.com)) + vd;
        force[i] = b.mass * vdc;
        moment[i] = b.inertia * wd + w.cross(&(b.inertia * w));
        rot[i] = t.r;
        pos[i] = t.p;
    }
    let mut tau = [0.0; DOF];
    let mut f = Vector3::zeros();
    let mut n = Vector3::zeros();
    for i in (0..DOF).rev() {
        let b = body(i);
        let (f_child, n_child) = if i + 1 < DOF {
            (
                rot[i + 1] * f,
                rot[i + 1] * n + pos[i + 1].cross(&(rot[i + 1] * f)),
            )
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        n = moment[i] + n_child + b.com.cross(&force[i]);
        f = f_child + force[i];
        tau[i] = n.z;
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

/// The built-in arms, one with a payload, and one with everything the fast path special-cases
/// made general: a tilted base row (alpha 25 deg, a and d non-zero), alpha 180 deg at joint 3,
/// angle offsets, full inertia tensors, friction and a tilted gravity vector.
fn robots() -> Vec<Robot> {
    let pc = Robot::powercube6();
    let payload = Inertial {
        mass: 0.8,
        com: Vector3::new(0.01, -0.02, 0.06),
        inertia: Matrix3::from_diagonal(&Vector3::new(2e-3, 3e-3, 1.5e-3)),
    };
    let mut joints = pc.joints.clone();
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
    let general = Robot::new(
        "general".into(),
        "powercube6 made general".into(),
        joints,
        Vector3::new(0.8, -1.2, -9.7),
        Some(payload),
        Vec::new(),
        "test",
    )
    .expect("a valid robot");
    vec![
        pc.clone(),
        Robot::puma560(),
        pc.with_payload(payload).unwrap(),
        general,
    ]
}

/// `n` states from a 64-bit LCG: angles in +-2 pi, velocities in +-3 rad/s, accelerations in
/// +-10 rad/s^2, with a few exact zeros (the friction sign's case).
fn states(n: usize, seed: u64) -> Vec<[[f64; DOF]; 3]> {
    let mut s = seed;
    let mut unit = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    (0..n)
        .map(|k| {
            let mut x = [[0.0; DOF]; 3];
            for (row, scale) in x.iter_mut().zip([std::f64::consts::TAU, 3.0, 10.0]) {
                for v in row.iter_mut() {
                    *v = scale * unit();
                }
            }
            if k % 7 == 0 {
                x[1][k % DOF] = 0.0;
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
        for [q, qd, qdd] in states(2000, 7) {
            for (g, f) in SWITCHES {
                let fast = rnea_with(&r, &q, &qd, &qdd, g, f);
                let slow = reference(&r, &q, &qd, &qdd, g, f);
                for i in 0..DOF {
                    let e = (fast[i] - slow[i]).abs();
                    worst = worst.max(e);
                    assert!(
                        e < 1e-10,
                        "{} joint {i}: {} vs {} at q {q:?} qd {qd:?} qdd {qdd:?}",
                        r.name,
                        fast[i],
                        slow[i]
                    );
                }
            }
        }
    }
    // the two differ by rounding only (torques up to ~100 N m here)
    assert!(worst < 1e-12, "worst difference {worst:e} N m");
}

#[test]
fn batch_is_bit_for_bit_the_single_calls() {
    for r in robots() {
        // lengths around the four-lane blocks, and a long one
        for n in (0..=9).chain([1001]) {
            let st = states(n, 11 + n as u64);
            let flat = |k: usize| -> Vec<f64> { st.iter().flat_map(|s| s[k]).collect() };
            let (q, qd, qdd) = (flat(0), flat(1), flat(2));
            for (g, f) in SWITCHES {
                let mut tau = vec![f64::NAN; n * DOF];
                rnea_batch_with(&r, &q, &qd, &qdd, g, f, &mut tau);
                for (k, [q, qd, qdd]) in st.iter().enumerate() {
                    let one = rnea_with(&r, q, qd, qdd, g, f);
                    for i in 0..DOF {
                        assert_eq!(
                            tau[k * DOF + i].to_bits(),
                            one[i].to_bits(),
                            "{} n {n} state {k} joint {i}",
                            r.name
                        );
                    }
                }
            }
            let mut tau = vec![0.0; n * DOF];
            rnea_batch(&r, &q, &qd, &qdd, &mut tau);
            for (k, [q, qd, qdd]) in st.iter().enumerate() {
                assert_eq!(
                    tau[k * DOF..(k + 1) * DOF],
                    rnea_with(&r, q, qd, qdd, true, true)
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
