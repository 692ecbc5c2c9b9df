//! QGroundControl `.plan`: round trips, home by `firmwareType`, the golden file,
//! QGroundControl's own layout, and malformed files naming their key.

use crate::common::{assert_same, golden, read_data, sample_mission, HOME};
use mavlink::dialects::common::{MavCmd, MavFrame};
use mavplan::formats::{self, qgc_plan, Document, Format};
use mavplan::mission::{Autopilot, Mission};

/// The fields a `.plan` carries: everything but `current` (QGroundControl writes none).
fn without_current(m: &Mission) -> Mission {
    Mission::new(
        m.items()
            .iter()
            .map(|i| mavplan::mission::MissionItem { current: 0, ..*i })
            .collect(),
    )
    .unwrap()
}

#[test]
fn ardupilot_round_trip_keeps_every_carried_field() {
    let mission = sample_mission(true);
    let text = formats::export(Format::QgcPlan, &mission);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["mission"]["firmwareType"], 3);
    assert_eq!(
        v["mission"]["plannedHomePosition"],
        serde_json::json!([-35.363261, 149.16523, 584.0])
    );
    assert_eq!(
        v["mission"]["items"].as_array().unwrap().len(),
        mission.len() - 1
    );
    assert_same(
        &formats::import(Format::QgcPlan, &text).unwrap(),
        &without_current(&mission),
    );
}

#[test]
fn px4_round_trip_keeps_home_out_of_the_items() {
    let doc = Document {
        mission: sample_mission(false),
        autopilot: Autopilot::Px4,
        home: Some(HOME),
        zones: Default::default(),
    };
    let text = qgc_plan::write(&doc, &qgc_plan::Speeds::of(&doc.mission));
    let back = qgc_plan::parse(&text, None).unwrap();
    assert_eq!(back.autopilot, Autopilot::Px4);
    assert_eq!(back.home, Some(HOME));
    assert_same(&back.mission, &doc.mission);
}

#[test]
fn layout_has_nulls_speeds_fence_and_rally_version_2() {
    let text = formats::export(Format::QgcPlan, &sample_mission(true));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["fileType"], "Plan");
    assert_eq!(v["version"], 1);
    assert_eq!(v["mission"]["version"], 2);
    assert_eq!(v["mission"]["hoverSpeed"], 4.25);
    assert_eq!(v["mission"]["cruiseSpeed"], 15.0);
    assert_eq!(v["geoFence"]["version"], 2);
    assert_eq!(v["rallyPoints"]["version"], 2);
    let takeoff = &v["mission"]["items"][0];
    assert_eq!(takeoff["type"], "SimpleItem");
    assert_eq!(takeoff["params"][3], serde_json::Value::Null);
    assert_eq!(takeoff["params"][4], -35.363261);
}

#[test]
fn golden_plan() {
    golden(
        "sample.plan",
        &formats::export(Format::QgcPlan, &sample_mission(true)),
    );
}

#[test]
fn qgroundcontrol_file_imports_with_the_right_items() {
    let text = read_data("qgroundcontrol.plan");
    let px4 = formats::import_document(Format::QgcPlan, &text, None).unwrap();
    assert_eq!(px4.autopilot, Autopilot::Px4);
    let cmds: Vec<MavCmd> = px4.mission.items().iter().map(|i| i.command).collect();
    assert_eq!(
        cmds,
        [
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH
        ]
    );
    let takeoff = &px4.mission.items()[0];
    assert_eq!(
        (takeoff.x, takeoff.y, takeoff.z, takeoff.param1),
        (473_977_419, 85_455_939, 20.0, 15.0)
    );
    assert!(takeoff.param4.is_nan());
    assert_eq!(px4.mission.items()[1].param2, 6.0);
    assert_eq!(px4.home.unwrap().alt_amsl_m, 488.2);

    // The same plan saved for ArduPilot: plannedHomePosition becomes item 0.
    let ardupilot = formats::import(
        Format::QgcPlan,
        &text.replace("\"firmwareType\": 12", "\"firmwareType\": 3"),
    )
    .unwrap();
    assert_eq!(ardupilot.len(), 5);
    let home = &ardupilot.items()[0];
    assert_eq!(
        (home.frame, home.command, home.x, home.y, home.z),
        (
            MavFrame::MAV_FRAME_GLOBAL,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            473_977_419,
            85_455_939,
            488.2
        )
    );
    assert_eq!(ardupilot.items()[1].seq, 1);
}

fn err(text: &str) -> String {
    formats::import(Format::QgcPlan, text)
        .unwrap_err()
        .to_string()
}

#[test]
fn malformed_plans_name_the_key() {
    let good = read_data("qgroundcontrol.plan");
    let e = err(&good.replace("\"plannedHomePosition\"", "\"plannedHome\""));
    assert!(e.contains("plannedHomePosition"), "{e}");
    let e = err(&good.replacen(
        "\"version\": 2\n    },\n    \"rallyPoints\"",
        "\"version\": 2\n    },\n    \"rally\"",
        1,
    ));
    assert!(e.contains("rallyPoints"), "{e}");
    let e = err(&good.replace(
        "\"points\": [\n        ],\n        \"version\": 2",
        "\"points\": [\n        ],\n        \"version\": 3",
    ));
    assert!(e.contains("rallyPoints.version") && e.contains('3'), "{e}");
    let e = err(&good.replace("\"version\": 1\n}", "\"version\": 2\n}"));
    assert!(e.contains("key `version`"), "{e}");
    let e = err(&good.replace("\"command\": 178", "\"command\": 9999"));
    assert!(e.contains("mission.items[1]") && e.contains("9999"), "{e}");
    let e = err(&good.replacen("\"type\": \"SimpleItem\"", "\"type\": \"ComplexItem\"", 1));
    assert!(
        e.contains("mission.items[0].type") && e.contains("ComplexItem"),
        "{e}"
    );
    let e = err(&good.replacen("\"autoContinue\": true,", "", 1));
    assert!(
        e.contains("mission.items[0]") && e.contains("autoContinue"),
        "{e}"
    );
    let e = err(&good.replace("\"fileType\": \"Plan\"", "\"fileType\": \"Mission\""));
    assert!(e.contains("fileType"), "{e}");
}

#[test]
fn json_kind_says_which_file_it_is() {
    let plan_json = r#"{"kind": "plan", "schema_version": 1, "trajectory": []}"#;
    let e = formats::import(Format::MissionJson, plan_json)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`kind`") && e.contains("plan"), "{e}");
    let e = formats::import(
        Format::MissionJson,
        r#"{"kind": "mission", "schema_version": 7, "items": []}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("schema_version") && e.contains('7'), "{e}");
}

#[test]
fn mission_json_round_trip_and_px4_options() {
    let mission = sample_mission(true);
    let text = formats::export(Format::MissionJson, &mission);
    assert_same(
        &formats::import(Format::MissionJson, &text).unwrap(),
        &mission,
    );
    golden("sample.mission.json", &text);
    let doc = Document {
        mission: sample_mission(false),
        autopilot: Autopilot::Px4,
        home: Some(HOME),
        zones: Default::default(),
    };
    let text = formats::export_document(Format::MissionJson, &doc);
    let back = formats::import_document(Format::MissionJson, &text, None).unwrap();
    assert_eq!((back.autopilot, back.home), (Autopilot::Px4, Some(HOME)));
    assert_same(&back.mission, &doc.mission);
}
