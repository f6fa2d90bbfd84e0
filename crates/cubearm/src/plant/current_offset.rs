//! The error of the motor current model as the paper measured it (V-D): "a variating shift between
//! measured and computed currents", the largest positive difference "in the range of 5 A".

use super::rng::SplitMix64;

/// A seeded, slowly varying offset, A:
/// `mean + amplitude (0.6 sin(2 pi t / 4 s + phi1) + 0.4 sin(2 pi t / 9.7 s + phi2))`,
/// so always within `mean +- amplitude`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentOffset {
    /// Mean offset, A.
    pub mean: f64,
    /// Largest deviation from the mean, A.
    pub amplitude: f64,
    phases: [f64; 2],
}

/// Periods of the two components, s. Chosen: seconds, slower than the via-point intervals of a
/// trajectory, because the paper's shift varies over the run rather than from sample to sample;
/// not commensurate, so the sum does not repeat within a run.
const PERIODS: [f64; 2] = [4.0, 9.7];
/// Weights of the two components (sum 1, so `amplitude` is the bound). Chosen.
const WEIGHTS: [f64; 2] = [0.6, 0.4];

impl CurrentOffset {
    /// The paper's error: between -1 A and +5 A (mean 2 A, amplitude 3 A), so the largest positive
    /// difference is the paper's 5 A; phases from `seed`.
    pub fn paper(seed: u64) -> Self {
        Self::new(2.0, 3.0, seed)
    }

    /// Offset with `mean` and `amplitude` (A), phases from `seed`.
    pub fn new(mean: f64, amplitude: f64, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let tau = std::f64::consts::TAU;
        CurrentOffset {
            mean,
            amplitude,
            phases: [rng.uniform(0.0, tau), rng.uniform(0.0, tau)],
        }
    }

    /// No model error.
    pub fn none() -> Self {
        Self::new(0.0, 0.0, 0)
    }

    /// The offset at time `t` (s), A.
    pub fn at(&self, t: f64) -> f64 {
        let tau = std::f64::consts::TAU;
        let wave: f64 = (0..2)
            .map(|i| WEIGHTS[i] * (tau * t / PERIODS[i] + self.phases[i]).sin())
            .sum();
        self.mean + self.amplitude * wave
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stays_within_its_bounds_and_reaches_near_them() {
        let o = CurrentOffset::paper(3);
        let v: Vec<f64> = (0..20_000).map(|k| o.at(k as f64 * 0.01)).collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        assert!(lo >= -1.0 - 1e-12 && hi <= 5.0 + 1e-12);
        // Over 200 s both components line up closely at some point.
        assert!(hi > 4.5 && lo < -0.5, "{lo} {hi}");
    }

    #[test]
    fn varies_slowly() {
        let o = CurrentOffset::paper(5);
        // Largest slope: 3 A x 2 pi (0.6 / 4 s + 0.4 / 9.7 s) = 3.6 A/s.
        for k in 0..1000 {
            let t = k as f64 * 0.0164;
            assert!((o.at(t + 0.0164) - o.at(t)).abs() <= 3.61 * 0.0164);
        }
    }

    #[test]
    fn seeds_fix_the_phases() {
        assert_eq!(CurrentOffset::paper(8), CurrentOffset::paper(8));
        assert_ne!(
            CurrentOffset::paper(8).at(1.0),
            CurrentOffset::paper(9).at(1.0)
        );
        assert_eq!(CurrentOffset::none().at(3.0), 0.0);
    }
}
