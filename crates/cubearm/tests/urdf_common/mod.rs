//! A second, independent reading of a URDF for the import tests: the tree, its forward
//! kinematics (product of joint origins and joint motions, no MDH), link bodies and collision
//! shapes in the world frame. Written plainly from the URDF spec, sharing no code with
//! `cubearm::urdf`.
#![allow(dead_code)]

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use std::collections::HashMap;
use std::path::PathBuf;

/// A rigid transform.
#[derive(Debug, Clone, Copy)]
pub struct Tf {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Tf {
    pub fn id() -> Tf {
        Tf {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }
    pub fn mul(&self, o: &Tf) -> Tf {
        Tf {
            r: self.r * o.r,
            p: self.r * o.p + self.p,
        }
    }
}

fn nums(s: Option<&str>, default: [f64; 3]) -> Vector3<f64> {
    match s {
        None => Vector3::from(default),
        Some(t) => {
            let v: Vec<f64> = t.split_whitespace().map(|x| x.parse().unwrap()).collect();
            Vector3::new(v[0], v[1], v[2])
        }
    }
}

/// URDF rpy: `Rz(yaw) Ry(pitch) Rx(roll)`, by nalgebra's Euler angles.
fn origin_of(n: Option<roxmltree::Node>) -> Tf {
    let Some(o) = n else { return Tf::id() };
    let xyz = nums(o.attribute("xyz"), [0.0; 3]);
    let rpy = nums(o.attribute("rpy"), [0.0; 3]);
    Tf {
        r: Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z).into_inner(),
        p: xyz,
    }
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name(tag))
}

#[derive(Debug, Clone)]
pub struct Body {
    pub mass: f64,
    pub com: Vector3<f64>,
    /// About the COM, in link axes.
    pub inertia: Matrix3<f64>,
}

#[derive(Debug, Clone)]
pub enum Shape {
    Box(Vector3<f64>),
    Cylinder(f64, f64),
    Sphere(f64),
    Mesh(String, Vector3<f64>),
}

#[derive(Debug, Clone)]
pub struct Link {
    pub name: String,
    pub body: Option<Body>,
    pub shapes: Vec<(Tf, Shape)>,
}

#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    pub kind: String,
    pub parent: String,
    pub child: String,
    pub origin: Tf,
    pub axis: Vector3<f64>,
}

pub struct Urdf {
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
}

impl Urdf {
    pub fn read(text: &str) -> Urdf {
        let doc = roxmltree::Document::parse(text).unwrap();
        let root = doc.root_element();
        let mut links = Vec::new();
        let mut joints = Vec::new();
        for e in root.children().filter(|c| c.is_element()) {
            if e.has_tag_name("link") {
                let body = child(e, "inertial").map(|i| {
                    let o = origin_of(child(i, "origin"));
                    let t = child(i, "inertia").unwrap();
                    let g = |k: &str| t.attribute(k).unwrap().trim().parse::<f64>().unwrap();
                    let local = Matrix3::new(
                        g("ixx"),
                        g("ixy"),
                        g("ixz"),
                        g("ixy"),
                        g("iyy"),
                        g("iyz"),
                        g("ixz"),
                        g("iyz"),
                        g("izz"),
                    );
                    Body {
                        mass: child(i, "mass")
                            .unwrap()
                            .attribute("value")
                            .unwrap()
                            .trim()
                            .parse()
                            .unwrap(),
                        com: o.p,
                        inertia: o.r * local * o.r.transpose(),
                    }
                });
                let mut shapes = Vec::new();
                for c in e.children().filter(|c| c.has_tag_name("collision")) {
                    let o = origin_of(child(c, "origin"));
                    let g = child(c, "geometry").unwrap();
                    let s = g.children().find(|x| x.is_element()).unwrap();
                    let f = |k: &str| s.attribute(k).unwrap().trim().parse::<f64>().unwrap();
                    let shape = match s.tag_name().name() {
                        "box" => Shape::Box(nums(s.attribute("size"), [0.0; 3])),
                        "cylinder" => Shape::Cylinder(f("radius"), f("length")),
                        "sphere" => Shape::Sphere(f("radius")),
                        "mesh" => Shape::Mesh(
                            s.attribute("filename").unwrap().to_string(),
                            nums(s.attribute("scale"), [1.0; 3]),
                        ),
                        other => panic!("shape {other}"),
                    };
                    shapes.push((o, shape));
                }
                links.push(Link {
                    name: e.attribute("name").unwrap().to_string(),
                    body,
                    shapes,
                });
            } else if e.has_tag_name("joint") {
                let axis = nums(
                    child(e, "axis").and_then(|a| a.attribute("xyz")),
                    [1.0, 0.0, 0.0],
                );
                joints.push(Joint {
                    name: e.attribute("name").unwrap().to_string(),
                    kind: e.attribute("type").unwrap().to_string(),
                    parent: child(e, "parent")
                        .unwrap()
                        .attribute("link")
                        .unwrap()
                        .to_string(),
                    child: child(e, "child")
                        .unwrap()
                        .attribute("link")
                        .unwrap()
                        .to_string(),
                    origin: origin_of(child(e, "origin")),
                    axis: axis.normalize(),
                });
            }
        }
        Urdf { links, joints }
    }

    /// World (base link) poses of every link below `base`, with joint values from `values`
    /// (missing: 0).
    pub fn poses(&self, base: &str, values: &HashMap<String, f64>) -> HashMap<String, Tf> {
        let mut out = HashMap::new();
        out.insert(base.to_string(), Tf::id());
        let mut stack = vec![base.to_string()];
        while let Some(l) = stack.pop() {
            let here = out[&l];
            for j in self.joints.iter().filter(|j| j.parent == l) {
                let v = values.get(&j.name).copied().unwrap_or(0.0);
                let motion = match j.kind.as_str() {
                    "revolute" | "continuous" => Tf {
                        r: Rotation3::from_axis_angle(&Unit::new_normalize(j.axis), v).into_inner(),
                        p: Vector3::zeros(),
                    },
                    "prismatic" => Tf {
                        r: Matrix3::identity(),
                        p: j.axis * v,
                    },
                    _ => Tf::id(),
                };
                out.insert(j.child.clone(), here.mul(&j.origin).mul(&motion));
                stack.push(j.child.clone());
            }
        }
        out
    }

    /// The joints from `base` down to `tip`.
    pub fn path(&self, base: &str, tip: &str) -> Vec<&Joint> {
        let mut out = Vec::new();
        let mut l = tip.to_string();
        while l != base {
            let j = self.joints.iter().find(|j| j.child == l).unwrap();
            out.push(j);
            l = j.parent.clone();
        }
        out.reverse();
        out
    }

    pub fn link(&self, name: &str) -> &Link {
        self.links.iter().find(|l| l.name == name).unwrap()
    }
}

/// Mass, first moment and second moment about the world origin of a body at `pose`: the
/// spatial inertia in the world frame, as (m, m c, J) with `J = sum m (|r|^2 I - r r^T)`.
pub fn world_spatial(
    mass: f64,
    com: &Vector3<f64>,
    inertia: &Matrix3<f64>,
    pose: &Tf,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let c = pose.r * com + pose.p;
    let i = pose.r * inertia * pose.r.transpose();
    let j = i + mass * (Matrix3::identity() * c.dot(&c) - c * c.transpose());
    (mass, c * mass, j)
}

/// The robots directory of the `example-robot-data` wheel: `$EXAMPLE_ROBOT_DATA`, or found
/// in `python3`'s site-packages. Panics when neither exists: the peer data must be there.
pub fn example_robot_data() -> PathBuf {
    static ROOT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    ROOT.get_or_init(find_example_robot_data).clone()
}

fn find_example_robot_data() -> PathBuf {
    if let Ok(p) = std::env::var("EXAMPLE_ROBOT_DATA") {
        return PathBuf::from(p);
    }
    let out = std::process::Command::new("python3")
        .args([
            "-c",
            // a venv with --system-site-packages sees the wheel in the base interpreter's site
            "import site, sysconfig; print('\\n'.join([sysconfig.get_paths()['purelib'], *site.getsitepackages()]))",
        ])
        .output()
        .expect("python3 runs");
    let sites = String::from_utf8(out.stdout).unwrap();
    let found = sites
        .lines()
        .map(|s| PathBuf::from(s.trim()).join("cmeel.prefix/share/example-robot-data/robots"))
        .find(|p| p.is_dir());
    found.unwrap_or_else(|| {
        panic!(
            "example-robot-data not found in {sites:?} (pip install example-robot-data, or set EXAMPLE_ROBOT_DATA)"
        )
    })
}

/// A small deterministic generator (xorshift64*), uniform in [0, 1).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}
