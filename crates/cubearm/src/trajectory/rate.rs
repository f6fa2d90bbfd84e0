//! Sampling at a rate, bounded: which rates are accepted and how many samples one call may take.

use super::TrajectoryError;

/// The lowest sample rate accepted, Hz.
pub const MIN_RATE_HZ: f64 = 1.0;

/// The highest sample rate accepted, Hz: 100 samples on the planner's shortest interval (1 ms).
pub const MAX_RATE_HZ: f64 = 100_000.0;

/// The most joint-samples (time samples x joints) one check or sampling call may take: 20
/// million, under a second of work for the dense check and 0.6 GB of sampled state; 6 joints at
/// 1 kHz for 55 minutes. The same cap as the Python package's `_bounds.MAX_JOINT_SAMPLES`.
pub const MAX_JOINT_SAMPLES: usize = 20_000_000;

/// The number of samples of `duration` s at `rate_hz` (the times of [`sample_times`]), after
/// checking the rate and the cap on `samples x joints`.
///
/// # Arguments
/// * `name` - the rate's name in messages, e.g. `"rate_hz"`.
/// * `rate_hz` - samples per second, in `[MIN_RATE_HZ, MAX_RATE_HZ]`.
/// * `duration` - the trajectory's duration, s (>= 0, finite).
/// * `joints` - joints per sample.
///
/// # Errors
/// [`TrajectoryError::Rate`] for a rate out of range or not finite,
/// [`TrajectoryError::TooManySamples`] above [`MAX_JOINT_SAMPLES`] (saying which rate fits).
///
/// # Example
/// ```
/// use cubearm::trajectory::sample_count;
/// assert_eq!(sample_count("rate_hz", 1000.0, 2.0, 6).unwrap(), 2001);
/// assert_eq!(sample_count("rate_hz", 1000.0, 2.0005, 6).unwrap(), 2002); // plus the end
/// assert!(sample_count("rate_hz", 1e9, 2.0, 6).is_err());
/// ```
pub fn sample_count(
    name: &'static str,
    rate_hz: f64,
    duration: f64,
    joints: usize,
) -> Result<usize, TrajectoryError> {
    if !(rate_hz.is_finite() && (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate_hz)) {
        return Err(TrajectoryError::Rate {
            name,
            value: rate_hz,
            min: MIN_RATE_HZ,
            max: MAX_RATE_HZ,
        });
    }
    let cap = MAX_JOINT_SAMPLES;
    let span = duration * rate_hz;
    let too_many = |samples: usize| TrajectoryError::TooManySamples {
        what: format!("{name} = {rate_hz} Hz over {duration} s"),
        samples,
        joints,
        cap,
        hint: format!(
            "; use at most {:.4} Hz",
            cap as f64 / (joints.max(1) as f64 * duration.max(1e-300))
        ),
    };
    if !(span.is_finite() && span * joints as f64 <= 2.0 * cap as f64) {
        // far too many to count exactly in a usize: say roughly how many
        let samples = if span < usize::MAX as f64 {
            span as usize
        } else {
            usize::MAX
        };
        return Err(too_many(samples));
    }
    let (last, end) = last_index(rate_hz, duration);
    let n = last + 1 + usize::from(end);
    if n * joints > cap {
        return Err(too_many(n));
    }
    Ok(n)
}

/// The largest `k` with `k / rate <= duration`, and whether `duration` itself comes after it.
fn last_index(rate_hz: f64, duration: f64) -> (usize, bool) {
    let mut k = (duration * rate_hz).floor().max(0.0) as usize;
    // the product may round up across an integer: step back until k / rate is inside
    while k > 0 && k as f64 / rate_hz > duration {
        k -= 1;
    }
    (k, (k as f64 / rate_hz) < duration)
}

/// The sample times of `duration` s at `rate_hz`: `k / rate_hz` for `k = 0, 1, ...` up to
/// `duration`, plus `duration` itself when it falls between two (so the end is always checked).
/// The rate and the cap are checked as in [`sample_count`].
///
/// # Errors
/// As [`sample_count`].
pub fn sample_times(
    name: &'static str,
    rate_hz: f64,
    duration: f64,
    joints: usize,
) -> Result<Vec<f64>, TrajectoryError> {
    let n = sample_count(name, rate_hz, duration, joints)?;
    Ok((0..n)
        .map(|k| sample_time(k, n, rate_hz, duration))
        .collect())
}

/// Sample `k` of the `n` times of [`sample_times`] (computed, not stored).
#[inline(always)]
pub(crate) fn sample_time(k: usize, n: usize, rate_hz: f64, duration: f64) -> f64 {
    if k + 1 == n {
        // the end: either after the last k / rate, or equal to it
        duration
    } else {
        k as f64 / rate_hz
    }
}
