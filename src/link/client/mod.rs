//! The ground-station side of the mission protocol: upload, download, clear and
//! set-current, each its own sans-IO state machine ([`Upload`], [`Download`], [`Clear`],
//! [`SetCurrent`]) with its own typed result, driven by one [`Client`].
//!
//! The client owns what every operation shares (MAVSDK's mission transfer calls the
//! operations work items): who talks to whom, the resend pacing and the give-up time, the
//! outbox, the events and what the vehicle last said. An [`Operation`] owns its states
//! and decides what to send first, how to answer each message, what to resend and what a
//! timeout means. Must not: read the clock (every call takes `now`), touch sockets or
//! frames, or print (progress leaves as [`Event`]s).

mod clear;
mod download;
mod pace;
mod set_current;
mod upload;

use std::collections::VecDeque;
use std::fmt;
use std::time::Instant;

use mavlink::dialects::common::{MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA};

pub use clear::Clear;
pub use download::{download_window, Download, Downloaded};
pub use set_current::SetCurrent;
pub use upload::{check_fits, Unconfirmed, Upload, Uploaded};

use crate::wire::protocol::{Event, Peer, ProtoError, Settings};
use pace::Pace;

/// What every operation shares: the two ends, the pacing, and what goes out.
#[derive(Debug, Clone)]
pub struct Core {
    target: Peer,
    settings: Settings,
    pace: Pace,
    outbox: VecDeque<MavMessage>,
    events: VecDeque<Event>,
    resends: u32,
    vehicle_said: Option<String>,
}

impl Core {
    fn send(&mut self, msg: MavMessage) {
        self.outbox.push_back(msg);
    }

    /// Counts a resend of `what` and tells the observer.
    fn resent(&mut self, what: &'static str) {
        self.resends += 1;
        self.events.push_back(Event::Resent {
            what,
            resends: self.resends,
        });
    }

    fn progress_event(&mut self, done: u16, total: u16) {
        self.events.push_back(Event::Progress { done, total });
    }

    /// Progress: the back-off restarts and the give-up time moves on.
    fn progress(&mut self, now: Instant) {
        self.pace.progress(now, &self.settings);
    }

    fn send_ack(&mut self, result: MavMissionResult, mission_type: MavMissionType) {
        self.send(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: self.target.system,
            target_component: self.target.component,
            mavtype: result,
            mission_type,
            opaque_id: 0,
        }));
    }

    /// Milliseconds since the last progress.
    fn waited_ms(&self, now: Instant) -> u64 {
        u64::try_from(now.duration_since(self.pace.last_progress).as_millis()).unwrap_or(u64::MAX)
    }

    /// The error for having waited every allowed timeout for `waiting_for`.
    fn timeout(&self, waiting_for: &'static str, now: Instant) -> ProtoError {
        ProtoError::Timeout {
            waiting_for,
            tries: self.settings.retries + 1,
            waited_ms: self.waited_ms(now),
            vehicle_said: self.vehicle_said.clone(),
        }
    }
}

/// The end of an operation with the error `result` maps to; `None` for ACCEPTED.
fn failed<T>(result: MavMissionResult, at: Option<u16>) -> Option<Result<T, ProtoError>> {
    ProtoError::from_result(result, at).map(Err)
}

/// One operation's states: what it sends first, and how it answers the vehicle and time.
/// Each hook returns the operation's end, or `None` while it goes on.
pub trait Operation {
    /// What the operation achieves.
    type Output: Clone + fmt::Debug + PartialEq;

    /// Queues the first message.
    fn start(&mut self, core: &mut Core, now: Instant);

    /// Acts on a message from the target addressed to us (STATUSTEXT aside).
    fn on_message(
        &mut self,
        core: &mut Core,
        msg: &MavMessage,
        now: Instant,
    ) -> Option<Result<Self::Output, ProtoError>>;

    /// Acts on a resend interval without progress: resends what is outstanding.
    fn on_resend(
        &mut self,
        core: &mut Core,
        now: Instant,
    ) -> Option<Result<Self::Output, ProtoError>>;

    /// Acts on every allowed timeout having passed without progress.
    fn on_give_up(
        &mut self,
        core: &mut Core,
        now: Instant,
    ) -> Option<Result<Self::Output, ProtoError>>;

    /// The mission type a cancel must tell the vehicle about (a transfer in progress).
    fn cancels(&self) -> Option<MavMissionType>;
}

/// One operation with one vehicle, driven by messages, timeouts and `now`.
#[derive(Debug, Clone)]
pub struct Client<Op: Operation> {
    me: Peer,
    core: Core,
    op: Op,
    outcome: Option<Result<Op::Output, ProtoError>>,
}

impl<Op: Operation> Client<Op> {
    /// Starts `op` between `me` and `target`: its first message is queued.
    pub fn new(me: Peer, target: Peer, settings: Settings, op: Op, now: Instant) -> Self {
        let mut client = Self {
            me,
            core: Core {
                target,
                settings,
                pace: Pace::new(now, &settings),
                outbox: VecDeque::new(),
                events: VecDeque::new(),
                resends: 0,
                vehicle_said: None,
            },
            op,
            outcome: None,
        };
        client.op.start(&mut client.core, now);
        client
    }

    /// The next message to send, if any.
    pub fn poll_transmit(&mut self) -> Option<MavMessage> {
        self.core.outbox.pop_front()
    }

    /// The next event for an observer, if any.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.core.events.pop_front()
    }

    /// When [`Client::handle_timeout`] must next be called; `None` once finished.
    pub fn deadline(&self) -> Option<Instant> {
        if self.outcome.is_some() {
            return None;
        }
        let pace = &self.core.pace;
        Some(pace.next_resend.min(pace.give_up_at(&self.core.settings)))
    }

    /// How the operation ended, once it has.
    /// `None` while it runs; a [`ProtoError`] when it failed.
    pub fn outcome(&self) -> Option<&Result<Op::Output, ProtoError>> {
        self.outcome.as_ref()
    }

    /// Messages sent more than once so far.
    pub fn resends(&self) -> u32 {
        self.core.resends
    }

    /// Ends the operation at the user's request; an upload or download in progress tells
    /// the vehicle MAV_MISSION_OPERATION_CANCELLED.
    pub fn cancel(&mut self) {
        if self.outcome.is_some() {
            return;
        }
        if let Some(mission_type) = self.op.cancels() {
            self.core.send_ack(
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                mission_type,
            );
        }
        self.outcome = Some(Err(ProtoError::Cancelled));
    }

    /// Feeds one message received from `from`. Traffic from any other system or component
    /// than the target, or addressed to someone else, changes nothing.
    pub fn handle_message(&mut self, from: Peer, msg: &MavMessage, now: Instant) {
        if self.outcome.is_some() || from != self.core.target || !self.me.is_addressed_by(msg) {
            return;
        }
        if let MavMessage::STATUSTEXT(text) = msg {
            let said = text.text.to_str().unwrap_or("<not UTF-8>").to_string();
            self.core.events.push_back(Event::VehicleText(said.clone()));
            self.core.vehicle_said = Some(said);
            return;
        }
        self.outcome = self.op.on_message(&mut self.core, msg, now);
    }

    /// Acts on expired deadlines: resends, or ends the operation once every allowed
    /// timeout has passed without progress. Calling it early does nothing.
    pub fn handle_timeout(&mut self, now: Instant) {
        if self.outcome.is_some() {
            return;
        }
        if now >= self.core.pace.give_up_at(&self.core.settings) {
            self.outcome = self.op.on_give_up(&mut self.core, now);
            return;
        }
        if now < self.core.pace.next_resend {
            return;
        }
        self.outcome = self.op.on_resend(&mut self.core, now);
        if self.outcome.is_none() {
            self.core.pace.resent(now, &self.core.settings);
        }
    }
}
