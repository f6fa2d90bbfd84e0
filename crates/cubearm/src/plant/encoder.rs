//! What the module's encoder and velocity estimate let the host see.

/// Position resolution, rad. Paper II-A: with the 2000 slots/rotation encoder "the
/// repetition/measurement precision is about 0.02 deg".
pub const ENCODER_STEP: f64 = 0.02 * std::f64::consts::PI / 180.0;

/// `x` rounded to the nearest multiple of `step`; `step <= 0` leaves `x` as it is.
pub fn quantise(x: f64, step: f64) -> f64 {
    if step > 0.0 {
        (x / step).round() * step
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_to_the_nearest_step() {
        let s = ENCODER_STEP;
        assert_eq!(quantise(0.0, s), 0.0);
        assert_eq!(quantise(0.4 * s, s), 0.0);
        assert_eq!(quantise(0.6 * s, s), s);
        assert_eq!(quantise(-2.7 * s, s), -3.0 * s);
        assert_eq!(quantise(1.234, 0.0), 1.234);
    }

    #[test]
    fn the_error_is_at_most_half_a_step() {
        for k in 0..10_000 {
            let x = -3.0 + 6.0 * k as f64 / 10_000.0;
            assert!((quantise(x, ENCODER_STEP) - x).abs() <= ENCODER_STEP / 2.0 + 1e-15);
        }
        assert!((ENCODER_STEP - 3.4907e-4).abs() < 1e-8);
    }
}
