//! The autopilot side of the mission protocol, as ArduCopter 4.7 and PX4 (main, early
//! 2026) behave in SITL: the state machine behind the mock autopilot.
//!
//! Owns the stored missions, the upload answers, the autopilots' own re-request and
//! give-up timers; HEARTBEAT and MISSION_CURRENT (saying what the flying mock's vehicle
//! sets with [`Server::set_status`] and [`Server::set_current_seq`]) are in
//! `server/stream.rs`, and the download answers (PX4's transfer
//! sequence among them, as PX4's source has it) are in `server/download.rs`. Must not:
//! touch sockets, read the clock or inject faults (the mock does that around it).

// MISSION_REQUEST (ArduPilot's and MAVLink 1 requests) and MISSION_SET_CURRENT are
// deprecated in the dialect but still what autopilots send and understand.
#![allow(deprecated)]

mod download;
mod stream;

use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    MavCmd, MavMessage, MavMissionResult, MavMissionType, MavResult, MavSeverity, COMMAND_ACK_DATA,
    MISSION_ACK_DATA, MISSION_COUNT_DATA, MISSION_REQUEST_DATA, MISSION_REQUEST_INT_DATA,
    STATUSTEXT_DATA,
};

use crate::mission::{
    is_do_command, is_global_frame, mission_type_id, Autopilot, Home, MissionItem,
};
use crate::wire::protocol::Peer;
use crate::wire::spelling::ardupilot_view;
use crate::wire::zones::{ardupilot_refuses, ardupilot_zone_view};
pub use stream::Status;

/// ArduPilot SITL's default home (CMAC, Canberra), the mock's unless told otherwise.
pub const SITL_HOME: Home = Home {
    lat_e7: -353_632_610,
    lon_e7: 1_491_652_300,
    alt_amsl_m: 584.0,
};

/// How the autopilot behaves; faults on the wire are the mock's business.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Which autopilot to behave like: ArduCopter 4.7 (see the module docs of
    /// [`crate::mock`]) or PX4 main, early 2026.
    pub autopilot: Autopilot,
    /// Our system and component (1:1 for an autopilot).
    pub me: Peer,
    /// Home: ArduPilot's seq 0 on download.
    pub home: Home,
    /// Most items a mission may have (NO_SPACE beyond); `None` is unlimited.
    pub capacity: Option<u16>,
    /// Answer the item with this seq with this result instead of accepting it.
    pub nack_at: Option<(u16, MavMissionResult)>,
    /// Request items with MISSION_REQUEST (as a MAVLink 1 autopilot must).
    pub request_with_v1_message: bool,
    /// Heartbeat, but never answer the mission protocol.
    pub silent: bool,
    /// HEARTBEAT and MISSION_CURRENT period: 1 s, as ArduPilot and PX4 stream them.
    pub stream_period: Duration,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            autopilot: Autopilot::ArduPilot,
            me: Peer {
                system: 1,
                component: 1,
            },
            home: SITL_HOME,
            capacity: None,
            nack_at: None,
            request_with_v1_message: false,
            silent: false,
            stream_period: STREAM_PERIOD,
        }
    }
}

/// A message to send: to one peer, or to every peer heard (`None`).
#[derive(Debug, Clone, PartialEq)]
pub struct Out {
    /// The peer, or `None` for every peer heard.
    pub to: Option<Peer>,
    /// The message.
    pub msg: MavMessage,
}

/// An upload in progress.
#[derive(Debug, Clone)]
struct Receiving {
    from: Peer,
    mission_type: MavMissionType,
    count: u16,
    expected: u16,
    /// PX4 builds the new mission aside; ArduPilot writes in place.
    staged: Vec<MissionItem>,
    last_item_at: Instant,
    last_request_at: Instant,
}

/// ArduPilot re-requests a missing item after this long.
const ARDUPILOT_REREQUEST: Duration = Duration::from_secs(1);
/// ArduPilot gives up an upload this long after the last item, with OPERATION_CANCELLED.
const ARDUPILOT_GIVE_UP: Duration = Duration::from_secs(8);
/// PX4 re-requests a missing item after this long.
const PX4_REREQUEST: Duration = Duration::from_millis(270);
/// PX4 aborts an upload this long after the last item, with a STATUSTEXT and no ACK.
const PX4_GIVE_UP: Duration = Duration::from_secs(5);
/// HEARTBEAT and MISSION_CURRENT period of both autopilots.
const STREAM_PERIOD: Duration = Duration::from_secs(1);

/// The autopilot: its missions, its upload state, and what it has to say.
#[derive(Debug, Clone)]
pub struct Server {
    config: Config,
    /// Items per mission type id, as uploaded (ArduPilot's seq 0 is replaced by home on
    /// the way out).
    store: BTreeMap<u8, Vec<MissionItem>>,
    /// PX4's plan id per mission type id.
    opaque_ids: BTreeMap<u8, u32>,
    current_seq: u16,
    receiving: Option<Receiving>,
    /// The peer of the last completed upload, which PX4 re-ACKs a repeated last item for.
    last_upload: Option<(Peer, MavMissionType)>,
    /// PX4's download in progress.
    sending: Option<download::Sending>,
    outbox: VecDeque<Out>,
    next_stream_at: Instant,
    changed: bool,
    status: Status,
}

/// PX4's plan id: a CRC32 over the items' fields, never 0 (0 means "no id").
pub fn plan_id(items: &[MissionItem]) -> u32 {
    let mut crc = crc_any::CRCu32::crc32();
    for item in items {
        crc.digest(&item.seq.to_le_bytes());
        crc.digest(&[crate::mission::frame_id(item.frame)]);
        crc.digest(&crate::mission::command_id(item.command).to_le_bytes());
        crc.digest(&[item.current, item.autocontinue]);
        for p in item.params() {
            crc.digest(&p.to_bits().to_le_bytes());
        }
        crc.digest(&item.x.to_le_bytes());
        crc.digest(&item.y.to_le_bytes());
        crc.digest(&item.z.to_bits().to_le_bytes());
    }
    crc.get_crc().max(1)
}

/// The COMMAND_ACK of `command` with `result`, for `to`.
pub fn command_ack(to: Peer, command: MavCmd, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: to.system,
        target_component: to.component,
    })
}

impl Server {
    /// A fresh autopilot with no mission.
    pub fn new(config: Config, now: Instant) -> Self {
        Self {
            config,
            store: BTreeMap::new(),
            opaque_ids: BTreeMap::new(),
            current_seq: 0,
            receiving: None,
            last_upload: None,
            sending: None,
            outbox: VecDeque::new(),
            next_stream_at: now,
            changed: false,
            status: Status::default(),
        }
    }

    /// The stored mission of `mission_type` exactly as uploaded (ArduPilot's seq 0 as the
    /// ground station sent it, not home).
    pub fn uploaded(&self, mission_type: MavMissionType) -> &[MissionItem] {
        self.stored(mission_type)
    }

    /// Home from now on (ArduPilot's seq 0 on download): where the flying mock's vehicle
    /// stands.
    pub fn set_home(&mut self, home: Home) {
        self.config.home = home;
    }

    /// The mission of `mission_type` as a download returns it (ArduPilot: home at seq 0,
    /// frames rewritten, NaN stored as 0; fence and rally items normalised as
    /// [`ardupilot_zone_view`] says).
    pub fn mission(&self, mission_type: MavMissionType) -> Vec<MissionItem> {
        let stored = self.stored(mission_type);
        match self.config.autopilot {
            Autopilot::Px4 => stored.to_vec(),
            Autopilot::ArduPilot => {
                let with_home = mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION;
                let n = if with_home {
                    stored.len().max(1)
                } else {
                    stored.len()
                };
                (0..n)
                    .map(|i| {
                        if with_home && i == 0 {
                            self.config.home.item()
                        } else if with_home {
                            ardupilot_view(&stored[i])
                        } else {
                            ardupilot_zone_view(&stored[i])
                        }
                    })
                    .collect()
            }
        }
    }

    /// True while an upload is in progress.
    pub fn is_receiving(&self) -> bool {
        self.receiving.is_some()
    }

    /// True once after each change of a stored mission (for the mock's dump).
    pub fn take_changed(&mut self) -> bool {
        std::mem::take(&mut self.changed)
    }

    /// The next message to send.
    pub fn poll_transmit(&mut self) -> Option<Out> {
        self.outbox.pop_front()
    }

    /// When [`Server::handle_timeout`] must next run.
    pub fn deadline(&self) -> Instant {
        let mut at = self.next_stream_at;
        if let Some(r) = &self.receiving {
            let (rerequest, give_up) = self.timers();
            at = at
                .min(r.last_request_at + rerequest)
                .min(r.last_item_at + give_up);
        }
        at
    }

    fn timers(&self) -> (Duration, Duration) {
        match self.config.autopilot {
            Autopilot::ArduPilot => (ARDUPILOT_REREQUEST, ARDUPILOT_GIVE_UP),
            Autopilot::Px4 => (PX4_REREQUEST, PX4_GIVE_UP),
        }
    }

    /// The plan id of the stored `mission_type` mission that PX4 sends (in MISSION_ACK,
    /// MISSION_COUNT and MISSION_CURRENT); 0, "no id", for ArduPilot or no mission.
    fn plan_id_of(&self, mission_type: MavMissionType) -> u32 {
        match self.config.autopilot {
            Autopilot::Px4 => self
                .opaque_ids
                .get(&mission_type_id(mission_type))
                .copied()
                .unwrap_or(0),
            Autopilot::ArduPilot => 0,
        }
    }

    fn stored(&self, mission_type: MavMissionType) -> &[MissionItem] {
        self.store
            .get(&mission_type_id(mission_type))
            .map_or(&[], Vec::as_slice)
    }

    fn send(&mut self, to: Option<Peer>, msg: MavMessage) {
        self.outbox.push_back(Out { to, msg });
    }

    fn ack(&mut self, to: Peer, mission_type: MavMissionType, result: MavMissionResult) {
        let opaque_id = match result {
            MavMissionResult::MAV_MISSION_ACCEPTED => self.plan_id_of(mission_type),
            _ => 0,
        };
        self.send(
            Some(to),
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: to.system,
                target_component: to.component,
                mavtype: result,
                mission_type,
                opaque_id,
            }),
        );
    }

    fn request(&mut self, to: Peer, mission_type: MavMissionType, seq: u16) {
        let use_int =
            self.config.autopilot == Autopilot::Px4 && !self.config.request_with_v1_message;
        let msg = if use_int {
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: to.system,
                target_component: to.component,
                mission_type,
            })
        } else {
            MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq,
                target_system: to.system,
                target_component: to.component,
                mission_type,
            })
        };
        self.send(Some(to), msg);
    }

    fn mission_count_for_download(&self, mission_type: MavMissionType) -> u16 {
        u16::try_from(self.mission(mission_type).len()).unwrap_or(u16::MAX)
    }

    /// Runs the periodic streams and the upload timers due at `now`.
    pub fn handle_timeout(&mut self, now: Instant) {
        if now >= self.next_stream_at {
            self.next_stream_at = now + self.config.stream_period;
            self.stream();
        }
        let (rerequest, give_up) = self.timers();
        let Some(r) = self.receiving.clone() else {
            return;
        };
        if now >= r.last_item_at + give_up {
            self.receiving = None;
            match self.config.autopilot {
                Autopilot::ArduPilot => self.ack(
                    r.from,
                    r.mission_type,
                    MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                ),
                Autopilot::Px4 => self.send(
                    Some(r.from),
                    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                        severity: MavSeverity::MAV_SEVERITY_CRITICAL,
                        text: "Mission upload: operation timeout".into(),
                        id: 0,
                        chunk_seq: 0,
                    }),
                ),
            }
        } else if now >= r.last_request_at + rerequest && !self.config.silent {
            if let Some(rx) = &mut self.receiving {
                rx.last_request_at = now;
            }
            self.request(r.from, r.mission_type, r.expected);
        }
    }

    /// Feeds one message from `from`; messages addressed to other systems are ignored.
    pub fn handle_message(&mut self, from: Peer, msg: &MavMessage, now: Instant) {
        if self.config.silent || !self.config.me.is_addressed_by(msg) {
            return;
        }
        match msg {
            MavMessage::MISSION_COUNT(c) => self.on_count(from, c, now),
            MavMessage::MISSION_ITEM_INT(item) => {
                self.on_item(from, MissionItem::from_mavlink(item), now)
            }
            MavMessage::MISSION_REQUEST_LIST(r) => self.on_request_list(from, r.mission_type),
            MavMessage::MISSION_REQUEST_INT(r) => {
                self.on_download_request(from, r.seq, r.mission_type)
            }
            MavMessage::MISSION_REQUEST(r) => self.on_download_request(from, r.seq, r.mission_type),
            MavMessage::MISSION_CLEAR_ALL(c) => {
                let all = c.mission_type == MavMissionType::MAV_MISSION_TYPE_ALL;
                if all && self.config.autopilot == Autopilot::ArduPilot {
                    // ArduPilot clears one type at a time (GCS_MAVLink: no handler for ALL).
                    self.ack(
                        from,
                        c.mission_type,
                        MavMissionResult::MAV_MISSION_UNSUPPORTED,
                    );
                    return;
                }
                let types: Vec<u8> = if all {
                    self.store.keys().copied().collect()
                } else {
                    vec![mission_type_id(c.mission_type)]
                };
                for t in types {
                    self.store.remove(&t);
                    self.opaque_ids.remove(&t);
                }
                self.receiving = None;
                self.current_seq = 0;
                self.changed = true;
                self.ack(from, c.mission_type, MavMissionResult::MAV_MISSION_ACCEPTED);
            }
            MavMessage::MISSION_SET_CURRENT(s) => {
                let known = self.set_current(s.seq);
                if known {
                    // Confirm at once, as autopilots do, rather than at the next period.
                    self.stream();
                }
            }
            MavMessage::COMMAND_LONG(cmd)
                if cmd.command == MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT =>
            {
                let result = if cmd.param1.is_finite()
                    && cmd.param1 >= 0.0
                    && cmd.param1 <= f32::from(u16::MAX)
                    // Checked to be a whole-ish number in range just above.
                    && self.set_current(cmd.param1 as u16)
                {
                    MavResult::MAV_RESULT_ACCEPTED
                } else {
                    MavResult::MAV_RESULT_DENIED
                };
                self.send(Some(from), command_ack(from, cmd.command, result));
                if result == MavResult::MAV_RESULT_ACCEPTED {
                    self.stream();
                }
            }
            MavMessage::MISSION_ACK(ack)
                if ack.mavtype == MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
                    && self.receiving.as_ref().is_some_and(|r| r.from == from) =>
            {
                self.receiving = None;
            }
            MavMessage::MISSION_ACK(ack) => self.on_download_ack(from, ack.mission_type),
            _ => {}
        }
    }

    fn set_current(&mut self, seq: u16) -> bool {
        let total = self.mission_count_for_download(MavMissionType::MAV_MISSION_TYPE_MISSION);
        if seq < total {
            self.current_seq = seq;
            true
        } else {
            false
        }
    }

    fn on_count(&mut self, from: Peer, c: &MISSION_COUNT_DATA, now: Instant) {
        if self.config.capacity.is_some_and(|cap| c.count > cap) {
            self.receiving = None;
            self.ack(from, c.mission_type, MavMissionResult::MAV_MISSION_NO_SPACE);
            return;
        }
        if c.count == 0 {
            let t = mission_type_id(c.mission_type);
            self.store.remove(&t);
            self.opaque_ids.remove(&t);
            self.receiving = None;
            self.changed = true;
            self.ack(from, c.mission_type, MavMissionResult::MAV_MISSION_ACCEPTED);
            return;
        }
        // A repeated count restarts the upload at seq 0 (both autopilots do).
        self.receiving = Some(Receiving {
            from,
            mission_type: c.mission_type,
            count: c.count,
            expected: 0,
            staged: Vec::new(),
            last_item_at: now,
            last_request_at: now,
        });
        self.request(from, c.mission_type, 0);
    }

    fn on_item(&mut self, from: Peer, item: MissionItem, now: Instant) {
        let autopilot = self.config.autopilot;
        let Some(r) = self.receiving.as_mut().filter(|r| r.from == from) else {
            self.on_item_while_idle(from, item);
            return;
        };
        if item.mission_type != r.mission_type {
            return;
        }
        if item.seq != r.expected {
            if autopilot == Autopilot::ArduPilot {
                self.ack(
                    from,
                    item.mission_type,
                    MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
                );
            }
            return;
        }
        let rejection = match self.config.nack_at {
            Some((seq, result)) if seq == item.seq => Some(result),
            _ if autopilot == Autopilot::Px4
                && is_do_command(item.command)
                && is_global_frame(item.frame) =>
            {
                Some(MavMissionResult::MAV_MISSION_UNSUPPORTED)
            }
            _ if autopilot == Autopilot::ArduPilot && ardupilot_refuses(&item) => {
                Some(MavMissionResult::MAV_MISSION_INVALID_PARAM1)
            }
            _ => None,
        };
        if let Some(result) = rejection {
            self.receiving = None;
            self.ack(from, item.mission_type, result);
            return;
        }
        r.expected += 1;
        r.last_item_at = now;
        r.last_request_at = now;
        let (mission_type, expected, count) = (r.mission_type, r.expected, r.count);
        match autopilot {
            Autopilot::Px4 => r.staged.push(item),
            Autopilot::ArduPilot => {
                // ArduPilot writes each item into its mission as it arrives.
                let store = self.store.entry(mission_type_id(mission_type)).or_default();
                let i = usize::from(item.seq);
                if i < store.len() {
                    store[i] = item;
                } else {
                    store.push(item);
                }
                self.changed = true;
            }
        }
        if expected < count {
            self.request(from, mission_type, expected);
            return;
        }
        let Some(done) = self.receiving.take() else {
            return;
        };
        let t = mission_type_id(mission_type);
        match autopilot {
            Autopilot::Px4 => {
                self.opaque_ids.insert(t, plan_id(&done.staged));
                self.store.insert(t, done.staged);
            }
            Autopilot::ArduPilot => {
                self.store
                    .entry(t)
                    .or_default()
                    .truncate(usize::from(count));
            }
        }
        self.changed = true;
        self.current_seq = 0;
        self.last_upload = Some((from, mission_type));
        self.ack(from, mission_type, MavMissionResult::MAV_MISSION_ACCEPTED);
    }

    fn on_item_while_idle(&mut self, from: Peer, item: MissionItem) {
        match self.config.autopilot {
            // ArduPilot answers any item it is not receiving, a repeated last one included.
            Autopilot::ArduPilot => {
                self.ack(from, item.mission_type, MavMissionResult::MAV_MISSION_ERROR)
            }
            Autopilot::Px4 => {
                let last = self.stored(item.mission_type).len().checked_sub(1);
                let repeat_of_last = self.last_upload == Some((from, item.mission_type))
                    && last == Some(usize::from(item.seq));
                if repeat_of_last {
                    self.ack(
                        from,
                        item.mission_type,
                        MavMissionResult::MAV_MISSION_ACCEPTED,
                    );
                }
            }
        }
    }
}
