//! Options of a collision model.

use super::CollisionError;

/// How [`super::CollisionModel::new`] builds the pair list and how checks treat the environment.
///
/// # Example
/// ```
/// use cubearm::collision::CollisionOptions;
/// let o = CollisionOptions { skip_base_vs_environment: false, ..Default::default() };
/// assert!(o.skip_adjacent);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionOptions {
    /// Skip pairs on adjacent bodies (base and link 1, link `i` and `i + 1`). Default `true`.
    pub skip_adjacent: bool,
    /// Skip pairs proven apart over the joint limits ([`super::SkipReason::Unreachable`]).
    /// Default `true`.
    pub skip_unreachable: bool,
    /// Do not test base boxes against environment boxes (the support stands on the table, so
    /// its bottom plate always touches it). Default `true`.
    pub skip_base_vs_environment: bool,
    /// Widening of every joint range for the unreachable-pair proof, rad (>= 0). A configuration
    /// more than half of this outside the limits makes a check test the unreachable pairs too.
    /// Default 0.05 rad (2.9 deg).
    pub limit_padding: f64,
    /// A pair is proven unreachable only if its clearance bound exceeds this, m (>= 0).
    /// Default 1e-4 m.
    pub min_clearance: f64,
}

impl Default for CollisionOptions {
    fn default() -> Self {
        CollisionOptions {
            skip_adjacent: true,
            skip_unreachable: true,
            skip_base_vs_environment: true,
            limit_padding: 0.05,
            min_clearance: 1e-4,
        }
    }
}

impl CollisionOptions {
    /// Checks the numeric fields.
    ///
    /// # Errors
    /// [`CollisionError::InvalidOption`] for a negative or non-finite `limit_padding` or
    /// `min_clearance`.
    pub fn validate(&self) -> Result<(), CollisionError> {
        for (name, value) in [
            ("limit_padding", self.limit_padding),
            ("min_clearance", self.min_clearance),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(CollisionError::InvalidOption {
                    name,
                    value,
                    expected: "finite and >= 0",
                });
            }
        }
        Ok(())
    }
}
