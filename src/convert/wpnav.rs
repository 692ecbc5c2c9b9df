//! AUTO's waypoint navigation as the autopilots fly it, for the flying mock (pure: it
//! lives beside the converter's replay, whose geometry and tracker it shares, so that the
//! replay's tests can fly it too): a run of waypoints flown along the route's geometry
//! (straight legs, fly-through corners cut by an arc) with each firmware's own speed
//! shaping, built from the parameters the mock's PARAM answers give
//! (`mock/sim_vehicle/params.rs`).
//!
//! ArduCopter 4.7 (AC_WPNav, SCurve): each leg is an S-curve planned when the leg starts
//! at the speed then in force (the leg's own speed item included: the mission runs it as
//! the leg begins), jerk-limited at WPNAV_JERK within WPNAV_ACCEL, and no faster than a
//! leg of its length can start and stop at. The next leg begins before the waypoint:
//! the change to its speed is centred the S-curve's raised-cosine lag
//! ([`Vehicle::speed_item_lag_s`]) before it. A speed change (DO_CHANGE_SPEED) reaches the
//! next leg, still unplanned, at once; the leg being flown takes it only in its
//! constant-speed segment, and only if the change and the stop after it fit in what is
//! left of the leg. A change that comes while the leg is still changing speed, or past its
//! constant-speed segment (within its own stopping distance of the next waypoint), is
//! ignored; the corner itself slows to the next leg's speed. The speed flown follows the
//! S-curve's through the track filter's time constant WPNAV_ACCEL / WPNAV_JERK. PX4
//! (FlightTaskAuto): every change applies at once, shaped by MPC_ACC_HOR and
//! MPC_JERK_AUTO.
//!
//! Owns the motion along the run and its speed phases. Must not: know items, modes or
//! messages (`mock/sim_vehicle/auto.rs` maps legs to items), nor change the converter's
//! replay ([`crate::convert::fidelity`]), whose geometry and jerk-limited tracker it flies
//! with.

use crate::convert::fidelity::{track, Passage};
use crate::convert::path::Path;
use crate::convert::route::Route;
use crate::convert::vehicle::Vehicle;

/// Speed of the last nudge onto a stop waypoint when braking ended short of it (the
/// position controller's crawl).
const CRAWL_MPS: f64 = 0.2;

/// How a firmware shapes a speed change in AUTO.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shaping {
    /// ArduCopter's S-curves: the leg flown takes a change only in its constant-speed
    /// segment.
    SCurve,
    /// PX4: every change at once.
    Immediate,
}

/// Where the leg being flown is in its S-curve.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Changing to the leg's speed (from the leg before's, or to a new one) until
    /// `until_s`.
    Accel { until_s: f64 },
    /// At the leg's speed: a change is taken at once.
    Const,
    /// Past the constant-speed segment (within the leg's own braking distance of the
    /// next waypoint, or braking for its limit): the leg's speed is no longer changed.
    Decel,
}

/// A run of waypoints in flight.
#[derive(Debug, Clone)]
pub struct WpNav {
    path: Path,
    holds_s: Vec<f64>,
    /// Each leg's own speed item, run as it begins.
    items: Vec<Option<f64>>,
    vehicle: Vehicle,
    shaping: Shaping,
    t: f64,
    s: f64,
    v: f64,
    a: f64,
    hint: usize,
    position: [f64; 2],
    /// The next waypoint to pass, and the leg whose S-curve is flown (the one to
    /// `next`, or already the one after it while the two blend).
    next: usize,
    flown_leg: usize,
    /// The leg's own S-curve speed, and the speed the track filter lets it fly.
    cruise_mps: f64,
    tracked_mps: f64,
    /// The speed in force: the last change, which the next leg is planned at.
    speed_mps: f64,
    phase: Phase,
    /// Braking for the next waypoint's limit has begun (and goes through).
    braking: bool,
    hold_until: Option<f64>,
    arrived_s: f64,
    crawling: bool,
    passages: Vec<Passage>,
}

impl WpNav {
    /// At rest at `route`'s start, flying at `speed_mps` and each leg's own speed item
    /// `items` as it begins (the route's speeds are not used), within `vehicle`'s limits.
    pub fn new(
        route: &Route,
        items: Vec<Option<f64>>,
        vehicle: Vehicle,
        shaping: Shaping,
        speed_mps: f64,
    ) -> Self {
        let mut nav = Self {
            path: Path::new(route, &vehicle),
            holds_s: route.legs.iter().map(|l| l.hold_s.max(0.0)).collect(),
            items,
            vehicle,
            shaping,
            t: 0.0,
            s: 0.0,
            v: 0.0,
            a: 0.0,
            hint: 0,
            position: route.start_m,
            next: 0,
            flown_leg: 0,
            cruise_mps: 0.0,
            tracked_mps: speed_mps,
            speed_mps,
            phase: Phase::Const,
            braking: false,
            hold_until: None,
            arrived_s: 0.0,
            crawling: false,
            passages: Vec::with_capacity(route.legs.len()),
        };
        nav.start_leg(0);
        nav
    }

    /// A speed change (DO_CHANGE_SPEED item or command), as the firmware takes it.
    pub fn change_speed(&mut self, speed_mps: f64) {
        let speed = speed_mps.clamp(0.0, self.vehicle.max_speed_mps);
        self.speed_mps = speed;
        match (self.shaping, self.phase) {
            (Shaping::Immediate, _) => self.cruise_mps = speed,
            (Shaping::SCurve, Phase::Const) => self.take(speed),
            (Shaping::SCurve, Phase::Accel { .. } | Phase::Decel) => {}
        }
    }

    /// Where the vehicle is, in the route's metres.
    pub fn position_m(&self) -> [f64; 2] {
        self.position
    }

    /// Its velocity (m/s, east and north).
    pub fn velocity_mps(&self) -> [f64; 2] {
        self.path.velocity(self.s, self.v, self.hint)
    }

    /// The index of the waypoint flown to (MISSION_CURRENT's leg).
    pub fn leg(&self) -> usize {
        self.next.min(self.holds_s.len().saturating_sub(1))
    }

    /// The waypoints passed so far, in order.
    pub fn passages(&self) -> &[Passage] {
        &self.passages
    }

    /// Stopped at the last waypoint.
    pub fn done(&self) -> bool {
        self.next >= self.holds_s.len()
    }

    /// The speed leg `k` is planned at: its own speed item, else the speed in force.
    fn planned_mps(&self, k: usize) -> f64 {
        self.items
            .get(k)
            .copied()
            .flatten()
            .map_or(self.speed_mps, |item| {
                item.clamp(0.0, self.vehicle.max_speed_mps)
            })
    }

    /// The fastest leg `k`'s S-curve reaches: `speed_mps`, or less on a leg too short to
    /// start and stop at it.
    fn peak_mps(&self, k: usize, speed_mps: f64) -> f64 {
        if self.shaping == Shaping::Immediate {
            return speed_mps;
        }
        let from = k
            .checked_sub(1)
            .map_or(0.0, |j| self.path.waypoints[j].s_pass);
        let length = self.path.waypoints[k].s_pass - from;
        self.vehicle.leg_peak_mps(length, speed_mps)
    }

    /// Leg `k` begins: its S-curve planned at its own speed item or the speed in force
    /// (as fast as the leg's length allows), changing to it from the leg before's over
    /// the jerk-limited ramp between the two and the raised-cosine lag.
    fn start_leg(&mut self, k: usize) {
        self.flown_leg = k;
        self.speed_mps = self.planned_mps(k);
        let cruise = self.peak_mps(k, self.speed_mps);
        let ramp = self
            .vehicle
            .ramp_s(cruise - self.cruise_mps, self.vehicle.accel_mps2);
        self.cruise_mps = cruise;
        self.braking = false;
        self.phase = Phase::Accel {
            until_s: self.t + ramp + self.vehicle.speed_item_lag_s,
        };
    }

    /// The distance left to the passage of the waypoint the flown leg ends at.
    fn remaining_m(&self) -> f64 {
        self.path.waypoints[self.flown_leg].s_pass - self.s
    }

    /// The constant-speed segment takes a change that fits in what is left of the leg
    /// (the change's ramp, then braking from the new speed to rest): a speed-change
    /// segment as long as the jerk-limited ramp between the two speeds and the
    /// raised-cosine lag. One that does not fit is ignored.
    fn take(&mut self, speed_mps: f64) {
        let vehicle = &self.vehicle;
        let ramp = vehicle.ramp_s(speed_mps - self.cruise_mps, vehicle.accel_mps2);
        let needed =
            0.5 * (speed_mps + self.cruise_mps) * ramp + self.vehicle.scurve_stop_m(speed_mps);
        if needed > self.remaining_m() {
            return;
        }
        self.cruise_mps = speed_mps;
        self.phase = Phase::Accel {
            until_s: self.t + ramp + self.vehicle.speed_item_lag_s,
        };
    }

    /// Flies `dt_s` seconds on.
    pub fn step(&mut self, dt_s: f64) {
        self.t += dt_s;
        if self.done() {
            return;
        }
        let n = self.holds_s.len();
        let mark = self.path.waypoints[self.next];
        // The limit at the next waypoint: its corner (or stop), and the next leg's speed.
        let limit = if mark.stop {
            0.0
        } else {
            mark.limit_mps.min(self.speed_mps)
        };
        let (mut s, mut v, mut a) = (self.s, self.v, self.a);
        let gap = mark.s_limit_start - s - 0.5 * v * dt_s;
        if !self.braking && gap <= self.vehicle.braking_m(v, limit) {
            self.braking = true;
        }
        // The flown leg is past its constant-speed segment (braking for the corner of the
        // leg before, still being blended, is not this leg's).
        let braking_here = self.braking && self.flown_leg == self.next;
        if braking_here || self.remaining_m() <= self.vehicle.scurve_stop_m(self.cruise_mps) {
            self.phase = Phase::Decel;
        }
        // The next leg's S-curve starts before the waypoint (ArduCopter counts a fast
        // waypoint reached, and runs the DO items after it, as its S-curve starts braking
        // for it): the change between the two legs' speeds is centred the raised-cosine
        // lag before the waypoint, half its ramp either side.
        if !mark.stop && self.flown_leg == self.next && self.next + 1 < n {
            let ramp = self.vehicle.ramp_s(
                self.planned_mps(self.next + 1) - self.cruise_mps,
                self.vehicle.accel_mps2,
            );
            if self.remaining_m() <= v * (0.5 * ramp + self.vehicle.speed_item_lag_s) {
                self.start_leg(self.next + 1);
            }
        }
        if let Phase::Accel { until_s } = self.phase {
            if self.t >= until_s {
                self.phase = Phase::Const;
            }
        }
        let cruise = self.cruise_mps;
        // The track filter: the S-curve's speed reached with the time constant
        // acceleration / jerk (AC_WPNav's track scaler, 2.5 s at the defaults).
        let tc = self.vehicle.accel_mps2 / self.vehicle.jerk_mps3;
        self.tracked_mps += (cruise - self.tracked_mps) * (dt_s / tc).min(1.0);
        let cruise = if self.shaping == Shaping::SCurve {
            self.tracked_mps
        } else {
            cruise
        };
        let target = if self.braking {
            cruise.min(limit)
        } else {
            cruise
        };
        let gap_m = mark.s_pass - s;
        if self.hold_until.is_some() {
            (v, a) = (0.0, 0.0);
        } else if mark.stop && (self.crawling || v == 0.0) && self.braking {
            self.crawling = true;
            v = CRAWL_MPS.min(gap_m / dt_s);
            a = 0.0;
            s += v * dt_s;
        } else {
            let (v_next, a_next) = track(&self.vehicle, v, a, target, dt_s);
            s += 0.5 * (v + v_next) * dt_s;
            (v, a) = (v_next, a_next);
        }
        if mark.stop && s >= mark.s_pass - 1e-9 {
            (s, v, a) = (mark.s_pass, 0.0, 0.0);
            self.crawling = false;
        }
        (self.s, self.v, self.a) = (s, v, a);
        self.position = self.path.position(s, &mut self.hint);
        if !mark.stop && s >= mark.s_pass {
            self.passages.push(Passage {
                arrive_s: self.t,
                depart_s: self.t,
            });
            self.next += 1;
            self.braking = false;
            if self.flown_leg < self.next {
                self.start_leg(self.next);
            }
            return;
        }
        if !mark.stop || s < mark.s_pass || v > 0.0 {
            return;
        }
        match self.hold_until {
            None if self.next + 1 == n => {
                self.passages.push(Passage {
                    arrive_s: self.t,
                    depart_s: self.t,
                });
                self.next = n;
            }
            None => {
                self.arrived_s = self.t;
                self.hold_until = Some(self.t + self.holds_s[self.next]);
            }
            Some(until) if self.t >= until - 1e-9 => {
                self.hold_until = None;
                self.passages.push(Passage {
                    arrive_s: self.arrived_s,
                    depart_s: self.t,
                });
                self.next += 1;
                self.start_leg(self.next);
            }
            Some(_) => {}
        }
    }
}
