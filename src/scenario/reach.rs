//! The load-time reach checks' helpers: the limits as an error spells them, and the
//! zones' checks on q0, qF and the path around the inflated zones.

use super::{ScenarioError, ScenarioFile};
use crate::airframe::{Airframe, Dynamics};
use crate::fence::{self, visibility, Fence};

/// The limits of a reach check as its error spells them.
pub(super) fn limits_text(d: &Dynamics, max_speed_mps: f64) -> String {
    let margin = |text: String| {
        if d.tracking_margin < 1.0 {
            format!("{text} × `vehicle.tracking_margin` = {}", d.tracking_margin)
        } else {
            text
        }
    };
    let mut out = String::new();
    if let Some(a) = d.max_acceleration_mps2 {
        let rest = match (d.start_at_rest, d.end_at_rest) {
            (true, true) => " from rest to rest",
            (true, false) => " from rest",
            (false, true) => " to rest",
            (false, false) => "",
        };
        out = format!(
            "{}{rest} and ",
            margin(format!("`vehicle.max_acceleration_mps2` = {a}"))
        );
    }
    out += &margin(format!("`max_speed_mps` = {max_speed_mps}"));
    if d.max_jerk_mps3.is_some() {
        out += " (C11's jerk limit not counted: the reach is a relaxation, so the true \
                shortest horizon may be longer)";
    }
    out
}

/// q0 and qF outside every zone's margin and inside the area less it, and a path around
/// the inflated zones that the vehicle can fly in T (checked only when the straight line
/// enters a zone's margin; the area is convex, so it holds the line when it holds both ends).
pub(super) fn check_fence(
    f: &ScenarioFile,
    fence: &Fence,
    airframe: &Airframe,
) -> Result<(), ScenarioError> {
    if fence.is_empty() {
        return Ok(());
    }
    fence.check_end("start_m", f.start_m)?;
    fence.check_end("end_m", f.end_m)?;
    let blocking = visibility::blocking(fence, f.start_m, f.end_m);
    if blocking.is_empty() {
        return Ok(());
    }
    let zones = blocking
        .iter()
        .map(|&i| fence.zones[i].label.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let margin_m = fence.margin_m;
    let Some(path) = visibility::shortest(fence, f.start_m, f.end_m, 0.0, &[]) else {
        return Err(ScenarioError::NoPath {
            zones,
            margin_m,
            inside: if fence.area.is_some() {
                " inside the area less the margin"
            } else {
                ""
            },
        });
    };
    let length_m = fence::polyline_m(&path);
    let d = airframe.dynamics;
    let speed_limit_mps = d.speed_limit_mps(f.max_speed_mps);
    if d.reaches(length_m, f.duration_s, f.slots, speed_limit_mps) {
        return Ok(());
    }
    Err(ScenarioError::Detour {
        duration_s: f.duration_s,
        zones,
        margin_m,
        length_m,
        reach_m: d.reach_m(f.duration_s, f.slots, speed_limit_mps),
        limits: limits_text(&d, f.max_speed_mps),
        shortest_s: d.shortest_duration_s(length_m, f.slots, speed_limit_mps),
    })
}
