//! A plan at rest at its ends (first and last planned speeds within its C10 bound
//! a_max δ/2) is flown from rest: no run-up before q0, no stop-dead warning at qF.

use mavplan::convert::{convert, Converted, Input, Options};
use mavplan::geo::Geodetic;
use mavplan::system::Timed;

const ORIGIN: Geodetic = Geodetic {
    lat_deg: 51.0,
    lon_deg: 0.0,
    alt_m: 10.0,
};

#[test]
fn a_plan_at_rest_at_both_ends_has_no_run_up_and_does_not_stop_dead() {
    // 1 s slots under a_max = 2.5 m/s² from rest to rest: 1.25 m/s (a δ/2) in the first
    // and last slots, changes of at most a δ between slots.
    let steps = [1.25, 3.75, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 3.75, 1.25];
    let east: Vec<f64> = std::iter::once(0.0)
        .chain(steps.iter().scan(0.0, |x, d| {
            *x += d;
            Some(*x)
        }))
        .collect();
    let points: Vec<[f64; 2]> = east.iter().map(|&x| [x, 0.0]).collect();
    let input = Input {
        fence: None,
        trajectory: Timed {
            points_m: &points,
            slot_s: 1.0,
        },
        altitude_m: 10.0,
        origin: ORIGIN,
    };
    let stops_dead = |c: &Converted| c.report.warnings.iter().any(|w| w.contains("stops dead"));
    // Without the bound the 1.25 m/s ends look like a moving start and a stop dead.
    let moving = convert(&input, &Options::default()).unwrap();
    assert!(moving.report.run_up_m > 0.0);
    assert!(stops_dead(&moving), "{:?}", moving.report.warnings);
    // With the plan's bound a δ/2 = 1.25 m/s they are rest.
    let rest = Options {
        rest_mps: Some(1.25),
        ..Options::default()
    };
    let at_rest = convert(&input, &rest).unwrap();
    assert_eq!(at_rest.report.run_up_m, 0.0);
    assert!(
        at_rest
            .report
            .warnings
            .iter()
            .all(|w| !w.contains("stops dead") && !w.contains("no run-up")),
        "{:?}",
        at_rest.report.warnings
    );
    // A tighter bound leaves them moving again.
    let tighter = Options {
        rest_mps: Some(1.0),
        ..Options::default()
    };
    let c = convert(&input, &tighter).unwrap();
    assert!(c.report.run_up_m > 0.0 && stops_dead(&c));
}
