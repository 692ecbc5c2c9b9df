//! Fits the converter's vehicle model to a recorded flight (out of the product: run by
//! hand, never by `cargo test`).
//!
//! `cargo run --release --example fit_flight -- tests/data/flights/field-arducopter` (any
//! DIR of the same shape) reads DIR/mission.waypoints,
//! DIR/plan.json and DIR/telemetry.csv (`t_s,east_m,north_m,alt_rel_m`, the vehicle's
//! clock, the plan's local frame), prints the recorded flight's figures, the replay's, and
//! how far the replay is from the recorded track at the same time from time zero, then
//! fits `Vehicle::speed_item_lag_s` on a grid (the constant this flight pins down) and
//! prints the best. `FIT_DUMP=FILE` also writes the shipped model's replayed track
//! (`t_s,east_m,north_m` from time zero).

use mavplan::convert::{self, fidelity, figures, vehicle::Vehicle};
use mavplan::formats::{self, Format};
use mavplan::geo::LocalFrame;
use mavplan::system::Timed;

fn main() {
    let dir = std::env::args().nth(1).expect("usage: fit_flight DIR");
    let read = |name: &str| {
        std::fs::read_to_string(format!("{dir}/{name}")).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let plan = mavplan::plan::parse_plan_json(&read("plan.json")).expect("plan.json");
    let points = plan.trajectory();
    let timed = Timed {
        points_m: &points,
        slot_s: plan.scenario.slot_s(),
    };
    let mission = formats::import(Format::Waypoints, &read("mission.waypoints")).expect("mission");
    let track: Vec<[f64; 3]> = read("telemetry.csv")
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let recorded = figures::figures(&track, timed, figures::Departure::Moving).expect("figures");
    println!("recorded: {recorded:?}");
    let frame = LocalFrame::new(plan.scenario.origin.expect("origin"));
    let shipped = Vehicle::ARDUCOPTER;
    let route = convert::route_from_mission(&mission, &frame, true, &shipped).expect("route");
    let judge = |vehicle: &Vehicle| {
        let replayed = fidelity::replay(&route, vehicle).samples;
        let rep = figures::figures(&replayed, timed, figures::Departure::Moving).expect("figures");
        let (rms, max) =
            figures::agreement_m(&track, recorded.time_zero_s, &replayed, rep.time_zero_s);
        (rms, max, rep, replayed)
    };
    let (rms, max, rep, replayed) = judge(&shipped);
    println!("shipped model: {shipped:?}");
    println!("replayed: {rep:?}");
    println!("replay vs recorded from time zero: rms {rms:.3} m, max {max:.3} m");
    if let Ok(out) = std::env::var("FIT_DUMP") {
        let text: String = replayed
            .iter()
            .map(|s| format!("{},{},{}\n", s[0], s[1], s[2]))
            .collect();
        std::fs::write(out, text).expect("dump");
    }
    // The fit: the speed item's lag beyond half the acceleration ramp, the one constant
    // this flight pins down (its speeds stay under 2 m/s and its corners are gentle, so
    // acceleration, braking and corner limits never bind; the jerk trades off against
    // the lag here and stays at WPNAV_JERK's default).
    let mut best: Option<(f64, Vehicle)> = None;
    for lag in (0..=75).map(|i| 0.02 * f64::from(i)) {
        let vehicle = Vehicle {
            speed_item_lag_s: lag,
            ..shipped
        };
        let (rms, max, ..) = judge(&vehicle);
        if (lag * 50.0).round() as i64 % 5 == 0 {
            println!("  speed_item_lag_s {lag:.2}: rms {rms:.3} m, max {max:.3} m");
        }
        if best.is_none_or(|(b, _)| rms < b) {
            best = Some((rms, vehicle));
        }
    }
    let (rms, vehicle) = best.expect("a grid");
    let (_, max, rep, _) = judge(&vehicle);
    println!(
        "best fit: speed_item_lag_s {:.2}: rms {rms:.3} m, max {max:.3} m; replayed {rep:?}",
        vehicle.speed_item_lag_s
    );
}
