//! The PX4 persona against the PX4 SIH records (`tests/data/flights/field-px4/`: the
//! field survey with its origin at SIH's home, flown by mavplan at ad8b782, paced in AUTO
//! with ad8b782's gains and followed in OFFBOARD), on simulated time: what the mock
//! reproduces of them, and where it does not (docs/fly.md, "Against the flying mock").

use super::band::AD8B782;
use super::flying::{faults, fly, Run};
use crate::convert::figures::Figures;
use crate::fly::flight::How;
use crate::mission::Autopilot;

const PLAN: &str = include_str!("../../tests/data/flights/field-px4/plan.json");
const MISSION: &str = include_str!("../../tests/data/flights/field-px4/mission.waypoints");
const PACED_ALONG: &str = include_str!("../../tests/data/flights/field-px4/paced-along.csv");
const FOLLOW_ALONG: &str = include_str!("../../tests/data/flights/field-px4/follow-along.csv");

/// A record's along- and cross-track errors once a plan second (plan time, along, cross).
fn errors(csv: &str) -> Vec<(f64, f64, f64)> {
    csv.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .collect()
}

/// The rms of `values`.
fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (n, sum) = values.fold((0usize, 0.0), |(n, s), v| (n + 1, s + v * v));
    (sum / n as f64).sqrt()
}

/// The plan times compared: from 10 s (the run-up and the first speed commands settled)
/// to T.
fn compared(t: f64) -> bool {
    (10.0..=200.0).contains(&t)
}

/// A record's figures on the clock it was flown (README of tests/data/flights): max,
/// rms, arrival, fitted offset.
struct Record {
    max_m: f64,
    rms_m: f64,
    arrival_s: f64,
    fitted_s: f64,
}

/// `paced/`: the observer's track on mavplan's own time zero (the observer's figures,
/// on its closest approach, are 1.20 m, 0.53 m, +0.13 s).
const PACED: Record = Record {
    max_m: 1.19,
    rms_m: 0.53,
    arrival_s: 0.13,
    fitted_s: 0.0,
};

/// `follow/`: the same on the stream's plan time 0 (the observer's: 1.21 m, 0.59 m,
/// −0.94 s, its closest approach to q0 0.51 s after the stream's clock).
const FOLLOW: Record = Record {
    max_m: 1.07,
    rms_m: 0.39,
    arrival_s: -0.43,
    fitted_s: 0.09,
};

/// The PX4 persona flying the record's plan and mission `how`, with ad8b782's gains:
/// its figures on the clock flown, and the rms along-track error from plan time 10 s to
/// T, the mock's and the record's (`csv`). Asserts that it reached qF and that its clock
/// fits as the record's did (the fitted offsets within 0.1 s of each other).
fn against(how: How, record: &Record, csv: &str) -> (Figures, f64, f64) {
    let flown = fly(Run {
        plan: PLAN,
        mission: Some(MISSION),
        autopilot: Autopilot::Px4,
        gains: AD8B782,
        ..Run::new(how, faults(1.0, 0.0))
    });
    assert_eq!(flown.outcome, Ok(()), "{how:?}: {:?}", flown.said);
    let fitted = flown.fitted_offset_s.unwrap();
    assert!(
        (fitted - record.fitted_s).abs() <= 0.1,
        "{how:?}: fitted {fitted:+.3} s"
    );
    let recorded = rms(errors(csv).iter().filter(|r| compared(r.0)).map(|r| r.1));
    let mock = rms(flown.along.iter().filter(|a| compared(a.0)).map(|a| a.1));
    let f = flown.truth.unwrap();
    eprintln!(
        "{how:?}: {f:?}, fitted {fitted:+.3} s, along rms {mock:.3} m (record {recorded:.3} m)"
    );
    (f, mock, recorded)
}

/// Paced in AUTO with ad8b782's gains, as the record was: the mock keeps the record's
/// clock (the fitted offset within 0.1 s of the record's) and its arrival (within 0.3 s),
/// and its along-track error is no larger than the record's. It does not reproduce
/// PX4's own wander: the record's along-track rms is 0.22 m where the mock's obedient
/// AUTO (every speed change at once, shaped by MPC_ACC_HOR and MPC_JERK_AUTO) holds
/// 0.01 m, and the record strays up to 1.1 m across the legs where the mock flies them
/// (its path figure is the mission's own, ≤ 0.5 m): its max and rms are under half the
/// record's.
#[test]
fn the_paced_px4_record_keeps_its_clock_and_arrival_on_the_mock() {
    let (f, mock, recorded) = against(How::Pace, &PACED, PACED_ALONG);
    assert!(
        (f.arrival_error_s.unwrap() - PACED.arrival_s).abs() <= 0.3,
        "{f:?}"
    );
    assert!(
        mock <= recorded,
        "along-track rms {mock:.3} m, the record's {recorded:.3} m"
    );
    // The gap: no cross-track wander, no along-track noise.
    assert!(f.path_deviation_m <= 0.5, "{f:?}");
    assert!(
        f.max_deviation_m < 0.5 * PACED.max_m && f.rms_deviation_m < 0.5 * PACED.rms_m,
        "{f:?}"
    );
}

/// Followed in OFFBOARD: the record was streamed by ad8b782 (the plan's polyline, position
/// and velocity, stamped a period ahead), the mock by today's stream (the reference with
/// acceleration, half a period ahead), so only the clock is compared: both fit their own
/// within 0.1 s. The record's vehicle lagged its targets by about 0.19 s (fitted +0.09 s
/// behind targets 0.1 s ahead) and wandered 0.32 m rms along the track; the persona
/// flies each target as sent but for SIH's drag, which its velocity loop's integral
/// learns (0.6 m behind at q0, after the run-up's acceleration, then within centimetres),
/// so its rms is under a quarter of the record's.
#[test]
fn the_followed_px4_record_keeps_its_clock_on_the_mock() {
    let (f, mock, recorded) = against(How::Follow, &FOLLOW, FOLLOW_ALONG);
    // The gap: the record's lag and wander, which the persona does not have.
    assert!(
        mock < 0.5 * recorded,
        "along-track rms {mock:.3} m, the record's {recorded:.3} m"
    );
    assert!(
        f.max_deviation_m < FOLLOW.max_m && f.rms_deviation_m < 0.25 * FOLLOW.rms_m,
        "{f:?}"
    );
    assert!(
        (f.arrival_error_s.unwrap() - FOLLOW.arrival_s).abs() > 0.3,
        "{f:?}"
    );
}
