//! Link faults as data: loss, duplication, reordering and delay drawn from one seeded RNG,
//! the delay line that holds messages until they are due, and the flying mock's GPS noise.
//!
//! Owns the fault settings and their draws, shared by the mock autopilot (on its socket)
//! and the protocol tests' simulated link, and the seeded position noise the simulated
//! vehicle reports with. Must not: read the clock (every call takes `now`), touch sockets
//! or know what the messages mean.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};

/// How long a reordered message is held back, so later ones overtake it.
pub const REORDER_HOLD: Duration = Duration::from_millis(15);

/// Faults injected on a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Faults {
    /// Probability each message is lost, in each direction.
    pub loss: f64,
    /// Probability each message is delivered twice, in each direction.
    pub duplicate: f64,
    /// Probability each message is held back [`REORDER_HOLD`] and overtaken, in each
    /// direction.
    pub reorder: f64,
    /// Fixed delay added to each message the faulty side sends.
    pub delay: Duration,
    /// RNG seed: the same seed gives the same fault draws.
    pub seed: u64,
}

impl Default for Faults {
    fn default() -> Self {
        Self {
            loss: 0.0,
            duplicate: 0.0,
            reorder: 0.0,
            delay: Duration::ZERO,
            seed: 1,
        }
    }
}

/// A fault probability outside 0..=1.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the {fault} probability is {value}, expected a fraction between 0 and 1")]
pub struct FaultError {
    /// Which fault: `loss`, `duplicate` or `reorder`.
    pub fault: &'static str,
    /// The probability given.
    pub value: f64,
}

impl Faults {
    /// Checks every probability is a fraction.
    ///
    /// Fails with the first probability outside 0..=1 (or NaN).
    pub fn check(&self) -> Result<(), FaultError> {
        for (fault, value) in [
            ("loss", self.loss),
            ("duplicate", self.duplicate),
            ("reorder", self.reorder),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(FaultError { fault, value });
            }
        }
        Ok(())
    }
}

/// Messages waiting for their time, in due order (ties by arrival).
#[derive(Debug, Clone)]
pub struct DelayLine<T> {
    queue: BTreeMap<(Instant, u64), T>,
    counter: u64,
}

impl<T> Default for DelayLine<T> {
    fn default() -> Self {
        Self {
            queue: BTreeMap::new(),
            counter: 0,
        }
    }
}

impl<T> DelayLine<T> {
    /// Queues `item`, due at `due`.
    pub fn push(&mut self, due: Instant, item: T) {
        self.counter += 1;
        self.queue.insert((due, self.counter), item);
    }

    /// When the first message is due, if any is waiting.
    pub fn next_due(&self) -> Option<Instant> {
        self.queue.keys().next().map(|(t, _)| *t)
    }

    /// The first message, if it is due at `now`.
    pub fn pop_due(&mut self, now: Instant) -> Option<T> {
        let key = *self.queue.keys().next()?;
        if key.0 > now {
            return None;
        }
        self.queue.remove(&key)
    }
}

/// The fault draws of one link: [`Faults`] and the seeded RNG every draw comes from.
#[derive(Debug, Clone)]
pub struct Injector {
    faults: Faults,
    rng: SmallRng,
}

impl Injector {
    /// Draws for `faults`, from an RNG seeded with `faults.seed`.
    pub fn new(faults: Faults) -> Self {
        Self {
            faults,
            rng: SmallRng::seed_from_u64(faults.seed),
        }
    }

    /// The settings drawn from.
    pub fn faults(&self) -> &Faults {
        &self.faults
    }

    /// Draws the faults for one message sent at `now` and queues its copies on `line`,
    /// `delay` later (held back further when reordered). Returns how many copies were
    /// queued: 0 when the message is lost.
    pub fn inject<T: Clone>(
        &mut self,
        line: &mut DelayLine<T>,
        delay: Duration,
        now: Instant,
        item: T,
    ) -> usize {
        let faults = self.faults;
        if faults.loss > 0.0 && self.rng.random_bool(faults.loss) {
            return 0;
        }
        let copies = if faults.duplicate > 0.0 && self.rng.random_bool(faults.duplicate) {
            2
        } else {
            1
        };
        for _ in 0..copies {
            let hold = if faults.reorder > 0.0 && self.rng.random_bool(faults.reorder) {
                REORDER_HOLD
            } else {
                Duration::ZERO
            };
            line.push(now + delay + hold, item.clone());
        }
        copies
    }
}

/// Seeded GPS noise: independent Gaussian errors east and north, drawn for each reported
/// position.
#[derive(Debug, Clone)]
pub struct GpsNoise {
    sigma_m: f64,
    rng: SmallRng,
}

impl GpsNoise {
    /// Errors of standard deviation `sigma_m` in each axis (0: none), from an RNG seeded
    /// with `seed`.
    pub fn new(sigma_m: f64, seed: u64) -> Self {
        Self {
            sigma_m,
            rng: SmallRng::seed_from_u64(seed),
        }
    }

    /// The next error, metres east and north (Box–Muller from two uniform draws).
    pub fn draw(&mut self) -> [f64; 2] {
        if self.sigma_m <= 0.0 {
            return [0.0; 2];
        }
        // 1 − u is in (0, 1], so the logarithm is finite.
        let u: f64 = 1.0 - self.rng.random::<f64>();
        let angle = std::f64::consts::TAU * self.rng.random::<f64>();
        let r = self.sigma_m * (-2.0 * u.ln()).sqrt();
        [r * angle.cos(), r * angle.sin()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_probabilities_are_named_without_flags() {
        let faults = Faults {
            duplicate: 1.5,
            ..Faults::default()
        };
        let err = faults.check().unwrap_err();
        assert_eq!(err.fault, "duplicate");
        assert!(!err.to_string().contains("--"), "{err}");
        assert!(Faults::default().check().is_ok());
    }

    #[test]
    fn the_same_seed_draws_the_same_faults_and_the_line_keeps_due_order() {
        let faults = Faults {
            loss: 0.3,
            duplicate: 0.3,
            reorder: 0.3,
            delay: Duration::from_millis(5),
            seed: 7,
        };
        let now = Instant::now();
        let draw = || {
            let mut injector = Injector::new(faults);
            let mut line = DelayLine::default();
            for i in 0..200u32 {
                injector.inject(&mut line, faults.delay, now, i);
            }
            let mut out = Vec::new();
            let mut last = now;
            while let Some(due) = line.next_due() {
                assert!(due >= last, "due order");
                last = due;
                out.push(line.pop_due(due).unwrap());
            }
            out
        };
        let first = draw();
        assert_eq!(first, draw());
        assert!(first.len() < 260 && first.len() > 140, "{}", first.len());
    }

    #[test]
    fn gps_noise_has_the_asked_spread_and_repeats_with_its_seed() {
        let draws = |seed| {
            let mut noise = GpsNoise::new(0.3, seed);
            (0..4000).map(|_| noise.draw()).collect::<Vec<_>>()
        };
        let a = draws(5);
        assert_eq!(a, draws(5));
        assert_ne!(a, draws(6));
        let n = a.len() as f64;
        for axis in 0..2 {
            let mean = a.iter().map(|d| d[axis]).sum::<f64>() / n;
            let sd = (a.iter().map(|d| (d[axis] - mean).powi(2)).sum::<f64>() / n).sqrt();
            assert!(mean.abs() < 0.02 && (sd - 0.3).abs() < 0.02, "{mean} {sd}");
        }
        assert_eq!(GpsNoise::new(0.0, 5).draw(), [0.0; 2]);
    }
}
