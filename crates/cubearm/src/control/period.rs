//! The mean sampling period of a joint from its measurement time stamps, to redesign the gains for
//! the period the bus really achieves (paper IV).

use crate::error::{Error, Result};

/// Mean interval (s) between consecutive time stamps `times` (s, increasing):
/// `(t_last - t_first) / (n - 1)`.
///
/// # Errors
/// [`Error::Input`] with fewer than two stamps, non-finite stamps, or a non-positive mean.
pub fn mean_period(times: &[f64]) -> Result<f64> {
    if times.len() < 2 {
        return Err(Error::Input(format!(
            "a mean period needs at least 2 time stamps, got {}",
            times.len()
        )));
    }
    if let Some(t) = times.iter().find(|t| !t.is_finite()) {
        return Err(Error::Input(format!("time stamps must be finite, got {t}")));
    }
    let mean = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    if mean <= 0.0 {
        return Err(Error::Input(format!(
            "time stamps must increase, got a mean period of {mean} s"
        )));
    }
    Ok(mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_of_regular_and_irregular_stamps() {
        let t: Vec<f64> = (0..11).map(|k| 0.5 + 0.0164 * k as f64).collect();
        assert!((mean_period(&t).unwrap() - 0.0164).abs() < 1e-15);
        assert!((mean_period(&[0.0, 0.01, 0.03]).unwrap() - 0.015).abs() < 1e-15);
    }

    #[test]
    fn rejects_too_few_or_bad_stamps() {
        assert!(mean_period(&[1.0]).is_err());
        assert!(mean_period(&[1.0, f64::NAN]).is_err());
        assert!(mean_period(&[1.0, 0.5]).is_err());
    }
}
