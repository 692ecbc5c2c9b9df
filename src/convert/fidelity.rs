//! A pure kinematic replay of a multirotor flying a mission, against the timed plan.
//!
//! Owns the vehicle model and the two figures the converter is judged by: the largest
//! distance between the replayed and the planned position at the same instant, and the
//! arrival error at qF in seconds. The model is fixed from what a real ArduCopter SITL did
//! (see [`Vehicle::ARDUCOPTER`] in [`super::vehicle`]) and is never tuned to improve a grade; the converter shapes
//! the mission against it. Must not: read files, know about formats, or print.
//!
//! The replay flies a [`Route`] in the plan's local frame: straight legs between waypoints,
//! rounded at fly-through corners by a circular arc tangent to both legs, a speed along the
//! path that follows the commanded speed with jerk-limited acceleration and braking, and
//! slows to each corner's speed and stops at hold waypoints and at the last one.

use super::vehicle::Vehicle;
use crate::plane::{along, norm, sub, turn, unit};

/// One leg of a route: fly to `to_m` at `speed_mps` (the speed command in force for this
/// leg, applied when the previous waypoint completes), then hold `hold_s` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    pub to_m: [f64; 2],
    pub speed_mps: f64,
    pub hold_s: f64,
}

/// A mission in the plan's local frame, as the replay flies it.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Where the vehicle is after the takeoff, at rest at altitude H.
    pub start_m: [f64; 2],
    pub legs: Vec<Leg>,
    /// True when the first leg is a run-up: time zero is passing its end (q0) instead of
    /// leaving the start.
    pub run_up: bool,
}

/// When the replayed vehicle was at each waypoint (times from time zero: passing q0 after a run-up, else leaving the start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passage {
    /// Passing a fly-through waypoint (closest point of the corner arc), or stopping at a
    /// hold or final one.
    pub arrive_s: f64,
    /// Leaving it: equal to `arrive_s` for fly-through waypoints.
    pub depart_s: f64,
}

/// A replayed flight: positions every step and the waypoint passages.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// (t_s, x_m, y_m) from time zero.
    pub samples: Vec<[f64; 3]>,
    /// One per leg, in order.
    pub passages: Vec<Passage>,
}

impl Flight {
    /// Time the vehicle stopped at the last waypoint (qF).
    pub fn arrival_s(&self) -> f64 {
        self.passages.last().map_or(0.0, |p| p.arrive_s)
    }
}

/// Replay time step.
pub(crate) const DT_S: f64 = 0.01;
/// Speed of the last nudge onto a stop waypoint when braking ended short of it.
const CRAWL_MPS: f64 = 0.2;

#[derive(Debug, Clone, Copy)]
enum Piece {
    Line {
        from: [f64; 2],
        dir: [f64; 2],
    },
    Arc {
        center: [f64; 2],
        radius_m: f64,
        start_angle: f64,
        /// +1 turning left (counter-clockwise), -1 right.
        sign: f64,
    },
}

/// The geometry of a route: pieces by arc length, and where each waypoint lies on it.
struct Path {
    /// (start s, length, piece)
    pieces: Vec<(f64, f64, Piece)>,
    waypoints: Vec<WaypointOnPath>,
}

#[derive(Debug, Clone, Copy)]
struct WaypointOnPath {
    /// Arc length of the waypoint's passage (the corner arc's midpoint, or the point).
    s_pass: f64,
    /// Arc length from which the waypoint counts as complete (fly-through only).
    s_complete: f64,
    /// Speed limit over [s_limit_start, s_limit_end]: the corner speed, or 0 for a stop.
    s_limit_start: f64,
    s_limit_end: f64,
    limit_mps: f64,
    stop: bool,
}

impl Path {
    fn new(route: &Route, vehicle: &Vehicle) -> Self {
        let points: Vec<[f64; 2]> = std::iter::once(route.start_m)
            .chain(route.legs.iter().map(|l| l.to_m))
            .collect();
        let n = route.legs.len();
        let len = |k: usize| norm(sub(points[k], points[k - 1]));
        // Tangent length and turn at each waypoint k = 1..=n (0 for stops).
        let corner: Vec<(f64, f64, f64)> = (1..=n)
            .map(|k| {
                let fly_through = k < n && route.legs[k - 1].hold_s <= 0.0;
                if !fly_through || len(k) < 1e-9 || len(k + 1) < 1e-9 {
                    return (0.0, 0.0, 1.0);
                }
                let u = unit(sub(points[k], points[k - 1]));
                let v = unit(sub(points[k + 1], points[k]));
                let (theta, sign) = turn(u, v);
                if theta < 1e-9 {
                    return (0.0, 0.0, sign);
                }
                let tangent = vehicle.wp_radius_m.min(len(k) / 2.0).min(len(k + 1) / 2.0);
                (tangent, theta, sign)
            })
            .collect();
        let mut pieces = Vec::new();
        let mut waypoints = Vec::new();
        let mut s = 0.0;
        let mut from = points[0];
        let mut last_complete = 0.0_f64;
        for k in 1..=n {
            let (tangent, theta, sign) = corner[k - 1];
            let dir = unit(sub(points[k], points[k - 1]));
            let arc_start = along(points[k], dir, -tangent);
            let line_len = norm(sub(arc_start, from));
            pieces.push((s, line_len, Piece::Line { from, dir }));
            s += line_len;
            let stop = k == n || route.legs[k - 1].hold_s > 0.0;
            if theta > 0.0 {
                let radius_m = tangent / (theta / 2.0).tan();
                let normal = [-sign * dir[1], sign * dir[0]];
                let center = along(arc_start, normal, radius_m);
                let r0 = sub(arc_start, center);
                let arc_len = radius_m * theta;
                pieces.push((
                    s,
                    arc_len,
                    Piece::Arc {
                        center,
                        radius_m,
                        start_angle: r0[1].atan2(r0[0]),
                        sign,
                    },
                ));
                let complete = (s - (vehicle.wp_radius_m - tangent)).max(last_complete);
                waypoints.push(WaypointOnPath {
                    s_pass: s + arc_len / 2.0,
                    s_complete: complete,
                    s_limit_start: s,
                    s_limit_end: s + arc_len,
                    limit_mps: vehicle.corner_speed_mps(theta, tangent),
                    stop,
                });
                last_complete = complete;
                s += arc_len;
                let v = unit(sub(points[k + 1], points[k]));
                from = along(points[k], v, tangent);
            } else {
                let complete = (s - vehicle.wp_radius_m).max(last_complete);
                waypoints.push(WaypointOnPath {
                    s_pass: s,
                    s_complete: complete,
                    s_limit_start: s,
                    s_limit_end: s,
                    limit_mps: if stop { 0.0 } else { f64::INFINITY },
                    stop,
                });
                last_complete = complete;
                from = points[k];
            }
        }
        Self { pieces, waypoints }
    }

    fn position(&self, s: f64, hint: &mut usize) -> [f64; 2] {
        while *hint + 1 < self.pieces.len() && self.pieces[*hint + 1].0 <= s {
            *hint += 1;
        }
        let Some(&(s0, len, piece)) = self.pieces.get(*hint) else {
            return [0.0, 0.0];
        };
        let ds = (s - s0).clamp(0.0, len);
        match piece {
            Piece::Line { from, dir } => along(from, dir, ds),
            Piece::Arc {
                center,
                radius_m,
                start_angle,
                sign,
            } => {
                let a = start_angle + sign * ds / radius_m;
                [
                    center[0] + radius_m * a.cos(),
                    center[1] + radius_m * a.sin(),
                ]
            }
        }
    }
}

/// The jerk-limited speed tracker: one step toward `target` from (v, a).
fn track(vehicle: &Vehicle, v: f64, a: f64, target: f64, dt: f64) -> (f64, f64) {
    let j = vehicle.jerk_mps3;
    let gap = target - v;
    // Acceleration wanted now: full effort, or easing off so that a reaches 0 as v reaches
    // the target (the remaining speed change of a jerk ramp from a to 0 is a²/2j).
    let wanted = if gap > 0.0 {
        if a > 0.0 && gap <= a * a / (2.0 * j) {
            0.0
        } else {
            vehicle.accel_mps2
        }
    } else if gap < 0.0 {
        if a < 0.0 && -gap <= a * a / (2.0 * j) {
            0.0
        } else {
            -vehicle.brake_mps2
        }
    } else {
        0.0
    };
    let a_next = if wanted > a {
        (a + j * dt).min(wanted)
    } else {
        (a - j * dt).max(wanted)
    };
    let mut v_next = v + 0.5 * (a + a_next) * dt;
    // Landing on the target within a step: settle there.
    let crossed = (gap > 0.0 && v_next > target) || (gap < 0.0 && v_next < target);
    if crossed && a_next.abs() <= j * dt * 2.0 {
        return (target, 0.0);
    }
    if v_next < 0.0 {
        v_next = 0.0;
        return (v_next, a_next.max(0.0));
    }
    (v_next, a_next)
}

/// Flies `route` with `vehicle` and records the flight from time zero.
pub fn replay(route: &Route, vehicle: &Vehicle) -> Flight {
    let path = Path::new(route, vehicle);
    let n = route.legs.len();
    let mut samples = Vec::new();
    let mut passages = Vec::with_capacity(n);
    let (mut t, mut s, mut v, mut a) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    let mut hint = 0;
    // The leg being flown (its speed command in force), and the next waypoint to pass.
    let mut leg = 0;
    let mut next_pass = 0;
    let mut hold_until: Option<f64> = None;
    let mut arrived_s = 0.0;
    // The waypoints whose limits the vehicle is braking for (active leg's, previous one's).
    let mut braking = [usize::MAX; 2];
    let mut crawling = false;
    let mut previous = route.start_m;
    let t_max = 600.0
        + 3.0
            * route
                .legs
                .iter()
                .map(|l| {
                    let d = norm(sub(l.to_m, std::mem::replace(&mut previous, l.to_m)));
                    l.hold_s.max(0.0) + d / l.speed_mps.max(0.1)
                })
                .sum::<f64>();
    samples.push([t, route.start_m[0], route.start_m[1]]);
    while next_pass < n && t < t_max {
        let mark = path.waypoints[leg];
        let mut target = route.legs[leg].speed_mps.clamp(0.0, vehicle.max_speed_mps);
        // Known limits: the corner or stop being approached (the active leg's end) and any
        // corner the vehicle is still inside. Braking for one, once begun, goes through:
        // the braking distance assumes the whole jerk-limited profile.
        for (k, m) in path
            .waypoints
            .iter()
            .enumerate()
            .take(leg + 1)
            .skip(leg.saturating_sub(1))
        {
            // A stop already left, or a corner already flown, limits nothing.
            if (k < leg && m.stop) || s > m.s_limit_end + 1e-9 {
                continue;
            }
            // Brake when the braking distance reaches the limit within half a step.
            let gap = m.s_limit_start - s - 0.5 * v * DT_S;
            if braking.contains(&k) || gap <= vehicle.braking_m(v, m.limit_mps) {
                braking[usize::from(k != leg)] = k;
                target = target.min(m.limit_mps);
            }
        }
        let gap_m = mark.s_pass - s;
        if hold_until.is_some() {
            (v, a) = (0.0, 0.0);
        } else if mark.stop && gap_m < 0.1 && (crawling || v == 0.0) {
            // Braking ended a few centimetres short: the position controller nudges the
            // vehicle onto the point at a crawl.
            crawling = true;
            v = CRAWL_MPS.min(gap_m / DT_S);
            a = 0.0;
            s += v * DT_S;
        } else {
            let (v_next, a_next) = track(vehicle, v, a, target, DT_S);
            s += 0.5 * (v + v_next) * DT_S;
            (v, a) = (v_next, a_next);
        }
        // A stop waypoint is never overshot: braking starts once the jerk-limited braking
        // distance reaches it, and arriving ends the motion.
        if mark.stop && s >= mark.s_pass - 1e-9 {
            (s, v, a) = (mark.s_pass, 0.0, 0.0);
            crawling = false;
        }
        t += DT_S;
        let p = path.position(s, &mut hint);
        samples.push([t, p[0], p[1]]);
        // Passages of fly-through waypoints.
        while next_pass < n
            && !path.waypoints[next_pass].stop
            && s >= path.waypoints[next_pass].s_pass
        {
            passages.push(Passage {
                arrive_s: t,
                depart_s: t,
            });
            next_pass += 1;
        }
        // Completion of the active leg's waypoint: the next leg's speed command applies.
        if !mark.stop {
            if s >= mark.s_complete {
                leg += 1;
            }
            continue;
        }
        if s < mark.s_pass || v > 0.0 {
            continue;
        }
        match hold_until {
            None if leg + 1 == n => {
                passages.push(Passage {
                    arrive_s: t,
                    depart_s: t,
                });
                next_pass = n;
            }
            None => {
                arrived_s = t;
                hold_until = Some(t + route.legs[leg].hold_s.max(0.0));
            }
            Some(until) if t >= until - 1e-9 => {
                hold_until = None;
                passages.push(Passage {
                    arrive_s: arrived_s,
                    depart_s: t,
                });
                next_pass += 1;
                leg += 1;
            }
            Some(_) => {}
        }
    }
    // Time zero: leaving the start, or passing q0 at the end of a run-up.
    let t0 = if route.run_up {
        passages.first().map_or(0.0, |p| p.arrive_s)
    } else {
        0.0
    };
    for p in &mut samples {
        p[0] -= t0;
    }
    for p in &mut passages {
        p.arrive_s -= t0;
        p.depart_s -= t0;
    }
    if route.run_up {
        samples.retain(|p| p[0] >= -1e-9);
    }
    Flight { samples, passages }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::Timed;

    const V: Vehicle = Vehicle::ARDUCOPTER;

    fn leg(x: f64, y: f64, speed_mps: f64) -> Leg {
        Leg {
            to_m: [x, y],
            speed_mps,
            hold_s: 0.0,
        }
    }

    #[test]
    fn model_matches_the_sitl_facts_at_a_right_angle() {
        // 90° with a 2 m radius: 2.1 m/s, passing about 1 m inside.
        let v = V.corner_speed_mps(std::f64::consts::FRAC_PI_2, V.wp_radius_m);
        assert!((v - 2.1).abs() < 0.01, "{v}");
        let route = Route {
            start_m: [0.0, 0.0],
            legs: vec![leg(50.0, 0.0, 5.0), leg(50.0, 50.0, 5.0)],
            run_up: false,
        };
        let flight = replay(&route, &V);
        let inside = flight
            .samples
            .iter()
            .map(|p| (p[1] - 50.0).hypot(p[2]))
            .fold(f64::INFINITY, f64::min);
        assert!((0.7..1.2).contains(&inside), "closest approach {inside} m");
        // Slowest speed through the corner: about the corner speed.
        let slowest = flight
            .samples
            .windows(2)
            .filter(|w| (w[0][1] - 50.0).hypot(w[0][2]) < 3.0)
            .map(|w| (w[1][1] - w[0][1]).hypot(w[1][2] - w[0][2]) / DT_S)
            .fold(f64::INFINITY, f64::min);
        assert!((1.9..2.3).contains(&slowest), "corner speed {slowest}");
    }

    #[test]
    fn accelerates_and_brakes_within_the_limits() {
        let route = Route {
            start_m: [0.0, 0.0],
            legs: vec![leg(200.0, 0.0, 8.0)],
            run_up: false,
        };
        let flight = replay(&route, &V);
        let speeds: Vec<f64> = flight
            .samples
            .windows(2)
            .map(|w| (w[1][1] - w[0][1]) / DT_S)
            .collect();
        let max_speed = speeds.iter().cloned().fold(0.0, f64::max);
        assert!((max_speed - 8.0).abs() < 0.05, "{max_speed}");
        // The last step settles onto the point (see `replay`): leave it out.
        for w in speeds[..speeds.len() - 1].windows(2) {
            let acc = (w[1] - w[0]) / DT_S;
            assert!(
                (-V.brake_mps2 - 0.05..=V.accel_mps2 + 0.05).contains(&acc),
                "{acc}"
            );
        }
        let end = flight.samples.last().unwrap();
        assert!((end[1] - 200.0).abs() < 1e-6, "stops at the last waypoint");
        // Ramp 0 → 8 m/s: 8/2 + 2/1 = 6 s; braking 8/2.6 + 2.6 = 5.68 s; cruise between.
        let cruise = (200.0 - V.accelerating_m(8.0) - V.braking_m(8.0, 0.0)) / 8.0;
        let expected = V.ramp_s(8.0, 2.0) + cruise + V.ramp_s(8.0, 2.6);
        assert!(
            (flight.arrival_s() - expected).abs() < 0.3,
            "{} vs {expected}",
            flight.arrival_s()
        );
    }

    #[test]
    fn speed_change_applies_only_after_the_waypoint_completes() {
        // Leg 2 is faster; the vehicle keeps 3 m/s until 2 m before the first waypoint.
        let route = Route {
            start_m: [0.0, 0.0],
            legs: vec![leg(60.0, 0.0, 3.0), leg(160.0, 0.0, 6.0)],
            run_up: false,
        };
        let flight = replay(&route, &V);
        let speed_at = |x: f64| {
            let w = flight.samples.windows(2).find(|w| w[1][1] >= x).unwrap();
            (w[1][1] - w[0][1]) / DT_S
        };
        assert!((speed_at(57.0) - 3.0).abs() < 0.01, "{}", speed_at(57.0));
        assert!(speed_at(59.5) > 3.0);
    }

    #[test]
    fn holds_stop_and_wait() {
        let route = Route {
            start_m: [0.0, 0.0],
            legs: vec![
                Leg {
                    to_m: [20.0, 0.0],
                    speed_mps: 4.0,
                    hold_s: 5.0,
                },
                leg(40.0, 0.0, 4.0),
            ],
            run_up: false,
        };
        let flight = replay(&route, &V);
        let p = flight.passages[0];
        assert!((p.depart_s - p.arrive_s - 5.0).abs() < 0.02, "{p:?}");
        assert_eq!(flight.passages.len(), 2);
    }

    #[test]
    fn run_up_sets_time_zero_at_q0_at_speed() {
        let route = Route {
            start_m: [-20.0, 0.0],
            legs: vec![leg(0.0, 0.0, 4.0), leg(100.0, 0.0, 4.0)],
            run_up: true,
        };
        let flight = replay(&route, &V);
        let first = flight.samples[0];
        assert!(first[0].abs() < 0.011 && first[1].abs() < 0.05, "{first:?}");
        let points: Vec<[f64; 2]> = (0..=25).map(|i| [4.0 * f64::from(i), 0.0]).collect();
        let plan = Timed {
            points_m: &points,
            slot_s: 1.0,
        };
        let e = super::super::deviation::compare(&flight, plan);
        // Cruising matches; braking to a stop at qF costs about half the braking time.
        assert!(e.max_position_m < 3.0 && e.arrival_s > 0.5, "{e:?}");
    }
}
