//! The flying mock over real loopback UDP at 50× simulated time, in-process and as the
//! binary with its fault flags: a mission uploaded, the vehicle moved to its home, GUIDED
//! and arming retried until the simulated GPS fix, take-off, AUTO to the last waypoint
//! with MISSION_ITEM_REACHED in order, all under a safety bound with bounded loops.

use std::time::{Duration, Instant};

use crate::cli::{mavplan, MockProcess};
use crate::common::{attach, bounded, MISSION};
use mavlink::dialects::common::{
    MavCmd, MavFrame, MavMessage, MavModeFlag, MavResult, GLOBAL_POSITION_INT_DATA,
};
use mavlink::MavlinkVersion;
use mavplan::geo::{deg_to_e7, e7_to_deg, Geodetic, LocalFrame};
use mavplan::link::command::command_long;
use mavplan::link::session::never_cancel;
use mavplan::mission::{Autopilot, Home, Mission, MissionItem, FRAME_RELATIVE_ALT_INT};
use mavplan::mock::faults::Faults;
use mavplan::mock::server::Config;
use mavplan::mock::sim_vehicle::SimConfig;
use mavplan::mock::{self, Flying, MockConfig};
use mavplan::wire::address::Address;
use mavplan::wire::connection::Connection;
use mavplan::wire::protocol::{Peer, Settings};

const VEHICLE: Peer = Peer {
    system: 1,
    component: 1,
};

/// The mission's home: 100 m north of ArduPilot SITL's.
const HOME: Home = Home {
    lat_e7: -353_623_610,
    lon_e7: 1_491_652_300,
    alt_amsl_m: 584.0,
};

fn frame() -> LocalFrame {
    LocalFrame::new(Geodetic {
        lat_deg: e7_to_deg(HOME.lat_e7),
        lon_deg: e7_to_deg(HOME.lon_e7),
        alt_m: f64::from(HOME.alt_amsl_m),
    })
}

/// Home row, take-off to 10 m, 8 m/s, and three waypoints around a 60 m square.
fn mission() -> Mission {
    let at = |e: f64, n: f64| {
        let g = frame().to_geodetic([e, n, 0.0]);
        (deg_to_e7(g.lat_deg), deg_to_e7(g.lon_deg), 10.0)
    };
    let nan = f32::NAN;
    let wp = |e, n| {
        MissionItem::mission(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            FRAME_RELATIVE_ALT_INT,
            [0.0, 0.0, 0.0, nan],
            at(e, n),
        )
    };
    let mut items = vec![
        HOME.item(),
        MissionItem::mission(
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            FRAME_RELATIVE_ALT_INT,
            [0.0, 0.0, 0.0, nan],
            at(0.0, 0.0),
        ),
        MissionItem::mission(
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            MavFrame::MAV_FRAME_MISSION,
            [1.0, 8.0, -1.0, 0.0],
            (0, 0, 0.0),
        ),
        wp(60.0, 0.0),
        wp(60.0, 60.0),
        wp(0.0, 60.0),
    ];
    for (seq, item) in items.iter_mut().enumerate() {
        item.seq = seq as u16;
    }
    Mission::new(items).expect("a valid mission")
}

/// What the ground station heard, kept while it waits for answers.
#[derive(Default)]
struct Heard {
    reached: Vec<u16>,
    position: Option<GLOBAL_POSITION_INT_DATA>,
    heartbeat: Option<(u32, MavModeFlag)>,
    /// The fastest ground speed reported, m/s.
    top_speed_mps: f64,
}

impl Heard {
    fn note(&mut self, msg: &MavMessage) {
        match msg {
            MavMessage::MISSION_ITEM_REACHED(r) => self.reached.push(r.seq),
            MavMessage::GLOBAL_POSITION_INT(g) => {
                let speed = f64::from(g.vx).hypot(f64::from(g.vy)) / 100.0;
                self.top_speed_mps = self.top_speed_mps.max(speed);
                self.position = Some(g.clone());
            }
            MavMessage::HEARTBEAT(h) => self.heartbeat = Some((h.custom_mode, h.base_mode)),
            _ => {}
        }
    }

    /// Metres east and north of the mission's home, and up, of the last position heard.
    fn local(&self) -> [f64; 3] {
        let g = self.position.as_ref().expect("a position was heard");
        let p = frame().to_enu(&Geodetic {
            lat_deg: e7_to_deg(g.lat),
            lon_deg: e7_to_deg(g.lon),
            alt_m: f64::from(HOME.alt_amsl_m),
        });
        [p[0], p[1], f64::from(g.relative_alt) / 1000.0]
    }
}

/// Sends a command and returns its COMMAND_ACK's result, noting everything else heard.
async fn command(
    link: &mut Connection,
    heard: &mut Heard,
    command: MavCmd,
    p: [f32; 7],
) -> MavResult {
    let msg = command_long(VEHICLE, command, p);
    link.send(Some(VEHICLE), &msg).await.expect("sent");
    for _ in 0..10_000 {
        let frame = link.recv().await.expect("the link stays up");
        match &frame.msg {
            MavMessage::COMMAND_ACK(a) if a.command == command => return a.result,
            other => heard.note(other),
        }
    }
    panic!("no COMMAND_ACK for {command:?}");
}

/// Repeats a command until it is accepted, up to `tries` times, 50 ms apart; returns how
/// many times it was refused.
async fn until_accepted(
    link: &mut Connection,
    heard: &mut Heard,
    cmd: MavCmd,
    p: [f32; 7],
    tries: u32,
) -> u32 {
    for refused in 0..tries {
        match command(link, heard, cmd, p).await {
            MavResult::MAV_RESULT_ACCEPTED => return refused,
            _ => tokio::time::sleep(Duration::from_millis(50)).await,
        }
    }
    panic!("{cmd:?} refused {tries} times");
}

/// Reads until `done` holds, at most `frames` frames.
async fn until(
    link: &mut Connection,
    heard: &mut Heard,
    frames: u32,
    done: impl Fn(&Heard) -> bool,
) {
    for _ in 0..frames {
        if done(heard) {
            return;
        }
        let frame = link.recv().await.expect("the link stays up");
        heard.note(&frame.msg);
    }
    assert!(done(heard), "not reached within {frames} frames");
}

/// Uploads the mission to the flying mock at `addr`, then GUIDED, arm (each retried while
/// refused), take-off to 10 m, AUTO, and waits for the last waypoint: what was heard, and
/// how many times GUIDED and arming were refused.
async fn fly(addr: std::net::SocketAddr) -> (Heard, u32) {
    let mut gcs = attach(addr, Settings::default(), Autopilot::ArduPilot).await;
    gcs.upload(&mission(), true, &mut |_| {}, &never_cancel())
        .await
        .expect("the upload verifies");
    let link = &mut gcs.connection;
    let mut heard = Heard::default();
    let every_100_ms = [33.0, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let interval = command(
        link,
        &mut heard,
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        every_100_ms,
    )
    .await;
    assert_eq!(interval, MavResult::MAV_RESULT_ACCEPTED);
    let guided = [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut refused =
        until_accepted(link, &mut heard, MavCmd::MAV_CMD_DO_SET_MODE, guided, 400).await;
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    refused += until_accepted(
        link,
        &mut heard,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        arm,
        200,
    )
    .await;
    let takeoff = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0];
    let result = command(link, &mut heard, MavCmd::MAV_CMD_NAV_TAKEOFF, takeoff).await;
    assert_eq!(result, MavResult::MAV_RESULT_ACCEPTED);
    until(link, &mut heard, 20_000, |h| {
        h.position.is_some() && h.local()[2] > 9.9
    })
    .await;
    let start = heard.local();
    assert!(
        start[0].hypot(start[1]) < 0.05,
        "took off at the mission's home: {start:?}"
    );
    let auto = [1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let result = command(link, &mut heard, MavCmd::MAV_CMD_DO_SET_MODE, auto).await;
    assert_eq!(result, MavResult::MAV_RESULT_ACCEPTED);
    until(link, &mut heard, 100_000, |h| h.reached.contains(&5)).await;
    assert_eq!(heard.reached, [1, 3, 4, 5]);
    heard.heartbeat = None;
    until(link, &mut heard, 1000, |h| h.heartbeat.is_some()).await;
    let (custom_mode, base_mode) = heard.heartbeat.expect("heard");
    assert_eq!(custom_mode, 3, "AUTO");
    assert!(base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
    until(link, &mut heard, 100_000, |h| {
        let p = h.local();
        p[0].hypot(p[1] - 60.0) < 0.05
    })
    .await;
    (heard, refused)
}

#[tokio::test]
async fn the_flying_mock_flies_an_uploaded_mission_in_auto_over_udp() {
    bounded(60, async {
        let autopilot = Config::default();
        let mock = mock::start(MockConfig {
            listen: Address::UdpIn {
                host: "127.0.0.1".into(),
                port: 0,
            },
            fly: Some(Flying {
                // The fix a simulated minute (0.6 s of wall time) after start: well after
                // the upload, so the first GUIDED is refused.
                vehicle: SimConfig {
                    gps_fix_after: Duration::from_secs(60),
                    ..SimConfig::new(Autopilot::ArduPilot, autopilot.home)
                },
                time_scale: 100.0,
            }),
            autopilot,
            version: MavlinkVersion::V2,
            faults: Faults::default(),
            signing: None,
            signing_link_id: 0,
            setup_signing: true,
        })
        .await
        .expect("the mock starts on 127.0.0.1:0");
        let wall = Instant::now();
        let (heard, refused) = fly(mock.local_addr()).await;
        assert!(
            refused > 0,
            "GUIDED and arming are refused until the simulated GPS fix"
        );
        assert_eq!(
            mock.mission(MISSION)[0].x,
            HOME.lat_e7,
            "home is the mission's"
        );
        assert!(
            (heard.top_speed_mps - 8.0).abs() < 0.05,
            "{}",
            heard.top_speed_mps
        );
        // time_boot_ms is simulated time: it ran well ahead of the wall clock.
        let boot_s = f64::from(heard.position.as_ref().expect("heard").time_boot_ms) / 1000.0;
        assert!(
            boot_s > 10.0 * wall.elapsed().as_secs_f64(),
            "{boot_s} s simulated"
        );
        let vehicle = mock.vehicle().expect("flying");
        assert!(vehicle.is_armed());
        mock.stop().await.expect("the mock stops cleanly");
    })
    .await;
}

#[tokio::test]
async fn the_mock_binary_flies_with_its_fault_flags() {
    bounded(60, async {
        let flags = [
            "--fly",
            "--time-scale",
            "50",
            "--speed-scale",
            "1.1",
            "--gps-fix-s",
            "0",
        ];
        let mock = MockProcess::start(&flags);
        let addr = mock
            .url()
            .trim_start_matches("udpout:")
            .parse()
            .expect("an address");
        let (heard, refused) = fly(addr).await;
        assert_eq!(refused, 0, "the GPS has its fix at once");
        // The mission's 8 m/s, flown 1.1 times as fast.
        assert!(
            (heard.top_speed_mps - 8.8).abs() < 0.05,
            "{}",
            heard.top_speed_mps
        );
    })
    .await;
}

#[test]
fn the_fault_flags_need_fly_and_name_bad_values() {
    for (args, expected) in [
        (vec!["mock", "--speed-scale", "0.9"], "--fly"),
        (vec!["mock", "--fly", "--time-scale", "0"], "a number > 0"),
        (vec!["mock", "--fly", "--gps-noise-m", "-1"], "-1"),
    ] {
        let (code, _, err) = mavplan(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}
