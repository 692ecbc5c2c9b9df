//! tcpout through the mavlink crate's own TCP connection, against the server state
//! machine on a loopback TCP socket framed with our frame module (which so gets tested on a
//! byte stream: frames split and joined arbitrarily).

use std::time::{Duration, Instant};

use crate::common::{bounded, mission, MISSION};
use mavlink::{MavHeader, MavlinkVersion};
use mavplan::link::address::Address;
use mavplan::link::autopilot::compare;
use mavplan::link::frame::{self, Decoded};
use mavplan::link::proto::server::{Config, Server};
use mavplan::link::proto::{Peer, Settings};
use mavplan::link::session::{never_cancel, Session};
use mavplan::mission::Autopilot;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

#[tokio::test]
async fn upload_over_tcpout_verifies() {
    bounded(30, async {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let port = listener.local_addr().unwrap().port();
        let vehicle = tokio::spawn(async move {
            let (mut stream, _) = listener.accept().await.unwrap();
            let mut ap = Server::new(Config::default(), Instant::now());
            let mut inbox: Vec<u8> = Vec::new();
            let mut buf = vec![0u8; 4096];
            let mut sequence = 0u8;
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
                    frame::encode(MavlinkVersion::V2, header, &out.msg, &mut bytes).unwrap();
                    // Dribble the frame out in two writes to split it on the wire.
                    let (a, b) = bytes.split_at(bytes.len() / 2);
                    if stream.write_all(a).await.is_err() || stream.write_all(b).await.is_err() {
                        return ap;
                    }
                }
                let wait = ap.deadline().saturating_duration_since(Instant::now());
                let n = match tokio::time::timeout(wait, stream.read(&mut buf)).await {
                    Err(_) => continue,
                    Ok(Ok(0)) | Ok(Err(_)) => return ap,
                    Ok(Ok(n)) => n,
                };
                inbox.extend_from_slice(&buf[..n]);
                loop {
                    match frame::decode_one(&inbox, 0) {
                        Decoded::Frame(frame, used) => {
                            inbox.drain(..used);
                            ap.handle_message(frame.from, &frame.msg, Instant::now());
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
            None,
        )
        .await
        .expect("the TCP vehicle heartbeats");
        gcs.upload(&mission(50), true, &mut |_| {}, &never_cancel())
            .await
            .expect("upload over TCP verifies");
        drop(gcs);
        let ap = vehicle.await.unwrap();
        compare(
            &mission(50),
            &ap.mission(MISSION),
            Some(Autopilot::ArduPilot),
        )
        .unwrap();
    })
    .await;
}
