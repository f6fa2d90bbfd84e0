//! Export to URDF, so that Pinocchio, roboticstoolbox and viewers load the same arm.
//!
//! Each MDH row becomes the fixed origin `RotX(alpha) TransX(a) RotZ(theta_offset) TransZ(d)` of a
//! revolute joint about its z axis; links carry their mass, centre of mass and inertia; a payload
//! becomes a link on a fixed joint at the flange.

pub mod import;

mod chain;
mod document;
mod mdh_fit;
mod mesh_box;
mod mesh_file;
mod shape_box;
mod tree;

pub use shape_box::MissingMesh;

use crate::kinematics::matrix_to_rpy;
use crate::model::{Inertial, Robot};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write;

fn inertial_xml(out: &mut String, b: &Inertial) {
    let i = &b.inertia;
    let _ = writeln!(
        out,
        "    <inertial>\n      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      \
         <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>",
        b.com.x, b.com.y, b.com.z, b.mass, i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]
    );
}

/// The robot as a URDF document (SI units, full precision). Links are `base_link`, `link1` ..
/// `link6` (link 6's frame is the flange), joints `joint1` .. `joint6` named as in the robot file.
pub fn to_urdf(robot: &Robot) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<!-- {}: exported by cubearm from its robot file -->",
        robot.description
    );
    let _ = writeln!(out, "<robot name=\"{}\">", robot.name);
    let _ = writeln!(out, "  <link name=\"base_link\"/>");
    for (i, j) in robot.joints.iter().enumerate() {
        let parent = if i == 0 {
            "base_link".to_string()
        } else {
            format!("link{i}")
        };
        let m = &j.mdh;
        let (st, ct) = m.theta_offset.sin_cos();
        let (sa, ca) = (m.sin_alpha, m.cos_alpha);
        let r = Matrix3::new(ct, -st, 0.0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca);
        let p = Vector3::new(m.a, -sa * m.d, ca * m.d);
        let [roll, pitch, yaw] = matrix_to_rpy(&r);
        let _ = writeln!(out, "  <link name=\"link{}\">", i + 1);
        inertial_xml(&mut out, &j.link);
        let _ = writeln!(out, "  </link>");
        let _ = writeln!(
            out,
            "  <joint name=\"{}\" type=\"revolute\">\n    <parent link=\"{parent}\"/>\n    <child link=\"link{}\"/>\n    \
             <origin xyz=\"{} {} {}\" rpy=\"{roll} {pitch} {yaw}\"/>\n    <axis xyz=\"0 0 1\"/>\n    \
             <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>\n    \
             <dynamics damping=\"{}\" friction=\"{}\"/>\n  </joint>",
            j.name,
            i + 1,
            p.x,
            p.y,
            p.z,
            j.q_min,
            j.q_max,
            j.actuator.max_torque,
            j.actuator.max_velocity,
            j.friction.viscous,
            j.friction.coulomb
        );
    }
    if let Some(p) = &robot.payload {
        let _ = writeln!(out, "  <link name=\"payload\">");
        inertial_xml(&mut out, p);
        let _ = writeln!(out, "  </link>");
        let _ = writeln!(
            out,
            "  <joint name=\"payload_joint\" type=\"fixed\">\n    <parent link=\"link6\"/>\n    <child link=\"payload\"/>\n    \
             <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n  </joint>"
        );
    }
    let _ = writeln!(out, "</robot>");
    out
}
