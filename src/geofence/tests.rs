use super::*;

/// Zones with every kind of fence item and two rally points (names as a file would
/// carry them).
pub(crate) fn sample() -> Zones {
    let at = |lat: i32, lon: i32| LatLon {
        lat_e7: 518_093_400 + lat,
        lon_e7: -3_725_900 + lon,
    };
    Zones {
        fence: Geofence {
            polygons: vec![
                FencePolygon {
                    inclusion: true,
                    vertices: vec![
                        at(-4500, -3600),
                        at(-4500, 18000),
                        at(5400, 18000),
                        at(5400, -3600),
                    ],
                    name: Some("area".into()),
                },
                FencePolygon {
                    inclusion: false,
                    vertices: vec![
                        at(3200, 10000),
                        at(3200, 11500),
                        at(3700, 11500),
                        at(3700, 10600),
                        at(4600, 10600),
                        at(4600, 10000),
                    ],
                    name: Some("barn".into()),
                },
            ],
            circles: vec![FenceCircle {
                inclusion: false,
                center: at(1100, 8800),
                radius_m: 15.0,
                name: Some("mast".into()),
            }],
            return_point: Some(Spot {
                at: at(100, 100),
                alt_m: 20.0,
                name: None,
            }),
        },
        rally: vec![
            Spot {
                at: at(100, 100),
                alt_m: 20.0,
                name: Some("gate".into()),
            },
            Spot {
                at: at(-900, 17000),
                alt_m: 25.5,
                name: None,
            },
        ],
    }
}

/// `zones` without names (what the wire and the name-less formats keep).
pub(crate) fn unnamed(zones: &Zones) -> Zones {
    let mut z = zones.clone();
    z.fence.polygons.iter_mut().for_each(|p| p.name = None);
    z.fence.circles.iter_mut().for_each(|c| c.name = None);
    if let Some(r) = &mut z.fence.return_point {
        r.name = None;
    }
    z.rally.iter_mut().for_each(|r| r.name = None);
    z
}

#[test]
fn fence_and_rally_items_round_trip_every_vertex() {
    let z = sample();
    z.check().unwrap();
    let fence = z.fence.to_mission().unwrap();
    assert_eq!(fence.len(), 4 + 6 + 1 + 1);
    assert_eq!(fence.mission_type(), MavMissionType::MAV_MISSION_TYPE_FENCE);
    let first = fence.items()[0];
    assert_eq!(
        (first.command, first.param1, first.frame),
        (
            MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            4.0,
            MavFrame::MAV_FRAME_GLOBAL
        )
    );
    assert_eq!(
        fence.items()[4].command,
        MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    );
    assert_eq!(
        (fence.items()[10].command, fence.items()[10].param1),
        (MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 15.0)
    );
    assert_eq!(
        fence.items()[11].command,
        MavCmd::MAV_CMD_NAV_FENCE_RETURN_POINT
    );
    let rally = rally_mission(&z.rally).unwrap();
    assert_eq!(rally.mission_type(), MavMissionType::MAV_MISSION_TYPE_RALLY);
    assert_eq!(rally.items()[1].z, 25.5);
    let back = Zones {
        fence: Geofence::from_items(fence.items()).unwrap(),
        rally: rally_from_items(rally.items()).unwrap(),
    };
    assert_eq!(back, unnamed(&z));
    assert_eq!(compare(&z, &back), Ok(()));
}

#[test]
fn bad_fence_items_are_named() {
    let fence = sample().fence.to_mission().unwrap();
    let mut items = fence.items().to_vec();
    items[0].param1 = 2.0;
    let err = Geofence::from_items(&items).unwrap_err().to_string();
    assert!(err.contains("item 0") && err.contains(">= 3"), "{err}");
    let mut items = fence.items().to_vec();
    items[0].param1 = 5.0; // the run is 4 long before the exclusion polygon starts
    items[1].param1 = 5.0;
    items[2].param1 = 5.0;
    items[3].param1 = 5.0;
    let err = Geofence::from_items(&items).unwrap_err().to_string();
    assert!(err.contains("does not match"), "{err}");
    let err = Geofence::from_items(&items[..2]).unwrap_err().to_string();
    assert!(err.contains("runs past"), "{err}");
    let mut items = fence.items().to_vec();
    items[10].param1 = 0.0;
    assert!(matches!(
        Geofence::from_items(&items),
        Err(ZonesError::Radius { seq: 10, .. })
    ));
    let mut items = fence.items().to_vec();
    items[11].command = MavCmd::MAV_CMD_NAV_WAYPOINT;
    assert!(matches!(
        Geofence::from_items(&items),
        Err(ZonesError::Command { seq: 11, .. })
    ));
    let mut rally = rally_mission(&sample().rally).unwrap().into_items();
    rally[1].frame = MavFrame::MAV_FRAME_GLOBAL;
    assert!(matches!(
        rally_from_items(&rally),
        Err(ZonesError::Frame { seq: 1, .. })
    ));
}

#[test]
fn comparison_is_by_meaning_and_names_each_difference() {
    let z = sample();
    let mut got = unnamed(&z);
    got.rally[1].alt_m = 26.0; // whole metres, as ArduPilot keeps them
    got.fence.return_point.as_mut().unwrap().alt_m = 0.0; // ArduPilot keeps no altitude
    assert_eq!(compare(&z, &got), Ok(()));
    got.fence.polygons[1].vertices[3].lat_e7 += 1;
    got.fence.circles[0].radius_m = 16.0;
    got.rally.pop();
    let err = compare(&z, &got).unwrap_err().to_string();
    assert!(err.contains("polygon 1: vertices"), "{err}");
    assert!(err.contains("circle 0"), "{err}");
    assert!(err.contains("2 rally points sent, 1 held"), "{err}");
}

#[test]
fn zones_off_the_earth_or_degenerate_are_refused() {
    let mut z = sample();
    z.fence.polygons[0].vertices.truncate(2);
    assert!(z
        .check()
        .unwrap_err()
        .to_string()
        .contains("polygon 0: 2 vertices"));
    let mut z = sample();
    z.fence.circles[0].radius_m = -1.0;
    assert!(z.check().unwrap_err().to_string().contains("circle 0"));
    let mut z = sample();
    z.rally[0].at.lat_e7 = 950_000_000;
    assert!(z.check().unwrap_err().to_string().contains("rally point 0"));
}
