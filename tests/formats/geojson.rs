//! GeoJSON export: RFC 7946 shape ([longitude, latitude], a FeatureCollection, no crs),
//! the trajectory's times in its properties, users with their bits, and a golden file.

use crate::common::{golden, sample_mission};
use mavplan::formats::geojson::{self, Layers, Site, TrackPoint};

fn layers_text() -> String {
    let trajectory = [
        TrackPoint {
            t_s: 0.0,
            lat_deg: -35.363261,
            lon_deg: 149.16523,
        },
        TrackPoint {
            t_s: 1.0,
            lat_deg: -35.3632,
            lon_deg: 149.1653,
        },
    ];
    let users = [Site {
        name: "s1".into(),
        lat_deg: -35.3631,
        lon_deg: 149.1651,
        bits: 2e6,
    }];
    let mission = sample_mission(true);
    geojson::write(&Layers {
        trajectory: &trajectory,
        altitude_m: 10.0,
        users: &users,
        mission: &mission,
        zones: &Default::default(),
    })
}

#[test]
fn rfc_7946_layout() {
    let v: serde_json::Value = serde_json::from_str(&layers_text()).unwrap();
    assert_eq!(v["type"], "FeatureCollection");
    assert!(v.get("crs").is_none());
    let f = v["features"].as_array().unwrap();
    assert_eq!(f[0]["geometry"]["type"], "LineString");
    assert_eq!(
        f[0]["geometry"]["coordinates"][0],
        serde_json::json!([149.16523, -35.363261])
    );
    assert_eq!(f[0]["properties"]["t_s"], serde_json::json!([0.0, 1.0]));
    assert_eq!(
        f[1]["properties"],
        serde_json::json!({"kind": "user", "name": "s1", "bits": 2e6})
    );
    let items: Vec<_> = f
        .iter()
        .filter(|x| x["properties"]["kind"] == "mission_item")
        .collect();
    // Home, takeoff, three waypoints and the loiter have positions; speed commands do not.
    assert_eq!(items.len(), 6);
    assert_eq!(items[3]["properties"]["hold_s"], 2.5);
    assert_eq!(f.last().unwrap()["properties"]["kind"], "mission_path");
}

#[test]
fn golden_geojson() {
    golden("sample.geojson", &layers_text());
}
