//! The fence and rally points in every file that carries them: `.plan` (`geoFence`,
//! `rallyPoints`), GeoJSON (closed rings, circles as Points with `radius_m`) and Mission
//! Planner's fence and rally files; every round trip keeps every vertex.

use mavplan::convert::zones::zones;
use mavplan::formats::{self, geojson, qgc_plan, Document, Format};
use mavplan::geo::LocalFrame;
use mavplan::geofence::{compare, Zones};
use mavplan::mission::{Autopilot, Home, Mission};
use mavplan::scenario::Scenario;

const RALLY: &str = "\n[fence]\nreturn_m = [0.0, 20.0]\n\n[[rally]]\nname = \"gate\"\nposition_m = [-10.0, 0.0]\nalt_m = 15.0\n\n[[rally]]\nposition_m = [210.0, -30.0]\nalt_m = 22.5\n";

/// The field-zones scenario's area, mast and barn, with a return point and two rally
/// points, on the Earth (loaded once: its checks find the path around the zones).
fn field_zones() -> Zones {
    static ZONES: std::sync::OnceLock<Zones> = std::sync::OnceLock::new();
    ZONES
        .get_or_init(|| {
            let text = format!("{}{RALLY}", include_str!("../../missions/field-zones.toml"));
            let s = Scenario::from_toml(&text).unwrap();
            zones(&s, &LocalFrame::new(s.origin.unwrap()))
        })
        .clone()
}

fn unnamed(z: &Zones) -> Zones {
    let mut z = z.clone();
    z.fence.polygons.iter_mut().for_each(|p| p.name = None);
    z.fence.circles.iter_mut().for_each(|c| c.name = None);
    z.rally.iter_mut().for_each(|r| r.name = None);
    z
}

fn doc(zones: Zones) -> Document {
    Document {
        mission: Mission::new(Vec::new()).unwrap(),
        autopilot: Autopilot::Px4,
        home: Some(Home {
            lat_e7: 518_093_400,
            lon_e7: -3_725_900,
            alt_amsl_m: 128.0,
        }),
        zones,
    }
}

#[test]
fn the_scenario_places_every_zone_and_rally_point() {
    let z = field_zones();
    let f = &z.fence;
    assert_eq!(f.polygons.len(), 2);
    assert!(f.polygons[0].inclusion && f.polygons[0].vertices.len() == 4);
    assert!(!f.polygons[1].inclusion && f.polygons[1].vertices.len() == 6);
    assert_eq!(f.polygons[1].name.as_deref(), Some("barn"));
    assert_eq!((f.circles.len(), f.circles[0].radius_m), (1, 15.0));
    assert!(!f.circles[0].inclusion);
    assert_eq!(f.return_point.as_ref().unwrap().alt_m, 20.0);
    assert_eq!(z.rally.len(), 2);
    assert_eq!(z.rally[0].name.as_deref(), Some("gate"));
    z.check().unwrap();
}

#[test]
fn a_plan_file_carries_geofence_and_rally_points_qgc_style() {
    let z = field_zones();
    let text = formats::export_document(Format::QgcPlan, &doc(z.clone()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let g = &v["geoFence"];
    assert_eq!(g["version"], 2);
    // Listed open, as QGroundControl writes polygons.
    let barn = g["polygons"][1]["polygon"].as_array().unwrap();
    assert_eq!(
        (barn.len(), &g["polygons"][1]["inclusion"]),
        (6, &serde_json::json!(false))
    );
    assert_eq!(g["circles"][0]["circle"]["radius"], 15.0);
    assert_eq!(g["circles"][0]["inclusion"], false);
    assert_eq!(g["breachReturn"].as_array().unwrap().len(), 3);
    assert_eq!(v["rallyPoints"]["points"][1][2], 22.5);
    let back = qgc_plan::parse(&text, None).unwrap();
    assert_eq!(back.zones, unnamed(&z));
    assert_eq!(compare(&z, &back.zones), Ok(()));
}

#[test]
fn geojson_rings_are_closed_and_read_back_with_names() {
    let z = field_zones();
    let mission = Mission::new(Vec::new()).unwrap();
    let text = geojson::write(&geojson::Layers {
        trajectory: &[],
        altitude_m: 20.0,
        users: &[],
        mission: &mission,
        zones: &z,
    });
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let features = v["features"].as_array().unwrap();
    let barn = features
        .iter()
        .find(|f| f["properties"]["name"] == "barn")
        .unwrap();
    assert_eq!(barn["geometry"]["type"], "Polygon");
    assert_eq!(barn["properties"]["kind"], "keep_out");
    let ring = barn["geometry"]["coordinates"][0].as_array().unwrap();
    assert_eq!((ring.len(), ring.first()), (7, ring.last()));
    let mast = features
        .iter()
        .find(|f| f["properties"]["name"] == "mast")
        .unwrap();
    assert_eq!(
        (&mast["geometry"]["type"], &mast["properties"]["radius_m"]),
        (&serde_json::json!("Point"), &serde_json::json!(15.0))
    );
    let rally = features
        .iter()
        .filter(|f| f["properties"]["kind"] == "rally")
        .count();
    assert_eq!(rally, 2);
    assert_eq!(geojson::read_zones(&text).unwrap(), z);
}

#[test]
fn an_open_geojson_ring_is_refused_naming_the_feature() {
    let z = field_zones();
    let mission = Mission::new(Vec::new()).unwrap();
    let text = geojson::write(&geojson::Layers {
        trajectory: &[],
        altitude_m: 20.0,
        users: &[],
        mission: &mission,
        zones: &z,
    });
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Features 0 and 1 are the (empty) trajectory and mission path; 2 is the area.
    assert_eq!(v["features"][2]["properties"]["kind"], "area");
    let ring = v["features"][2]["geometry"]["coordinates"][0]
        .as_array_mut()
        .unwrap();
    ring.pop();
    let err = geojson::read_zones(&v.to_string()).unwrap_err().to_string();
    assert!(
        err.contains("features[2].geometry.coordinates[0]") && err.contains("closed"),
        "{err}"
    );
}

#[test]
fn mission_planner_fence_and_rally_files_round_trip() {
    let z = field_zones();
    let (fence, rally) = formats::side_files(&z).unwrap();
    let (fence, rally) = (fence.unwrap(), rally.unwrap());
    let mut rows = fence.lines();
    assert_eq!(rows.next(), Some("QGC WPL 110"));
    // No home row: the first row is the area's first vertex, its count in param1.
    let first: Vec<&str> = rows.next().unwrap().split('\t').collect();
    assert_eq!(
        (first[0], first[1], first[2], first[3], first[4]),
        ("0", "0", "0", "5001", "4")
    );
    assert_eq!(fence.lines().count(), 1 + 4 + 6 + 1 + 1);
    assert!(rally.lines().nth(1).unwrap().contains("\t5100\t"));
    let back = formats::read_side_files(Some(&fence), Some(&rally)).unwrap();
    assert_eq!(back, unnamed(&z));
    let (p, q) = formats::side_paths(std::path::Path::new("out/mission.waypoints"));
    assert_eq!(
        (p.to_str(), q.to_str()),
        (
            Some("out/mission.fence.waypoints"),
            Some("out/mission.rally.waypoints")
        )
    );
}

#[test]
fn bad_zones_in_files_name_the_key_or_line() {
    let z = field_zones();
    let text = formats::export_document(Format::QgcPlan, &doc(z.clone()));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["geoFence"]["polygons"][0]["polygon"]
        .as_array_mut()
        .unwrap()
        .truncate(2);
    let err = qgc_plan::parse(&v.to_string(), None)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("geoFence.polygons[0].polygon") && err.contains("at least 3"),
        "{err}"
    );
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["geoFence"]["circles"][0]["circle"]["radius"] = serde_json::json!(-1.0);
    let err = qgc_plan::parse(&v.to_string(), None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("geoFence.circles[0].circle.radius"), "{err}");
    let (fence, _) = formats::side_files(&z).unwrap();
    let cut: String = fence
        .unwrap()
        .lines()
        .take(3)
        .map(|l| format!("{l}\n"))
        .collect();
    let err = formats::read_side_files(Some(&cut), None)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("the fence file") && err.contains("item 0"),
        "{err}"
    );
}
