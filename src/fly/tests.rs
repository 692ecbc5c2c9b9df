//! The flight's pieces on the field mission. The flight itself is flown against the
//! flying mock's vehicle in [`crate::link::flying`]'s tests, through MAVLink.

use super::mission::{agree, MissionPlanError};
use crate::convert::{self, Options};
use crate::geo::LocalFrame;
use crate::plan::parse_plan_json;

const FIELD_PLAN: &str = include_str!("../../missions/field/plan.json");

#[test]
fn a_mission_that_does_not_end_at_qf_is_refused() {
    let loaded = parse_plan_json(FIELD_PLAN).unwrap();
    let mission = convert::export(&loaded, None, &Options::default())
        .unwrap()
        .converted
        .mission;
    let frame = LocalFrame::new(loaded.scenario.origin.unwrap());
    let points = loaded.trajectory();
    let (q0, qf) = (points[0], points[points.len() - 1]);
    assert!(agree(&mission, &frame, q0, qf).is_ok());
    let elsewhere = [qf[0] + 1.5, qf[1]];
    let err = agree(&mission, &frame, q0, elsewhere).unwrap_err();
    assert!(
        matches!(err, MissionPlanError::Disagree { which: "last", distance_m, .. } if (distance_m - 1.5).abs() < 0.05),
        "{err}"
    );
    assert!(err.to_string().contains("qF"), "{err}");
}
