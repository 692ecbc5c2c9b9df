//! The flight's check of the plan against the vehicle's limits before arming: the
//! parameters that bound the mode it will fly, read by name ([`crate::fly::params`]),
//! and the plan refused when its peaks need more than the share of one
//! ([`crate::fly::limits`]), or flown anyway with `enforce` off and said so.

use std::time::Instant;

use super::{family, Command, Flight, FlyError, How, Phase};
use crate::fly::lag::{Gains, Lag, GAIN_PARAMS};
use crate::fly::limits::{check, departure_jerk_mps3, mode_name, params, Peaks};
use crate::fly::params::{Progress, Reads, Values};
use crate::mission::Autopilot;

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
        let mut names = params(family(&self.config), self.config.how).to_vec();
        let mode = mode_name(family(&self.config), self.config.how);
        let mut text = format!(
            "reading the vehicle's limits in {mode}: {}",
            names.join(", ")
        );
        if self.compensates_lag() {
            names.extend(GAIN_PARAMS);
            text += &format!(
                ", and its position controller's gains: {}",
                GAIN_PARAMS.join(", ")
            );
        }
        self.say(text);
        self.phase = Phase::Limits(Reads::new(&names));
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
        let mut partial = false;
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
                    crate::fly::params::spelled(&missing)
                ));
                partial = true;
                values
            }
        };
        if self.compensates_lag() {
            self.predict_lag(&values);
        }
        if let Some(jerk) = departure_jerk_mps3(family, how, &values) {
            self.zero.set_jerk(jerk);
        }
        let exceeded = check(family, how, &values, &peaks, share);
        let pct = 100.0 * share;
        if exceeded.is_empty() && partial {
            self.say(format!(
                "the plan is within {pct:.0}% of the limits the vehicle answered for in {mode}"
            ));
        } else if exceeded.is_empty() {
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

    /// True when the stream makes up for GUIDED's late-learned drag ([`crate::fly::lag`]):
    /// following on ArduPilot with a drag given.
    fn compensates_lag(&self) -> bool {
        self.config.how == How::Follow
            && family(&self.config) == Autopilot::ArduPilot
            && self.config.drag_per_s > 0.0
    }

    /// Predicts the stream's drag lag through the gains read (ArduCopter's defaults for
    /// any not answered under `--no-limit-check`), and says how large it is.
    fn predict_lag(&mut self, values: &Values) {
        let gain = |name: &str, or: f64| values.either(name).unwrap_or(or);
        let gains = Gains {
            position: gain(GAIN_PARAMS[0], 1.0),
            velocity: gain(GAIN_PARAMS[1], 2.0),
            integral: gain(GAIN_PARAMS[2], 1.0),
        };
        let lag = Lag::predict(&self.follow, gains, self.config.drag_per_s);
        self.say(format!(
            "GUIDED learns the drag ({} /s) through its velocity integral: the stream is \
             offset by the lag predicted for it, up to {:.2} m",
            self.config.drag_per_s,
            lag.largest_m()
        ));
        self.lag = Some(lag);
    }
}
