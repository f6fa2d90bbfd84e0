//! URDF import: a serial chain of a URDF file as MDH rows, base and tool frames, joint limits,
//! link inertias and collision boxes in the MDH link frames.
//!
//! The steps, one file each: `urdf/document.rs` reads the XML, `urdf/tree.rs`
//! checks the tree and finds the base, tip and path, `urdf/chain.rs` holds the joints off
//! the path and decides which links move with which chain joint, `urdf/mdh_fit.rs`
//! places the MDH frames, `urdf/shape_box.rs` turns collision shapes into boxes. This
//! file puts the result together as plain data ([`ImportedArm`]).
//!
//! The world frame is the base link's frame. At every q,
//! `pose of the tip link = base * T_1(q_1) * ... * T_n(q_n) * tool`, with `T_i` the MDH rows, and
//! this equals the URDF's own product of joint origins and joint motions (to rounding, or within
//! the bound a note states when nearly parallel axes were made parallel).

use super::chain::chain;
use super::document::{parse, JointType};
use super::mdh_fit::{fit, native_fit, AxisLine};
use super::shape_box::{moved, MeshReader, MissingMesh};
use super::srdf::{map_to_bodies, parse_srdf, srdf_beside, srdf_text, Srdf};
use super::tree::Tree;
use crate::error::{Error, Result};
use crate::kinematics::Frame;
use crate::model::{body_name, Friction, Inertial, MdhRow, Obb, SkipPair};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Choices of the URDF import.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// The link the arm stands on (its frame is the world frame); default: the tree's root.
    pub base_link: Option<String>,
    /// The link whose frame is the tool frame; default: the single leaf below the base (an
    /// error lists the leaves when there are several).
    pub tip_link: Option<String>,
    /// Values (rad or m) at which joints off the chain are held, by joint name; the others are
    /// held at 0, or at their lower limit when 0 is outside their limits; mimic joints follow
    /// their joint.
    pub held_joints: BTreeMap<String, f64>,
    /// Directories searched for `package://NAME/...` meshes, before the URDF's own ancestors.
    pub package_paths: Vec<PathBuf>,
    /// What to do when a mesh file is not found (default: fail).
    pub missing_meshes: MissingMesh,
    /// An SRDF whose `<disable_collisions>` become the model's skipped body pairs (see
    /// [`ImportedArm::skip_pairs`]); default none (an SRDF beside the URDF file is named in the
    /// notes, not read).
    pub srdf: Option<Srdf>,
    /// When > 0, also skip the body pairs in collision at every one of this many random
    /// configurations within the limits ([`crate::collision::always_colliding_pairs`], seed
    /// 1): an artifact of the boxes. Default 0 (off).
    pub always_colliding_samples: usize,
}

/// The kind of a chain joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about z_i with position limits; q in rad.
    Revolute,
    /// Rotation about z_i without position limits; q in rad.
    Continuous,
    /// Translation along z_i (added to `d`); q in m.
    Prismatic,
}

/// One chain joint with the link it moves, in MDH terms.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedJoint {
    /// The URDF joint's name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The MDH row placing frame i (for a prismatic joint `d` is its value at q = 0).
    pub mdh: MdhRow,
    /// `[lower, upper]` position limits, rad or m; `None` for a continuous joint, and for a
    /// revolute or prismatic joint whose URDF limits are `0 0` (an exporter's placeholder for
    /// "not set"; a note says so).
    pub position_limits: Option<[f64; 2]>,
    /// The URDF's velocity limit, rad/s or m/s; `None` when absent or 0.
    pub max_velocity: Option<f64>,
    /// The URDF's effort limit, N m (revolute) or N (prismatic); `None` when absent or 0.
    pub max_effort: Option<f64>,
    /// Acceleration limit, rad/s^2 or m/s^2, from a cubearm-exported URDF's
    /// `<cubearm:limits>`; `None` otherwise (URDF has none).
    pub max_acceleration: Option<f64>,
    /// Jerk limit, rad/s^3 or m/s^3, from `<cubearm:limits>`; `None` otherwise.
    pub max_jerk: Option<f64>,
    /// The motor model, from a cubearm-exported URDF's `<cubearm:motor>`; `None` otherwise.
    pub motor: Option<crate::model::Motor>,
    /// `<dynamics damping>` as viscous, `friction` as Coulomb friction.
    pub friction: Friction,
    /// Mass properties of every URDF link moving with this joint, combined, in MDH frame i.
    pub link: Inertial,
    /// Collision boxes of those links, in MDH frame i.
    pub boxes: Vec<Obb>,
    /// The URDF links merged into this link, the joint's child link first.
    pub links: Vec<String>,
    /// The URDF child link's frame in MDH frame i.
    pub link_frame: Frame,
}

/// A URDF chain as plain data, ready to become a robot model.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedArm {
    /// The URDF's robot name.
    pub name: String,
    /// The description of a cubearm-exported URDF (`<cubearm:robot description>`), if any.
    pub description: Option<String>,
    /// Gravity in the world frame (m/s^2) of a cubearm-exported URDF, if any.
    pub gravity: Option<nalgebra::Vector3<f64>>,
    /// Where it was read from (file name, or `<string>`).
    pub source: String,
    /// The base link (its frame is the world frame).
    pub base_link: String,
    /// The tip link (its frame is the tool frame).
    pub tip_link: String,
    /// MDH frame 0 in the world frame.
    pub base: Frame,
    /// The tip link's frame in the last MDH frame.
    pub tool: Frame,
    /// The chain joints, base to tip.
    pub joints: Vec<ImportedJoint>,
    /// Mass properties of the links fixed to the base, in the world frame (no effect on the
    /// arm's dynamics; kept for completeness).
    pub base_body: Inertial,
    /// Collision boxes of the links fixed to the base, in the world frame.
    pub base_boxes: Vec<Obb>,
    /// The URDF links fixed to the base, the base link first.
    pub base_links: Vec<String>,
    /// The joints off the chain and the value each is held at (rad or m).
    pub held_joints: Vec<(String, f64)>,
    /// Body pairs the self-collision check skips: the `<cubearm:disable_collisions>` of a
    /// cubearm export (reason as written), then the SRDF's `<disable_collisions>` (reason
    /// `"SRDF <file name>: <its reasons>"`, or `"SRDF <file name>"` when it gives none), each URDF link mapped to the body it was merged into; entries
    /// naming a link off the chain or two links of one body are dropped with a note.
    pub skip_pairs: Vec<SkipPair>,
    /// Choices made and things left out, one sentence each, for the user.
    pub notes: Vec<String>,
}

/// Whether a tensor that fails [`Inertial::check`] is still a physical limit case: positive
/// semi-definite (a zero principal moment: a rod or a point mass, common in URDFs) with the
/// triangle inequality.
fn semi_definite(i: &nalgebra::Matrix3<f64>) -> bool {
    let e = nalgebra::SymmetricEigen::new(*i).eigenvalues;
    let tol = 1e-12 * e.amax();
    e.min() >= -tol && (0..3).all(|k| e[k] + e[(k + 1) % 3] >= e[(k + 2) % 3] - tol)
}

/// Imports a URDF file.
///
/// # Arguments
/// * `path` - the `.urdf` file; relative mesh paths and `package://` URIs are resolved from its
///   directory (and `options.package_paths`).
/// * `options` - base and tip links, held joints, package paths, missing-mesh policy.
///
/// # Errors
/// [`Error::Model`] naming the file, the element (with its line) and what is wrong.
pub fn import_urdf_file(path: &Path, options: &UrdfOptions) -> Result<ImportedArm> {
    let (text, origin) = crate::error::read_text_file(path)?;
    let dir = path.parent().map(|d| {
        if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        }
    });
    let mut arm = import_urdf_str(&text, &origin, dir, options)?;
    if options.srdf.is_none() {
        if let Some(s) = srdf_beside(path) {
            arm.notes.push(format!(
                "an SRDF exists beside the URDF ({}), not read: give it (--srdf) to skip the body pairs it lists",
                s.display()
            ));
        }
    }
    Ok(arm)
}

/// Imports URDF text.
///
/// # Arguments
/// * `text` - the URDF document.
/// * `origin` - a name for errors, e.g. the file name or `<string>`.
/// * `urdf_dir` - the directory relative mesh paths are resolved from (`None`: only absolute
///   paths and `package://` URIs through `options.package_paths`).
/// * `options` - see [`UrdfOptions`].
///
/// # Errors
/// [`Error::Model`] naming the element (with its line) and what is wrong: malformed XML, a joint
/// whose parent or child is missing, a loop, a mimic, floating or planar joint on the chain,
/// missing or inverted limits, a non-finite number, an inertia that is not positive definite, a
/// mesh not found or unreadable.
///
/// # Example
/// ```
/// use cubearm::urdf::import::{import_urdf_str, UrdfOptions};
/// let text = r#"<robot name="pendulum">
///   <link name="base"/>
///   <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
///     <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial></link>
///   <joint name="swing" type="revolute"><parent link="base"/><child link="arm"/>
///     <origin xyz="0 0 1"/><axis xyz="0 1 0"/>
///     <limit lower="-1.5" upper="1.5" effort="20" velocity="3"/></joint>
/// </robot>"#;
/// let arm = import_urdf_str(text, "pendulum.urdf", None, &UrdfOptions::default()).unwrap();
/// assert_eq!(arm.joints.len(), 1);
/// assert_eq!(arm.joints[0].max_effort, Some(20.0));
/// assert!((arm.joints[0].link.mass - 2.0).abs() < 1e-15);
/// ```
pub fn import_urdf_str(
    text: &str,
    origin: &str,
    urdf_dir: Option<&Path>,
    options: &UrdfOptions,
) -> Result<ImportedArm> {
    let doc = parse(text, origin)?;
    let tree = Tree::new(&doc, origin)?;
    let base = tree.base(options.base_link.as_deref())?;
    let tip = tree.tip(base, options.tip_link.as_deref())?;
    let ch = chain(&tree, base, tip, &options.held_joints, origin)?;
    let mut notes = ch.notes.clone();

    let axes: Vec<AxisLine> = ch
        .joints
        .iter()
        .map(|cj| AxisLine {
            name: doc.joints[cj.joint].name.clone(),
            frame: cj.world,
            axis: doc.joints[cj.joint].axis,
        })
        .collect();
    let last = &ch.joints[ch.joints.len() - 1];
    let first = &ch.joints[0];
    let first_parent = first
        .world
        .compose(&doc.joints[first.joint].origin.inverse());
    let fitted = native_fit(&axes, &first_parent)
        .unwrap_or_else(|| fit(&axes, &last.world.compose(&ch.tip_in_last)));
    notes.extend(fitted.notes.iter().cloned());

    let link_err = |l: usize, line: u32, key: &str, message: String| Error::Model {
        origin: origin.to_string(),
        key: format!("line {line} <link name=\"{}\"> {key}", doc.links[l].name),
        message,
    };
    let mut meshes = MeshReader::new(urdf_dir, &options.package_paths, options.missing_meshes);
    // the mass properties and boxes of `bodies` (link, pose in frame F), combined in frame F
    let mut gather = |bodies: &[(usize, Frame)],
                      notes: &mut Vec<String>|
     -> Result<(Inertial, Vec<Obb>, Vec<String>)> {
        let mut total = Inertial::zero();
        let mut boxes = Vec::new();
        let mut names = Vec::new();
        for (l, pose) in bodies {
            let link = &doc.links[*l];
            names.push(link.name.clone());
            if let Some(i) = &link.inertial {
                let b = Inertial {
                    mass: i.mass,
                    com: i.com,
                    inertia: i.inertia,
                };
                if let Err(m) = b.check() {
                    if !semi_definite(&b.inertia) {
                        return Err(link_err(*l, i.line, "<inertial>", m));
                    }
                    notes.push(format!(
                        "link {:?}: inertia only positive semi-definite (a line or point mass), accepted",
                        link.name
                    ));
                }
                total = total.combine(&Inertial {
                    mass: b.mass,
                    com: pose.r * b.com + pose.p,
                    inertia: pose.r * b.inertia * pose.r.transpose(),
                });
            }
            for c in &link.collisions {
                let (obb, note) = meshes
                    .collision_box(c)
                    .map_err(|m| link_err(*l, c.line, "<collision>", m))?;
                if let Some(n) = note {
                    notes.push(format!("link {:?}: {n}", link.name));
                }
                if let Some(b) = obb {
                    boxes.push(moved(&b, pose));
                }
            }
        }
        Ok((total, boxes, names))
    };

    let mut joints = Vec::with_capacity(ch.joints.len());
    for (k, cj) in ch.joints.iter().enumerate() {
        let el = &doc.joints[cj.joint];
        let err = |message: String| Error::Model {
            origin: origin.to_string(),
            key: format!("line {} <joint name=\"{}\"> <limit>", el.line, el.name),
            message,
        };
        let kind = match el.kind {
            JointType::Revolute => JointKind::Revolute,
            JointType::Continuous => JointKind::Continuous,
            JointType::Prismatic => JointKind::Prismatic,
            _ => unreachable!("chain joints have one variable"),
        };
        let unit = if kind == JointKind::Prismatic {
            "m"
        } else {
            "rad"
        };
        let position_limits = if kind == JointKind::Continuous {
            None
        } else {
            let l = el.limit.ok_or_else(|| {
                err(format!(
                    "missing: a {} joint needs <limit lower upper>",
                    el.kind.name()
                ))
            })?;
            let lower = l.lower.ok_or_else(|| err("lower: missing".into()))?;
            let upper = l.upper.ok_or_else(|| err("upper: missing".into()))?;
            if lower == 0.0 && upper == 0.0 {
                // the SolidWorks exporter writes 0 0 for "not set"
                notes.push(format!(
                    "joint {:?}: position limits 0 0 read as not given (an exporter's placeholder)",
                    el.name
                ));
                None
            } else if lower >= upper {
                return Err(err(format!(
                    "lower must be < upper, got {lower} >= {upper} {unit}"
                )));
            } else {
                Some([lower, upper])
            }
        };
        let positive = |what: &str, v: Option<f64>, notes: &mut Vec<String>| match v {
            Some(v) if v > 0.0 => Some(v),
            Some(_) => {
                notes.push(format!(
                    "joint {:?}: {what} limit 0 read as not given",
                    el.name
                ));
                None
            }
            None => None,
        };
        let max_velocity = positive("velocity", el.limit.and_then(|l| l.velocity), &mut notes);
        let max_effort = positive("effort", el.limit.and_then(|l| l.effort), &mut notes);
        // the URDF joint frame in MDH frame k: bodies given in the joint frame move by it
        let in_mdh = fitted.frames[k].inverse().compose(&cj.world);
        let bodies: Vec<(usize, Frame)> = cj
            .bodies
            .iter()
            .map(|(l, p)| (*l, in_mdh.compose(p)))
            .collect();
        let (link, boxes, links) = gather(&bodies, &mut notes)?;
        let row = &fitted.rows[k];
        joints.push(ImportedJoint {
            name: el.name.clone(),
            kind,
            mdh: MdhRow::new(row.alpha, row.a, row.d, row.theta),
            position_limits,
            max_velocity,
            max_effort,
            max_acceleration: el.acceleration,
            max_jerk: el.jerk,
            motor: el.motor.clone(),
            friction: Friction {
                viscous: el.damping,
                coulomb: el.friction,
            },
            link,
            boxes,
            links,
            link_frame: in_mdh,
        });
    }
    let (base_body, base_boxes, base_links) = gather(&ch.base_bodies, &mut notes)?;
    let skip_pairs = skip_pairs(&doc, &joints, &base_links, origin, options, &mut notes)?;
    let last_in_mdh = fitted.frames[ch.joints.len() - 1]
        .inverse()
        .compose(&last.world);
    let mut arm = ImportedArm {
        name: if doc.name.is_empty() {
            Path::new(origin)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        } else {
            doc.name.clone()
        },
        description: doc.description.clone(),
        gravity: doc.gravity,
        source: origin.to_string(),
        base_link: doc.links[base].name.clone(),
        tip_link: doc.links[tip].name.clone(),
        base: fitted.base,
        tool: last_in_mdh.compose(&ch.tip_in_last),
        joints,
        base_body,
        base_boxes,
        base_links,
        held_joints: ch.held.clone(),
        skip_pairs,
        notes,
    };
    if options.always_colliding_samples > 0 {
        add_always_colliding(&mut arm, options.always_colliding_samples)?;
    }
    Ok(arm)
}

/// Appends the pairs in collision in every one of `samples` random poses to the arm's skipped
/// pairs, with a note.
fn add_always_colliding(arm: &mut ImportedArm, samples: usize) -> Result<()> {
    let model = arm.to_model()?;
    let always =
        crate::collision::always_colliding_pairs(&model, samples, 1).map_err(|e| Error::Model {
            origin: arm.source.clone(),
            key: "always_colliding_samples".into(),
            message: e.to_string(),
        })?;
    let names: Vec<String> = always
        .iter()
        .map(|p| format!("{}/{}", body_name(p.bodies[0]), body_name(p.bodies[1])))
        .collect();
    arm.notes.push(format!(
        "{} body pairs in collision in every one of {samples} random poses skipped (an artifact of the boxes){}{}",
        always.len(),
        if names.is_empty() { "" } else { ": " },
        names.join(", ")
    ));
    arm.skip_pairs.extend(always);
    Ok(())
}

/// The skipped body pairs of [`ImportedArm::skip_pairs`]: the document's own, then the SRDF's.
fn skip_pairs(
    doc: &super::document::Document,
    joints: &[ImportedJoint],
    base_links: &[String],
    origin: &str,
    options: &UrdfOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<SkipPair>> {
    let mut body_of: std::collections::HashMap<&str, usize> =
        base_links.iter().map(|l| (l.as_str(), 0)).collect();
    for (k, j) in joints.iter().enumerate() {
        body_of.extend(j.links.iter().map(|l| (l.as_str(), k + 1)));
    }
    let known = |l: &str| doc.links.iter().any(|x| x.name == l);
    let mut out = map_to_bodies(&doc.disabled, &body_of, &known, "", false, origin, notes);
    if let Some(srdf) = &options.srdf {
        let (text, srdf_origin) = srdf_text(srdf)?;
        let entries = parse_srdf(&text, &srdf_origin)?;
        let prefix = match srdf {
            Srdf::Path(p) => format!(
                "SRDF {}",
                p.file_name()
                    .map_or(srdf_origin.clone(), |n| n.to_string_lossy().into_owned())
            ),
            Srdf::Text(_) => "SRDF".to_string(),
        };
        let listed = map_to_bodies(
            &entries,
            &body_of,
            &known,
            &prefix,
            true,
            &srdf_origin,
            notes,
        );
        notes.push(format!(
            "{srdf_origin}: {} disable_collisions entries, {} body pairs skipped",
            entries.len(),
            listed.len()
        ));
        for p in listed {
            if !out.iter().any(|o| o.ordered() == p.ordered()) {
                out.push(p);
            }
        }
    }
    Ok(out)
}
