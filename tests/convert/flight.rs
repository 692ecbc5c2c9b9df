//! The fitted replay against a real flight: ArduCopter 4.7 SITL flying the committed field
//! mission (tests/data/flights/field-arducopter/, its README says how it was flown). The
//! recorded track's figures by issue 11's definitions, and the replay of the same mission
//! items agreeing with the recorded positions at the same time from time zero.

use mavplan::convert::{self, fidelity, figures, vehicle::Vehicle};
use mavplan::formats::{self, Format};
use mavplan::geo::LocalFrame;
use mavplan::system::Timed;

fn read(name: &str) -> String {
    let path = format!(
        "{}/tests/data/flights/field-arducopter/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// telemetry.csv: `t_s,east_m,north_m,alt_rel_m` at 10 Hz on the vehicle's clock.
fn telemetry() -> Vec<[f64; 3]> {
    read("telemetry.csv")
        .lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

#[test]
fn the_fitted_replay_flies_the_recorded_flight_within_half_a_metre() {
    let plan = mavplan::plan::parse_plan_json(&read("plan.json")).unwrap();
    let points = plan.trajectory();
    let timed = Timed {
        points_m: &points,
        slot_s: plan.scenario.slot_s(),
    };
    let track = telemetry();
    let recorded = figures::figures(&track, timed, figures::Departure::Moving).unwrap();
    println!("recorded: {recorded:?}");
    // The closest sample to q0 is t_s = 624.462, 0.03 m away; between samples, 624.444.
    assert!(
        (recorded.time_zero_s - 624.444).abs() < 0.001,
        "{recorded:?}"
    );
    assert!(
        (recorded.max_deviation_m - 2.56).abs() < 0.005,
        "{recorded:?}"
    );
    assert!(
        (recorded.rms_deviation_m - 1.84).abs() < 0.005,
        "{recorded:?}"
    );
    assert!(
        (recorded.path_deviation_m - 0.47).abs() < 0.005,
        "{recorded:?}"
    );
    let arrival = recorded.arrival_error_s.unwrap();
    assert!((arrival + 2.40).abs() < 0.005, "{recorded:?}");

    let mission = formats::import(Format::Waypoints, &read("mission.waypoints")).unwrap();
    let frame = LocalFrame::new(plan.scenario.origin.unwrap());
    let vehicle = Vehicle::ARDUCOPTER;
    let route = convert::route_from_mission(&mission, &frame, true, &vehicle).unwrap();
    let flight = fidelity::replay(&route, &vehicle);
    let replayed = figures::figures(&flight.samples, timed, figures::Departure::Moving).unwrap();
    println!("replayed: {replayed:?}");
    let (rms, max) = figures::agreement_m(
        &track,
        recorded.time_zero_s,
        &flight.samples,
        replayed.time_zero_s,
    );
    println!("replay against the record from time zero: rms {rms:.3} m, max {max:.3} m");
    assert!(rms < 0.5, "rms {rms} m");
    // The replay's own figures then say what the flight said: it runs 2.3–2.6 m ahead on
    // the slow legs and comes within 2 m of qF about 2.3 s early.
    assert!(
        (replayed.max_deviation_m - recorded.max_deviation_m).abs() < 0.2,
        "{replayed:?}"
    );
    assert!(
        (replayed.rms_deviation_m - recorded.rms_deviation_m).abs() < 0.1,
        "{replayed:?}"
    );
    assert!(
        (replayed.arrival_error_s.unwrap() - arrival).abs() < 0.3,
        "{replayed:?}"
    );
}
