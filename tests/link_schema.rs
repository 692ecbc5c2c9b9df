//! schema/mission.schema.json describes what mission_json::write writes: the same keys,
//! required and no others, and the constants it writes.

use mavlink::dialects::common::{MavCmd, MavMissionType};
use mavplan::formats::mission_json::{write, MissionFile, SCHEMA_VERSION};
use mavplan::mission::{Mission, MissionItem, FRAME_RELATIVE_ALT_INT};
use serde_json::Value;
use std::collections::BTreeSet;

fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default()
}

fn strings(v: &Value) -> BTreeSet<String> {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn schema_matches_what_mission_json_writes() {
    let schema: Value = serde_json::from_str(include_str!("../schema/mission.schema.json"))
        .expect("schema is JSON");
    let item = MissionItem {
        seq: 0,
        frame: FRAME_RELATIVE_ALT_INT,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        current: 1,
        autocontinue: 1,
        param1: 0.0,
        param2: f32::NAN,
        param3: 0.0,
        param4: f32::NAN,
        x: -353_632_610,
        y: 1_491_652_300,
        z: 10.0,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    };
    let text = write(&MissionFile {
        mission: Mission::new(vec![item]).unwrap(),
        fidelity: None,
        options: None,
    });
    let written: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(schema["properties"]["kind"]["const"], written["kind"]);
    assert_eq!(
        schema["properties"]["schema_version"]["const"],
        SCHEMA_VERSION
    );
    let top_required = strings(&schema["required"]);
    assert!(top_required.is_subset(&keys(&written)));
    assert!(keys(&written).is_subset(&keys(&schema["properties"])));
    let item_schema = &schema["$defs"]["item"];
    let written_item = &written["items"][0];
    assert_eq!(strings(&item_schema["required"]), keys(written_item));
    assert_eq!(keys(&item_schema["properties"]), keys(written_item));
    assert!(written_item["param2"].is_null(), "NaN is written as null");
}
