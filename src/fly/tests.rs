//! The flight against the simulated vehicle ([`super::sim`]) on simulated time: the field
//! mission flown paced, open loop and followed, and the sequence's failures.

use std::time::{Duration, Instant};

use super::flight::{Config, Counts, Event, Flight, FlyError, How};
use super::mission::{agree, MissionPlanError};
use super::pace::Gains;
use super::path::PlannedPath;
use super::sim::{Faults, SimVehicle};
use super::Mode;
use crate::convert::figures::{figures, Departure, Figures};
use crate::convert::{self, route_from_mission, vehicle::Vehicle, Options};
use crate::geo::LocalFrame;
use crate::mission::Autopilot;
use crate::plan::parse_plan_json;
use crate::system::Timed;

const FIELD_PLAN: &str = include_str!("../../missions/field/plan.json");
const STEP_S: f64 = 0.01;

struct Flown {
    outcome: Result<(), FlyError>,
    said: Vec<String>,
    counts: Counts,
    /// The figures of the record (what the vehicle reported, GPS noise and all).
    figures: Option<Figures>,
    /// The figures of where the vehicle truly was at the same reports.
    truth: Option<Figures>,
    /// The vehicle's mode at the end.
    final_mode: Mode,
}

/// One simulated flight's set-up.
#[derive(Clone, Copy)]
struct Run {
    how: How,
    arm: bool,
    faults: Faults,
    /// Where the vehicle stands, off the take-off point.
    offset_m: [f64; 2],
    autopilot: Autopilot,
    wait_s: u64,
    /// Ctrl-C at this simulated time from the start.
    cancel_at_s: Option<f64>,
    /// The vehicle falls silent at this simulated time from the start.
    silent_at_s: Option<f64>,
}

impl Run {
    fn new(how: How, faults: Faults) -> Self {
        Self {
            how,
            arm: true,
            faults,
            offset_m: [0.0, 0.0],
            autopilot: Autopilot::ArduPilot,
            wait_s: 60,
            cancel_at_s: None,
            silent_at_s: None,
        }
    }
}

/// Flies the field mission against the simulated vehicle until the flight ends.
fn fly(run: Run) -> Flown {
    let Run {
        how,
        arm,
        faults,
        offset_m,
        autopilot,
        ..
    } = run;
    let loaded = parse_plan_json(FIELD_PLAN).unwrap();
    let options = Options {
        autopilot,
        ..Options::default()
    };
    let exported = convert::export(&loaded, None, &options).unwrap();
    let mission = exported.converted.mission;
    let frame = LocalFrame::new(loaded.scenario.origin.unwrap());
    let points = loaded.trajectory();
    let plan = Timed {
        points_m: &points,
        slot_s: loaded.scenario.slot_s(),
    };
    let agreed = agree(&mission, &frame, points[0], points[points.len() - 1]).unwrap();
    let route = route_from_mission(&mission, &frame, true, &Vehicle::ARDUCOPTER).unwrap();
    let start = [
        agreed.takeoff_m[0] + offset_m[0],
        agreed.takeoff_m[1] + offset_m[1],
    ];
    let mut sim = SimVehicle::new(frame.clone(), route, agreed.takeoff_alt_m, start, faults);
    let config = Config {
        autopilot: Some(autopilot),
        how,
        arm,
        wait: Duration::from_secs(run.wait_s),
        max_speed_mps: loaded.scenario.max_speed_mps,
        gains: Gains::default(),
        frame,
        path: PlannedPath::new(plan),
        mission: agreed,
    };
    let t0 = Instant::now();
    let mut flight = Flight::new(config, t0);
    let (mut track, mut truth, mut said) = (Vec::new(), Vec::new(), Vec::new());
    let mut elapsed = 0.0;
    let outcome = loop {
        while let Some(command) = flight.poll_transmit() {
            sim.command(&command);
        }
        while let Some(event) = flight.poll_event() {
            match event {
                Event::Sample(s) => track.push([s.fix.time_s, s.position_m[0], s.position_m[1]]),
                Event::Said(text) => said.push(text),
                Event::TimeZero(_) | Event::VehicleText(_) => {}
            }
        }
        if let Some(outcome) = flight.outcome() {
            break outcome.clone();
        }
        assert!(elapsed < 600.0, "the flight never ended: {said:?}");
        elapsed += STEP_S;
        let now = t0 + Duration::from_secs_f64(elapsed);
        if run
            .cancel_at_s
            .is_some_and(|t| elapsed >= t && elapsed < t + STEP_S)
        {
            flight.cancel(now);
        }
        let mut heard = sim.run(STEP_S);
        if run.silent_at_s.is_some_and(|t| elapsed >= t) {
            heard.clear();
        }
        for telemetry in heard {
            if let super::Telemetry::Position(fix) = &telemetry {
                truth.push([fix.time_s, sim.p_m[0], sim.p_m[1]]);
            }
            flight.handle(&telemetry, now);
        }
        if flight.deadline().is_some_and(|d| d <= now) {
            flight.handle_timeout(now);
        }
    };
    Flown {
        outcome,
        said,
        counts: flight.counts(),
        figures: figures(&track, plan, Departure::Moving).ok(),
        truth: figures(&truth, plan, Departure::Moving).ok(),
        final_mode: sim.mode,
    }
}

fn faults(speed_scale: f64, gps_noise_m: f64) -> Faults {
    Faults {
        speed_scale,
        gps_noise_m,
        ..Faults::default()
    }
}

/// The loop keeps time on a vehicle that flies 0.9× or 1.1× what it is told, and on
/// noisy positions: where the vehicle truly was stays within 1 m of the plan and arrives
/// within 0.3 s. (The record itself carries the noise: its worst of 201 samples is about
/// 3.3 σ off on top, which no loop can take out.)
#[test]
fn paced_flights_keep_time_whatever_the_vehicle_makes_of_the_speed() {
    for (scale, noise) in [(0.9, 0.0), (1.1, 0.0), (1.0, 0.3), (0.9, 0.3)] {
        let flown = fly(Run::new(How::Pace, faults(scale, noise)));
        assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
        let (f, truth) = (flown.figures.unwrap(), flown.truth.unwrap());
        assert!(
            truth.max_deviation_m <= 1.0,
            "×{scale}, {noise} m: {truth:?}"
        );
        assert!(
            truth.arrival_error_s.unwrap().abs() <= 0.3,
            "×{scale}, {noise} m: {truth:?}"
        );
        if noise == 0.0 {
            // The record is the truth, through a degrees round trip.
            assert!(
                (f.max_deviation_m - truth.max_deviation_m).abs() < 1e-6,
                "{f:?}"
            );
        }
        assert!(flown.counts.speed_commands > 300, "{:?}", flown.counts);
    }
}

#[test]
fn open_loop_at_nine_tenths_arrives_late() {
    let flown = fly(Run::new(How::Record, faults(0.9, 0.0)));
    assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
    let f = flown.figures.unwrap();
    assert!(f.arrival_error_s.unwrap() > 5.0, "{f:?}");
    assert_eq!(flown.counts.speed_commands, 0);
}

#[test]
fn following_keeps_within_a_few_decimetres() {
    for autopilot in [Autopilot::ArduPilot, Autopilot::Px4] {
        let flown = fly(Run {
            autopilot,
            ..Run::new(How::Follow, faults(1.0, 0.0))
        });
        assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
        let f = flown.figures.unwrap();
        assert!(f.max_deviation_m <= 0.3, "{autopilot:?}: {f:?}");
        assert!(
            f.arrival_error_s.unwrap().abs() <= 0.2,
            "{autopilot:?}: {f:?}"
        );
    }
}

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
    assert!(flown.said[0].contains("switch to AUTO"), "{:?}", flown.said);
}

#[test]
fn arming_is_retried_while_refused_and_given_up_after_the_wait() {
    // The fix comes at 8 s: arming succeeds after being refused.
    let late_fix = Faults {
        gps_fix_s: 8.0,
        ..Faults::default()
    };
    let flown = fly(Run::new(How::Record, late_fix));
    assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
    assert!(
        flown
            .said
            .iter()
            .any(|s| s.contains("arming: refused (PreArm: Need 3D Fix)")),
        "{:?}",
        flown.said
    );
    // … but not within a 4 s wait.
    let flown = fly(Run {
        wait_s: 4,
        ..Run::new(How::Record, late_fix)
    });
    assert!(
        matches!(flown.outcome, Err(FlyError::ArmingRefused { .. })),
        "{:?}",
        flown.outcome
    );
}

#[test]
fn auto_refused_is_a_vehicle_failure() {
    let flown = fly(Run::new(
        How::Pace,
        Faults {
            refuse_auto: true,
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
            reject_speed: true,
            speed_scale: 0.9,
            ..Faults::default()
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
