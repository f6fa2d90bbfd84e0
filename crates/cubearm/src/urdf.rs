//! Export to URDF, so that Pinocchio, roboticstoolbox and viewers load the same arm.
//!
//! Each MDH row becomes the fixed origin `RotX(alpha) TransX(a) RotZ(theta_offset) TransZ(d)` of a
//! joint about (revolute, continuous) or along (prismatic) its z axis; links carry their mass,
//! centre of mass and inertia. The base frame becomes a fixed joint `world_joint` from a root link
//! `world` (only when it is not the identity), the tool frame a fixed joint `tool_joint` to a link
//! `tool`, and a payload a link on a fixed joint at the flange.

pub mod import;
pub mod robot_file;
pub mod to_model;

mod chain;
mod document;
mod mdh_fit;
mod mesh_box;
mod mesh_file;
mod shape_box;
pub mod srdf;
mod tree;

pub use shape_box::MissingMesh;

use crate::kinematics::{matrix_to_rpy, mdh_transform};
use crate::model::{Frame, Inertial, JointKind, Model, Obb};
use document::CUBEARM_NS;
use std::fmt::Write;

/// `s` with the five XML special characters escaped, for attribute values.
fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn inertial_xml(out: &mut String, b: &Inertial) {
    let i = &b.inertia;
    let _ = writeln!(
        out,
        "    <inertial>\n      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      \
         <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>",
        b.com.x, b.com.y, b.com.z, b.mass, i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]
    );
}

fn origin_xml(f: &Frame) -> String {
    let [roll, pitch, yaw] = matrix_to_rpy(&f.r);
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{roll} {pitch} {yaw}\"/>",
        f.p.x, f.p.y, f.p.z
    )
}

/// Each box as a `<collision>` and a `<visual>` element (same box), for checkers and viewers.
fn boxes_xml(out: &mut String, boxes: &[Obb]) {
    for b in boxes {
        let origin = origin_xml(&Frame {
            r: b.rotation,
            p: b.center,
        });
        let size = format!("{} {} {}", b.size.x, b.size.y, b.size.z);
        for tag in ["collision", "visual"] {
            let _ = writeln!(
                out,
                "    <{tag}>\n      {origin}\n      <geometry><box size=\"{size}\"/></geometry>\n    </{tag}>"
            );
        }
    }
}

fn fixed_joint_xml(out: &mut String, name: &str, parent: &str, child: &str, origin: &Frame) {
    let _ = writeln!(
        out,
        "  <joint name=\"{name}\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    \
         <child link=\"{child}\"/>\n    {}\n  </joint>",
        origin_xml(origin)
    );
}

/// The model as a URDF document (SI units, full precision). Links are `base_link` (the base
/// frame, MDH frame 0), `link1` .. `linkN` (link N's frame is the flange) and `tool` (the tool
/// frame); joints are named as in the robot file. A base frame other than the identity adds a
/// root link `world` (the world frame) and a fixed `world_joint`; the tool frame is the fixed
/// `tool_joint`. Every box (the base's too) is a `<collision>` and a `<visual>` box. What URDF
/// has no element for (acceleration and jerk limits, the motor model, the description,
/// gravity and the skipped body pairs, as SRDF-style `<cubearm:disable_collisions>`) is written in `<cubearm:...>` elements (namespace `urn:cubearm:urdf`), which other
/// URDF readers ignore and [`Model::from_urdf`] reads back: `import(export(m)) == m` for a
/// model without a payload (a payload comes back merged into the last link).
pub fn to_urdf(model: &Model) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<!-- {}: exported by cubearm from its robot file -->",
        xml_escape(&model.description).replace("--", "- -")
    );
    let _ = writeln!(
        out,
        "<robot name=\"{}\" xmlns:cubearm=\"{CUBEARM_NS}\">",
        xml_escape(&model.name)
    );
    let g = &model.gravity;
    let _ = writeln!(
        out,
        "  <cubearm:robot description=\"{}\" gravity=\"{} {} {}\"/>",
        xml_escape(&model.description),
        g.x,
        g.y,
        g.z
    );
    if !model.base.is_identity() {
        let _ = writeln!(out, "  <link name=\"world\"/>");
        fixed_joint_xml(&mut out, "world_joint", "world", "base_link", &model.base);
    }
    let _ = writeln!(out, "  <link name=\"base_link\">");
    boxes_xml(&mut out, &model.base_boxes);
    let _ = writeln!(out, "  </link>");
    for (i, j) in model.joints.iter().enumerate() {
        let parent = if i == 0 {
            "base_link".to_string()
        } else {
            format!("link{i}")
        };
        let _ = writeln!(out, "  <link name=\"link{}\">", i + 1);
        inertial_xml(&mut out, &j.link);
        boxes_xml(&mut out, &j.boxes);
        let _ = writeln!(out, "  </link>");
        let l = &j.limits;
        let (kind, limit) = match j.kind {
            JointKind::Revolute if l.is_continuous() => (
                "continuous",
                format!(
                    "<limit effort=\"{}\" velocity=\"{}\"/>",
                    l.effort, l.velocity
                ),
            ),
            kind => (
                kind.name(),
                format!(
                    "<limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
                    l.q_min, l.q_max, l.effort, l.velocity
                ),
            ),
        };
        let motor = j.motor.as_ref().map_or(String::new(), |m| {
            format!(
                "\n    <cubearm:motor module=\"{}\" max_current=\"{}\" gear_ratio=\"{}\" igap=\"{}\" kb=\"{}\" km=\"{}\"/>",
                xml_escape(&m.module), m.max_current, m.gear_ratio, m.igap, m.kb, m.km
            )
        });
        let _ = writeln!(
            out,
            "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"{parent}\"/>\n    <child link=\"link{}\"/>\n    \
             {}\n    <axis xyz=\"0 0 1\"/>\n    {limit}\n    \
             <cubearm:limits acceleration=\"{}\" jerk=\"{}\"/>{motor}\n    \
             <dynamics damping=\"{}\" friction=\"{}\"/>\n  </joint>",
            xml_escape(&j.name),
            i + 1,
            origin_xml(&mdh_transform(&j.mdh, j.kind, 0.0)),
            l.acceleration,
            l.jerk,
            j.friction.viscous,
            j.friction.coulomb
        );
    }
    for p in &model.skip_pairs {
        let link = |k: usize| {
            if k == 0 {
                "base_link".to_string()
            } else {
                format!("link{k}")
            }
        };
        let _ = writeln!(
            out,
            "  <cubearm:disable_collisions link1=\"{}\" link2=\"{}\" reason=\"{}\"/>",
            link(p.bodies[0]),
            link(p.bodies[1]),
            xml_escape(&p.reason)
        );
    }
    let flange = format!("link{}", model.dof());
    let _ = writeln!(out, "  <link name=\"tool\"/>");
    fixed_joint_xml(&mut out, "tool_joint", &flange, "tool", &model.tool);
    if let Some(p) = &model.payload {
        let _ = writeln!(out, "  <link name=\"payload\">");
        inertial_xml(&mut out, p);
        let _ = writeln!(out, "  </link>");
        fixed_joint_xml(
            &mut out,
            "payload_joint",
            &flange,
            "payload",
            &Frame::identity(),
        );
    }
    let _ = writeln!(out, "</robot>");
    out
}
