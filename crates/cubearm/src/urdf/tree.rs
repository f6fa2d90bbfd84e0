//! The kinematic tree of a URDF document: every joint joins two known links, every link has at
//! most one parent joint, no loops; the base and tip links and the path between them.

use super::document::Document;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// Links and joints by index, with the parent joint of each link and the child joints of each.
pub(crate) struct Tree<'d> {
    pub doc: &'d Document,
    /// Link name -> index into `doc.links`.
    pub link_index: HashMap<&'d str, usize>,
    /// For each link, the joint (index into `doc.joints`) whose child it is.
    pub parent_joint: Vec<Option<usize>>,
    /// For each link, the joints whose parent it is, in document order.
    pub child_joints: Vec<Vec<usize>>,
    origin: String,
}

impl<'d> Tree<'d> {
    /// Checks the structure and builds the tree.
    ///
    /// # Errors
    /// A joint whose parent or child is not a `<link>`, a link that is the child of two joints,
    /// a joint that is its own parent, a loop, or no link at all.
    pub fn new(doc: &'d Document, origin: &str) -> Result<Self> {
        let err = |key: String, message: String| Error::Model {
            origin: origin.to_string(),
            key,
            message,
        };
        let link_index: HashMap<&str, usize> = doc
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        if doc.links.is_empty() {
            return Err(err("<robot>".into(), "no <link>".into()));
        }
        let mut parent_joint: Vec<Option<usize>> = vec![None; doc.links.len()];
        let mut child_joints = vec![Vec::new(); doc.links.len()];
        for (ji, j) in doc.joints.iter().enumerate() {
            let key = format!("line {} <joint name=\"{}\">", j.line, j.name);
            let find = |what: &str, name: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    err(
                        format!("{key} <{what}>"),
                        format!("link {name:?} is not a <link> of this robot"),
                    )
                })
            };
            let (p, c) = (find("parent", &j.parent)?, find("child", &j.child)?);
            if p == c {
                return Err(err(key, format!("joins link {:?} to itself", j.parent)));
            }
            if let Some(other) = parent_joint[c] {
                return Err(err(
                    key,
                    format!(
                        "link {:?} is already the child of joint {:?} (a URDF is a tree: one parent joint per link)",
                        j.child, doc.joints[other].name
                    ),
                ));
            }
            parent_joint[c] = Some(ji);
            child_joints[p].push(ji);
        }
        let tree = Tree {
            doc,
            link_index,
            parent_joint,
            child_joints,
            origin: origin.to_string(),
        };
        // with one parent per link, a loop is a link whose ancestors never reach a root
        for start in 0..doc.links.len() {
            let mut seen = vec![false; doc.links.len()];
            let mut l = start;
            let mut joints = Vec::new();
            while let Some(j) = tree.parent_joint[l] {
                if seen[l] {
                    joints.reverse();
                    let names: Vec<&str> = joints
                        .iter()
                        .map(|&j: &usize| doc.joints[j].name.as_str())
                        .collect();
                    return Err(tree.err(
                        "<robot>",
                        format!("the joints {names:?} form a loop (a URDF is a tree)"),
                    ));
                }
                seen[l] = true;
                joints.push(j);
                l = tree.link_index[doc.joints[j].parent.as_str()];
            }
        }
        Ok(tree)
    }

    fn err(&self, key: &str, message: String) -> Error {
        Error::Model {
            origin: self.origin.clone(),
            key: key.to_string(),
            message,
        }
    }

    /// The link a joint hangs from.
    pub fn parent_link(&self, joint: usize) -> usize {
        self.link_index[self.doc.joints[joint].parent.as_str()]
    }

    /// The link a joint moves.
    pub fn child_link(&self, joint: usize) -> usize {
        self.link_index[self.doc.joints[joint].child.as_str()]
    }

    fn link_named(&self, name: &str, what: &str) -> Result<usize> {
        self.link_index.get(name).copied().ok_or_else(|| {
            let mut names: Vec<&str> = self.doc.links.iter().map(|l| l.name.as_str()).collect();
            names.sort_unstable();
            self.err(what, format!("no link {name:?}; the links are {names:?}"))
        })
    }

    /// The base link: `name`, or the single root of the tree.
    pub fn base(&self, name: Option<&str>) -> Result<usize> {
        if let Some(n) = name {
            return self.link_named(n, "base_link");
        }
        let roots: Vec<usize> = (0..self.doc.links.len())
            .filter(|&l| self.parent_joint[l].is_none())
            .collect();
        match roots.as_slice() {
            [r] => Ok(*r),
            _ => {
                let names: Vec<&str> = roots
                    .iter()
                    .map(|&l| self.doc.links[l].name.as_str())
                    .collect();
                Err(self.err(
                    "base_link",
                    format!(
                        "the robot has {} root links {names:?}; choose one as the base link",
                        roots.len()
                    ),
                ))
            }
        }
    }

    /// The tip link: `name`, or the single leaf below `base`.
    pub fn tip(&self, base: usize, name: Option<&str>) -> Result<usize> {
        if let Some(n) = name {
            return self.link_named(n, "tip_link");
        }
        let leaves: Vec<usize> = self
            .subtree(base)
            .into_iter()
            .filter(|&l| self.child_joints[l].is_empty() && l != base)
            .collect();
        match leaves.as_slice() {
            [l] => Ok(*l),
            [] => Err(self.err(
                "tip_link",
                format!(
                    "base link {:?} has no link below it",
                    self.doc.links[base].name
                ),
            )),
            _ => {
                let named: Vec<String> = leaves
                    .iter()
                    .map(|&l| {
                        let moving = self
                            .path(base, l)
                            .map(|p| {
                                p.iter()
                                    .filter(|&&j| self.doc.joints[j].kind.is_one_dof())
                                    .count()
                            })
                            .unwrap_or(0);
                        format!("{} ({moving} moving joints)", self.doc.links[l].name)
                    })
                    .collect();
                Err(self.err(
                    "tip_link",
                    format!(
                        "more than one leaf link below {:?}, choose the tip link: {}",
                        self.doc.links[base].name,
                        named.join(", ")
                    ),
                ))
            }
        }
    }

    /// Every link below `base` (and `base`), depth first in document order.
    pub fn subtree(&self, base: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            out.push(l);
            for &j in self.child_joints[l].iter().rev() {
                stack.push(self.child_link(j));
            }
        }
        out
    }

    /// The joints from `base` down to `tip`, in order.
    ///
    /// # Errors
    /// When `tip` is not below `base`.
    pub fn path(&self, base: usize, tip: usize) -> Result<Vec<usize>> {
        let mut joints = Vec::new();
        let mut l = tip;
        while l != base {
            match self.parent_joint[l] {
                Some(j) => {
                    joints.push(j);
                    l = self.parent_link(j);
                }
                None => {
                    return Err(self.err(
                        "tip_link",
                        format!(
                            "tip link {:?} is not below base link {:?} (its root is {:?})",
                            self.doc.links[tip].name,
                            self.doc.links[base].name,
                            self.doc.links[l].name
                        ),
                    ))
                }
            }
        }
        joints.reverse();
        Ok(joints)
    }
}

#[cfg(test)]
mod tests {
    use super::super::document::parse;
    use super::*;

    fn robot(joints: &[(&str, &str, &str)], links: &[&str]) -> String {
        let mut s = String::from("<robot name=\"r\">\n");
        for l in links {
            s += &format!("<link name=\"{l}\"/>\n");
        }
        for (n, p, c) in joints {
            s += &format!(
                "<joint name=\"{n}\" type=\"continuous\"><parent link=\"{p}\"/><child link=\"{c}\"/></joint>\n"
            );
        }
        s + "</robot>"
    }

    fn tree_err(text: &str) -> String {
        let d = parse(text, "t").unwrap();
        Tree::new(&d, "t").err().unwrap().to_string()
    }

    #[test]
    fn structure_errors() {
        let e = tree_err(&robot(&[("j1", "a", "x")], &["a", "b"]));
        assert!(
            e.contains("<joint name=\"j1\"> <child>: link \"x\" is not a <link>"),
            "{e}"
        );
        let e = tree_err(&robot(
            &[("j1", "a", "b"), ("j2", "c", "b")],
            &["a", "b", "c"],
        ));
        assert!(e.contains("already the child of joint \"j1\""), "{e}");
        let e = tree_err(&robot(
            &[("j1", "a", "b"), ("j2", "b", "c"), ("j3", "c", "a")],
            &["a", "b", "c"],
        ));
        assert!(e.contains("form a loop"), "{e}");
        let e = tree_err(&robot(&[("j1", "a", "a")], &["a"]));
        assert!(e.contains("to itself"), "{e}");
    }

    #[test]
    fn base_tip_and_path() {
        let text = robot(
            &[
                ("j1", "a", "b"),
                ("j2", "b", "c"),
                ("f1", "b", "d"),
                ("j3", "c", "e"),
            ],
            &["a", "b", "c", "d", "e"],
        );
        let d = parse(&text, "t").unwrap();
        let t = Tree::new(&d, "t").unwrap();
        let base = t.base(None).unwrap();
        assert_eq!(d.links[base].name, "a");
        let e = t.tip(base, None).unwrap_err().to_string();
        assert!(
            e.contains("e (3 moving joints), d (2 moving joints)")
                || e.contains("d (2 moving joints), e (3 moving joints)"),
            "{e}"
        );
        let tip = t.tip(base, Some("e")).unwrap();
        let names: Vec<&str> = t
            .path(base, tip)
            .unwrap()
            .iter()
            .map(|&j| d.joints[j].name.as_str())
            .collect();
        assert_eq!(names, ["j1", "j2", "j3"]);
        let c = t.link_index["c"];
        let e = t.path(c, t.link_index["d"]).unwrap_err().to_string();
        assert!(
            e.contains("tip link \"d\" is not below base link \"c\""),
            "{e}"
        );
        assert!(t
            .tip(base, Some("zz"))
            .unwrap_err()
            .to_string()
            .contains("no link \"zz\"; the links are [\"a\""));
        // below c the only leaf is e
        assert_eq!(t.tip(c, None).unwrap(), t.link_index["e"]);
    }
}
