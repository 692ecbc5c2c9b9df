//! The paper's benchmark trajectories: Scheme 1 (straight line) and Scheme 2 (half circle).
//!
//! Owns: the geometry of both, and their feasibility (speed limit).
//! Must not: allocate (callers pair them with [`super::allocate`]).
use super::program::straight_line;
use super::PlannerError;
use crate::plane::{dist, dot, sub};
use crate::scenario::Scenario;
use crate::system::Trajectory;

fn span_m(s: &Scenario) -> f64 {
    dist(s.start_m, s.end_m)
}

/// Scheme 1: q0 → qF on a straight line at constant speed.
///
/// Errors: infeasible when ‖qF − q0‖ > Vmax·T (the message gives the shortest T).
pub fn straight(s: &Scenario) -> Result<Trajectory, PlannerError> {
    let length_m = span_m(s);
    if length_m > s.max_speed_mps * s.duration_s {
        return Err(PlannerError::Infeasible {
            reason: format!(
                "the straight line is {length_m} m, longer than Vmax·T = {} m; the shortest feasible duration is {} s",
                s.max_speed_mps * s.duration_s,
                length_m / s.max_speed_mps
            ),
        });
    }
    Ok(straight_line(s))
}

/// Scheme 2: the half circle with diameter q0–qF at constant speed, bulging toward the
/// bit-weighted centroid of the users (to the left of q0 → qF on a tie).
///
/// Errors: infeasible when q0 = qF (no diameter) or when the arc, π‖qF − q0‖/2, is
/// longer than Vmax·T.
pub fn semicircle(s: &Scenario) -> Result<Trajectory, PlannerError> {
    let length_m = span_m(s);
    if length_m == 0.0 {
        return Err(PlannerError::Infeasible {
            reason: "q0 = qF: the half circle has no diameter".into(),
        });
    }
    let arc_m = std::f64::consts::PI * length_m / 2.0;
    if arc_m > s.max_speed_mps * s.duration_s {
        return Err(PlannerError::Infeasible {
            reason: format!(
                "the half circle is {arc_m} m, longer than Vmax·T = {} m",
                s.max_speed_mps * s.duration_s
            ),
        });
    }
    let centre = [
        (s.start_m[0] + s.end_m[0]) / 2.0,
        (s.start_m[1] + s.end_m[1]) / 2.0,
    ];
    let radius = length_m / 2.0;
    let e = [
        (s.start_m[0] - centre[0]) / radius,
        (s.start_m[1] - centre[1]) / radius,
    ];
    // Left normal of the direction of travel (−e), then flip toward the centroid.
    let left = [e[1], -e[0]];
    let bits: f64 = s.users.iter().map(|u| u.bits).sum();
    let centroid = s.users.iter().fold([0.0, 0.0], |c, u| {
        [
            c[0] + u.bits * u.position_m[0] / bits,
            c[1] + u.bits * u.position_m[1] / bits,
        ]
    });
    let side = dot(sub(centroid, centre), left);
    let normal = if side >= 0.0 {
        left
    } else {
        [-left[0], -left[1]]
    };
    let n = s.slots;
    Ok((0..=n)
        .map(|i| {
            if i == 0 {
                return s.start_m;
            }
            if i == n {
                return s.end_m;
            }
            let theta = std::f64::consts::PI * i as f64 / n as f64;
            let (sin, cos) = theta.sin_cos();
            [
                centre[0] + radius * (cos * e[0] + sin * normal[0]),
                centre[1] + radius * (cos * e[1] + sin * normal[1]),
            ]
        })
        .collect())
}
