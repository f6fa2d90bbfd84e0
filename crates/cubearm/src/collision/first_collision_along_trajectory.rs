//! Checking a whole trajectory with a step that provably covers the motion between samples.

use super::{CollisionData, CollisionError, CollisionModel, Obb, TrajectoryHit};
use crate::model::{check_len, JointVec, MAX_DOF};

/// Largest number of samples [`first_collision_along_trajectory`] takes (about 100 s of checks
/// at 1 us each); more gives [`CollisionError::TooManySamples`].
pub const MAX_TRAJECTORY_SAMPLES: u64 = 100_000_000;

/// The first time along a trajectory at which the robot comes closer than `margin` to itself or
/// to the environment, with a time step chosen so that nothing between two samples is missed.
///
/// # Why nothing is missed
/// With `|qd_j| <= V_j`, a point of link `k` moves at most at `s = sum_{j <= k} V_j r_{j,k}`
/// ([`CollisionModel::max_point_speed`]). The samples are `dt <= margin / (2 s)` apart
/// ([`CollisionModel::trajectory_step`]), so at any time `t` every box point is within
/// `s dt / 2 <= margin / 4` of where it was at the nearest sample. If two boxes touch at `t`,
/// they were at most `margin / 2 < margin` apart at that sample, which reports them (and so does
/// any instant where they are closer than `margin / 2`). Pairs the model skips as unreachable
/// cannot touch within the joint limits widened by the padding `p`; as `dt <= p / (2 max V_j)`,
/// a configuration outside those limits is within `p / 4` of the nearest sample, which is then
/// more than `p / 2` outside the limits, where checks test those pairs too.
///
/// # Arguments
/// * `model`, `data` - the collision model and its scratch.
/// * `trajectory` - writes the joint values (rad or m, the model's dof) at time `t` (s), for `t`
///   in `[0, duration]`, into its second argument.
/// * `duration` - s, finite and >= 0.
/// * `max_velocity` - `V_j`, rad/s: bounds the trajectory must respect (e.g. the planner's
///   velocity limits). Checked between samples (the mean speed over each step), which catches
///   gross violations but cannot prove the bound.
/// * `env` - environment boxes, world frame.
/// * `margin` - m, finite and > 0.
///
/// # Returns
/// `Ok(Some(hit))` at the first sample that collides, `Ok(None)` if none does.
///
/// # Errors
/// [`CollisionError::InvalidMargin`], [`CollisionError::InvalidDuration`],
/// [`CollisionError::InvalidVelocityBound`], [`CollisionError::InvalidBox`],
/// [`CollisionError::TooManySamples`]; [`CollisionError::VelocityBoundExceeded`] or
/// [`CollisionError::NonFiniteTrajectory`] when the trajectory breaks its bounds.
///
/// # Example
/// ```
/// use cubearm::collision::{first_collision_along_trajectory, CollisionModel, CollisionOptions, Obb};
/// use nalgebra::Vector3;
/// let text = cubearm::model::builtin_toml("powercube6").unwrap().to_string()
///     + "[[base_box]]\ncenter = [0.0, 0.0, 0.045]\nsize = [0.09, 0.09, 0.09]\n";
/// let robot = cubearm::Robot::from_toml(&text, "pc6").unwrap();
/// let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
/// let mut data = model.data();
/// let hit = first_collision_along_trajectory(
///     &model, &mut data, |t, q| q.copy_from_slice(&[0.0, -t, 0.0, 0.0, 0.0, 0.0]), 1.0, &[1.0; 6], &[], 0.01,
/// ).unwrap();
/// assert!(hit.is_none()); // no link boxes: nothing can collide
/// ```
pub fn first_collision_along_trajectory<F>(
    model: &CollisionModel,
    data: &mut CollisionData,
    mut trajectory: F,
    duration: f64,
    max_velocity: &[f64],
    env: &[Obb],
    margin: f64,
) -> Result<Option<TrajectoryHit>, CollisionError>
where
    F: FnMut(f64, &mut [f64]),
{
    let dof = model.model().dof();
    check_len(
        "first_collision_along_trajectory: max_velocity",
        dof,
        max_velocity.len(),
    );
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(CollisionError::InvalidDuration(duration));
    }
    for (index, e) in env.iter().enumerate() {
        e.validate().map_err(|err| match err {
            CollisionError::InvalidBox { message, .. } => {
                CollisionError::InvalidBox { index, message }
            }
            other => other,
        })?;
    }
    let step = model.trajectory_step(max_velocity, margin)?;
    let needed = (duration / step).ceil();
    if needed > MAX_TRAJECTORY_SAMPLES as f64 {
        return Err(CollisionError::TooManySamples {
            needed,
            step,
            limit: MAX_TRAJECTORY_SAMPLES,
        });
    }
    let n = needed as u64;
    let dt = if n == 0 { 0.0 } else { duration / n as f64 };
    // without padding the unreachable pairs are tested at every sample (see above)
    let force_all = model.options().limit_padding == 0.0;
    let (mut q, mut prev) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
    for i in 0..=n {
        let t = if i == n { duration } else { i as f64 * dt };
        trajectory(t, &mut q[..dof]);
        let q = &q[..dof];
        if let Some(j) = q.iter().position(|v| !v.is_finite()) {
            return Err(CollisionError::NonFiniteTrajectory { joint: j + 1, t });
        }
        if i > 0 {
            let p = &prev[..dof];
            for j in 0..dof {
                let speed = (q[j] - p[j]).abs() / dt;
                if speed > max_velocity[j] * (1.0 + 1e-9) + 1e-12 / dt {
                    return Err(CollisionError::VelocityBoundExceeded {
                        joint: j + 1,
                        t,
                        speed,
                        bound: max_velocity[j],
                    });
                }
            }
        }
        let mut first = None;
        model.run(data, q, env, margin, force_all, &mut |c| {
            first = Some(c);
            true
        });
        if let Some(contact) = first {
            let q: JointVec = q.iter().copied().collect();
            return Ok(Some(TrajectoryHit { t, q, contact }));
        }
        prev[..dof].copy_from_slice(q);
    }
    Ok(None)
}
