//! Shared helpers of the link integration tests: missions, the in-process mock on
//! 127.0.0.1:0, and a bound on every network test.
#![allow(dead_code)] // the upload bench uses a subset

use std::future::Future;
use std::time::Duration;

use mavlink::dialects::common::{MavCmd, MavMissionType};
use mavlink::MavlinkVersion;
use mavplan::link::session::{Session, SessionError};
use mavplan::link::transport::Found;
use mavplan::mission::{Autopilot, Mission, MissionItem, FRAME_RELATIVE_ALT_INT};
use mavplan::mock::faults::Faults;
use mavplan::mock::server::Config;
use mavplan::mock::{self, MockConfig, MockHandle};
use mavplan::wire::address::Address;
use mavplan::wire::connection::{ClockLeases, Connection, Signing};
use mavplan::wire::protocol::{Peer, Settings};
use mavplan::wire::signing::SecretKey;

pub const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

/// A mission of `n` items: seq 0 the home row, waypoints, a DO_CHANGE_SPEED at 2 and an
/// RTL last, as the converter writes them.
pub fn mission(n: u16) -> Mission {
    let items = (0..n)
        .map(|seq| {
            let command = match seq {
                2 => MavCmd::MAV_CMD_DO_CHANGE_SPEED,
                s if s + 1 == n && n > 3 => MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
                _ => MavCmd::MAV_CMD_NAV_WAYPOINT,
            };
            let is_do = command == MavCmd::MAV_CMD_DO_CHANGE_SPEED;
            MissionItem {
                seq,
                frame: FRAME_RELATIVE_ALT_INT,
                command,
                current: u8::from(seq == 0),
                autocontinue: 1,
                param1: if is_do { 1.0 } else { 0.0 },
                param2: if is_do { 8.5 } else { f32::NAN },
                param3: if is_do { -1.0 } else { 0.0 },
                param4: if is_do { 0.0 } else { f32::NAN },
                x: -353_632_610 + i32::from(seq) * 1000,
                y: 1_491_652_300 - i32::from(seq) * 700,
                z: 15.0 + f32::from(seq % 11),
                mission_type: MISSION,
            }
        })
        .collect();
    Mission::new(items).expect("a valid test mission")
}

/// Starts a mock on an ephemeral loopback port that heartbeats every 100 ms, so a test
/// finds it at once; finding a vehicle at ArduPilot's once-a-second pace is
/// [`start_paced_mock`]'s.
pub async fn start_mock(autopilot: Config, version: MavlinkVersion, faults: Faults) -> MockHandle {
    start_signed_mock(autopilot, version, faults, None).await
}

/// Starts a mock on an ephemeral loopback port with `autopilot`'s own heartbeat period
/// (ArduPilot's once a second by default).
pub async fn start_paced_mock(
    autopilot: Config,
    version: MavlinkVersion,
    faults: Faults,
) -> MockHandle {
    launch(autopilot, version, faults, None).await
}

/// Starts a mock on an ephemeral loopback port that signs with `key` (and, without one,
/// takes SETUP_SIGNING), heartbeating every 100 ms.
pub async fn start_signed_mock(
    autopilot: Config,
    version: MavlinkVersion,
    faults: Faults,
    key: Option<SecretKey>,
) -> MockHandle {
    let autopilot = Config {
        stream_period: Duration::from_millis(100),
        ..autopilot
    };
    launch(autopilot, version, faults, key).await
}

async fn launch(
    autopilot: Config,
    version: MavlinkVersion,
    faults: Faults,
    key: Option<SecretKey>,
) -> MockHandle {
    mock::start(MockConfig {
        listen: Address::UdpIn {
            host: "127.0.0.1".into(),
            port: 0,
        },
        autopilot,
        version,
        faults,
        signing: key,
        signing_link_id: 0,
        setup_signing: true,
        fly: None,
    })
    .await
    .expect("mock starts on 127.0.0.1:0")
}

/// Connects a ground station to `addr` (udpout) with `settings`.
pub async fn connect_to(addr: std::net::SocketAddr, settings: Settings) -> Session {
    connect_signed(addr, settings, None, Duration::from_secs(20))
        .await
        .expect("the mock heartbeats")
}

/// Connects a ground station to the mock 1:1 at `addr` (udpout), signing with `key` if
/// given, waiting `wait` for its HEARTBEAT.
pub async fn connect_signed(
    addr: std::net::SocketAddr,
    settings: Settings,
    key: Option<SecretKey>,
    wait: Duration,
) -> Result<Session, SessionError> {
    let url: Address = format!("udpout:{addr}").parse().expect("valid url");
    Session::connect(
        &url,
        Peer::GROUND_STATION,
        Some(Peer {
            system: 1,
            component: 1,
        }),
        wait,
        settings,
        key.map(|key| Signing::new(key, 0, Box::new(ClockLeases), 0)),
    )
    .await
}

/// A session with the `autopilot` vehicle 1:1 at `addr` (udpout, MAVLink 2), without
/// waiting for its HEARTBEAT: the mock learns our address from our first message. For the
/// tests of what follows discovery; [`connect_to`] goes through discovery.
pub async fn attach(
    addr: std::net::SocketAddr,
    settings: Settings,
    autopilot: Autopilot,
) -> Session {
    let url: Address = format!("udpout:{addr}").parse().expect("valid url");
    let connection = Connection::open(&url, Peer::GROUND_STATION)
        .await
        .expect("a loopback UDP socket opens");
    Session {
        connection,
        found: Found {
            target: Peer {
                system: 1,
                component: 1,
            },
            version: MavlinkVersion::V2,
            autopilot: Some(autopilot),
            armed: false,
        },
        me: Peer::GROUND_STATION,
        settings,
    }
}

/// Runs `f` under a safety bound (not a speed check).
pub async fn bounded<T>(seconds: u64, f: impl Future<Output = T>) -> T {
    tokio::time::timeout(Duration::from_secs(seconds), f)
        .await
        .expect("the test finished within its safety bound")
}
