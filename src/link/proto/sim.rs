//! Test-only: a [`Client`] and a [`Server`] joined by an in-memory link with
//! latency, loss, duplication and reordering, on a fake clock.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavCmd, MavMessage, MavMissionType};

use super::client::Client;
use super::server::{Config, Server};
use super::{Outcome, Peer};
use crate::mission::{Mission, MissionItem, FRAME_RELATIVE_ALT_INT};

/// Link faults, each direction.
#[derive(Debug, Clone, Copy, Default)]
pub struct Link {
    pub loss: f64,
    pub duplicate: f64,
    pub reorder: f64,
    pub latency: Duration,
    /// Drop the server's n-th MISSION_ACK (1-based) when set.
    pub drop_ack: Option<u32>,
}

#[derive(Debug, Clone)]
enum Packet {
    Up(MavMessage),
    Down(MavMessage),
}

/// The pair and the wire between them.
pub struct Sim {
    pub client: Client,
    pub server: Server,
    pub now: Instant,
    link: Link,
    rng: u64,
    wire: BTreeMap<(Instant, u64), Packet>,
    counter: u64,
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

impl Sim {
    pub fn new(client: Client, config: Config, link: Link, seed: u64, now: Instant) -> Self {
        Self {
            client,
            server: Server::new(config, now),
            now,
            link,
            rng: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
            wire: BTreeMap::new(),
            counter: 0,
            acks_seen: 0,
            steps: 0,
            delivered_up: 0,
            dropped_ack: false,
        }
    }

    fn chance(&mut self, p: f64) -> bool {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        p > 0.0 && (self.rng >> 11) as f64 / (1u64 << 53) as f64 > 1.0 - p
    }

    fn put(&mut self, packet: Packet) {
        if let Packet::Down(MavMessage::MISSION_ACK(_)) = &packet {
            self.acks_seen += 1;
            if self.link.drop_ack == Some(self.acks_seen) {
                self.dropped_ack = true;
                return;
            }
        }
        if self.chance(self.link.loss) {
            if let Packet::Down(MavMessage::MISSION_ACK(_)) = &packet {
                self.dropped_ack = true;
            }
            return;
        }
        let copies = if self.chance(self.link.duplicate) {
            2
        } else {
            1
        };
        for _ in 0..copies {
            let hold = if self.chance(self.link.reorder) {
                self.link.latency * 3 + Duration::from_millis(2)
            } else {
                Duration::ZERO
            };
            self.counter += 1;
            self.wire.insert(
                (self.now + self.link.latency + hold, self.counter),
                packet.clone(),
            );
        }
    }

    /// Runs to the client's outcome, or gives up after `max_steps` events.
    pub fn run(&mut self, max_steps: u64) -> Option<Outcome> {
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
            let next_packet = self.wire.keys().next().map(|k| k.0);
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
                let key = *self.wire.keys().next()?;
                match self.wire.remove(&key)? {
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
