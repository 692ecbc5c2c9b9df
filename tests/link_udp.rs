//! Uploads over real loopback UDP against the in-process mock (127.0.0.1, port 0), each
//! under a safety bound. Speed is the bench's business, not these tests'.

mod link_common;

use std::time::Duration;

use link_common::{bounded, connect_to, mission, start_mock, MISSION};
use mavlink::dialects::common::{
    MavMessage, MavMissionResult, MISSION_ACK_DATA, MISSION_REQUEST_INT_DATA,
};
use mavlink::{MavHeader, MavlinkVersion};
use mavplan::link::autopilot::compare;
use mavplan::link::mock::Faults;
use mavplan::link::proto::server::{Behaviour, Config};
use mavplan::link::proto::wire;
use mavplan::link::proto::{ProtoError, Settings};
use mavplan::link::session::{never_cancel, SessionError, Verified};
use mavplan::mission::Autopilot;

fn px4() -> Config {
    Config {
        behaviour: Behaviour::Px4,
        ..Config::default()
    }
}

#[tokio::test]
async fn upload_then_download_equal_for_10_100_1000_items() {
    bounded(60, async {
        for n in [10, 100, 1000] {
            let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
            let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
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

/// Uploads 100 items through a mock with `loss` each way plus 10% duplicates and 10%
/// reordering, for each seed and both autopilots. `download` verifies through our own
/// download; otherwise through the mock's store (a sequential download at 40% loss takes
/// most of a minute and proves nothing more about the upload).
async fn lossy_upload(loss: f64, settings: Settings, seeds: std::ops::Range<u64>, download: bool) {
    for seed in seeds {
        let faults = Faults {
            loss,
            duplicate: 0.1,
            reorder: 0.1,
            seed,
            ..Faults::default()
        };
        for config in [Config::default(), px4()] {
            let mock = start_mock(config.clone(), MavlinkVersion::V2, faults).await;
            let mut gcs = connect_to(mock.local_addr(), settings).await;
            let result = gcs
                .upload(&mission(100), download, &mut |_| {}, &never_cancel())
                .await;
            let autopilot = gcs.found.autopilot;
            match result {
                Ok(report) if download => assert_ne!(report.verified, Verified::AckOnly),
                // Without a download, a lost final ACK leaves the outcome unknown.
                Ok(_) | Err(SessionError::Unknown { .. }) if !download => {}
                other => panic!("loss {loss} seed {seed} {autopilot:?}: {other:?}"),
            }
            let sent = mavplan::link::autopilot::prepare(
                &mission(100),
                Autopilot::ArduPilot,
                None,
                autopilot,
            )
            .unwrap();
            compare(&sent, &mock.mission(MISSION), autopilot).unwrap();
            mock.stop().await.unwrap();
        }
    }
}

#[tokio::test]
async fn twenty_percent_loss_each_way_with_duplicates_and_reordering_verifies() {
    bounded(180, lossy_upload(0.2, Settings::default(), 1..3, true)).await;
}

/// The 40% case uses 10 retries instead of 5 (the 1.5 s timeout and the rest as default):
/// a round trip then fails 64% of the time, so six timeouts in a row are not rare.
#[tokio::test]
async fn forty_percent_loss_each_way_with_duplicates_and_reordering_verifies() {
    let settings = Settings {
        retries: 10,
        ..Settings::default()
    };
    bounded(300, lossy_upload(0.4, settings, 1..3, false)).await;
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
        let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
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
async fn silent_autopilot_times_out_within_the_configured_bound() {
    let settings = Settings {
        timeout: Duration::from_millis(300),
        retries: 2,
        ..Settings::default()
    };
    let config = Config {
        silent: true,
        ..Config::default()
    };
    let mock = start_mock(config, MavlinkVersion::V2, Faults::default()).await;
    let mut gcs = connect_to(mock.local_addr(), settings).await;
    // The configured bound (timeout × (retries + 1) = 0.9 s) plus slack for the machine.
    let bound = settings.give_up_after() + Duration::from_secs(3);
    let result = tokio::time::timeout(
        bound,
        gcs.upload(&mission(10), true, &mut |_| {}, &never_cancel()),
    )
    .await
    .expect("gave up within the configured bound");
    match result {
        Err(SessionError::Protocol {
            source: ProtoError::Timeout { tries: 3, .. },
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    mock.stop().await.unwrap();
}

#[tokio::test]
async fn packets_from_another_system_change_nothing() {
    bounded(60, async {
        let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
        let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
        let ours = gcs.link.local_addr().expect("udp");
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
                    wire::encode(MavlinkVersion::V2, header, msg, &mut buf).unwrap();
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
            gcs.link.malformed() > 0,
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

#[tokio::test]
async fn mavlink1_autopilot_works() {
    bounded(30, async {
        let config = Config {
            request_with_v1_message: true,
            ..Config::default()
        };
        let mock = start_mock(config, MavlinkVersion::V1, Faults::default()).await;
        let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
        assert_eq!(gcs.found.version, MavlinkVersion::V1);
        let report = gcs
            .upload(&mission(50), true, &mut |_| {}, &never_cancel())
            .await
            .expect("MAVLink 1 upload verifies");
        assert_eq!(report.verified, Verified::Downloaded);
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
                let is_ack = wire::decode_datagram(&buf[..n])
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

#[tokio::test]
async fn lost_final_ack_is_unknown_until_a_download_settles_it() {
    bounded(60, async {
        for verify in [true, false] {
            let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
            let proxy = ack_dropping_proxy(mock.local_addr()).await;
            let mut gcs = connect_to(proxy, Settings::default()).await;
            let result = gcs
                .upload(&mission(30), verify, &mut |_| {}, &never_cancel())
                .await;
            match (verify, result) {
                (true, Ok(report)) => assert_eq!(report.verified, Verified::AckLostButDownloaded),
                (false, Err(SessionError::Unknown { reason })) => {
                    assert!(reason.contains("ACK"), "{reason}")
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
        let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
        let cancel = never_cancel();
        gcs.upload(&mission(10), false, &mut |_| {}, &cancel)
            .await
            .unwrap();
        gcs.set_current(4, &mut |_| {}, &cancel).await.unwrap();
        let (items, _) = gcs.download(&mut |_| {}, &cancel).await.unwrap();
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
        let mut gcs = connect_to(mock.local_addr(), Settings::default()).await;
        let (tx, cancel) = tokio::sync::watch::channel(false);
        let mut seen = 0;
        let mut observer = |event: &mavplan::link::proto::Event| {
            if let mavplan::link::proto::Event::Progress { done, .. } = event {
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
