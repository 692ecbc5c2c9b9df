//! What autopilots do to fence and rally items, and what they refuse.
//!
//! Owns ArduPilot's normalisation of FENCE items on download (frame 0, z 0, params 2–4
//! zero: it keeps only the kind, the vertex count or radius and the position) and of RALLY
//! items (altitudes as whole metres, truncated, `_INT` frames as their plain twins), and the check
//! that a fence fits the vehicle (ArduPilot counts a polygon's vertices in one byte: at
//! most 255). PX4 hands both back as stored. Must not: do I/O or know the protocol's
//! messages.

use mavlink::dialects::common::{MavCmd, MavFrame, MavMissionType};

use crate::geofence::{BreachKind, Geofence};
use crate::mission::{Autopilot, MissionItem};
use crate::wire::protocol::ProtoError;
use crate::wire::spelling::ardupilot_frame;

/// The STATUSTEXTs PX4's health checks send (severity CRITICAL) when a geofence is
/// breached with GF_ACTION ≠ 0 (PX4's `src/modules/commander/HealthAndArmingChecks/checks/geofenceCheck.cpp`), with
/// the kind each names. The custom fence (the uploaded polygons and circles) is
/// "approaching or outside": with GF_PREDICT PX4 says it just before the breach.
pub const PX4_BREACH_TEXTS: [(&str, BreachKind); 3] = [
    (
        "Geofence: approaching or outside geofence",
        BreachKind::Boundary,
    ),
    (
        "Geofence: exceeding maximum distance to Home",
        BreachKind::Boundary,
    ),
    (
        "Geofence: exceeding maximum altitude above Home",
        BreachKind::MaxAltitude,
    ),
];

/// The breach a PX4 STATUSTEXT reports, if it begins with one of [`PX4_BREACH_TEXTS`]
/// (each fits STATUSTEXT's 50 characters whole).
pub fn px4_breach(text: &str) -> Option<BreachKind> {
    PX4_BREACH_TEXTS
        .iter()
        .find(|(t, _)| text.starts_with(t))
        .map(|&(_, k)| k)
}

/// The most vertices ArduPilot takes in one polygon (its vertex count is a byte).
pub const ARDUPILOT_MAX_VERTICES: usize = 255;

/// A FENCE or RALLY item as ArduPilot hands it back; other items unchanged.
pub fn ardupilot_zone_view(item: &MissionItem) -> MissionItem {
    let mut out = *item;
    out.current = 0;
    match item.mission_type {
        MavMissionType::MAV_MISSION_TYPE_FENCE => {
            out.frame = MavFrame::MAV_FRAME_GLOBAL;
            out.z = 0.0;
            out.param2 = 0.0;
            out.param3 = 0.0;
            out.param4 = 0.0;
        }
        MavMissionType::MAV_MISSION_TYPE_RALLY => {
            out.frame = ardupilot_frame(item.frame);
            // Whole metres, truncated (ArduCopter 4.7 SITL: 22.6 m came back as 22).
            out.z = item.z.trunc();
            out.param1 = 0.0;
            out.param2 = 0.0;
            out.param3 = 0.0;
            out.param4 = 0.0;
        }
        _ => {}
    }
    out
}

/// True for a polygon vertex whose count ArduPilot cannot hold.
pub fn ardupilot_refuses(item: &MissionItem) -> bool {
    matches!(
        item.command,
        MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
            | MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    ) && item.param1 > ARDUPILOT_MAX_VERTICES as f32
}

/// Checks that `fence` fits a `vehicle`: ArduPilot holds at most 255 vertices a polygon.
///
/// Fails with [`ProtoError::DoesNotFit`] naming the polygon.
pub fn check_fence_fits(fence: &Geofence, vehicle: Option<Autopilot>) -> Result<(), ProtoError> {
    if vehicle != Some(Autopilot::ArduPilot) {
        return Ok(());
    }
    match fence
        .polygons
        .iter()
        .enumerate()
        .find(|(_, p)| p.vertices.len() > ARDUPILOT_MAX_VERTICES)
    {
        Some((i, p)) => Err(ProtoError::DoesNotFit(format!(
            "fence polygon {i} has {} vertices; ArduPilot holds at most {ARDUPILOT_MAX_VERTICES} a polygon",
            p.vertices.len()
        ))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geofence::{rally_mission, FencePolygon, LatLon, Spot};
    use crate::mission::FRAME_RELATIVE_ALT_INT;

    #[test]
    fn px4_s_geofence_texts_name_their_breach_and_nothing_else_does() {
        assert_eq!(
            px4_breach("Geofence: approaching or outside geofence"),
            Some(BreachKind::Boundary)
        );
        assert_eq!(
            px4_breach("Geofence: exceeding maximum altitude above Home"),
            Some(BreachKind::MaxAltitude)
        );
        // PX4's pre-flight refusal and its upload checks are not breaches in flight.
        assert_eq!(px4_breach("Preflight Fail: Vehicle outside geofence"), None);
        assert_eq!(px4_breach("Geofence violation for waypoint 3"), None);
        assert_eq!(px4_breach("Failsafe activated"), None);
    }

    #[test]
    fn ardupilot_keeps_the_meaning_of_fence_and_rally_items() {
        let mut fence = Geofence::default();
        let v = |k: i32| LatLon {
            lat_e7: 100 * k,
            lon_e7: 7 * k,
        };
        fence.polygons.push(FencePolygon {
            inclusion: true,
            vertices: (0..3).map(v).collect(),
            name: None,
        });
        fence.return_point = Some(Spot {
            at: v(9),
            alt_m: 20.0,
            name: None,
        });
        let sent = fence.to_mission().unwrap();
        let got: Vec<_> = sent.items().iter().map(ardupilot_zone_view).collect();
        assert!(got
            .iter()
            .all(|i| i.frame == MavFrame::MAV_FRAME_GLOBAL && i.z == 0.0));
        assert_eq!(got[0].param1, 3.0);
        let mut back = Geofence::from_items(&got).unwrap();
        assert_eq!(back.return_point.as_ref().unwrap().alt_m, 0.0);
        back.return_point.as_mut().unwrap().alt_m = 20.0;
        assert_eq!(back, fence);
        let rally = rally_mission(&[Spot {
            at: v(4),
            alt_m: 22.6,
            name: None,
        }])
        .unwrap();
        assert_eq!(rally.items()[0].frame, FRAME_RELATIVE_ALT_INT);
        let r = ardupilot_zone_view(&rally.items()[0]);
        assert_eq!(
            (r.frame, r.z),
            (MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT, 22.0)
        );
    }

    #[test]
    fn ardupilot_holds_255_vertices_a_polygon() {
        let mut fence = Geofence::default();
        let ring = |n: i32| FencePolygon {
            inclusion: false,
            vertices: (0..n)
                .map(|k| LatLon {
                    lat_e7: k,
                    lon_e7: k * k,
                })
                .collect(),
            name: None,
        };
        fence.polygons.push(ring(255));
        assert_eq!(check_fence_fits(&fence, Some(Autopilot::ArduPilot)), Ok(()));
        fence.polygons.push(ring(256));
        let err = check_fence_fits(&fence, Some(Autopilot::ArduPilot))
            .unwrap_err()
            .to_string();
        assert!(err.contains("polygon 1 has 256 vertices"), "{err}");
        assert_eq!(check_fence_fits(&fence, Some(Autopilot::Px4)), Ok(()));
        let items = fence.to_mission().unwrap();
        assert!(!ardupilot_refuses(&items.items()[0]));
        assert!(ardupilot_refuses(&items.items()[255]));
    }
}
