//! `.waypoints` (QGC WPL 110): round trips, the golden file, Mission Planner's own layout,
//! and malformed files naming their line.

use crate::common::{assert_same, golden, read_data, sample_mission, HOME};
use mavlink::dialects::common::{MavCmd, MavFrame};
use mavplan::formats::{self, wpl, Document, Format};
use mavplan::mission::{Autopilot, Mission, MissionItem};
use proptest::prelude::*;

#[test]
fn ardupilot_round_trip_keeps_every_field() {
    let mission = sample_mission(true);
    let text = formats::export(Format::Waypoints, &mission);
    assert_same(
        &formats::import(Format::Waypoints, &text).unwrap(),
        &mission,
    );
}

#[test]
fn px4_round_trip_keeps_items_and_home() {
    let doc = Document {
        mission: sample_mission(false),
        autopilot: Autopilot::Px4,
        home: Some(HOME),
        zones: Default::default(),
    };
    let text = wpl::write(&doc);
    // The home row is always there, current as the ground stations write it, and the
    // items follow it from seq 1.
    assert!(
        text.lines().nth(1).unwrap().starts_with("0\t1\t0\t16\t"),
        "{text}"
    );
    let back = wpl::parse(&text, Autopilot::Px4).unwrap();
    assert_same(&back.mission, &doc.mission);
    assert_eq!(back.home, Some(HOME));
    // Read the ArduPilot way, the same file has the home row as item 0.
    let ardupilot = wpl::parse(&text, Autopilot::ArduPilot).unwrap();
    assert_same(&ardupilot.mission, &sample_mission(true));
}

#[test]
fn layout_is_tab_separated_lf_with_seven_decimals_and_nan() {
    let text = formats::export(Format::Waypoints, &sample_mission(true));
    assert!(text.starts_with("QGC WPL 110\n0\t1\t0\t16\t"), "{text}");
    for line in text.lines().skip(1) {
        assert!(!line.contains(' '), "space in {line:?}");
        assert_eq!(line.split('\t').count(), 12, "{line:?}");
    }
    assert!(text.contains("\t-35.3632610\t149.1652300\t"), "{text}");
    assert!(text.contains("\t-0.0000001\t-180.0000000\t"), "{text}");
    assert!(text.contains("\tNaN\t"), "{text}");
    assert!(!text.contains('\r'));
}

#[test]
fn golden_waypoints() {
    golden(
        "sample.waypoints",
        &formats::export(Format::Waypoints, &sample_mission(true)),
    );
}

#[test]
fn mission_planner_file_imports_with_the_right_items() {
    let m = formats::import(Format::Waypoints, &read_data("mission_planner.waypoints")).unwrap();
    let cmds: Vec<MavCmd> = m.items().iter().map(|i| i.command).collect();
    assert_eq!(
        cmds,
        [
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
        ]
    );
    let home = &m.items()[0];
    assert_eq!(
        (home.frame, home.x, home.y, home.z),
        (
            MavFrame::MAV_FRAME_GLOBAL,
            -353_632_620,
            1_491_652_370,
            584.09
        )
    );
    // Mission Planner's `current` 1 on the home row marks home: read back, it is not current.
    assert_eq!(home.current, 0);
    // Written back, the home row says current 1 again, as Mission Planner wrote it.
    let again = formats::export(Format::Waypoints, &m);
    assert!(again.lines().nth(1).unwrap().starts_with("0\t1\t0\t16\t"));
    assert!(again
        .lines()
        .skip(2)
        .all(|l| l.split('\t').nth(1) == Some("0")));
    let wp = &m.items()[2];
    assert_eq!((wp.x, wp.y, wp.z), (-353_623_811, 1_491_646_948, 20.0));
    assert_eq!(m.items()[3].param2, 5.0);
    assert_eq!(m.items()[4].param1, 5.0, "hold time");
    // The same file saved by a Windows editor with a byte-order mark reads the same.
    let bom = format!("\u{feff}{}", read_data("mission_planner.waypoints"));
    assert_same(&formats::import(Format::Waypoints, &bom).unwrap(), &m);
}

fn err(text: &str) -> String {
    formats::import(Format::Waypoints, text)
        .unwrap_err()
        .to_string()
}

const GOOD_ROW: &str = "0\t0\t0\t16\t0\t0\t0\t0\t-35.3632610\t149.1652300\t584\t1";

#[test]
fn malformed_files_name_the_line() {
    let e = err("QGC WPL 120\n");
    assert!(e.contains("line 1") && e.contains("QGC WPL 110"), "{e}");
    let e = err("");
    assert!(e.contains("line 1"), "{e}");
    let e = err(&format!(
        "QGC WPL 110\n{GOOD_ROW}\n1\t0\t3\t16\t0\t0\t0\t-35.36\t149.16\t10\t1\n"
    ));
    assert!(
        e.contains("line 3") && e.contains("11 columns, expected 12"),
        "{e}"
    );
    let e = err(&format!(
        "QGC WPL 110\n{GOOD_ROW}\n1\t0\t3\t16\t0\tfast\t0\t0\t-35.36\t149.16\t10\t1\n"
    ));
    assert!(
        e.contains("line 3") && e.contains("param2") && e.contains("fast"),
        "{e}"
    );
    let e = err(&format!(
        "QGC WPL 110\n# comment\n\n{GOOD_ROW}\n1\t0\t3\t9999\t0\t0\t0\t0\t-35.36\t149.16\t10\t1\n"
    ));
    assert!(e.contains("line 5") && e.contains("MAV_CMD id 9999"), "{e}");
    let e = err(&format!(
        "QGC WPL 110\n{GOOD_ROW}\n2\t0\t3\t16\t0\t0\t0\t0\t-35.36\t149.16\t10\t1\n"
    ));
    assert!(
        e.contains("line 3") && e.contains("seq is 2, expected 1"),
        "{e}"
    );
    let e = err(&format!(
        "QGC WPL 110\n{GOOD_ROW}\n1\t0\t2\t178\t1\tNaN\t-1\t0\t0\t0\t0\t1\n"
    ));
    assert!(e.contains("line 3") && e.contains("NaN"), "{e}");
    let e = err(&format!(
        "QGC WPL 110\n{GOOD_ROW}\n1\t0\t3\t16\t0\t0\t0\t0\tnorth\t149.16\t10\t1\n"
    ));
    assert!(e.contains("line 3") && e.contains("latitude"), "{e}");
}

fn any_param() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::NAN),
        Just(-0.0f32),
        Just(f32::MIN_POSITIVE / 4.0),
        any::<f32>().prop_filter("finite", |v| v.is_finite()),
    ]
}

proptest! {
    #[test]
    fn any_nav_item_survives(
        p in proptest::array::uniform4(any_param()),
        lat in -900_000_000i32..=900_000_000,
        lon in -1_800_000_000i32..=1_800_000_000,
        z in any::<f32>().prop_filter("finite", |v| v.is_finite()),
        current in 0u8..=1,
        autocontinue in 0u8..=1,
    ) {
        // After the home row, whose `current` marks home and is read back as 0.
        let item = MissionItem {
            seq: 1,
            current,
            autocontinue,
            param1: p[0], param2: p[1], param3: p[2], param4: p[3],
            x: lat, y: lon, z,
            ..crate::common::item(0, mavplan::mission::FRAME_RELATIVE_ALT_INT, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.0; 4], (0, 0, 0.0))
        };
        let m = Mission::new(vec![HOME.item(), item]).unwrap();
        let back = formats::import(Format::Waypoints, &formats::export(Format::Waypoints, &m)).unwrap();
        prop_assert!(mavplan::mission::same_bits(&back.items()[1], &item), "{:?}", back.items()[1]);
    }
}
