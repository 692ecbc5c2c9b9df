//! The `.plan` spelling of the fence and rally points: QGroundControl's `geoFence`
//! (version 2: `polygons` of `{inclusion, polygon: [[lat, lon], …], version: 1}` listed
//! open, `circles` of `{circle: {center: [lat, lon], radius}, inclusion, version: 1}`,
//! and `breachReturn` `[lat, lon, alt]` when there is a return point) and `rallyPoints`
//! (version 2: `points` `[[lat, lon, alt], …]`, altitudes above home). Degrees are the
//! degE7 integers over 1e7, so they read back as the same integers. Must not: open files.

use serde_json::{json, Value};

use super::FormatError;
use crate::geo::e7_to_deg;
use crate::geofence::{FenceCircle, FencePolygon, Geofence, LatLon, Spot, Zones};

fn lat_lon(p: &LatLon) -> [f64; 2] {
    [e7_to_deg(p.lat_e7), e7_to_deg(p.lon_e7)]
}

fn spot(s: &Spot) -> Value {
    let [lat, lon] = lat_lon(&s.at);
    json!([lat, lon, s.alt_m])
}

/// `geoFence` for `fence`: empty lists when there is none.
pub(super) fn write_fence(fence: &Geofence) -> Value {
    let polygons: Vec<Value> = fence
        .polygons
        .iter()
        .map(|p| {
            json!({
                "inclusion": p.inclusion,
                "polygon": p.vertices.iter().map(lat_lon).collect::<Vec<_>>(),
                "version": 1,
            })
        })
        .collect();
    let circles: Vec<Value> = fence
        .circles
        .iter()
        .map(|c| {
            json!({
                "circle": {"center": lat_lon(&c.center), "radius": c.radius_m},
                "inclusion": c.inclusion,
                "version": 1,
            })
        })
        .collect();
    let mut out = json!({"circles": circles, "polygons": polygons, "version": 2});
    if let Some(r) = &fence.return_point {
        out["breachReturn"] = spot(r);
    }
    out
}

/// `rallyPoints` for `points`.
pub(super) fn write_rally(points: &[Spot]) -> Value {
    json!({"points": points.iter().map(spot).collect::<Vec<_>>(), "version": 2})
}

fn key_error(key: &str, message: impl Into<String>) -> FormatError {
    FormatError::Key {
        key: key.into(),
        message: message.into(),
    }
}

fn number(v: &Value, key: &str) -> Result<f64, FormatError> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| key_error(key, format!("{v}, expected a number")))
}

fn e7(v: &Value, key: &str) -> Result<i32, FormatError> {
    let deg = number(v, key)?;
    if deg.abs() > 180.0 {
        return Err(key_error(
            key,
            format!("{deg} degrees, expected within ±180"),
        ));
    }
    Ok(crate::geo::deg_to_e7(deg))
}

fn array<'a>(v: &'a Value, key: &str, len: Option<usize>) -> Result<&'a [Value], FormatError> {
    let a = v
        .as_array()
        .ok_or_else(|| key_error(key, format!("{v}, expected an array")))?;
    match len {
        Some(n) if a.len() != n => {
            Err(key_error(key, format!("{} numbers, expected {n}", a.len())))
        }
        _ => Ok(a),
    }
}

fn point(v: &Value, key: &str) -> Result<LatLon, FormatError> {
    let a = array(v, key, None)?;
    if a.len() < 2 {
        return Err(key_error(
            key,
            format!("{v}, expected [latitude, longitude]"),
        ));
    }
    Ok(LatLon {
        lat_e7: e7(&a[0], key)?,
        lon_e7: e7(&a[1], key)?,
    })
}

fn read_spot(v: &Value, key: &str) -> Result<Spot, FormatError> {
    let a = array(v, key, Some(3))?;
    Ok(Spot {
        at: point(v, key)?,
        alt_m: number(&a[2], key)? as f32,
        name: None,
    })
}

fn inclusion(v: &Value, key: &str) -> Result<bool, FormatError> {
    // QGroundControl and MAVSDK read a missing flag as an inclusion.
    match v.get("inclusion") {
        None => Ok(true),
        Some(Value::Bool(b)) => Ok(*b),
        Some(other) => Err(key_error(
            &format!("{key}.inclusion"),
            format!("{other}, expected true or false"),
        )),
    }
}

/// Reads `geoFence` and `rallyPoints` (both required, as MAVSDK requires them).
///
/// Fails naming the key: a version other than 2, a polygon of fewer than 3 vertices, a
/// radius not > 0, a position that is not `[lat, lon]` in degrees.
pub(super) fn read(f: &Value, r: &Value) -> Result<Zones, FormatError> {
    let mut zones = Zones::default();
    let list = |section: &Value, key: &str| -> Result<Vec<Value>, FormatError> {
        match section.get(key) {
            None => Ok(Vec::new()),
            Some(v) => Ok(array(v, key, None)?.to_vec()),
        }
    };
    {
        check_version(f, "geoFence.version")?;
        for (i, p) in list(f, "polygons")?.iter().enumerate() {
            let key = format!("geoFence.polygons[{i}]");
            let vertices = array(
                p.get("polygon").unwrap_or(&Value::Null),
                &format!("{key}.polygon"),
                None,
            )?
            .iter()
            .enumerate()
            .map(|(j, v)| point(v, &format!("{key}.polygon[{j}]")))
            .collect::<Result<Vec<_>, _>>()?;
            if vertices.len() < 3 {
                return Err(key_error(
                    &format!("{key}.polygon"),
                    format!("{} vertices, expected at least 3", vertices.len()),
                ));
            }
            zones.fence.polygons.push(FencePolygon {
                inclusion: inclusion(p, &key)?,
                vertices,
                name: None,
            });
        }
        for (i, c) in list(f, "circles")?.iter().enumerate() {
            let key = format!("geoFence.circles[{i}]");
            let circle = c.get("circle").unwrap_or(&Value::Null);
            let radius = number(
                circle.get("radius").unwrap_or(&Value::Null),
                &format!("{key}.circle.radius"),
            )?;
            if radius <= 0.0 {
                return Err(key_error(
                    &format!("{key}.circle.radius"),
                    format!("{radius}, expected > 0 m"),
                ));
            }
            zones.fence.circles.push(FenceCircle {
                inclusion: inclusion(c, &key)?,
                center: point(
                    circle.get("center").unwrap_or(&Value::Null),
                    &format!("{key}.circle.center"),
                )?,
                radius_m: radius as f32,
                name: None,
            });
        }
        if let Some(r) = f.get("breachReturn") {
            zones.fence.return_point = Some(read_spot(r, "geoFence.breachReturn")?);
        }
    }
    {
        check_version(r, "rallyPoints.version")?;
        for (i, p) in list(r, "points")?.iter().enumerate() {
            zones
                .rally
                .push(read_spot(p, &format!("rallyPoints.points[{i}]"))?);
        }
    }
    Ok(zones)
}

fn check_version(section: &Value, key: &str) -> Result<(), FormatError> {
    match section.get("version").and_then(Value::as_u64) {
        Some(2) => Ok(()),
        _ => Err(key_error(
            key,
            format!(
                "version {}, this mavplan reads 2",
                section.get("version").unwrap_or(&Value::Null)
            ),
        )),
    }
}
