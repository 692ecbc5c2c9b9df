//! A pure kinematic replay of a multirotor flying a mission.
//!
//! Owns [`Flyer`], a steppable multirotor flying a [`Route`] in AUTO (the replay's vehicle,
//! also flown by simulated autopilots), and [`replay`], which flies a route with it and
//! records the flight from time zero; [`super::deviation`] judges the record against the
//! timed plan. The model's constants are [`Vehicle::ARDUCOPTER`] in [`super::vehicle`]; the
//! converter shapes the mission against the replay. Must not: read files, know about
//! formats, or print.
//!
//! The vehicle flies a [`Route`] in the plan's local frame along the geometry of
//! `convert/path.rs` (straight legs, fly-through corners rounded by an arc), at a speed along
//! the path that follows the commanded speed with jerk-limited acceleration and braking,
//! slowing to each corner's speed and stopping at hold waypoints and at the last one.

use std::collections::VecDeque;

use super::path::Path;
use super::route::{Leg, Route};
use super::vehicle::Vehicle;
use crate::plane::{norm, sub};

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
    /// (t_s, x_m, y_m) from the start, on a clock whose zero is time zero (negative
    /// times fly the run-up).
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

/// The jerk-limited speed tracker: one step toward `target` from (v, a).
pub(crate) fn track(vehicle: &Vehicle, v: f64, a: f64, target: f64, dt: f64) -> (f64, f64) {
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

/// A multirotor flying a [`Route`] in AUTO, one step at a time: the replay's vehicle, for
/// anything that needs to fly a mission on its own clock (the replay, a simulated
/// autopilot).
///
/// It starts at rest at the route's start (after the takeoff). A waypoint completes as the
/// vehicle passes it (the corner's apex) or at the end of its hold; a leg's own speed item
/// takes effect [`Vehicle::speed_item_delay_s`] after a fly-through waypoint completes (at
/// once after a hold). A leg has its own speed item when its speed differs from the leg before (the converter writes one only
/// there). Corners and stops limit the speed as the [`Vehicle`] says, hold waypoints are
/// waited out, and the flight is done once stopped at the last waypoint. Times are from
/// the start.
#[derive(Debug, Clone)]
pub struct Flyer {
    path: Path,
    legs: Vec<Leg>,
    vehicle: Vehicle,
    t: f64,
    /// Arc length flown, speed and acceleration along the path.
    s: f64,
    v: f64,
    a: f64,
    hint: usize,
    position: [f64; 2],
    /// The leg whose speed item is in force, and the next waypoint to pass.
    leg: usize,
    next_pass: usize,
    /// When the speed items of the legs after fly-through waypoints already passed take
    /// effect.
    completing: VecDeque<f64>,
    hold_until: Option<f64>,
    arrived_s: f64,
    /// Per waypoint: braking for its limit has begun (and, once begun, goes through).
    braking: Vec<bool>,
    crawling: bool,
    passages: Vec<Passage>,
}

impl Flyer {
    /// A vehicle at rest at `route`'s start, about to fly its first leg.
    pub fn new(route: &Route, vehicle: Vehicle) -> Self {
        Self {
            path: Path::new(route, &vehicle),
            legs: route.legs.clone(),
            vehicle,
            t: 0.0,
            s: 0.0,
            v: 0.0,
            a: 0.0,
            hint: 0,
            position: route.start_m,
            leg: 0,
            next_pass: 0,
            completing: VecDeque::new(),
            hold_until: None,
            arrived_s: 0.0,
            braking: vec![false; route.legs.len()],
            crawling: false,
            passages: Vec::with_capacity(route.legs.len()),
        }
    }

    /// Time since the start (s).
    pub fn time_s(&self) -> f64 {
        self.t
    }

    /// Where the vehicle is, in the route's local metres.
    pub fn position_m(&self) -> [f64; 2] {
        self.position
    }

    /// Its velocity (m/s, east and north).
    pub fn velocity_mps(&self) -> [f64; 2] {
        self.path.velocity(self.s, self.v, self.hint)
    }

    /// The leg being flown: the index in the route's legs of the waypoint the vehicle flies
    /// to (MISSION_CURRENT). It moves on as the vehicle passes a fly-through waypoint (the
    /// apex of its corner) or leaves a hold.
    pub fn leg(&self) -> usize {
        self.next_pass.min(self.legs.len().saturating_sub(1))
    }

    /// The ground speed in force (m/s): the speed item of the leg whose item took effect
    /// last.
    pub fn speed_in_force_mps(&self) -> f64 {
        self.legs[self.leg.min(self.legs.len().saturating_sub(1))].speed_mps
    }

    /// The waypoints passed so far, in order (MISSION_ITEM_REACHED): times from the start.
    pub fn passages(&self) -> &[Passage] {
        &self.passages
    }

    /// Stopped at the last waypoint: further steps hover there.
    pub fn done(&self) -> bool {
        self.next_pass >= self.legs.len()
    }

    /// Flies `dt_s` seconds on.
    pub fn step(&mut self, dt_s: f64) {
        self.t += dt_s;
        if self.done() {
            return;
        }
        let t = self.t;
        while self.completing.front().is_some_and(|&at| at <= t + 1e-9) {
            self.completing.pop_front();
            self.complete();
        }
        let vehicle = &self.vehicle;
        let path = &self.path;
        let n = self.legs.len();
        let mark = path.waypoints[self.next_pass];
        let mut target = self.speed_in_force_mps().clamp(0.0, vehicle.max_speed_mps);
        // A leg too short for its S-curve to start and stop at the speed is flown slower.
        if vehicle.short_legs_slow {
            let from = self
                .next_pass
                .checked_sub(1)
                .map_or(0.0, |j| path.waypoints[j].s_pass);
            target = vehicle.leg_peak_mps(path.waypoints[self.next_pass].s_pass - from, target);
        }
        let (mut s, mut v, mut a) = (self.s, self.v, self.a);
        // Known limits: the corner or stop being approached and any corner the vehicle is
        // still inside. Braking for one, once begun, goes through: the braking distance
        // assumes the whole jerk-limited profile.
        let from = self
            .next_pass
            .saturating_sub(1)
            .min(self.leg.saturating_sub(1));
        for k in from..=self.next_pass {
            let m = &path.waypoints[k];
            // A stop already left, or a corner already flown, limits nothing.
            if (k < self.next_pass && m.stop) || s > m.s_limit_end + 1e-9 {
                continue;
            }
            // Brake when the braking distance reaches the limit within half a step.
            let gap = m.s_limit_start - s - 0.5 * v * dt_s;
            if self.braking[k] || gap <= vehicle.braking_m(v, m.limit_mps) {
                self.braking[k] = true;
                target = target.min(m.limit_mps);
            }
        }
        let gap_m = mark.s_pass - s;
        if self.hold_until.is_some() {
            (v, a) = (0.0, 0.0);
        } else if mark.stop
            && (self.crawling || v == 0.0)
            && (gap_m < 0.1 || self.braking[self.next_pass])
        {
            // Braking ended short (by a few centimetres, or more after braking from a
            // corner at speed): the position controller nudges the vehicle onto the point
            // at a crawl.
            self.crawling = true;
            v = CRAWL_MPS.min(gap_m / dt_s);
            a = 0.0;
            s += v * dt_s;
        } else {
            let (v_next, a_next) = track(vehicle, v, a, target, dt_s);
            s += 0.5 * (v + v_next) * dt_s;
            (v, a) = (v_next, a_next);
        }
        // A stop waypoint is never overshot: braking starts once the jerk-limited braking
        // distance reaches it, and arriving ends the motion.
        if mark.stop && s >= mark.s_pass - 1e-9 {
            (s, v, a) = (mark.s_pass, 0.0, 0.0);
            self.crawling = false;
        }
        (self.s, self.v, self.a) = (s, v, a);
        self.position = path.position(s, &mut self.hint);
        // Passages of fly-through waypoints; the next leg's speed takes effect later.
        while self.next_pass < n
            && !path.waypoints[self.next_pass].stop
            && s >= path.waypoints[self.next_pass].s_pass
        {
            self.passages.push(Passage {
                arrive_s: t,
                depart_s: t,
            });
            self.next_pass += 1;
            self.completing
                .push_back(t + self.vehicle.speed_item_delay_s(v));
        }
        if !mark.stop || s < mark.s_pass || v > 0.0 {
            return;
        }
        match self.hold_until {
            None if self.next_pass + 1 == n => {
                self.passages.push(Passage {
                    arrive_s: t,
                    depart_s: t,
                });
                self.next_pass = n;
            }
            None => {
                self.arrived_s = t;
                self.hold_until = Some(t + self.legs[self.next_pass].hold_s.max(0.0));
            }
            Some(until) if t >= until - 1e-9 => {
                self.hold_until = None;
                self.passages.push(Passage {
                    arrive_s: self.arrived_s,
                    depart_s: t,
                });
                self.next_pass += 1;
                // The next leg's speed applies at once, and any still pending before it.
                self.completing.clear();
                self.leg = self.next_pass - 1;
                self.complete();
            }
            Some(_) => {}
        }
    }

    /// The next leg's speed item takes effect (a leg without an item of its own has the
    /// speed of the leg before).
    fn complete(&mut self) {
        self.leg += 1;
    }
}

/// Flies `route` with `vehicle` and records the flight from time zero.
pub fn replay(route: &Route, vehicle: &Vehicle) -> Flight {
    let mut flyer = Flyer::new(route, *vehicle);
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
    let mut samples = vec![[0.0, route.start_m[0], route.start_m[1]]];
    while !flyer.done() && flyer.time_s() < t_max {
        flyer.step(DT_S);
        let p = flyer.position_m();
        samples.push([flyer.time_s(), p[0], p[1]]);
    }
    let mut passages = flyer.passages;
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
    fn a_speed_item_applies_half_a_ramp_and_a_lag_after_the_waypoint() {
        // Leg 2 is faster; the vehicle keeps 3 m/s past the first waypoint, for half its
        // 0 → 3 m/s ramp (√3 s) and the lag: 2.25 s, 6.76 m.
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
        let delay_m = 3.0 * V.speed_item_delay_s(3.0);
        assert!((delay_m - 3.0 * (3f64.sqrt() + V.speed_item_lag_s)).abs() < 1e-9);
        assert!((speed_at(59.9 + delay_m) - 3.0).abs() < 1e-9);
        // 3 m on (0.95 s) the jerk-limited ramp has gained ½·j·t² = 0.45 m/s.
        let gained = speed_at(63.0 + delay_m) - 3.0;
        assert!((gained - 0.45).abs() < 0.02, "{gained}");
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
        let first = flight.samples.iter().find(|p| p[0] >= -1e-9).unwrap();
        assert!(first[0].abs() < 0.011 && first[1].abs() < 0.05, "{first:?}");
        assert!(flight.samples[0][1] < -19.0, "the run-up is recorded");
        let points: Vec<[f64; 2]> = (0..=25).map(|i| [4.0 * f64::from(i), 0.0]).collect();
        let plan = Timed {
            points_m: &points,
            slot_s: 1.0,
        };
        let e = super::super::deviation::compare(&flight, plan);
        // Cruising matches; braking to a stop at qF costs about half the braking time.
        assert!(e.max_position_m < 3.0 && e.arrival_s > 0.5, "{e:?}");
    }

    #[test]
    fn a_legs_speed_item_takes_effect_its_delay_after_the_waypoint() {
        // Legs at 3, 6 and 6 m/s (the third has no speed item of its own).
        let route = Route {
            start_m: [0.0, 0.0],
            legs: vec![
                leg(100.0, 0.0, 3.0),
                leg(200.0, 0.0, 6.0),
                leg(300.0, 0.0, 6.0),
            ],
            run_up: false,
        };
        let mut flyer = Flyer::new(&route, V);
        let fly_to = |flyer: &mut Flyer, x: f64| {
            while flyer.position_m()[0] < x {
                flyer.step(DT_S);
            }
        };
        fly_to(&mut flyer, 20.0);
        assert!((flyer.velocity_mps()[0] - 3.0).abs() < 1e-9);
        assert_eq!((flyer.leg(), flyer.speed_in_force_mps()), (0, 3.0));
        fly_to(&mut flyer, 100.0);
        // Passing the waypoint moves MISSION_CURRENT on; leg 2's own 6 m/s takes effect
        // its delay later, flown at 3 m/s till then.
        assert_eq!((flyer.leg(), flyer.passages().len()), (1, 1));
        let delay_m = 3.0 * V.speed_item_delay_s(3.0);
        fly_to(&mut flyer, 99.0 + delay_m);
        assert_eq!(flyer.speed_in_force_mps(), 3.0);
        fly_to(&mut flyer, 101.0 + delay_m);
        assert_eq!(flyer.speed_in_force_mps(), 6.0);
        fly_to(&mut flyer, 250.0);
        assert_eq!((flyer.leg(), flyer.speed_in_force_mps()), (2, 6.0));
        while !flyer.done() {
            flyer.step(DT_S);
        }
        assert_eq!(flyer.passages().len(), 3);
        assert_eq!(flyer.position_m(), [300.0, 0.0]);
        assert_eq!(flyer.velocity_mps(), [0.0, 0.0]);
        // Done: it hovers at the last waypoint while time goes on.
        let t = flyer.time_s();
        flyer.step(1.0);
        assert_eq!(flyer.position_m(), [300.0, 0.0]);
        assert!((flyer.time_s() - t - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_velocity_follows_the_corner_arc() {
        let route = Route {
            start_m: [0.0, 0.0],
            legs: vec![leg(50.0, 0.0, 5.0), leg(50.0, 50.0, 5.0)],
            run_up: false,
        };
        let mut flyer = Flyer::new(&route, V);
        let mut previous = flyer.position_m();
        while !flyer.done() {
            flyer.step(DT_S);
            let p = flyer.position_m();
            let v = flyer.velocity_mps();
            // The velocity agrees with the motion over the step within the step's change.
            let moved = [(p[0] - previous[0]) / DT_S, (p[1] - previous[1]) / DT_S];
            assert!(
                (moved[0] - v[0]).hypot(moved[1] - v[1]) < 0.1,
                "{moved:?} vs {v:?} at {p:?}"
            );
            previous = p;
        }
    }
}
