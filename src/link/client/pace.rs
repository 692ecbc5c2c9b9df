//! Resend pacing shared by every operation: the measured round trip, the back-off after
//! resends without progress, and the time of last progress that the give-up time counts
//! from.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use crate::wire::protocol::Settings;

/// The resend interval before any round trip has been measured.
const INITIAL_RESEND: Duration = Duration::from_millis(250);
/// Resends without progress double the interval at most this often: losses on a radio
/// link are random rather than congestion, and waiting longer only loses time.
const MAX_DOUBLINGS: u32 = 2;

/// Round-trip samples kept for the estimate.
const SAMPLES: usize = 8;

/// Resend pacing: the measured round trip, the back-off, and the time of last progress.
///
/// The round trip is estimated low on purpose: the second smallest of the last
/// [`SAMPLES`] samples. Many samples are inflated by things that are not the path (a
/// vehicle's own re-request timer answering for a lost request, a reordered packet), and an
/// inflated estimate would make us wait for the vehicle's pace, which is what pipelining is
/// there to avoid.
#[derive(Debug, Clone)]
pub(super) struct Pace {
    pub(super) last_progress: Instant,
    pub(super) next_resend: Instant,
    backoff: u32,
    samples: VecDeque<Duration>,
}

impl Pace {
    pub(super) fn new(now: Instant, settings: &Settings) -> Self {
        let mut pace = Self {
            last_progress: now,
            next_resend: now,
            backoff: 0,
            samples: VecDeque::with_capacity(SAMPLES),
        };
        pace.next_resend = now + pace.interval(settings);
        pace
    }

    /// The round-trip estimate, once there is a sample.
    pub(super) fn rtt(&self) -> Option<Duration> {
        let mut sorted: Vec<Duration> = self.samples.iter().copied().collect();
        sorted.sort();
        sorted.get(1).or(sorted.first()).copied()
    }

    /// The resend interval: four estimated round trips (at least `min_resend`), doubled
    /// (at most [`MAX_DOUBLINGS`] times) after resends without progress, never beyond the
    /// protocol timeout.
    pub(super) fn interval(&self, settings: &Settings) -> Duration {
        if !settings.fast_resend {
            return settings.timeout;
        }
        let base = self.rtt().map_or(INITIAL_RESEND, |r| r * 4);
        let base = base.clamp(settings.min_resend, settings.timeout);
        base.saturating_mul(1 << self.backoff.min(MAX_DOUBLINGS))
            .min(settings.timeout)
    }

    /// Takes the time from the last send of a message to its answer as a round-trip
    /// sample. Karn's rule would drop every resent message's sample, which on a lossy link
    /// leaves only the inflated ones (answers from the vehicle's own re-request timer);
    /// an answer to an earlier copy makes a sample too short instead, which the low
    /// quantile tolerates once and `min_resend` bounds.
    pub(super) fn observe(&mut self, last_sent_at: Instant, now: Instant) {
        if self.samples.len() == SAMPLES {
            self.samples.pop_front();
        }
        self.samples
            .push_back(now.saturating_duration_since(last_sent_at));
    }

    pub(super) fn progress(&mut self, now: Instant, settings: &Settings) {
        self.last_progress = now;
        self.backoff = 0;
        self.next_resend = now + self.interval(settings);
    }

    pub(super) fn resent(&mut self, now: Instant, settings: &Settings) {
        self.backoff = self.backoff.saturating_add(1);
        self.next_resend = now + self.interval(settings);
    }

    pub(super) fn give_up_at(&self, settings: &Settings) -> Instant {
        self.last_progress + settings.give_up_after()
    }

    /// True when a message sent at `sent_at` went out less than one estimated round trip
    /// ago (at most `min_resend`): a request arriving now crossed it.
    pub(super) fn just_sent(
        &self,
        sent_at: Option<Instant>,
        now: Instant,
        settings: &Settings,
    ) -> bool {
        let window = self
            .rtt()
            .map_or(settings.min_resend, |r| r.min(settings.min_resend));
        sent_at.is_some_and(|t| now.saturating_duration_since(t) < window)
    }

    /// True when a message sent at `sent_at` went out less than a resend interval ago.
    pub(super) fn recently(
        &self,
        sent_at: Option<Instant>,
        now: Instant,
        settings: &Settings,
    ) -> bool {
        let fresh = Self {
            backoff: 0,
            ..self.clone()
        };
        sent_at.is_some_and(|t| now.saturating_duration_since(t) < fresh.interval(settings))
    }
}
