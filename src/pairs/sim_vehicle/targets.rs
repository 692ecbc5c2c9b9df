//! The simulated vehicle following position targets (GUIDED, OFFBOARD and its rules, local
//! NED), PX4's mission start, the telemetry's rate and noise, where a mission parks the
//! vehicle, and denied commands; on the harness of [`super`].

use super::*;

/// A position target (GLOBAL_INT, AMSL) at `p` (east, north) and 10 m above home, moving
/// at `v` east/north, as the flight's follow mode sends it.
fn target(p: [f64; 2], v: [f64; 2]) -> MavMessage {
    let frame = frame_at(SITL_HOME);
    let g = frame.to_geodetic([p[0], p[1], 0.0]);
    let setpoint = crate::fly::Setpoint {
        time_s: 0.0,
        place: crate::fly::Place::Global {
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
            alt_amsl_m: f64::from(SITL_HOME.alt_amsl_m) + 10.0,
        },
        velocity_ne_mps: [v[1], v[0]],
        acceleration_ne_mps2: [0.0; 2],
    };
    let to = Peer {
        system: 1,
        component: 1,
    };
    crate::link::command::message(
        &crate::fly::Command::Setpoint(setpoint),
        Some(Autopilot::ArduPilot),
        to,
    )
    .expect("a setpoint is always spelled")
}

/// Streams a target moving east at 4 m/s from (0, 20) at 10 Hz for `secs`, from `t0`,
/// each for `lead_s` after it is sent; returns the largest distance from where it is
/// over the last `settled` seconds.
fn stream(sim: &mut Sim, t0: f64, secs: f64, settled: f64, lead_s: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let end = sim.t() + secs;
    while sim.t() < end - 1e-9 {
        let t = sim.t() - t0 + lead_s;
        let at = |t: f64| [4.0 * t, 20.0];
        sim.send(target(at(t), [4.0, 0.0]));
        for _ in 0..10 {
            sim.run(STEP.as_secs_f64());
            if sim.t() > end - settled {
                let p = sim.v.position_m();
                worst = worst.max((p[0] - at(sim.t() - t0)[0]).hypot(p[1] - 20.0));
            }
        }
    }
    worst
}

#[test]
fn guided_follows_a_moving_position_target_and_converges_on_it() {
    let mut sim = Sim::ardupilot();
    sim.guided_takeoff(10.0);
    let t0 = sim.t();
    let worst = stream(&mut sim, t0, 40.0, 10.0, 0.0);
    assert!(worst < 0.05, "{worst}");
    let v = sim.v.velocity_mps();
    assert!((v[0] - 4.0).abs() < 0.01 && v[1].abs() < 0.01, "{v:?}");
    // Its acceleration never exceeded the vehicle model's.
    let a = Vehicle::ARDUCOPTER.brake_mps2;
    let speeds: Vec<f64> = sim
        .log
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::GLOBAL_POSITION_INT(g) => Some(f64::from(g.vy) / 100.0),
            _ => None,
        })
        .collect();
    assert!(speeds
        .windows(2)
        .all(|w| (w[1] - w[0]).abs() <= a * 1.0 + 0.02));
}

#[test]
fn offboard_is_refused_without_targets_and_a_stalled_stream_drops_to_hold() {
    let mut sim = Sim::px4();
    sim.run(3.5);
    assert_eq!(sim.arm(), MavResult::MAV_RESULT_ACCEPTED);
    let takeoff = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_NAV_TAKEOFF, takeoff),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(sim.v.mode(), Mode::Takeoff);
    assert!(
        sim.run_until(30.0, |v| v.mode() == Mode::Loiter),
        "AUTO.LOITER after take-off"
    );
    assert_eq!(
        sim.set_mode(6.0, 0.0),
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
    );
    assert_eq!(sim.v.mode(), Mode::Loiter);
    let t0 = sim.t();
    stream(&mut sim, t0, 1.0, 0.0, 0.05);
    assert_eq!(sim.set_mode(6.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(sim.v.status().custom_mode, 6 << 16, "OFFBOARD");
    // PX4 holds each target as sent: stamped half a period ahead, the vehicle is within
    // half a period's travel (0.2 m) of where the target is now.
    let worst = stream(&mut sim, t0, 40.0, 10.0, 0.05);
    assert!(worst < 0.22, "{worst}");
    sim.run(0.9);
    assert_eq!(sim.v.mode(), Mode::Offboard);
    sim.run(0.3);
    assert_eq!(sim.v.mode(), Mode::Loiter, "HOLD once the stream stalls");
    assert_eq!(sim.v.status().custom_mode, (4 << 16) | (3 << 24));
}

#[test]
fn px4_mission_start_takes_off_flies_and_holds_at_the_end() {
    let mut sim = Sim::px4();
    let points = [[40.0, 0.0], [40.0, 30.0]];
    sim.v.set_mission(&mission(Autopilot::Px4, 5.0, &points));
    sim.run(3.5);
    assert_eq!(sim.arm(), MavResult::MAV_RESULT_ACCEPTED);
    let start = [0.0; 7];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_MISSION_START, start),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        sim.v.status().custom_mode,
        (4 << 16) | (4 << 24),
        "AUTO.MISSION"
    );
    assert!(
        sim.run_until(120.0, |v| v.mode() == Mode::Loiter),
        "HOLD at the end"
    );
    let seqs: Vec<u16> = sim.reached().iter().map(|r| r.1).collect();
    assert_eq!(seqs, [0, 2, 3]);
    assert!(near(sim.v.position_m(), [40.0, 30.0], 0.05));
}

#[test]
fn position_reports_come_at_the_requested_interval_of_simulated_time() {
    let mut sim = Sim::ardupilot();
    let every_100_ms = [33.0, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, every_100_ms),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let from = sim.log.len();
    sim.run(2.0);
    let times: Vec<u32> = sim.log[from..]
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::GLOBAL_POSITION_INT(g) => Some(g.time_boot_ms),
            _ => None,
        })
        .collect();
    assert_eq!(times.len(), 20, "{times:?}");
    assert!(times.windows(2).all(|w| w[1] - w[0] == 100), "{times:?}");
    let off = [33.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    sim.command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, off);
    let from = sim.log.len();
    sim.run(2.0);
    assert!(!sim.log[from..]
        .iter()
        .any(|(_, m)| matches!(m, MavMessage::GLOBAL_POSITION_INT(_))));
}

#[test]
fn a_mission_moves_a_parked_vehicle_to_its_home_unless_told_to_stay() {
    let mut items = mission(Autopilot::ArduPilot, 5.0, &[[10.0, 0.0]]);
    let elsewhere = Home {
        lat_e7: SITL_HOME.lat_e7 + 10_000,
        ..SITL_HOME
    };
    items[0] = MissionItem {
        seq: 0,
        ..elsewhere.item()
    };
    let mut sim = Sim::ardupilot();
    sim.v.set_mission(&items);
    assert_eq!(sim.v.home(), elsewhere);
    let mut stays = Sim::new(SimConfig {
        stay_at_home: true,
        ..SimConfig::new(Autopilot::ArduPilot, SITL_HOME)
    });
    stays.v.set_mission(&items);
    assert_eq!(stays.v.home(), SITL_HOME);
}

#[test]
fn a_local_ned_target_is_flown_to_and_land_comes_down_and_disarms() {
    let mut sim = Sim::ardupilot();
    sim.guided_takeoff(10.0);
    let target = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: 0,
        x: 30.0,
        y: -20.0,
        z: -12.0,
        // Position only.
        type_mask: PositionTargetTypemask::from_bits_truncate(0x1F8 | 0xC00),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        ..SET_POSITION_TARGET_LOCAL_NED_DATA::DEFAULT
    });
    sim.send(target);
    sim.run(30.0);
    let p = sim.v.position_m();
    // North 30, east -20 on ArduPilot's sphere from the origin (home), 12 m up.
    let home = frame_at(SITL_HOME);
    let at = home.to_enu(&crate::geo::ardupilot_offset(
        &home.origin(),
        [30.0, -20.0, -12.0],
    ));
    let want = [at[0], at[1]];
    assert!(near(p, want, 0.01) && (p[2] - 12.0).abs() < 0.01, "{p:?}");
    assert!(near(p, [-20.0, 30.0], 0.15), "{p:?}");
    let land = [0.0; 7];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_NAV_LAND, land),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert!(
        sim.run_until(30.0, |v| !v.is_armed()),
        "landed and disarmed"
    );
    let p = sim.v.position_m();
    assert!(near(p, want, 0.01) && p[2] == 0.0, "{p:?}");
    assert_eq!(sim.v.mode(), Mode::Land);
}

#[test]
fn reported_positions_carry_the_seeded_gps_noise_once_there_is_a_fix() {
    let noisy = |seed| {
        let mut sim = Sim::new(SimConfig {
            gps_noise_m: 0.5,
            seed,
            position_interval: Some(Duration::from_millis(100)),
            ..SimConfig::new(Autopilot::ArduPilot, SITL_HOME)
        });
        sim.run(203.0);
        sim.log
            .iter()
            .filter_map(|(t, m)| match m {
                MavMessage::GLOBAL_POSITION_INT(g) => Some((*t, g.lat, g.lon)),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    let a = noisy(3);
    assert_eq!(a, noisy(3));
    let (before, after): (Vec<&(f64, i32, i32)>, Vec<_>) = a.iter().partition(|s| s.0 < 3.0);
    let frame = frame_at(SITL_HOME);
    // Before the fix, ArduCopter's unset location.
    assert!(!before.is_empty() && before.iter().all(|s| s.1 == 0 && s.2 == 0));
    let after: Vec<[f64; 2]> = after
        .iter()
        .map(|&&(_, lat, lon)| {
            let p = frame.to_enu(&Geodetic {
                lat_deg: e7_to_deg(lat),
                lon_deg: e7_to_deg(lon),
                alt_m: 584.0,
            });
            [p[0], p[1]]
        })
        .collect();
    // The vehicle is parked at home: the spread is the noise's (degE7 rounding is ~1 cm).
    let n = after.len() as f64;
    let sd = (after.iter().map(|s| s[0] * s[0] + s[1] * s[1]).sum::<f64>() / (2.0 * n)).sqrt();
    assert!(n > 1900.0 && (sd - 0.5).abs() < 0.03, "{n} {sd}");
}

#[test]
fn a_denied_command_or_mode_is_denied_whatever_the_state() {
    let mut sim = Sim::new(SimConfig {
        denied: vec![MavCmd::MAV_CMD_DO_CHANGE_SPEED],
        denied_modes: vec![Mode::Loiter],
        ..SimConfig::new(Autopilot::ArduPilot, SITL_HOME)
    });
    sim.v
        .set_mission(&mission(Autopilot::ArduPilot, 4.0, &[[400.0, 0.0]]));
    sim.guided_takeoff(10.0);
    assert_eq!(sim.set_mode(5.0, 0.0), MavResult::MAV_RESULT_DENIED);
    assert_eq!(sim.v.mode(), Mode::Guided);
    assert_eq!(sim.set_mode(3.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    sim.run(15.0);
    let speed = [1.0, 8.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        sim.command(MavCmd::MAV_CMD_DO_CHANGE_SPEED, speed),
        MavResult::MAV_RESULT_DENIED
    );
    sim.run(10.0);
    assert!(
        (sim.v.velocity_mps()[0] - 4.0).abs() < 0.01,
        "the mission's speed"
    );
}

/// A LOCAL_NED target at `ned` from the EKF origin, with velocity `v_ne` and acceleration
/// `a_ne` (north, east), the acceleration used unless `ignore_acceleration`.
fn local(ned: [f32; 3], v_ne: [f32; 2], a_ne: [f32; 2], ignore_acceleration: bool) -> MavMessage {
    let mask = if ignore_acceleration {
        0x1C0 | 0xC00
    } else {
        0xC00
    };
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        x: ned[0],
        y: ned[1],
        z: ned[2],
        vx: v_ne[0],
        vy: v_ne[1],
        afx: a_ne[0],
        afy: a_ne[1],
        type_mask: PositionTargetTypemask::from_bits_truncate(mask),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        ..SET_POSITION_TARGET_LOCAL_NED_DATA::DEFAULT
    })
}

/// GPS_GLOBAL_ORIGIN messages sent since log entry `from`.
fn origins(sim: &Sim, from: usize) -> Vec<(i32, i32, i32)> {
    sim.log[from..]
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::GPS_GLOBAL_ORIGIN(o) => Some((o.latitude, o.longitude, o.altitude)),
            _ => None,
        })
        .collect()
}

const REQUEST_ORIGIN: [f32; 7] = [49.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

#[test]
fn the_ekf_origin_is_sent_on_request_once_set_and_as_each_persona_answers_without() {
    let mut sim = Sim::ardupilot();
    let ask = |sim: &mut Sim| {
        let from = sim.log.len();
        let result = sim.command(MavCmd::MAV_CMD_REQUEST_MESSAGE, REQUEST_ORIGIN);
        (result, origins(sim, from))
    };
    // Before the GPS fix ArduCopter has none: accepted, nothing sent.
    assert_eq!(ask(&mut sim), (MavResult::MAV_RESULT_ACCEPTED, vec![]));
    sim.run(3.5);
    let home = (SITL_HOME.lat_e7, SITL_HOME.lon_e7, 584_000);
    assert_eq!(ask(&mut sim), (MavResult::MAV_RESULT_ACCEPTED, vec![home]));
    for (autopilot, result) in [
        (Autopilot::ArduPilot, MavResult::MAV_RESULT_ACCEPTED),
        (Autopilot::Px4, MavResult::MAV_RESULT_DENIED),
    ] {
        let mut unset = Sim::new(SimConfig {
            ekf_origin: EkfOrigin::Unset,
            ..SimConfig::new(autopilot, SITL_HOME)
        });
        unset.run(3.5);
        assert_eq!(ask(&mut unset), (result, vec![]), "{autopilot:?}");
    }
}

#[test]
fn local_ned_targets_are_relative_to_the_ekf_origin_and_their_acceleration_is_flown() {
    // An origin 1e-4° (11.1 m) south and west of home, 2 m lower.
    let origin = Home {
        lat_e7: SITL_HOME.lat_e7 - 1_000,
        lon_e7: SITL_HOME.lon_e7 - 1_000,
        alt_amsl_m: SITL_HOME.alt_amsl_m - 2.0,
    };
    let run = |ignore_acceleration: bool| {
        let mut sim = Sim::new(SimConfig {
            ekf_origin: EkfOrigin::At(origin),
            ..SimConfig::new(Autopilot::ArduPilot, SITL_HOME)
        });
        sim.guided_takeoff(10.0);
        let from = sim.log.len();
        sim.command(MavCmd::MAV_CMD_REQUEST_MESSAGE, REQUEST_ORIGIN);
        let sent = origins(&sim, from);
        assert_eq!(sent, [(origin.lat_e7, origin.lon_e7, 582_000)]);
        // Home as the origin sees it, on ArduPilot's sphere: 10 m up over home is 12 m
        // above the origin.
        let home = frame_at(SITL_HOME).origin();
        let ned = crate::geo::ardupilot_ned_m(&frame_at(origin).origin(), &home);
        let over_home = [ned[0] as f32, ned[1] as f32, -12.0];
        sim.send(local(over_home, [0.0; 2], [0.0; 2], true));
        sim.run(20.0);
        let p = sim.v.position_m();
        assert!(
            near(p, [0.0, 0.0], 0.01) && (p[2] - 10.0).abs() < 0.01,
            "{p:?}"
        );
        // One target at rest there accelerating east at 1 m/s²: ArduCopter moves it on,
        // its acceleration reached through PSC_JERK_XY's ramp (5 m/s³: 0.2 s) and the
        // drag learnt by the velocity loop.
        sim.send(local(over_home, [0.0; 2], [0.0, 1.0], ignore_acceleration));
        sim.run(2.0);
        (sim.v.position_m(), sim.v.velocity_mps())
    };
    let (p, v) = run(false);
    assert!(
        near(p, [2.0, 0.0], 0.1) && (v[0] - 2.0).abs() < 0.05,
        "{p:?} {v:?}"
    );
    let (p, v) = run(true);
    assert!(
        near(p, [0.0, 0.0], 0.01) && v[0].abs() < 0.01,
        "{p:?} {v:?}"
    );
}
