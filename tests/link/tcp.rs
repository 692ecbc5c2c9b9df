//! tcpout through the mavlink crate's own TCP connection, against the server state
//! machine on a loopback TCP socket framed with our frame module (which so gets tested on a
//! byte stream: frames split and joined arbitrarily), unsigned and signed.

use std::time::{Duration, Instant};

use crate::common::{bounded, mission, MISSION};
use mavlink::{MavHeader, MavlinkVersion};
use mavplan::link::session::{never_cancel, Session};
use mavplan::mission::Autopilot;
use mavplan::mock::server::{Config, Server};
use mavplan::wire::address::Address;
use mavplan::wire::connection::{self, ClockLeases, Signing};
use mavplan::wire::frame::{self, Decoded};
use mavplan::wire::protocol::{Peer, Settings};
use mavplan::wire::signing::{Drops, SecretKey, Signer, Verifier};
use mavplan::wire::spelling::compare;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

#[tokio::test]
async fn upload_over_tcpout_verifies() {
    upload_over_tcpout(None).await;
}

#[tokio::test]
async fn signed_upload_over_tcpout_verifies() {
    upload_over_tcpout(Some(SecretKey::from_passphrase("tcp"))).await;
}

/// An upload over tcpout, signed both ways with `key` if given (the vehicle then takes
/// only frames signed with it, and must drop none).
async fn upload_over_tcpout(key: Option<SecretKey>) {
    bounded(30, async {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let port = listener.local_addr().unwrap().port();
        let vehicle_key = key.clone();
        let vehicle = tokio::spawn(async move {
            let (mut stream, _) = listener.accept().await.unwrap();
            let mut ap = Server::new(Config::default(), Instant::now());
            let mut inbox: Vec<u8> = Vec::new();
            let mut buf = vec![0u8; 4096];
            let mut sequence = 0u8;
            let mut signing =
                vehicle_key.map(|k| (Signer::new(k.clone(), 0, 0..u64::MAX), Verifier::new(k)));
            loop {
                let now = Instant::now();
                ap.handle_timeout(now);
                while let Some(out) = ap.poll_transmit() {
                    let header = MavHeader {
                        system_id: 1,
                        component_id: 1,
                        sequence,
                    };
                    sequence = sequence.wrapping_add(1);
                    let mut bytes = Vec::new();
                    match &mut signing {
                        Some((signer, _)) => {
                            let raw = signer
                                .sign(header, &out.msg, connection::clock_timestamp())
                                .unwrap();
                            bytes.extend_from_slice(raw.raw_bytes());
                        }
                        None => {
                            frame::encode(MavlinkVersion::V2, header, &out.msg, &mut bytes).unwrap()
                        }
                    }
                    // Dribble the frame out in two writes to split it on the wire.
                    let (a, b) = bytes.split_at(bytes.len() / 2);
                    if stream.write_all(a).await.is_err() || stream.write_all(b).await.is_err() {
                        return (ap, signing.map(|(_, v)| v.drops()));
                    }
                }
                let wait = ap.deadline().saturating_duration_since(Instant::now());
                let n = match tokio::time::timeout(wait, stream.read(&mut buf)).await {
                    Err(_) => continue,
                    Ok(Ok(0)) | Ok(Err(_)) => return (ap, signing.map(|(_, v)| v.drops())),
                    Ok(Ok(n)) => n,
                };
                inbox.extend_from_slice(&buf[..n]);
                loop {
                    match frame::decode_one(&inbox, 0) {
                        Decoded::Frame(frame, used) => {
                            let signed_ok = signing
                                .as_mut()
                                .is_none_or(|(_, v)| v.check(&inbox[..used]).is_ok());
                            inbox.drain(..used);
                            if signed_ok {
                                ap.handle_message(frame.from, &frame.msg, Instant::now());
                            }
                        }
                        Decoded::Bad(_, skip) => {
                            inbox.drain(..skip.max(1));
                        }
                        Decoded::Incomplete(_) => break,
                    }
                }
            }
        });
        let url: Address = format!("tcpout:127.0.0.1:{port}").parse().unwrap();
        let mut gcs = Session::connect(
            &url,
            Peer::GROUND_STATION,
            None,
            Duration::from_secs(10),
            Settings::default(),
            key.clone()
                .map(|k| Signing::new(k, 0, Box::new(ClockLeases), 0)),
        )
        .await
        .expect("the TCP vehicle heartbeats");
        gcs.upload(&mission(50), true, &mut |_| {}, &never_cancel())
            .await
            .expect("upload over TCP verifies");
        let gcs_drops = gcs.connection.drops();
        drop(gcs);
        let (ap, vehicle_drops) = vehicle.await.unwrap();
        assert_eq!(gcs_drops, key.as_ref().map(|_| Drops::default()));
        assert_eq!(vehicle_drops, gcs_drops);
        compare(
            &mission(50),
            &ap.mission(MISSION),
            Some(Autopilot::ArduPilot),
        )
        .unwrap();
    })
    .await;
}
