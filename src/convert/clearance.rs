//! The mission against the fence: legs that keep the margin, or a refusal.
//!
//! Owns: adding the plan's own points as waypoints where a leg would cut a zone's margin
//! (its chord between two waypoints leaving the plan toward a zone), and the final check
//! of the take-off point, the run-up and every leg of the mission as its items say
//! (decoded from degE7) against every zone and the area, with the full margin.
//! Must not: loosen anything: a leg that cannot keep the margin is refused, naming it
//! and the zone.
use super::resample::Mark;
use super::route::Route;
use super::ConvertError;
use crate::fence::Fence;
use crate::system::Timed;

/// `marks` with the plan's points added between any two consecutive ones (q0 before the
/// first) whose leg comes closer than the margin to a zone or the area's edge: the plan's
/// own segments keep it. Returns the marks and how many were added.
pub(super) fn fenced_marks(plan: Timed<'_>, marks: Vec<Mark>, fence: &Fence) -> (Vec<Mark>, usize) {
    if fence.is_empty() {
        return (marks, 0);
    }
    let n = plan.points_m.len() - 1;
    let index_after = |t: f64| ((t / plan.slot_s) + 1e-9).floor() as usize + 1;
    let mut out = Vec::with_capacity(marks.len());
    let mut added = 0;
    let (mut from, mut left_s) = (plan.points_m[0], 0.0);
    for m in marks {
        if !keeps(fence, from, m.at_m) {
            let first = index_after(left_s);
            for i in first..n {
                let t = plan.t_s(i);
                if t >= m.arrive_s - 1e-9 * plan.slot_s {
                    break;
                }
                out.push(Mark {
                    at_m: plan.points_m[i],
                    arrive_s: t,
                    depart_s: t,
                    hold: false,
                    lead_in: false,
                });
                added += 1;
            }
        }
        (from, left_s) = (m.at_m, m.depart_s);
        out.push(m);
    }
    (out, added)
}

/// Whether the segment `a`–`b` keeps the margin from every zone and inside the area.
fn keeps(fence: &Fence, a: [f64; 2], b: [f64; 2]) -> bool {
    first_breach(fence, a, b).is_none()
}

/// The zone (or the area) whose margin the segment `a`–`b` enters, with its clearance.
fn first_breach(fence: &Fence, a: [f64; 2], b: [f64; 2]) -> Option<(String, f64)> {
    let margin = fence.margin_m;
    if let Some((zone, c)) = fence.nearest_zone(a, b).filter(|(_, c)| *c < margin) {
        return Some((zone.label.clone(), c));
    }
    let inside = fence.inside_area_m(a).min(fence.inside_area_m(b));
    (inside < margin).then(|| ("the area".to_string(), inside))
}

/// Checks the take-off point, the run-up and every leg of `flown` (the mission's items,
/// decoded) against the fence with the full margin.
///
/// Errors: [`ConvertError::Fence`] naming the first leg (or the run-up, or the take-off
/// point) and the zone.
pub(super) fn check(flown: &Route, fence: &Fence) -> Result<(), ConvertError> {
    let breach = |what: String, (zone, clearance_m): (String, f64)| ConvertError::Fence {
        what,
        zone,
        clearance_m,
        margin_m: fence.margin_m,
    };
    let start = flown.start_m;
    if let Some(b) = first_breach(fence, start, start) {
        return Err(breach("the take-off point (home)".into(), b));
    }
    let mut from = start;
    for (i, leg) in flown.legs.iter().enumerate() {
        if let Some(b) = first_breach(fence, from, leg.to_m) {
            let what = match (flown.run_up, i) {
                (true, 0) => "the run-up".to_string(),
                (true, i) => format!("leg {i} (to waypoint {i})"),
                (false, i) => format!("leg {} (to waypoint {})", i + 1, i + 1),
            };
            return Err(breach(what, b));
        }
        from = leg.to_m;
    }
    Ok(())
}
