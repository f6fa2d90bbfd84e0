//! Physical ranges of every number a model holds: a value outside is refused naming its key, so
//! that every model that validates gives finite dynamics for finite inputs of sane size.
//!
//! The bounds are generous (no real arm comes near them) and only exclude what is not a robot:
//!
//! | quantity | range | unit |
//! | --- | --- | --- |
//! | lengths: MDH `a`, `d`, centres of mass, box centres, base and tool `xyz` | `\|x\| <= 100` | m |
//! | box edges | `0 < x <= 100` | m |
//! | angles: MDH `alpha`, `theta_offset`, `rpy` of boxes and frames | `\|x\| <= 2 pi` (360 deg) | rad |
//! | revolute position limits | `\|x\| <= 4 pi` (720 deg), or both infinite (continuous) | rad |
//! | prismatic position limits | `\|x\| <= 100` | m |
//! | masses | `0 <= x <= 1e5` | kg |
//! | inertia tensor entries | `\|x\| <= 1e5` | kg m^2 |
//! | gravity, each component | `\|x\| <= 100` (about 10 g) | m/s^2 |
//! | velocity limits | `0 < x <= 1e4` | rad/s, m/s |
//! | acceleration limits | `0 < x <= 1e6` | rad/s^2, m/s^2 |
//! | jerk limits | `0 < x <= 1e9` | rad/s^3, m/s^3 |
//! | effort limits | `0 < x <= 1e7` | N m, N |
//! | motor: `max_current` | `0 < x <= 1e4` | A |
//! | motor: `gear_ratio` | `1e-3 <= x <= 1e5` | |
//! | motor: `igap` | `0 <= x <= 1e4` | A |
//! | motor: `kb` | `0 <= x <= 1e3` | s A / rad |
//! | motor: `km` | `0 <= x <= 1e4` | A / (N m) |
//! | friction: `viscous` | `0 <= x <= 1e6` | N m s/rad, N s/m |
//! | friction: `coulomb` | `0 <= x <= 1e7` | N m, N |

use std::f64::consts::TAU;

/// A closed or half-open interval of allowed values, with the unit for messages.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Range {
    lo: f64,
    hi: f64,
    /// Whether `lo` itself is excluded.
    lo_open: bool,
    unit: &'static str,
}

const fn range(lo: f64, hi: f64, lo_open: bool, unit: &'static str) -> Range {
    Range {
        lo,
        hi,
        lo_open,
        unit,
    }
}

pub(crate) const LENGTH: Range = range(-100.0, 100.0, false, "m");
pub(crate) const BOX_EDGE: Range = range(0.0, 100.0, true, "m");
pub(crate) const ANGLE: Range = range(-TAU, TAU, false, "rad");
pub(crate) const REVOLUTE_POSITION: Range = range(-2.0 * TAU, 2.0 * TAU, false, "rad");
pub(crate) const PRISMATIC_POSITION: Range = range(-100.0, 100.0, false, "m");
pub(crate) const MASS: Range = range(0.0, 1e5, false, "kg");
pub(crate) const INERTIA: Range = range(-1e5, 1e5, false, "kg m^2");
pub(crate) const GRAVITY: Range = range(-100.0, 100.0, false, "m/s^2");
pub(crate) const CURRENT: Range = range(0.0, 1e4, true, "A");
pub(crate) const GEAR_RATIO: Range = range(1e-3, 1e5, false, "");
pub(crate) const IGAP: Range = range(0.0, 1e4, false, "A");
pub(crate) const KB: Range = range(0.0, 1e3, false, "s A/rad");
pub(crate) const KM: Range = range(0.0, 1e4, false, "A/(N m)");

/// The limit ranges of a joint whose variable is in `unit` (`"rad"` or `"m"`): velocity,
/// acceleration, jerk, effort, viscous and Coulomb friction.
pub(crate) fn joint_ranges(prismatic: bool) -> [Range; 6] {
    if prismatic {
        [
            range(0.0, 1e4, true, "m/s"),
            range(0.0, 1e6, true, "m/s^2"),
            range(0.0, 1e9, true, "m/s^3"),
            range(0.0, 1e7, true, "N"),
            range(0.0, 1e6, false, "N s/m"),
            range(0.0, 1e7, false, "N"),
        ]
    } else {
        [
            range(0.0, 1e4, true, "rad/s"),
            range(0.0, 1e6, true, "rad/s^2"),
            range(0.0, 1e9, true, "rad/s^3"),
            range(0.0, 1e7, true, "N m"),
            range(0.0, 1e6, false, "N m s/rad"),
            range(0.0, 1e7, false, "N m"),
        ]
    }
}

impl Range {
    /// `Ok` when `x` is in the range; else the message, e.g. `must be in (0, 1e4] rad/s, got
    /// 1e300 rad/s`.
    pub(crate) fn check(&self, x: f64) -> Result<(), String> {
        let above = if self.lo_open {
            x > self.lo
        } else {
            x >= self.lo
        };
        if above && x <= self.hi {
            return Ok(());
        }
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let bounds = if self.lo == -self.hi {
            format!("within +-{}", fmt(self.hi))
        } else {
            format!(
                "in {}{}, {}]",
                if self.lo_open { "(" } else { "[" },
                fmt(self.lo),
                fmt(self.hi)
            )
        };
        Err(format!(
            "must be {bounds}{unit}, got {}{unit}",
            fmt_value(x)
        ))
    }
}

/// A value as given, in scientific notation when far from 1 (not 300 digits of 1e300).
fn fmt_value(x: f64) -> String {
    if x != 0.0 && x.is_finite() && (x.abs() >= 1e6 || x.abs() < 1e-4) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A bound as a person writes it: `100`, `1e4`, `2 pi`, `4 pi`.
fn fmt(x: f64) -> String {
    if x == TAU {
        "2 pi".into()
    } else if x == 2.0 * TAU {
        "4 pi".into()
    } else if x != 0.0 && (x.abs() >= 1e3 || x.abs() < 1e-2) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_range_and_the_value() {
        assert_eq!(
            LENGTH.check(1e300).unwrap_err(),
            "must be within +-100 m, got 1e300 m"
        );
        assert_eq!(
            joint_ranges(false)[0].check(0.0).unwrap_err(),
            "must be in (0, 1e4] rad/s, got 0 rad/s"
        );
        assert_eq!(
            ANGLE.check(7.0).unwrap_err(),
            "must be within +-2 pi rad, got 7 rad"
        );
        assert!(GEAR_RATIO.check(161.0).is_ok());
        assert!(GEAR_RATIO.check(f64::NAN).is_err());
        assert!(MASS.check(0.0).is_ok() && MASS.check(-1e-9).is_err());
        assert!(BOX_EDGE.check(0.0).is_err() && BOX_EDGE.check(100.0).is_ok());
    }
}
