//! The flight's failures against the flying mock ([`super::flying`]'s harness): far from
//! the take-off point, the pilot never starting, a start refused before the GPS fix,
//! AUTO refused, speed commands rejected, telemetry stopping, Ctrl-C.

use std::time::Duration;

use mavlink::dialects::common::MavCmd;

use super::flying::{faults, fly, Faults, Run};
use crate::fly::flight::{FlyError, How};
use crate::fly::Mode;
use crate::mission::Autopilot;
use crate::mock::sim_vehicle;

#[test]
fn a_vehicle_away_from_the_takeoff_point_is_not_armed() {
    let flown = fly(Run {
        offset_m: [30.0, -40.0],
        ..Run::new(How::Pace, Faults::default())
    });
    let Err(FlyError::FarFromTakeoff { distance_m, .. }) = flown.outcome else {
        panic!("{:?}", flown.outcome);
    };
    assert!((distance_m - 50.0).abs() < 0.1, "{distance_m}");
    assert!(
        !flown.said.iter().any(|s| s.contains("arming")),
        "{:?}",
        flown.said
    );
}

#[test]
fn without_arm_it_waits_for_the_pilot_and_says_for_what() {
    let flown = fly(Run {
        arm: false,
        wait_s: 5,
        ..Run::new(How::Pace, Faults::default())
    });
    assert!(
        matches!(flown.outcome, Err(FlyError::NeverStarted { .. })),
        "{:?}",
        flown.outcome
    );
    assert!(flown.said[3].contains("switch to AUTO"), "{:?}", flown.said);
}

/// Before its GPS fix ArduCopter reports its position as 0°, 0°: the flight waits for a
/// real one (it once took it for the vehicle's and refused it as 4992 km from the take-off
/// point), and gives up after the wait. PX4 sends no position before it has one.
#[test]
fn the_flight_waits_for_the_fix_and_gives_up_after_the_wait() {
    let late_fix = Faults {
        gps_fix_after: Duration::from_secs(8),
        ..Faults::default()
    };
    let flown = fly(Run::new(How::Record, late_fix.clone()));
    assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
    assert_eq!(
        flown.said[0],
        "the vehicle has no position yet (GLOBAL_POSITION_INT at 0°, 0°: no GPS fix): \
         waiting up to 60 s for one"
    );
    let px4 = fly(Run {
        autopilot: Autopilot::Px4,
        ..Run::new(How::Record, late_fix.clone())
    });
    assert_eq!(px4.outcome, Ok(()), "{:?}", px4.said);
    let gave_up = fly(Run {
        wait_s: 4,
        ..Run::new(How::Record, late_fix)
    });
    assert!(
        matches!(gave_up.outcome, Err(FlyError::NoPosition { waited_s }) if waited_s >= 4.0),
        "{:?}",
        gave_up.outcome
    );
    assert!(!gave_up.armed, "{:?}", gave_up.said);
}

/// After the fix the pre-arm checks may still fail for a while: the mock refuses what the
/// autopilot refuses, ArduCopter GUIDED (FAILED, "PreArm: …"), PX4 arming
/// (TEMPORARILY_REJECTED). The flight asks again, and gives up after the wait.
#[test]
fn arming_is_retried_while_refused_and_given_up_after_the_wait() {
    let late_checks = Faults {
        prearm_delay: Duration::from_secs(5),
        ..Faults::default()
    };
    for (autopilot, refused) in [
        (
            Autopilot::ArduPilot,
            "switching to GUIDED: refused (PreArm: Mode change: Need Position Estimate)",
        ),
        (
            Autopilot::Px4,
            "arming: refused (Arming denied: no valid position estimate)",
        ),
    ] {
        let flown = fly(Run {
            autopilot,
            ..Run::new(How::Record, late_checks.clone())
        });
        assert_eq!(flown.outcome, Ok(()), "{autopilot:?}: {:?}", flown.said);
        assert!(
            flown.said.iter().any(|s| s.contains(refused)),
            "{autopilot:?}: {:?}",
            flown.said
        );
    }
    let guided = fly(Run {
        wait_s: 4,
        ..Run::new(How::Record, late_checks.clone())
    });
    assert!(
        matches!(&guided.outcome, Err(FlyError::Command { what, why })
            if what == "switching to GUIDED" && why.starts_with("refused for 4 s")),
        "{:?}",
        guided.outcome
    );
    let arming = fly(Run {
        wait_s: 4,
        autopilot: Autopilot::Px4,
        ..Run::new(How::Record, late_checks)
    });
    assert!(
        matches!(arming.outcome, Err(FlyError::ArmingRefused { .. })),
        "{:?}",
        arming.outcome
    );
}

#[test]
fn auto_refused_is_a_vehicle_failure() {
    let flown = fly(Run::new(
        How::Pace,
        Faults {
            denied_modes: vec![sim_vehicle::Mode::Auto],
            ..Faults::default()
        },
    ));
    let Err(FlyError::Command { what, why }) = &flown.outcome else {
        panic!("{:?}", flown.outcome);
    };
    assert!(
        what.contains("AUTO") && why.contains("MAV_RESULT 2"),
        "{what}: {why}"
    );
}

#[test]
fn rejected_speed_commands_are_counted_and_the_mission_flies_on() {
    let flown = fly(Run::new(
        How::Pace,
        Faults {
            denied: vec![MavCmd::MAV_CMD_DO_CHANGE_SPEED],
            ..faults(0.9, 0.0)
        },
    ));
    let c = flown.counts;
    assert!(
        c.speed_commands > 300 && c.rejected_commands == c.speed_commands,
        "{c:?}"
    );
    assert!(
        matches!(
            flown.outcome,
            Err(FlyError::SpeedRejected { result: 2, .. })
        ),
        "{:?}",
        flown.outcome
    );
    // Flown open loop, so late.
    assert!(flown.figures.unwrap().arrival_error_s.unwrap() > 5.0);
}

#[test]
fn telemetry_that_stops_ends_the_flight() {
    let flown = fly(Run {
        silent_at_s: Some(60.0),
        ..Run::new(How::Pace, Faults::default())
    });
    assert!(
        matches!(
            flown.outcome,
            Err(FlyError::TelemetryStopped {
                following: false,
                ..
            })
        ),
        "{:?}",
        flown.outcome
    );
}

#[test]
fn ctrl_c_stops_pacing_as_it_is_and_leaves_following_for_loiter() {
    let paced = fly(Run {
        cancel_at_s: Some(60.0),
        ..Run::new(How::Pace, Faults::default())
    });
    assert_eq!(paced.outcome, Err(FlyError::Interrupted));
    assert!(
        !paced.said.iter().any(|s| s.contains("LOITER")),
        "{:?}",
        paced.said
    );
    let followed = fly(Run {
        cancel_at_s: Some(60.0),
        ..Run::new(How::Follow, Faults::default())
    });
    assert_eq!(followed.outcome, Err(FlyError::Interrupted));
    assert_eq!(
        followed.said.last().map(String::as_str),
        Some("switching to LOITER")
    );
    assert_eq!(followed.final_mode, Mode::Loiter);
}
