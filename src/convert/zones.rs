//! A plan's fence and rally points on the Earth: the scenario's area (an inclusion
//! polygon), keep-out zones (exclusion polygons and circles), return point and rally
//! points, placed through the plan's local frame.
//!
//! Vertices are the scenario file's as written (its order, listed open), so every one
//! reaches the files and the vehicle. Must not: write files or know a file format.

use crate::geo::{deg_to_e7, LocalFrame};
use crate::geofence::{FenceCircle, FencePolygon, Geofence, LatLon, Spot, Zones};
use crate::scenario::Scenario;

/// The zones of `scenario` placed by `frame`; the return point flies at the plan's
/// altitude, each rally point at its own (both above home).
pub fn zones(scenario: &Scenario, frame: &LocalFrame) -> Zones {
    let at = |p: [f64; 2]| {
        let g = frame.to_geodetic([p[0], p[1], 0.0]);
        LatLon {
            lat_e7: deg_to_e7(g.lat_deg),
            lon_e7: deg_to_e7(g.lon_deg),
        }
    };
    let file = scenario.file();
    let mut fence = Geofence::default();
    if let Some(area) = &file.area {
        fence.polygons.push(FencePolygon {
            inclusion: true,
            vertices: area.vertices_m.iter().map(|v| at(*v)).collect(),
            name: Some("area".into()),
        });
    }
    for z in &file.keep_out {
        if let Some(vertices) = &z.vertices_m {
            fence.polygons.push(FencePolygon {
                inclusion: false,
                vertices: vertices.iter().map(|v| at(*v)).collect(),
                name: z.name.clone(),
            });
        }
        if let (Some(center), Some(radius_m)) = (z.center_m, z.radius_m) {
            fence.circles.push(FenceCircle {
                inclusion: false,
                center: at(center),
                radius_m: radius_m as f32,
                name: z.name.clone(),
            });
        }
    }
    fence.return_point = scenario.return_m.map(|p| Spot {
        at: at(p),
        alt_m: scenario.altitude_m as f32,
        name: None,
    });
    Zones {
        fence,
        rally: scenario
            .rally
            .iter()
            .map(|r| Spot {
                at: at(r.position_m),
                alt_m: r.alt_m as f32,
                name: r.name.clone(),
            })
            .collect(),
    }
}
