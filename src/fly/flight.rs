//! The flight from the ground to qF as a sans-IO state machine: telemetry and `now` in;
//! commands, records and a typed outcome out.
//!
//! Owns the sequence (telemetry set-up; the vehicle's limits read and the plan judged
//! against them; the take-off point check; with `arm`, ArduPilot's
//! GUIDED → arm, retried while refused → NAV_TAKEOFF → climb → AUTO or PX4's arm →
//! MISSION_START, else waiting for the pilot; then pacing, recording or following to qF),
//! every retry and timeout as state, what happens on Ctrl-C and when telemetry stops, and
//! the record of every position report. Must not: open sockets, read the clock or print;
//! wall time comes in as `now`, the plan's clock is the vehicle's own (time_boot_ms).

mod breach;
mod error;
mod hover;
mod limit_check;
mod power;
mod record;
mod start;
mod stream;

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use super::energy::PlanEnergy;
use super::follow::Follow;
use super::lag::Lag;
use super::mission::Agreed;
use super::pace::{Gains, Pacer};
use super::params::Reads;
use super::path::PlannedPath;
use super::zero::{passes_moving, TimeZero};
use super::{AckResult, Command, CommandKind, Fix, Mode, Telemetry};
use crate::geo::LocalFrame;
use crate::mission::Autopilot;
use crate::plane::{dist, sub, unit};
use crate::reference::Reference;
pub use breach::{BreachRecord, BreachSource, FENCE_HZ};
pub use error::FlyError;
pub use limit_check::LimitCheck;
pub use power::EnergyRecord;
pub use record::{Counts, Event, Sample};
use start::{start_steps, Attempt, Step};

/// Before arming, the vehicle must be this close to the mission's take-off point.
pub const TAKEOFF_RADIUS_M: f64 = 5.0;
/// Arrived: within this of qF, after half the plan.
pub const ARRIVED_M: f64 = 2.0;
/// Telemetry silent this long (wall time) has stopped.
pub const SILENT: Duration = Duration::from_secs(3);
/// Position reports are asked for at this rate, and setpoints go out at it.
pub const TELEMETRY_HZ: f64 = 10.0;
/// A command without its effect is sent again after this.
const RESEND: Duration = Duration::from_millis(1500);
/// … this many times in all.
const TRIES: u32 = 5;
/// Arming refused is asked again this often (until the wait is over).
const ARM_RETRY: Duration = Duration::from_secs(2);
/// The climb to the take-off altitude may take this long.
const CLIMB: Duration = Duration::from_secs(90);
/// Within this of the take-off altitude the climb is done.
const CLIMBED_M: f64 = 1.0;
/// PX4's stream waits this long at most for the vehicle to hover after its climb.
const SETTLE: Duration = Duration::from_secs(20);
/// After the switch to AUTO the vehicle must pass q0 within this much of its own time.
const PASS_Q0_S: f64 = 120.0;
/// Recording goes on this long after both the plan and the vehicle reached qF.
const SETTLE_S: f64 = 1.0;
/// The mode a followed flight is left in: holding a point (PX4's AUTO.LOITER, "Hold").
const HOLD: Mode = Mode::Loiter;
/// How often the machine wants its timers looked at.
const TICK: Duration = Duration::from_millis(250);

/// How the plan is flown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum How {
    /// The mission in AUTO, its speed commanded to keep time.
    Pace,
    /// The mission in AUTO, open loop: record only.
    Record,
    /// Setpoints streamed from the plan (ArduPilot GUIDED, PX4 OFFBOARD).
    Follow,
}

/// What the flight is given.
#[derive(Debug, Clone)]
pub struct Config {
    /// The vehicle's family (`None`: flown the ArduPilot way).
    pub autopilot: Option<Autopilot>,
    pub how: How,
    /// Arm and start the vehicle ourselves; else wait for the pilot.
    pub arm: bool,
    /// The longest wait for the pilot, or for arming to be allowed.
    pub wait: Duration,
    /// The fastest speed the pacing loop commands.
    pub max_speed_mps: f64,
    pub gains: Gains,
    /// The plan's local frame on the Earth.
    pub frame: LocalFrame,
    pub path: PlannedPath,
    /// The mission's take-off point and altitude.
    pub mission: Agreed,
    /// The plan's smooth reference, which `--follow` streams.
    pub reference: Reference,
    /// The plan's cumulative energy, to judge consumption by (`None`: the paper model,
    /// whose propulsion term is not an energy).
    pub plan_energy: Option<PlanEnergy>,
    /// The plan against the vehicle's limits, before arming.
    pub limits: LimitCheck,
    /// The plan is zoned: record the fence's breaches ([`BreachRecord`]).
    pub watch_fence: bool,
    /// Following: the airframe's linear drag per unit of mass (1/s) (0: none): on PX4 its
    /// acceleration at the target's velocity is added to the target's; on ArduPilot the
    /// stream is offset by the lag GUIDED's velocity integral learns it with
    /// ([`crate::fly::lag`]).
    pub drag_per_s: f64,
    /// Following: the share of the vehicle's reported error each target is moved on by
    /// (`--pull`).
    pub pull: super::pull::Pull,
}

#[derive(Debug, Clone)]
enum Phase {
    /// Waiting for the first heartbeat and position report.
    Setup {
        since: Instant,
        asked_at: Instant,
    },
    /// Reading the vehicle's limits.
    Limits(Reads),
    /// Working through the start sequence.
    Starting(Attempt),
    /// Waiting for the pilot.
    AwaitPilot {
        since: Instant,
    },
    /// In AUTO, from the switch (vehicle time).
    Flying {
        since_s: Option<f64>,
    },
    /// Streaming setpoints from `start_s` (vehicle time).
    Following {
        start_s: Option<f64>,
    },
    /// Switching to LOITER/HOLD before ending with `then`.
    Leaving {
        sent_at: Instant,
        tries: u32,
        then: Result<(), FlyError>,
    },
    Done,
}

/// The flight.
pub struct Flight {
    config: Config,
    phase: Phase,
    steps: VecDeque<Step>,
    outbox: VecDeque<Command>,
    events: VecDeque<Event>,
    outcome: Option<Result<(), FlyError>>,
    status: Option<(bool, Mode)>,
    last_fix: Option<(Fix, [f64; 2])>,
    last_fix_at: Option<Instant>,
    /// The vehicle reported no position (0°, 0°) before any fix: setup waits for one.
    unplaced: bool,
    zero: TimeZero,
    time_zero_s: Option<f64>,
    pacer: Pacer,
    follow: Follow,
    /// The drag lag the stream makes up for (ArduPilot with `--drag-per-s`), once the
    /// gains are read.
    lag: Option<Lag>,
    /// The EKF origin (ArduCopter's LOCAL_NED targets are relative to it), once heard.
    origin: Option<crate::geo::Geodetic>,
    commanded_mps: Option<f64>,
    arrived_s: Option<f64>,
    counts: Counts,
    last_rejection: u8,
    /// The vehicle's last warning (STATUSTEXT of severity WARNING or worse).
    last_text: Option<String>,
    tick_at: Instant,
    power: power::Power,
    breaches: breach::Breaches,
    /// The last second of reports: whether the vehicle hovers before the stream begins.
    hover: hover::Hover,
}

impl Flight {
    /// A flight of `config` starting at `now`: it asks for position reports at once.
    pub fn new(config: Config, now: Instant) -> Self {
        let q0 = config.path.start_m();
        let takeoff = config.mission.takeoff_m;
        let moving = passes_moving(q0, takeoff, config.path.speed_at(0.0));
        let direction = first_direction(&config.path, takeoff);
        let steps = if config.arm {
            start_steps(family(&config), config.how)
        } else {
            VecDeque::new()
        };
        let mut flight = Self {
            zero: TimeZero::new(q0, direction, moving),
            pacer: Pacer::new(config.gains, config.max_speed_mps),
            follow: Follow::new(config.reference.clone(), takeoff),
            lag: None,
            origin: None,
            config,
            phase: Phase::Setup {
                since: now,
                asked_at: now,
            },
            steps,
            outbox: VecDeque::new(),
            events: VecDeque::new(),
            outcome: None,
            status: None,
            last_fix: None,
            last_fix_at: None,
            unplaced: false,
            time_zero_s: None,
            commanded_mps: None,
            arrived_s: None,
            counts: Counts::default(),
            last_rejection: 0,
            last_text: None,
            tick_at: now + TICK,
            power: power::Power::default(),
            breaches: breach::Breaches::default(),
            hover: hover::Hover::default(),
        };
        flight.ask_streams();
        flight
    }

    /// The next command to send.
    pub fn poll_transmit(&mut self) -> Option<Command> {
        self.outbox.pop_front()
    }

    /// The next event for the observer.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// When [`Flight::handle_timeout`] wants to be called.
    pub fn deadline(&self) -> Option<Instant> {
        self.outcome.is_none().then_some(self.tick_at)
    }

    /// The end: `Ok` when flown to qF.
    pub fn outcome(&self) -> Option<&Result<(), FlyError>> {
        self.outcome.as_ref()
    }

    /// Speed commands sent and rejected so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The loop's time zero (vehicle time), once found.
    pub fn time_zero_s(&self) -> Option<f64> {
        self.time_zero_s
    }

    fn say(&mut self, text: String) {
        self.events.push_back(Event::Said(text));
    }

    fn finish(&mut self, result: Result<(), FlyError>) {
        self.phase = Phase::Done;
        self.outcome = Some(result);
    }

    /// Ends with `result`, leaving setpoint control for LOITER/HOLD first when following.
    fn end(&mut self, result: Result<(), FlyError>, now: Instant) {
        let streaming = matches!(self.phase, Phase::Following { .. })
            || (self.config.how == How::Follow
                && self.status.is_some_and(|(_, m)| m == Mode::Offboard));
        if streaming {
            let mode = HOLD;
            self.say(format!("switching to {mode}"));
            self.outbox.push_back(Command::SetMode(mode));
            self.phase = Phase::Leaving {
                sent_at: now,
                tries: 1,
                then: result,
            };
        } else {
            self.finish(result);
        }
    }

    /// Ctrl-C: stop commanding (a paced or recorded flight leaves the vehicle in its
    /// mode; a followed one is switched to LOITER/HOLD first).
    pub fn cancel(&mut self, now: Instant) {
        if self.outcome.is_none() && !matches!(self.phase, Phase::Leaving { .. }) {
            self.end(Err(FlyError::Interrupted), now);
        }
    }

    /// Feeds what the vehicle sent.
    pub fn handle(&mut self, telemetry: &Telemetry, now: Instant) {
        if self.outcome.is_some() {
            return;
        }
        match telemetry {
            Telemetry::Heartbeat { armed, mode } => {
                let before = self.status;
                self.status = Some((*armed, *mode));
                if let (Some(b), Phase::AwaitPilot { .. }) = (before, &self.phase) {
                    if b != (*armed, *mode) {
                        let state = self.state_text();
                        self.say(format!("the vehicle is now {state}"));
                    }
                }
            }
            Telemetry::Position(fix) => self.on_fix(*fix, now),
            Telemetry::NoPosition if !self.unplaced && self.last_fix.is_none() => {
                self.unplaced = true;
                let wait = self.config.wait.as_secs_f64();
                self.say(format!(
                    "the vehicle has no position yet (GLOBAL_POSITION_INT at 0°, 0°: no GPS \
                     fix): waiting up to {wait} s for one"
                ));
            }
            Telemetry::NoPosition => {}
            Telemetry::MissionCurrent(_) => {}
            Telemetry::Ack { command, result } => self.on_ack(*command, *result, now),
            Telemetry::Text { text, warning } => self.on_text(text, *warning),
            Telemetry::BreachText { kind, text } => {
                self.on_breach_text(*kind);
                self.on_text(text, true);
            }
            Telemetry::Power(report) => self.on_power(report),
            Telemetry::Param { name, value } => self.on_param(name, *value),
            Telemetry::Origin(g) => self.origin = Some(*g),
            Telemetry::Fence(report) => self.on_fence_status(report),
        }
        self.advance(now);
    }

    /// A STATUSTEXT: said, and kept as the reason a refusal gives when it is a warning.
    fn on_text(&mut self, text: &str, warning: bool) {
        if warning {
            self.last_text = Some(text.to_string());
        }
        self.events.push_back(Event::VehicleText(text.to_string()));
    }

    fn on_fix(&mut self, fix: Fix, now: Instant) {
        let frame = &self.config.frame;
        let enu = frame.to_enu(&crate::geo::Geodetic {
            lat_deg: fix.lat_deg,
            lon_deg: fix.lon_deg,
            alt_m: frame.origin().alt_m + fix.alt_rel_m,
        });
        let p = [enu[0], enu[1]];
        self.last_fix = Some((fix, p));
        self.last_fix_at = Some(now);
        self.hover.push(fix.time_s, p, fix.alt_rel_m);
        let mut sample = Sample {
            fix,
            position_m: p,
            plan_t_s: None,
            plan_m: None,
            along_error_m: None,
            cross_error_m: None,
            commanded_mps: None,
            battery_v: None,
            battery_a: None,
            consumed_wh: None,
            fence_breached: None,
            fence_breaches: None,
        };
        match self.phase {
            Phase::Flying { since_s } => {
                if since_s.is_none() {
                    self.phase = Phase::Flying {
                        since_s: Some(fix.time_s),
                    };
                }
                if let Some(t0) = self.zero.observe(fix.time_s, p) {
                    self.time_zero_s = Some(t0);
                    self.events.push_back(Event::TimeZero(t0));
                }
                self.measure(&mut sample);
                self.pace(&sample);
                sample.commanded_mps = self.commanded_mps;
            }
            Phase::Following { start_s } => self.follow_fix(fix, start_s, &mut sample),
            Phase::Done | Phase::Leaving { .. } => {}
            _ if self.config.how == How::Follow && family(&self.config) == Autopilot::Px4 => {
                self.hold_before_offboard(fix);
            }
            _ => {}
        }
        self.power_fields(&mut sample);
        self.breach_fields(&mut sample);
        self.events.push_back(Event::Sample(sample));
    }

    /// Fills the plan-relative fields of `sample` and notes the arrival at qF.
    fn measure(&mut self, sample: &mut Sample) {
        let Some(t0) = self.time_zero_s else { return };
        let t = sample.fix.time_s - t0;
        let path = &mut self.config.path;
        let projection = path.project(sample.position_m);
        sample.plan_t_s = Some(t);
        sample.plan_m = Some(path.position_at(t));
        sample.along_error_m = Some(path.along_at(t) - projection.along_m);
        sample.cross_error_m = Some(projection.cross_m);
        let (duration, end) = (path.duration_s(), path.end_m());
        if self.arrived_s.is_none()
            && t >= 0.5 * duration
            && dist(sample.position_m, end) <= ARRIVED_M
        {
            self.arrived_s = Some(t);
            self.say(format!(
                "within {ARRIVED_M} m of qF at plan time {t:.2} s ({:+.2} s against the plan's T)",
                t - duration
            ));
        }
    }

    /// Commands the pacing loop's speed when it is due.
    fn pace(&mut self, sample: &Sample) {
        if self.config.how != How::Pace {
            return;
        }
        let (Some(t), Some(error)) = (sample.plan_t_s, sample.along_error_m) else {
            return;
        };
        if t >= self.config.path.duration_s() {
            return;
        }
        let planned = self.config.path.speed_at(t);
        if let Some(mps) = self.pacer.update(t, error, planned) {
            self.commanded_mps = Some(mps);
            self.counts.speed_commands += 1;
            self.outbox.push_back(Command::ChangeSpeed { mps });
        }
    }

    /// Looks at the timers.
    pub fn handle_timeout(&mut self, now: Instant) {
        if self.outcome.is_some() {
            return;
        }
        self.tick_at = now + TICK;
        if let Some(at) = self.last_fix_at {
            let silent = now.saturating_duration_since(at);
            if silent >= SILENT && !matches!(self.phase, Phase::Leaving { .. }) {
                let following = self.config.how == How::Follow;
                self.end(
                    Err(FlyError::TelemetryStopped {
                        silent_s: silent.as_secs_f64(),
                        following,
                    }),
                    now,
                );
                return;
            }
        }
        self.advance(now);
    }

    /// Moves the sequence on as far as the vehicle's state allows.
    fn advance(&mut self, now: Instant) {
        match self.phase.clone() {
            Phase::Setup { since, asked_at } => self.setup(since, asked_at, now),
            Phase::Limits(_) => self.limits(now),
            Phase::Starting(attempt) => self.starting(attempt, now),
            Phase::AwaitPilot { since } => self.await_pilot(since, now),
            Phase::Flying { since_s } => self.flying(since_s),
            Phase::Following { .. } => self.following(now),
            Phase::Leaving {
                sent_at,
                tries,
                then,
            } => {
                let left = self.status.is_some_and(|(_, m)| m == HOLD);
                if left || (tries >= TRIES && now >= sent_at + RESEND) {
                    self.finish(then);
                } else if now >= sent_at + RESEND {
                    let mode = HOLD;
                    self.outbox.push_back(Command::SetMode(mode));
                    self.phase = Phase::Leaving {
                        sent_at: now,
                        tries: tries + 1,
                        then,
                    };
                }
            }
            Phase::Done => {}
        }
    }

    fn plan_time(&self) -> f64 {
        match (self.time_zero_s, self.last_fix) {
            (Some(t0), Some((f, _))) => f.time_s - t0,
            _ => f64::NAN,
        }
    }

    fn flying(&mut self, since_s: Option<f64>) {
        let Some((armed, mode)) = self.status else {
            return;
        };
        let Some((fix, p)) = self.last_fix else {
            return;
        };
        if !armed || mode != Mode::Auto {
            let at_s = self.plan_time();
            self.finish(Err(FlyError::LeftMode {
                wanted: Mode::Auto,
                now: mode,
                at_s,
            }));
            return;
        }
        if self.time_zero_s.is_none() {
            if since_s.is_some_and(|s| fix.time_s - s > PASS_Q0_S) {
                let distance_m = dist(p, self.config.path.start_m());
                self.finish(Err(FlyError::NeverPassedQ0 { distance_m }));
            }
            return;
        }
        if let Some(result) = self.arrival() {
            self.finish(result);
        }
    }

    /// The end of the flight once both the plan and the vehicle are at qF (or the plan is
    /// long over without the vehicle).
    fn arrival(&mut self) -> Option<Result<(), FlyError>> {
        let t = self.plan_time();
        let duration = self.config.path.duration_s();
        match self.arrived_s {
            Some(arrived) if t >= duration.max(arrived) + SETTLE_S => {
                let c = self.counts;
                Some(if c.rejected_commands > 0 {
                    Err(FlyError::SpeedRejected {
                        rejected: c.rejected_commands,
                        sent: c.speed_commands,
                        result: self.last_rejection,
                    })
                } else {
                    Ok(())
                })
            }
            None if t > duration + (0.25 * duration).max(30.0) => {
                let distance_m = self
                    .last_fix
                    .map_or(f64::NAN, |(_, p)| dist(p, self.config.path.end_m()));
                Some(Err(FlyError::NotArrived {
                    at_s: t,
                    distance_m,
                }))
            }
            _ => None,
        }
    }
}

/// The autopilot family flown (ArduPilot's way for any other).
fn family(config: &Config) -> Autopilot {
    config.autopilot.unwrap_or(Autopilot::ArduPilot)
}

/// The mode setpoints are followed in.
fn follow_mode(family: Autopilot) -> Mode {
    match family {
        Autopilot::Px4 => Mode::Offboard,
        Autopilot::ArduPilot => Mode::Guided,
    }
}

/// The path's direction at q0 (from the take-off point when the plan starts still).
fn first_direction(path: &PlannedPath, takeoff_m: [f64; 2]) -> [f64; 2] {
    let v = path.velocity_at(0.0);
    if crate::plane::norm(v) > 1e-9 {
        unit(v)
    } else {
        unit(sub(path.start_m(), takeoff_m))
    }
}
