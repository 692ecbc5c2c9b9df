//! Download: MISSION_REQUEST_LIST until the vehicle counts, then one MISSION_REQUEST_INT
//! per item in order, each resent until its item comes, and a MISSION_ACK ACCEPTED at the
//! end.

use std::time::Instant;

use mavlink::dialects::common::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_REQUEST_INT_DATA,
    MISSION_REQUEST_LIST_DATA,
};

use super::{failed, Client, Core, Operation};
use crate::link::proto::{Peer, ProtoError, Settings};
use crate::mission::MissionItem;

/// What a download brought back.
#[derive(Debug, Clone, PartialEq)]
pub struct Downloaded {
    /// The vehicle's items, seq 0 first.
    pub items: Vec<MissionItem>,
    /// Its plan id, where it sends one.
    pub opaque_id: Option<u32>,
}

/// The download's states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Asking for the count.
    RequestList,
    /// Asking for item `items.len()` of `count`.
    RequestItems { count: u16, opaque_id: u32 },
}

/// A download of the vehicle's mission of one type.
#[derive(Debug, Clone)]
pub struct Download {
    mission_type: MavMissionType,
    state: State,
    items: Vec<MissionItem>,
    /// When the outstanding request (list or item) went out, and how often.
    asked_at: Option<Instant>,
    asks: u32,
}

impl Download {
    /// A download of the vehicle's `mission_type` items.
    pub fn new(mission_type: MavMissionType) -> Self {
        Self {
            mission_type,
            state: State::RequestList,
            items: Vec::new(),
            asked_at: None,
            asks: 0,
        }
    }

    /// Items received so far; at most 65535, the count being a u16 that ends the download.
    fn received(&self) -> u16 {
        u16::try_from(self.items.len()).unwrap_or(u16::MAX)
    }

    fn ask(&mut self, core: &mut Core, now: Instant) {
        self.asks += 1;
        self.asked_at = Some(now);
        let target = core.target;
        let (msg, what) = match self.state {
            State::RequestList => (
                MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                    target_system: target.system,
                    target_component: target.component,
                    mission_type: self.mission_type,
                }),
                "MISSION_REQUEST_LIST",
            ),
            State::RequestItems { .. } => (
                MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq: self.received(),
                    target_system: target.system,
                    target_component: target.component,
                    mission_type: self.mission_type,
                }),
                "MISSION_REQUEST_INT",
            ),
        };
        core.send(msg);
        if self.asks > 1 {
            core.resent(what);
        }
    }
}

impl Operation for Download {
    type Output = Downloaded;

    fn start(&mut self, core: &mut Core, now: Instant) {
        self.ask(core, now);
    }

    fn on_message(
        &mut self,
        core: &mut Core,
        msg: &MavMessage,
        now: Instant,
    ) -> Option<Result<Downloaded, ProtoError>> {
        match (msg, self.state) {
            (MavMessage::MISSION_COUNT(c), State::RequestList)
                if c.mission_type == self.mission_type =>
            {
                self.state = State::RequestItems {
                    count: c.count,
                    opaque_id: c.opaque_id,
                };
            }
            (MavMessage::MISSION_ITEM_INT(item), State::RequestItems { .. })
                if item.mission_type == self.mission_type
                    && usize::from(item.seq) == self.items.len() =>
            {
                self.items.push(MissionItem::from_mavlink(item));
            }
            (MavMessage::MISSION_ACK(ack), _) if ack.mission_type == self.mission_type => {
                // ERROR and INVALID_SEQUENCE are what ArduPilot answers late copies of an
                // upload's items with, so they cannot end a download; the timeout will
                // name them if nothing else comes.
                if matches!(
                    ack.mavtype,
                    MavMissionResult::MAV_MISSION_ERROR
                        | MavMissionResult::MAV_MISSION_INVALID_SEQUENCE
                ) {
                    core.vehicle_said = Some(format!("MISSION_ACK {:?}", ack.mavtype));
                    return None;
                }
                let at = match self.state {
                    State::RequestList => None,
                    State::RequestItems { .. } => Some(self.received()),
                };
                return failed(ack.mavtype, at);
            }
            _ => return None,
        }
        if let Some(asked_at) = self.asked_at {
            core.pace.observe(asked_at, now);
        }
        core.progress(now);
        let State::RequestItems { count, opaque_id } = self.state else {
            return None;
        };
        let done = self.received();
        self.asks = 0;
        core.progress_event(done, count);
        if done < count {
            self.ask(core, now);
            return None;
        }
        core.send_ack(MavMissionResult::MAV_MISSION_ACCEPTED, self.mission_type);
        Some(Ok(Downloaded {
            items: std::mem::take(&mut self.items),
            opaque_id: (opaque_id != 0).then_some(opaque_id),
        }))
    }

    fn on_resend(
        &mut self,
        core: &mut Core,
        now: Instant,
    ) -> Option<Result<Downloaded, ProtoError>> {
        self.ask(core, now);
        None
    }

    fn on_give_up(
        &mut self,
        core: &mut Core,
        now: Instant,
    ) -> Option<Result<Downloaded, ProtoError>> {
        let waiting_for = match self.state {
            State::RequestList => "MISSION_COUNT after MISSION_REQUEST_LIST",
            State::RequestItems { .. } => "MISSION_ITEM_INT after MISSION_REQUEST_INT",
        };
        Some(Err(core.timeout(waiting_for, now)))
    }

    fn cancels(&self) -> Option<MavMissionType> {
        Some(self.mission_type)
    }
}

impl Client<Download> {
    /// Starts downloading the vehicle's `mission_type` items.
    pub fn download(
        me: Peer,
        target: Peer,
        mission_type: MavMissionType,
        settings: Settings,
        now: Instant,
    ) -> Self {
        Self::new(me, target, settings, Download::new(mission_type), now)
    }
}
