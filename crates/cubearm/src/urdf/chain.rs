//! The serial chain from the base link to the tip link, and which links move with which chain
//! joint.
//!
//! The chain's joints are the one-variable joints (revolute, continuous, prismatic) on the path;
//! fixed joints on the path join their links into the link before them. Every other link below
//! the base hangs from the chain through joints off the path; those joints are **held** at one
//! value (given, or derived from a `<mimic>` of another held joint, or 0, or their lower limit
//! when 0 is outside their limits), so each such link is rigidly attached to the link of the
//! last chain joint above it (or to the base) and its body is merged there.

use super::document::{JointEl, JointType};
use super::tree::Tree;
use crate::error::{Error, Result};
use crate::kinematics::Frame;
use nalgebra::{Rotation3, Unit};
use std::collections::BTreeMap;

/// One chain joint and the links that move with it.
#[derive(Debug, Clone)]
pub(crate) struct ChainJoint {
    /// Index into the document's joints.
    pub joint: usize,
    /// The joint (child link) frame in the world at q = 0 (held joints at their values).
    pub world: Frame,
    /// Links that move with this joint, each with its pose in the joint frame; the joint's own
    /// child link first, then the links below it depth first in document order.
    pub bodies: Vec<(usize, Frame)>,
}

/// The chain between the base and tip links.
#[derive(Debug, Clone)]
pub(crate) struct Chain {
    pub joints: Vec<ChainJoint>,
    /// Links fixed to the base (the base link first), with their poses in the world frame
    /// (the base link's frame).
    pub base_bodies: Vec<(usize, Frame)>,
    /// The tip link's frame in the last chain joint's frame.
    pub tip_in_last: Frame,
    /// The joints off the chain below the base, with the value each is held at (rad or m),
    /// in document order; fixed joints are not listed.
    pub held: Vec<(String, f64)>,
    pub notes: Vec<String>,
}

/// The motion of a one-variable joint at `value` (rad or m) in its own frame.
pub(crate) fn joint_motion(j: &JointEl, value: f64) -> Frame {
    match j.kind {
        JointType::Revolute | JointType::Continuous => Frame {
            r: Rotation3::from_axis_angle(&Unit::new_unchecked(j.axis), value).into_inner(),
            p: nalgebra::Vector3::zeros(),
        },
        JointType::Prismatic => Frame {
            r: nalgebra::Matrix3::identity(),
            p: j.axis * value,
        },
        _ => Frame::identity(),
    }
}

/// Builds the chain from `base` to `tip` (link indices).
///
/// # Errors
/// No moving joint between base and tip; a floating or planar joint, or a mimic joint, on the
/// chain; a held value for an unknown, fixed, or chain joint, or outside the joint's limits; an
/// off-chain joint that mimics a chain joint (its link would not be rigid in any link).
pub(crate) fn chain(
    tree: &Tree,
    base: usize,
    tip: usize,
    held_values: &BTreeMap<String, f64>,
    origin: &str,
) -> Result<Chain> {
    let doc = tree.doc;
    let err = |j: &JointEl, message: String| Error::Model {
        origin: origin.to_string(),
        key: format!("line {} <joint name=\"{}\">", j.line, j.name),
        message,
    };
    let path = tree.path(base, tip)?;
    let mut chain_index = vec![None; doc.joints.len()];
    let mut n = 0;
    for &j in &path {
        let el = &doc.joints[j];
        match el.kind {
            JointType::Floating | JointType::Planar => {
                return Err(err(
                    el,
                    format!(
                        "a {} joint cannot be on the chain from {:?} to {:?} (revolute, continuous, prismatic or fixed)",
                        el.kind.name(),
                        doc.links[base].name,
                        doc.links[tip].name
                    ),
                ))
            }
            JointType::Fixed => {}
            _ => {
                if let Some(m) = &el.mimic {
                    return Err(err(
                        el,
                        format!(
                            "a mimic joint (of {:?}) cannot be on the chain: it has no variable of its own",
                            m.joint
                        ),
                    ));
                }
                chain_index[j] = Some(n);
                n += 1;
            }
        }
    }
    if n == 0 {
        return Err(Error::Model {
            origin: origin.to_string(),
            key: "tip_link".into(),
            message: format!(
                "no revolute, continuous or prismatic joint between {:?} and {:?}",
                doc.links[base].name, doc.links[tip].name
            ),
        });
    }
    let below = tree.subtree(base);
    let mut in_subtree = vec![false; doc.links.len()];
    for &l in &below {
        in_subtree[l] = true;
    }
    let off_chain = |j: usize| chain_index[j].is_none() && in_subtree[tree.parent_link(j)];
    for (name, &v) in held_values {
        let Some(j) = doc.joints.iter().position(|j| &j.name == name) else {
            let mut names: Vec<&str> = doc
                .joints
                .iter()
                .enumerate()
                .filter(|(i, j)| off_chain(*i) && j.kind.is_one_dof())
                .map(|(_, j)| j.name.as_str())
                .collect();
            names.sort_unstable();
            return Err(Error::Model {
                origin: origin.to_string(),
                key: format!("held joint {name:?}"),
                message: format!("no such joint; the joints that can be held are {names:?}"),
            });
        };
        let el = &doc.joints[j];
        if chain_index[j].is_some() {
            return Err(err(
                el,
                "is on the chain from base to tip, so it cannot be held".into(),
            ));
        }
        if !el.kind.is_one_dof() {
            return Err(err(
                el,
                format!("a {} joint has no value to hold", el.kind.name()),
            ));
        }
        if !off_chain(j) {
            return Err(err(
                el,
                format!("is not below the base link {:?}", doc.links[base].name),
            ));
        }
        if !v.is_finite() {
            return Err(err(el, format!("held value must be finite, got {v}")));
        }
    }

    // held values, resolving mimic joints through their targets
    let mut held_at: Vec<Option<f64>> = vec![None; doc.joints.len()];
    let mut notes = Vec::new();
    let mut held = Vec::new();
    for j in 0..doc.joints.len() {
        if off_chain(j) && doc.joints[j].kind.is_one_dof() {
            let v = held_value(tree, j, held_values, &chain_index, &mut held_at, 0, origin)?;
            held.push((doc.joints[j].name.clone(), v));
        } else if off_chain(j) && doc.joints[j].kind != JointType::Fixed {
            notes.push(format!(
                "{} joint {:?} off the chain is held at its origin",
                doc.joints[j].kind.name(),
                doc.joints[j].name
            ));
        }
    }

    // depth first from the base: each link's owner (chain joint or base) and pose in its frame
    let mut joints: Vec<ChainJoint> = path
        .iter()
        .filter(|&&j| chain_index[j].is_some())
        .map(|&j| ChainJoint {
            joint: j,
            world: Frame::identity(),
            bodies: Vec::new(),
        })
        .collect();
    let mut base_bodies = Vec::new();
    let mut tip_in_last = Frame::identity();
    let mut stack: Vec<(usize, Option<usize>, Frame, Frame)> =
        vec![(base, None, Frame::identity(), Frame::identity())];
    while let Some((l, owner, pose, world)) = stack.pop() {
        match owner {
            None => base_bodies.push((l, pose)),
            Some(k) => joints[k].bodies.push((l, pose)),
        }
        if l == tip {
            tip_in_last = pose;
        }
        for &j in tree.child_joints[l].iter().rev() {
            let el = &doc.joints[j];
            let c = tree.child_link(j);
            match chain_index[j] {
                Some(k) => {
                    let w = world.compose(&el.origin);
                    joints[k].world = w;
                    stack.push((c, Some(k), Frame::identity(), w));
                }
                None => {
                    let step = el
                        .origin
                        .compose(&joint_motion(el, held_at[j].unwrap_or(0.0)));
                    stack.push((c, owner, pose.compose(&step), world.compose(&step)));
                }
            }
        }
    }
    Ok(Chain {
        joints,
        base_bodies,
        tip_in_last,
        held,
        notes,
    })
}

/// The value an off-chain joint is held at: given, or from its mimic target, or the default.
fn held_value(
    tree: &Tree,
    j: usize,
    given: &BTreeMap<String, f64>,
    chain_index: &[Option<usize>],
    held_at: &mut [Option<f64>],
    depth: usize,
    origin: &str,
) -> Result<f64> {
    if let Some(v) = held_at[j] {
        return Ok(v);
    }
    let el = &tree.doc.joints[j];
    let err = |message: String| Error::Model {
        origin: origin.to_string(),
        key: format!("line {} <joint name=\"{}\">", el.line, el.name),
        message,
    };
    let limits = el
        .limit
        .filter(|_| el.kind != JointType::Continuous)
        .and_then(|l| Some((l.lower?, l.upper?)));
    let v = if let Some(&v) = given.get(&el.name) {
        if let Some((lo, hi)) = limits {
            if !(lo..=hi).contains(&v) {
                return Err(err(format!(
                    "held value {v} is outside the joint's limits [{lo}, {hi}]"
                )));
            }
        }
        v
    } else if let Some(m) = &el.mimic {
        let Some(t) = tree.doc.joints.iter().position(|x| x.name == m.joint) else {
            return Err(err(format!("mimics {:?}, which is not a joint", m.joint)));
        };
        if chain_index[t].is_some() {
            return Err(err(format!(
                "mimics chain joint {:?}: its link moves against the chain's links, so it cannot be merged into one; \
                 choose a tip link whose chain includes it, or remove the <mimic>",
                m.joint
            )));
        }
        if depth > tree.doc.joints.len() {
            return Err(err("its <mimic> joints form a loop".into()));
        }
        let tv = held_value(tree, t, given, chain_index, held_at, depth + 1, origin)?;
        m.multiplier * tv + m.offset
    } else {
        match limits {
            Some((lo, hi)) if !(lo..=hi).contains(&0.0) => lo,
            _ => 0.0,
        }
    };
    held_at[j] = Some(v);
    Ok(v)
}
