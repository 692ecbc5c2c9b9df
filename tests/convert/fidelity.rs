//! The converter end to end on hand-made trajectories: a field-like pass (the field
//! scenario's size, duration and speeds) must replay within 2 m and 1 s of its timed plan;
//! the paper's 2 s, 50-slot plan cannot be flown, and the converter must say so.

use mavplan::convert::{self, resample::Tolerances, Input, Options};
use mavplan::geo::Geodetic;
use mavplan::mission::Autopilot;
use mavplan::system::Timed;

const FIELD_ORIGIN: Geodetic = Geodetic {
    lat_deg: 51.809340,
    lon_deg: -0.372590,
    alt_m: 128.0,
};

/// A field-like pass: 240 s in 1 s slots from (0, 0) to (400, 0), bowing up to ~100 m
/// toward users and back, slower near the ends (about 1.6 m/s) than mid-pass (2.6 m/s).
pub fn field_like() -> (Vec<[f64; 2]>, f64) {
    let t_end = 240.0;
    let points = (0..=240)
        .map(|i| {
            let t = f64::from(i);
            let u = t / t_end - 0.03 * (2.0 * std::f64::consts::PI * t / t_end).sin();
            let pi = std::f64::consts::PI;
            [
                400.0 * u,
                90.0 * (pi * u).sin() + 25.0 * (3.0 * pi * u).sin(),
            ]
        })
        .collect();
    (points, 1.0)
}

/// The paper scenario's optimum: 10 m east in 2 s, 50 slots, at 5 m/s (it bows 6 mm).
fn paper() -> (Vec<[f64; 2]>, f64) {
    let points = (0..=50)
        .map(|i| {
            let u = f64::from(i) / 50.0;
            [10.0 * u, 0.006 * (std::f64::consts::PI * u).sin()]
        })
        .collect();
    (points, 2.0 / 50.0)
}

/// Points and their slot length as the converter reads them.
fn timed((points_m, slot_s): &(Vec<[f64; 2]>, f64)) -> Timed<'_> {
    Timed {
        points_m,
        slot_s: *slot_s,
    }
}

fn run(plan: &(Vec<[f64; 2]>, f64), altitude_m: f64, options: &Options) -> convert::Converted {
    let input = Input {
        fence: None,
        trajectory: timed(plan),
        altitude_m,
        origin: FIELD_ORIGIN,
    };
    convert::convert(&input, options).expect("converts")
}

fn tight() -> Options {
    Options {
        tolerances: Tolerances {
            max_deviation_m: 0.1,
            max_speed_step_mps: 0.1,
            min_speed_mps: 0.3,
        },
        ..Options::default()
    }
}

#[test]
fn field_like_pass_replays_within_2_m_and_1_s() {
    for (name, options) in [("default", Options::default()), ("tight", tight())] {
        let c = run(&field_like(), 30.0, &options);
        let r = &c.report;
        println!(
            "field-like {name}: {} items, {} waypoints, max error {:.2} m at {:.1} s, rms {:.2} m, arrival {:+.2} s, path deviation {:.2} m, run-up {:.1} m, warnings {:?}",
            c.mission.len(), r.waypoints, r.figures.max_deviation_m, r.figures.max_deviation_at_s,
            r.figures.rms_deviation_m, r.figures.arrival_error_s.unwrap(), r.path_deviation_m, r.run_up_m, r.warnings
        );
        assert!(r.figures.max_deviation_m < 2.0, "{name}: {r:?}");
        assert!(
            r.figures.arrival_error_s.unwrap().abs() < 1.0,
            "{name}: {r:?}"
        );
        assert!(
            r.path_deviation_m <= options.tolerances.max_deviation_m + 1e-9,
            "{name}: {r:?}"
        );
        assert!(c.mission.len() <= options.max_items);
        // The plan still asks to stop dead at qF at about 2 m/s, and the report says so;
        // it must not report a missed goal.
        assert!(
            !r.warnings
                .iter()
                .any(|w| w.contains("CANNOT") || w.contains("late") || w.contains("early")),
            "{name}: {:?}",
            r.warnings
        );
    }
}

#[test]
fn paper_plan_is_reported_as_beyond_the_vehicle() {
    let no_run_up = Options {
        run_up: false,
        ..Options::default()
    };
    for (name, options) in [
        ("default", Options::default()),
        ("tight", tight()),
        ("no run-up", no_run_up),
    ] {
        let c = run(&paper(), 10.0, &options);
        let r = &c.report;
        println!(
            "paper {name}: {} items, max error {:.2} m at {:.2} s, rms {:.2} m, arrival {:+.2} s, warnings {:#?}",
            c.mission.len(), r.figures.max_deviation_m, r.figures.max_deviation_at_s,
            r.figures.rms_deviation_m, r.figures.arrival_error_s.unwrap(), r.warnings
        );
        // 10 m at 5 m/s, then a dead stop: the vehicle needs 11 m to stop.
        assert!(
            r.warnings.iter().any(|w| w.contains("stops dead")),
            "{:?}",
            r.warnings
        );
        if !options.run_up {
            // From rest at q0 it cannot keep up at all.
            assert!(
                r.warnings.iter().any(|w| w.contains("CANNOT FLY")),
                "{:?}",
                r.warnings
            );
            assert!(
                r.warnings.iter().any(|w| w.contains("from rest")),
                "{:?}",
                r.warnings
            );
        }
    }
}

#[test]
fn an_item_limit_too_small_for_any_mission_is_an_error() {
    let plan = field_like();
    let input = Input {
        fence: None,
        trajectory: timed(&plan),
        altitude_m: 30.0,
        origin: FIELD_ORIGIN,
    };
    let options = Options {
        max_items: 6,
        ..Options::default()
    };
    let err = convert::convert(&input, &options).unwrap_err().to_string();
    assert!(
        err.contains("a limit of 6 items") && err.contains("at least 7"),
        "{err}"
    );
}

#[test]
fn item_limit_wins_and_reports_the_deviation() {
    let options = Options {
        max_items: 12,
        ..Options::default()
    };
    let c = run(&field_like(), 30.0, &options);
    assert!(c.mission.len() <= 12, "{}", c.mission.len());
    assert!(c.report.tolerance_scale > 1.0);
    assert!(c.report.path_deviation_m > 0.5);
    assert!(
        c.report
            .warnings
            .iter()
            .any(|w| w.contains("the limit of 12 items")),
        "{:?}",
        c.report.warnings
    );
}

#[test]
fn px4_leaves_home_out_and_ardupilot_puts_it_first() {
    use mavlink::dialects::common::MavCmd;
    let a = run(&field_like(), 30.0, &Options::default());
    let p = run(
        &field_like(),
        30.0,
        &Options {
            autopilot: Autopilot::Px4,
            ..Options::default()
        },
    );
    assert_eq!(a.mission.items()[0].command, MavCmd::MAV_CMD_NAV_WAYPOINT);
    assert_eq!(a.mission.items()[1].command, MavCmd::MAV_CMD_NAV_TAKEOFF);
    assert_eq!(p.mission.items()[0].command, MavCmd::MAV_CMD_NAV_TAKEOFF);
    assert_eq!(a.mission.len(), p.mission.len() + 1);
    assert_eq!(a.home, p.home);
    assert_eq!(a.mission.items()[0].z, 128.0);
}
