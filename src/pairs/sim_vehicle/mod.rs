//! The simulated vehicle on simulated time, driven by the flight's commands: arming
//! against the GPS fix, take-off, AUTO against the converter's replay, speed commands and
//! the speed fault; position targets, OFFBOARD's rules, the telemetry's rate and the rest
//! in [`targets`]. One test per behaviour, all on the one harness at the top.

use std::time::Duration;

use mavlink::dialects::common::{
    MavCmd, MavFrame, MavMessage, MavMissionType, MavModeFlag, MavResult, MavState, MissionState,
    PositionTargetTypemask, SET_POSITION_TARGET_LOCAL_NED_DATA,
};

use crate::convert::vehicle::Vehicle;
use crate::geo::{deg_to_e7, e7_to_deg, Geodetic};
use crate::link::command::command_long;
use crate::mission::{Autopilot, Home, MissionItem, FRAME_RELATIVE_ALT_INT};
use crate::mock::server::SITL_HOME;
use crate::mock::sim_vehicle::*;
use crate::wire::protocol::Peer;

mod targets;

const GCS: Peer = Peer::GROUND_STATION;

/// A vehicle, its simulated time, and everything it sent with the time it was sent.
struct Sim {
    v: SimVehicle,
    log: Vec<(f64, MavMessage)>,
}

impl Sim {
    fn new(config: SimConfig) -> Self {
        Self {
            v: SimVehicle::new(config),
            log: Vec::new(),
        }
    }

    fn ardupilot() -> Self {
        Self::new(SimConfig::new(Autopilot::ArduPilot, SITL_HOME))
    }

    fn px4() -> Self {
        Self::new(SimConfig::new(Autopilot::Px4, SITL_HOME))
    }

    fn t(&self) -> f64 {
        self.v.time().as_secs_f64()
    }

    fn drain(&mut self) {
        let t = self.t();
        while let Some(out) = self.v.poll_transmit() {
            self.log.push((t, out.msg));
        }
    }

    fn send(&mut self, msg: MavMessage) {
        let now = self.v.time();
        self.v.handle_message(GCS, &msg, now);
        self.drain();
    }

    /// Sends a COMMAND_LONG and returns its COMMAND_ACK's result.
    fn command(&mut self, command: MavCmd, p: [f32; 7]) -> MavResult {
        let from = self.log.len();
        self.send(command_long(self.v.config.me, command, p));
        let acks: Vec<_> = self.log[from..]
            .iter()
            .filter_map(|(_, m)| match m {
                MavMessage::COMMAND_ACK(a) if a.command == command => Some(a.result),
                _ => None,
            })
            .collect();
        assert_eq!(acks.len(), 1, "one COMMAND_ACK for {command:?}");
        acks[0]
    }

    fn set_mode(&mut self, main: f32, sub: f32) -> MavResult {
        self.command(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, main, sub, 0.0, 0.0, 0.0, 0.0],
        )
    }

    fn arm(&mut self) -> MavResult {
        self.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    /// Flies on `secs` simulated seconds.
    fn run(&mut self, secs: f64) {
        let end = self.v.time() + Duration::from_secs_f64(secs);
        while self.v.time() < end {
            let next = self.v.time() + STEP;
            self.v.advance_to(next);
            self.drain();
        }
    }

    /// Flies on until `done` holds, at most `max_s` simulated seconds; true if it held.
    fn run_until(&mut self, max_s: f64, done: impl Fn(&SimVehicle) -> bool) -> bool {
        let end = self.t() + max_s;
        while self.t() < end {
            if done(&self.v) {
                return true;
            }
            self.run(STEP.as_secs_f64());
        }
        done(&self.v)
    }

    /// MISSION_ITEM_REACHED seqs with their times.
    fn reached(&self) -> Vec<(f64, u16)> {
        self.log
            .iter()
            .filter_map(|(t, m)| match m {
                MavMessage::MISSION_ITEM_REACHED(r) => Some((*t, r.seq)),
                _ => None,
            })
            .collect()
    }

    /// GUIDED, armed once the GPS has its fix, and climbed to `alt` m (ArduCopter).
    fn guided_takeoff(&mut self, alt: f32) {
        self.run(3.5);
        assert_eq!(self.set_mode(4.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(self.arm(), MavResult::MAV_RESULT_ACCEPTED);
        let takeoff = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt];
        let result = self.command(MavCmd::MAV_CMD_NAV_TAKEOFF, takeoff);
        assert_eq!(result, MavResult::MAV_RESULT_ACCEPTED);
        let up = f64::from(alt) - 0.1;
        assert!(self.run_until(60.0, |v| v.position_m()[2] >= up), "climbed");
    }
}

/// A mission as the converter writes it for `autopilot`: (home row,) take-off to 10 m, a
/// ground speed of `speed`, then waypoints at `points` (metres east and north of home).
fn mission(autopilot: Autopilot, speed: f32, points: &[[f64; 2]]) -> Vec<MissionItem> {
    let frame = frame_at(SITL_HOME);
    let at = |p: [f64; 2]| {
        let g = frame.to_geodetic([p[0], p[1], 10.0]);
        (deg_to_e7(g.lat_deg), deg_to_e7(g.lon_deg), 10.0)
    };
    let nan = f32::NAN;
    let mut items = Vec::new();
    if autopilot == Autopilot::ArduPilot {
        items.push(SITL_HOME.item());
    }
    items.push(MissionItem::mission(
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        FRAME_RELATIVE_ALT_INT,
        [0.0, 0.0, 0.0, nan],
        at([0.0, 0.0]),
    ));
    items.push(MissionItem::mission(
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        MavFrame::MAV_FRAME_MISSION,
        [1.0, speed, -1.0, 0.0],
        (0, 0, 0.0),
    ));
    for p in points {
        items.push(MissionItem::mission(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            FRAME_RELATIVE_ALT_INT,
            [0.0, 0.0, 0.0, nan],
            at(*p),
        ));
    }
    for (seq, item) in items.iter_mut().enumerate() {
        item.seq = seq as u16;
        item.mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
    }
    items
}

fn near(a: [f64; 3], b: [f64; 2], within: f64) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) < within
}

#[test]
fn arming_is_refused_until_the_gps_fix_then_accepted() {
    let mut sim = Sim::ardupilot();
    sim.run(1.0);
    assert_eq!(sim.arm(), MavResult::MAV_RESULT_TEMPORARILY_REJECTED);
    assert!(!sim.v.is_armed());
    let said = sim.log.iter().any(|(_, m)| {
        matches!(m, MavMessage::STATUSTEXT(s) if s.text.to_str().unwrap_or("").contains("GPS"))
    });
    assert!(said, "the refusal says why");
    // GUIDED needs a position too.
    assert_eq!(sim.set_mode(4.0, 0.0), MavResult::MAV_RESULT_FAILED);
    sim.run(2.5);
    // AUTO needs a mission (ArduPilot's home row alone is none).
    sim.v.set_mission(&[SITL_HOME.item()]);
    assert_eq!(sim.set_mode(3.0, 0.0), MavResult::MAV_RESULT_FAILED);
    assert_eq!(sim.arm(), MavResult::MAV_RESULT_ACCEPTED);
    let status = sim.v.status();
    assert!(status
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
    assert_eq!(status.custom_mode, 0, "STABILIZE");
    assert_eq!(status.system_status, MavState::MAV_STATE_ACTIVE);
}

#[test]
fn guided_takeoff_reaches_its_altitude_and_holds_there() {
    let mut sim = Sim::ardupilot();
    sim.run(3.5);
    // Take-off needs GUIDED and the motors armed.
    let takeoff = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 15.0];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_NAV_TAKEOFF, takeoff),
        MavResult::MAV_RESULT_FAILED
    );
    sim.guided_takeoff(15.0);
    sim.run(5.0);
    let p = sim.v.position_m();
    assert!(
        (p[2] - 15.0).abs() < 0.1 && near(p, [0.0, 0.0], 0.01),
        "{p:?}"
    );
    assert_eq!(sim.v.mode(), Mode::Guided);
    let last = sim.log.iter().rev().find_map(|(_, m)| match m {
        MavMessage::GLOBAL_POSITION_INT(g) => Some(g.clone()),
        _ => None,
    });
    let g = last.expect("GLOBAL_POSITION_INT at its default rate");
    assert!((g.relative_alt - 15_000).abs() < 100, "{g:?}");
    assert!((g.alt - (584_000 + 15_000)).abs() < 100, "{g:?}");
}

/// Flies `points` in AUTO at `speed` with the speed fault `scale`: the flight's log and the
/// time its AUTO route started (the take-off item reached).
fn fly_auto(points: &[[f64; 2]], speed: f32, scale: f64) -> (Sim, f64) {
    let config = SimConfig {
        speed_scale: scale,
        ..SimConfig::new(Autopilot::ArduPilot, SITL_HOME)
    };
    let mut sim = Sim::new(config);
    sim.v
        .set_mission(&mission(Autopilot::ArduPilot, speed, points));
    sim.guided_takeoff(10.0);
    assert_eq!(sim.set_mode(3.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    let done = sim.run_until(600.0, |v| {
        v.status().mission_state == Some(MissionState::MISSION_STATE_COMPLETE)
    });
    assert!(done, "the mission ends");
    let start = sim.reached()[0].0;
    (sim, start)
}

#[test]
fn auto_flies_a_small_mission_to_its_end_reaching_each_item_in_order() {
    let points = [[60.0, 0.0], [60.0, 60.0], [0.0, 60.0]];
    let (sim, _) = fly_auto(&points, 5.0, 1.0);
    let seqs: Vec<u16> = sim.reached().iter().map(|r| r.1).collect();
    // The take-off (1), then the waypoints (3, 4, 5); the speed item (2) is no NAV item.
    assert_eq!(seqs, [1, 3, 4, 5]);
    assert!(near(sim.v.position_m(), [0.0, 60.0], 0.05));
    assert_eq!(sim.v.mode(), Mode::Auto, "ArduCopter stays in AUTO");
    assert_eq!(sim.v.current_seq(), 6);
}

#[test]
fn a_stop_the_braking_falls_short_of_is_still_reached() {
    // At 8.8 m/s, braking after the second corner ends 0.15 m short of the last waypoint;
    // the flyer crawls onto it instead of stopping there for good.
    let points = [[60.0, 0.0], [60.0, 60.0], [0.0, 60.0]];
    let (sim, start) = fly_auto(&points, 8.0, 1.1);
    assert!(near(sim.v.position_m(), [0.0, 60.0], 0.01));
    assert!(sim.t() - start < 60.0, "{}", sim.t() - start);
}

/// AUTO flies the firmware's S-curve from its parameters (WPNAV_ACCEL 2.5 m/s², WPNAV_JERK
/// 1 m/s³): a straight leg from rest to rest takes its length at the cruise speed plus
/// one jerk-limited ramp, and the speed fault scales the cruise.
#[test]
fn auto_flies_the_s_curve_of_its_parameters_and_the_speed_fault_scales_it() {
    let points = [[300.0, 0.0]];
    let v = Vehicle {
        accel_mps2: 2.5,
        jerk_mps3: 1.0,
        ..Vehicle::ARDUCOPTER
    };
    let mut times = Vec::new();
    for scale in [1.0, 0.8] {
        let (sim, start) = fly_auto(&points, 6.0, scale);
        let arrival = sim.reached().last().unwrap().0 - start;
        let cruise = 6.0 * scale;
        let expected = 300.0 / cruise + v.ramp_s(cruise, v.accel_mps2);
        // Within half a second: the tracker's easing and the crawl onto the stop.
        assert!((arrival - expected).abs() < 0.5, "{arrival} vs {expected}");
        times.push(arrival);
    }
    let ratio = times[1] / times[0];
    assert!((1.2..1.25).contains(&ratio), "{ratio}");
}

#[test]
fn a_speed_command_is_acked_and_flown_and_refused_where_arducopter_refuses_it() {
    let mut sim = Sim::ardupilot();
    sim.run(3.5);
    let speed = [1.0, 8.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_DO_CHANGE_SPEED, speed),
        MavResult::MAV_RESULT_FAILED,
        "not in STABILIZE"
    );
    sim.v
        .set_mission(&mission(Autopilot::ArduPilot, 4.0, &[[400.0, 0.0]]));
    sim.guided_takeoff(10.0);
    assert_eq!(sim.set_mode(3.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    sim.run(15.0);
    let before = sim.v.velocity_mps()[0];
    assert!((before - 4.0).abs() < 0.01, "{before}");
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_DO_CHANGE_SPEED, speed),
        MavResult::MAV_RESULT_ACCEPTED
    );
    // Taken in the leg's constant-speed segment, reached through the track filter's
    // 2.5 s time constant.
    sim.run(20.0);
    let after = sim.v.velocity_mps()[0];
    assert!((after - 8.0).abs() < 0.01, "{after}");
    let nonsense = [1.0, f32::NAN, -1.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_DO_CHANGE_SPEED, nonsense),
        MavResult::MAV_RESULT_DENIED
    );
    let unknown = [0.0; 7];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_DO_SET_SERVO, unknown),
        MavResult::MAV_RESULT_UNSUPPORTED
    );
    // Leaving AUTO pauses the mission.
    assert_eq!(sim.set_mode(5.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    let state = sim.v.status().mission_state;
    assert_eq!(state, Some(MissionState::MISSION_STATE_PAUSED));
}

/// The stored fence judged where the vehicle stands (home, on the ground), between two
/// inclusion circles of which it is inside one: ArduPilot must be inside every inclusion
/// zone (breached), PX4 inside one (not); ArduPilot streams FENCE_STATUS at the interval
/// asked only while its fence is enabled, and PX4 refuses the stream.
#[test]
fn the_fence_is_judged_as_each_autopilot_does_and_fence_status_streams_while_enabled() {
    use crate::geofence::{FenceCircle, Geofence, LatLon};
    let frame = frame_at(SITL_HOME);
    let circle = |east: f64| {
        let g = frame.to_geodetic([east, 0.0, 0.0]);
        FenceCircle {
            inclusion: true,
            center: LatLon {
                lat_e7: deg_to_e7(g.lat_deg),
                lon_e7: deg_to_e7(g.lon_deg),
            },
            radius_m: 10.0,
            name: None,
        }
    };
    let fence = Geofence {
        circles: vec![circle(0.0), circle(100.0)],
        ..Geofence::default()
    }
    .to_mission()
    .unwrap();
    let ask = [162.0, 500_000.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let statuses = |s: &Sim| -> Vec<(f64, u8, u16)> {
        s.log
            .iter()
            .filter_map(|(t, m)| match m {
                MavMessage::FENCE_STATUS(f) => Some((*t, f.breach_status, f.breach_count)),
                _ => None,
            })
            .collect()
    };
    let mut ap = Sim::ardupilot();
    ap.v.set_fence(fence.items());
    let interval = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
    assert_eq!(ap.command(interval, ask), MavResult::MAV_RESULT_ACCEPTED);
    ap.run(2.0);
    assert!(statuses(&ap).is_empty(), "FENCE_ENABLE 0: no FENCE_STATUS");
    let enable = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let result = ap.command(MavCmd::MAV_CMD_DO_FENCE_ENABLE, enable);
    assert_eq!(result, MavResult::MAV_RESULT_ACCEPTED);
    ap.run(2.0);
    let got = statuses(&ap);
    assert_eq!(got.len(), 4, "2 Hz for 2 s: {got:?}");
    assert!(got
        .iter()
        .all(|&(_, breached, count)| (breached, count) == (1, 1)));
    let mut px4 = Sim::px4();
    px4.v.set_fence(fence.items());
    assert_eq!(px4.command(interval, ask), MavResult::MAV_RESULT_DENIED);
    px4.run(2.0);
    let texts = px4
        .log
        .iter()
        .filter(|(_, m)| matches!(m, MavMessage::STATUSTEXT(t) if t.text.to_str().is_ok_and(|s| s.starts_with("Geofence"))))
        .count();
    assert_eq!(
        texts, 0,
        "inside one inclusion circle is inside PX4's fence"
    );
    // Outside both: PX4 says it once.
    let far = Geofence {
        circles: vec![circle(100.0)],
        ..Geofence::default()
    }
    .to_mission()
    .unwrap();
    px4.v.set_fence(far.items());
    px4.run(2.0);
    let said: Vec<_> = px4
        .log
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::STATUSTEXT(t) => t.text.to_str().ok().map(str::to_string),
            _ => None,
        })
        .collect();
    assert_eq!(said, ["Geofence: approaching or outside geofence"]);
}
