//! A pair of bodies whose boxes the self-collision check never tests (MoveIt's SRDF
//! `<disable_collisions>`), with the reason a person gave.

/// Two bodies of the chain whose box pairs the self-collision check skips, and why: the robot
/// file's `[[collision.skip]]` (`bodies = ["base", "link2"]`, `reason = "..."`). Checks against
/// the environment are never affected.
///
/// Bodies are numbered as the collision module numbers them: 0 is the base (its boxes are
/// [`super::Model::base_boxes`]), `k` is link `k` (1 to dof); their names are `"base"` and
/// `"link<k>"` ([`body_name`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkipPair {
    /// The two bodies' chain numbers (0 base, `k` link `k`), in any order, never equal.
    pub bodies: [usize; 2],
    /// Why the pair never needs testing, e.g. `"Adjacent"`, `"Never"` (an SRDF's reasons), or
    /// `"always in collision in 1000 samples"`; not empty.
    pub reason: String,
}

impl SkipPair {
    /// The pair with the lower body first (what duplicates are compared by).
    pub fn ordered(&self) -> [usize; 2] {
        let [a, b] = self.bodies;
        [a.min(b), a.max(b)]
    }
}

/// The name of body `k` in robot files and in Python: `"base"` for 0, `"link<k>"` otherwise.
pub fn body_name(k: usize) -> String {
    if k == 0 {
        "base".to_string()
    } else {
        format!("link{k}")
    }
}

/// The chain number of a body named `"base"` or `"link<k>"` (`k` from 1 to `dof`).
///
/// # Errors
/// A message listing the valid names, for any other name.
pub fn parse_body_name(name: &str, dof: usize) -> Result<usize, String> {
    if name == "base" {
        return Ok(0);
    }
    match name
        .strip_prefix("link")
        .and_then(|k| k.parse::<usize>().ok())
    {
        Some(k) if (1..=dof).contains(&k) && name == format!("link{k}") => Ok(k),
        _ => Err(format!(
            "unknown body {name:?}: expected \"base\" or \"link1\" .. \"link{dof}\""
        )),
    }
}
