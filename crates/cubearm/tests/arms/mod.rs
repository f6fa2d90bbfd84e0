//! Arms for the tests beyond the built-in ones: the robot files of `tests/robots/` (1, 4, 6, 7
//! and 10 joints, prismatic and continuous joints, base and tool frames) and random arms of any
//! number of joints (valid by construction).
#![allow(dead_code)]

use cubearm::model::{Friction, Inertial, Joint, JointKind, JointLimits, MdhRow, Model};
use cubearm::{Frame, Robot};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// The names of the test robot files (without `.toml`).
pub const TEST_ARMS: [&str; 6] = [
    "pendulum",
    "scara4",
    "ur5",
    "puma_ceiling",
    "panda",
    "snake10",
];

/// The path of a test robot file.
pub fn path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/robots")
        .join(format!("{name}.toml"))
}

/// One test arm by name.
pub fn test_arm(name: &str) -> Robot {
    Robot::from_file(&path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Every test arm.
pub fn test_arms() -> Vec<Robot> {
    TEST_ARMS.iter().map(|n| test_arm(n)).collect()
}

/// A small deterministic generator (64-bit LCG, Knuth's MMIX constants).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// A random rigid body: mass 0.2 to 5 kg, centre of mass within 0.2 m, principal moments that
/// meet the triangle inequality (those of a box), turned by a random rotation.
fn body(g: &mut Lcg) -> Inertial {
    let mass = g.uniform(0.2, 5.0);
    let (a, b, c) = (
        g.uniform(0.02, 0.3),
        g.uniform(0.02, 0.3),
        g.uniform(0.02, 0.3),
    );
    let k = mass / 12.0;
    let d = Matrix3::from_diagonal(&Vector3::new(
        k * (b * b + c * c),
        k * (a * a + c * c),
        k * (a * a + b * b),
    ));
    let r = Rotation3::from_euler_angles(
        g.uniform(-3.0, 3.0),
        g.uniform(-1.5, 1.5),
        g.uniform(-3.0, 3.0),
    );
    let inertia = r.matrix() * d * r.matrix().transpose();
    Inertial {
        mass,
        com: Vector3::new(
            g.uniform(-0.2, 0.2),
            g.uniform(-0.2, 0.2),
            g.uniform(-0.2, 0.2),
        ),
        inertia: 0.5 * (inertia + inertia.transpose()),
    }
}

/// A random valid arm of `dof` joints: twists of 0, +-90 deg or any angle, offsets up to 0.4 m,
/// every fourth joint (on average) prismatic, random bodies, friction, base and tool frames,
/// gravity, a payload.
pub fn random_model(dof: usize, seed: u64) -> Model {
    let mut g = Lcg(seed);
    let joints = (0..dof)
        .map(|i| {
            let alpha = match (g.unit() * 4.0) as usize {
                0 => 0.0,
                1 => std::f64::consts::FRAC_PI_2,
                2 => -std::f64::consts::FRAC_PI_2,
                _ => g.uniform(-3.0, 3.0),
            };
            let prismatic = g.unit() < 0.25;
            let mdh = MdhRow::new(
                alpha,
                g.uniform(-0.4, 0.4),
                g.uniform(-0.4, 0.4),
                g.uniform(-1.0, 1.0),
            );
            let (q_min, q_max) = if prismatic {
                (g.uniform(-0.5, 0.0), g.uniform(0.1, 0.6))
            } else {
                (g.uniform(-3.0, -0.5), g.uniform(0.5, 3.0))
            };
            Joint {
                name: format!("j{}", i + 1),
                kind: if prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                mdh,
                limits: JointLimits {
                    q_min,
                    q_max,
                    velocity: g.uniform(0.5, 3.0),
                    acceleration: g.uniform(2.0, 20.0),
                    jerk: g.uniform(20.0, 200.0),
                    effort: g.uniform(10.0, 200.0),
                },
                motor: None,
                link: body(&mut g),
                friction: Friction {
                    viscous: g.uniform(0.0, 0.5),
                    coulomb: g.uniform(0.0, 0.5),
                },
                boxes: Vec::new(),
            }
        })
        .collect();
    let frame = |g: &mut Lcg| {
        Frame::from_xyz_rpy(
            [
                g.uniform(-0.5, 0.5),
                g.uniform(-0.5, 0.5),
                g.uniform(-0.5, 0.5),
            ],
            [
                g.uniform(-3.0, 3.0),
                g.uniform(-1.5, 1.5),
                g.uniform(-3.0, 3.0),
            ],
        )
    };
    let mut m = Model::new(&format!("random{dof}"), joints).expect("valid by construction");
    m.base = frame(&mut g);
    m.tool = frame(&mut g);
    m.gravity = Vector3::new(g.uniform(-2.0, 2.0), g.uniform(-2.0, 2.0), -9.81);
    m.payload = Some(body(&mut g));
    m.validate("random").expect("valid by construction");
    m
}

/// [`random_model`] as a robot.
pub fn random_arm(dof: usize, seed: u64) -> Robot {
    Robot::new(random_model(dof, seed)).expect("valid by construction")
}

/// Uniform joint values within the limits (a continuous joint within one turn).
pub fn random_q(r: &Model, g: &mut Lcg) -> Vec<f64> {
    r.joints
        .iter()
        .map(|j| {
            let l = &j.limits;
            if l.is_continuous() {
                g.uniform(-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                g.uniform(l.q_min, l.q_max)
            }
        })
        .collect()
}
