//! GeoJSON (RFC 7946) for map viewers: the planned trajectory, the users and the mission.
//!
//! Owns the layout of the `.geojson` export: a FeatureCollection with the trajectory as a
//! LineString whose times are in `properties.t_s`, each user as a Point with its bits, each
//! positioned mission item as a Point and the flown order as a LineString. Positions are
//! `[longitude, latitude]` in WGS-84 degrees, as RFC 7946 requires, with no altitude (the
//! mission's are relative to home). Write only; must not open files.

use serde_json::{json, Value};

use crate::geo::e7_to_deg;
use crate::mission::{command_id, is_global_frame, Mission};
use mavlink::dialects::common::MavCmd;

/// One trajectory point, already in WGS-84.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    pub t_s: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
}

/// A ground user, already in WGS-84.
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    pub name: String,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub bits: f64,
}

/// What the map shows.
#[derive(Debug, Clone, Copy)]
pub struct Layers<'a> {
    pub trajectory: &'a [TrackPoint],
    pub altitude_m: f64,
    pub users: &'a [Site],
    pub mission: &'a Mission,
}

fn position(lat_deg: f64, lon_deg: f64) -> Value {
    json!([lon_deg, lat_deg])
}

/// Writes the layers as one pretty-printed FeatureCollection.
pub fn write(layers: &Layers<'_>) -> String {
    let mut features = vec![json!({
        "type": "Feature",
        "geometry": {
            "type": "LineString",
            "coordinates": layers.trajectory.iter()
                .map(|p| position(p.lat_deg, p.lon_deg)).collect::<Vec<_>>(),
        },
        "properties": {
            "kind": "trajectory",
            "altitude_m": layers.altitude_m,
            "t_s": layers.trajectory.iter().map(|p| p.t_s).collect::<Vec<_>>(),
        },
    })];
    features.extend(layers.users.iter().map(|u| {
        json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": position(u.lat_deg, u.lon_deg)},
            "properties": {"kind": "user", "name": u.name, "bits": u.bits},
        })
    }));
    let placed: Vec<_> = layers
        .mission
        .items()
        .iter()
        .filter(|i| is_global_frame(i.frame) && (i.x != 0 || i.y != 0))
        .collect();
    features.extend(placed.iter().map(|i| {
        let mut properties = json!({
            "kind": "mission_item",
            "seq": i.seq,
            "command": command_id(i.command),
            "altitude_m": i.z,
        });
        if i.command == MavCmd::MAV_CMD_NAV_WAYPOINT && i.param1.is_finite() {
            properties["hold_s"] = json!(i.param1);
        }
        json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": position(e7_to_deg(i.x), e7_to_deg(i.y))},
            "properties": properties,
        })
    }));
    features.push(json!({
        "type": "Feature",
        "geometry": {
            "type": "LineString",
            "coordinates": placed.iter()
                .map(|i| position(e7_to_deg(i.x), e7_to_deg(i.y))).collect::<Vec<_>>(),
        },
        "properties": {"kind": "mission_path"},
    }));
    let collection = json!({"type": "FeatureCollection", "features": features});
    super::to_pretty_json(&collection)
}
