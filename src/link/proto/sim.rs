//! Test-only: the protocol on a fake clock. [`Sim`] joins a [`Client`] and a [`Server`]
//! by an in-memory link with [`Faults`] in each direction; [`Probe`] is a raw ground
//! station that sends what a test says to a [`Server`] and lets fake time run to its
//! answers and timers.

use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavCmd, MavMessage, MavMissionType};

use super::client::{Client, Operation};
use super::server::{Config, Server};
use super::{Peer, ProtoError};
use crate::link::faults::{DelayLine, Faults, Injector};
use crate::mission::{Mission, MissionItem, FRAME_RELATIVE_ALT_INT};

#[derive(Debug, Clone)]
enum Packet {
    Up(MavMessage),
    Down(MavMessage),
}

/// The pair and the wire between them.
pub struct Sim<Op: Operation> {
    pub client: Client<Op>,
    pub server: Server,
    pub now: Instant,
    faults: Injector,
    wire: DelayLine<Packet>,
    /// Drop the server's n-th MISSION_ACK (1-based) when set.
    pub drop_ack: Option<u32>,
    acks_seen: u32,
    pub steps: u64,
    /// Client → server messages delivered, for checks.
    pub delivered_up: u64,
    /// Whether a server MISSION_ACK was dropped.
    pub dropped_ack: bool,
}

pub const GCS: Peer = Peer::GROUND_STATION;
pub const VEHICLE: Peer = Peer {
    system: 1,
    component: 1,
};

/// A waypoint mission of `n` items (seq 0 the home row), with a DO_CHANGE_SPEED at 2.
pub fn mission(n: u16) -> Mission {
    let items = (0..n)
        .map(|seq| MissionItem {
            seq,
            frame: FRAME_RELATIVE_ALT_INT,
            command: if seq == 2 {
                MavCmd::MAV_CMD_DO_CHANGE_SPEED
            } else {
                MavCmd::MAV_CMD_NAV_WAYPOINT
            },
            current: 0,
            autocontinue: 1,
            param1: 0.0,
            param2: if seq == 2 { 5.0 } else { f32::NAN },
            param3: 0.0,
            param4: if seq == 2 { 0.0 } else { f32::NAN },
            x: -353_632_610 + i32::from(seq) * 100,
            y: 1_491_652_300 + i32::from(seq) * 37,
            z: 20.0 + f32::from(seq % 7),
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
        .collect();
    // Built from valid parts: seq in order, DO item without NaN.
    Mission::new(items).expect("valid test mission")
}

impl<Op: Operation> Sim<Op> {
    /// `client` against a fresh server of `config`; `faults.delay` is the latency each
    /// way.
    pub fn new(client: Client<Op>, config: Config, faults: Faults, now: Instant) -> Self {
        Self {
            client,
            server: Server::new(config, now),
            now,
            faults: Injector::new(faults),
            wire: DelayLine::default(),
            drop_ack: None,
            acks_seen: 0,
            steps: 0,
            delivered_up: 0,
            dropped_ack: false,
        }
    }

    fn put(&mut self, packet: Packet) {
        let is_ack = matches!(&packet, Packet::Down(MavMessage::MISSION_ACK(_)));
        if is_ack {
            self.acks_seen += 1;
            if self.drop_ack == Some(self.acks_seen) {
                self.dropped_ack = true;
                return;
            }
        }
        let delay = self.faults.faults().delay;
        let copies = self.faults.inject(&mut self.wire, delay, self.now, packet);
        if is_ack && copies == 0 {
            self.dropped_ack = true;
        }
    }

    /// Runs to the client's result, or gives up after `max_steps` events.
    /// `None` when `max_steps` pass first; otherwise the operation's own result.
    pub fn run(&mut self, max_steps: u64) -> Option<Result<Op::Output, ProtoError>> {
        loop {
            while let Some(msg) = self.client.poll_transmit() {
                self.put(Packet::Up(msg));
            }
            while let Some(out) = self.server.poll_transmit() {
                if out.to.is_none_or(|p| p == GCS) {
                    self.put(Packet::Down(out.msg));
                }
            }
            while self.client.poll_event().is_some() {}
            if let Some(outcome) = self.client.outcome() {
                return Some(outcome.clone());
            }
            self.steps += 1;
            if self.steps > max_steps {
                return None;
            }
            let next_packet = self.wire.next_due();
            let next = [
                next_packet,
                self.client.deadline(),
                Some(self.server.deadline()),
            ]
            .into_iter()
            .flatten()
            .min()?;
            self.now = self.now.max(next);
            if next_packet == Some(next) {
                match self.wire.pop_due(self.now)? {
                    Packet::Up(msg) => {
                        self.delivered_up += 1;
                        self.server.handle_message(GCS, &msg, self.now);
                    }
                    Packet::Down(msg) => self.client.handle_message(VEHICLE, &msg, self.now),
                }
            } else {
                self.client.handle_timeout(self.now);
                self.server.handle_timeout(self.now);
            }
        }
    }
}

/// A raw ground station against a [`Server`] on a fake clock: what it sends arrives at
/// once, and waiting runs the server's timers at exactly their deadlines.
pub struct Probe {
    pub server: Server,
    /// Fake time: starts at the server's creation, moves only by waiting.
    pub now: Instant,
    start: Instant,
}

impl Probe {
    /// A fresh server of `config`, with its first HEARTBEAT and MISSION_CURRENT due now.
    pub fn new(config: Config) -> Self {
        let start = Instant::now();
        Self {
            server: Server::new(config, start),
            now: start,
            start,
        }
    }

    /// Fake time since the start.
    pub fn elapsed(&self) -> Duration {
        self.now - self.start
    }

    /// Sends `msg` from the ground station.
    pub fn send(&mut self, msg: MavMessage) {
        self.server.handle_message(GCS, &msg, self.now);
    }

    /// The next message for us that `pred` accepts, waiting at most `within` of fake
    /// time; others are dropped. `None` when none comes in time.
    pub fn expect(
        &mut self,
        within: Duration,
        pred: impl Fn(&MavMessage) -> bool,
    ) -> Option<MavMessage> {
        let until = self.now + within;
        // Bounded: each step runs a server deadline, and each deadline moves on.
        for _ in 0..1_000_000 {
            while let Some(out) = self.server.poll_transmit() {
                if out.to.is_none_or(|p| p == GCS) && pred(&out.msg) {
                    return Some(out.msg);
                }
            }
            let next = self.server.deadline().max(self.now);
            if next > until {
                self.now = until;
                return None;
            }
            self.now = next;
            self.server.handle_timeout(self.now);
        }
        panic!(
            "the server's deadline stopped moving at {:?}",
            self.elapsed()
        );
    }
}
