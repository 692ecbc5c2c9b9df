//! Uploads over real loopback UDP against the in-process mock (127.0.0.1, port 0), each
//! under a safety bound: a clean and a lossy link, a rogue sender, MAVLink 1, and what a
//! session makes of the protocol's results (verification, a possible mix, a lost final
//! ACK, cancel). Discovery by HEARTBEAT is tested where it matters (PX4, MAVLink 1); the
//! other tests attach to the mock at once. Speed is the bench's business; timers and heavy
//! loss are tested on the fake clock of `link::proto::sim`, not here.

use std::time::Duration;

use crate::common::{attach, bounded, connect_to, mission, start_mock, start_paced_mock, MISSION};
use mavlink::dialects::common::{
    MavMessage, MavMissionResult, MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA,
    MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
};
use mavlink::{MavHeader, MavlinkVersion};
use mavplan::link::client::Downloaded;
use mavplan::link::session::{never_cancel, SessionError, Verified};
use mavplan::mission::Autopilot;
use mavplan::mock::faults::Faults;
use mavplan::mock::server::Config;
use mavplan::wire::frame;
use mavplan::wire::protocol::{Peer, ProtoError, Settings};
use mavplan::wire::spelling::compare;

fn px4() -> Config {
    Config {
        autopilot: Autopilot::Px4,
        ..Config::default()
    }
}

/// Short protocol timeouts, for the tests that wait for a timeout on the wall clock.
fn quick() -> Settings {
    Settings {
        timeout: Duration::from_millis(200),
        retries: 2,
        ..Settings::default()
    }
}

#[tokio::test]
async fn upload_then_download_equal_for_10_100_1000_items() {
    bounded(60, async {
        for n in [10, 100, 1000] {
            let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
            let mut gcs =
                attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
            let report = gcs
                .upload(&mission(n), true, &mut |_| {}, &never_cancel())
                .await
                .expect("upload verifies");
            assert_eq!(report.verified, Verified::Downloaded);
            assert_eq!(report.items, usize::from(n));
            assert_eq!(report.opaque_id, None, "ArduPilot sends no plan id");
            // And the mock's own store agrees, independently of our download.
            compare(
                &mission(n),
                &mock.mission(MISSION),
                Some(Autopilot::ArduPilot),
            )
            .unwrap();
            mock.stop().await.unwrap();
        }
    })
    .await;
}

/// 100 items through a mock losing 20% each way, with 10% duplicates and 10% reordering
/// (the faults drawn from `seed`), verified by our own download and by the mock's store.
/// PX4 gets no reordering: its download ends on a late copy of an old request arriving
/// out of turn (PX4's `handle_mission_request_both`, as `proto/server/download.rs` cites
/// it), which no ground station can prevent.
async fn lossy_upload(seed: u64, config: Config) {
    let faults = Faults {
        loss: 0.2,
        duplicate: 0.1,
        reorder: if config.autopilot == Autopilot::Px4 {
            0.0
        } else {
            0.1
        },
        seed,
        ..Faults::default()
    };
    let autopilot = config.autopilot;
    let mock = start_mock(config, MavlinkVersion::V2, faults).await;
    let mut gcs = attach(
        mock.local_addr(),
        Settings {
            min_resend: Duration::from_millis(5),
            ..Settings::default()
        },
        autopilot,
    )
    .await;
    let result = gcs
        .upload(&mission(100), true, &mut |_| {}, &never_cancel())
        .await;
    let autopilot = gcs.found.autopilot;
    match result {
        Ok(report) => assert_ne!(report.verified, Verified::AckOnly),
        other => panic!("seed {seed} {autopilot:?}: {other:?}"),
    }
    let sent =
        mavplan::wire::spelling::prepare(&mission(100), Autopilot::ArduPilot, None, autopilot)
            .unwrap();
    compare(&sent, &mock.mission(MISSION), autopilot).unwrap();
    mock.stop().await.unwrap();
}

/// Two seeds and both autopilots, the four uploads at once. Fast resends may go down to
/// 5 ms: loopback answers in well under a millisecond, and the default 20 ms floor (for
/// radio links) would spend most of the test waiting.
#[tokio::test]
async fn twenty_percent_loss_each_way_with_duplicates_and_reordering_verifies() {
    bounded(180, async {
        tokio::join!(
            lossy_upload(1, Config::default()),
            lossy_upload(1, px4()),
            lossy_upload(2, Config::default()),
            lossy_upload(2, px4()),
        )
    })
    .await;
}

#[tokio::test]
async fn px4_upload_leaves_the_home_row_out_and_gets_a_plan_id() {
    bounded(30, async {
        let mock = start_mock(px4(), MavlinkVersion::V2, Faults::default()).await;
        let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
        assert_eq!(gcs.found.autopilot, Some(Autopilot::Px4));
        let report = gcs
            .upload(&mission(20), true, &mut |_| {}, &never_cancel())
            .await
            .expect("PX4 upload verifies");
        let held = mock.mission(MISSION);
        assert_eq!(held.len(), 19, "no home row on PX4");
        assert_eq!(held[0].x, mission(20).items()[1].x);
        assert!(report.opaque_id.is_some());
        mock.stop().await.unwrap();
    })
    .await;
}

#[tokio::test]
async fn nack_mid_transfer_gives_its_mapped_error() {
    bounded(30, async {
        let config = Config {
            nack_at: Some((50, MavMissionResult::MAV_MISSION_INVALID_PARAM4)),
            ..Config::default()
        };
        let mock = start_mock(config, MavlinkVersion::V2, Faults::default()).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        let err = gcs
            .upload(&mission(100), true, &mut |_| {}, &never_cancel())
            .await
            .unwrap_err();
        match &err {
            SessionError::Protocol {
                source: ProtoError::InvalidParam4 { at: Some(50) },
                may_be_mixed: true,
                ..
            } => {}
            other => panic!("{other}"),
        }
        assert!(err.to_string().contains("mix"), "{err}");
        mock.stop().await.unwrap();
    })
    .await;
}

#[tokio::test]
async fn packets_from_another_system_change_nothing() {
    bounded(60, async {
        let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        let ours = gcs.connection.local_addr().expect("udp");
        let ours = std::net::SocketAddr::from(([127, 0, 0, 1], ours.port()));
        // A rogue system 42 floods our port with ACCEPTED, requests and junk while we work.
        let rogue = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let flood = tokio::spawn(async move {
            let header = MavHeader {
                system_id: 42,
                component_id: 1,
                sequence: 0,
            };
            let msgs = [
                MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                    target_system: 255,
                    target_component: 190,
                    mavtype: MavMissionResult::MAV_MISSION_ACCEPTED,
                    mission_type: MISSION,
                    opaque_id: 7,
                }),
                MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq: 3,
                    target_system: 255,
                    target_component: 190,
                    mission_type: MISSION,
                }),
            ];
            loop {
                for msg in &msgs {
                    let mut buf = Vec::new();
                    frame::encode(MavlinkVersion::V2, header, msg, &mut buf).unwrap();
                    let _ = rogue.send_to(&buf, ours).await;
                    let _ = rogue.send_to(b"\xfd\x09garbage", ours).await;
                }
                tokio::time::sleep(Duration::from_millis(1)).await;
            }
        });
        let report = gcs
            .upload(&mission(200), true, &mut |_| {}, &never_cancel())
            .await
            .expect("upload verifies despite the rogue");
        flood.abort();
        assert_eq!(report.opaque_id, None, "the rogue's plan id was not taken");
        assert!(
            gcs.connection.malformed() > 0,
            "garbage was seen, counted and skipped"
        );
        compare(
            &mission(200),
            &mock.mission(MISSION),
            Some(Autopilot::ArduPilot),
        )
        .unwrap();
        mock.stop().await.unwrap();
    })
    .await;
}

/// A MAVLink 1 autopilot is answered in MAVLink 1, and drops MAVLink 2 frames: a v2
/// MISSION_REQUEST_LIST sent before a v1 MISSION_CLEAR_ALL gets no MISSION_COUNT ahead of
/// the clear's ACK.
#[tokio::test]
async fn mavlink1_autopilot_works() {
    bounded(30, async {
        let config = Config {
            request_with_v1_message: true,
            ..Config::default()
        };
        // ArduPilot's once-a-second heartbeat: the session finds the vehicle, and its
        // version, at that pace.
        let mock = start_paced_mock(config, MavlinkVersion::V1, Faults::default()).await;
        let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
        assert_eq!(gcs.found.version, MavlinkVersion::V1);
        let report = gcs
            .upload(&mission(50), true, &mut |_| {}, &never_cancel())
            .await
            .expect("MAVLink 1 upload verifies");
        assert_eq!(report.verified, Verified::Downloaded);
        let vehicle = Peer {
            system: 1,
            component: 1,
        };
        let link = &mut gcs.connection;
        link.set_version(MavlinkVersion::V2);
        let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        });
        link.send(Some(vehicle), &list).await.unwrap();
        link.set_version(MavlinkVersion::V1);
        let clear = MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        });
        link.send(Some(vehicle), &clear).await.unwrap();
        let first = loop {
            let frame = link.recv().await.unwrap();
            if matches!(
                frame.msg,
                MavMessage::MISSION_COUNT(_) | MavMessage::MISSION_ACK(_)
            ) {
                break frame;
            }
        };
        assert_eq!(first.version, MavlinkVersion::V1);
        assert!(
            matches!(first.msg, MavMessage::MISSION_ACK(_)),
            "the v2 request was answered: {:?}",
            first.msg
        );
        mock.stop().await.unwrap();
    })
    .await;
}

/// A UDP proxy between us and the mock that drops the mock's first MISSION_ACK.
async fn ack_dropping_proxy(mock: std::net::SocketAddr) -> std::net::SocketAddr {
    let socket = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let addr = socket.local_addr().unwrap();
    tokio::spawn(async move {
        let mut buf = vec![0; 65536];
        let mut client = None;
        let mut dropped = false;
        while let Ok((n, from)) = socket.recv_from(&mut buf).await {
            if from == mock {
                let is_ack = frame::decode_datagram(&buf[..n])
                    .iter()
                    .any(|f| matches!(f, Ok(f) if matches!(f.msg, MavMessage::MISSION_ACK(_))));
                if is_ack && !dropped {
                    dropped = true;
                    continue;
                }
                if let Some(c) = client {
                    let _ = socket.send_to(&buf[..n], c).await;
                }
            } else {
                client = Some(from);
                let _ = socket.send_to(&buf[..n], mock).await;
            }
        }
    });
    addr
}

/// With short timeouts: the client waits every allowed timeout for the lost ACK.
#[tokio::test]
async fn lost_final_ack_is_unknown_until_a_download_settles_it() {
    bounded(60, async {
        for verify in [true, false] {
            let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
            let proxy = ack_dropping_proxy(mock.local_addr()).await;
            let mut gcs = attach(proxy, quick(), Autopilot::ArduPilot).await;
            let result = gcs
                .upload(&mission(30), verify, &mut |_| {}, &never_cancel())
                .await;
            match (verify, result) {
                (true, Ok(report)) => assert_eq!(report.verified, Verified::AckLostButDownloaded),
                (false, Err(SessionError::Unknown { reason })) => {
                    assert!(reason.to_string().contains("ACK"), "{reason}")
                }
                (_, other) => panic!("verify {verify}: {other:?}"),
            }
            mock.stop().await.unwrap();
        }
    })
    .await;
}

#[tokio::test]
async fn download_clear_and_set_current_over_udp() {
    bounded(30, async {
        let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        let cancel = never_cancel();
        gcs.upload(&mission(10), false, &mut |_| {}, &cancel)
            .await
            .unwrap();
        gcs.set_current(4, &mut |_| {}, &cancel).await.unwrap();
        let Downloaded { items, .. } = gcs.download(&mut |_| {}, &cancel).await.unwrap();
        assert_eq!(items, mock.mission(MISSION));
        gcs.clear(&mut |_| {}, &cancel).await.unwrap();
        assert_eq!(mock.mission(MISSION).len(), 1, "ArduPilot keeps its home");
        mock.stop().await.unwrap();
    })
    .await;
}

#[tokio::test]
async fn cancel_stops_the_upload_and_tells_the_vehicle() {
    bounded(30, async {
        let config = Config {
            silent: false,
            ..Config::default()
        };
        let faults = Faults {
            delay: Duration::from_millis(20),
            ..Faults::default()
        };
        let mock = start_mock(config, MavlinkVersion::V2, faults).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        let (tx, cancel) = tokio::sync::watch::channel(false);
        let mut seen = 0;
        let mut observer = |event: &mavplan::wire::protocol::Event| {
            if let mavplan::wire::protocol::Event::Progress { done, .. } = event {
                seen = *done;
                if *done >= 5 {
                    let _ = tx.send(true);
                }
            }
        };
        let err = gcs
            .upload(&mission(500), true, &mut observer, &cancel)
            .await
            .unwrap_err();
        assert!(
            matches!(
                err,
                SessionError::Protocol {
                    source: ProtoError::Cancelled,
                    ..
                }
            ),
            "{err}"
        );
        assert!(seen >= 5);
        mock.stop().await.unwrap();
    })
    .await;
}
