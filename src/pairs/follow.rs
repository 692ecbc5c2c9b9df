//! Following (`--follow`) against the flying mock's vehicle on simulated time: the
//! reference streamed as LOCAL_NED from the EKF origin (ArduCopter) or GLOBAL_INT (PX4)
//! with its acceleration, kept within a few centimetres; no EKF origin, no follow.

use super::flying::{fly, Faults, Run};
use crate::fly::flight::{FlyError, How};
use crate::mission::{Autopilot, Home};
use crate::mock::sim_vehicle::EkfOrigin;

#[test]
fn following_keeps_within_a_few_centimetres_on_each_autopilots_frame() {
    // ArduCopter's EKF origin need not be home: 1e-4° south-west of the field's origin
    // (home is the take-off point, 6 m west of that), 3 m lower.
    let origin = Home {
        lat_e7: 518_083_400,
        lon_e7: -3_726_900,
        alt_amsl_m: 125.0,
    };
    for (autopilot, ekf_origin) in [
        (Autopilot::ArduPilot, EkfOrigin::Home),
        (Autopilot::ArduPilot, EkfOrigin::At(origin)),
        (Autopilot::Px4, EkfOrigin::Unset),
    ] {
        let flown = fly(Run {
            autopilot,
            ..Run::new(
                How::Follow,
                Faults {
                    ekf_origin,
                    ..Faults::default()
                },
            )
        });
        let case = format!("{autopilot:?}, origin {ekf_origin:?}");
        assert_eq!(flown.outcome, Ok(()), "{case}: {:?}", flown.said);
        let f = flown.figures.unwrap();
        assert!(f.max_deviation_m <= 0.1, "{case}: {f:?}");
        assert!(f.arrival_error_s.unwrap().abs() <= 0.1, "{case}: {f:?}");
        // The stream's clock is the one that fits the record.
        let offset = flown.fitted_offset_s.unwrap();
        assert!(offset.abs() <= 0.1, "{case}: fitted {offset:+.3} s");
        let asked_origin = flown.said.iter().any(|s| s.contains("GPS_GLOBAL_ORIGIN"));
        assert_eq!(
            asked_origin,
            autopilot == Autopilot::ArduPilot,
            "{case}: {:?}",
            flown.said
        );
    }
}

#[test]
fn no_ekf_origin_no_follow_and_nothing_armed() {
    let flown = fly(Run::new(
        How::Follow,
        Faults {
            ekf_origin: EkfOrigin::Unset,
            ..Faults::default()
        },
    ));
    // Asked every 1.5 s for the whole wait (60 s here), as arming is.
    assert!(
        matches!(
            flown.outcome,
            Err(FlyError::NoOrigin {
                asks: 40..=42,
                refused: None
            })
        ),
        "{:?}: {:?}",
        flown.outcome,
        flown.said
    );
    assert!(!flown.armed, "{:?}", flown.said);
    let text = flown.outcome.unwrap_err().to_string();
    assert!(
        text.contains("GPS_GLOBAL_ORIGIN") && text.contains("no origin, no follow"),
        "{text}"
    );
}

/// ArduCopter's EKF sets its origin only once it uses GPS, which in real time comes tens of
/// seconds after the first fix (SITL at `--speedup 1`: more than the 7.5 s the origin was
/// once asked for). The flight keeps asking, says so once, and follows when it comes.
#[test]
fn an_ekf_origin_that_comes_late_is_waited_for() {
    let flown = fly(Run::new(
        How::Follow,
        Faults {
            ekf_origin: EkfOrigin::Late(std::time::Duration::from_secs(30)),
            ..Faults::default()
        },
    ));
    assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
    let waits: Vec<&String> = flown
        .said
        .iter()
        .filter(|s| s.starts_with("no EKF origin yet"))
        .collect();
    assert_eq!(waits.len(), 1, "{:?}", flown.said);
    let f = flown.figures.unwrap();
    assert!(f.max_deviation_m <= 0.1, "{f:?}");
}
