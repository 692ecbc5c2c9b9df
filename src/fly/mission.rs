//! Does a mission fly this plan? It must start at q0 (its first waypoint after a run-up, or
//! its take-off point when it takes off over q0) and end at qF (its last waypoint), and its
//! take-off point and altitude are what the flight sequence needs.
//!
//! Owns the agreement check between a mission and the plan it is flown against, in the
//! plan's local frame. Must not: read files or talk to the vehicle.

use mavlink::dialects::common::MavCmd;

use crate::convert::vehicle::Vehicle;
use crate::convert::{route_from_mission, RouteError};
use crate::geo::LocalFrame;
use crate::mission::Mission;
use crate::plane::dist;

/// A waypoint further than this from q0 or qF does not fly the plan.
pub const AGREE_M: f64 = 1.0;

/// Why a mission does not fly the plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionPlanError {
    /// No NAV_TAKEOFF item.
    #[error("the mission has no NAV_TAKEOFF item")]
    NoTakeoff,
    /// No NAV_WAYPOINT after the take-off.
    #[error("the mission has no NAV_WAYPOINT after its NAV_TAKEOFF")]
    NoWaypoint,
    /// The first or last waypoint is not q0 or qF.
    #[error("the mission's {which} waypoint (east {east_m:.2} m, north {north_m:.2} m) is {distance_m:.2} m from the plan's {point} at ({x_m:.2}, {y_m:.2}); expected within {AGREE_M} m")]
    Disagree {
        which: &'static str,
        point: &'static str,
        east_m: f64,
        north_m: f64,
        x_m: f64,
        y_m: f64,
        distance_m: f64,
    },
}

/// What the flight needs to know of a mission that flies the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agreed {
    /// Where the vehicle takes off (the NAV_TAKEOFF's position; the converter puts home
    /// and the run-up's start there), local metres.
    pub takeoff_m: [f64; 2],
    /// The take-off altitude above home, metres.
    pub takeoff_alt_m: f64,
}

/// Checks that `mission` flies from `q0_m` to `qf_m` in `frame`: its take-off point or else
/// its first NAV_WAYPOINT after the NAV_TAKEOFF within [`AGREE_M`] of q0, its last one
/// within it of qF.
///
/// Fails when it has no take-off or no waypoint, or either end is elsewhere.
pub fn agree(
    mission: &Mission,
    frame: &LocalFrame,
    q0_m: [f64; 2],
    qf_m: [f64; 2],
) -> Result<Agreed, MissionPlanError> {
    // The replay's reading of the items: positions only, so its vehicle does not matter.
    let route =
        route_from_mission(mission, frame, false, &Vehicle::ARDUCOPTER).map_err(|e| match e {
            RouteError::NoTakeoff => MissionPlanError::NoTakeoff,
            // Reading the items never replays, so it never finds no arrival.
            RouteError::NoWaypoint | RouteError::NeverArrives => MissionPlanError::NoWaypoint,
        })?;
    let (Some(first), Some(last)) = (route.legs.first(), route.legs.last()) else {
        return Err(MissionPlanError::NoWaypoint);
    };
    // A mission without a run-up takes off over q0 and leaves it from rest: its path
    // starts at the take-off point, and its first waypoint is already along the plan.
    let start_m = if dist(route.start_m, q0_m) <= AGREE_M {
        route.start_m
    } else {
        first.to_m
    };
    for (which, point, p, q) in [
        ("first", "q0", start_m, q0_m),
        ("last", "qF", last.to_m, qf_m),
    ] {
        let distance_m = dist(p, q);
        if distance_m > AGREE_M {
            return Err(MissionPlanError::Disagree {
                which,
                point,
                east_m: p[0],
                north_m: p[1],
                x_m: q[0],
                y_m: q[1],
                distance_m,
            });
        }
    }
    let takeoff_alt_m = mission
        .items()
        .iter()
        .find(|i| i.command == MavCmd::MAV_CMD_NAV_TAKEOFF)
        .map_or(0.0, |t| f64::from(t.z));
    Ok(Agreed {
        takeoff_m: route.start_m,
        takeoff_alt_m,
    })
}
