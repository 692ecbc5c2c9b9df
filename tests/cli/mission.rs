//! `mavplan mission` and `mavplan convert` end to end: four files from a plan.json, each
//! reading back to the same items; `--origin` when the scenario has none; conversions.

use std::path::Path;

use crate::common::{
    assert_mission_files_agree, assert_same, mavplan, paper_optimum, plan_json, read_data,
};
use mavplan::formats::{self, mission_json, Format};
use mavplan::mission::{Mission, MissionItem};
use mavplan::scenario::PAPER_TOML;

fn write_plan(dir: &Path, scenario: &str) -> String {
    let path = dir.join("plan.json");
    std::fs::write(&path, plan_json(scenario, &paper_optimum())).unwrap();
    path.display().to_string()
}

#[test]
fn mission_writes_four_files_that_agree() {
    let dir = tempfile::tempdir().unwrap();
    let plan = write_plan(dir.path(), PAPER_TOML);
    let out = dir.path().join("out");
    let (code, text) = mavplan(&["mission", &plan, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("max deviation") && text.contains("arrival within 2 m of qF"),
        "{text}"
    );
    assert!(
        text.contains("warning: the plan reaches qF at 5.00 m/s and stops dead"),
        "{text}"
    );
    let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
    let file = assert_mission_files_agree(read);
    let fidelity = file.fidelity.expect("fidelity section");
    assert!(fidelity.max_position_error_m > 0.0 && fidelity.run_up_m > 0.0);
    let converter = file
        .options
        .expect("options")
        .converter
        .expect("converter options");
    assert_eq!(
        (
            converter.max_deviation_m,
            converter.max_items,
            converter.end.as_str()
        ),
        (0.5, 500, "loiter")
    );
    let geo: serde_json::Value = serde_json::from_str(&read("mission.geojson")).unwrap();
    assert_eq!(geo["type"], "FeatureCollection");
    let features = geo["features"].as_array().unwrap();
    assert_eq!(
        features[0]["properties"]["t_s"].as_array().unwrap().len(),
        51
    );
    assert_eq!(
        features
            .iter()
            .filter(|f| f["properties"]["kind"] == "user")
            .count(),
        4
    );
    // mission.json follows its schema, which catches what the parser rejects.
    let schema: serde_json::Value =
        serde_json::from_str(include_str!("../../schema/mission.schema.json")).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let written: serde_json::Value = serde_json::from_str(&read("mission.json")).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&written)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
    let mut bad = written.clone();
    bad["items"][0]["current"] = 2.into();
    assert!(!validator.is_valid(&bad));
    let mut bad = written;
    bad["options"]["autopilot"] = "inav".into();
    assert!(!validator.is_valid(&bad));
    // Nothing but the four files (atomic writes leave no temporaries).
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 4);
}

#[test]
fn a_plan_without_origin_asks_for_one() {
    let dir = tempfile::tempdir().unwrap();
    let toml = PAPER_TOML;
    let cut = toml.find("[origin]").expect("paper.toml has an origin");
    let end = toml[cut..].find("\n\n").map_or(toml.len(), |e| cut + e);
    let no_origin = format!("{}{}", &toml[..cut], &toml[end..]);
    let plan = write_plan(dir.path(), &no_origin);
    let out = dir.path().join("out");
    let (code, text) = mavplan(&["mission", &plan, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("--origin LAT,LON,ALT"), "{text}");
    let (code, text) = mavplan(&[
        "mission",
        &plan,
        "--out",
        out.to_str().unwrap(),
        "--origin",
        "-35.363261,149.165230,584",
        "--autopilot",
        "px4",
    ]);
    assert_eq!(code, 0, "{text}");
    let file =
        mission_json::parse(&std::fs::read_to_string(out.join("mission.json")).unwrap()).unwrap();
    assert_eq!(
        file.mission.items()[0].command,
        mavlink::dialects::common::MavCmd::MAV_CMD_NAV_TAKEOFF
    );
    assert!(
        file.options.unwrap().home.is_some(),
        "px4 keeps home in options"
    );
}

/// The items after home, renumbered from 0.
fn without_home(m: &Mission) -> Mission {
    let items = m.items()[1..]
        .iter()
        .enumerate()
        .map(|(k, i)| MissionItem {
            seq: k as u16,
            ..*i
        })
        .collect();
    Mission::new(items).unwrap()
}

#[test]
fn convert_between_formats_by_extension() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("in.waypoints");
    std::fs::write(&src, read_data("mission_planner.waypoints")).unwrap();
    let plan = dir.path().join("out.plan");
    let json = dir.path().join("out.json");
    let back = dir.path().join("back.waypoints");
    for (a, b) in [(&src, &plan), (&plan, &json), (&json, &back)] {
        let (code, text) = mavplan(&["convert", a.to_str().unwrap(), b.to_str().unwrap()]);
        assert_eq!(code, 0, "{text}");
    }
    let original =
        formats::import(Format::Waypoints, &read_data("mission_planner.waypoints")).unwrap();
    let again =
        formats::import(Format::Waypoints, &std::fs::read_to_string(&back).unwrap()).unwrap();
    // The home row's `current` and its frame/params do not survive .plan (home is only
    // lat/lon/alt there); every other item does.
    assert_eq!(again.len(), original.len());
    assert_same(&without_home(&again), &without_home(&original));
    let (code, text) = mavplan(&[
        "convert",
        src.to_str().unwrap(),
        dir.path().join("x.kml").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("extension"), "{text}");
    std::fs::write(&src, "QGC WPL 110\n0\t0\t0\t16\t0\t0\t0\n").unwrap();
    let (code, text) = mavplan(&["convert", src.to_str().unwrap(), json.to_str().unwrap()]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("line 2") && text.contains("columns"),
        "{text}"
    );
}

#[test]
fn convert_carries_the_fence_and_rally_points_through_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let original = format!(
        "{}/missions/field-zones/mission.plan",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&original).unwrap();
    let mut plan: serde_json::Value = serde_json::from_str(&text).unwrap();
    // A rally point beside the scenario's fence, so that all three travel.
    plan["rallyPoints"]["points"] = serde_json::json!([[51.80893, -0.37296, 15.0]]);
    let src = dir.path().join("in.plan");
    std::fs::write(&src, formats::to_pretty_json(&plan)).unwrap();
    let wpl = dir.path().join("m.waypoints");
    let json = dir.path().join("m.json");
    let back = dir.path().join("back.plan");
    for (a, b) in [(&src, &wpl), (&wpl, &json), (&json, &back)] {
        let (code, text) = mavplan(&["convert", a.to_str().unwrap(), b.to_str().unwrap()]);
        assert_eq!(code, 0, "{text}");
    }
    assert!(dir.path().join("m.fence.waypoints").exists());
    assert!(dir.path().join("m.rally.waypoints").exists());
    let read = |p: &Path| {
        formats::import_document(Format::QgcPlan, &std::fs::read_to_string(p).unwrap(), None)
            .unwrap()
    };
    let (a, b) = (read(&src), read(&back));
    assert_eq!(a.zones.fence.polygons.len(), 2);
    assert_eq!(a.zones.rally.len(), 1);
    assert_eq!(b.zones, a.zones);
    assert_same(&b.mission, &a.mission);
}
