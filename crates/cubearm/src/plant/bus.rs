//! When each module is served on the shared CAN bus: one transaction after another, each in its
//! own slot of the cycle, with a seeded random jitter.

use super::rng::SplitMix64;
use crate::error::{Error, Result};

/// Paper IV: "the time between two forthcoming extended ramp motion command to the same motor
/// was approximately 16.4 ms" with six modules on the bus, s.
pub const PAPER_PERIOD: f64 = 0.0164;

/// The timing of the bus transactions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusTiming {
    /// Nominal time from one module's measurement to the next module's, s.
    pub slot: f64,
    /// Each slot lasts `slot + x` with `x` uniform in `[-jitter, jitter]`, s (`< slot`).
    pub jitter: f64,
    /// Time from a module's measurement to the moment its command reaches it, s.
    pub latency: f64,
}

impl BusTiming {
    /// The paper's bus: six modules in [`PAPER_PERIOD`], so a slot of 2.73 ms (an arm of `n`
    /// modules on this bus has a cycle of `n` such slots).
    ///
    /// Jitter 0.1 ms: chosen, a few per cent of a slot, because the paper reports only the mean
    /// period and time-stamps every sample to absorb the spread.
    /// Latency 2/3 of a slot: moveRampExtended is three round trips (protocol notes) and the
    /// motion starts with the third, so the command lands about two round trips after the module
    /// reported its position.
    pub fn paper() -> Self {
        let slot = PAPER_PERIOD / 6.0;
        BusTiming {
            slot,
            jitter: 1e-4,
            latency: slot * 2.0 / 3.0,
        }
    }

    /// Exactly `period / modules` per slot (s), no jitter, commands effective at once: the
    /// timing under which the discrete design is exact for a cycle of `modules` readings.
    pub fn exact(period: f64, modules: usize) -> Self {
        BusTiming {
            slot: period / modules as f64,
            jitter: 0.0,
            latency: 0.0,
        }
    }

    /// Nominal cycle period of `modules` slots, s.
    pub fn period(&self, modules: usize) -> f64 {
        self.slot * modules as f64
    }

    /// # Errors
    /// [`Error::Input`] unless `slot > 0`, `0 <= jitter < slot` and `latency >= 0`, all finite.
    pub fn check(&self) -> Result<()> {
        let ok = self.slot.is_finite()
            && self.slot > 0.0
            && self.jitter.is_finite()
            && (0.0..self.slot).contains(&self.jitter)
            && self.latency.is_finite()
            && self.latency >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(Error::Input(format!(
                "bus timing needs slot > 0, 0 <= jitter < slot, latency >= 0 (s), got {self:?}"
            )))
        }
    }
}

/// The running bus clock: hands out the time of each next transaction.
#[derive(Debug, Clone)]
pub struct BusClock {
    timing: BusTiming,
    rng: SplitMix64,
    seed: u64,
    /// Transactions handed out, and the sum of their slots' jitter (s): the time of the next one
    /// is `count * slot + jitter_sum`, so that without jitter it is exact.
    count: u64,
    jitter_sum: f64,
    last: f64,
}

impl BusClock {
    /// A clock whose first transaction is at 0 s; `seed` fixes the jitter.
    ///
    /// # Errors
    /// As [`BusTiming::check`].
    pub fn new(timing: BusTiming, seed: u64) -> Result<Self> {
        timing.check()?;
        Ok(BusClock {
            timing,
            rng: SplitMix64::new(seed),
            seed,
            count: 0,
            jitter_sum: 0.0,
            last: 0.0,
        })
    }

    /// Back to 0 s with the jitter sequence from its start.
    pub fn restart(&mut self) {
        *self = BusClock {
            rng: SplitMix64::new(self.seed),
            count: 0,
            jitter_sum: 0.0,
            last: 0.0,
            ..self.clone()
        };
    }

    /// Time of the next transaction (s), then moves the clock on by one slot.
    pub fn next_slot(&mut self) -> f64 {
        let t = self.count as f64 * self.timing.slot + self.jitter_sum;
        let j = self.timing.jitter;
        if j > 0.0 {
            self.jitter_sum += self.rng.uniform(-j, j);
        }
        self.count += 1;
        self.last = t;
        t
    }

    /// Time of the latest transaction, s.
    pub fn last(&self) -> f64 {
        self.last
    }

    /// The timing this clock follows.
    pub fn timing(&self) -> &BusTiming {
        &self.timing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_slots_are_a_sixth_of_16_4_ms() {
        let b = BusTiming::paper();
        assert!((b.slot - 0.0164 / 6.0).abs() < 1e-15);
        assert!((b.period(6) - 0.0164).abs() < 1e-15);
    }

    #[test]
    fn exact_timing_gives_exact_offsets() {
        let mut c = BusClock::new(BusTiming::exact(0.0164, 6), 1).unwrap();
        for k in 0..600 {
            assert_eq!(c.next_slot(), k as f64 * (0.0164 / 6.0));
        }
    }

    #[test]
    fn jittered_slots_stay_within_the_jitter_and_average_to_the_slot() {
        let timing = BusTiming::paper();
        let mut c = BusClock::new(timing, 42).unwrap();
        let n = 60_000;
        let t: Vec<f64> = (0..n).map(|_| c.next_slot()).collect();
        for w in t.windows(2) {
            let d = w[1] - w[0];
            assert!((d - timing.slot).abs() <= timing.jitter + 1e-15, "{d}");
        }
        // Mean of n uniform jitters: standard error 1e-4 / sqrt(3 n) = 2.4e-7 s.
        let mean = (t[n - 1] - t[0]) / (n - 1) as f64;
        assert!((mean - timing.slot).abs() < 2e-6);
    }

    #[test]
    fn restart_repeats_the_sequence() {
        let mut c = BusClock::new(BusTiming::paper(), 9).unwrap();
        let a: Vec<f64> = (0..50).map(|_| c.next_slot()).collect();
        c.restart();
        let b: Vec<f64> = (0..50).map(|_| c.next_slot()).collect();
        assert_eq!(a, b);
    }

    #[test]
    fn rejects_impossible_timings() {
        let mut t = BusTiming::paper();
        t.jitter = t.slot;
        assert!(t.check().is_err());
        t = BusTiming::paper();
        t.slot = 0.0;
        assert!(t.check().is_err());
        t = BusTiming::paper();
        t.latency = -1.0;
        assert!(BusClock::new(t, 0).is_err());
    }
}
