//! Timed points → waypoints, hold times and speed commands.
//!
//! Owns three steps. [`waypoints`] picks, from the plan's N+1 points, the few where the
//! path turns or the speed changes beyond the tolerances, plus hold waypoints where the
//! plan dwells or crawls; fly-through corners are also kept gentle enough for the vehicle
//! to take at the planned speed. [`lead_ins`] adds a waypoint before each speed step so
//! that the speed item, which applies only a while after the vehicle passes the waypoint
//! before it,
//! starts the vehicle's ramp early enough. [`shape`] then chooses each leg's commanded
//! speed and each hold's time against the replay of [`super::fidelity`], so that the
//! vehicle passes the waypoints when the plan does. Must not: read files, know about formats or geodesy.

use super::deviation::{self, Deviation};
use super::fidelity;
use super::route::{Leg, Route};
use super::vehicle::Vehicle;
use crate::plane::{dist, lerp, segment_distance, sub, turn};
use crate::system::Timed;

/// How closely the waypoints must follow the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Largest distance of a planned point from where the leg standing for it, flown at
    /// constant speed, is at the same instant (so it bounds the path and the timing).
    pub max_deviation_m: f64,
    /// Largest spread of planned slot speeds within one leg.
    pub max_speed_step_mps: f64,
    /// Slots slower than this are a dwell, flown as waypoint hold times.
    pub min_speed_mps: f64,
}

/// A waypoint chosen from the plan, with the planned times the vehicle should keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    pub at_m: [f64; 2],
    /// Planned time of reaching it.
    pub arrive_s: f64,
    /// Planned time of leaving it (after the dwell for a hold waypoint).
    pub depart_s: f64,
    /// A hold waypoint: the vehicle stops and waits there.
    pub hold: bool,
    /// The leg ending here is a ramp lead-in (see [`lead_ins`]): it flies at the next
    /// leg's speed and its passage is not aimed at.
    pub lead_in: bool,
}

/// Distance between planned point m and where a constant-speed leg from point a to point b
/// is at the same instant: the deviation in time as well as in space, which is what the
/// replay is judged by (a leg whose planned speed drifts by Δv over T seconds is off by
/// about Δv·T/8 midway even on a straight line).
fn synchronized_distance(plan: Timed<'_>, m: usize, a: usize, b: usize) -> f64 {
    let (pa, pb) = (plan.points_m[a], plan.points_m[b]);
    let w = (plan.t_s(m) - plan.t_s(a)) / (plan.t_s(b) - plan.t_s(a));
    dist(plan.points_m[m], lerp(pa, pb, w))
}

/// Picks the waypoints for `plan` (at least two points, increasing times). `scale`
/// multiplies the deviation and speed-step tolerances, and loosens the corner limit with
/// them, when the item limit wins.
pub fn waypoints(plan: Timed<'_>, tol: &Tolerances, vehicle: &Vehicle, scale: f64) -> Vec<Mark> {
    let n = plan.points_m.len() - 1;
    let speeds: Vec<f64> = (0..n).map(|i| plan.speed_mps(i)).collect();
    let slow = |i: usize| speeds[i] < tol.min_speed_mps;
    let max_dev = tol.max_deviation_m * scale;
    let max_step = tol.max_speed_step_mps * scale;
    let mut marks = Vec::new();
    let mut prev_dir: Option<[f64; 2]> = None;
    let mut i = 0;
    while i < n {
        if slow(i) {
            let mut b = i;
            while b < n && slow(b) {
                b += 1;
            }
            // A dwell or crawl: hold waypoints, each standing for a stretch no longer than
            // twice the deviation tolerance (its midpoint is then within it).
            let mut c0 = i;
            while c0 < b {
                let mut c1 = c0 + 1;
                let mut length = dist(plan.points_m[c0], plan.points_m[c1]);
                while c1 < b
                    && length + dist(plan.points_m[c1], plan.points_m[c1 + 1]) <= 2.0 * max_dev
                {
                    length += dist(plan.points_m[c1], plan.points_m[c1 + 1]);
                    c1 += 1;
                }
                marks.push(Mark {
                    at_m: plan.points_m[(c0 + c1) / 2],
                    arrive_s: plan.t_s(c0),
                    depart_s: plan.t_s(c1),
                    hold: true,
                    lead_in: false,
                });
                c0 = c1;
            }
            prev_dir = None;
            i = b;
            continue;
        }
        let a = i;
        let pa = plan.points_m[a];
        let corner_speed_at_a = if a > 0 {
            0.5 * (speeds[a - 1] + speeds[a])
        } else {
            speeds[a]
        };
        let (mut lo, mut hi) = (speeds[a], speeds[a]);
        let mut best = a + 1;
        for b in a + 1..=n {
            if b > a + 1 {
                if slow(b - 1) {
                    break;
                }
                lo = lo.min(speeds[b - 1]);
                hi = hi.max(speeds[b - 1]);
                if hi - lo > max_step {
                    break;
                }
                let pb = plan.points_m[b];
                if (a + 1..b).any(|m| synchronized_distance(plan, m, a, b) > max_dev) {
                    break;
                }
                if let Some(d) = prev_dir {
                    let limit = vehicle.max_turn_rad(corner_speed_at_a) * scale;
                    if turn(d, sub(pb, pa)).0 > limit {
                        break;
                    }
                }
            }
            // b may end the leg only if the next corner is flyable at the planned speed.
            let pb = plan.points_m[b];
            let ok_end = b == n || slow(b) || {
                let limit = vehicle.max_turn_rad(0.5 * (speeds[b - 1] + speeds[b])) * scale;
                turn(sub(pb, pa), sub(plan.points_m[b + 1], pb)).0 <= limit
            };
            if ok_end || b == a + 1 {
                best = b;
            }
        }
        marks.push(Mark {
            at_m: plan.points_m[best],
            arrive_s: plan.t_s(best),
            depart_s: plan.t_s(best),
            hold: false,
            lead_in: false,
        });
        prev_dir = Some(sub(plan.points_m[best], pa));
        i = best;
    }
    // The last waypoint is qF itself (a final dwell already ends there).
    if marks.last().is_none_or(|m| !m.hold) {
        if let Some(last) = marks.last_mut() {
            last.at_m = plan.points_m[n];
        }
    }
    marks
}

/// Inserts a lead-in waypoint before each fly-through waypoint where the planned speed
/// steps, so that the vehicle's speed ramp (which starts a while after the vehicle passes
/// the waypoint before the new speed item, [`Vehicle::speed_item_delay_s`]) is centred on
/// the plan's step: the
/// vehicle then leads the plan by half the ramp's lag and trails it by the other half,
/// instead of trailing by all of it.
pub fn lead_ins(plan: Timed<'_>, marks: &[Mark], vehicle: &Vehicle) -> Vec<Mark> {
    let q0 = plan.points_m[0];
    let speed = |k: usize| {
        let (from, left_s) = if k == 0 {
            (q0, 0.0)
        } else {
            (marks[k - 1].at_m, marks[k - 1].depart_s)
        };
        (
            dist(from, marks[k].at_m) / (marks[k].arrive_s - left_s).max(1e-3),
            from,
        )
    };
    let mut out = Vec::with_capacity(marks.len());
    for (k, m) in marks.iter().enumerate() {
        let next_moves = marks.get(k + 1).is_some_and(|n| !n.hold);
        if !m.hold && next_moves && (k == 0 || !marks[k - 1].hold) {
            let ((v_in, from), (v_out, _)) = (speed(k), speed(k + 1));
            let limit = if v_out > v_in {
                vehicle.accel_mps2
            } else {
                vehicle.brake_mps2
            };
            let early_s =
                0.5 * vehicle.ramp_s(v_out - v_in, limit) + vehicle.speed_item_delay_s(v_in);
            let leg_m = dist(from, m.at_m);
            let lead_m = (v_in * early_s).min(leg_m - 2.0 * vehicle.wp_radius_m);
            if (v_out - v_in).abs() > 0.1 && lead_m > 0.5 {
                let w = lead_m / leg_m;
                out.push(Mark {
                    at_m: [
                        m.at_m[0] + w * (from[0] - m.at_m[0]),
                        m.at_m[1] + w * (from[1] - m.at_m[1]),
                    ],
                    arrive_s: m.arrive_s - lead_m / v_in,
                    depart_s: m.arrive_s - lead_m / v_in,
                    hold: false,
                    lead_in: false,
                });
                out.push(Mark {
                    lead_in: true,
                    ..*m
                });
                continue;
            }
        }
        out.push(*m);
    }
    out
}

/// Largest distance of a planned point from the polyline through `start` and the marks.
pub fn path_deviation_m(plan: Timed<'_>, start: [f64; 2], marks: &[Mark]) -> f64 {
    let corners: Vec<[f64; 2]> = std::iter::once(start)
        .chain(marks.iter().map(|m| m.at_m))
        .collect();
    let mut leg = 0;
    let mut worst = 0.0_f64;
    for &q in plan.points_m {
        // Legs are visited in order; a point belongs to the nearest leg from the current one
        // onwards within the next few (the path never jumps back).
        let (mut best, mut best_leg) = (f64::INFINITY, leg);
        for k in leg..(leg + 8).min(corners.len().saturating_sub(1)) {
            let d = segment_distance(q, corners[k], corners[k + 1]);
            if d < best {
                (best, best_leg) = (d, k);
            }
        }
        if best.is_finite() {
            worst = worst.max(best);
            leg = best_leg;
        }
    }
    worst
}

/// Planned time to aim each passage at. Stops are aimed half a braking ramp late and
/// departures half an acceleration ramp early: the vehicle then leads the plan before a
/// ramp as much as it lags after it, rather than lagging by a whole ramp. The final stop's
/// shift is capped at 0.5 s so that the arrival stays close to T.
fn targets(route: &Route, marks: &[Mark], vehicle: &Vehicle) -> Vec<(f64, f64)> {
    let offset = usize::from(route.run_up);
    let n = route.legs.len();
    (0..n)
        .map(|k| {
            if k < offset {
                return (0.0, 0.0);
            }
            let m = marks[k - offset];
            let last = k + 1 == n;
            if !(m.hold || last) {
                return (m.arrive_s, m.depart_s);
            }
            let v_in = route.legs[k].speed_mps;
            let brake = 0.5 * vehicle.ramp_s(v_in, vehicle.brake_mps2);
            let arrive = m.arrive_s + if last { brake.min(0.5) } else { brake };
            let v_out = route.legs.get(k + 1).map_or(0.0, |l| l.speed_mps);
            let depart = m.depart_s - 0.5 * vehicle.ramp_s(v_out, vehicle.accel_mps2);
            (arrive, depart.max(arrive))
        })
        .collect()
}

/// The score shaping minimises: the worse of the two goals, each as a fraction of its
/// bound (2 m, 1 s).
pub fn score(e: &Deviation) -> f64 {
    (e.max_position_m / super::GOAL_POSITION_M).max(e.arrival_s.abs() / super::GOAL_ARRIVAL_S)
}

/// Rounds to what an f32 DO_CHANGE_SPEED or hold param carries, so the shaped route is
/// the one the mission items hold.
fn as_f32(v: f64) -> f64 {
    f64::from(v as f32)
}

/// Shaping stops after this many replays without a better score.
const STALL_ITERATIONS: usize = 5;

/// Adjusts the route's leg speeds and hold times until the replayed passages match the
/// plan's (or `iterations` replays), keeping the best route seen; returns it with its
/// replay errors.
pub fn shape(
    mut route: Route,
    marks: &[Mark],
    plan: Timed<'_>,
    vehicle: &Vehicle,
    iterations: usize,
) -> (Route, Deviation) {
    let offset = usize::from(route.run_up);
    let n = route.legs.len();
    let mut best: Option<(Route, Deviation)> = None;
    let mut since_best = 0;
    for _ in 0..iterations.max(1) {
        let flight = fidelity::replay(&route, vehicle);
        let errors = deviation::compare(&flight, plan);
        if best.as_ref().is_none_or(|(_, e)| score(&errors) < score(e)) {
            best = Some((route.clone(), errors));
            since_best = 0;
        } else {
            since_best += 1;
        }
        // Converged to its noise (the 10 ms step), or no longer improving.
        if flight.passages.len() < n || since_best >= STALL_ITERATIONS {
            break;
        }
        let goals = targets(&route, marks, vehicle);
        let mut worst_s = 0.0_f64;
        for k in offset..n {
            if marks[k - offset].lead_in {
                continue;
            }
            let (arrive, depart) = goals[k];
            let p = flight.passages[k];
            // Each leg is held to its own planned duration (all legs move at once: leg k
            // absorbing the error accumulated before it would correct it k times over).
            let (left_s, planned_left_s) = if k == 0 {
                (0.0, 0.0)
            } else {
                (flight.passages[k - 1].depart_s, goals[k - 1].1)
            };
            let (flown, wanted) = (p.arrive_s - left_s, arrive - planned_left_s);
            let error_s = p.arrive_s - arrive;
            worst_s = worst_s.max(error_s.abs());
            // Time scales as 1/speed while cruising; the step is damped (legs couple: a
            // leg's speed item applies a while after the previous waypoint).
            let factor = if flown > 0.05 && wanted > 0.05 {
                (flown / wanted).powf(0.8)
            } else if error_s > 0.0 {
                1.2
            } else {
                1.0
            };
            let leg = &mut route.legs[k];
            leg.speed_mps =
                as_f32((leg.speed_mps * factor.clamp(0.85, 1.2)).clamp(0.1, vehicle.max_speed_mps));
            if marks[k - offset].hold && k + 1 < n {
                worst_s = worst_s.max((p.depart_s - depart).abs());
                leg.hold_s = as_f32((leg.hold_s + depart - p.depart_s).max(0.0));
            }
        }
        for k in (offset..n.saturating_sub(1)).rev() {
            if marks[k - offset].lead_in {
                route.legs[k].speed_mps = route.legs[k + 1].speed_mps;
            }
        }
        if worst_s < 0.01 {
            break;
        }
    }
    // At least one iteration ran, so `best` is set.
    best.unwrap_or_else(|| {
        let errors = deviation::compare(&fidelity::replay(&route, vehicle), plan);
        (route, errors)
    })
}

/// The route for `marks`: legs at each mark's planned average speed, with a straight
/// run-up before q0 when `run_up_m` > 0.
pub fn initial_route(plan: Timed<'_>, marks: &[Mark], run_up_m: f64) -> Route {
    let q0 = plan.points_m[0];
    let mut legs = Vec::with_capacity(marks.len() + 1);
    let (mut from, mut left_s) = (q0, 0.0);
    for m in marks {
        let duration = (m.arrive_s - left_s).max(1e-3);
        legs.push(Leg {
            to_m: m.at_m,
            speed_mps: as_f32((dist(from, m.at_m) / duration).max(0.1)),
            hold_s: if m.hold {
                as_f32(m.depart_s - m.arrive_s)
            } else {
                0.0
            },
        });
        (from, left_s) = (m.at_m, m.depart_s);
    }
    if run_up_m <= 0.0 || legs.is_empty() {
        return Route {
            start_m: q0,
            legs,
            run_up: false,
        };
    }
    let u = sub(legs[0].to_m, q0);
    let len = dist(q0, legs[0].to_m).max(1e-9);
    let start = [q0[0] - run_up_m * u[0] / len, q0[1] - run_up_m * u[1] / len];
    legs.insert(
        0,
        Leg {
            to_m: q0,
            speed_mps: legs[0].speed_mps,
            hold_s: 0.0,
        },
    );
    Route {
        start_m: start,
        legs,
        run_up: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The points of `(t_s, x_m, y_m)` rows one second apart.
    fn points(rows: &[(f64, f64, f64)]) -> Vec<[f64; 2]> {
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(row.0, i as f64, "rows one second apart");
        }
        rows.iter().map(|&(_, x, y)| [x, y]).collect()
    }

    fn plan(points: &[[f64; 2]]) -> Timed<'_> {
        Timed {
            points_m: points,
            slot_s: 1.0,
        }
    }

    const TOL: Tolerances = Tolerances {
        max_deviation_m: 0.5,
        max_speed_step_mps: 0.5,
        min_speed_mps: 0.3,
    };

    #[test]
    fn straight_constant_speed_is_one_leg() {
        let p: Vec<_> = (0..=50)
            .map(|i| (f64::from(i), 3.0 * f64::from(i), 0.0))
            .collect();
        let marks = waypoints(plan(&points(&p)), &TOL, &Vehicle::ARDUCOPTER, 1.0);
        assert_eq!(marks.len(), 1);
        assert_eq!(marks[0].at_m, [150.0, 0.0]);
    }

    #[test]
    fn a_turn_and_a_speed_change_make_waypoints() {
        // East at 2 m/s for 10 s, then north at 2 m/s, then north at 4 m/s.
        let mut p = Vec::new();
        for i in 0..=10 {
            p.push((f64::from(i), 2.0 * f64::from(i), 0.0));
        }
        for i in 1..=10 {
            p.push((10.0 + f64::from(i), 20.0, 2.0 * f64::from(i)));
        }
        for i in 1..=10 {
            p.push((20.0 + f64::from(i), 20.0, 20.0 + 4.0 * f64::from(i)));
        }
        let marks = waypoints(plan(&points(&p)), &TOL, &Vehicle::ARDUCOPTER, 1.0);
        let at: Vec<_> = marks.iter().map(|m| m.at_m).collect();
        assert!(
            at.contains(&[20.0, 0.0]) && at.contains(&[20.0, 20.0]),
            "{at:?}"
        );
        assert_eq!(*at.last().unwrap(), [20.0, 60.0]);
        let deviation = path_deviation_m(plan(&points(&p)), [0.0, 0.0], &marks);
        assert!(deviation < 1e-9, "{deviation}");
    }

    #[test]
    fn a_dwell_becomes_a_hold() {
        let mut p = vec![(0.0, 0.0, 0.0)];
        for i in 1..=5 {
            p.push((f64::from(i), 2.0 * f64::from(i), 0.0));
        }
        for i in 6..=15 {
            p.push((f64::from(i), 10.0 + 0.01 * f64::from(i - 5), 0.0));
        }
        for i in 16..=20 {
            p.push((f64::from(i), 10.1 + 2.0 * f64::from(i - 15), 0.0));
        }
        let marks = waypoints(plan(&points(&p)), &TOL, &Vehicle::ARDUCOPTER, 1.0);
        let hold = marks.iter().find(|m| m.hold).expect("a hold waypoint");
        assert!(
            (hold.depart_s - hold.arrive_s - 10.0).abs() < 1e-9,
            "{hold:?}"
        );
        assert!((hold.at_m[0] - 10.05).abs() < 0.06);
    }

    #[test]
    fn a_gentle_curve_keeps_corners_flyable() {
        // A 60 m radius arc at 6 m/s: every corner must take 6 m/s.
        let v = Vehicle::ARDUCOPTER;
        let p: Vec<_> = (0..=60)
            .map(|i| {
                let a = f64::from(i) * 0.1;
                (f64::from(i), 60.0 * a.sin(), 60.0 * (1.0 - a.cos()))
            })
            .collect();
        let q = points(&p);
        let marks = waypoints(plan(&q), &TOL, &v, 1.0);
        let mut prev = [0.0, 0.0];
        let mut dirs = Vec::new();
        for m in &marks {
            dirs.push(sub(m.at_m, prev));
            prev = m.at_m;
        }
        for w in dirs.windows(2) {
            assert!(turn(w[0], w[1]).0 <= v.max_turn_rad(6.0) + 1e-9);
        }
    }
}
