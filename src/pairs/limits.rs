//! The plan against the vehicle's limits before arming, against the flying mock's
//! parameters on simulated time: refusals per mode and per parameter (the issue's
//! field-rotary plan of ad8b782 among them), reads that go unanswered, PX4's byte-wise
//! INT32 through the mock, and (in every flight of `flying`) no parameter ever written.

use std::time::{Duration, Instant};

use super::flying::{fly, Faults, Flown, Run};
use crate::fly::flight::{FlyError, How};
use crate::fly::params::{Progress, Reads, TRIES};
use crate::fly::{Command, Telemetry};
use crate::link::command;
use crate::mission::{Autopilot, Home};
use crate::mock::sim_vehicle::{SimConfig, SimVehicle};
use crate::wire::protocol::Peer;

/// The committed field-rotary plan of ad8b782: 10 m/s, 2.5 m/s², 2.75 m/s³ of jerk.
const ROTARY_AD8B782: &str =
    include_str!("../../tests/data/flights/field-rotary-arducopter/plan.json");

/// Parameters set on the mock, by name.
type Params = &'static [(&'static str, f64)];

fn rotary(autopilot: Autopilot, how: How, params: Params) -> Flown {
    fly(Run {
        plan: ROTARY_AD8B782,
        autopilot,
        faults: Faults {
            params: params.to_vec(),
            ..Faults::default()
        },
        ..Run::new(how, Faults::default())
    })
}

/// The parameters a refusal names, and its message; panics unless it was refused before
/// arming.
fn refused(flown: &Flown) -> (Vec<&'static str>, String) {
    let Err(err @ FlyError::BeyondLimits { exceeded, .. }) = &flown.outcome else {
        panic!("{:?}: {:?}", flown.outcome, flown.said);
    };
    assert!(!flown.armed, "refused before arming: {:?}", flown.said);
    (exceeded.iter().map(|e| e.param).collect(), err.to_string())
}

/// The case: paced (AUTO) against ArduCopter's defaults, refused naming every
/// parameter exceeded with its value, the plan's need and the command that changes it.
#[test]
fn the_ad8b782_rotary_plan_paced_is_refused_against_arducopters_defaults() {
    let flown = rotary(Autopilot::ArduPilot, How::Pace, &[]);
    let (names, text) = refused(&flown);
    assert_eq!(names, ["WPNAV_SPEED", "WPNAV_ACCEL", "WPNAV_JERK"]);
    for part in [
        "WPNAV_SPEED = 1000 cm/s (plan 10.0 m/s)",
        "WPNAV_ACCEL = 250 cm/s² (plan 2.5 m/s²)",
        "WPNAV_JERK = 1 m/s³ (plan 2.75 m/s³)",
        "MAVProxy `param set WPNAV_SPEED 1112`",
        "MAVProxy `param set WPNAV_ACCEL 278`",
        "MAVProxy `param set WPNAV_JERK 3.1`",
        "exceeds 90% of the vehicle's limits in AUTO",
    ] {
        assert!(text.contains(part), "{part:?} in {text}");
    }
    assert_eq!(flown.asked, ["WPNAV_SPEED", "WPNAV_ACCEL", "WPNAV_JERK"]);
}

/// Followed in GUIDED: the acceleration is sent as feed-forward, so the lean (ANGLE_MAX,
/// or PSC_ANGLE_MAX when set) bounds it, not WPNAV_ACCEL (which bounds the correction
/// only): ANGLE_MAX = 1000 (10°) is named alone; PSC_JERK_XY bounds the jerk.
#[test]
fn followed_on_arducopter_the_lean_and_psc_jerk_xy_bound_it() {
    let lean = rotary(Autopilot::ArduPilot, How::Follow, &[("ANGLE_MAX", 1000.0)]);
    // Each renamed one under its 4.7 name too; answered by the old name, asked once.
    assert_eq!(
        lean.asked,
        [
            "PSC_JERK_XY",
            "PSC_JERK_NE",
            "ANGLE_MAX",
            "ATC_ANGLE_MAX",
            "PSC_ANGLE_MAX"
        ]
    );
    let (names, text) = refused(&lean);
    assert_eq!(names, ["ANGLE_MAX"], "{text}");
    assert!(
        text.contains("ANGLE_MAX = 1000 cdeg (plan 2.5 m/s²): allows 1.73 m/s²"),
        "{text}"
    );
    let cases: [(Params, &[&str]); 2] = [
        (&[("PSC_ANGLE_MAX", 10.0)], &["PSC_ANGLE_MAX"]),
        (&[("PSC_JERK_XY", 2.0)], &["PSC_JERK_XY"]),
    ];
    for (params, named) in cases {
        let (names, text) = refused(&rotary(Autopilot::ArduPilot, How::Follow, params));
        assert_eq!(names, named, "{params:?}: {text}");
    }
}

/// ArduCopter 4.7 renamed ANGLE_MAX (centidegrees) to ATC_ANGLE_MAX (degrees) and
/// PSC_JERK_XY to PSC_JERK_NE, and leaves a read by the old name unanswered: the flight
/// reads whichever is answered and names the vehicle's own parameter, in its own units.
#[test]
fn on_arducopter_4_7s_names_the_renamed_bounds_and_gains_are_read() {
    let flown = |params: Params, drag_per_s: f64| {
        fly(Run {
            plan: ROTARY_AD8B782,
            drag_per_s,
            faults: Faults {
                params: params.to_vec(),
                renamed_params: true,
                ..Faults::default()
            },
            ..Run::new(How::Follow, Faults::default())
        })
    };
    let (names, text) = refused(&flown(&[("ANGLE_MAX", 1000.0)], 0.0));
    assert_eq!(names, ["ATC_ANGLE_MAX"], "{text}");
    assert!(
        text.contains("ATC_ANGLE_MAX = 10 deg (plan 2.5 m/s²): allows 1.73 m/s²"),
        "{text}"
    );
    let (names, text) = refused(&flown(&[("PSC_JERK_XY", 2.0)], 0.0));
    assert_eq!(names, ["PSC_JERK_NE"], "{text}");
    // The gains too, under their new names, when the drag is given.
    let gains = flown(&[("ANGLE_MAX", 1000.0)], 0.445);
    for name in ["PSC_NE_POS_P", "PSC_NE_VEL_P", "PSC_NE_VEL_I"] {
        assert!(gains.asked.iter().any(|a| a == name), "{:?}", gains.asked);
    }
    assert!(
        gains.said.iter().any(|s| s.contains("lag predicted")),
        "{:?}",
        gains.said
    );
}

/// PX4: its defaults allow the plan in AUTO (12 m/s, 3 m/s², 4 m/s³) and OFFBOARD; each
/// parameter lowered below it is named, with the PX4 shell's command.
#[test]
fn on_px4_each_bound_of_auto_and_offboard_refuses_when_lowered() {
    let (names, text) = refused(&rotary(
        Autopilot::Px4,
        How::Pace,
        &[
            ("MPC_XY_VEL_MAX", 10.0),
            ("MPC_ACC_HOR", 2.0),
            ("MPC_JERK_AUTO", 3.0),
        ],
    ));
    assert_eq!(
        names,
        ["MPC_XY_VEL_MAX", "MPC_ACC_HOR", "MPC_JERK_AUTO"],
        "{text}"
    );
    assert!(
        text.contains("PX4 shell `param set MPC_ACC_HOR 2.8`"),
        "{text}"
    );
    let (names, text) = refused(&rotary(
        Autopilot::Px4,
        How::Follow,
        &[("MPC_XY_VEL_MAX", 10.0), ("MPC_TILTMAX_AIR", 10.0)],
    ));
    assert_eq!(names, ["MPC_XY_VEL_MAX", "MPC_TILTMAX_AIR"], "{text}");
    assert!(text.contains("in OFFBOARD"), "{text}");
    // A share of 1 lets ArduCopter's AUTO take all but the jerk (2.75 > 1 m/s³).
    let flown = fly(Run {
        limit_share: 1.0,
        ..rotary_run(How::Pace)
    });
    assert_eq!(refused(&flown).0, ["WPNAV_JERK"]);
}

fn rotary_run(how: How) -> Run {
    Run {
        plan: ROTARY_AD8B782,
        ..Run::new(how, Faults::default())
    }
}

/// A vehicle that answers none of the reads, or only some: each missing name is asked
/// [`TRIES`] times, then the flight ends before arming naming what is missing; with
/// `--no-limit-check` it says so and flies.
#[test]
fn unanswered_reads_time_out_before_arming_unless_told_to_fly_anyway() {
    for unanswered in [
        vec!["WPNAV_SPEED", "WPNAV_ACCEL", "WPNAV_JERK"],
        vec!["WPNAV_JERK"],
    ] {
        let flown = fly(Run::new(
            How::Pace,
            Faults {
                unanswered: unanswered.clone(),
                ..Faults::default()
            },
        ));
        assert_eq!(
            flown.outcome,
            Err(FlyError::ParamsUnanswered {
                missing: unanswered.clone()
            })
        );
        assert!(!flown.armed);
        for name in ["WPNAV_SPEED", "WPNAV_ACCEL", "WPNAV_JERK"] {
            let asks = flown.asked.iter().filter(|a| *a == name).count();
            let expected = if unanswered.contains(&name) { TRIES } else { 1 };
            assert_eq!(asks, expected as usize, "{name}: {:?}", flown.asked);
        }
    }
    let flown = fly(Run {
        limit_check: false,
        cancel_at_s: Some(30.0),
        ..Run::new(
            How::Pace,
            Faults {
                unanswered: vec!["WPNAV_JERK"],
                ..Faults::default()
            },
        )
    });
    assert_eq!(
        flown.outcome,
        Err(FlyError::Interrupted),
        "{:?}",
        flown.said
    );
    assert!(flown.armed, "{:?}", flown.said);
    assert!(
        flown
            .said
            .iter()
            .any(|s| s.contains("--no-limit-check: the vehicle did not answer for WPNAV_JERK")),
        "{:?}",
        flown.said
    );
}

/// `--no-limit-check` flies the refused plan, saying each limit it goes beyond.
#[test]
fn no_limit_check_flies_beyond_the_limits_and_says_so() {
    let flown = fly(Run {
        limit_check: false,
        cancel_at_s: Some(30.0),
        ..rotary_run(How::Pace)
    });
    assert!(flown.armed, "{:?}", flown.said);
    let beyond: Vec<&String> = flown
        .said
        .iter()
        .filter(|s| s.starts_with("--no-limit-check: flying anyway beyond 90% of WPNAV_"))
        .collect();
    assert_eq!(beyond.len(), 3, "{:?}", flown.said);
}

/// The field plan (paper model, under 2 m/s) is within every mode's defaults: its
/// flights in `flying` pass the check, which says so.
#[test]
fn the_field_plan_is_within_the_defaults_of_every_mode() {
    for (autopilot, how) in [
        (Autopilot::ArduPilot, How::Pace),
        (Autopilot::ArduPilot, How::Follow),
        (Autopilot::Px4, How::Record),
        (Autopilot::Px4, How::Follow),
    ] {
        let flown = fly(Run {
            autopilot,
            cancel_at_s: Some(20.0),
            ..Run::new(how, Faults::default())
        });
        assert!(
            flown
                .said
                .iter()
                .any(|s| s.starts_with("the plan is within 90% of the vehicle's limits in")),
            "{autopilot:?} {how:?}: {:?}",
            flown.said
        );
        assert!(flown.armed, "{autopilot:?} {how:?}: {:?}", flown.said);
    }
}

/// PX4's GF_ACTION (an INT32, default 1) read through the mock: it sends the integer's
/// bytes, which the link decodes to 1 (read as a float it would be 1.4e-45). The same
/// reader a fence check would use.
#[test]
fn px4s_int32_parameters_arrive_byte_wise_and_are_read_as_integers() {
    let mut vehicle = SimVehicle::new(SimConfig::new(
        Autopilot::Px4,
        Home {
            lat_e7: 0,
            lon_e7: 0,
            alt_amsl_m: 0.0,
        },
    ));
    let me = Peer {
        system: 1,
        component: 1,
    };
    let t0 = Instant::now();
    let mut reads = Reads::new(&["GF_ACTION", "MPC_ACC_HOR"]);
    for name in reads.due(t0) {
        let msg = command::message(&Command::ReadParam { name }, Some(Autopilot::Px4), me).unwrap();
        vehicle.handle_message(Peer::GROUND_STATION, &msg, Duration::ZERO);
    }
    while let Some(out) = vehicle.poll_transmit() {
        if let Some(Telemetry::Param { name, value }) =
            command::telemetry(&out.msg, Some(Autopilot::Px4))
        {
            reads.answer(&name, value);
        }
    }
    let Progress::Read(values) = reads.progress(t0) else {
        panic!("{:?}", reads.progress(t0));
    };
    assert_eq!(values.get("GF_ACTION"), Some(1.0));
    assert_eq!(values.get("MPC_ACC_HOR"), Some(3.0));
}
