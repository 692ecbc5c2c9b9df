//! Upload: the mission checked, then MISSION_COUNT and the items, pipelined.
//!
//! `MISSION_COUNT` first ([`State::SendCount`]), resent until the vehicle requests an item.
//! From then on ([`State::SendItems`]) a request for seq `k` means the vehicle holds items
//! `0..k` (autopilots accept items in order), so the highest seq requested so far is the
//! vehicle's expected seq (`acked`). A lower request whose item went out less than a resend
//! interval ago is a late copy and changes nothing; any other lower request means the
//! vehicle went back (e.g. a duplicated MISSION_COUNT restarts ArduPilot at 0), so `acked`
//! follows it down. Items are streamed unasked up to `window_items` past `acked`, each at
//! the seq the vehicle will expect once the ones before it arrive, and every request is
//! answered unless the item went out less than a resend interval ago (it is still in
//! flight). When `acked` stops moving for a resend interval (a few measured round trips),
//! the stream goes back to `acked`: the loss of one item costs one round trip, not the
//! vehicle's own re-request period. INVALID_SEQUENCE answers (ArduPilot's reply to an item
//! ahead of its expected seq) are hints, not failures. The retry limit counts protocol
//! timeouts in a row without `acked` moving.
//!
//! Success needs a MISSION_ACK ACCEPTED after every item went out. If, after every item
//! went out, the vehicle answers ERROR (ArduPilot's reply to a repeated last item once it
//! has ACKed), the upload waits one resend interval for a late ACCEPTED
//! ([`State::ErrorAfterLastItem`]); if none comes, or no answer at all comes after every
//! item went out, the result is [`Uploaded::Unknown`].

// MISSION_REQUEST (ArduPilot's requests) is deprecated in the dialect but still what
// autopilots send.
#![allow(deprecated)]

use std::fmt;
use std::time::Instant;

use mavlink::dialects::common::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA, MISSION_COUNT_DATA,
};
use mavlink::MavlinkVersion;

use super::{failed, Client, Core, Operation};
use crate::mission::{is_do_command, is_global_frame, Mission, MissionItem};
use crate::wire::protocol::{Peer, ProtoError, Settings};

/// What an upload achieved once every item went out.
#[derive(Debug, Clone, PartialEq)]
pub enum Uploaded {
    /// The vehicle acknowledged the whole mission; `opaque_id` is its plan id where sent.
    Accepted { opaque_id: Option<u32> },
    /// The final answer did not come back: only a download can tell whether the vehicle
    /// holds the mission.
    Unknown(Unconfirmed),
}

/// Why every item went out but the upload is not confirmed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unconfirmed {
    /// The vehicle answered a repeated last item with MAV_MISSION_ERROR, as ArduPilot does
    /// once it has ACKed, and no ACCEPTED followed within a resend interval.
    ErrorAfterLastItem,
    /// No MISSION_ACK came within every allowed timeout.
    NoAck { waited_ms: u64 },
}

impl fmt::Display for Unconfirmed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ErrorAfterLastItem => write!(
                f,
                "the vehicle answered a repeated last item with MAV_MISSION_ERROR, as \
                 ArduPilot does once it has ACKed the mission, and that ACK never came"
            ),
            Self::NoAck { waited_ms } => write!(
                f,
                "every item went out but no MISSION_ACK came back in {waited_ms} ms; the \
                 vehicle may or may not hold the mission"
            ),
        }
    }
}

/// Where the item stream stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stream {
    /// The vehicle's expected seq as far as its requests tell: items below are accepted.
    acked: u16,
    /// The next item to stream.
    next: u16,
}

/// The upload's states.
#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    /// MISSION_COUNT went out `sends` times, last at `sent_at` (`None` before the
    /// first); no request yet.
    SendCount {
        sends: u32,
        sent_at: Option<Instant>,
    },
    /// The vehicle has the count and requests items.
    SendItems(Stream),
    /// After every item went out the vehicle answered ERROR: a late ACCEPTED has one
    /// resend interval; requests are still answered. `None` for an empty mission (the
    /// count was all there was to send).
    ErrorAfterLastItem(Option<Stream>),
}

/// An upload of one mission.
#[derive(Debug, Clone)]
pub struct Upload {
    items: Vec<MissionItem>,
    mission_type: MavMissionType,
    /// When each item last went out, and how often it did.
    sent_at: Vec<Option<Instant>>,
    sends: Vec<u32>,
    state: State,
}

/// Checks that `mission` can be sent over a link framed in `version`: MAVLink 1 carries
/// no mission type, so only plain missions; global-frame places need a valid latitude
/// and longitude (degE7).
///
/// Fails with [`ProtoError::DoesNotFit`] naming the first reason.
pub fn check_fits(mission: &Mission, version: MavlinkVersion) -> Result<(), ProtoError> {
    if version == MavlinkVersion::V1
        && mission.mission_type() != MavMissionType::MAV_MISSION_TYPE_MISSION
    {
        return Err(ProtoError::DoesNotFit(format!(
            "MAVLink 1 carries no mission type, so a {:?} cannot be uploaded over it",
            mission.mission_type()
        )));
    }
    if mission.mission_type() == MavMissionType::MAV_MISSION_TYPE_ALL {
        return Err(ProtoError::DoesNotFit(
            "mission type ALL only clears; items need a concrete type".into(),
        ));
    }
    for item in mission.items() {
        if is_do_command(item.command) || !is_global_frame(item.frame) {
            continue;
        }
        if !(-900_000_000..=900_000_000).contains(&item.x) {
            return Err(ProtoError::DoesNotFit(format!(
                "item {}: latitude x = {} degE7 is outside -90..90 degrees",
                item.seq, item.x
            )));
        }
        if !(-1_800_000_000..=1_800_000_000).contains(&item.y) {
            return Err(ProtoError::DoesNotFit(format!(
                "item {}: longitude y = {} degE7 is outside -180..180 degrees",
                item.seq, item.y
            )));
        }
    }
    Ok(())
}

impl Upload {
    /// An upload of `mission` over a `version` link, checked before the first byte.
    ///
    /// Fails when the mission does not fit the link ([`check_fits`]).
    pub fn new(mission: &Mission, version: MavlinkVersion) -> Result<Self, ProtoError> {
        check_fits(mission, version)?;
        let n = mission.len();
        Ok(Self {
            items: mission.items().to_vec(),
            mission_type: mission.mission_type(),
            sent_at: vec![None; n],
            sends: vec![0; n],
            state: State::SendCount {
                sends: 0,
                sent_at: None,
            },
        })
    }

    fn total(&self) -> u16 {
        // Mission::new caps missions at 65535 items.
        u16::try_from(self.items.len()).unwrap_or(u16::MAX)
    }

    /// Every item went out at least once after the vehicle had the count (an empty
    /// mission: the count went out).
    fn all_out(&self) -> bool {
        match self.state {
            State::SendCount { .. } => self.items.is_empty(),
            State::SendItems(_) | State::ErrorAfterLastItem(_) => self.sends.iter().all(|n| *n > 0),
        }
    }

    fn send_count(&mut self, core: &mut Core, now: Instant) {
        let sends = match self.state {
            State::SendCount { sends, .. } => sends + 1,
            _ => return,
        };
        self.state = State::SendCount {
            sends,
            sent_at: Some(now),
        };
        core.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: self.total(),
            target_system: core.target.system,
            target_component: core.target.component,
            mission_type: self.mission_type,
            opaque_id: 0,
        }));
        if sends > 1 {
            core.resent("MISSION_COUNT");
        }
    }

    fn send_item(&mut self, core: &mut Core, seq: u16, now: Instant) {
        let i = usize::from(seq);
        let Some(item) = self.items.get(i) else {
            return;
        };
        let msg = MavMessage::MISSION_ITEM_INT(
            item.to_mavlink(core.target.system, core.target.component),
        );
        self.sends[i] += 1;
        self.sent_at[i] = Some(now);
        core.send(msg);
        if self.sends[i] > 1 {
            core.resent("MISSION_ITEM_INT");
        }
    }

    /// Streams items from `next` up to the window past the vehicle's expected seq.
    fn fill(&mut self, core: &mut Core, stream: &mut Stream, now: Instant) {
        let window = u32::from(core.settings.window_items);
        let limit = (u32::from(stream.acked) + window).min(u32::from(self.total()));
        while u32::from(stream.next) < limit {
            let seq = stream.next;
            stream.next += 1;
            self.send_item(core, seq, now);
        }
    }

    /// Puts `stream` back into the state it came from.
    fn set_stream(&mut self, stream: Stream) {
        self.state = match self.state {
            State::ErrorAfterLastItem(_) => State::ErrorAfterLastItem(Some(stream)),
            _ => State::SendItems(stream),
        };
    }

    fn on_request(&mut self, core: &mut Core, seq: u16, now: Instant) {
        let total = self.total();
        if seq >= total {
            tracing::debug!(seq, total, "request beyond the mission, ignored");
            return;
        }
        let (mut stream, moved) = match self.state {
            State::SendCount { sent_at, .. } => {
                if let Some(t) = sent_at {
                    core.pace.observe(t, now);
                }
                (
                    Stream {
                        acked: seq,
                        next: 0,
                    },
                    true,
                )
            }
            State::SendItems(s) | State::ErrorAfterLastItem(Some(s)) if seq > s.acked => {
                if let Some(t) = self.sent_at[usize::from(seq - 1)] {
                    core.pace.observe(t, now);
                }
                (Stream { acked: seq, ..s }, true)
            }
            State::SendItems(s) | State::ErrorAfterLastItem(Some(s)) => (s, false),
            // An empty mission has no seq below `total` to request.
            State::ErrorAfterLastItem(None) => return,
        };
        if moved {
            stream.next = stream.next.max(stream.acked);
            core.progress(now);
            core.progress_event(stream.acked, total);
        }
        let i = usize::from(seq);
        let sent_at = self.sent_at[i];
        let settings = core.settings;
        let answer = if seq < stream.acked {
            // A late copy of an old request if its item went out not long ago; otherwise
            // the vehicle went back (e.g. a duplicated MISSION_COUNT made ArduPilot
            // restart at 0).
            let went_back = !core.pace.recently(sent_at, now, &settings);
            if went_back {
                tracing::debug!(seq, acked = stream.acked, "vehicle went back");
                stream.acked = seq;
            }
            went_back
        } else if moved {
            // The vehicle's first request for `seq`: it has just taken `seq - 1`. If
            // `seq` went out after the last copy of `seq - 1`, it is on its way.
            let before = i.checked_sub(1).and_then(|b| self.sent_at[b]);
            match (sent_at, before) {
                (Some(at), Some(before)) => at < before,
                (Some(_), None) => false,
                (None, _) => true,
            }
        } else {
            // A repeated request: the vehicle's own timer says it still lacks `seq`, and
            // everything streamed after it was wasted. Answer, unless this is a network
            // copy of a request just answered.
            !core.pace.just_sent(sent_at, now, &settings)
        };
        if answer {
            stream.next = seq + 1;
            self.send_item(core, seq, now);
        }
        self.fill(core, &mut stream, now);
        self.set_stream(stream);
    }

    fn on_ack(
        &mut self,
        core: &mut Core,
        ack: &MISSION_ACK_DATA,
        now: Instant,
    ) -> Option<Result<Uploaded, ProtoError>> {
        let stream = match self.state {
            State::SendCount { .. } => None,
            State::SendItems(s) => Some(s),
            State::ErrorAfterLastItem(s) => s,
        };
        let at = stream.map(|s| s.acked);
        let complete = self.all_out();
        match ack.mavtype {
            MavMissionResult::MAV_MISSION_ACCEPTED if complete => {
                core.progress(now);
                let total = self.total();
                core.progress_event(total, total);
                Some(Ok(Uploaded::Accepted {
                    opaque_id: (ack.opaque_id != 0).then_some(ack.opaque_id),
                }))
            }
            MavMissionResult::MAV_MISSION_ACCEPTED => {
                tracing::debug!("ACCEPTED before every item went out: stale, ignored");
                None
            }
            MavMissionResult::MAV_MISSION_INVALID_SEQUENCE => {
                tracing::trace!(?at, "INVALID_SEQUENCE: an item arrived out of turn");
                None
            }
            MavMissionResult::MAV_MISSION_ERROR if complete => {
                // ArduPilot's answer to a repeated last item (ours, or a copy the network
                // made) once it has ACKed: give a late ACK one resend interval to arrive
                // before calling the outcome unknown.
                self.state = State::ErrorAfterLastItem(stream);
                core.progress(now);
                None
            }
            result => failed(result, at),
        }
    }
}

impl Operation for Upload {
    type Output = Uploaded;

    fn start(&mut self, core: &mut Core, now: Instant) {
        self.send_count(core, now);
    }

    fn on_message(
        &mut self,
        core: &mut Core,
        msg: &MavMessage,
        now: Instant,
    ) -> Option<Result<Uploaded, ProtoError>> {
        match msg {
            MavMessage::MISSION_REQUEST_INT(r) if r.mission_type == self.mission_type => {
                self.on_request(core, r.seq, now);
                None
            }
            MavMessage::MISSION_REQUEST(r) if r.mission_type == self.mission_type => {
                self.on_request(core, r.seq, now);
                None
            }
            MavMessage::MISSION_ACK(ack) if ack.mission_type == self.mission_type => {
                self.on_ack(core, ack, now)
            }
            _ => None,
        }
    }

    fn on_resend(&mut self, core: &mut Core, now: Instant) -> Option<Result<Uploaded, ProtoError>> {
        match self.state {
            State::ErrorAfterLastItem(_) => {
                return Some(Ok(Uploaded::Unknown(Unconfirmed::ErrorAfterLastItem)))
            }
            State::SendCount { .. } => self.send_count(core, now),
            State::SendItems(mut stream) => {
                tracing::debug!(acked = stream.acked, next = stream.next, rtt = ?core.pace.rtt(), "no progress: going back");
                stream.next = stream.acked;
                if core.settings.window_items == 0 {
                    self.send_item(core, stream.acked, now);
                } else {
                    self.fill(core, &mut stream, now);
                }
                self.state = State::SendItems(stream);
            }
        }
        None
    }

    fn on_give_up(
        &mut self,
        core: &mut Core,
        now: Instant,
    ) -> Option<Result<Uploaded, ProtoError>> {
        if self.all_out() {
            let waited_ms = core.waited_ms(now);
            return Some(Ok(Uploaded::Unknown(Unconfirmed::NoAck { waited_ms })));
        }
        let waiting_for = match self.state {
            State::SendCount { .. } => "a request for item 0 after MISSION_COUNT",
            _ => "a request for the next item (MISSION_REQUEST_INT)",
        };
        Some(Err(core.timeout(waiting_for, now)))
    }

    fn cancels(&self) -> Option<MavMissionType> {
        Some(self.mission_type)
    }
}

impl Client<Upload> {
    /// Starts uploading `mission` to `target`, after checking it fits a `version` link.
    ///
    /// Fails when the mission does not fit the link ([`check_fits`]); nothing is sent.
    pub fn upload(
        me: Peer,
        target: Peer,
        mission: &Mission,
        settings: Settings,
        version: MavlinkVersion,
        now: Instant,
    ) -> Result<Self, ProtoError> {
        Ok(Self::new(
            me,
            target,
            settings,
            Upload::new(mission, version)?,
            now,
        ))
    }
}
