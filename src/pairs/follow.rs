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
        // PX4 SIH's drag (SIH_KDV 1 N/(m/s) on 1 kg), which the velocity loop's integral
        // (MPC_XY_VEL_I_ACC 0.4 /s²) learns slowly, leaves the vehicle about 0.6 m behind
        // at q0 after the run-up's acceleration; within centimetres after.
        let (max_m, rms_m) = match autopilot {
            Autopilot::ArduPilot => (0.1, 0.1),
            Autopilot::Px4 => (0.8, 0.15),
        };
        assert!(f.max_deviation_m <= max_m, "{case}: {f:?}");
        assert!(f.rms_deviation_m <= rms_m, "{case}: {f:?}");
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
    assert_eq!(
        flown.outcome,
        Err(FlyError::NoOrigin {
            asks: 5,
            refused: None
        }),
        "{:?}",
        flown.said
    );
    assert!(!flown.armed, "{:?}", flown.said);
    let text = flown.outcome.unwrap_err().to_string();
    assert!(
        text.contains("GPS_GLOBAL_ORIGIN") && text.contains("no origin, no follow"),
        "{text}"
    );
}
