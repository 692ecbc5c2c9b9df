//! Following the plan as a stream of setpoints: where the vehicle should be, how fast it
//! should be going and how it should be accelerating, at each instant of its own clock.
//!
//! Owns the run-up (from the take-off point to where the plan's smooth reference
//! ([`crate::reference`]) begins, at −δ) and the reference after it, held once it ends.
//! The run-up is smooth too: to a reference that begins moving, its speed rises as
//! 3x² − 2x³ of its duration (its acceleration 0 at both ends, like the reference's
//! there); to one that begins at rest, it moves as 10x³ − 15x⁴ + 6x⁵ (at rest at both
//! ends). Must not: know about the link, the clock or the vehicle's modes.

use crate::plane::{dist, dot, norm, sub, unit};
use crate::reference::{Reference, State};

/// A run-up or move of less than this is no run-up: the stream starts on the reference.
const NO_RUN_UP_M: f64 = 0.5;
/// References beginning slower than this begin at rest (the converter's dwell speed).
const AT_REST_MPS: f64 = 0.3;
/// The peak acceleration of a move to a reference that begins at rest, m/s².
const MOVE_ACCEL_MPS2: f64 = 0.5;
/// The peak of 60x − 180x² + 120x³ on [0, 1] (the quintic move's acceleration over
/// length/duration²), at x = (3 − √3)/6.
const QUINTIC_PEAK: f64 = 5.773_502_691_896_258;

/// A point of the stream: local position, velocity and acceleration (east, north).
pub type Target = State;

/// The setpoints from the take-off point through the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Follow {
    reference: Reference,
    start_m: [f64; 2],
    direction: [f64; 2],
    length_m: f64,
    /// The plan time the run-up hands over to the reference at.
    entry_s: f64,
    /// Duration of the run-up (or move), seconds.
    run_up_s: f64,
    /// The reference's speed where the run-up ends (0: it ends at rest).
    entry_mps: f64,
    /// From this plan time on the stream holds the reference's last point.
    hold_s: f64,
}

impl Follow {
    /// The stream of `reference` from `start_m`, where the vehicle hovers after take-off.
    pub fn new(reference: Reference, start_m: [f64; 2]) -> Self {
        let (lo, hi) = reference.domain_s();
        let state = |t: f64| reference.at(t).unwrap_or_else(|| at_rest([0.0; 2]));
        // Enter where the reference begins, unless that is behind the take-off point
        // (a run-up shorter than δ·v0): then at q0, plan time 0.
        let ahead = |t: f64| {
            let s = state(t);
            let to_q0 = sub(state(0.0).position_m, start_m);
            dot(sub(s.position_m, start_m), to_q0) >= 0.0
        };
        let entry_s = if ahead(lo) { lo } else { 0.0 };
        let entry = state(entry_s);
        let length_m = dist(start_m, entry.position_m);
        let v = norm(entry.velocity_mps);
        let entry_mps = if v >= AT_REST_MPS { v } else { 0.0 };
        let run_up_s = if length_m < NO_RUN_UP_M {
            0.0
        } else if entry_mps > 0.0 {
            // ∫ v0 (3x² − 2x³) D dx = v0 D / 2 = length.
            2.0 * length_m / entry_mps
        } else {
            (QUINTIC_PEAK * length_m / MOVE_ACCEL_MPS2).sqrt()
        };
        Self {
            direction: unit(sub(entry.position_m, start_m)),
            reference,
            start_m,
            length_m,
            entry_s,
            run_up_s,
            entry_mps,
            hold_s: hi,
        }
    }

    /// The plan time the stream starts at (the run-up's start, before 0): plan time 0 is
    /// this long after the stream's first target, negated.
    pub fn starts_at_s(&self) -> f64 {
        self.entry_s - self.run_up_s
    }

    /// The plan time from which the stream holds the reference's last point.
    pub fn ends_at_s(&self) -> f64 {
        self.hold_s
    }

    /// The target at plan time `t_s`.
    pub fn at(&self, t_s: f64) -> Target {
        if t_s >= self.hold_s {
            let end = self.reference.at(self.hold_s);
            return at_rest(end.map_or(self.start_m, |s| s.position_m));
        }
        if t_s >= self.entry_s || self.run_up_s == 0.0 {
            let t = t_s.max(self.entry_s);
            return self
                .reference
                .at(t)
                .unwrap_or_else(|| at_rest(self.start_m));
        }
        let d = self.run_up_s;
        let x = ((t_s - self.starts_at_s()) / d).clamp(0.0, 1.0);
        let (s, v, a) = if self.entry_mps > 0.0 {
            let v0 = self.entry_mps;
            (
                v0 * d * (x * x * x - 0.5 * x * x * x * x),
                v0 * (3.0 * x * x - 2.0 * x * x * x),
                v0 / d * (6.0 * x - 6.0 * x * x),
            )
        } else {
            let l = self.length_m;
            (
                l * x * x * x * (10.0 - 15.0 * x + 6.0 * x * x),
                l / d * 30.0 * x * x * (1.0 - x) * (1.0 - x),
                l / (d * d) * (60.0 * x - 180.0 * x * x + 120.0 * x * x * x),
            )
        };
        let u = self.direction;
        Target {
            position_m: [self.start_m[0] + s * u[0], self.start_m[1] + s * u[1]],
            velocity_mps: [v * u[0], v * u[1]],
            acceleration_mps2: [a * u[0], a * u[1]],
        }
    }
}

/// At rest at `p`.
fn at_rest(p: [f64; 2]) -> Target {
    Target {
        position_m: p,
        velocity_mps: [0.0; 2],
        acceleration_mps2: [0.0; 2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::Timed;

    /// Straight east at 2 m/s, δ = 1 s.
    fn line(start_at_rest: bool) -> Reference {
        let points: Vec<[f64; 2]> = (0..=10).map(|i| [2.0 * f64::from(i), 0.0]).collect();
        let plan = Timed {
            points_m: &points,
            slot_s: 1.0,
        };
        Reference::new(plan, start_at_rest, false)
    }

    #[test]
    fn the_run_up_meets_the_reference_where_it_begins_at_its_speed_without_a_jump() {
        let follow = Follow::new(line(false), [-6.0, 0.0]);
        // The reference begins at −δ, 2 m before q0: 4 m at a mean of 1 m/s.
        assert!((follow.starts_at_s() - (-1.0 - 4.0)).abs() < 1e-12);
        let start = follow.at(follow.starts_at_s());
        assert_eq!(start, at_rest([-6.0, 0.0]));
        let (before, after) = (follow.at(-1.0 - 1e-9), follow.at(-1.0));
        assert!(dist(before.position_m, [-2.0, 0.0]) < 1e-6, "{before:?}");
        assert!(dist(before.velocity_mps, after.velocity_mps) < 1e-6);
        assert!(dist(before.acceleration_mps2, after.acceleration_mps2) < 1e-6);
        // On the run-up the acceleration stays within 1.5 × the uniform one (0.5 m/s²).
        let peak = (0..=100)
            .map(|k| norm(follow.at(-5.0 + 0.04 * f64::from(k)).acceleration_mps2))
            .fold(0.0, f64::max);
        assert!((peak - 0.75).abs() < 0.01, "{peak}");
        assert_eq!(follow.at(5.0).position_m, [10.0, 0.0]);
        let held = follow.at(50.0);
        assert_eq!(held.velocity_mps, [0.0, 0.0], "held at the end");
        assert_eq!(follow.at(60.0), held);
    }

    #[test]
    fn a_move_to_a_reference_at_rest_starts_and_stops_at_rest() {
        let follow = Follow::new(line(true), [0.0, -8.0]);
        assert_eq!(follow.at(-1.0).velocity_mps, [0.0, 0.0]);
        let mid = follow.at(follow.starts_at_s() / 2.0 - 0.5);
        assert!(norm(mid.velocity_mps) > 0.5, "{mid:?}");
        let peak = (0..=200)
            .map(|k| {
                let t = follow.starts_at_s() + f64::from(k) * (-1.0 - follow.starts_at_s()) / 200.0;
                norm(follow.at(t).acceleration_mps2)
            })
            .fold(0.0, f64::max);
        assert!((peak - MOVE_ACCEL_MPS2).abs() < 0.01, "{peak}");
        let end = follow.at(-1.0 - 1e-9);
        assert!(dist(end.position_m, [0.0, 0.0]) < 1e-6 && norm(end.velocity_mps) < 1e-6);
    }
}
