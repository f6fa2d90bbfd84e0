//! Body pairs whose boxes touch in every sampled pose: an artifact of the boxes (MoveIt's
//! setup assistant skips pairs "always in collision" the same way).

use super::{Body, CollisionError, CollisionModel, CollisionOptions};
use crate::model::{Model, SkipPair};
use crate::plant::rng::SplitMix64;
use std::collections::BTreeSet;

/// Most samples [`always_colliding_pairs`] takes: a million poses is far more than the rule needs
/// (MoveIt's setup assistant defaults to 10,000) and bounds the time of a call (about a second).
pub const MAX_ALWAYS_SAMPLES: usize = 1_000_000;

/// The body pairs in collision at every one of `samples` random configurations within the
/// joint limits (uniform per joint; a continuous joint over `[-pi, pi)`), with the reason
/// `"always in collision in N samples"`. Pairs the model already skips (same body, adjacent,
/// listed, proven apart) are never reported. Boxes over-covering round parts make such pairs
/// collide everywhere, so a check that tests them answers "collision" for every pose; skipping
/// them is a judgement (the parts might still touch), which is why this is opt-in.
///
/// # Arguments
/// * `model` - the arm.
/// * `samples` - number of random configurations, 1 to [`MAX_ALWAYS_SAMPLES`].
/// * `seed` - of the generator (SplitMix64): the same seed gives the same pairs.
///
/// # Returns
/// The pairs, lower body first, ordered by body.
///
/// # Errors
/// [`CollisionError::InvalidOption`] for `samples` = 0 or above [`MAX_ALWAYS_SAMPLES`].
///
/// # Example
/// ```
/// let m = cubearm::Model::builtin("powercube6").unwrap();
/// let always = cubearm::collision::always_colliding_pairs(&m, 200, 1).unwrap();
/// assert!(always.is_empty()); // the paper's boxes do not over-cover
/// ```
pub fn always_colliding_pairs(
    model: &Model,
    samples: usize,
    seed: u64,
) -> Result<Vec<SkipPair>, CollisionError> {
    if !(1..=MAX_ALWAYS_SAMPLES).contains(&samples) {
        return Err(CollisionError::InvalidOption {
            name: "samples",
            value: samples as f64,
            expected: "1 to 1000000",
        });
    }
    let cm = CollisionModel::new(model, CollisionOptions::default())?;
    let mut data = cm.data();
    let mut rng = SplitMix64::new(seed);
    let mut q = vec![0.0; model.dof()];
    let mut always: Option<BTreeSet<[usize; 2]>> = None;
    for _ in 0..samples {
        for (v, j) in q.iter_mut().zip(&model.joints) {
            let (lo, hi) = if j.limits.is_continuous() {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (j.limits.q_min, j.limits.q_max)
            };
            *v = rng.uniform(lo, hi);
        }
        let now: BTreeSet<[usize; 2]> = cm
            .collisions(&mut data, &q, &[], 0.0)
            .iter()
            .filter(|c| c.b.body != Body::Environment)
            .filter_map(|c| Some([c.a.body.chain_index()?, c.b.body.chain_index()?]))
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        let kept: BTreeSet<[usize; 2]> = match always {
            None => now,
            Some(prev) => prev.intersection(&now).copied().collect(),
        };
        if kept.is_empty() {
            return Ok(Vec::new());
        }
        always = Some(kept);
    }
    Ok(always
        .unwrap_or_default()
        .into_iter()
        .map(|bodies| SkipPair {
            bodies,
            reason: format!("always in collision in {samples} samples"),
        })
        .collect())
}
