//! Fence breaches recorded in flight against the flying mock: a zoned flight inside its
//! fence records none (reported), a fence whose exclusion circle the path crosses records
//! the breach with its time and kind on both personas (ArduPilot's FENCE_STATUS, PX4's
//! STATUSTEXT), and an ArduPilot whose fence is off (it then sends no FENCE_STATUS)
//! records "not reported".

use crate::fly::flight::{BreachSource, How};
use crate::geo::{deg_to_e7, LocalFrame};
use crate::geofence::{BreachKind, FenceCircle, Geofence, LatLon};
use crate::mission::Autopilot;
use crate::pairs::flying::{fly, Faults, Flown, Run, FIELD_PLAN};
use crate::plan::parse_plan_json;
use crate::plane::{dist, Point};

/// The exclusion circle's radius, m.
const KEEP_OUT_M: f64 = 8.0;

fn circle(frame: &LocalFrame, center: Point, radius_m: f64, inclusion: bool) -> FenceCircle {
    let g = frame.to_geodetic([center[0], center[1], 0.0]);
    FenceCircle {
        inclusion,
        center: LatLon {
            lat_e7: deg_to_e7(g.lat_deg),
            lon_e7: deg_to_e7(g.lon_deg),
        },
        radius_m: radius_m as f32,
        name: None,
    }
}

/// Where the crossed circle is: on the plan, halfway.
fn middle(points: &[Point]) -> Point {
    points[points.len() / 2]
}

/// A 2 km inclusion circle about the plan and a keep-out circle 3 km off it.
fn clear(frame: &LocalFrame, points: &[Point]) -> Geofence {
    let m = middle(points);
    Geofence {
        circles: vec![
            circle(frame, m, 2000.0, true),
            circle(frame, [m[0] + 3000.0, m[1]], KEEP_OUT_M, false),
        ],
        ..Geofence::default()
    }
}

/// The same inclusion circle and a keep-out circle on the plan's middle point.
fn crossed(frame: &LocalFrame, points: &[Point]) -> Geofence {
    let m = middle(points);
    Geofence {
        circles: vec![
            circle(frame, m, 2000.0, true),
            circle(frame, m, KEEP_OUT_M, false),
        ],
        ..Geofence::default()
    }
}

fn zoned(
    autopilot: Autopilot,
    place: fn(&LocalFrame, &[Point]) -> Geofence,
    fence_on: bool,
) -> Flown {
    let faults = Faults {
        params: match autopilot {
            Autopilot::ArduPilot => vec![("FENCE_ENABLE", f64::from(u8::from(fence_on)))],
            Autopilot::Px4 => vec![("GF_ACTION", 3.0)],
        },
        ..Faults::default()
    };
    let flown = fly(Run {
        autopilot,
        fence: Some(place),
        ..Run::new(How::Record, faults)
    });
    assert_eq!(flown.outcome, Ok(()), "{autopilot:?}: {:?}", flown.said);
    flown
}

/// The vehicle time of the first position report within the keep-out circle, from the
/// record (no GPS noise: the record is the truth to a centimetre).
fn entered_s(flown: &Flown, center: Point) -> Option<f64> {
    flown
        .track
        .iter()
        .find(|r| dist([r[1], r[2]], center) <= KEEP_OUT_M)
        .map(|r| r[0])
}

#[test]
fn a_flight_inside_its_fence_records_no_breach_and_that_it_was_reported() {
    let flown = zoned(Autopilot::ArduPilot, clear, true);
    let b = flown.breaches.expect("a zoned flight is watched");
    assert_eq!(b.source, BreachSource::FenceStatus);
    assert_eq!((b.breaches, b.status()), (0, "no breach"), "{b:?}");
    // FENCE_STATUS at 1 Hz over the flight: about one a second of its record.
    let span_s = flown.track.last().unwrap()[0] - flown.track[0][0];
    assert!(
        f64::from(b.reports) > 0.9 * span_s,
        "{b:?} over {span_s:.0} s"
    );
    let last = flown.fence_rows.last().unwrap();
    assert_eq!((last.1, last.2), (Some(false), Some(0)));
    assert_eq!((b.first_t_s, b.kind), (None, None));
    // PX4 sends nothing while inside: no breach reported, and no breach state per row.
    let flown = zoned(Autopilot::Px4, clear, true);
    let b = flown.breaches.expect("watched");
    assert_eq!((b.breaches, b.status()), (0, "no breach reported"));
    let last = flown.fence_rows.last().unwrap();
    assert_eq!((last.1, last.2), (None, Some(0)));
}

#[test]
fn crossing_a_keep_out_circle_is_recorded_with_its_time_and_kind_on_both_personas() {
    for autopilot in [Autopilot::ArduPilot, Autopilot::Px4] {
        let flown = zoned(autopilot, crossed, true);
        let b = flown.breaches.expect("watched");
        assert_eq!(b.source, BreachSource::of(Some(autopilot)));
        assert_eq!(b.status(), "breached", "{autopilot:?}: {b:?}");
        assert_eq!(
            b.breaches, 1,
            "{autopilot:?}: one circle, crossed once: {b:?}"
        );
        assert_eq!(b.kind, Some(BreachKind::Boundary));
        assert_eq!(b.first_t_s, b.last_t_s);
        // The breach began as the vehicle entered the circle: between the last report
        // outside and the first inside (ArduPilot stamps it to the millisecond, PX4's
        // text is placed at the last report heard), within one 10 Hz report.
        let points = parse_plan_json(FIELD_PLAN).unwrap().trajectory();
        let entered = entered_s(&flown, middle(&points)).expect("the path crosses it");
        let t = b.first_t_s.unwrap();
        assert!(
            (entered - 0.1 - 1e-6..=entered + 1e-6).contains(&t),
            "{autopilot:?}: breach at {t:.3} s, entered by {entered:.3} s"
        );
        if autopilot == Autopilot::ArduPilot {
            assert!(flown.fence_rows.iter().any(|r| r.1 == Some(true)));
        }
        assert!(
            flown
                .said
                .iter()
                .any(|s| s.starts_with("fence breach 1 (boundary)")),
            "{:?}",
            flown.said
        );
        assert_eq!(flown.fence_rows.last().unwrap().2, Some(1));
    }
}

#[test]
fn an_ardupilot_with_its_fence_off_sends_no_fence_status_and_is_not_reported() {
    let flown = zoned(Autopilot::ArduPilot, crossed, false);
    let b = flown.breaches.expect("watched");
    assert_eq!((b.reports, b.status()), (0, "not reported"), "{b:?}");
    assert!(flown
        .fence_rows
        .iter()
        .all(|r| r.1.is_none() && r.2.is_none()));
}
