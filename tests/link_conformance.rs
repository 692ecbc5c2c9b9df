//! Conformance of the mock with what ArduCopter 4.7 and PX4 SITL did (issue 4), one test
//! per behaviour, driven by a raw ground station over real loopback UDP.
#![allow(deprecated)] // MISSION_REQUEST is what ArduPilot and MAVLink 1 autopilots send

mod link_common;

use std::time::Duration;

use link_common::{start_mock, MISSION};
use mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavFrame, MavMessage, MavMissionResult, MavType, MISSION_COUNT_DATA,
    MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
};
use mavlink::MavlinkVersion;
use mavplan::link::address::Address;
use mavplan::link::mock::{Faults, MockHandle};
use mavplan::link::proto::server::{Behaviour, Config};
use mavplan::link::proto::Peer;
use mavplan::link::transport::Link;
use mavplan::mission::Home;
use mavplan::mission::{MissionItem, FRAME_RELATIVE_ALT_INT};

const VEHICLE: Peer = Peer {
    system: 1,
    component: 1,
};

/// A raw ground station: sends what a test says, and waits for what it expects.
struct Gcs {
    link: Link,
}

impl Gcs {
    async fn new(mock: &MockHandle, version: MavlinkVersion) -> Self {
        let url: Address = format!("udpout:{}", mock.local_addr()).parse().unwrap();
        let mut link = Link::open(&url, Peer::GROUND_STATION).await.unwrap();
        link.set_version(version);
        // Say hello so a udpin autopilot learns our address.
        link.send(None, &mavplan::link::transport::gcs_heartbeat())
            .await
            .unwrap();
        Self { link }
    }

    async fn send(&mut self, msg: MavMessage) {
        self.link.send(Some(VEHICLE), &msg).await.unwrap();
    }

    /// The next message from the vehicle that `pred` accepts, within `seconds`.
    async fn expect(&mut self, seconds: u64, pred: impl Fn(&MavMessage) -> bool) -> MavMessage {
        let wait = async {
            loop {
                let frame = self.link.recv().await.unwrap();
                if frame.from == VEHICLE && pred(&frame.msg) {
                    return frame.msg;
                }
            }
        };
        tokio::time::timeout(Duration::from_secs(seconds), wait)
            .await
            .expect("the expected message came within its bound")
    }

    /// True when nothing `pred` accepts arrives for `millis`.
    async fn quiet_for(&mut self, millis: u64, pred: impl Fn(&MavMessage) -> bool) -> bool {
        let wait = async {
            loop {
                let frame = self.link.recv().await.unwrap();
                if frame.from == VEHICLE && pred(&frame.msg) {
                    return frame.msg;
                }
            }
        };
        tokio::time::timeout(Duration::from_millis(millis), wait)
            .await
            .is_err()
    }

    async fn count(&mut self, count: u16) {
        self.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
            opaque_id: 0,
        }))
        .await;
    }

    async fn item(&mut self, item: &MissionItem) {
        self.send(MavMessage::MISSION_ITEM_INT(item.to_mavlink(1, 1)))
            .await;
    }

    /// The request the vehicle sends next (either kind), as its seq and kind.
    async fn request(&mut self) -> (u16, &'static str) {
        match self.expect(5, is_request).await {
            MavMessage::MISSION_REQUEST(r) => (r.seq, "MISSION_REQUEST"),
            MavMessage::MISSION_REQUEST_INT(r) => (r.seq, "MISSION_REQUEST_INT"),
            _ => unreachable!("is_request"),
        }
    }

    async fn ack(&mut self) -> (MavMissionResult, u32) {
        match self
            .expect(5, |m| matches!(m, MavMessage::MISSION_ACK(_)))
            .await
        {
            MavMessage::MISSION_ACK(a) => (a.mavtype, a.opaque_id),
            _ => unreachable!("matched"),
        }
    }

    /// Uploads `items` answering each request, and returns the final ACK.
    async fn upload(&mut self, items: &[MissionItem]) -> (MavMissionResult, u32) {
        self.count(u16::try_from(items.len()).unwrap()).await;
        loop {
            let msg = self
                .expect(5, |m| {
                    is_request(m) || matches!(m, MavMessage::MISSION_ACK(_))
                })
                .await;
            match msg {
                MavMessage::MISSION_ACK(a) => return (a.mavtype, a.opaque_id),
                MavMessage::MISSION_REQUEST(r) => self.item(&items[usize::from(r.seq)]).await,
                MavMessage::MISSION_REQUEST_INT(r) => self.item(&items[usize::from(r.seq)]).await,
                _ => unreachable!("filtered"),
            }
        }
    }

    /// Downloads the vehicle's mission: its COUNT's opaque_id and the items.
    async fn download(&mut self) -> (u32, Vec<MissionItem>) {
        self.send(MavMessage::MISSION_REQUEST_LIST(
            MISSION_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
                mission_type: MISSION,
            },
        ))
        .await;
        let MavMessage::MISSION_COUNT(c) = self
            .expect(5, |m| matches!(m, MavMessage::MISSION_COUNT(_)))
            .await
        else {
            unreachable!("matched")
        };
        let mut items = Vec::new();
        for seq in 0..c.count {
            self.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: 1,
                target_component: 1,
                mission_type: MISSION,
            }))
            .await;
            let MavMessage::MISSION_ITEM_INT(i) = self
                .expect(
                    5,
                    |m| matches!(m, MavMessage::MISSION_ITEM_INT(i) if i.seq == seq),
                )
                .await
            else {
                unreachable!("matched")
            };
            items.push(MissionItem::from_mavlink(&i));
        }
        (c.opaque_id, items)
    }
}

fn is_request(m: &MavMessage) -> bool {
    matches!(
        m,
        MavMessage::MISSION_REQUEST(_) | MavMessage::MISSION_REQUEST_INT(_)
    )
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

async fn ardupilot() -> (MockHandle, Gcs) {
    let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
    let gcs = Gcs::new(&mock, MavlinkVersion::V2).await;
    (mock, gcs)
}

async fn px4() -> (MockHandle, Gcs) {
    let config = Config {
        behaviour: Behaviour::Px4,
        ..Config::default()
    };
    let mock = start_mock(config, MavlinkVersion::V2, Faults::default()).await;
    let gcs = Gcs::new(&mock, MavlinkVersion::V2).await;
    (mock, gcs)
}

// ---- ArduCopter 4.7 ----

#[tokio::test]
async fn ardupilot_requests_with_mission_request_even_when_answered_with_item_int() {
    let (_mock, mut gcs) = ardupilot().await;
    gcs.count(3).await;
    assert_eq!(gcs.request().await, (0, "MISSION_REQUEST"));
    gcs.item(&waypoints(3)[0]).await;
    assert_eq!(gcs.request().await, (1, "MISSION_REQUEST"));
}

#[tokio::test]
async fn ardupilot_re_requests_a_missing_item() {
    let (_mock, mut gcs) = ardupilot().await;
    gcs.count(3).await;
    assert_eq!(gcs.request().await.0, 0);
    // No answer: it asks again (every second).
    assert_eq!(gcs.request().await.0, 0);
}

#[tokio::test]
async fn ardupilot_gives_up_after_8_s_with_operation_cancelled() {
    let (_mock, mut gcs) = ardupilot().await;
    gcs.count(3).await;
    let started = std::time::Instant::now();
    let ack = gcs
        .expect(15, |m| matches!(m, MavMessage::MISSION_ACK(_)))
        .await;
    assert!(matches!(
        ack,
        MavMessage::MISSION_ACK(a) if a.mavtype == MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
    ));
    // It waits its 8 s, not less (a lower bound, which a slow machine cannot break).
    assert!(started.elapsed() >= Duration::from_secs(7));
}

#[tokio::test]
async fn ardupilot_answers_an_item_ahead_with_invalid_sequence_and_goes_on() {
    let (mock, mut gcs) = ardupilot().await;
    let items = waypoints(3);
    gcs.count(3).await;
    assert_eq!(gcs.request().await.0, 0);
    gcs.item(&items[1]).await;
    assert_eq!(
        gcs.ack().await.0,
        MavMissionResult::MAV_MISSION_INVALID_SEQUENCE
    );
    gcs.item(&items[0]).await;
    assert_eq!(gcs.request().await.0, 1);
    gcs.item(&items[1]).await;
    assert_eq!(gcs.request().await.0, 2);
    gcs.item(&items[2]).await;
    assert_eq!(gcs.ack().await.0, MavMissionResult::MAV_MISSION_ACCEPTED);
    assert_eq!(mock.mission(MISSION).len(), 3);
}

#[tokio::test]
async fn ardupilot_restarts_at_seq_0_on_a_repeated_count() {
    let (_mock, mut gcs) = ardupilot().await;
    gcs.count(3).await;
    assert_eq!(gcs.request().await.0, 0);
    gcs.item(&waypoints(3)[0]).await;
    assert_eq!(gcs.request().await.0, 1);
    gcs.count(3).await;
    assert_eq!(gcs.request().await.0, 0);
}

#[tokio::test]
async fn ardupilot_sends_no_opaque_id() {
    let (_mock, mut gcs) = ardupilot().await;
    assert_eq!(
        gcs.upload(&waypoints(4)).await,
        (MavMissionResult::MAV_MISSION_ACCEPTED, 0)
    );
    assert_eq!(gcs.download().await.0, 0);
}

#[tokio::test]
async fn ardupilot_answers_a_repeated_last_item_after_its_ack_with_an_error() {
    let (_mock, mut gcs) = ardupilot().await;
    let items = waypoints(4);
    assert_eq!(
        gcs.upload(&items).await.0,
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    gcs.item(&items[3]).await;
    assert_eq!(gcs.ack().await.0, MavMissionResult::MAV_MISSION_ERROR);
}

#[tokio::test]
async fn ardupilot_rewrites_frames_and_returns_its_home_on_download() {
    let home = Home {
        lat_e7: -353_000_000,
        lon_e7: 1_490_000_000,
        alt_amsl_m: 600.0,
    };
    let config = Config {
        home,
        ..Config::default()
    };
    let mock = start_mock(config, MavlinkVersion::V2, Faults::default()).await;
    let mut gcs = Gcs::new(&mock, MavlinkVersion::V2).await;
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
    assert_eq!(
        gcs.upload(&items).await.0,
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let (_, got) = gcs.download().await;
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

#[tokio::test]
async fn ardupilot_heartbeats_like_a_copter_and_streams_mission_current() {
    let (_mock, mut gcs) = ardupilot().await;
    let hb = gcs
        .expect(3, |m| matches!(m, MavMessage::HEARTBEAT(_)))
        .await;
    let MavMessage::HEARTBEAT(hb) = hb else {
        unreachable!()
    };
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
    assert_eq!(hb.mavtype, MavType::MAV_TYPE_QUADROTOR);
    gcs.expect(3, |m| matches!(m, MavMessage::MISSION_CURRENT(_)))
        .await;
}

#[tokio::test]
async fn ardupilot_overwrites_in_place_so_a_failed_upload_leaves_a_mix() {
    let (mock, mut gcs) = ardupilot().await;
    let old = waypoints(4);
    assert_eq!(
        gcs.upload(&old).await.0,
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let mut new = waypoints(4);
    for i in &mut new {
        i.z = 99.0;
    }
    gcs.count(4).await;
    for seq in 0..2 {
        assert_eq!(gcs.request().await.0, seq);
        gcs.item(&new[usize::from(seq)]).await;
    }
    assert_eq!(gcs.request().await.0, 2);
    gcs.send(MavMessage::MISSION_ACK(
        mavlink::dialects::common::MISSION_ACK_DATA {
            target_system: 1,
            target_component: 1,
            mavtype: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
            mission_type: MISSION,
            opaque_id: 0,
        },
    ))
    .await;
    let (_, held) = gcs.download().await;
    assert_eq!(held[1].z, 99.0, "item 1 of the new mission went in");
    assert_eq!(held[2].z, 30.0, "item 2 is still the old one");
    assert_eq!(held.len(), 4);
    drop(mock);
}

#[tokio::test]
async fn capacity_answers_no_space() {
    let config = Config {
        capacity: Some(5),
        ..Config::default()
    };
    let mock = start_mock(config, MavlinkVersion::V2, Faults::default()).await;
    let mut gcs = Gcs::new(&mock, MavlinkVersion::V2).await;
    gcs.count(6).await;
    assert_eq!(gcs.ack().await.0, MavMissionResult::MAV_MISSION_NO_SPACE);
}

// ---- PX4 ----

#[tokio::test]
async fn px4_requests_with_mission_request_int_at_once_and_re_requests() {
    let (_mock, mut gcs) = px4().await;
    gcs.count(3).await;
    assert_eq!(gcs.request().await, (0, "MISSION_REQUEST_INT"));
    assert_eq!(gcs.request().await, (0, "MISSION_REQUEST_INT"));
}

#[tokio::test]
async fn px4_aborts_5_s_after_the_last_item_with_statustext_and_no_ack() {
    let (mock, mut gcs) = px4().await;
    gcs.count(3).await;
    assert_eq!(gcs.request().await.0, 0);
    gcs.item(&waypoints(3)[0]).await;
    gcs.expect(10, |m| matches!(m, MavMessage::STATUSTEXT(_)))
        .await;
    assert!(
        gcs.quiet_for(500, |m| matches!(m, MavMessage::MISSION_ACK(_)))
            .await
    );
    assert!(mock.mission(MISSION).is_empty(), "nothing committed");
}

#[tokio::test]
async fn px4_ignores_items_ahead_and_duplicates() {
    let (_mock, mut gcs) = px4().await;
    let items = waypoints(3);
    gcs.count(3).await;
    assert_eq!(gcs.request().await.0, 0);
    gcs.item(&items[2]).await;
    assert!(
        gcs.quiet_for(150, |m| matches!(m, MavMessage::MISSION_ACK(_)))
            .await
    );
    gcs.item(&items[0]).await;
    gcs.item(&items[0]).await;
    assert!(
        gcs.quiet_for(150, |m| matches!(m, MavMessage::MISSION_ACK(_)))
            .await
    );
    gcs.item(&items[1]).await;
    gcs.item(&items[2]).await;
    assert_eq!(gcs.ack().await.0, MavMissionResult::MAV_MISSION_ACCEPTED);
}

#[tokio::test]
async fn px4_plan_id_is_in_the_ack_the_re_ack_the_download_and_mission_current() {
    let (mock, mut gcs) = px4().await;
    let items = waypoints(5);
    let (result, id) = gcs.upload(&items).await;
    assert_eq!(result, MavMissionResult::MAV_MISSION_ACCEPTED);
    assert_ne!(id, 0);
    assert_eq!(id, mavplan::link::proto::server::plan_id(&items));
    gcs.item(&items[4]).await;
    assert_eq!(
        gcs.ack().await,
        (MavMissionResult::MAV_MISSION_ACCEPTED, id)
    );
    let (download_id, got) = gcs.download().await;
    assert_eq!(download_id, id);
    assert_eq!(got.len(), 5, "no home row on PX4");
    let current = gcs
        .expect(3, |m| matches!(m, MavMessage::MISSION_CURRENT(_)))
        .await;
    assert!(matches!(current, MavMessage::MISSION_CURRENT(c) if c.mission_id == id));
    assert_eq!(mock.mission(MISSION).len(), 5);
}

#[tokio::test]
async fn px4_rejects_do_items_in_a_global_frame_and_keeps_the_old_mission() {
    let (mock, mut gcs) = px4().await;
    let old = waypoints(3);
    assert_eq!(
        gcs.upload(&old).await.0,
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let mut new = waypoints(4);
    new[2] = item(2, MavCmd::MAV_CMD_DO_CHANGE_SPEED, FRAME_RELATIVE_ALT_INT);
    assert_eq!(
        gcs.upload(&new).await.0,
        MavMissionResult::MAV_MISSION_UNSUPPORTED
    );
    assert_eq!(mock.mission(MISSION), old);
}

// ---- MAVLink 1 ----

#[tokio::test]
async fn mavlink1_mock_speaks_only_v1_and_requests_with_mission_request() {
    let config = Config {
        request_with_v1_message: true,
        ..Config::default()
    };
    let mock = start_mock(config, MavlinkVersion::V1, Faults::default()).await;
    let mut v2 = Gcs::new(&mock, MavlinkVersion::V2).await;
    v2.count(2).await;
    assert!(v2.quiet_for(300, is_request).await, "v2 frames are dropped");
    let mut v1 = Gcs::new(&mock, MavlinkVersion::V1).await;
    v1.count(2).await;
    assert_eq!(v1.request().await, (0, "MISSION_REQUEST"));
}
