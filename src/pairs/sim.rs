//! Test-only: the protocol on a fake clock. [`Sim`] joins a ground station's [`Client`]
//! and the mock autopilot's [`Server`] by an in-memory link with [`Faults`] in each
//! direction.

use std::time::Instant;

use mavlink::dialects::common::{MavCmd, MavMessage, MavMissionType};

use crate::link::client::{Client, Operation};
use crate::mission::{Mission, MissionItem, FRAME_RELATIVE_ALT_INT};
use crate::mock::faults::{DelayLine, Faults, Injector};
use crate::mock::server::{Config, Server};
use crate::wire::protocol::{Peer, ProtoError};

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
