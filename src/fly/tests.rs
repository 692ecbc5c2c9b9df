//! The flight's pieces on the field mission. The flight itself is flown against the
//! flying mock's vehicle in [`crate::link::flying`]'s tests, through MAVLink.

use super::mission::{agree, MissionPlanError};
use crate::convert::{self, Options};
use crate::geo::LocalFrame;
use crate::mission::Mission;
use crate::plan::parse_plan_json;

const FIELD_PLAN: &str = include_str!("../../missions/field/plan.json");

/// The field plan's mission as the converter makes it with `options`, its frame, q0 and qF.
fn field_mission(options: &Options) -> (Mission, LocalFrame, [f64; 2], [f64; 2]) {
    let loaded = parse_plan_json(FIELD_PLAN).unwrap();
    let mission = convert::export(&loaded, None, options)
        .unwrap()
        .converted
        .mission;
    let frame = LocalFrame::new(loaded.scenario.origin.unwrap());
    let points = loaded.trajectory();
    (mission, frame, points[0], points[points.len() - 1])
}

#[test]
fn a_mission_that_does_not_end_at_qf_is_refused() {
    let (mission, frame, q0, qf) = field_mission(&Options::default());
    assert!(agree(&mission, &frame, q0, qf).is_ok());
    let elsewhere = [qf[0] + 1.5, qf[1]];
    let err = agree(&mission, &frame, q0, elsewhere).unwrap_err();
    assert!(
        matches!(err, MissionPlanError::Disagree { which: "last", distance_m, .. } if (distance_m - 1.5).abs() < 0.05),
        "{err}"
    );
    assert!(err.to_string().contains("qF"), "{err}");
}

#[test]
fn a_mission_taking_off_over_q0_starts_there() {
    // Without a run-up the converter takes off over q0, and the first waypoint is already
    // along the plan; the mission still starts at q0 (as a rest-to-rest plan's does).
    let (mission, frame, q0, qf) = field_mission(&Options {
        run_up: false,
        ..Options::default()
    });
    let agreed = agree(&mission, &frame, q0, qf).unwrap();
    assert!(
        crate::plane::dist(agreed.takeoff_m, q0) < 0.01,
        "{agreed:?}"
    );
    // A q0 that is neither the take-off point nor the first waypoint is refused.
    let elsewhere = [q0[0] - 3.0, q0[1]];
    let err = agree(&mission, &frame, elsewhere, qf).unwrap_err();
    assert!(
        matches!(err, MissionPlanError::Disagree { which: "first", .. }),
        "{err}"
    );
}
