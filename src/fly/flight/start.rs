//! The start sequence: telemetry set-up, the vehicle's limits (`limit_check.rs`), the
//! take-off point check, and with `arm` each
//! step to the flight (ArduPilot: GUIDED, arm retried while refused, NAV_TAKEOFF, climb,
//! AUTO; PX4: arm, MISSION_START), or else the wait for the pilot.

use std::collections::VecDeque;
use std::time::Instant;

use super::*;

/// MAV_RESULT_FAILED: what ArduPilot answers a command its pre-arm checks refuse.
const FAILED: u8 = 4;

/// A step of the start sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Step {
    Mode(Mode),
    Arm,
    Takeoff,
    Climb,
    /// Hovering over the take-off point at altitude, still (PX4, before its stream).
    Settle,
    Start,
    /// Reading the EKF origin (ArduPilot, before following).
    Origin,
}

/// The step in progress.
#[derive(Debug, Clone, Copy)]
pub(super) struct Attempt {
    pub(super) step: Step,
    pub(super) first_at: Instant,
    pub(super) sent_at: Instant,
    pub(super) tries: u32,
    pub(super) refused: bool,
}

impl Flight {
    /// Takes a COMMAND_ACK: speed commands are counted, the sequence's step moves on or
    /// fails.
    pub(super) fn on_ack(&mut self, command: CommandKind, result: AckResult, now: Instant) {
        if command == CommandKind::ChangeSpeed {
            if let AckResult::Refused | AckResult::Failed(_) = result {
                self.counts.rejected_commands += 1;
                self.last_rejection = match result {
                    AckResult::Failed(n) => n,
                    _ => 1,
                };
                if self.counts.rejected_commands == 1 {
                    self.say("the vehicle rejected a speed command; it flies its mission's own speeds where it does".into());
                }
            }
            return;
        }
        let Phase::Starting(attempt) = &mut self.phase else {
            return;
        };
        if step_kind(attempt.step) != Some(command) {
            return;
        }
        match (attempt.step, result) {
            (_, AckResult::Accepted) => {
                if attempt.step == Step::Takeoff {
                    self.next_step(now);
                }
            }
            // Refused for now (ArduPilot: FAILED with "PreArm: …" before the EKF uses GPS,
            // for arming and for GUIDED alike): asked again until the wait is over.
            (Step::Arm, _) | (Step::Mode(_), AckResult::Refused | AckResult::Failed(FAILED)) => {
                if !attempt.refused {
                    attempt.refused = true;
                    let wait = self.config.wait.as_secs_f64();
                    let what = step_text(attempt.step, &self.config);
                    self.say(format!(
                        "{what}: refused{}; asking again every {} s for up to {wait:.0} s",
                        self.last_text
                            .as_ref()
                            .map_or_else(String::new, |t| format!(" ({t})")),
                        ARM_RETRY.as_secs()
                    ));
                }
            }
            (step, AckResult::Refused | AckResult::Failed(_)) => {
                let code = match result {
                    AckResult::Failed(n) => n,
                    _ => 1,
                };
                if step == Step::Origin {
                    let asks = attempt.tries;
                    let refused = Some(code);
                    self.end(Err(FlyError::NoOrigin { asks, refused }), now);
                    return;
                }
                let what = step_text(step, &self.config);
                let why = format!(
                    "the vehicle answered MAV_RESULT {code}{}",
                    self.last_text
                        .as_ref()
                        .map_or_else(String::new, |t| format!(" ({t})"))
                );
                self.end(Err(FlyError::Command { what, why }), now);
            }
        }
    }

    /// The vehicle's state in words.
    pub(super) fn state_text(&self) -> String {
        match self.status {
            None => "not heard yet".into(),
            Some((armed, mode)) => format!(
                "{} in {mode}{}",
                if armed { "armed" } else { "disarmed" },
                self.last_fix
                    .map_or_else(String::new, |(f, _)| format!(" at {:.1} m", f.alt_rel_m))
            ),
        }
    }

    /// Waits for the first HEARTBEAT and position report (asking again for the streams),
    /// then reads the vehicle's limits.
    pub(super) fn setup(&mut self, since: Instant, asked_at: Instant, now: Instant) {
        let (Some(_), Some(_)) = (self.status, self.last_fix) else {
            let waited = now.saturating_duration_since(since);
            if self.unplaced && waited >= self.config.wait {
                self.finish(Err(FlyError::NoPosition {
                    waited_s: waited.as_secs_f64(),
                }));
            } else if !self.unplaced && waited >= SILENT * 3 {
                self.finish(Err(FlyError::NoTelemetry {
                    waited_s: waited.as_secs_f64(),
                }));
            } else if now >= asked_at + RESEND {
                self.ask_streams();
                self.phase = Phase::Setup {
                    since,
                    asked_at: now,
                };
            }
            return;
        };
        self.read_limits(now);
    }

    /// The limits allow the plan: the vehicle flying its mission already is paced from
    /// where it is; a disarmed one must be at the take-off point; then the start sequence
    /// or the wait for the pilot.
    pub(super) fn ready(&mut self, now: Instant) {
        let (Some((armed, mode)), Some((fix, p))) = (self.status, self.last_fix) else {
            return;
        };
        let how = self.config.how;
        if armed && mode == Mode::Auto && how != How::Follow {
            self.say("the vehicle is already flying its mission in AUTO".into());
            self.phase = Phase::Flying { since_s: None };
            return;
        }
        if !armed {
            let takeoff = self.config.mission.takeoff_m;
            let distance_m = dist(p, takeoff);
            if distance_m > TAKEOFF_RADIUS_M {
                self.finish(Err(FlyError::FarFromTakeoff {
                    distance_m,
                    lat_deg: fix.lat_deg,
                    lon_deg: fix.lon_deg,
                    east_m: p[0],
                    north_m: p[1],
                    takeoff_east_m: takeoff[0],
                    takeoff_north_m: takeoff[1],
                }));
                return;
            }
        }
        if self.config.arm {
            self.next_step(now);
        } else {
            let wait = self.config.wait.as_secs_f64();
            let wanted = pilot_wanted(&self.config);
            let state = self.state_text();
            self.say(format!(
                "waiting up to {wait} s for the pilot to {wanted} (the vehicle is {state})"
            ));
            self.phase = Phase::AwaitPilot { since: now };
            self.await_pilot(now, now);
        }
    }

    /// True when `step` needs doing no more.
    pub(super) fn satisfied(&self, step: Step) -> bool {
        let Some((armed, mode)) = self.status else {
            return false;
        };
        let alt = self.last_fix.map_or(0.0, |(f, _)| f.alt_rel_m);
        let target = self.config.mission.takeoff_alt_m;
        match step {
            Step::Mode(m) => mode == m,
            Step::Arm => armed,
            Step::Takeoff | Step::Climb => armed && alt >= target - CLIMBED_M,
            Step::Settle => armed && self.hover.settled(self.config.mission.takeoff_m, target),
            Step::Start => armed && mode == Mode::Auto,
            Step::Origin => !self.needs_origin(),
        }
    }

    /// Starts the next step of the sequence (skipping those already true), or the flight.
    pub(super) fn next_step(&mut self, now: Instant) {
        while let Some(step) = self.steps.pop_front() {
            if self.satisfied(step) {
                continue;
            }
            self.say(step_text(step, &self.config));
            if let Some(command) = step_command(step, &self.config) {
                self.outbox.push_back(command);
            }
            self.phase = Phase::Starting(Attempt {
                step,
                first_at: now,
                sent_at: now,
                tries: 1,
                refused: false,
            });
            return;
        }
        self.begin(now);
    }

    /// The vehicle is started: fly, record or follow (once the EKF origin is known where
    /// the stream needs it).
    pub(super) fn begin(&mut self, now: Instant) {
        if self.config.how == How::Follow && self.needs_origin() {
            self.steps.push_front(Step::Origin);
            self.next_step(now);
        } else if self.config.how == How::Follow {
            self.say("following the plan".into());
            self.phase = Phase::Following { start_s: None };
        } else {
            self.say(format!(
                "flying the mission in AUTO{}",
                if self.config.how == How::Pace {
                    ", pacing its speed"
                } else {
                    " open loop (recording only)"
                }
            ));
            self.phase = Phase::Flying { since_s: None };
        }
    }

    pub(super) fn starting(&mut self, attempt: Attempt, now: Instant) {
        if attempt.step != Step::Takeoff && self.satisfied(attempt.step) {
            self.next_step(now);
            return;
        }
        let waited = now.saturating_duration_since(attempt.first_at);
        match attempt.step {
            Step::Climb => {
                if waited >= CLIMB {
                    let alt_m = self.last_fix.map_or(0.0, |(f, _)| f.alt_rel_m);
                    self.end(
                        Err(FlyError::NoClimb {
                            alt_m,
                            target_m: self.config.mission.takeoff_alt_m,
                            waited_s: waited.as_secs_f64(),
                        }),
                        now,
                    );
                }
                return;
            }
            Step::Settle => {
                if waited >= SETTLE {
                    self.say(format!(
                        "the vehicle did not hover still over the take-off point within {} s; following anyway",
                        SETTLE.as_secs()
                    ));
                    self.next_step(now);
                }
                return;
            }
            Step::Arm | Step::Mode(_) if attempt.step == Step::Arm || attempt.refused => {
                if waited >= self.config.wait && attempt.step != Step::Arm {
                    let what = step_text(attempt.step, &self.config);
                    let why = format!(
                        "refused for {:.0} s{}",
                        waited.as_secs_f64(),
                        self.last_text
                            .as_ref()
                            .map_or_else(String::new, |t| format!(" (the vehicle said: {t})"))
                    );
                    self.end(Err(FlyError::Command { what, why }), now);
                } else if waited >= self.config.wait {
                    self.end(
                        Err(FlyError::ArmingRefused {
                            waited_s: waited.as_secs_f64(),
                            last_text: self.last_text.clone(),
                        }),
                        now,
                    );
                } else if now >= attempt.sent_at + ARM_RETRY {
                    self.resend(attempt, now);
                }
                return;
            }
            // ArduCopter sets its EKF origin once the EKF uses GPS (when its pre-arm checks
            // pass, tens of seconds after the first fix in real time): asked again until
            // the wait is over.
            Step::Origin => {
                if waited >= self.config.wait {
                    let asks = attempt.tries;
                    self.end(
                        Err(FlyError::NoOrigin {
                            asks,
                            refused: None,
                        }),
                        now,
                    );
                } else if now >= attempt.sent_at + RESEND {
                    if attempt.tries == 1 {
                        self.say(format!(
                            "no EKF origin yet (the EKF sets it once it uses GPS); asking again every {} s for up to {:.0} s",
                            RESEND.as_secs_f64(),
                            self.config.wait.as_secs_f64()
                        ));
                    }
                    self.resend(attempt, now);
                }
                return;
            }
            _ => {}
        }
        if now < attempt.sent_at + RESEND {
            return;
        }
        if attempt.tries >= TRIES {
            let what = step_text(attempt.step, &self.config);
            let why = format!(
                "no effect after {TRIES} tries (the vehicle is {})",
                self.state_text()
            );
            self.end(Err(FlyError::Command { what, why }), now);
        } else {
            self.resend(attempt, now);
        }
    }

    pub(super) fn resend(&mut self, attempt: Attempt, now: Instant) {
        if let Some(command) = step_command(attempt.step, &self.config) {
            self.outbox.push_back(command);
        }
        self.phase = Phase::Starting(Attempt {
            sent_at: now,
            tries: attempt.tries + 1,
            ..attempt
        });
    }

    pub(super) fn await_pilot(&mut self, since: Instant, now: Instant) {
        let ready = match (self.config.how, self.status) {
            (How::Follow, Some((armed, mode))) => {
                let wanted = follow_mode(family(&self.config));
                armed && mode == wanted && self.satisfied(Step::Climb)
            }
            (_, Some((armed, mode))) => armed && mode == Mode::Auto,
            (_, None) => false,
        };
        if ready {
            self.begin(now);
            return;
        }
        let waited = now.saturating_duration_since(since);
        if waited >= self.config.wait {
            let state = self.state_text();
            self.finish(Err(FlyError::NeverStarted {
                wanted: pilot_wanted(&self.config),
                waited_s: waited.as_secs_f64(),
                state,
            }));
        }
    }
}

/// The start sequence with `--arm`.
pub(super) fn start_steps(family: Autopilot, how: How) -> VecDeque<Step> {
    let steps: &[Step] = match (family, how) {
        (Autopilot::ArduPilot, How::Follow) => &[
            Step::Mode(Mode::Guided),
            Step::Origin,
            Step::Arm,
            Step::Takeoff,
            Step::Climb,
        ],
        (Autopilot::ArduPilot, _) => &[
            Step::Mode(Mode::Guided),
            Step::Arm,
            Step::Takeoff,
            Step::Climb,
            Step::Mode(Mode::Auto),
        ],
        (Autopilot::Px4, How::Follow) => &[
            Step::Arm,
            Step::Mode(Mode::Offboard),
            Step::Climb,
            Step::Settle,
        ],
        (Autopilot::Px4, _) => &[Step::Arm, Step::Start],
    };
    steps.iter().copied().collect()
}

/// What the pilot is waited for to do, in words.
pub(super) fn pilot_wanted(config: &Config) -> String {
    match config.how {
        How::Follow => format!(
            "arm, take off to {:.0} m and switch to {}",
            config.mission.takeoff_alt_m,
            follow_mode(family(config))
        ),
        _ => "arm and switch to AUTO (start the mission)".into(),
    }
}

/// The command a step sends (the climb sends none).
pub(super) fn step_command(step: Step, config: &Config) -> Option<Command> {
    Some(match step {
        Step::Mode(m) => Command::SetMode(m),
        Step::Arm => Command::Arm,
        Step::Takeoff => Command::Takeoff {
            alt_m: config.mission.takeoff_alt_m,
        },
        Step::Climb | Step::Settle => return None,
        Step::Start => Command::MissionStart,
        Step::Origin => Command::RequestOrigin,
    })
}

/// The kind of ACK a step's command gets.
pub(super) fn step_kind(step: Step) -> Option<CommandKind> {
    Some(match step {
        Step::Mode(_) => CommandKind::SetMode,
        Step::Arm => CommandKind::Arm,
        Step::Takeoff => CommandKind::Takeoff,
        Step::Climb | Step::Settle => return None,
        Step::Start => CommandKind::MissionStart,
        Step::Origin => CommandKind::RequestMessage,
    })
}

/// A step in words.
pub(super) fn step_text(step: Step, config: &Config) -> String {
    match step {
        Step::Mode(m) => format!("switching to {m}"),
        Step::Arm => "arming".into(),
        Step::Takeoff => format!("taking off to {:.1} m", config.mission.takeoff_alt_m),
        Step::Climb => format!("climbing to {:.1} m", config.mission.takeoff_alt_m),
        Step::Settle => "waiting for the vehicle to hover over the take-off point".into(),
        Step::Start => "starting the mission (MISSION_START)".into(),
        Step::Origin => "reading the EKF origin (GPS_GLOBAL_ORIGIN)".into(),
    }
}
