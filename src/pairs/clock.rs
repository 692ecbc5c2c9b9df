//! One clock: a flight is judged on the clock it was flown on. A plan leaving q0 from rest
//! (`tests/data/field-rest/`: the field survey from rest to rest), flown paced against the flying mock's AUTO (ArduCopter's
//! S-curves from rest at WPNAV_JERK, PX4's at MPC_JERK_AUTO): the loop's causal time zero
//! catches the vehicle's true departure, and the clock that best fits the record is the
//! one flown.

use super::flying::{fly, Faults, Run};
use crate::convert::figures::{time_zero_s, Departure};
use crate::fly::flight::How;
use crate::mission::Autopilot;
use crate::plan::parse_plan_json;

const FIELD_REST: &str = include_str!("../../tests/data/field-rest/plan.json");

/// On both personas the loop's time zero (timed by the jerk parameter it read) is within
/// 0.2 s of the vehicle's true departure (the last simulated step it was still), the
/// record's best-fitting clock within 0.3 s of it, and flight.json's figures are on it;
/// issue 11's record time zero (the last moment within 0.3 m of rest) comes more than
/// 0.4 s after the departure on these jerk-limited starts, which is why the loop does not
/// use it.
#[test]
fn a_departure_from_rest_starts_the_clock_it_is_flown_on() {
    let loaded = parse_plan_json(FIELD_REST).unwrap();
    let q0 = loaded.trajectory()[0];
    for autopilot in [Autopilot::ArduPilot, Autopilot::Px4] {
        let flown = fly(Run {
            plan: FIELD_REST,
            autopilot,
            ..Run::new(How::Pace, Faults::default())
        });
        assert_eq!(flown.outcome, Ok(()), "{autopilot:?}: {:?}", flown.said);
        let t0 = flown.time_zero_s.unwrap();
        let departed = flown.departed_s.unwrap();
        let offset = flown.fitted_offset_s.unwrap();
        let f = flown.figures.unwrap();
        let record = time_zero_s(&flown.track, q0, Departure::FromRest).unwrap();
        eprintln!(
            "{autopilot:?}: time zero {t0:.3} s, departed {departed:.3} s ({:+.3}), record's \
             {record:.3} s ({:+.3}), fitted {offset:+.3} s; max {:.2} m, rms {:.2} m, path \
             {:.2} m, arrival {:+.3} s; {} speed commands",
            t0 - departed,
            record - departed,
            f.max_deviation_m,
            f.rms_deviation_m,
            f.path_deviation_m,
            f.arrival_error_s.unwrap(),
            flown.counts.speed_commands
        );
        assert!(
            (t0 - departed).abs() <= 0.2,
            "{autopilot:?}: time zero {t0:.3} s, departed {departed:.3} s"
        );
        assert!(offset.abs() <= 0.3, "{autopilot:?}: fitted {offset:+.3} s");
        assert_eq!(f.time_zero_s, t0, "judged on the clock flown");
        assert!(
            record - departed > 0.4,
            "{autopilot:?}: the record's {record:.3} s, departed {departed:.3} s"
        );
    }
}
