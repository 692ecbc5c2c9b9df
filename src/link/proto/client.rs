//! The ground-station side of the mission protocol: upload, download, clear and
//! set-current as one sans-IO state machine per operation.
//!
//! Owns the retry and timeout state, the pipelining of uploads, the inference of the
//! vehicle's expected seq and the outcome. Must not: read the clock (every call takes
//! `now`), touch sockets or frames, or print (progress leaves as [`Event`]s).
//!
//! # Upload
//! `MISSION_COUNT` first, resent until the vehicle requests an item. From then on, a
//! request for seq `k` means the vehicle holds items `0..k` (autopilots accept items in
//! order), so the highest seq requested so far is the vehicle's expected seq
//! (`acked`). A lower request whose item went out less than a resend interval ago is a late
//! copy and changes nothing; any other lower request means the vehicle went back (e.g. a
//! duplicated MISSION_COUNT restarts ArduPilot at 0), so `acked` follows it down. Items are streamed unasked up to `window_items` past `acked`, each at the seq the
//! vehicle will expect once the ones before it arrive, and every request is answered
//! unless the item went out less than a resend interval ago (it is still in flight). When
//! `acked` stops moving for a resend interval (a few measured round trips), the stream goes
//! back to `acked`: the loss of one item costs one round trip, not the vehicle's own
//! re-request period. INVALID_SEQUENCE answers (ArduPilot's reply to an item ahead of its
//! expected seq) are hints, not failures. The retry limit counts protocol timeouts in a
//! row without `acked` moving. Success needs a MISSION_ACK ACCEPTED after every item went
//! out; if, after every item went out, the vehicle answers ERROR (ArduPilot's reply to a
//! repeated last item once it has ACKed) and no ACCEPTED follows within a resend
//! interval, or no answer comes after every item went out, the outcome is
//! [`Outcome::Unknown`].

// MISSION_REQUEST (ArduPilot's requests) and MISSION_SET_CURRENT (the set-current
// fallback) are deprecated in the dialect but still what autopilots send and understand.
#![allow(deprecated)]

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    MavCmd, MavMessage, MavMissionResult, MavMissionType, MavResult, COMMAND_LONG_DATA,
    MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA, MISSION_COUNT_DATA, MISSION_REQUEST_INT_DATA,
    MISSION_REQUEST_LIST_DATA, MISSION_SET_CURRENT_DATA,
};
use mavlink::MavlinkVersion;

use super::{Done, Event, Outcome, Peer, ProtoError, Settings};
use crate::mission::{is_do_command, Mission, MissionItem};

/// The resend interval before any round trip has been measured.
const INITIAL_RESEND: Duration = Duration::from_millis(250);
/// Resends without progress double the interval at most this often: losses on a radio
/// link are random rather than congestion, and waiting longer only loses time.
const MAX_DOUBLINGS: u32 = 2;

/// Round-trip samples kept for the estimate.
const SAMPLES: usize = 8;

/// Resend pacing: the measured round trip, the back-off, and the time of last progress.
///
/// The round trip is estimated low on purpose: the second smallest of the last
/// [`SAMPLES`] samples. Many samples are inflated by things that are not the path (a
/// vehicle's own re-request timer answering for a lost request, a reordered packet), and an
/// inflated estimate would make us wait for the vehicle's pace, which is what pipelining is
/// there to avoid.
#[derive(Debug, Clone)]
struct Pace {
    last_progress: Instant,
    next_resend: Instant,
    backoff: u32,
    samples: VecDeque<Duration>,
}

impl Pace {
    fn new(now: Instant, settings: &Settings) -> Self {
        let mut pace = Self {
            last_progress: now,
            next_resend: now,
            backoff: 0,
            samples: VecDeque::with_capacity(SAMPLES),
        };
        pace.next_resend = now + pace.interval(settings);
        pace
    }

    /// The round-trip estimate, once there is a sample.
    fn rtt(&self) -> Option<Duration> {
        let mut sorted: Vec<Duration> = self.samples.iter().copied().collect();
        sorted.sort();
        sorted.get(1).or(sorted.first()).copied()
    }

    /// The resend interval: four estimated round trips (at least `min_resend`), doubled
    /// (at most [`MAX_DOUBLINGS`] times) after resends without progress, never beyond the
    /// protocol timeout.
    fn interval(&self, settings: &Settings) -> Duration {
        if !settings.fast_resend {
            return settings.timeout;
        }
        let base = self.rtt().map_or(INITIAL_RESEND, |r| r * 4);
        let base = base.clamp(settings.min_resend, settings.timeout);
        base.saturating_mul(1 << self.backoff.min(MAX_DOUBLINGS))
            .min(settings.timeout)
    }

    /// Takes the time from the last send of a message to its answer as a round-trip
    /// sample. Karn's rule would drop every resent message's sample, which on a lossy link
    /// leaves only the inflated ones (answers from the vehicle's own re-request timer);
    /// an answer to an earlier copy makes a sample too short instead, which the low
    /// quantile tolerates once and `min_resend` bounds.
    fn observe(&mut self, last_sent_at: Instant, now: Instant) {
        if self.samples.len() == SAMPLES {
            self.samples.pop_front();
        }
        self.samples
            .push_back(now.saturating_duration_since(last_sent_at));
    }

    fn progress(&mut self, now: Instant, settings: &Settings) {
        self.last_progress = now;
        self.backoff = 0;
        self.next_resend = now + self.interval(settings);
    }

    fn resent(&mut self, now: Instant, settings: &Settings) {
        self.backoff = self.backoff.saturating_add(1);
        self.next_resend = now + self.interval(settings);
    }

    fn give_up_at(&self, settings: &Settings) -> Instant {
        self.last_progress + settings.give_up_after()
    }

    /// True when a message sent at `sent_at` went out less than one estimated round trip
    /// ago (at most `min_resend`): a request arriving now crossed it.
    fn just_sent(&self, sent_at: Option<Instant>, now: Instant, settings: &Settings) -> bool {
        let window = self
            .rtt()
            .map_or(settings.min_resend, |r| r.min(settings.min_resend));
        sent_at.is_some_and(|t| now.saturating_duration_since(t) < window)
    }

    /// True when a message sent at `sent_at` went out less than a resend interval ago.
    fn recently(&self, sent_at: Option<Instant>, now: Instant, settings: &Settings) -> bool {
        let fresh = Self {
            backoff: 0,
            ..self.clone()
        };
        sent_at.is_some_and(|t| now.saturating_duration_since(t) < fresh.interval(settings))
    }
}

/// Upload state: what went out, and what the vehicle is known to hold.
#[derive(Debug, Clone)]
struct Upload {
    items: Vec<MissionItem>,
    mission_type: MavMissionType,
    /// A request showed the vehicle has our MISSION_COUNT.
    counted: bool,
    count_sends: u32,
    count_sent_at: Instant,
    /// The vehicle's expected seq as far as its requests tell: items below are accepted.
    acked: u16,
    /// The next item to stream.
    next: u16,
    sent_at: Vec<Option<Instant>>,
    sends: Vec<u32>,
    /// ERROR came after the last item was resent: the ACK may be lost or just late.
    ambiguous_error: bool,
}

impl Upload {
    fn total(&self) -> u16 {
        // Mission::new caps missions at 65535 items.
        u16::try_from(self.items.len()).unwrap_or(u16::MAX)
    }

    /// Every item went out at least once after the vehicle had the count (an empty
    /// mission: the count went out).
    fn all_out(&self) -> bool {
        self.count_sends > 0
            && self.sends.iter().all(|n| *n > 0)
            && (self.counted || self.items.is_empty())
    }
}

/// Download state.
#[derive(Debug, Clone)]
struct Download {
    mission_type: MavMissionType,
    count: Option<u16>,
    opaque_id: u32,
    items: Vec<MissionItem>,
    /// When the outstanding request (list or item) went out, and how often.
    asked_at: Instant,
    asks: u32,
}

/// The operation in progress.
#[derive(Debug, Clone)]
enum Op {
    Upload(Upload),
    Download(Download),
    Clear {
        mission_type: MavMissionType,
    },
    SetCurrent {
        seq: u16,
        /// Using MISSION_SET_CURRENT because the command went unanswered or unsupported.
        fallback: bool,
        confirmation: u8,
    },
}

/// One mission operation with one vehicle, driven by messages, timeouts and `now`.
#[derive(Debug, Clone)]
pub struct Client {
    me: Peer,
    target: Peer,
    settings: Settings,
    op: Op,
    pace: Pace,
    outbox: VecDeque<MavMessage>,
    events: VecDeque<Event>,
    outcome: Option<Outcome>,
    resends: u32,
    vehicle_said: Option<String>,
}

/// Checks that `mission` can be sent over a link framed in `version`: MAVLink 1 carries
/// no mission type, so only plain missions; global-frame places need a valid latitude
/// and longitude (degE7).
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
        if is_do_command(item.command) || !crate::mission::is_global_frame(item.frame) {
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

impl Client {
    fn start(me: Peer, target: Peer, settings: Settings, op: Op, now: Instant) -> Self {
        Self {
            me,
            target,
            settings,
            op,
            pace: Pace::new(now, &settings),
            outbox: VecDeque::new(),
            events: VecDeque::new(),
            outcome: None,
            resends: 0,
            vehicle_said: None,
        }
    }

    /// Starts uploading `mission` to `target`, after checking it fits a `version` link.
    pub fn upload(
        me: Peer,
        target: Peer,
        mission: &Mission,
        settings: Settings,
        version: MavlinkVersion,
        now: Instant,
    ) -> Result<Self, ProtoError> {
        check_fits(mission, version)?;
        let n = mission.len();
        let upload = Upload {
            items: mission.items().to_vec(),
            mission_type: mission.mission_type(),
            counted: false,
            count_sends: 0,
            count_sent_at: now,
            acked: 0,
            next: 0,
            sent_at: vec![None; n],
            sends: vec![0; n],
            ambiguous_error: false,
        };
        let mut client = Self::start(me, target, settings, Op::Upload(upload), now);
        client.send_count(now);
        Ok(client)
    }

    /// Starts downloading the vehicle's `mission_type` items.
    pub fn download(
        me: Peer,
        target: Peer,
        mission_type: MavMissionType,
        settings: Settings,
        now: Instant,
    ) -> Self {
        let download = Download {
            mission_type,
            count: None,
            opaque_id: 0,
            items: Vec::new(),
            asked_at: now,
            asks: 0,
        };
        let mut client = Self::start(me, target, settings, Op::Download(download), now);
        client.ask_download(now);
        client
    }

    /// Starts clearing the vehicle's `mission_type` items.
    pub fn clear(
        me: Peer,
        target: Peer,
        mission_type: MavMissionType,
        settings: Settings,
        now: Instant,
    ) -> Self {
        let mut client = Self::start(me, target, settings, Op::Clear { mission_type }, now);
        client.send_clear();
        client
    }

    /// Starts making `seq` the vehicle's current item (MAV_CMD_DO_SET_MISSION_CURRENT,
    /// falling back to MISSION_SET_CURRENT).
    pub fn set_current(me: Peer, target: Peer, seq: u16, settings: Settings, now: Instant) -> Self {
        let op = Op::SetCurrent {
            seq,
            fallback: false,
            confirmation: 0,
        };
        let mut client = Self::start(me, target, settings, op, now);
        client.send_set_current();
        client
    }

    /// The next message to send, if any.
    pub fn poll_transmit(&mut self) -> Option<MavMessage> {
        self.outbox.pop_front()
    }

    /// The next event for an observer, if any.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// When [`Client::handle_timeout`] must next be called; `None` once finished.
    pub fn deadline(&self) -> Option<Instant> {
        if self.outcome.is_some() {
            return None;
        }
        Some(
            self.pace
                .next_resend
                .min(self.pace.give_up_at(&self.settings)),
        )
    }

    /// The outcome, once the operation has ended.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Messages sent more than once so far.
    pub fn resends(&self) -> u32 {
        self.resends
    }

    /// Ends the operation at the user's request; an upload or download in progress tells
    /// the vehicle MAV_MISSION_OPERATION_CANCELLED.
    pub fn cancel(&mut self) {
        if self.outcome.is_some() {
            return;
        }
        let mission_type = match &self.op {
            Op::Upload(u) => Some(u.mission_type),
            Op::Download(d) => Some(d.mission_type),
            Op::Clear { .. } | Op::SetCurrent { .. } => None,
        };
        if let Some(mission_type) = mission_type {
            self.send_ack(
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                mission_type,
            );
        }
        self.outcome = Some(Outcome::Failed(ProtoError::Cancelled));
    }

    /// Feeds one message received from `from`. Traffic from any other system or component
    /// than the target, or addressed to someone else, changes nothing.
    pub fn handle_message(&mut self, from: Peer, msg: &MavMessage, now: Instant) {
        if self.outcome.is_some() || from != self.target || !self.me.is_addressed_by(msg) {
            return;
        }
        if let MavMessage::STATUSTEXT(text) = msg {
            let said = text.text.to_str().unwrap_or("<not UTF-8>").to_string();
            self.events.push_back(Event::VehicleText(said.clone()));
            self.vehicle_said = Some(said);
            return;
        }
        match self.op {
            Op::Upload(_) => self.upload_message(msg, now),
            Op::Download(_) => self.download_message(msg, now),
            Op::Clear { mission_type } => {
                if let MavMessage::MISSION_ACK(ack) = msg {
                    if ack.mission_type == mission_type {
                        self.fail_with(ack.mavtype, None);
                        if self.outcome.is_none() {
                            self.outcome = Some(Outcome::Done(Done::Cleared));
                        }
                    }
                }
            }
            Op::SetCurrent { .. } => self.set_current_message(msg, now),
        }
    }

    /// Acts on expired deadlines: resends, or ends the operation once every allowed
    /// timeout has passed without progress. Calling it early does nothing.
    pub fn handle_timeout(&mut self, now: Instant) {
        if self.outcome.is_some() {
            return;
        }
        if now >= self.pace.give_up_at(&self.settings) {
            self.give_up(now);
            return;
        }
        if now < self.pace.next_resend {
            return;
        }
        match &mut self.op {
            Op::Upload(u) if u.ambiguous_error => {
                self.outcome = Some(Outcome::Unknown {
                    reason: "the vehicle answered a repeated last item with MAV_MISSION_ERROR, \
                             as ArduPilot does once it has ACKed the mission, and that ACK \
                             never came"
                        .into(),
                });
                return;
            }
            Op::Upload(u) if !u.counted => self.send_count(now),
            Op::Upload(u) => {
                tracing::debug!(acked = u.acked, next = u.next, rtt = ?self.pace.rtt(), "no progress: going back");
                u.next = u.acked;
                if self.settings.window_items == 0 {
                    let seq = u.acked;
                    self.send_item(seq, now);
                } else {
                    self.fill(now);
                }
            }
            Op::Download(_) => self.ask_download(now),
            Op::Clear { .. } => {
                self.count_resend("MISSION_CLEAR_ALL");
                self.send_clear();
            }
            Op::SetCurrent { confirmation, .. } => {
                *confirmation = confirmation.saturating_add(1);
                self.count_resend("set current");
                self.send_set_current();
            }
        }
        self.pace.resent(now, &self.settings);
    }

    fn give_up(&mut self, now: Instant) {
        let tries = self.settings.retries + 1;
        let waited_ms = u64::try_from(now.duration_since(self.pace.last_progress).as_millis())
            .unwrap_or(u64::MAX);
        let waiting_for = match &mut self.op {
            Op::Upload(u) if u.all_out() => {
                self.outcome = Some(Outcome::Unknown {
                    reason: format!(
                        "every item went out but no MISSION_ACK came back in {waited_ms} ms; \
                         the vehicle may or may not hold the mission"
                    ),
                });
                return;
            }
            Op::Upload(u) if !u.counted => "a request for item 0 after MISSION_COUNT",
            Op::Upload(_) => "a request for the next item (MISSION_REQUEST_INT)",
            Op::Download(d) if d.count.is_none() => "MISSION_COUNT after MISSION_REQUEST_LIST",
            Op::Download(_) => "MISSION_ITEM_INT after MISSION_REQUEST_INT",
            Op::Clear { .. } => "MISSION_ACK after MISSION_CLEAR_ALL",
            Op::SetCurrent { fallback, .. } if !*fallback => {
                // The command went unanswered: try the older message before giving up.
                *fallback = true;
                self.pace.progress(now, &self.settings);
                self.send_set_current();
                return;
            }
            Op::SetCurrent { .. } => "MISSION_CURRENT after MISSION_SET_CURRENT",
        };
        self.outcome = Some(Outcome::Failed(ProtoError::Timeout {
            waiting_for,
            tries,
            waited_ms,
            vehicle_said: self.vehicle_said.clone(),
        }));
    }

    fn count_resend(&mut self, what: &'static str) {
        self.resends += 1;
        self.events.push_back(Event::Resent {
            what,
            resends: self.resends,
        });
    }

    /// Ends the operation with the error `result` maps to (ACCEPTED changes nothing).
    fn fail_with(&mut self, result: MavMissionResult, at: Option<u16>) {
        if let Some(err) = ProtoError::from_result(result, at) {
            self.outcome = Some(Outcome::Failed(err));
        }
    }

    fn send_ack(&mut self, result: MavMissionResult, mission_type: MavMissionType) {
        self.outbox
            .push_back(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: self.target.system,
                target_component: self.target.component,
                mavtype: result,
                mission_type,
                opaque_id: 0,
            }));
    }

    // ---- upload ----

    fn upload_mut(&mut self) -> Option<&mut Upload> {
        match &mut self.op {
            Op::Upload(u) => Some(u),
            _ => None,
        }
    }

    fn send_count(&mut self, now: Instant) {
        let target = self.target;
        let Some(u) = self.upload_mut() else { return };
        u.count_sends += 1;
        u.count_sent_at = now;
        let msg = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: u.total(),
            target_system: target.system,
            target_component: target.component,
            mission_type: u.mission_type,
            opaque_id: 0,
        });
        let resend = u.count_sends > 1;
        self.outbox.push_back(msg);
        if resend {
            self.count_resend("MISSION_COUNT");
        }
    }

    fn send_item(&mut self, seq: u16, now: Instant) {
        let target = self.target;
        let Some(u) = self.upload_mut() else { return };
        let i = usize::from(seq);
        let Some(item) = u.items.get(i) else { return };
        let msg = MavMessage::MISSION_ITEM_INT(item.to_mavlink(target.system, target.component));
        u.sends[i] += 1;
        u.sent_at[i] = Some(now);
        let resend = u.sends[i] > 1;
        self.outbox.push_back(msg);
        if resend {
            self.count_resend("MISSION_ITEM_INT");
        }
    }

    /// Streams items from `next` up to the window past the vehicle's expected seq.
    fn fill(&mut self, now: Instant) {
        let window = u32::from(self.settings.window_items);
        loop {
            let Some(u) = self.upload_mut() else { return };
            let limit = (u32::from(u.acked) + window).min(u32::from(u.total()));
            if !u.counted || u32::from(u.next) >= limit {
                return;
            }
            let seq = u.next;
            u.next += 1;
            self.send_item(seq, now);
        }
    }

    fn upload_message(&mut self, msg: &MavMessage, now: Instant) {
        let Op::Upload(u) = &self.op else { return };
        let mission_type = u.mission_type;
        match msg {
            MavMessage::MISSION_REQUEST_INT(r) if r.mission_type == mission_type => {
                self.on_request(r.seq, now)
            }
            MavMessage::MISSION_REQUEST(r) if r.mission_type == mission_type => {
                self.on_request(r.seq, now)
            }
            MavMessage::MISSION_ACK(ack) if ack.mission_type == mission_type => {
                self.on_upload_ack(ack, now)
            }
            _ => {}
        }
    }

    fn on_request(&mut self, seq: u16, now: Instant) {
        let settings = self.settings;
        let Op::Upload(u) = &mut self.op else { return };
        if seq >= u.total() {
            tracing::debug!(
                seq,
                total = u.total(),
                "request beyond the mission, ignored"
            );
            return;
        }
        let mut moved = false;
        if !u.counted {
            u.counted = true;
            self.pace.observe(u.count_sent_at, now);
            u.acked = seq;
            moved = true;
        } else if seq > u.acked {
            let before = usize::from(seq - 1);
            if let Some(t) = u.sent_at[before] {
                self.pace.observe(t, now);
            }
            u.acked = seq;
            moved = true;
        }
        if moved {
            u.next = u.next.max(u.acked);
            let total = u.total();
            let done = u.acked;
            self.pace.progress(now, &settings);
            self.events.push_back(Event::Progress { done, total });
        }
        let Op::Upload(u) = &mut self.op else { return };
        let i = usize::from(seq);
        let sent_at = u.sent_at[i];
        let answer = if seq < u.acked {
            // A late copy of an old request if its item went out not long ago; otherwise
            // the vehicle went back (e.g. a duplicated MISSION_COUNT made ArduPilot
            // restart at 0).
            let went_back = !self.pace.recently(sent_at, now, &settings);
            if went_back {
                tracing::debug!(seq, acked = u.acked, "vehicle went back");
                u.acked = seq;
            }
            went_back
        } else if moved {
            // The vehicle's first request for `seq`: it has just taken `seq - 1`. If
            // `seq` went out after the last copy of `seq - 1`, it is on its way.
            let before = i.checked_sub(1).and_then(|b| u.sent_at[b]);
            match (sent_at, before) {
                (Some(at), Some(before)) => at < before,
                (Some(_), None) => false,
                (None, _) => true,
            }
        } else {
            // A repeated request: the vehicle's own timer says it still lacks `seq`, and
            // everything streamed after it was wasted. Answer, unless this is a network
            // copy of a request just answered.
            !self.pace.just_sent(sent_at, now, &settings)
        };
        if answer {
            u.next = seq + 1;
            self.send_item(seq, now);
        }
        self.fill(now);
    }

    fn on_upload_ack(&mut self, ack: &MISSION_ACK_DATA, now: Instant) {
        let Op::Upload(u) = &self.op else { return };
        let at = u.counted.then_some(u.acked);
        let complete = u.all_out();
        match ack.mavtype {
            MavMissionResult::MAV_MISSION_ACCEPTED if complete => {
                self.pace.progress(now, &self.settings);
                let total = u.total();
                self.events
                    .push_back(Event::Progress { done: total, total });
                self.outcome = Some(Outcome::Done(Done::Uploaded {
                    opaque_id: (ack.opaque_id != 0).then_some(ack.opaque_id),
                }));
            }
            MavMissionResult::MAV_MISSION_ACCEPTED => {
                tracing::debug!("ACCEPTED before every item went out: stale, ignored");
            }
            MavMissionResult::MAV_MISSION_INVALID_SEQUENCE => {
                tracing::trace!(?at, "INVALID_SEQUENCE: an item arrived out of turn");
            }
            MavMissionResult::MAV_MISSION_ERROR if complete => {
                // ArduPilot's answer to a repeated last item (ours, or a copy the network
                // made) once it has ACKed: give a late ACK one resend interval to arrive
                // before calling the outcome unknown.
                if let Op::Upload(u) = &mut self.op {
                    u.ambiguous_error = true;
                }
                self.pace.progress(now, &self.settings);
            }
            result => self.fail_with(result, at),
        }
    }

    // ---- download ----

    fn ask_download(&mut self, now: Instant) {
        let target = self.target;
        let Op::Download(d) = &mut self.op else {
            return;
        };
        d.asks += 1;
        d.asked_at = now;
        let resend = d.asks > 1;
        let (msg, what) = match d.count {
            None => (
                MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                    target_system: target.system,
                    target_component: target.component,
                    mission_type: d.mission_type,
                }),
                "MISSION_REQUEST_LIST",
            ),
            Some(_) => (
                MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    // At most 65535 items: the count is a u16 and we stop at it.
                    seq: u16::try_from(d.items.len()).unwrap_or(u16::MAX),
                    target_system: target.system,
                    target_component: target.component,
                    mission_type: d.mission_type,
                }),
                "MISSION_REQUEST_INT",
            ),
        };
        self.outbox.push_back(msg);
        if resend {
            self.count_resend(what);
        }
    }

    fn download_message(&mut self, msg: &MavMessage, now: Instant) {
        let settings = self.settings;
        let Op::Download(d) = &mut self.op else {
            return;
        };
        let asked_at = d.asked_at;
        match msg {
            MavMessage::MISSION_COUNT(c)
                if c.mission_type == d.mission_type && d.count.is_none() =>
            {
                d.count = Some(c.count);
                d.opaque_id = c.opaque_id;
            }
            MavMessage::MISSION_ITEM_INT(item)
                if item.mission_type == d.mission_type
                    && d.count.is_some()
                    && usize::from(item.seq) == d.items.len() =>
            {
                d.items.push(MissionItem::from_mavlink(item));
            }
            MavMessage::MISSION_ACK(ack) if ack.mission_type == d.mission_type => {
                // ERROR and INVALID_SEQUENCE are what ArduPilot answers late copies of an
                // upload's items with, so they cannot end a download; the timeout will
                // name them if nothing else comes.
                if matches!(
                    ack.mavtype,
                    MavMissionResult::MAV_MISSION_ERROR
                        | MavMissionResult::MAV_MISSION_INVALID_SEQUENCE
                ) {
                    self.vehicle_said = Some(format!("MISSION_ACK {:?}", ack.mavtype));
                    return;
                }
                let at = d
                    .count
                    .map(|_| u16::try_from(d.items.len()).unwrap_or(u16::MAX));
                self.fail_with(ack.mavtype, at);
                return;
            }
            _ => return,
        }
        self.pace.observe(asked_at, now);
        self.pace.progress(now, &settings);
        let Op::Download(d) = &mut self.op else {
            return;
        };
        let total = d.count.unwrap_or(0);
        let done = u16::try_from(d.items.len()).unwrap_or(u16::MAX);
        d.asks = 0;
        self.events.push_back(Event::Progress { done, total });
        if done >= total {
            let Op::Download(d) = &mut self.op else {
                return;
            };
            let items = std::mem::take(&mut d.items);
            let opaque_id = (d.opaque_id != 0).then_some(d.opaque_id);
            let mission_type = d.mission_type;
            self.send_ack(MavMissionResult::MAV_MISSION_ACCEPTED, mission_type);
            self.outcome = Some(Outcome::Done(Done::Downloaded { items, opaque_id }));
        } else {
            self.ask_download(now);
        }
    }

    // ---- clear and set-current ----

    fn send_clear(&mut self) {
        let Op::Clear { mission_type } = self.op else {
            return;
        };
        self.outbox
            .push_back(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
                target_system: self.target.system,
                target_component: self.target.component,
                mission_type,
            }));
    }

    fn send_set_current(&mut self) {
        let Op::SetCurrent {
            seq,
            fallback,
            confirmation,
        } = self.op
        else {
            return;
        };
        let msg = if fallback {
            MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
                seq,
                target_system: self.target.system,
                target_component: self.target.component,
            })
        } else {
            MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                param1: f32::from(seq),
                command: MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
                target_system: self.target.system,
                target_component: self.target.component,
                confirmation,
                ..COMMAND_LONG_DATA::DEFAULT
            })
        };
        self.outbox.push_back(msg);
    }

    fn set_current_message(&mut self, msg: &MavMessage, now: Instant) {
        let Op::SetCurrent { seq, fallback, .. } = &mut self.op else {
            return;
        };
        let seq = *seq;
        match msg {
            MavMessage::COMMAND_ACK(ack)
                if !*fallback && ack.command == MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT =>
            {
                match ack.result {
                    MavResult::MAV_RESULT_ACCEPTED => {
                        self.outcome = Some(Outcome::Done(Done::CurrentSet { seq }));
                    }
                    MavResult::MAV_RESULT_IN_PROGRESS => self.pace.progress(now, &self.settings),
                    MavResult::MAV_RESULT_UNSUPPORTED => {
                        *fallback = true;
                        self.pace.progress(now, &self.settings);
                        self.send_set_current();
                    }
                    result => {
                        self.outcome = Some(Outcome::Failed(ProtoError::CommandRejected {
                            command: ack.command,
                            result,
                        }));
                    }
                }
            }
            MavMessage::MISSION_CURRENT(current) if *fallback && current.seq == seq => {
                self.outcome = Some(Outcome::Done(Done::CurrentSet { seq }));
            }
            _ => {}
        }
    }
}
