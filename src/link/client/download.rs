//! Download: MISSION_REQUEST_LIST until the vehicle counts, then MISSION_REQUEST_INT for
//! the items, pipelined where the vehicle answers each request on its own, and a
//! MISSION_ACK ACCEPTED once every item came.
//!
//! Up to `window` requests are outstanding at once: ArduPilot answers any request with its
//! item, so the window is the upload's; PX4 keeps one transfer sequence and aborts the
//! download on a request out of turn (its source, as `proto/server/download.rs` cites
//! it), and an autopilot of neither family may do the same, so theirs is one request at a
//! time. An item is kept by its seq, once; the download ends when every seq `0..count`
//! holds one.
//! An item arriving whose request went out after that of a still missing item says the
//! missing one was lost (its request or its answer), and it is asked again at once; when
//! nothing arrives for a resend interval, every missing item of the window is.

use std::time::Instant;

use mavlink::dialects::common::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_REQUEST_INT_DATA,
    MISSION_REQUEST_LIST_DATA,
};

use super::{failed, Client, Core, Operation};
use crate::mission::{Autopilot, MissionItem};
use crate::wire::protocol::{Peer, ProtoError, Settings};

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
    /// Asking for the items of `count`.
    RequestItems { count: u16, opaque_id: u32 },
}

/// One item's request: when it last went out, and its place in the order of requests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Asked {
    at: Instant,
    order: u64,
}

/// A download of the vehicle's mission of one type.
#[derive(Debug, Clone)]
pub struct Download {
    mission_type: MavMissionType,
    /// Requests outstanding at once (at least 1).
    window: u16,
    state: State,
    /// The items by seq, once the count is known.
    items: Vec<Option<MissionItem>>,
    /// Each seq's last request.
    asked: Vec<Option<Asked>>,
    /// Items `0..done` have come.
    done: u16,
    /// The lowest seq never requested.
    next: u16,
    /// Requests sent so far (list and items), which orders them.
    requests: u64,
    /// When MISSION_REQUEST_LIST last went out.
    list_asked_at: Option<Instant>,
}

/// Requests a download from a vehicle of `autopilot` may have outstanding: the upload's
/// window for ArduPilot (which answers each request on its own), one for anything else.
pub fn download_window(autopilot: Option<Autopilot>, settings: &Settings) -> u16 {
    match autopilot {
        Some(Autopilot::ArduPilot) => settings.window_items.max(1),
        Some(Autopilot::Px4) | None => 1,
    }
}

impl Download {
    /// A download of the vehicle's `mission_type` items with up to `window` requests
    /// outstanding (0 counts as 1).
    pub fn new(mission_type: MavMissionType, window: u16) -> Self {
        Self {
            mission_type,
            window: window.max(1),
            state: State::RequestList,
            items: Vec::new(),
            asked: Vec::new(),
            done: 0,
            next: 0,
            requests: 0,
            list_asked_at: None,
        }
    }

    fn ask_list(&mut self, core: &mut Core, now: Instant) {
        if self.list_asked_at.replace(now).is_some() {
            core.resent("MISSION_REQUEST_LIST");
        }
        self.requests += 1;
        core.send(MavMessage::MISSION_REQUEST_LIST(
            MISSION_REQUEST_LIST_DATA {
                target_system: core.target.system,
                target_component: core.target.component,
                mission_type: self.mission_type,
            },
        ));
    }

    fn ask_item(&mut self, core: &mut Core, seq: u16, now: Instant) {
        let order = self.requests;
        self.requests += 1;
        if self.asked[usize::from(seq)]
            .replace(Asked { at: now, order })
            .is_some()
        {
            core.resent("MISSION_REQUEST_INT");
        }
        core.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: core.target.system,
            target_component: core.target.component,
            mission_type: self.mission_type,
        }));
    }

    /// Requests new seqs up to the window past the first missing item.
    fn fill(&mut self, core: &mut Core, count: u16, now: Instant) {
        let limit = (u32::from(self.done) + u32::from(self.window)).min(u32::from(count));
        while u32::from(self.next) < limit {
            let seq = self.next;
            self.next += 1;
            self.ask_item(core, seq, now);
        }
    }

    /// The missing seqs requested so far whose last request went out before `order`
    /// (every one of them when `None`).
    fn missing_before(&self, order: Option<u64>) -> Vec<u16> {
        (self.done..self.next)
            .filter(|&seq| {
                let i = usize::from(seq);
                self.items[i].is_none()
                    && self.asked[i].is_some_and(|a| order.is_none_or(|o| a.order < o))
            })
            .collect()
    }

    /// Keeps item `seq` if it is new; true when it was.
    fn keep(&mut self, core: &mut Core, seq: u16, item: MissionItem, now: Instant) -> bool {
        let i = usize::from(seq);
        if self.items.get(i).is_none_or(|kept| kept.is_some()) {
            return false;
        }
        self.items[i] = Some(item);
        if let Some(asked) = self.asked[i] {
            core.pace.observe(asked.at, now);
        }
        while self
            .items
            .get(usize::from(self.done))
            .is_some_and(Option::is_some)
        {
            self.done += 1;
        }
        true
    }

    fn on_item(
        &mut self,
        core: &mut Core,
        seq: u16,
        item: MissionItem,
        count: u16,
        opaque_id: u32,
        now: Instant,
    ) -> Option<Result<Downloaded, ProtoError>> {
        if !self.keep(core, seq, item, now) {
            return None;
        }
        core.progress(now);
        core.progress_event(self.done, count);
        if self.done == count {
            return self.finish(core, opaque_id);
        }
        let lost = self.missing_before(self.asked[usize::from(seq)].map(|a| a.order));
        for seq in lost {
            self.ask_item(core, seq, now);
        }
        self.fill(core, count, now);
        None
    }

    /// One request at a time, an ERROR is how PX4 ends a download it took a request out
    /// of turn for (a late copy of an old one): its transfer is gone, and a new one must
    /// start at seq 0, so everything starts over from MISSION_REQUEST_LIST.
    fn start_over(&mut self, core: &mut Core, now: Instant) {
        if self.window > 1 || self.state == State::RequestList {
            return;
        }
        tracing::debug!(
            done = self.done,
            "the vehicle ended the download: starting over"
        );
        *self = Self {
            requests: self.requests,
            ..Self::new(self.mission_type, self.window)
        };
        self.ask_list(core, now);
    }

    fn finish(
        &mut self,
        core: &mut Core,
        opaque_id: u32,
    ) -> Option<Result<Downloaded, ProtoError>> {
        core.send_ack(MavMissionResult::MAV_MISSION_ACCEPTED, self.mission_type);
        Some(Ok(Downloaded {
            items: std::mem::take(&mut self.items)
                .into_iter()
                .flatten()
                .collect(),
            opaque_id: (opaque_id != 0).then_some(opaque_id),
        }))
    }
}

impl Operation for Download {
    type Output = Downloaded;

    fn start(&mut self, core: &mut Core, now: Instant) {
        self.ask_list(core, now);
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
                if let Some(at) = self.list_asked_at {
                    core.pace.observe(at, now);
                }
                core.progress(now);
                self.state = State::RequestItems {
                    count: c.count,
                    opaque_id: c.opaque_id,
                };
                self.items = vec![None; usize::from(c.count)];
                self.asked = vec![None; usize::from(c.count)];
                core.progress_event(0, c.count);
                if c.count == 0 {
                    return self.finish(core, c.opaque_id);
                }
                self.fill(core, c.count, now);
                None
            }
            (MavMessage::MISSION_ITEM_INT(item), State::RequestItems { count, opaque_id })
                if item.mission_type == self.mission_type =>
            {
                let item = MissionItem::from_mavlink(item);
                self.on_item(core, item.seq, item, count, opaque_id, now)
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
                    if ack.mavtype == MavMissionResult::MAV_MISSION_ERROR {
                        self.start_over(core, now);
                    }
                    return None;
                }
                let at = match self.state {
                    State::RequestList => None,
                    State::RequestItems { .. } => Some(self.done),
                };
                failed(ack.mavtype, at)
            }
            _ => None,
        }
    }

    fn on_resend(
        &mut self,
        core: &mut Core,
        now: Instant,
    ) -> Option<Result<Downloaded, ProtoError>> {
        match self.state {
            State::RequestList => self.ask_list(core, now),
            State::RequestItems { .. } => {
                for seq in self.missing_before(None) {
                    self.ask_item(core, seq, now);
                }
            }
        }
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
    /// Starts downloading the `mission_type` items of a vehicle of `autopilot` (which
    /// decides how many requests may be outstanding: [`download_window`]).
    pub fn download(
        me: Peer,
        target: Peer,
        mission_type: MavMissionType,
        autopilot: Option<Autopilot>,
        settings: Settings,
        now: Instant,
    ) -> Self {
        let window = download_window(autopilot, &settings);
        Self::new(
            me,
            target,
            settings,
            Download::new(mission_type, window),
            now,
        )
    }
}
