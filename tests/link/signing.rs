//! MAVLink 2 signing over real loopback UDP against the in-process mock: a signed upload
//! and download; a wrong key, an unsigned client and a replayed frame rejected, each
//! counted under its reason; SETUP_SIGNING taken by an unsigned mock, which from then on
//! requires the key.

use std::time::Duration;

use mavlink::dialects::common::{MavMessage, MISSION_REQUEST_LIST_DATA};
use mavlink::{MavHeader, MavlinkVersion};
use mavplan::link::session::{never_cancel, SessionError};
use mavplan::link::transport;
use mavplan::mock::faults::Faults;
use mavplan::mock::server::Config;
use mavplan::mock::MockHandle;
use mavplan::wire::connection::{self, ClockLeases, Signing, TransportError};
use mavplan::wire::protocol::Settings;
use mavplan::wire::signing::{Drops, SecretKey, Signer};

use crate::common::{bounded, connect_signed, mission, start_signed_mock, MISSION};

fn key(passphrase: &str) -> SecretKey {
    SecretKey::from_passphrase(passphrase)
}

async fn signed_mock(key: Option<SecretKey>) -> MockHandle {
    start_signed_mock(
        Config::default(),
        MavlinkVersion::V2,
        Faults::default(),
        key,
    )
    .await
}

/// Settings that give up quickly when the vehicle does not answer.
fn impatient() -> Settings {
    Settings {
        timeout: Duration::from_millis(300),
        retries: 1,
        ..Settings::default()
    }
}

/// Waits (bounded by the caller) until the mock's drops satisfy `done`.
async fn mock_drops(mock: &MockHandle, done: impl Fn(Drops) -> bool) -> Drops {
    loop {
        let drops = mock.drops();
        if done(drops) {
            return drops;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// A clear from an unsigned client, which must go unanswered: without a key we accept
/// anything, so the mock's signed HEARTBEAT finds it, but the mock answers none of it.
async fn unsigned_clear(mock: &MockHandle) -> SessionError {
    let mut gcs = connect_signed(
        mock.local_addr(),
        impatient(),
        None,
        Duration::from_secs(10),
    )
    .await
    .expect("an unsigned client still hears the vehicle");
    gcs.clear(&mut |_| {}, &never_cancel())
        .await
        .expect_err("unsigned requests are ignored")
}

#[tokio::test]
async fn a_signed_upload_and_download_go_through_with_nothing_dropped() {
    bounded(30, async {
        let mock = signed_mock(Some(key("right"))).await;
        let mut gcs = connect_signed(
            mock.local_addr(),
            Settings::default(),
            Some(key("right")),
            Duration::from_secs(10),
        )
        .await
        .expect("a signed HEARTBEAT verifies");
        let sent = mission(40);
        let report = gcs
            .upload(&sent, true, &mut |_| {}, &never_cancel())
            .await
            .expect("signed upload, verified by a signed download");
        assert_eq!(report.items, 40);
        let got = gcs
            .download(&mut |_| {}, &never_cancel())
            .await
            .expect("signed download");
        assert_eq!(got.items.len(), 40);
        assert_eq!(mock.mission(MISSION).len(), 40);
        assert_eq!(gcs.connection.drops(), Some(Drops::default()));
        assert_eq!(mock.drops(), Drops::default());
    })
    .await;
}

#[tokio::test]
async fn a_wrong_key_is_no_signed_reply_and_bad_signatures_on_both_sides() {
    bounded(30, async {
        let mock = signed_mock(Some(key("right"))).await;
        let err = connect_signed(
            mock.local_addr(),
            Settings::default(),
            Some(key("wrong")),
            Duration::from_millis(800),
        )
        .await
        .err()
        .expect("nothing verifies");
        let SessionError::Transport(TransportError::NoSignedReply { drops, .. }) = &err else {
            panic!("{err}");
        };
        assert!(drops.bad_signature > 0, "{drops}");
        assert_eq!(drops.total(), drops.bad_signature, "{drops}");
        assert!(
            err.to_string().contains("no signed reply with this key"),
            "{err}"
        );
        // Our heartbeats reached the mock, signed with the wrong key.
        mock_drops(&mock, |d| d.bad_signature > 0).await;
    })
    .await;
}

#[tokio::test]
async fn an_unsigned_client_gets_no_answer_and_is_counted_unsigned() {
    bounded(30, async {
        let mock = signed_mock(Some(key("right"))).await;
        let err = unsigned_clear(&mock).await;
        assert!(matches!(err, SessionError::Protocol { .. }), "{err}");
        let drops = mock_drops(&mock, |d| d.unsigned >= 2).await;
        assert_eq!(drops.total(), drops.unsigned, "{drops}");
    })
    .await;
}

#[tokio::test]
async fn a_replayed_frame_is_dropped_as_replayed() {
    bounded(30, async {
        let mock = signed_mock(Some(key("right"))).await;
        let socket = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let mut signer = Signer::new(key("right"), 0, 0..u64::MAX);
        let header = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
        let request = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        });
        let frame = signer
            .sign(header, &request, connection::clock_timestamp())
            .unwrap();
        // The same bytes twice, as a recording would replay them.
        for _ in 0..2 {
            socket
                .send_to(frame.raw_bytes(), mock.local_addr())
                .await
                .unwrap();
        }
        let drops = mock_drops(&mock, |d| d.replayed == 1).await;
        assert_eq!(drops.total(), 1, "{drops}");
    })
    .await;
}

#[tokio::test]
async fn setup_signing_makes_an_unsigned_mock_require_the_key() {
    bounded(30, async {
        let mock = signed_mock(None).await;
        let mut gcs = connect_signed(
            mock.local_addr(),
            Settings::default(),
            None,
            Duration::from_secs(10),
        )
        .await
        .expect("the unsigned mock heartbeats");
        let set = key("set up");
        gcs.send_setup_signing(&set, connection::clock_timestamp())
            .await
            .unwrap();
        gcs.connection
            .set_signing(Some(Signing::new(set.clone(), 0, Box::new(ClockLeases), 0)));
        let target = gcs.found.target;
        transport::find_target(&mut gcs.connection, Some(target), Duration::from_secs(5))
            .await
            .expect("the mock now heartbeats signed with the key");
        gcs.upload(&mission(5), true, &mut |_| {}, &never_cancel())
            .await
            .expect("signed upload after SETUP_SIGNING");

        // An unsigned client is now ignored.
        unsigned_clear(&mock).await;
        mock_drops(&mock, |d| d.unsigned > 0).await;
        assert_eq!(
            mock.mission(MISSION).len(),
            5,
            "the unsigned clear did nothing"
        );
    })
    .await;
}
