//! Following (`--follow`) against the flying mock's vehicle on simulated time: the
//! reference streamed as LOCAL_NED from the EKF origin (ArduCopter) or GLOBAL_INT (PX4)
//! with its acceleration, kept within a few centimetres; no EKF origin, no follow; PX4's
//! targets in AMSL, its run-up from a hover, and the drag's feed-forward.

use super::flying::{fly, Faults, Flown, Run};
use crate::fly::flight::{FlyError, How};
use crate::fly::Place;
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

/// A PX4 flight followed with `drag_per_s` and the EKF origin at `ekf_origin`.
fn px4(drag_per_s: f64, ekf_origin: EkfOrigin, gps_noise_m: f64) -> Flown {
    fly(Run {
        autopilot: Autopilot::Px4,
        drag_per_s,
        ..Run::new(
            How::Follow,
            Faults {
                ekf_origin,
                gps_noise_m,
                ..Faults::default()
            },
        )
    })
}

/// The field mission's take-off altitude (missions/field.toml's altitude_m), metres.
const TAKEOFF_ALT_M: f64 = 20.0;

#[test]
fn px4_targets_are_amsl_so_an_ekf_origin_below_home_does_not_lower_the_flight() {
    // SIH set home 0.79 m above its EKF origin (the altitude estimate moved between the
    // two); frame 6 then flew 1.6 m low and never finished the climb. Home here is the
    // take-off point on the field's ground, 128 m AMSL.
    let ground_m = 128.0;
    let origin = Home {
        lat_e7: 518_083_400,
        lon_e7: -3_726_900,
        alt_amsl_m: ground_m - 0.79,
    };
    let flown = px4(0.0, EkfOrigin::At(origin), 0.0);
    assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
    let (streamed, _) = flown.setpoints.last().unwrap();
    let Place::Global { alt_amsl_m, .. } = streamed.place else {
        panic!("{streamed:?}");
    };
    assert!(
        (alt_amsl_m - (f64::from(ground_m) + TAKEOFF_ALT_M)).abs() < 0.01,
        "{alt_amsl_m}"
    );
    let lowest = flown
        .setpoints
        .iter()
        .filter(|(s, _)| s.time_s >= flown.time_zero_s.unwrap())
        .map(|&(_, alt)| alt)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (lowest - TAKEOFF_ALT_M).abs() < 0.05,
        "lowest {lowest:.2} m"
    );
}

#[test]
fn px4s_run_up_starts_from_a_hover_over_the_take_off_point() {
    let flown = px4(0.0, EkfOrigin::Home, 0.0);
    assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
    assert!(
        flown.said.iter().any(|s| s.contains("hover")),
        "{:?}",
        flown.said
    );
    // The first target that moves is sent at altitude, where the climb's 1 m would do.
    let (_, alt) = flown
        .setpoints
        .iter()
        .find(|(s, _)| s.velocity_ne_mps != [0.0; 2])
        .unwrap();
    assert!((alt - TAKEOFF_ALT_M).abs() <= 0.3, "{alt:.2} m");
    // Reports too noisy to look still: it follows anyway after the wait, and says so.
    let noisy = px4(0.0, EkfOrigin::Home, 0.3);
    assert_eq!(noisy.outcome, Ok(()), "{:?}", noisy.said);
    assert!(
        noisy.said.iter().any(|s| s.contains("following anyway")),
        "{:?}",
        noisy.said
    );
}

#[test]
fn drag_adds_its_acceleration_at_each_targets_velocity_and_nothing_else() {
    let c = 1.0;
    let (plain, dragged) = (px4(0.0, EkfOrigin::Home, 0.0), px4(c, EkfOrigin::Home, 0.0));
    assert_eq!(dragged.outcome, Ok(()), "{:?}", dragged.said);
    // Both stream the same reference. The mock's OFFBOARD flies the acceleration too, so
    // the flights differ, and with them the reported altitudes that home's AMSL altitude
    // (the targets' own) is read from, by their millimetre rounding.
    assert_eq!(plain.setpoints.len(), dragged.setpoints.len());
    let mut moving = 0;
    for ((a, _), (b, _)) in plain.setpoints.iter().zip(&dragged.setpoints) {
        let (
            Place::Global {
                lat_deg,
                lon_deg,
                alt_amsl_m,
            },
            Place::Global {
                lat_deg: b_lat,
                lon_deg: b_lon,
                alt_amsl_m: b_alt,
            },
        ) = (a.place, b.place)
        else {
            panic!("{a:?} {b:?}");
        };
        assert_eq!(
            (a.time_s, lat_deg, lon_deg, a.velocity_ne_mps),
            (b.time_s, b_lat, b_lon, b.velocity_ne_mps)
        );
        assert!((alt_amsl_m - b_alt).abs() <= 0.002, "{a:?} {b:?}");
        for k in 0..2 {
            let drag = c * a.velocity_ne_mps[k];
            assert!((b.acceleration_ne_mps2[k] - a.acceleration_ne_mps2[k] - drag).abs() < 1e-12);
        }
        moving += usize::from(a.velocity_ne_mps != [0.0; 2]);
    }
    assert!(moving > 1000, "{moving} moving targets");
}

/// field-rotary as re-planned under ArduCopter's defaults (N = 380, margin 0.85): the
/// plan our ArduCopter 4.5 SITL records were flown with.
const REPLANNED_ROTARY: &str =
    include_str!("../../tests/data/flights/field-rotary-follow-arducopter45/plan.json");

/// GUIDED learns the airframe's drag only in its velocity integral, which lags the drag
/// turning with the track: the mock (SITL's quad, its drag partly quadratic) flies the
/// re-planned field-rotary's 2.1 m/s² turns up to 0.7 m outward, 0.6 m rms, beyond the goal
/// of "Flying within the vehicle's limits" (rms ≤ 0.5 m). With the drag given, the stream
/// is offset by the lag predicted through the gains the vehicle reports: a fifth of that.
#[test]
fn with_the_drag_given_arducopters_stream_makes_up_for_the_integrators_lag() {
    let flown = |drag_per_s: f64| {
        let flown = fly(Run {
            plan: REPLANNED_ROTARY,
            drag_per_s,
            ..Run::new(How::Follow, Faults::default())
        });
        assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
        flown
    };
    let (plain, made_up) = (flown(0.0), flown(0.445));
    let (p, m) = (plain.truth.unwrap(), made_up.truth.unwrap());
    eprintln!("plain {p:?}\nmade up {m:?}");
    assert!(p.rms_deviation_m > 0.5, "{p:?}");
    assert!(
        m.rms_deviation_m <= 0.5 * p.rms_deviation_m,
        "{m:?} against {p:?}"
    );
    assert!(
        m.max_deviation_m <= 0.6 * p.max_deviation_m,
        "{m:?} against {p:?}"
    );
    assert!(m.arrival_error_s.unwrap().abs() <= 0.3, "{m:?}");
    // The gains were read, never written, and only when the drag is given.
    for name in crate::fly::lag::GAIN_PARAMS {
        assert!(
            made_up.asked.iter().any(|a| a == name),
            "{:?}",
            made_up.asked
        );
        assert!(!plain.asked.iter().any(|a| a == name), "{:?}", plain.asked);
    }
    assert!(
        made_up.said.iter().any(|s| s.contains("lag predicted")),
        "{:?}",
        made_up.said
    );
}

/// A gain the vehicle never answers stops a checked flight before arming, naming it.
#[test]
fn an_unanswered_gain_is_named_and_nothing_is_armed() {
    let flown = fly(Run {
        plan: REPLANNED_ROTARY,
        drag_per_s: 0.445,
        ..Run::new(
            How::Follow,
            Faults {
                unanswered: vec!["PSC_VELXY_I"],
                ..Faults::default()
            },
        )
    });
    assert!(
        matches!(&flown.outcome, Err(FlyError::ParamsUnanswered { missing }) if missing == &["PSC_VELXY_I"]),
        "{:?}",
        flown.outcome
    );
    assert!(!flown.armed);
}

/// `--pull` moves each target on by its share of the vehicle's last reported error: PX4's
/// velocity integral, learning SIH's drag (not given here), leaves the mock's vehicle
/// about 0.6 m behind after the run-up; the stream's own loop takes a share of that, and
/// stays stable.
#[test]
fn the_pull_takes_a_share_of_the_error_the_vehicle_leaves() {
    let flown = |pull: f64| {
        let flown = fly(Run {
            autopilot: Autopilot::Px4,
            pull,
            ..Run::new(
                How::Follow,
                Faults {
                    ekf_origin: EkfOrigin::Unset,
                    ..Faults::default()
                },
            )
        });
        assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
        flown.truth.unwrap()
    };
    let (plain, pulled) = (flown(0.0), flown(1.0));
    eprintln!("plain {plain:?}\npulled {pulled:?}");
    assert!(plain.max_deviation_m > 0.4, "{plain:?}");
    assert!(
        pulled.max_deviation_m <= 0.7 * plain.max_deviation_m,
        "{pulled:?} against {plain:?}"
    );
    assert!(pulled.rms_deviation_m < plain.rms_deviation_m, "{pulled:?}");
    assert!(pulled.arrival_error_s.unwrap().abs() <= 0.1, "{pulled:?}");
}
