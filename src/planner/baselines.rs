//! The paper's benchmark trajectories: Scheme 1 (straight line) and Scheme 2 (half circle).
//!
//! Owns: the geometry of both, their timing and their feasibility (speed limit, and the
//! vehicle's acceleration and jerk limits and rest at the ends, C9, C10 and C11, each at
//! the tracking margin's share). Without a limit both are flown at constant speed, as in
//! the paper; with one, each keeps its path and is re-timed with the fastest trapezoidal
//! speed profile (an S-curve under a jerk limit) that meets C6, C9, C10, C11 and ends at T.
//! Must not: allocate (callers pair them with [`super::allocate`]).
use super::profile::{least_covering, Profile};
use super::program::straight_line;
use super::PlannerError;
use crate::airframe::Dynamics;
use crate::plane::{dist, dot, lerp, norm, sub};
use crate::scenario::Scenario;
use crate::system::{self, Trajectory};

/// Ramp accelerations tried for a curved path, as fractions j/RAMP_STEPS of a_max
/// (j = RAMP_STEPS down to 1): the fastest whose sampled path meets C9 is kept.
const RAMP_STEPS: usize = 64;

/// Relative slack on C6, C9 and C10 when judging a re-timed path: rounding only, far
/// inside the checker's [`super::FEASIBILITY_TOL`].
const RETIME_TOL: f64 = 1e-9;

fn span_m(s: &Scenario) -> f64 {
    dist(s.start_m, s.end_m)
}

/// Scheme 1: q0 → qF on a straight line, at constant speed or, under an acceleration
/// limit, on the fastest trapezoidal speed profile that meets C9 and C10.
///
/// Errors: infeasible when ‖qF − q0‖ > Vmax·T (the message gives the shortest T), or
/// beyond the reach of the acceleration limit in T (which the scenario already rejects).
pub fn straight(s: &Scenario) -> Result<Trajectory, PlannerError> {
    let length_m = span_m(s);
    let speed_mps = s.speed_limit_mps();
    if length_m > speed_mps * s.duration_s {
        return Err(PlannerError::Infeasible {
            reason: format!(
                "the straight line is {length_m} m, longer than Vmax·T = {} m; the shortest feasible duration is {} s",
                speed_mps * s.duration_s,
                length_m / speed_mps
            ),
        });
    }
    if !s.airframe.dynamics.limited() {
        return Ok(straight_line(s));
    }
    retimed(s, "the straight line", length_m, |w| {
        lerp(s.start_m, s.end_m, w)
    })
}

/// Scheme 2: the half circle with diameter q0–qF, bulging toward the bit-weighted
/// centroid of the users (to the left of q0 → qF on a tie), at constant speed or, under an
/// acceleration limit, on the fastest trapezoidal speed profile that meets C9 (turning
/// included) and C10.
///
/// Errors: infeasible when q0 = qF (no diameter), when the arc, π‖qF − q0‖/2, is
/// longer than Vmax·T, or when no trapezoidal profile flies it within a_max in T.
pub fn semicircle(s: &Scenario) -> Result<Trajectory, PlannerError> {
    let length_m = span_m(s);
    if length_m == 0.0 {
        return Err(PlannerError::Infeasible {
            reason: "q0 = qF: the half circle has no diameter".into(),
        });
    }
    let arc_m = std::f64::consts::PI * length_m / 2.0;
    if arc_m > s.speed_limit_mps() * s.duration_s {
        return Err(PlannerError::Infeasible {
            reason: format!(
                "the half circle is {arc_m} m, longer than Vmax·T = {} m",
                s.speed_limit_mps() * s.duration_s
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
    // The point at angle θ from q0 around the centre, toward the users.
    let on_arc = |theta: f64| {
        let (sin, cos) = theta.sin_cos();
        [
            centre[0] + radius * (cos * e[0] + sin * normal[0]),
            centre[1] + radius * (cos * e[1] + sin * normal[1]),
        ]
    };
    if s.airframe.dynamics.limited() {
        return retimed(s, "the half circle", arc_m, |w| {
            on_arc(std::f64::consts::PI * w)
        });
    }
    Ok((0..=n)
        .map(|i| {
            if i == 0 {
                return s.start_m;
            }
            if i == n {
                return s.end_m;
            }
            on_arc(std::f64::consts::PI * i as f64 / n as f64)
        })
        .collect())
}

/// The path `point_at(w)` from q0 to qF (w the fraction of its `length_m` flown), on the
/// slot clock: at constant speed, or under an acceleration or jerk limit as [`retimed`]
/// times it.
///
/// Errors: infeasible when the path is longer than m·Vmax·T, or no ramp flies it in T.
pub(super) fn timed_path(
    s: &Scenario,
    what: &str,
    length_m: f64,
    point_at: impl Fn(f64) -> [f64; 2],
) -> Result<Trajectory, PlannerError> {
    let reach_m = s.speed_limit_mps() * s.duration_s;
    if length_m > reach_m {
        return Err(PlannerError::Infeasible {
            reason: format!("{what} is {length_m} m, longer than Vmax·T = {reach_m} m"),
        });
    }
    if s.airframe.dynamics.limited() {
        return retimed(s, what, length_m, point_at);
    }
    let n = s.slots;
    let mut q: Trajectory = (0..=n).map(|i| point_at(i as f64 / n as f64)).collect();
    q[0] = s.start_m;
    q[n] = s.end_m;
    Ok(q)
}

/// Why the fixed path `q` of a baseline does not exist with the zones: the first zone
/// whose margin it enters ("crosses keep_out 'NAME'"), or the area it leaves.
pub fn crossing(s: &Scenario, q: &[[f64; 2]]) -> Option<PlannerError> {
    let margin_m = s.fence.margin_m;
    let reason = if let Some(w) = system::zone_clearance(s, q).filter(|w| w.clearance_m < margin_m)
    {
        format!("crosses {}", w.of)
    } else if system::area_clearance(s, q).is_some_and(|w| w.clearance_m < margin_m) {
        "leaves the area less `fence_margin_m`".to_string()
    } else {
        return None;
    };
    Some(PlannerError::Infeasible { reason })
}

/// The path `point_at(w)` from q0 to qF (w ∈ [0, 1] the fraction of its length `length_m`
/// flown) sampled
/// on the slot clock under the fastest trapezoidal speed profile that meets C6, C9, C10.
///
/// The profile is the discrete trapezoid of [`Dynamics::speed_cap_mps`]
/// at a ramp acceleration a ≤ a_max, cut at the cruise speed that covers `length_m` in N
/// slots: slot n is flown at min(V_c, cap_n(a)) along the path. The slot means of a
/// continuous ramp at a differ by a·δ and start at a·δ/2, so on a straight path a = a_max
/// meets C9 and C10 exactly; a curved path turns as well, so ramps from a_max down are
/// tried and the first (fastest) whose sampled chords meet C6, C9, C10 is kept.
///
/// Under a jerk limit the profile is the continuous S-curve of [`Profile`] instead, at
/// the ramp's share of m a_max and of m j_max, sampled at the slot times: on a straight
/// path it meets C9, C10 and C11 at the full share (see `profile.rs`).
///
/// Errors: infeasible when no ramp flies the path in T.
fn retimed(
    s: &Scenario,
    what: &str,
    length_m: f64,
    point_at: impl Fn(f64) -> [f64; 2],
) -> Result<Trajectory, PlannerError> {
    let d = s.airframe.dynamics;
    let a_max = d.max_acceleration_mps2.unwrap_or(f64::INFINITY);
    let n = s.slots;
    // Both paths run from q0 to qF: the ends are pinned exactly (C7).
    let sample = |fractions: &[f64]| -> Trajectory {
        let mut path: Trajectory = fractions.iter().map(|&w| point_at(w)).collect();
        path[0] = s.start_m;
        path[n] = s.end_m;
        path
    };
    // Neither end at rest: the constant speed is the only profile that ends at T with
    // no time lost; C9 then only limits how the path turns.
    if !(d.start_at_rest || d.end_at_rest) {
        let path = sample(&(0..=n).map(|i| i as f64 / n as f64).collect::<Vec<_>>());
        return match excess(s, &path) {
            None => Ok(path),
            Some(a) => Err(turns_too_hard(what, length_m, s, a, a_max)),
        };
    }
    let mut worst = f64::INFINITY;
    for j in (1..=RAMP_STEPS).rev() {
        let ramp = a_max * j as f64 / RAMP_STEPS as f64;
        let ramp_dynamics = Dynamics {
            max_acceleration_mps2: Some(ramp),
            ..d
        };
        if !ramp_dynamics.reaches(length_m, s.duration_s, n, s.speed_limit_mps()) {
            // Slower ramps reach even less.
            break;
        }
        let fractions = match d.jerk_limit_mps3() {
            None => trapezoid_fractions(s, &ramp_dynamics, length_m),
            Some(jerk) => {
                let share = j as f64 / RAMP_STEPS as f64;
                let profile = ramp_dynamics
                    .acceleration_limit_mps2()
                    .and_then(|accel| {
                        Profile::new(
                            length_m,
                            s.duration_s,
                            accel,
                            Some(share * jerk),
                            d.start_at_rest,
                            d.end_at_rest,
                        )
                    })
                    .filter(|p| p.cruise_mps() <= s.speed_limit_mps());
                let Some(profile) = profile else {
                    // A gentler ramp takes longer still.
                    break;
                };
                (0..=n)
                    .map(|i| profile.distance_m(i as f64 * s.slot_s()) / length_m)
                    .collect()
            }
        };
        let path = sample(&fractions);
        match excess(s, &path) {
            None => return Ok(path),
            Some(a) => worst = worst.min(a),
        }
    }
    if worst.is_finite() {
        Err(turns_too_hard(what, length_m, s, worst, a_max))
    } else {
        Err(PlannerError::Infeasible {
            reason: format!(
                "{what} is {length_m} m, beyond what a_max = {a_max} m/s² allows in T = {} s                  from or to rest; the shortest feasible duration is {} s",
                s.duration_s,
                d.shortest_duration_s(length_m, n, s.speed_limit_mps())
            ),
        })
    }
}

fn turns_too_hard(what: &str, length_m: f64, s: &Scenario, a: f64, a_max: f64) -> PlannerError {
    PlannerError::Infeasible {
        reason: format!(
            "{what} ({length_m} m in T = {} s) cannot be re-timed within a_max = {a_max} m/s²:              its gentlest trapezoidal profile still accelerates at {a} m/s² (turning included)",
            s.duration_s
        ),
    }
}

/// Fractions of the length flown at t = i·δ under the trapezoid min(V_c, cap_n) whose slots
/// cover `length_m`; V_c in [0, Vmax] by bisection (the distance grows with it).
fn trapezoid_fractions(s: &Scenario, d: &Dynamics, length_m: f64) -> Vec<f64> {
    let (n, slot_s) = (s.slots, s.slot_s());
    let caps: Vec<f64> = (0..n).map(|k| d.speed_cap_mps(k, n, slot_s)).collect();
    let covered = |v: f64| caps.iter().map(|c| c.min(v) * slot_s).sum::<f64>();
    let hi = least_covering(s.speed_limit_mps(), covered, length_m);
    let mut flown = Vec::with_capacity(n + 1);
    flown.push(0.0);
    for c in &caps {
        flown.push(flown[flown.len() - 1] + c.min(hi) * slot_s);
    }
    let total = flown[n];
    flown.iter().map(|x| x / total).collect()
}

/// `None` when `path` meets C6, C9 and C10 of the scenario to [`RETIME_TOL`], else its
/// largest acceleration ‖v[n+1] − v[n]‖/δ, m/s² (for the message).
fn excess(s: &Scenario, path: &[[f64; 2]]) -> Option<f64> {
    (!within_limits(s, path, 1.0 + RETIME_TOL)).then(|| system::max_acceleration_mps2(s, path))
}

/// Whether `path` meets C6, C9, C10 and C11 of the scenario with each limit (m Vmax,
/// m a_max δ, m a_max δ/2, m j_max δ²) scaled by `share`: above 1 a tolerance, below it a
/// margin kept free.
pub(super) fn within_limits(s: &Scenario, path: &[[f64; 2]], share: f64) -> bool {
    let v = system::velocities_mps(s, path);
    if v.iter().any(|&x| norm(x) > share * s.speed_limit_mps()) {
        return false;
    }
    let dynamics = &s.airframe.dynamics;
    let jerk_ok = dynamics.jerk_limit_mps3().is_none_or(|j| {
        let step = share * j * s.slot_s() * s.slot_s();
        system::velocity_second_differences(s, path)
            .into_iter()
            .all(|d| norm(d) <= step)
    });
    let Some(a_max) = dynamics.acceleration_limit_mps2() else {
        return jerk_ok;
    };
    let step = share * a_max * s.slot_s();
    let rest_ok =
        |at_rest: bool, v: Option<&[f64; 2]>| !at_rest || v.is_none_or(|&v| norm(v) <= step / 2.0);
    jerk_ok
        && v.windows(2).all(|w| dist(w[1], w[0]) <= step)
        && rest_ok(dynamics.start_at_rest, v.first())
        && rest_ok(dynamics.end_at_rest, v.last())
}
