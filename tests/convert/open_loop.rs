//! The replay against both open-loop ArduCopter 4.7 SITL records (issue 18 item 4): the
//! field mission of 2026-12-15 (tests/data/flights/field-arducopter/, the converter before
//! its fit: a speed item after every waypoint, 2.4 s early) and ad8b782's
//! (tests/data/flights/field-arducopter-open/, `mavplan fly --no-pace`: lead-in waypoints
//! 2.0–3.9 m before four speed steps, 1.4 s late). Each recorded mission's items replayed, and
//! the replay's figures against the timed plan compared with the recorded track's (issue
//! 11's definitions, time zero passing q0).

use mavplan::convert::figures::{self, Departure, Figures};
use mavplan::convert::route::Route;
use mavplan::convert::wpnav::{Shaping, WpNav};
use mavplan::convert::{self, fidelity, vehicle::Vehicle};
use mavplan::formats::{self, Format};
use mavplan::geo::LocalFrame;
use mavplan::system::Timed;

/// The replay's step.
const DT_S: f64 = 0.01;

fn read(dir: &str, name: &str) -> String {
    let path = format!(
        "{}/tests/data/flights/{dir}/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// `t_s,east_m,north_m,…` rows on the vehicle's clock.
fn track(text: &str) -> Vec<[f64; 3]> {
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line
                .split(',')
                .take(3)
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// The mock's ArduCopter waypoint navigation (default WPNAV_* parameters) flying the
/// route, each leg's own speed item where its speed differs from the leg before's.
fn mock_wpnav(route: &Route) -> Vec<[f64; 3]> {
    let v = Vehicle {
        corner_accel_mps2: 2.5,
        accel_mps2: 2.5,
        brake_mps2: 2.5,
        ..Vehicle::ARDUCOPTER
    };
    let items = route
        .legs
        .iter()
        .enumerate()
        .map(|(k, l)| (k == 0 || route.legs[k - 1].speed_mps != l.speed_mps).then_some(l.speed_mps))
        .collect();
    let mut nav = WpNav::new(route, items, v, Shaping::SCurve, route.legs[0].speed_mps);
    let mut out = vec![[0.0, route.start_m[0], route.start_m[1]]];
    for step in 1..60_000 {
        nav.step(DT_S);
        let p = nav.position_m();
        out.push([f64::from(step) * DT_S, p[0], p[1]]);
        if nav.done() {
            break;
        }
    }
    out
}

/// (recorded, shipped replay, short-leg replay, mock's navigation) figures of one record.
fn figures_of(dir: &str, record: &str) -> [Figures; 4] {
    let plan = mavplan::plan::parse_plan_json(&read(dir, "plan.json")).unwrap();
    let points = plan.trajectory();
    let timed = Timed {
        points_m: &points,
        slot_s: plan.scenario.slot_s(),
    };
    let of = |t: &[[f64; 3]]| figures::figures(t, timed, Departure::Moving).unwrap();
    let mission = formats::import(Format::Waypoints, &read(dir, "mission.waypoints")).unwrap();
    let frame = LocalFrame::new(plan.scenario.origin.unwrap());
    let route = convert::route_from_mission(&mission, &frame, true, &Vehicle::ARDUCOPTER).unwrap();
    let replay = |v: &Vehicle| of(&fidelity::replay(&route, v).samples);
    let all = [
        of(&track(&read(dir, record))),
        replay(&Vehicle::ARDUCOPTER),
        replay(&Vehicle::ARDUCOPTER_SCURVE_LEGS),
        of(&mock_wpnav(&route)),
    ];
    for (name, f) in ["record", "replay", "short legs", "mock wpnav"]
        .iter()
        .zip(&all)
    {
        println!(
            "{dir} {name}: max {:.2} m, rms {:.2} m, path {:.2} m, arrival {:+.2} s",
            f.max_deviation_m,
            f.rms_deviation_m,
            f.path_deviation_m,
            f.arrival_error_s.unwrap()
        );
    }
    all
}

/// The replay with ArduCopter's short S-curve legs predicts both open-loop records within
/// 0.5 m (max deviation) and 0.5 s (arrival): the first mission's long legs never bind
/// (the fit of the speed item's delay stands), and ad8b782's 2.0–3.9 m lead-in legs are too
/// short for its S-curves to reach 1.0–1.7 m/s, which made it late.
#[test]
fn the_replay_predicts_both_open_loop_records_within_half_a_metre_and_second() {
    for (dir, record) in [
        ("field-arducopter", "telemetry.csv"),
        ("field-arducopter-open", "observer.csv"),
    ] {
        let [recorded, _, short, _] = figures_of(dir, record);
        let max = (short.max_deviation_m - recorded.max_deviation_m).abs();
        let arrival = (short.arrival_error_s.unwrap() - recorded.arrival_error_s.unwrap()).abs();
        assert!(
            max <= 0.5 && arrival <= 0.5,
            "{dir}: {short:?} against {recorded:?}"
        );
    }
}
