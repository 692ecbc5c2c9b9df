//! The flight's check of the plan against the vehicle's limits before arming: the
//! parameters that bound the mode it will fly, read by name ([`crate::fly::params`]),
//! and the plan refused when its peaks need more than the share of one
//! ([`crate::fly::limits`]), or flown anyway with `enforce` off and said so.

use std::time::Instant;

use super::{family, Command, Flight, FlyError, Phase};
use crate::fly::limits::{check, departure_jerk_mps3, mode_name, params, Peaks};
use crate::fly::params::{Progress, Reads};

/// How the plan is checked against the vehicle's limits before arming.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitCheck {
    /// The plan's peak speed, acceleration and jerk.
    pub peaks: Peaks,
    /// The share of each bound the plan may use (`--limit-share`).
    pub share: f64,
    /// Refuse a plan beyond them; `false` (`--no-limit-check`) flies it anyway and says so.
    pub enforce: bool,
}

impl Flight {
    /// Starts reading the limits of the mode the plan will be flown in.
    pub(super) fn read_limits(&mut self, now: Instant) {
        let names = params(family(&self.config), self.config.how);
        let mode = mode_name(family(&self.config), self.config.how);
        self.say(format!(
            "reading the vehicle's limits in {mode}: {}",
            names.join(", ")
        ));
        self.phase = Phase::Limits(Reads::new(names));
        self.limits(now);
    }

    /// Takes a PARAM_VALUE while the limits are read.
    pub(super) fn on_param(&mut self, name: &str, value: f64) {
        if let Phase::Limits(reads) = &mut self.phase {
            reads.answer(name, value);
        }
    }

    /// Asks what is due, and once every answer is in (or given up) judges the plan.
    pub(super) fn limits(&mut self, now: Instant) {
        let Phase::Limits(reads) = &mut self.phase else {
            return;
        };
        for name in reads.due(now) {
            self.outbox.push_back(Command::ReadParam { name });
        }
        let progress = reads.progress(now);
        let LimitCheck {
            peaks,
            share,
            enforce,
        } = self.config.limits;
        let (family, how) = (family(&self.config), self.config.how);
        let mode = mode_name(family, how);
        let values = match progress {
            Progress::Reading => return,
            Progress::Read(values) => values,
            Progress::Unanswered { missing, .. } if enforce => {
                self.end(Err(FlyError::ParamsUnanswered { missing }), now);
                return;
            }
            Progress::Unanswered { missing, values } => {
                self.say(format!(
                    "--no-limit-check: the vehicle did not answer for {}; flying without them",
                    missing.join(", ")
                ));
                values
            }
        };
        if let Some(jerk) = departure_jerk_mps3(family, how, &values) {
            self.zero.set_jerk(jerk);
        }
        let exceeded = check(family, how, &values, &peaks, share);
        let pct = 100.0 * share;
        if exceeded.is_empty() {
            self.say(format!(
                "the plan is within {pct:.0}% of the vehicle's limits in {mode}"
            ));
        } else if enforce {
            self.end(
                Err(FlyError::BeyondLimits {
                    mode,
                    share,
                    exceeded,
                }),
                now,
            );
            return;
        } else {
            for e in exceeded {
                self.say(format!(
                    "--no-limit-check: flying anyway beyond {pct:.0}% of {e}"
                ));
            }
        }
        self.ready(now);
    }
}
