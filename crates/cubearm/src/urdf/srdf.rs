//! Body pairs the self-collision check skips, from an SRDF's `<disable_collisions>` (MoveIt's
//! list of link pairs that never need checking) or from the `<cubearm:disable_collisions>`
//! elements of cubearm's own export, mapped from URDF links to the chain's bodies.

use crate::error::{Error, Result};
use crate::model::{body_name, SkipPair};
use roxmltree::Node;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Where an SRDF comes from ([`super::import::UrdfOptions::srdf`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Srdf {
    /// An `.srdf` file.
    Path(PathBuf),
    /// SRDF text.
    Text(String),
}

/// One `<disable_collisions link1 link2 reason>` as read (`reason` may be absent).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Disabled {
    pub link1: String,
    pub link2: String,
    pub reason: Option<String>,
    pub line: u32,
}

/// The `<disable_collisions>` (namespace `ns`, `None` for plain SRDF) children of `root`.
pub(crate) fn disabled_in(
    doc: &roxmltree::Document,
    root: Node,
    ns: Option<&str>,
    origin: &str,
) -> Result<Vec<Disabled>> {
    let mut out = Vec::new();
    for e in root.children().filter(|e| {
        e.is_element()
            && e.tag_name().name() == "disable_collisions"
            && e.tag_name().namespace() == ns
    }) {
        let line = doc.text_pos_at(e.range().start).row;
        let attr = |a: &str| {
            e.attribute(a)
                .map(str::to_string)
                .ok_or_else(|| Error::Model {
                    origin: origin.to_string(),
                    key: format!("line {line} <disable_collisions> {a}"),
                    message: "missing".into(),
                })
        };
        out.push(Disabled {
            link1: attr("link1")?,
            link2: attr("link2")?,
            reason: e.attribute("reason").map(str::to_string),
            line,
        });
    }
    Ok(out)
}

/// The `<disable_collisions>` entries of an SRDF document; `origin` names it in errors.
///
/// # Errors
/// [`Error::Model`] for malformed XML, a root other than `<robot>`, an entry without `link1` or
/// `link2`.
pub(crate) fn parse_srdf(text: &str, origin: &str) -> Result<Vec<Disabled>> {
    let doc = roxmltree::Document::parse(text).map_err(|e| Error::Model {
        origin: origin.to_string(),
        key: "(XML)".into(),
        message: e.to_string(),
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(Error::Model {
            origin: origin.to_string(),
            key: "(root)".into(),
            message: format!(
                "an SRDF's root element is <robot>, got <{}>",
                root.tag_name().name()
            ),
        });
    }
    disabled_in(&doc, root, None, origin)
}

/// The SRDF's text and a name for it.
///
/// # Errors
/// [`Error::Model`] for an unreadable file.
pub(crate) fn srdf_text(srdf: &Srdf) -> Result<(String, String)> {
    match srdf {
        Srdf::Text(t) => Ok((t.clone(), "<srdf>".into())),
        Srdf::Path(p) => crate::error::read_text_file(p),
    }
}

/// The entries as body pairs. `body_of` maps each URDF link on the chain to its body (0 base,
/// `k` link `k`); `known` holds every link of the URDF. An entry naming a link off the chain, or
/// two links of one body (merged by the import), is dropped with a note; entries that land on
/// the same body pair are listed once, their reasons joined (`"Never, Adjacent"`). The stored
/// reason is `"<prefix>: <reasons>"`, `prefix` alone when no entry gives one, or the reasons
/// alone (`"listed"` if none) for an empty prefix. With `lower_first`
/// the lower body comes first; otherwise the pair keeps its first entry's orientation (what a
/// round trip of cubearm's own export needs). Pairs keep the order of their first entry.
pub(crate) fn map_to_bodies(
    entries: &[Disabled],
    body_of: &HashMap<&str, usize>,
    known: &dyn Fn(&str) -> bool,
    prefix: &str,
    lower_first: bool,
    source: &str,
    notes: &mut Vec<String>,
) -> Vec<SkipPair> {
    let mut pairs: Vec<([usize; 2], Vec<Option<String>>)> = Vec::new();
    let (mut off_chain, mut same_body) = (Vec::new(), Vec::new());
    for d in entries {
        let name = || format!("{}/{}", d.link1, d.link2);
        let (Some(&a), Some(&b)) = (body_of.get(d.link1.as_str()), body_of.get(d.link2.as_str()))
        else {
            let missing: Vec<&str> = [&d.link1, &d.link2]
                .into_iter()
                .filter(|l| !body_of.contains_key(l.as_str()))
                .map(|l| {
                    if known(l) {
                        "off the chain"
                    } else {
                        "not in the URDF"
                    }
                })
                .collect();
            off_chain.push(format!("{} ({})", name(), missing.join(", ")));
            continue;
        };
        if a == b {
            same_body.push(format!("{} ({})", name(), body_name(a)));
            continue;
        }
        let reason = d.reason.clone();
        let key = [a.min(b), a.max(b)];
        match pairs
            .iter_mut()
            .find(|(p, _)| [p[0].min(p[1]), p[0].max(p[1])] == key)
        {
            Some((_, reasons)) => {
                if !reasons.contains(&reason) {
                    reasons.push(reason);
                }
            }
            None => pairs.push((if lower_first { key } else { [a, b] }, vec![reason])),
        }
    }
    let out = pairs
        .into_iter()
        .map(|(bodies, reasons)| {
            let given: Vec<String> = reasons.into_iter().flatten().collect();
            let reason = match (prefix.is_empty(), given.is_empty()) {
                (true, true) => "listed".to_string(),
                (true, false) => given.join(", "),
                (false, true) => prefix.to_string(),
                (false, false) => format!("{prefix}: {}", given.join(", ")),
            };
            SkipPair { bodies, reason }
        })
        .collect();
    if !off_chain.is_empty() {
        notes.push(format!(
            "{source}: {} disable_collisions entries dropped, a link off the chain: {}",
            off_chain.len(),
            off_chain.join(", ")
        ));
    }
    if !same_body.is_empty() {
        notes.push(format!(
            "{source}: {} disable_collisions entries dropped, both links on one body (never tested anyway): {}",
            same_body.len(),
            same_body.join(", ")
        ));
    }
    out
}

/// An SRDF next to a URDF file that was not given: `STEM.srdf` beside it or in a sibling
/// `srdf/` folder (example-robot-data's layout: `urdf/ur5_robot.urdf`, `srdf/ur5.srdf`), the
/// stem also without a trailing `_robot`.
pub fn srdf_beside(urdf: &Path) -> Option<PathBuf> {
    let stem = urdf.file_stem()?.to_string_lossy().into_owned();
    let dir = urdf.parent().unwrap_or(Path::new("."));
    let mut stems = vec![stem.clone()];
    if let Some(s) = stem.strip_suffix("_robot") {
        stems.push(s.to_string());
    }
    let dirs = [dir.to_path_buf(), dir.join("..").join("srdf")];
    dirs.iter()
        .flat_map(|d| stems.iter().map(move |s| d.join(format!("{s}.srdf"))))
        .find(|p| p.is_file())
        .map(|p| p.canonicalize().unwrap_or(p))
}
