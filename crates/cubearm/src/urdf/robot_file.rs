//! A model as the text of a commented, human-editable robot file (TOML), for
//! `cubearm robot import-urdf`: SI values at full precision (they read back to the same `f64`),
//! comments naming the source and the choices made, limits that the URDF did not give marked
//! `# DEFAULT`, and the motor model as commented-out optional keys.

use super::import::ImportedArm;
use super::to_model::{
    limits_of, Defaulted, ACCELERATION_PER_VELOCITY, DEFAULT_EFFORT, DEFAULT_VELOCITY,
    JERK_PER_ACCELERATION,
};
use crate::error::Result;
use crate::model::{body_name, matrix_to_rpy, Frame, Inertial, JointKind, Model, Obb};
use nalgebra::Vector3;
use std::fmt::Write;

/// A float as TOML: Rust's shortest representation that reads back to the same `f64`.
fn num(x: f64) -> String {
    // `{:?}` always writes a point or an exponent (`5.0`, `1e-7`), both valid TOML floats
    format!("{x:?}")
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

fn string(s: &str) -> String {
    // a TOML basic string: escape what TOML needs escaped
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn frame_table(out: &mut String, name: &str, f: &Frame) {
    let [r, p, y] = matrix_to_rpy(&f.r);
    let _ = writeln!(out, "\n[{name}]");
    let _ = writeln!(out, "xyz = {}", vec3(&f.p));
    let _ = writeln!(out, "rpy = {}", vec3(&Vector3::new(r, p, y)));
}

fn inertial_keys(out: &mut String, b: &Inertial) {
    let i = &b.inertia;
    let _ = writeln!(out, "mass = {}", num(b.mass));
    let _ = writeln!(out, "com = {}", vec3(&b.com));
    let _ = writeln!(
        out,
        "inertia = {{ xx = {}, yy = {}, zz = {}, xy = {}, xz = {}, yz = {} }}",
        num(i[(0, 0)]),
        num(i[(1, 1)]),
        num(i[(2, 2)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 2)])
    );
}

fn box_table(out: &mut String, table: &str, b: &Obb) {
    let [r, p, y] = matrix_to_rpy(&b.rotation);
    let _ = writeln!(out, "\n[[{table}]]");
    let _ = writeln!(out, "center = {}", vec3(&b.center));
    let _ = writeln!(out, "size = {}", vec3(&b.size));
    let _ = writeln!(out, "rpy = {}", vec3(&Vector3::new(r, p, y)));
}

/// The model as robot-file text. `header` lines become `#` comments at the top; `defaulted[i]`
/// (if given) marks joint i's filled-in limits `# DEFAULT`.
///
/// # Arguments
/// * `model` - the model to write (a valid one).
/// * `header` - comment lines (without `#`).
/// * `defaulted` - per joint, which limits were filled in (empty: none marked).
///
/// # Returns
/// TOML that [`Model::from_toml`] reads back to `model` (rotations to within 1e-15, through
/// roll-pitch-yaw angles; every other number exactly).
pub fn robot_file(model: &Model, header: &[String], defaulted: &[Defaulted]) -> String {
    let mut out = String::new();
    for h in header {
        let _ = writeln!(out, "{}", format!("# {h}").trim_end());
    }
    let _ = writeln!(out, "\n[robot]");
    let _ = writeln!(out, "name = {}", string(&model.name));
    let _ = writeln!(out, "description = {}", string(&model.description));
    let _ = writeln!(
        out,
        "gravity = {}  # m/s^2, world frame",
        vec3(&model.gravity)
    );
    if !model.base.is_identity() {
        frame_table(&mut out, "base", &model.base);
    }
    if !model.tool.is_identity() {
        frame_table(&mut out, "tool", &model.tool);
    }
    if let Some(p) = &model.payload {
        let _ = writeln!(out, "\n[payload]");
        inertial_keys(&mut out, p);
    }
    for b in &model.base_boxes {
        box_table(&mut out, "base_box", b);
    }
    if !model.skip_pairs.is_empty() {
        let _ = writeln!(
            out,
            "\n# Body pairs the self-collision check never tests (environment checks test them)."
        );
    }
    for p in &model.skip_pairs {
        let _ = writeln!(out, "\n[[collision.skip]]");
        let _ = writeln!(
            out,
            "bodies = [{}, {}]",
            string(&body_name(p.bodies[0])),
            string(&body_name(p.bodies[1]))
        );
        let _ = writeln!(out, "reason = {}", string(&p.reason));
    }
    let default_note = |on: bool, why: String| {
        if on {
            format!("  # DEFAULT: {why}")
        } else {
            String::new()
        }
    };
    for (i, j) in model.joints.iter().enumerate() {
        let d = defaulted.get(i).copied().unwrap_or_default();
        let l = &j.limits;
        let prismatic = j.kind == JointKind::Prismatic;
        let (u, effort) = if prismatic {
            ("m", "max_force")
        } else {
            ("rad", "max_torque")
        };
        let _ = writeln!(out, "\n[[joint]]");
        let _ = writeln!(out, "name = {}", string(&j.name));
        let kind = if l.is_continuous() {
            "continuous"
        } else {
            j.kind.name()
        };
        let _ = writeln!(out, "type = \"{kind}\"");
        let _ = writeln!(out, "alpha = {}  # rad", num(j.mdh.alpha));
        let _ = writeln!(out, "a = {}  # m", num(j.mdh.a));
        let _ = writeln!(out, "d = {}  # m", num(j.mdh.d));
        let _ = writeln!(out, "theta_offset = {}  # rad", num(j.mdh.theta_offset));
        if !l.is_continuous() {
            let _ = writeln!(out, "q_min = {}  # {u}", num(l.q_min));
            let _ = writeln!(out, "q_max = {}  # {u}", num(l.q_max));
        }
        let _ = writeln!(out, "[joint.limits]");
        let _ = writeln!(
            out,
            "max_velocity = {}  # {u}/s{}",
            num(l.velocity),
            default_note(d.velocity, format!("{DEFAULT_VELOCITY} (none in the URDF)"))
        );
        let _ = writeln!(
            out,
            "max_acceleration = {}  # {u}/s^2{}",
            num(l.acceleration),
            default_note(
                d.acceleration,
                format!("{ACCELERATION_PER_VELOCITY} x max_velocity per s (URDF has no acceleration limit)")
            )
        );
        let _ = writeln!(
            out,
            "max_jerk = {}  # {u}/s^3{}",
            num(l.jerk),
            default_note(
                d.jerk,
                format!(
                    "{JERK_PER_ACCELERATION} x max_acceleration per s (URDF has no jerk limit)"
                )
            )
        );
        let _ = writeln!(
            out,
            "{effort} = {}  # {}{}",
            num(l.effort),
            if prismatic { "N" } else { "N m" },
            default_note(
                d.effort,
                format!("{DEFAULT_EFFORT:e}, no limit (none in the URDF)")
            )
        );
        match &j.motor {
            Some(m) => {
                let _ = writeln!(out, "[joint.motor]");
                let _ = writeln!(out, "module = {}", string(&m.module));
                let _ = writeln!(out, "max_current = {}  # A", num(m.max_current));
                let _ = writeln!(out, "gear_ratio = {}", num(m.gear_ratio));
                let _ = writeln!(out, "igap = {}  # A", num(m.igap));
                let _ = writeln!(out, "kb = {}  # A s/rad", num(m.kb));
                let _ = writeln!(out, "km = {}  # A/(N m)", num(m.km));
            }
            None => {
                let _ = writeln!(
                    out,
                    "# OPTIONAL motor model (motor currents, the current limit and the PowerCube \
                     plant need it;\n# kinematics and dynamics do not): uncomment and fill in.\n\
                     # [joint.motor]\n# module = \"PR-090\"\n# max_current = 0.0  # A\n\
                     # gear_ratio = 0.0  # motor turns per joint turn\n# igap = 0.0  # A\n\
                     # kb = 0.0  # A s/rad (motor side)\n# km = 0.0  # A/(N m) (motor side)"
                );
            }
        }
        let _ = writeln!(out, "[joint.link]  # link frame = MDH frame {}", i + 1);
        inertial_keys(&mut out, &j.link);
        if j.friction.viscous != 0.0 || j.friction.coulomb != 0.0 {
            let _ = writeln!(out, "[joint.friction]");
            let _ = writeln!(out, "viscous = {}", num(j.friction.viscous));
            let _ = writeln!(out, "coulomb = {}", num(j.friction.coulomb));
        }
        for b in &j.boxes {
            box_table(&mut out, "joint.box", b);
        }
    }
    out
}

/// An imported arm as a model and the text of its robot file, with a header naming the source
/// URDF, the base and tip links, the held joints, the defaults used and the import's notes.
///
/// # Errors
/// As [`ImportedArm::to_model`].
pub fn imported_robot_file(arm: &ImportedArm) -> Result<(Model, String)> {
    let model = arm.to_model()?;
    let defaulted: Vec<Defaulted> = arm.joints.iter().map(|j| limits_of(j).1).collect();
    let mut header = vec![
        format!("Robot file of {:?}, imported by `cubearm robot import-urdf`.", arm.name),
        format!("Source URDF: {}", arm.source),
        format!(
            "Chain: base link {:?} (its frame is the world frame) to tip link {:?} (the tool frame).",
            arm.base_link, arm.tip_link
        ),
        "Units: SI (m, rad, kg, N m); link frames are the MDH frames (Craig), not the URDF's."
            .into(),
    ];
    let merged: Vec<String> = arm
        .joints
        .iter()
        .map(|j| format!("{}: {}", j.name, j.links.join(", ")))
        .collect();
    header.push(format!(
        "URDF links merged into each joint's link: {}",
        merged.join("; ")
    ));
    header.push(format!(
        "Links fixed to the base: {}",
        arm.base_links.join(", ")
    ));
    if !arm.held_joints.is_empty() {
        let held: Vec<String> = arm
            .held_joints
            .iter()
            .map(|(n, v)| format!("{n} = {v}"))
            .collect();
        header.push(format!(
            "Joints off the chain, held fixed (rad or m): {}",
            held.join(", ")
        ));
    }
    if defaulted.iter().any(|d| *d != Defaulted::default()) {
        header.push(
            "Limits marked DEFAULT are not in the URDF: conservative values, replace them with the arm's."
                .into(),
        );
    }
    if !model.has_motor_model() {
        header.push(
            "No motor model: each joint's [joint.motor] is left as commented-out OPTIONAL keys."
                .into(),
        );
    }
    if !arm.notes.is_empty() {
        header.push("Notes of the import:".into());
        header.extend(arm.notes.iter().map(|n| format!("  - {n}")));
    }
    let text = robot_file(&model, &header, &defaulted);
    Ok((model, text))
}
