//! Fence breaches in flight, as the vehicle reports them: ArduPilot's FENCE_STATUS (162),
//! asked for at [`FENCE_HZ`] when the plan is zoned, and PX4's geofence STATUSTEXT
//! ([`crate::wire::zones::PX4_BREACH_TEXTS`], read by the link; PX4 streams no FENCE_STATUS). The flight
//! only records: it never acts on a breach (the vehicle's own breach action does).
//!
//! ArduPilot counts breaches since boot: the flight counts from its first FENCE_STATUS
//! (a breach in force then is one), and a breach's time is the report's `breach_time`, on
//! the vehicle's clock (flight.csv's `t_s`). A PX4 text has no time of its own: it is
//! placed at the last position report's.

use super::{Event, Flight, Sample};
use crate::fly::fence::FenceReport;
use crate::geofence::BreachKind;
use crate::mission::Autopilot;

/// FENCE_STATUS is asked for at this rate, Hz: its `breach_count` and `breach_time` keep
/// every breach between two reports, so a second's resolution loses none; only
/// `breach_status` (flight.csv's `fence_breached`) is sampled at it.
pub const FENCE_HZ: f64 = 1.0;

/// Where the breaches were read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BreachSource {
    /// ArduPilot's FENCE_STATUS.
    FenceStatus,
    /// PX4's geofence STATUSTEXT.
    StatusText,
}

impl BreachSource {
    /// Its name in flight.json.
    pub fn name(self) -> &'static str {
        match self {
            BreachSource::FenceStatus => "FENCE_STATUS",
            BreachSource::StatusText => "STATUSTEXT",
        }
    }

    /// How `autopilot` reports breaches (ArduPilot's way for any other family).
    pub fn of(autopilot: Option<Autopilot>) -> Self {
        match autopilot {
            Some(Autopilot::Px4) => BreachSource::StatusText,
            _ => BreachSource::FenceStatus,
        }
    }
}

/// What flight.json says of the fence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BreachRecord {
    pub source: BreachSource,
    /// FENCE_STATUS messages received, or PX4 breach texts matched.
    pub reports: u32,
    /// Breaches during the flight.
    pub breaches: u32,
    /// When the first and the last of them began, vehicle time (s since boot).
    pub first_t_s: Option<f64>,
    pub last_t_s: Option<f64>,
    /// The kind of the last breach.
    pub kind: Option<BreachKind>,
}

impl BreachRecord {
    /// In a word: "not reported" when ArduPilot sent no FENCE_STATUS at all (its fence
    /// off, or the stream refused), "no breach" when it reported none, "no breach
    /// reported" for PX4 (which says nothing while inside), else "breached".
    pub fn status(&self) -> &'static str {
        match (self.source, self.reports, self.breaches) {
            (_, _, b) if b > 0 => "breached",
            (BreachSource::FenceStatus, 0, _) => "not reported",
            (BreachSource::FenceStatus, _, _) => "no breach",
            (BreachSource::StatusText, _, _) => "no breach reported",
        }
    }
}

/// The flight's count of breaches.
#[derive(Debug, Clone, Default)]
pub(super) struct Breaches {
    /// ArduPilot's count before the flight's first report.
    baseline: Option<u16>,
    /// The last FENCE_STATUS said the vehicle is outside.
    breached: Option<bool>,
    reports: u32,
    breaches: u32,
    first_t_s: Option<f64>,
    last_t_s: Option<f64>,
    kind: Option<BreachKind>,
}

impl Breaches {
    /// `n` breaches began at vehicle time `t_s`, the last of `kind`.
    fn add(&mut self, n: u32, t_s: f64, kind: Option<BreachKind>) -> bool {
        if n == 0 {
            return false;
        }
        self.breaches += n;
        self.first_t_s.get_or_insert(t_s);
        self.last_t_s = Some(t_s);
        self.kind = kind.or(self.kind);
        true
    }

    /// A FENCE_STATUS: true when it shows breaches the last did not.
    fn on_status(&mut self, r: &FenceReport) -> bool {
        self.reports += 1;
        let baseline = *self
            .baseline
            .get_or_insert(r.count.saturating_sub(u16::from(r.breached)));
        self.breached = Some(r.breached);
        let total = u32::from(r.count.saturating_sub(baseline));
        let new = total.saturating_sub(self.breaches);
        self.add(new, r.time_s, r.kind.filter(|_| r.breached))
    }
}

impl Flight {
    /// Whether breaches are watched through FENCE_STATUS (a zoned plan on ArduPilot).
    pub(super) fn asks_fence_status(&self) -> bool {
        self.config.watch_fence
            && BreachSource::of(self.config.autopilot) == BreachSource::FenceStatus
    }

    /// A FENCE_STATUS: new breaches since the last are counted and said.
    pub(super) fn on_fence_status(&mut self, r: &FenceReport) {
        if !self.asks_fence_status() {
            return;
        }
        if self.breaches.on_status(r) {
            self.say_breach(r.time_s);
        }
    }

    /// A geofence breach STATUSTEXT (PX4's): a breach of `kind`.
    pub(super) fn on_breach_text(&mut self, kind: BreachKind) {
        if !self.config.watch_fence
            || BreachSource::of(self.config.autopilot) != BreachSource::StatusText
        {
            return;
        }
        let t_s = self.last_fix.map_or(f64::NAN, |(f, _)| f.time_s);
        self.breaches.reports += 1;
        self.breaches.add(1, t_s, Some(kind));
        self.say_breach(t_s);
    }

    fn say_breach(&mut self, t_s: f64) {
        let b = &self.breaches;
        let kind = b.kind.map_or("", |k| k.name());
        let plan = self
            .time_zero_s
            .map_or_else(String::new, |t0| format!(", plan time {:.1} s", t_s - t0));
        let text = format!(
            "fence breach {} ({kind}) at vehicle time {t_s:.2} s{plan}",
            b.breaches
        );
        self.events.push_back(Event::Said(text));
    }

    /// The fence's fields of a sample: outside now (FENCE_STATUS only) and the breaches
    /// so far, once they are known.
    pub(super) fn breach_fields(&self, sample: &mut Sample) {
        if !self.config.watch_fence {
            return;
        }
        let b = &self.breaches;
        sample.fence_breached = b.breached;
        sample.fence_breaches = match BreachSource::of(self.config.autopilot) {
            BreachSource::FenceStatus => (b.reports > 0).then_some(b.breaches),
            BreachSource::StatusText => Some(b.breaches),
        };
    }

    /// What flight.json says of the fence (`None` when the plan is not zoned).
    pub fn breaches(&self) -> Option<BreachRecord> {
        let b = &self.breaches;
        self.config.watch_fence.then_some(BreachRecord {
            source: BreachSource::of(self.config.autopilot),
            reports: b.reports,
            breaches: b.breaches,
            first_t_s: b.first_t_s,
            last_t_s: b.last_t_s,
            kind: b.kind,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(breached: bool, count: u16, time_s: f64) -> FenceReport {
        FenceReport {
            breached,
            count,
            kind: breached.then_some(BreachKind::Boundary),
            time_s,
        }
    }

    /// ArduPilot counts since boot: the flight counts from its first report, keeps each
    /// breach that began and ended between two reports (by `breach_count`), and times
    /// each by `breach_time`.
    #[test]
    fn breaches_are_counted_from_the_first_report_by_breach_count() {
        let mut b = Breaches::default();
        assert!(!b.on_status(&report(false, 3, 2.0)));
        assert!(b.on_status(&report(true, 4, 12.5)));
        assert!(!b.on_status(&report(true, 4, 12.5)));
        assert!(!b.on_status(&report(false, 4, 12.5)));
        // Two short breaches between reports, the last begun at 20 s.
        assert!(b.on_status(&report(false, 6, 20.0)));
        assert_eq!((b.reports, b.breaches), (5, 3));
        assert_eq!((b.first_t_s, b.last_t_s), (Some(12.5), Some(20.0)));
        assert_eq!(
            (b.kind, b.breached),
            (Some(BreachKind::Boundary), Some(false))
        );
        // A breach in force at the first report is one.
        let mut b = Breaches::default();
        assert!(b.on_status(&report(true, 2, 1.0)));
        assert_eq!(b.breaches, 1);
    }

    #[test]
    fn the_status_says_not_reported_rather_than_no_breach() {
        let record = |source, reports, breaches| BreachRecord {
            source,
            reports,
            breaches,
            first_t_s: None,
            last_t_s: None,
            kind: None,
        };
        let ap = BreachSource::FenceStatus;
        assert_eq!(record(ap, 0, 0).status(), "not reported");
        assert_eq!(record(ap, 40, 0).status(), "no breach");
        assert_eq!(record(ap, 40, 2).status(), "breached");
        let px4 = BreachSource::StatusText;
        assert_eq!(record(px4, 0, 0).status(), "no breach reported");
        assert_eq!(record(px4, 1, 1).status(), "breached");
    }
}
