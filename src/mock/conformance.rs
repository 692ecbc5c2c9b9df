//! Conformance of the server with what ArduCopter 4.7 and PX4 SITL did, one test per
//! behaviour, driven by a raw ground station on the fake clock ([`Probe`]): the
//! autopilots' timers (re-request, give-up) are checked to the millisecond.
#![allow(deprecated)] // MISSION_REQUEST is what ArduPilot and MAVLink 1 autopilots send

use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MavType,
    MISSION_ACK_DATA, MISSION_COUNT_DATA, MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
};

use crate::mission::{Autopilot, Home, MissionItem, FRAME_RELATIVE_ALT_INT};
use crate::mock::server::{plan_id, Config, Server};
use crate::wire::protocol::Peer;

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
        self.server
            .handle_message(Peer::GROUND_STATION, &msg, self.now);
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
                if out.to.is_none_or(|p| p == Peer::GROUND_STATION) && pred(&out.msg) {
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

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

/// Longer than any answer or timer of the autopilots: a bound, not a timing.
const BOUND: Duration = Duration::from_secs(15);

fn is_request(m: &MavMessage) -> bool {
    matches!(
        m,
        MavMessage::MISSION_REQUEST(_) | MavMessage::MISSION_REQUEST_INT(_)
    )
}

fn is_ack(m: &MavMessage) -> bool {
    matches!(m, MavMessage::MISSION_ACK(_))
}

impl Probe {
    fn count(&mut self, count: u16) {
        self.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
            opaque_id: 0,
        }));
    }

    fn item(&mut self, item: &MissionItem) {
        self.send(MavMessage::MISSION_ITEM_INT(item.to_mavlink(1, 1)));
    }

    /// The request the vehicle sends next (either kind), as its seq and kind.
    fn request(&mut self) -> (u16, &'static str) {
        match self.expect(BOUND, is_request) {
            Some(MavMessage::MISSION_REQUEST(r)) => (r.seq, "MISSION_REQUEST"),
            Some(MavMessage::MISSION_REQUEST_INT(r)) => (r.seq, "MISSION_REQUEST_INT"),
            other => panic!("no request: {other:?}"),
        }
    }

    fn ack(&mut self) -> (MavMissionResult, u32) {
        match self.expect(BOUND, is_ack) {
            Some(MavMessage::MISSION_ACK(a)) => (a.mavtype, a.opaque_id),
            other => panic!("no MISSION_ACK: {other:?}"),
        }
    }

    /// Uploads `items` answering each request, and returns the final ACK.
    fn upload(&mut self, items: &[MissionItem]) -> (MavMissionResult, u32) {
        self.count(u16::try_from(items.len()).unwrap());
        loop {
            match self.expect(BOUND, |m| is_request(m) || is_ack(m)) {
                Some(MavMessage::MISSION_ACK(a)) => return (a.mavtype, a.opaque_id),
                Some(MavMessage::MISSION_REQUEST(r)) => self.item(&items[usize::from(r.seq)]),
                Some(MavMessage::MISSION_REQUEST_INT(r)) => self.item(&items[usize::from(r.seq)]),
                other => panic!("upload stalled: {other:?}"),
            }
        }
    }

    /// Sends MISSION_REQUEST_LIST; the COUNT is waited for by the caller.
    fn list(&mut self) {
        self.send(MavMessage::MISSION_REQUEST_LIST(
            MISSION_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
                mission_type: MISSION,
            },
        ));
    }

    /// Requests item `seq`; what comes back at once: an item's seq, or a MISSION_ACK's
    /// result.
    fn item_for(&mut self, seq: u16) -> Option<Result<u16, MavMissionResult>> {
        self.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        }));
        let answer = |m: &MavMessage| matches!(m, MavMessage::MISSION_ITEM_INT(_)) || is_ack(m);
        match self.expect(Duration::ZERO, answer) {
            Some(MavMessage::MISSION_ITEM_INT(i)) => Some(Ok(i.seq)),
            Some(MavMessage::MISSION_ACK(a)) => Some(Err(a.mavtype)),
            _ => None,
        }
    }

    /// Downloads the vehicle's mission: its COUNT's opaque_id and the items.
    fn download(&mut self) -> (u32, Vec<MissionItem>) {
        self.list();
        let Some(MavMessage::MISSION_COUNT(c)) =
            self.expect(BOUND, |m| matches!(m, MavMessage::MISSION_COUNT(_)))
        else {
            panic!("no MISSION_COUNT")
        };
        let mut items = Vec::new();
        for seq in 0..c.count {
            self.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: 1,
                target_component: 1,
                mission_type: MISSION,
            }));
            let Some(MavMessage::MISSION_ITEM_INT(i)) = self.expect(
                BOUND,
                |m| matches!(m, MavMessage::MISSION_ITEM_INT(i) if i.seq == seq),
            ) else {
                panic!("no item {seq}")
            };
            items.push(MissionItem::from_mavlink(&i));
        }
        (c.opaque_id, items)
    }

    /// True when no message `pred` accepts comes within `for_ms` of fake time.
    fn quiet_for(&mut self, for_ms: u64, pred: impl Fn(&MavMessage) -> bool) -> bool {
        self.expect(Duration::from_millis(for_ms), pred).is_none()
    }
}

fn item(seq: u16, command: MavCmd, frame: MavFrame) -> MissionItem {
    MissionItem {
        seq,
        frame,
        command,
        current: 0,
        autocontinue: 1,
        param1: 1.0,
        param2: 2.0,
        param3: 0.0,
        param4: 0.0,
        x: 473_977_420 + i32::from(seq),
        y: 85_455_940,
        z: 30.0,
        mission_type: MISSION,
    }
}

fn waypoints(n: u16) -> Vec<MissionItem> {
    (0..n)
        .map(|s| item(s, MavCmd::MAV_CMD_NAV_WAYPOINT, FRAME_RELATIVE_ALT_INT))
        .collect()
}

fn ardupilot() -> Probe {
    Probe::new(Config::default())
}

fn px4() -> Probe {
    Probe::new(Config {
        autopilot: Autopilot::Px4,
        ..Config::default()
    })
}

// ---- ArduCopter 4.7 ----

#[test]
fn ardupilot_requests_with_mission_request_even_when_answered_with_item_int() {
    let mut gcs = ardupilot();
    gcs.count(3);
    assert_eq!(gcs.request(), (0, "MISSION_REQUEST"));
    gcs.item(&waypoints(3)[0]);
    assert_eq!(gcs.request(), (1, "MISSION_REQUEST"));
}

#[test]
fn ardupilot_re_requests_a_missing_item_every_second() {
    let mut gcs = ardupilot();
    gcs.count(3);
    assert_eq!(gcs.request().0, 0);
    for n in 1..=3 {
        assert_eq!(gcs.request().0, 0);
        assert_eq!(gcs.elapsed(), Duration::from_secs(n));
    }
}

#[test]
fn ardupilot_gives_up_8_s_after_the_last_item_with_operation_cancelled() {
    let mut gcs = ardupilot();
    gcs.count(3);
    assert_eq!(gcs.request().0, 0);
    gcs.item(&waypoints(3)[0]);
    let sent_at = gcs.elapsed();
    assert_eq!(
        gcs.ack().0,
        MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
    );
    assert_eq!(gcs.elapsed() - sent_at, Duration::from_secs(8));
    assert!(!gcs.server.is_receiving());
}

#[test]
fn ardupilot_answers_an_item_ahead_with_invalid_sequence_and_goes_on() {
    let mut gcs = ardupilot();
    let items = waypoints(3);
    gcs.count(3);
    assert_eq!(gcs.request().0, 0);
    gcs.item(&items[1]);
    assert_eq!(gcs.ack().0, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE);
    gcs.item(&items[0]);
    assert_eq!(gcs.request().0, 1);
    gcs.item(&items[1]);
    assert_eq!(gcs.request().0, 2);
    gcs.item(&items[2]);
    assert_eq!(gcs.ack().0, MavMissionResult::MAV_MISSION_ACCEPTED);
    assert_eq!(gcs.server.mission(MISSION).len(), 3);
}

#[test]
fn ardupilot_restarts_at_seq_0_on_a_repeated_count() {
    let mut gcs = ardupilot();
    gcs.count(3);
    assert_eq!(gcs.request().0, 0);
    gcs.item(&waypoints(3)[0]);
    assert_eq!(gcs.request().0, 1);
    gcs.count(3);
    assert_eq!(gcs.request().0, 0);
}

#[test]
fn ardupilot_sends_no_opaque_id() {
    let mut gcs = ardupilot();
    assert_eq!(
        gcs.upload(&waypoints(4)),
        (MavMissionResult::MAV_MISSION_ACCEPTED, 0)
    );
    assert_eq!(gcs.download().0, 0);
}

#[test]
fn ardupilot_answers_a_repeated_last_item_after_its_ack_with_an_error() {
    let mut gcs = ardupilot();
    let items = waypoints(4);
    assert_eq!(gcs.upload(&items).0, MavMissionResult::MAV_MISSION_ACCEPTED);
    gcs.item(&items[3]);
    assert_eq!(gcs.ack().0, MavMissionResult::MAV_MISSION_ERROR);
}

#[test]
fn ardupilot_rewrites_frames_and_returns_its_home_on_download() {
    let home = Home {
        lat_e7: -353_000_000,
        lon_e7: 1_490_000_000,
        alt_amsl_m: 600.0,
    };
    let mut gcs = Probe::new(Config {
        home,
        ..Config::default()
    });
    let items = vec![
        item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, FRAME_RELATIVE_ALT_INT),
        item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, FRAME_RELATIVE_ALT_INT),
        item(2, MavCmd::MAV_CMD_DO_CHANGE_SPEED, FRAME_RELATIVE_ALT_INT),
        item(
            3,
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
            FRAME_RELATIVE_ALT_INT,
        ),
    ];
    assert_eq!(gcs.upload(&items).0, MavMissionResult::MAV_MISSION_ACCEPTED);
    let (_, got) = gcs.download();
    assert_eq!(got.len(), 4);
    assert_eq!(got[0].frame, MavFrame::MAV_FRAME_GLOBAL, "home in frame 0");
    assert_eq!(
        (got[0].x, got[0].y, got[0].z),
        (home.lat_e7, home.lon_e7, 600.0)
    );
    assert_eq!(
        got[1].frame,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        "6 -> 3"
    );
    assert_eq!(got[2].frame, MavFrame::MAV_FRAME_GLOBAL, "DO_* -> 0");
    assert_eq!(got[3].frame, MavFrame::MAV_FRAME_GLOBAL, "RTL -> 0");
}

#[test]
fn ardupilot_heartbeats_like_a_copter_and_streams_mission_current_every_second() {
    let mut gcs = ardupilot();
    let Some(MavMessage::HEARTBEAT(hb)) =
        gcs.expect(BOUND, |m| matches!(m, MavMessage::HEARTBEAT(_)))
    else {
        panic!("no HEARTBEAT")
    };
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
    assert_eq!(hb.mavtype, MavType::MAV_TYPE_QUADROTOR);
    for n in 1..=2 {
        gcs.expect(BOUND, |m| matches!(m, MavMessage::MISSION_CURRENT(_)))
            .expect("MISSION_CURRENT");
        assert_eq!(gcs.elapsed(), Duration::from_secs(n - 1));
    }
}

#[test]
fn ardupilot_overwrites_in_place_so_a_failed_upload_leaves_a_mix() {
    let mut gcs = ardupilot();
    let old = waypoints(4);
    assert_eq!(gcs.upload(&old).0, MavMissionResult::MAV_MISSION_ACCEPTED);
    let mut new = waypoints(4);
    for i in &mut new {
        i.z = 99.0;
    }
    gcs.count(4);
    for seq in 0..2 {
        assert_eq!(gcs.request().0, seq);
        gcs.item(&new[usize::from(seq)]);
    }
    assert_eq!(gcs.request().0, 2);
    gcs.send(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: 1,
        target_component: 1,
        mavtype: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
        mission_type: MISSION,
        opaque_id: 0,
    }));
    let (_, held) = gcs.download();
    assert_eq!(held[1].z, 99.0, "item 1 of the new mission went in");
    assert_eq!(held[2].z, 30.0, "item 2 is still the old one");
    assert_eq!(held.len(), 4);
}

#[test]
fn capacity_answers_no_space() {
    let mut gcs = Probe::new(Config {
        capacity: Some(5),
        ..Config::default()
    });
    gcs.count(6);
    assert_eq!(gcs.ack().0, MavMissionResult::MAV_MISSION_NO_SPACE);
}

// ---- PX4 ----

#[test]
fn px4_requests_with_mission_request_int_at_once_and_re_requests_after_270_ms() {
    let mut gcs = px4();
    gcs.count(3);
    assert_eq!(gcs.request(), (0, "MISSION_REQUEST_INT"));
    assert_eq!(gcs.elapsed(), Duration::ZERO);
    assert_eq!(gcs.request(), (0, "MISSION_REQUEST_INT"));
    assert_eq!(gcs.elapsed(), Duration::from_millis(270));
}

#[test]
fn px4_aborts_5_s_after_the_last_item_with_statustext_and_no_ack() {
    let mut gcs = px4();
    gcs.count(3);
    assert_eq!(gcs.request().0, 0);
    gcs.item(&waypoints(3)[0]);
    let sent_at = gcs.elapsed();
    gcs.expect(BOUND, |m| matches!(m, MavMessage::STATUSTEXT(_)))
        .expect("STATUSTEXT");
    assert_eq!(gcs.elapsed() - sent_at, Duration::from_secs(5));
    assert!(gcs.quiet_for(10_000, is_ack));
    assert!(gcs.server.mission(MISSION).is_empty(), "nothing committed");
}

#[test]
fn px4_ignores_items_ahead_and_duplicates() {
    let mut gcs = px4();
    let items = waypoints(3);
    gcs.count(3);
    assert_eq!(gcs.request().0, 0);
    gcs.item(&items[2]);
    assert!(gcs.quiet_for(150, is_ack));
    gcs.item(&items[0]);
    gcs.item(&items[0]);
    assert!(gcs.quiet_for(150, is_ack));
    gcs.item(&items[1]);
    gcs.item(&items[2]);
    assert_eq!(gcs.ack().0, MavMissionResult::MAV_MISSION_ACCEPTED);
}

#[test]
fn px4_plan_id_is_in_the_ack_the_re_ack_the_download_and_mission_current() {
    let mut gcs = px4();
    let items = waypoints(5);
    let (result, id) = gcs.upload(&items);
    assert_eq!(result, MavMissionResult::MAV_MISSION_ACCEPTED);
    assert_ne!(id, 0);
    assert_eq!(id, plan_id(&items));
    gcs.item(&items[4]);
    assert_eq!(gcs.ack(), (MavMissionResult::MAV_MISSION_ACCEPTED, id));
    let (download_id, got) = gcs.download();
    assert_eq!(download_id, id);
    assert_eq!(got.len(), 5, "no home row on PX4");
    let current = gcs.expect(BOUND, |m| matches!(m, MavMessage::MISSION_CURRENT(_)));
    assert!(matches!(current, Some(MavMessage::MISSION_CURRENT(c)) if c.mission_id == id));
    assert_eq!(gcs.server.mission(MISSION).len(), 5);
}

#[test]
fn px4_rejects_do_items_in_a_global_frame_and_keeps_the_old_mission() {
    let mut gcs = px4();
    let old = waypoints(3);
    assert_eq!(gcs.upload(&old).0, MavMissionResult::MAV_MISSION_ACCEPTED);
    let mut new = waypoints(4);
    new[2] = item(2, MavCmd::MAV_CMD_DO_CHANGE_SPEED, FRAME_RELATIVE_ALT_INT);
    assert_eq!(
        gcs.upload(&new).0,
        MavMissionResult::MAV_MISSION_UNSUPPORTED
    );
    assert_eq!(gcs.server.mission(MISSION), old);
}

/// `gcs` after uploading four waypoints and asking for the list.
fn listing(mut gcs: Probe) -> Probe {
    let (result, _) = gcs.upload(&waypoints(4));
    assert_eq!(result, MavMissionResult::MAV_MISSION_ACCEPTED);
    gcs.list();
    gcs
}

/// From PX4's source rather than SITL (`mavlink_mission.cpp`, `handle_mission_request_both`,
/// as `server/download.rs` cites it): a download answers the expected seq and a repeat of
/// the one before; any other seq ends it with ERROR, and requests then go unanswered.
#[test]
fn px4_download_answers_in_turn_and_ends_on_a_request_out_of_turn() {
    let mut gcs = listing(px4());
    for seq in [0, 0, 1, 1, 2] {
        assert_eq!(gcs.item_for(seq), Some(Ok(seq)));
    }
    let error = Some(Err(MavMissionResult::MAV_MISSION_ERROR));
    assert_eq!(gcs.item_for(0), error, "two back is out of turn");
    assert_eq!(gcs.item_for(3), None, "the transfer is over");
    gcs.list();
    assert_eq!(gcs.item_for(1), error, "a new transfer starts at 0");
    gcs.list();
    assert_eq!(gcs.item_for(0), Some(Ok(0)));
}

#[test]
fn ardupilot_answers_each_download_request_on_its_own() {
    let mut gcs = listing(ardupilot());
    for seq in [3, 1, 1, 0, 2] {
        assert_eq!(gcs.item_for(seq), Some(Ok(seq)));
    }
}

// ---- MAVLink 1 ----

#[test]
fn a_mavlink1_autopilot_requests_with_mission_request() {
    for autopilot in [Autopilot::ArduPilot, Autopilot::Px4] {
        let mut gcs = Probe::new(Config {
            autopilot,
            request_with_v1_message: true,
            ..Config::default()
        });
        gcs.count(2);
        assert_eq!(gcs.request(), (0, "MISSION_REQUEST"), "{autopilot:?}");
    }
}
