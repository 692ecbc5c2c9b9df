//! GeoJSON (RFC 7946) for map viewers: the planned trajectory, the users and the mission.
//!
//! Owns the layout of the `.geojson` export: a FeatureCollection with the trajectory as a
//! LineString whose times are in `properties.t_s`, each user as a Point with its bits, each
//! positioned mission item as a Point and the flown order as a LineString. Positions are
//! `[longitude, latitude]` in WGS-84 degrees, as RFC 7946 requires, with no altitude (the
//! mission's are relative to home). The fence and rally points follow: each polygon a
//! Polygon whose one ring is closed (its first vertex repeated last, as RFC 7946 requires;
//! the vertices in their fence order), each circle a Point with `radius_m` (GeoJSON has no
//! circle), the return point and each rally point a Point with `alt_m`; every one has
//! `kind` (`area` for an inclusion, `keep_out` for an exclusion, `inclusion_circle`,
//! `keep_out_circle`, `fence_return`, `rally`) and `name` (null without one).
//! [`read_zones`] reads those features back. Must not open files.

use serde_json::{json, Value};

use super::FormatError;

use crate::geo::{deg_to_e7, e7_to_deg};
use crate::geofence::{FenceCircle, FencePolygon, LatLon, Spot, Zones};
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
    /// The fence and rally points (none: no features for them).
    pub zones: &'a Zones,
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
    features.extend(zone_features(layers.zones));
    let collection = json!({"type": "FeatureCollection", "features": features});
    super::to_pretty_json(&collection)
}

fn at(p: &LatLon) -> Value {
    position(e7_to_deg(p.lat_e7), e7_to_deg(p.lon_e7))
}

fn feature(
    geometry: Value,
    kind: &str,
    name: &Option<String>,
    extra: Option<(&str, f32)>,
) -> Value {
    let mut properties = json!({"kind": kind, "name": name});
    if let Some((key, value)) = extra {
        properties[key] = json!(value);
    }
    json!({"type": "Feature", "geometry": geometry, "properties": properties})
}

/// The fence's and rally points' features.
fn zone_features(zones: &Zones) -> Vec<Value> {
    let mut out = Vec::new();
    for p in &zones.fence.polygons {
        let mut ring: Vec<Value> = p.vertices.iter().map(at).collect();
        ring.extend(p.vertices.first().map(at));
        let kind = if p.inclusion { "area" } else { "keep_out" };
        out.push(feature(
            json!({"type": "Polygon", "coordinates": [ring]}),
            kind,
            &p.name,
            None,
        ));
    }
    for c in &zones.fence.circles {
        let kind = if c.inclusion {
            "inclusion_circle"
        } else {
            "keep_out_circle"
        };
        let point = json!({"type": "Point", "coordinates": at(&c.center)});
        out.push(feature(
            point,
            kind,
            &c.name,
            Some(("radius_m", c.radius_m)),
        ));
    }
    let spots = zones.fence.return_point.iter().map(|s| ("fence_return", s));
    for (kind, s) in spots.chain(zones.rally.iter().map(|s| ("rally", s))) {
        let point = json!({"type": "Point", "coordinates": at(&s.at)});
        out.push(feature(point, kind, &s.name, Some(("alt_m", s.alt_m))));
    }
    out
}

fn bad(key: String, message: String) -> FormatError {
    FormatError::Key { key, message }
}

fn lat_lon(v: &Value, key: &str) -> Result<LatLon, FormatError> {
    match v.as_array().map(Vec::as_slice) {
        Some([lon, lat, ..]) => match (lon.as_f64(), lat.as_f64()) {
            (Some(lon), Some(lat)) if lat.abs() <= 90.0 && lon.abs() <= 180.0 => Ok(LatLon {
                lat_e7: deg_to_e7(lat),
                lon_e7: deg_to_e7(lon),
            }),
            _ => Err(bad(
                key.into(),
                format!("{v}, expected [longitude, latitude] in degrees"),
            )),
        },
        _ => Err(bad(
            key.into(),
            format!("{v}, expected [longitude, latitude]"),
        )),
    }
}

fn number(properties: &Value, key: &str, at: &str) -> Result<f32, FormatError> {
    properties[key]
        .as_f64()
        .filter(|v| v.is_finite())
        .map(|v| v as f32)
        .ok_or_else(|| {
            bad(
                format!("{at}.properties.{key}"),
                format!("{}, expected a number", properties[key]),
            )
        })
}

/// Reads the fence and rally points back from a `.geojson` written by [`write()`]: the
/// features whose `kind` names a zone; the trajectory, users and mission are passed over.
///
/// Fails naming the feature: a ring that is not closed or has fewer than 3 vertices, a
/// position that is not `[longitude, latitude]`, a missing `radius_m` or `alt_m`.
pub fn read_zones(text: &str) -> Result<Zones, FormatError> {
    let v: Value = serde_json::from_str(text)?;
    let mut zones = Zones::default();
    let features = v["features"]
        .as_array()
        .map(Vec::as_slice)
        .unwrap_or_default();
    for (i, f) in features.iter().enumerate() {
        let key = format!("features[{i}]");
        let p = &f["properties"];
        let name = p["name"].as_str().map(str::to_string);
        let coordinates = &f["geometry"]["coordinates"];
        let kind = p["kind"].as_str().unwrap_or_default();
        match kind {
            "area" | "keep_out" => {
                let ring = coordinates[0]
                    .as_array()
                    .map(Vec::as_slice)
                    .unwrap_or_default();
                let mut vertices = ring
                    .iter()
                    .enumerate()
                    .map(|(j, c)| lat_lon(c, &format!("{key}.geometry.coordinates[0][{j}]")))
                    .collect::<Result<Vec<_>, _>>()?;
                if vertices.len() < 4 || vertices.first() != vertices.last() {
                    return Err(bad(
                        format!("{key}.geometry.coordinates[0]"),
                        "expected a closed ring of at least 3 vertices (the first repeated last)"
                            .into(),
                    ));
                }
                vertices.pop();
                zones.fence.polygons.push(FencePolygon {
                    inclusion: kind == "area",
                    vertices,
                    name,
                });
            }
            "inclusion_circle" | "keep_out_circle" => zones.fence.circles.push(FenceCircle {
                inclusion: kind == "inclusion_circle",
                center: lat_lon(coordinates, &format!("{key}.geometry.coordinates"))?,
                radius_m: number(p, "radius_m", &key)?,
                name,
            }),
            "fence_return" | "rally" => {
                let spot = Spot {
                    at: lat_lon(coordinates, &format!("{key}.geometry.coordinates"))?,
                    alt_m: number(p, "alt_m", &key)?,
                    name,
                };
                if kind == "rally" {
                    zones.rally.push(spot);
                } else {
                    zones.fence.return_point = Some(spot);
                }
            }
            _ => {}
        }
    }
    Ok(zones)
}
