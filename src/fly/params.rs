//! Reading the vehicle's parameters by name as a sans-IO piece: PARAM_REQUEST_READ
//! (param_index −1) for each name, asked again every [`RESEND`] until it is answered or
//! [`TRIES`] asks are spent, on the caller's `now`.
//!
//! What the flight reads the vehicle's limits with ([`super::limits`]); any other check
//! before arming (a fence's FENCE_TYPE, FENCE_ACTION or GF_ACTION) reads its own names the
//! same way. Must not: spell MAVLink (the link decodes PARAM_VALUE, PX4's byte-wise
//! integers included) or write a parameter: there is no PARAM_SET in this vocabulary,
//! since ArduPilot stores every set at once and a lost link would leave the airframe
//! re-tuned.

use std::time::{Duration, Instant};

/// An unanswered name is asked again after this.
pub const RESEND: Duration = Duration::from_secs(1);
/// … this many asks in all.
pub const TRIES: u32 = 5;

/// Parameters read, by name, in the vehicle's own units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Values(Vec<(&'static str, f64)>);

impl Values {
    /// The value read for `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| *n == name).map(|&(_, v)| v)
    }
}

/// One name being read.
#[derive(Debug, Clone, PartialEq)]
struct Wanted {
    name: &'static str,
    value: Option<f64>,
    sent_at: Option<Instant>,
    tries: u32,
}

/// How a read stands.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Still asking.
    Reading,
    /// Every name answered.
    Read(Values),
    /// Some names never answered after [`TRIES`] asks (`values`: those that were).
    Unanswered {
        missing: Vec<&'static str>,
        values: Values,
    },
}

/// Reading a set of parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Reads {
    wanted: Vec<Wanted>,
}

impl Reads {
    /// A read of `names`, none asked yet.
    pub fn new(names: &[&'static str]) -> Self {
        Self {
            wanted: names
                .iter()
                .map(|&name| Wanted {
                    name,
                    value: None,
                    sent_at: None,
                    tries: 0,
                })
                .collect(),
        }
    }

    /// The names to ask for at `now`: those never asked, and those unanswered
    /// [`RESEND`] after their last ask with asks left.
    pub fn due(&mut self, now: Instant) -> Vec<&'static str> {
        let mut due = Vec::new();
        for w in &mut self.wanted {
            let resend = w.sent_at.is_none_or(|at| now >= at + RESEND);
            if w.value.is_none() && w.tries < TRIES && resend {
                w.sent_at = Some(now);
                w.tries += 1;
                due.push(w.name);
            }
        }
        due
    }

    /// Takes a PARAM_VALUE; false when `name` is not one being read.
    pub fn answer(&mut self, name: &str, value: f64) -> bool {
        match self.wanted.iter_mut().find(|w| w.name == name) {
            Some(w) => {
                w.value = Some(value);
                true
            }
            None => false,
        }
    }

    /// Where the read stands at `now`.
    pub fn progress(&self, now: Instant) -> Progress {
        let spent = |w: &Wanted| w.tries >= TRIES && w.sent_at.is_some_and(|at| now >= at + RESEND);
        if self.wanted.iter().any(|w| w.value.is_none() && !spent(w)) {
            return Progress::Reading;
        }
        let values = Values(
            self.wanted
                .iter()
                .filter_map(|w| Some((w.name, w.value?)))
                .collect(),
        );
        let missing: Vec<&'static str> = self
            .wanted
            .iter()
            .filter(|w| w.value.is_none())
            .map(|w| w.name)
            .collect();
        if missing.is_empty() {
            Progress::Read(values)
        } else {
            Progress::Unanswered { missing, values }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_name_is_asked_until_answered_or_its_tries_are_spent() {
        let t0 = Instant::now();
        let mut reads = Reads::new(&["A", "B"]);
        assert_eq!(reads.due(t0), ["A", "B"]);
        assert_eq!(reads.due(t0 + RESEND / 2), Vec::<&str>::new());
        assert!(reads.answer("A", 1.5));
        assert!(!reads.answer("C", 2.0));
        assert_eq!(reads.due(t0 + RESEND), ["B"]);
        assert_eq!(reads.progress(t0 + RESEND), Progress::Reading);
        for k in 2..TRIES {
            assert_eq!(reads.due(t0 + RESEND * k), ["B"], "ask {}", k + 1);
        }
        let end = t0 + RESEND * TRIES;
        assert!(reads.due(end).is_empty());
        let Progress::Unanswered { missing, values } = reads.progress(end) else {
            panic!("{:?}", reads.progress(end));
        };
        assert_eq!((missing, values.get("A")), (vec!["B"], Some(1.5)));
        assert!(reads.answer("B", -1.0));
        let Progress::Read(values) = reads.progress(end) else {
            panic!("a late answer completes the read");
        };
        assert_eq!(values.get("B"), Some(-1.0));
    }
}
