//! Reading the vehicle's parameters by name as a sans-IO piece: PARAM_REQUEST_READ
//! (param_index −1) for each name (and for the name ArduCopter 4.7 gave it, if renamed),
//! asked again every [`RESEND`] until it is answered or [`TRIES`] asks are spent, on the
//! caller's `now`.
//!
//! What the flight reads the vehicle's limits with ([`super::limits`]); any other check
//! before arming (a fence's FENCE_TYPE, FENCE_ACTION or GF_ACTION) reads its own names the
//! same way. Must not: spell MAVLink (the link decodes PARAM_VALUE, PX4's byte-wise
//! integers included) or write a parameter: there is no PARAM_SET in this vocabulary,
//! since ArduPilot stores every set at once and a lost link would leave the airframe
//! re-tuned.

use std::time::{Duration, Instant};

use crate::wire::renamed::renamed;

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

    /// The value read for `name` or, on ArduCopter 4.7, for its new name, in the old
    /// name's units ([`crate::wire::renamed`]).
    pub fn either(&self, name: &str) -> Option<f64> {
        self.get(name).or_else(|| {
            let r = renamed(name)?;
            self.get(r.since).map(|v| v / r.since_per_before)
        })
    }
}

/// `names` for a message, each with the name ArduCopter 4.7 gave it: "ANGLE_MAX (or
/// ATC_ANGLE_MAX), WPNAV_SPEED".
pub fn spelled(names: &[&str]) -> String {
    let one = |n: &&str| match renamed(n) {
        Some(r) => format!("{n} (or {})", r.since),
        None => (*n).to_string(),
    };
    names.iter().map(one).collect::<Vec<_>>().join(", ")
}

/// One name being read, with the name ArduCopter 4.7 gave it, if renamed: both are asked,
/// and whichever is answered is the value.
#[derive(Debug, Clone, PartialEq)]
struct Wanted {
    name: &'static str,
    since: Option<&'static str>,
    /// The name answered, and its value.
    value: Option<(&'static str, f64)>,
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
                    since: renamed(name).map(|r| r.since),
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
                due.extend(w.since);
            }
        }
        due
    }

    /// Takes a PARAM_VALUE; false when `name` is not one being read.
    pub fn answer(&mut self, name: &str, value: f64) -> bool {
        let found = self.wanted.iter_mut().find_map(|w| {
            let asked = [Some(w.name), w.since]
                .into_iter()
                .flatten()
                .find(|n| *n == name);
            asked.map(|n| (w, n))
        });
        match found {
            Some((w, n)) => {
                w.value = Some((n, value));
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
        let values = Values(self.wanted.iter().filter_map(|w| w.value).collect());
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
