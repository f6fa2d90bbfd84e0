//! Arms of any length as MDH rows for the IK tests and benches: a chain implementing the
//! numerical solver's trait with a plain FK, and the published tables of a few arms.
#![allow(dead_code)]

use cubearm::ik::Chain;
use cubearm::kinematics::{mdh_transform, Frame};
use cubearm::model::{Joint, JointKind, JointLimits, MdhRow, Model};
use cubearm::Robot;
use nalgebra::{Matrix3, Vector3, Vector6};
use std::f64::consts::{FRAC_PI_2 as H, PI, TAU};

/// A serial chain of revolute joints: `base * T_1(q_1) ... T_n(q_n) * tool`.
#[derive(Debug, Clone)]
pub struct MdhChain {
    pub name: &'static str,
    pub rows: Vec<MdhRow>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub base: Frame,
    pub tool: Frame,
    /// Joints whose variable adds to `d` (m) instead of the angle.
    pub prismatic: Vec<bool>,
}

impl MdhChain {
    pub fn new(name: &'static str, rows: &[(f64, f64, f64, f64)], limits: &[(f64, f64)]) -> Self {
        MdhChain {
            name,
            rows: rows
                .iter()
                .map(|&(alpha, a, d, off)| MdhRow::new(alpha, a, d, off))
                .collect(),
            lo: limits.iter().map(|l| l.0).collect(),
            hi: limits.iter().map(|l| l.1).collect(),
            base: Frame::identity(),
            tool: Frame::identity(),
            prismatic: vec![false; rows.len()],
        }
    }

    pub fn with_tool(mut self, p: [f64; 3]) -> Self {
        self.tool.p = Vector3::from(p);
        self
    }

    pub fn fk(&self, q: &[f64]) -> Frame {
        let mut jac = vec![Vector6::zeros(); q.len()];
        self.pose_jacobian(q, &mut jac)
    }

    /// The pose of frame n (the flange) in frame 0 of the rows: what a closed form solves for.
    pub fn flange_in_frame0(&self, tool_pose: &Frame) -> Frame {
        self.base
            .inverse()
            .compose(tool_pose)
            .compose(&self.tool.inverse())
    }

    /// The same arm as a core [`Robot`] (kinematics only: unit velocity/effort limits, no
    /// masses), whose IK dispatch picks the class from the geometry.
    pub fn robot(&self) -> Robot {
        let joints = self
            .rows
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let limits = JointLimits {
                    q_min: self.lo[i],
                    q_max: self.hi[i],
                    velocity: 1.0,
                    acceleration: 1.0,
                    jerk: 1.0,
                    effort: 1.0,
                };
                let mut j = Joint::revolute(&format!("joint{}", i + 1), *row, limits);
                if self.prismatic[i] {
                    j.kind = JointKind::Prismatic;
                }
                j
            })
            .collect();
        let mut m = Model::new(self.name, joints).expect("a valid test arm");
        m.base = self.base;
        m.tool = self.tool;
        Robot::new(m).expect("a valid test arm")
    }

    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(v, (lo, hi))| v >= lo && v <= hi)
    }
}

impl Chain for MdhChain {
    fn dof(&self) -> usize {
        self.rows.len()
    }
    fn limits(&self, j: usize) -> (f64, f64) {
        (self.lo[j], self.hi[j])
    }
    fn periodic(&self, j: usize) -> bool {
        !self.prismatic[j]
    }
    fn pose_jacobian(&self, q: &[f64], jac: &mut [Vector6<f64>]) -> Frame {
        let mut acc = self.base;
        let mut axes = [(Vector3::zeros(), Vector3::zeros()); 16];
        for (i, row) in self.rows.iter().enumerate() {
            let kind = if self.prismatic[i] {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            };
            let t = mdh_transform(row, kind, q[i]);
            acc = acc.compose(&t);
            axes[i] = (acc.r.column(2).into_owned(), acc.p);
        }
        let tip = acc.compose(&self.tool);
        for (i, (z, o)) in axes[..q.len()].iter().enumerate() {
            jac[i] = if self.prismatic[i] {
                Vector6::new(z.x, z.y, z.z, 0.0, 0.0, 0.0)
            } else {
                let v = z.cross(&(tip.p - o));
                Vector6::new(v.x, v.y, v.z, z.x, z.y, z.z)
            };
        }
        tip
    }
    fn reach(&self) -> Option<(Vector3<f64>, f64)> {
        // frame 1's origin does not move with q1; every later link adds at most its offset
        let r0 = &self.rows[0];
        let o1 = self.base.p
            + self.base.r * Vector3::new(r0.a, -r0.sin_alpha * r0.d, r0.cos_alpha * r0.d);
        // (a prismatic joint's d ranges over its limits)
        let links: f64 = (1..self.rows.len())
            .map(|i| {
                let r = &self.rows[i];
                let d = if self.prismatic[i] {
                    (r.d + self.lo[i]).abs().max((r.d + self.hi[i]).abs())
                } else {
                    r.d.abs()
                };
                r.a.hypot(d)
            })
            .sum();
        Some((o1, links + self.tool.p.norm()))
    }
}

/// Franka Emika Panda: Craig's MDH from Franka's documentation; the flange 0.107 m along z7.
pub fn panda() -> MdhChain {
    MdhChain::new(
        "panda",
        &[
            (0.0, 0.0, 0.333, 0.0),
            (-H, 0.0, 0.0, 0.0),
            (H, 0.0, 0.316, 0.0),
            (H, 0.0825, 0.0, 0.0),
            (-H, -0.0825, 0.384, 0.0),
            (H, 0.0, 0.0, 0.0),
            (H, 0.088, 0.0, 0.0),
        ],
        &[
            (-2.8973, 2.8973),
            (-1.7628, 1.7628),
            (-2.8973, 2.8973),
            (-3.0718, -0.0698),
            (-2.8973, 2.8973),
            (-0.0175, 3.7525),
            (-2.8973, 2.8973),
        ],
    )
    .with_tool([0.0, 0.0, 0.107])
}

/// UFactory xArm7: MDH rows of its kinematic table (as in `example-robot-data`'s URDF, with
/// exact right angles) and the URDF's limits.
pub fn xarm7() -> MdhChain {
    MdhChain::new(
        "xarm7",
        &[
            (0.0, 0.0, 0.267, 0.0),
            (-H, 0.0, 0.0, 0.0),
            (H, 0.0, 0.293, 0.0),
            (H, 0.0525, 0.0, 0.0),
            (H, 0.0775, 0.3425, 0.0),
            (H, 0.0, 0.0, 0.0),
            (-H, 0.076, 0.097, 0.0),
        ],
        &[
            (-TAU, TAU),
            (-2.059, 2.0944),
            (-TAU, TAU),
            (-0.19198, 3.927),
            (-TAU, TAU),
            (-1.69297, PI),
            (-TAU, TAU),
        ],
    )
}

/// Universal Robots UR5: its published (standard) DH table as Craig's MDH rows, the URDF's
/// limits.
pub fn ur5() -> MdhChain {
    MdhChain::new(
        "ur5",
        &[
            (0.0, 0.0, 0.089159, 0.0),
            (H, 0.0, 0.0, 0.0),
            (0.0, -0.425, 0.0, 0.0),
            (0.0, -0.39225, 0.10915, 0.0),
            (H, 0.0, 0.09465, 0.0),
            (-H, 0.0, 0.0823, 0.0),
        ],
        &[
            (-TAU, TAU),
            (-TAU, TAU),
            (-PI, PI),
            (-TAU, TAU),
            (-TAU, TAU),
            (-TAU, TAU),
        ],
    )
}

/// Unitree Z1: MDH rows of `example-robot-data`'s URDF (joints 2-4 parallel, a non-spherical
/// wrist: a three-parallel-axes arm with a_4 = 0.07 m), the tool at the gripper stator.
pub fn z1() -> MdhChain {
    MdhChain::new(
        "z1",
        &[
            (0.0, 0.0, 0.1035, 0.0),
            (-H, 0.0, 0.0, PI),
            (0.0, 0.35, 0.0, 0.057f64.atan2(-0.218)),
            (0.0, 0.218f64.hypot(0.057), 0.0, 0.057f64.atan2(0.218)),
            (H, 0.07, 0.0, H),
            (H, 0.0, 0.0492, 0.0),
        ],
        &[
            (-2.6179938779914944, 2.6179938779914944),
            (0.0, 2.9670597283903604),
            (-2.8797932657906435, 0.0),
            (-1.5184364492350666, 1.5184364492350666),
            (-1.3439035240356338, 1.3439035240356338),
            (-2.792526803190927, 2.792526803190927),
        ],
    )
    .with_tool([0.0, 0.0, 0.051])
}

/// The chain of an imported URDF arm: its MDH rows, kinds, limits (continuous joints unlimited),
/// base and tool frames.
pub fn of_imported(arm: &cubearm::urdf::import::ImportedArm, name: &'static str) -> MdhChain {
    use cubearm::urdf::import::JointKind as Kind;
    let mut c = MdhChain::new(name, &[], &[]);
    c.rows = arm.joints.iter().map(|j| j.mdh).collect();
    let limits: Vec<[f64; 2]> = arm
        .joints
        .iter()
        .map(|j| {
            j.position_limits
                .unwrap_or([f64::NEG_INFINITY, f64::INFINITY])
        })
        .collect();
    c.lo = limits.iter().map(|l| l[0]).collect();
    c.hi = limits.iter().map(|l| l[1]).collect();
    c.prismatic = arm
        .joints
        .iter()
        .map(|j| j.kind == Kind::Prismatic)
        .collect();
    c.base = arm.base;
    c.tool = arm.tool;
    c
}

/// The chain of a built-in 6-joint robot (its MDH rows and limits).
pub fn of_robot(r: &cubearm::Robot) -> MdhChain {
    let mut c = MdhChain::new("robot", &[], &[]);
    c.rows = r.joints.iter().map(|j| j.mdh).collect();
    c.lo = r.q_min().to_vec();
    c.hi = r.q_max().to_vec();
    c.prismatic = vec![false; 6];
    c
}

/// A deterministic generator (no extra crate).
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform within the chain's limits (within [-pi, pi] for an unlimited joint).
    pub fn q(&mut self, c: &MdhChain) -> Vec<f64> {
        (0..c.rows.len())
            .map(|j| {
                let (lo, hi) = if (c.hi[j] - c.lo[j]).is_finite() {
                    (c.lo[j], c.hi[j])
                } else {
                    (-PI, PI)
                };
                lo + self.next() * (hi - lo)
            })
            .collect()
    }
}

/// The middle of the joint box, 0 for an unlimited joint (a start that knows nothing of the
/// target).
pub fn middle(c: &MdhChain) -> Vec<f64> {
    c.lo.iter()
        .zip(&c.hi)
        .map(|(a, b)| {
            if (b - a).is_finite() {
                0.5 * (a + b)
            } else {
                0.0
            }
        })
        .collect()
}

/// A root of `f` in `[lo, hi]`, where `f` changes sign, by bisection to the last bit.
pub fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    assert!(
        f(lo).signum() != f(hi).signum(),
        "no sign change in [{lo}, {hi}]"
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == f(lo).signum() {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// Largest entry of the difference of two poses (m and rotation entries).
pub fn pose_error(a: &Frame, b: &Frame) -> f64 {
    (a.p - b.p).amax().max((a.r - b.r).amax())
}

pub fn rot_x(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
