//! The URDF elements cubearm reads, from the XML text, with errors naming element and line.
//!
//! Parsed with `roxmltree` rather than `urdf-rs`: urdf-rs 0.10 reads `xyz="1 q 2 3"` as
//! `[1, 2, 3]` (tokens that are not numbers are dropped), accepts `nan`, and reports a missing
//! attribute as "missing field `velocity`" without the joint or the line. roxmltree is a strict
//! XML parser that keeps positions (and is already mesh-loader's COLLADA parser), so every error
//! here names the element, its name attribute, the attribute and the line.
//!
//! Only what a serial-arm model needs is read: links (inertial, collision), joints (type,
//! origin, parent, child, axis, limit, dynamics, mimic), and the `<cubearm:robot>`,
//! `<cubearm:limits>`, `<cubearm:motor>` and `<cubearm:disable_collisions>` elements of cubearm's own export (namespace
//! [`CUBEARM_NS`]: values URDF has no element for). Other elements (visual, material, gazebo,
//! transmission, ros2_control, ...) are ignored, as URDF tools do.

use crate::error::{Error, Result};
use crate::kinematics::{rpy_to_matrix, Frame};
use crate::model::STANDARD_GRAVITY;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use roxmltree::Node;
use std::collections::HashMap;

/// The kind of a URDF joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum JointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
}

impl JointType {
    pub(crate) fn name(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
            JointType::Floating => "floating",
            JointType::Planar => "planar",
        }
    }

    /// Whether the joint has one variable (rad or m) along or about its axis.
    pub(crate) fn is_one_dof(self) -> bool {
        matches!(
            self,
            JointType::Revolute | JointType::Continuous | JointType::Prismatic
        )
    }
}

/// `<limit>`: every attribute optional here; what is required is decided by the chain.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Limit {
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub effort: Option<f64>,
    pub velocity: Option<f64>,
}

/// `<mimic joint multiplier offset>`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Mimic {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

/// One `<joint>`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct JointEl {
    pub name: String,
    pub line: u32,
    pub kind: JointType,
    /// Pose of the child link frame in the parent link frame at zero joint value.
    pub origin: Frame,
    pub parent: String,
    pub child: String,
    /// Unit axis in the joint (child) frame.
    pub axis: Vector3<f64>,
    pub limit: Option<Limit>,
    /// `<dynamics damping friction>`, zero when absent (N m s/rad or N s/m; N m or N).
    pub damping: f64,
    pub friction: f64,
    pub mimic: Option<Mimic>,
    /// `<cubearm:limits acceleration jerk>` (rad/s^2 or m/s^2, rad/s^3 or m/s^3), written by
    /// cubearm's export: the limits URDF has no attribute for.
    pub acceleration: Option<f64>,
    pub jerk: Option<f64>,
    /// `<cubearm:motor module max_current gear_ratio igap kb km>`, written by cubearm's export.
    pub motor: Option<crate::model::Motor>,
}

/// `<inertial>` in its link frame: mass, COM, inertia about the COM in the link's axes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct InertialEl {
    pub line: u32,
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Matrix3<f64>,
}

/// The shapes of `<geometry>`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Geometry {
    Box {
        size: Vector3<f64>,
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    Mesh {
        filename: String,
        scale: Vector3<f64>,
    },
}

/// One `<collision>`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CollisionEl {
    pub line: u32,
    pub origin: Frame,
    pub geometry: Geometry,
}

/// One `<link>`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LinkEl {
    pub name: String,
    pub line: u32,
    pub inertial: Option<InertialEl>,
    pub collisions: Vec<CollisionEl>,
}

/// The robot as read from the file, in document order.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Document {
    pub name: String,
    /// `<cubearm:robot description gravity>` (written by cubearm's export), if present.
    pub description: Option<String>,
    pub gravity: Option<Vector3<f64>>,
    pub links: Vec<LinkEl>,
    pub joints: Vec<JointEl>,
    /// `<cubearm:disable_collisions link1 link2 reason>` (written by cubearm's export).
    pub disabled: Vec<super::srdf::Disabled>,
}

/// Reads the document; `origin` names it in errors (the file name or `<string>`).
pub(crate) fn parse(text: &str, origin: &str) -> Result<Document> {
    let doc = roxmltree::Document::parse(text).map_err(|e| Error::Model {
        origin: origin.to_string(),
        key: "(XML)".into(),
        message: e.to_string(),
    })?;
    let r = Reader { doc: &doc, origin };
    let root = doc.root_element();
    if has_xacro(root) {
        return Err(r.err(
            root,
            "",
            "this is a xacro file; expand it first (`xacro ARM.urdf.xacro > ARM.urdf`)",
        ));
    }
    if root.tag_name().name() != "robot" {
        return Err(r.err(
            root,
            "",
            format!(
                "the root element must be <robot>, got <{}>",
                root.tag_name().name()
            ),
        ));
    }
    let version = root.attribute("version").unwrap_or("1.0");
    let quat_allowed = match version.trim() {
        "1.0" => false,
        "1.1" | "1.2" => true,
        v => return Err(r.err(root, "version", format!("unknown URDF version {v:?}"))),
    };
    let mut out = Document {
        name: root.attribute("name").unwrap_or("").to_string(),
        description: None,
        gravity: None,
        links: Vec::new(),
        joints: Vec::new(),
        disabled: super::srdf::disabled_in(&doc, root, Some(CUBEARM_NS), origin)?,
    };
    let mut link_lines: HashMap<String, u32> = HashMap::new();
    let mut joint_lines: HashMap<String, u32> = HashMap::new();
    for e in root.children().filter(Node::is_element) {
        match e.tag_name().name() {
            "link" => {
                let l = r.link(e, quat_allowed)?;
                if let Some(first) = link_lines.insert(l.name.clone(), l.line) {
                    return Err(r.err(
                        e,
                        "name",
                        format!("a link of this name is at line {first}"),
                    ));
                }
                out.links.push(l);
            }
            "joint" => {
                let j = r.joint(e, quat_allowed)?;
                if let Some(first) = joint_lines.insert(j.name.clone(), j.line) {
                    return Err(r.err(
                        e,
                        "name",
                        format!("a joint of this name is at line {first}"),
                    ));
                }
                out.joints.push(j);
            }
            "robot" if e.tag_name().namespace() == Some(CUBEARM_NS) => {
                out.description = e.attribute("description").map(str::to_string);
                out.gravity = Some(r.vec3(e, "gravity", Vector3::from(STANDARD_GRAVITY))?);
            }
            _ => {}
        }
    }
    Ok(out)
}

/// The XML namespace of cubearm's own elements in an exported URDF (`xmlns:cubearm`): values URDF
/// has no element for; other URDF readers ignore them.
pub(crate) const CUBEARM_NS: &str = "urn:cubearm:urdf";

/// Whether any element is in a xacro namespace (both URIs are in use).
fn has_xacro(root: Node) -> bool {
    root.descendants().any(|n| {
        n.is_element()
            && matches!(
                n.tag_name().namespace(),
                Some("http://www.ros.org/wiki/xacro" | "http://wiki.ros.org/xacro")
            )
    })
}

struct Reader<'a, 'i> {
    doc: &'a roxmltree::Document<'i>,
    origin: &'a str,
}

impl Reader<'_, '_> {
    fn line(&self, n: Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }

    /// An error at element `n`: key `line 12 <joint name="j1"> <limit> velocity`.
    fn err(&self, n: Node, attr: &str, message: impl Into<String>) -> Error {
        let mut path = Vec::new();
        let mut cur = Some(n);
        while let Some(c) = cur {
            if !c.is_element() || c.tag_name().name() == "robot" {
                break;
            }
            path.push(match c.attribute("name") {
                Some(name) if matches!(c.tag_name().name(), "link" | "joint") => {
                    format!("<{} name=\"{name}\">", c.tag_name().name())
                }
                _ => format!("<{}>", c.tag_name().name()),
            });
            cur = c.parent();
        }
        path.reverse();
        let mut key = format!("line {} {}", self.line(n), path.join(" "));
        if !attr.is_empty() {
            key.push(' ');
            key.push_str(attr);
        }
        Error::Model {
            origin: self.origin.to_string(),
            key: key.trim_end().to_string(),
            message: message.into(),
        }
    }

    fn attr<'n>(&self, n: Node<'n, '_>, name: &str) -> Result<&'n str> {
        n.attribute(name)
            .ok_or_else(|| self.err(n, name, "missing attribute"))
    }

    fn numbers<const N: usize>(&self, n: Node, name: &str, text: &str) -> Result<[f64; N]> {
        let mut out = [0.0; N];
        let mut count = 0;
        for tok in text.split_whitespace() {
            let v: f64 = tok
                .parse()
                .map_err(|_| self.err(n, name, format!("{tok:?} is not a number (in {text:?})")))?;
            if !v.is_finite() {
                return Err(self.err(n, name, format!("must be finite, got {tok} (in {text:?})")));
            }
            if count < N {
                out[count] = v;
            }
            count += 1;
        }
        if count != N {
            return Err(self.err(
                n,
                name,
                format!("expected {N} numbers, got {count} (in {text:?})"),
            ));
        }
        Ok(out)
    }

    fn number(&self, n: Node, name: &str) -> Result<f64> {
        let [v] = self.numbers::<1>(n, name, self.attr(n, name)?)?;
        Ok(v)
    }

    fn opt_number(&self, n: Node, name: &str) -> Result<Option<f64>> {
        match n.attribute(name) {
            None => Ok(None),
            Some(t) => Ok(Some(self.numbers::<1>(n, name, t)?[0])),
        }
    }

    fn vec3(&self, n: Node, name: &str, default: Vector3<f64>) -> Result<Vector3<f64>> {
        match n.attribute(name) {
            None => Ok(default),
            Some(t) => Ok(Vector3::from(self.numbers::<3>(n, name, t)?)),
        }
    }

    /// The single child element `tag`, if present; two of them are an error.
    fn child<'n, 'i>(&self, n: Node<'n, 'i>, tag: &str) -> Result<Option<Node<'n, 'i>>> {
        let mut it = n
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == tag);
        let first = it.next();
        if let Some(second) = it.next() {
            return Err(self.err(
                second,
                "",
                format!("more than one <{tag}> (the first is at line {})", {
                    let f = first.expect("first before second");
                    self.line(f)
                }),
            ));
        }
        Ok(first)
    }

    fn origin(&self, parent: Node, quat_allowed: bool) -> Result<Frame> {
        let Some(o) = self.child(parent, "origin")? else {
            return Ok(Frame::identity());
        };
        let p = self.vec3(o, "xyz", Vector3::zeros())?;
        let r = match (o.attribute("rpy"), o.attribute("quat_xyzw")) {
            (Some(_), Some(_)) => {
                return Err(self.err(o, "quat_xyzw", "give rpy or quat_xyzw, not both"))
            }
            (_, Some(t)) => {
                if !quat_allowed {
                    return Err(self.err(
                        o,
                        "quat_xyzw",
                        "needs <robot version=\"1.1\"> or later (URDF 1.0 tools ignore it)",
                    ));
                }
                let [x, y, z, w] = self.numbers::<4>(o, "quat_xyzw", t)?;
                let q = Quaternion::new(w, x, y, z);
                if q.norm() < 1e-9 {
                    return Err(self.err(o, "quat_xyzw", "must not be zero"));
                }
                UnitQuaternion::from_quaternion(q)
                    .to_rotation_matrix()
                    .into_inner()
            }
            _ => {
                let rpy = self.vec3(o, "rpy", Vector3::zeros())?;
                rpy_to_matrix(rpy.x, rpy.y, rpy.z)
            }
        };
        Ok(Frame { r, p })
    }

    fn link(&self, e: Node, quat_allowed: bool) -> Result<LinkEl> {
        let name = self.attr(e, "name")?.to_string();
        let inertial = match self.child(e, "inertial")? {
            None => None,
            Some(i) => Some(self.inertial(i, quat_allowed)?),
        };
        let mut collisions = Vec::new();
        for c in e
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "collision")
        {
            let origin = self.origin(c, quat_allowed)?;
            let g = self
                .child(c, "geometry")?
                .ok_or_else(|| self.err(c, "", "missing <geometry>"))?;
            collisions.push(CollisionEl {
                line: self.line(c),
                origin,
                geometry: self.geometry(g)?,
            });
        }
        Ok(LinkEl {
            name,
            line: self.line(e),
            inertial,
            collisions,
        })
    }

    fn inertial(&self, i: Node, quat_allowed: bool) -> Result<InertialEl> {
        let origin = self.origin(i, quat_allowed)?;
        let m = self
            .child(i, "mass")?
            .ok_or_else(|| self.err(i, "", "missing <mass>"))?;
        let mass = self.number(m, "value")?;
        if mass < 0.0 {
            return Err(self.err(m, "value", format!("mass must be >= 0 kg, got {mass}")));
        }
        let t = self
            .child(i, "inertia")?
            .ok_or_else(|| self.err(i, "", "missing <inertia>"))?;
        let g = |k: &str| self.number(t, k);
        let (xx, yy, zz) = (g("ixx")?, g("iyy")?, g("izz")?);
        let (xy, xz, yz) = (g("ixy")?, g("ixz")?, g("iyz")?);
        let local = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        // the tensor is given in the <origin> frame; rotate it into the link's axes
        Ok(InertialEl {
            line: self.line(i),
            mass,
            com: origin.p,
            inertia: origin.r * local * origin.r.transpose(),
        })
    }

    fn geometry(&self, g: Node) -> Result<Geometry> {
        let mut shapes = g.children().filter(Node::is_element);
        let s = shapes
            .next()
            .ok_or_else(|| self.err(g, "", "empty <geometry>"))?;
        if let Some(extra) = shapes.next() {
            return Err(self.err(extra, "", "a <geometry> holds one shape"));
        }
        let positive = |v: f64, attr: &str| {
            if v > 0.0 {
                Ok(v)
            } else {
                Err(self.err(s, attr, format!("must be > 0 m, got {v}")))
            }
        };
        Ok(match s.tag_name().name() {
            "box" => {
                let size = self.vec3(s, "size", Vector3::zeros())?;
                if s.attribute("size").is_none() {
                    return Err(self.err(s, "size", "missing attribute"));
                }
                for k in 0..3 {
                    positive(size[k], "size")?;
                }
                Geometry::Box { size }
            }
            "cylinder" => Geometry::Cylinder {
                radius: positive(self.number(s, "radius")?, "radius")?,
                length: positive(self.number(s, "length")?, "length")?,
            },
            "capsule" => Geometry::Capsule {
                radius: positive(self.number(s, "radius")?, "radius")?,
                length: positive(self.number(s, "length")?, "length")?,
            },
            "sphere" => Geometry::Sphere {
                radius: positive(self.number(s, "radius")?, "radius")?,
            },
            "mesh" => {
                let scale = self.vec3(s, "scale", Vector3::repeat(1.0))?;
                if scale.iter().any(|v| *v == 0.0) {
                    return Err(self.err(s, "scale", "must not be zero"));
                }
                Geometry::Mesh {
                    filename: self.attr(s, "filename")?.to_string(),
                    scale,
                }
            }
            other => {
                return Err(self.err(
                    s,
                    "",
                    format!("unknown shape <{other}> (box, cylinder, sphere, capsule, mesh)"),
                ))
            }
        })
    }

    fn joint(&self, e: Node, quat_allowed: bool) -> Result<JointEl> {
        let name = self.attr(e, "name")?.to_string();
        let kind = match self.attr(e, "type")? {
            "revolute" => JointType::Revolute,
            "continuous" => JointType::Continuous,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            "floating" => JointType::Floating,
            "planar" => JointType::Planar,
            other => {
                return Err(self.err(
                    e,
                    "type",
                    format!(
                        "unknown joint type {other:?} (revolute, continuous, prismatic, fixed, floating, planar)"
                    ),
                ))
            }
        };
        let link_of = |tag: &str| -> Result<String> {
            let c = self
                .child(e, tag)?
                .ok_or_else(|| self.err(e, "", format!("missing <{tag}>")))?;
            Ok(self.attr(c, "link")?.to_string())
        };
        let (parent, child) = (link_of("parent")?, link_of("child")?);
        let axis = match self.child(e, "axis")? {
            None => Vector3::x(),
            Some(a) => {
                let v = self.vec3(a, "xyz", Vector3::x())?;
                let n = v.norm();
                if kind == JointType::Fixed || kind == JointType::Floating {
                    // no motion along the axis: fixed joints often carry "0 0 0"
                    Vector3::x()
                } else if n < 1e-9 {
                    return Err(self.err(a, "xyz", format!("axis must not be zero, got {v:?}")));
                } else {
                    v / n
                }
            }
        };
        let limit = match self.child(e, "limit")? {
            None => None,
            Some(l) => {
                let lim = Limit {
                    lower: self.opt_number(l, "lower")?,
                    upper: self.opt_number(l, "upper")?,
                    effort: self.opt_number(l, "effort")?,
                    velocity: self.opt_number(l, "velocity")?,
                };
                for (attr, v) in [("effort", lim.effort), ("velocity", lim.velocity)] {
                    if let Some(v) = v.filter(|v| *v < 0.0) {
                        return Err(self.err(l, attr, format!("must be >= 0, got {v}")));
                    }
                }
                Some(lim)
            }
        };
        let (damping, friction) = match self.child(e, "dynamics")? {
            None => (0.0, 0.0),
            Some(d) => {
                let damping = self.opt_number(d, "damping")?.unwrap_or(0.0);
                let friction = self.opt_number(d, "friction")?.unwrap_or(0.0);
                for (attr, v) in [("damping", damping), ("friction", friction)] {
                    if v < 0.0 {
                        return Err(self.err(d, attr, format!("must be >= 0, got {v}")));
                    }
                }
                (damping, friction)
            }
        };
        let mimic = match self.child(e, "mimic")? {
            None => None,
            Some(m) => Some(Mimic {
                joint: self.attr(m, "joint")?.to_string(),
                multiplier: self.opt_number(m, "multiplier")?.unwrap_or(1.0),
                offset: self.opt_number(m, "offset")?.unwrap_or(0.0),
            }),
        };
        let ext = |tag: &str| {
            e.children().find(|c| {
                c.is_element()
                    && c.tag_name().name() == tag
                    && c.tag_name().namespace() == Some(CUBEARM_NS)
            })
        };
        let (acceleration, jerk) = match ext("limits") {
            None => (None, None),
            Some(l) => (
                self.opt_number(l, "acceleration")?,
                self.opt_number(l, "jerk")?,
            ),
        };
        let motor = match ext("motor") {
            None => None,
            Some(m) => Some(crate::model::Motor {
                module: self.attr(m, "module")?.to_string(),
                max_current: self.number(m, "max_current")?,
                gear_ratio: self.number(m, "gear_ratio")?,
                igap: self.number(m, "igap")?,
                kb: self.number(m, "kb")?,
                km: self.number(m, "km")?,
            }),
        };
        Ok(JointEl {
            acceleration,
            jerk,
            motor,
            name,
            line: self.line(e),
            kind,
            origin: self.origin(e, quat_allowed)?,
            parent,
            child,
            axis,
            limit,
            damping,
            friction,
            mimic,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse(text, "t.urdf").unwrap_err().to_string()
    }

    #[test]
    fn numbers_are_strict() {
        let j = |xyz: &str| {
            format!(
                r#"<robot name="r"><link name="a"/><link name="b"/>
<joint name="j" type="fixed"><origin xyz="{xyz}"/><parent link="a"/><child link="b"/></joint></robot>"#
            )
        };
        assert!(
            err(&j("1 q 2 3")).contains("\"q\" is not a number"),
            "{}",
            err(&j("1 q 2 3"))
        );
        assert!(err(&j("1 nan 2")).contains("must be finite"));
        assert!(err(&j("1 2")).contains("expected 3 numbers, got 2"));
        let e = err(&j("1 2 3 4"));
        assert!(
            e.contains("line 2 <joint name=\"j\"> <origin> xyz") && e.contains("got 4"),
            "{e}"
        );
        let d = parse(&j("1 2.5 -3e-2"), "t").unwrap();
        assert_eq!(d.joints[0].origin.p, Vector3::new(1.0, 2.5, -0.03));
    }

    #[test]
    fn structure_errors_name_the_element() {
        assert!(err("<robot><link name=\"a\"></robot>").starts_with("t.urdf: (XML): "));
        let e = err(r#"<robot name="r"><link name="a"/><link name="a"/></robot>"#);
        assert!(
            e.contains("<link name=\"a\"> name: a link of this name is at line 1"),
            "{e}"
        );
        let e = err(r#"<robot name="r"><joint name="j" type="screw"/></robot>"#);
        assert!(e.contains("unknown joint type \"screw\""), "{e}");
        let e = err(
            r#"<robot name="r"><joint name="j" type="fixed"><child link="b"/></joint></robot>"#,
        );
        assert!(e.contains("<joint name=\"j\">: missing <parent>"), "{e}");
        let e = err(
            r#"<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:macro name="m"/></robot>"#,
        );
        assert!(e.contains("xacro"), "{e}");
        let e = err(
            r#"<robot name="r"><link name="a"><inertial><mass value="-1"/></inertial></link></robot>"#,
        );
        assert!(
            e.contains("<link name=\"a\"> <inertial> <mass> value: mass must be >= 0"),
            "{e}"
        );
    }

    #[test]
    fn inertia_is_rotated_into_the_link_axes() {
        // a rod along the origin frame's x, the origin turned 90 deg about z: the rod lies along y
        let d = parse(
            r#"<robot name="r"><link name="a"><inertial><origin xyz="0 0 0.5" rpy="0 0 1.5707963267948966"/>
<mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.3"/></inertial></link></robot>"#,
            "t",
        )
        .unwrap();
        let i = d.links[0].inertial.as_ref().unwrap();
        let want = Matrix3::from_diagonal(&Vector3::new(0.3, 0.01, 0.3));
        assert!((i.inertia - want).amax() < 1e-16);
        assert_eq!(i.com, Vector3::new(0.0, 0.0, 0.5));
    }

    #[test]
    fn quaternion_origin_needs_version_1_1() {
        let t = |v: &str| {
            format!(
                r#"<robot name="r" version="{v}"><link name="a"/><link name="b"/>
<joint name="j" type="fixed"><origin quat_xyzw="0 0 0.7071067811865476 0.7071067811865476"/>
<parent link="a"/><child link="b"/></joint></robot>"#
            )
        };
        assert!(err(&t("1.0")).contains("needs <robot version=\"1.1\">"));
        let d = parse(&t("1.1"), "t").unwrap();
        let want = rpy_to_matrix(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((d.joints[0].origin.r - want).amax() < 1e-15);
    }
}
