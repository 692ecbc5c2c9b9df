//! The converted mission's items follow what real autopilots accept, and the shaping is
//! what keeps the timing: a naive mission (each leg at its planned average speed) strays
//! further than the shaped one on the same waypoints.

use mavlink::dialects::common::{MavCmd, MavFrame};
use mavplan::convert::{
    self, deviation, fidelity, figures, resample, route, EndAction, Input, Options,
};
use mavplan::geo::{e7_to_deg, Geodetic, LocalFrame};
use mavplan::mission::{Autopilot, FRAME_RELATIVE_ALT_INT};
use mavplan::system::Timed;

const ORIGIN: Geodetic = Geodetic {
    lat_deg: -35.363261,
    lon_deg: 149.165230,
    alt_m: 584.0,
};

/// 120 s: east at 3 m/s, a 20 s hover at (150, 0), then north-east at 2 m/s.
fn with_dwell() -> Vec<[f64; 2]> {
    (0..=120)
        .map(|i| {
            let t = f64::from(i);
            let (x, y) = if t <= 50.0 {
                (3.0 * t, 0.0)
            } else if t <= 70.0 {
                (150.0 + 0.01 * (t - 50.0), 0.0)
            } else {
                let d = 2.0 * (t - 70.0) / 2f64.sqrt();
                (150.2 + d, d)
            };
            [x, y]
        })
        .collect()
}

/// A gently weaving 200 s pass with speeds between about 1.5 and 3.5 m/s.
fn weave() -> Vec<[f64; 2]> {
    let pi = std::f64::consts::PI;
    (0..=200)
        .map(|i| {
            let t = f64::from(i);
            let u = t / 200.0 - 0.05 * (2.0 * pi * t / 200.0).sin();
            [450.0 * u, 60.0 * (2.0 * pi * u).sin()]
        })
        .collect()
}

/// Every fixture's points are one second apart.
fn one_second(points_m: &[[f64; 2]]) -> Timed<'_> {
    Timed {
        points_m,
        slot_s: 1.0,
    }
}

fn convert(plan: &[[f64; 2]], options: &Options) -> convert::Converted {
    let input = Input {
        fence: None,
        trajectory: one_second(plan),
        altitude_m: 25.0,
        origin: ORIGIN,
    };
    convert::convert(&input, options).unwrap()
}

#[test]
fn items_follow_what_autopilots_accept() {
    for end in [EndAction::Loiter, EndAction::Land, EndAction::Rtl] {
        let c = convert(
            &weave(),
            &Options {
                end,
                ..Options::default()
            },
        );
        let items = c.mission.items();
        assert_eq!(items[0].frame, MavFrame::MAV_FRAME_GLOBAL, "home, AMSL");
        assert_eq!(items[0].z, 584.0);
        assert_eq!(items[1].command, MavCmd::MAV_CMD_NAV_TAKEOFF);
        assert_eq!(items[1].z, 25.0);
        assert_eq!(
            items[2].command,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            "a speed before the first leg"
        );
        for i in items {
            if i.command == MavCmd::MAV_CMD_DO_CHANGE_SPEED {
                assert_eq!(i.frame, MavFrame::MAV_FRAME_MISSION);
                assert!(i.params().iter().all(|p| p.is_finite()));
                assert_eq!(i.param1, 1.0, "ground speed");
                assert!(i.param2 > 0.0);
            }
            if i.command == MavCmd::MAV_CMD_NAV_WAYPOINT && i.seq > 0 {
                assert_eq!(
                    (i.frame, i.z, i.param2, i.param3),
                    (FRAME_RELATIVE_ALT_INT, 25.0, 0.0, 0.0)
                );
                assert!(i.param4.is_nan(), "yaw unchanged");
            }
        }
        let last = items.last().unwrap();
        let want = match end {
            EndAction::Loiter => MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
            EndAction::Land => MavCmd::MAV_CMD_NAV_LAND,
            EndAction::Rtl => MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
        };
        assert_eq!(last.command, want);
        assert!(
            c.report.figures.max_deviation_m < 2.0
                && c.report.figures.arrival_error_s.unwrap().abs() < 1.0,
            "{:?}",
            c.report
        );
    }
}

#[test]
fn waypoints_land_on_the_plan_in_wgs84() {
    let plan = weave();
    let c = convert(&plan, &Options::default());
    let frame = LocalFrame::new(ORIGIN);
    let last = c
        .mission
        .items()
        .iter()
        .rev()
        .find(|i| i.command == MavCmd::MAV_CMD_NAV_WAYPOINT)
        .unwrap();
    let p = frame.to_enu(&Geodetic {
        lat_deg: e7_to_deg(last.x),
        lon_deg: e7_to_deg(last.y),
        alt_m: ORIGIN.alt_m + 25.0,
    });
    let q = plan.last().unwrap();
    assert!(
        (p[0] - q[0]).hypot(p[1] - q[1]) < 0.01,
        "qF within degE7 rounding: {p:?}"
    );
}

#[test]
fn a_dwell_becomes_a_hold_that_keeps_time() {
    let c = convert(&with_dwell(), &Options::default());
    let holds: Vec<f32> = c
        .mission
        .items()
        .iter()
        .filter(|i| i.command == MavCmd::MAV_CMD_NAV_WAYPOINT && i.param1 > 0.0)
        .map(|i| i.param1)
        .collect();
    assert_eq!(holds.len(), 1, "{holds:?}");
    // 20 s planned, less the braking and accelerating the vehicle does around it.
    assert!((10.0..20.0).contains(&holds[0]), "{holds:?}");
    let e = &c.report.figures;
    println!("dwell: {e:?} {:?}", c.report.warnings);
    assert!(
        e.max_deviation_m < 2.0 && e.arrival_error_s.unwrap().abs() < 1.0,
        "{e:?}"
    );
}

#[test]
fn shaping_beats_the_naive_mission() {
    let plan = weave();
    let options = Options::default();
    let marks = resample::waypoints(
        one_second(&plan),
        &options.tolerances,
        &options.vehicle,
        1.0,
    );
    let route = resample::initial_route(one_second(&plan), &marks, 8.0);
    let naive = deviation::compare(
        &fidelity::replay(&route, &options.vehicle),
        one_second(&plan),
    );
    let (_, shaped) = resample::shape(route, &marks, one_second(&plan), &options.vehicle, 40);
    println!("naive {naive:?}\nshaped {shaped:?}");
    assert!(
        resample::score(&shaped) < resample::score(&naive),
        "naive {naive:?} shaped {shaped:?}"
    );
    assert!(shaped.max_position_m < 2.0 && shaped.arrival_s.abs() < 1.0);
}

#[test]
fn px4_mission_has_no_home_item() {
    let c = convert(
        &weave(),
        &Options {
            autopilot: Autopilot::Px4,
            ..Options::default()
        },
    );
    assert_eq!(c.mission.items()[0].command, MavCmd::MAV_CMD_NAV_TAKEOFF);
    assert_eq!(c.home.alt_amsl_m, 584.0);
}

/// Three straight 20 s legs at 2, 5 and 3 m/s with right-angle turns taken at full speed:
/// a naive mission (a waypoint per corner, the leg speeds as plain speed
/// commands, taking off at q0) keeps the path but not the time. This plan also asks for
/// more than a multirotor can do (5 m/s through a 90° corner the vehicle takes at 2.1 m/s,
/// speed steps of 3 m/s in no time): the converter does better than naive, and says so.
#[test]
fn three_leg_plan_naive_versus_converted() {
    let corners = [[0.0, 0.0], [40.0, 0.0], [40.0, 100.0], [100.0, 100.0]];
    let plan: Vec<[f64; 2]> = (0..=60)
        .map(|i| {
            let leg = (i / 20).min(2);
            let w = f64::from(i - 20 * leg) / 20.0;
            let (a, b) = (corners[leg as usize], corners[leg as usize + 1]);
            [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
        })
        .collect();
    let vehicle = Options::default().vehicle;
    let naive_route = route::Route {
        start_m: [0.0, 0.0],
        legs: [(1, 2.0), (2, 5.0), (3, 3.0)]
            .iter()
            .map(|&(k, speed_mps)| route::Leg {
                to_m: corners[k],
                speed_mps,
                hold_s: 0.0,
            })
            .collect(),
        run_up: false,
    };
    let naive = figures::figures(
        &fidelity::replay(&naive_route, &vehicle).samples,
        one_second(&plan),
        figures::Departure::FromRest,
    )
    .unwrap();
    let c = convert(&plan, &Options::default());
    println!(
        "three legs: naive {naive:?}\nconverted {:?} {:?}",
        c.report.figures, c.report.warnings
    );
    assert!(naive.max_deviation_m > 3.0, "{naive:?}");
    // The worse of the two goals (2 m, 1 s), each as a fraction of its bound.
    let score =
        |f: &figures::Figures| (f.max_deviation_m / 2.0).max(f.arrival_error_s.unwrap().abs());
    assert!(score(&c.report.figures) < score(&naive), "{:?}", c.report);
    assert!(
        c.report.path_deviation_m < 1e-6,
        "the path itself is kept exactly"
    );
    let says = |text: &str| c.report.warnings.iter().any(|w| w.contains(text));
    assert!(
        says("changes velocity at") && says("CANNOT FLY"),
        "{:?}",
        c.report.warnings
    );
}

/// A pass that slows from 4 m/s to 1 m/s near a user and speeds up again, in one slot each
/// way (the planner has no acceleration limit), ending at 1.5 m/s: the ramps are the
/// vehicle's.
const STEP_LOW_MPS: f64 = 2.5;

fn speed_steps() -> Vec<[f64; 2]> {
    let mut x = 0.0;
    (0..=120)
        .map(|i| {
            let p = [x, 0.2 * x];
            x += if (40..70).contains(&i) {
                STEP_LOW_MPS
            } else if i >= 110 {
                1.5
            } else {
                4.0
            };
            p
        })
        .collect()
}

#[test]
fn speed_steps_are_flown_on_time() {
    let c = convert(&speed_steps(), &Options::default());
    println!(
        "speed steps: {:?} {:?}",
        c.report.figures, c.report.warnings
    );
    assert!(c.report.figures.max_deviation_m < 2.0, "{:?}", c.report);
}
