//! Fence and rally transfers on a fake clock, the ground station against each persona:
//! every fence message on the wire, ArduPilot's normalisation on download (read back equal
//! by meaning), PX4's plan id per type, MAV_MISSION_TYPE_ALL in MISSION_CLEAR_ALL, the
//! 255-vertex limit, and the same fault injection as missions.

use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavCmd, MavFrame, MavMessage, MavMissionType};
use mavlink::MavlinkVersion;

use crate::geofence::tests::{sample, unnamed};
use crate::geofence::{self, FencePolygon, Geofence, LatLon, Zones};
use crate::link::client::{check_fits, Clear, Client, Download, Downloaded, Upload, Uploaded};
use crate::mission::{Autopilot, Mission};
use crate::mock::faults::Faults;
use crate::mock::server::{Config, Server};
use crate::pairs::sim::{mission, Sim, GCS, VEHICLE};
use crate::wire::protocol::{ProtoError, Settings};

const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;
const ALL: MavMissionType = MavMissionType::MAV_MISSION_TYPE_ALL;

fn config(autopilot: Autopilot) -> Config {
    Config {
        autopilot,
        ..Config::default()
    }
}

/// Uploads `list` to `server` over a link with `faults`; the server as it ends.
fn upload(
    server: Server,
    list: &Mission,
    faults: Faults,
    now: Instant,
) -> (Server, Instant, Result<Uploaded, ProtoError>) {
    let client = Client::upload(
        GCS,
        VEHICLE,
        list,
        Settings::default(),
        MavlinkVersion::V2,
        now,
    )
    .expect("fits");
    let mut sim: Sim<Upload> = Sim::new(client, Config::default(), faults, now);
    sim.server = server;
    let out = sim.run(2_000_000).expect("ends");
    (sim.server, sim.now, out)
}

fn download(server: &Server, t: MavMissionType, autopilot: Autopilot, now: Instant) -> Downloaded {
    let client = Client::new(
        GCS,
        VEHICLE,
        Settings::default(),
        Download::new(
            t,
            crate::link::client::download_window(Some(autopilot), &Settings::default()),
        ),
        now,
    );
    let mut sim = Sim::new(client, Config::default(), Faults::default(), now);
    sim.server = server.clone();
    sim.run(1_000_000).expect("ends").expect("downloads")
}

fn clear(server: Server, t: MavMissionType, now: Instant) -> (Server, Result<(), ProtoError>) {
    let client = Client::new(GCS, VEHICLE, Settings::default(), Clear::new(t), now);
    let mut sim = Sim::new(client, Config::default(), Faults::default(), now);
    sim.server = server;
    let out = sim.run(100_000).expect("ends");
    (sim.server, out)
}

/// A server of `autopilot` holding the test mission, the sample fence and rally points.
fn holding_all(autopilot: Autopilot, faults: Faults) -> (Server, Instant) {
    let now = Instant::now();
    let z = sample();
    let mut server = Server::new(config(autopilot), now);
    let mut at = now;
    let mission =
        crate::wire::spelling::prepare(&mission(5), Autopilot::ArduPilot, None, Some(autopilot))
            .expect("valid");
    for list in [
        mission,
        z.fence.to_mission().unwrap(),
        geofence::rally_mission(&z.rally).unwrap(),
    ] {
        let (s, t, out) = upload(server, &list, faults, at);
        // A lost final ACK leaves the outcome unknown: the download below settles it.
        assert!(out.is_ok(), "{:?} upload: {out:?}", list.mission_type());
        (server, at) = (s, t);
    }
    (server, at)
}

fn held(server: &Server, autopilot: Autopilot, now: Instant) -> Zones {
    Zones {
        fence: Geofence::from_items(&download(server, FENCE, autopilot, now).items).unwrap(),
        rally: geofence::rally_from_items(&download(server, RALLY, autopilot, now).items).unwrap(),
    }
}

#[test]
fn every_fence_message_carries_its_type_and_both_personas_read_back_equal() {
    for autopilot in [Autopilot::ArduPilot, Autopilot::Px4] {
        let (server, now) = holding_all(autopilot, Faults::default());
        let stored = server.uploaded(FENCE);
        assert!(stored.iter().all(|i| i.mission_type == FENCE));
        assert_eq!(stored.len(), 12);
        assert_eq!(server.uploaded(RALLY).len(), 2);
        // The mission is untouched by the other two types (PX4's has no home row).
        let n = server
            .uploaded(MavMissionType::MAV_MISSION_TYPE_MISSION)
            .len();
        assert_eq!(n, if autopilot == Autopilot::Px4 { 4 } else { 5 });
        let got = held(&server, autopilot, now);
        assert_eq!(geofence::compare(&sample(), &got), Ok(()), "{autopilot:?}");
        let fence = download(&server, FENCE, autopilot, now).items;
        let ret = fence.last().unwrap();
        assert_eq!(ret.command, MavCmd::MAV_CMD_NAV_FENCE_RETURN_POINT);
        let rally = download(&server, RALLY, autopilot, now).items;
        match autopilot {
            // ArduPilot: frame 0, z 0, params 2-4 zero; rally in whole metres, plain frames.
            Autopilot::ArduPilot => {
                assert!(fence
                    .iter()
                    .all(|i| i.frame == MavFrame::MAV_FRAME_GLOBAL && i.z == 0.0));
                assert_eq!(
                    (rally[1].z, rally[1].frame),
                    (25.0, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT)
                );
                assert_eq!(got.fence.return_point.unwrap().alt_m, 0.0);
            }
            // PX4 keeps them as sent.
            Autopilot::Px4 => {
                assert_eq!(got, unnamed(&sample()));
                assert_eq!(ret.z, 20.0);
            }
        }
    }
}

#[test]
fn px4_keys_each_type_by_its_own_plan_id() {
    let (server, now) = holding_all(Autopilot::Px4, Faults::default());
    let ids: Vec<u32> = [MavMissionType::MAV_MISSION_TYPE_MISSION, FENCE, RALLY]
        .iter()
        .map(|t| {
            download(&server, *t, Autopilot::Px4, now)
                .opaque_id
                .expect("PX4 sends a plan id")
        })
        .collect();
    assert!(
        ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2],
        "{ids:?}"
    );
    let (ap, now) = holding_all(Autopilot::ArduPilot, Faults::default());
    assert_eq!(
        download(&ap, FENCE, Autopilot::ArduPilot, now).opaque_id,
        None
    );
}

#[test]
fn clearing_all_is_one_message_on_px4_and_unsupported_on_ardupilot() {
    let (px4, now) = holding_all(Autopilot::Px4, Faults::default());
    let (px4, out) = clear(px4, ALL, now);
    assert_eq!(out, Ok(()));
    for t in [MavMissionType::MAV_MISSION_TYPE_MISSION, FENCE, RALLY] {
        assert!(px4.uploaded(t).is_empty(), "{t:?}");
    }
    let (ap, now) = holding_all(Autopilot::ArduPilot, Faults::default());
    let (ap, out) = clear(ap, ALL, now);
    assert!(
        matches!(out, Err(ProtoError::Unsupported { .. })),
        "{out:?}"
    );
    assert_eq!(ap.uploaded(FENCE).len(), 12, "nothing cleared");
    // Three clears, one a type, are what ArduPilot takes.
    let mut ap = ap;
    for t in [MavMissionType::MAV_MISSION_TYPE_MISSION, FENCE, RALLY] {
        let (s, out) = clear(ap, t, now);
        assert_eq!(out, Ok(()));
        ap = s;
        assert!(ap.uploaded(t).is_empty());
    }
}

#[test]
fn lossy_links_carry_the_fence_as_they_carry_missions() {
    for (autopilot, seed) in [(Autopilot::ArduPilot, 3), (Autopilot::Px4, 4)] {
        let faults = Faults {
            loss: 0.2,
            duplicate: 0.1,
            reorder: 0.1,
            delay: Duration::from_millis(5),
            seed,
        };
        let (server, now) = holding_all(autopilot, faults);
        assert_eq!(
            geofence::compare(&sample(), &held(&server, autopilot, now)),
            Ok(())
        );
    }
}

#[test]
fn ardupilot_refuses_a_polygon_past_255_vertices_and_mavlink_1_carries_no_fence() {
    let ring = Geofence {
        polygons: vec![FencePolygon {
            inclusion: true,
            vertices: (0..256)
                .map(|k| LatLon {
                    lat_e7: 10 * k,
                    lon_e7: k * k,
                })
                .collect(),
            name: None,
        }],
        ..Geofence::default()
    };
    let list = ring.to_mission().unwrap();
    let now = Instant::now();
    let (_, _, out) = upload(
        Server::new(config(Autopilot::ArduPilot), now),
        &list,
        Faults::default(),
        now,
    );
    assert!(
        matches!(out, Err(ProtoError::InvalidParam1 { at: Some(0) })),
        "{out:?}"
    );
    let (_, _, out) = upload(
        Server::new(config(Autopilot::Px4), now),
        &list,
        Faults::default(),
        now,
    );
    assert!(matches!(out, Ok(Uploaded::Accepted { .. })), "{out:?}");
    let err = check_fits(&sample().fence.to_mission().unwrap(), MavlinkVersion::V1).unwrap_err();
    assert!(err.to_string().contains("MAVLink 1"), "{err}");
    // The messages of a fence upload all say FENCE.
    let client = Client::upload(
        GCS,
        VEHICLE,
        &list,
        Settings::default(),
        MavlinkVersion::V2,
        now,
    )
    .unwrap();
    let mut client = client;
    match client.poll_transmit() {
        Some(MavMessage::MISSION_COUNT(c)) => assert_eq!((c.count, c.mission_type), (256, FENCE)),
        other => panic!("{other:?}"),
    }
}
