//! Following the plan as a stream of setpoints: where the vehicle should be, and how fast
//! it should be going, at each instant of its own clock.
//!
//! Owns the run-up (from the take-off point to q0 at a uniform acceleration that reaches
//! the plan's speed at q0, or, for a plan that starts at rest, there and to a stop in
//! a uniform accelerate-brake move) and the plan after it, held at qF once it ends. Must
//! not: know about the link, the clock or the vehicle's modes.

use super::path::PlannedPath;
use crate::plane::{dist, sub, unit};

/// A run-up or move to q0 of less than this is no run-up: the stream starts at q0.
const NO_RUN_UP_M: f64 = 0.5;
/// Plans starting slower than this start at rest (the converter's dwell speed).
const AT_REST_MPS: f64 = 0.3;
/// The acceleration of a move to a plan that starts at rest, m/s².
const MOVE_ACCEL_MPS2: f64 = 0.5;

/// A point of the stream: local position and velocity (east, north).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    pub position_m: [f64; 2],
    pub velocity_mps: [f64; 2],
}

/// The setpoints from the take-off point through the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Follow {
    path: PlannedPath,
    start_m: [f64; 2],
    direction: [f64; 2],
    length_m: f64,
    /// Duration of the run-up (or move), seconds.
    run_up_s: f64,
    /// The run-up ends at the plan's speed (else it stops at q0).
    moving: bool,
}

impl Follow {
    /// The stream for `path` from `start_m`, where the vehicle hovers after take-off.
    pub fn new(path: PlannedPath, start_m: [f64; 2]) -> Self {
        let q0 = path.start_m();
        let length_m = dist(start_m, q0);
        let v0 = path.speed_at(0.0);
        let moving = v0 >= AT_REST_MPS;
        let run_up_s = if length_m < NO_RUN_UP_M {
            0.0
        } else if moving {
            // s = ½at², v0 = at at s = length: t = 2·length/v0.
            2.0 * length_m / v0
        } else {
            2.0 * (length_m / MOVE_ACCEL_MPS2).sqrt()
        };
        Self {
            direction: unit(sub(q0, start_m)),
            path,
            start_m,
            length_m,
            run_up_s,
            moving,
        }
    }

    /// How long the run-up takes: plan time 0 is this long after the stream starts.
    pub fn run_up_s(&self) -> f64 {
        self.run_up_s
    }

    /// The target at plan time `t_s` (negative during the run-up, which starts at
    /// −[`Follow::run_up_s`]).
    pub fn at(&self, t_s: f64) -> Target {
        if t_s >= 0.0 || self.run_up_s == 0.0 {
            return Target {
                position_m: self.path.position_at(t_s),
                velocity_mps: self.path.velocity_at(t_s),
            };
        }
        let u = (t_s + self.run_up_s).max(0.0);
        let (s, v) = if self.moving {
            let a = 2.0 * self.length_m / (self.run_up_s * self.run_up_s);
            (0.5 * a * u * u, a * u)
        } else {
            let half = 0.5 * self.run_up_s;
            let a = MOVE_ACCEL_MPS2;
            if u <= half {
                (0.5 * a * u * u, a * u)
            } else {
                let r = self.run_up_s - u;
                (self.length_m - 0.5 * a * r * r, a * r)
            }
        };
        let d = self.direction;
        Target {
            position_m: [self.start_m[0] + s * d[0], self.start_m[1] + s * d[1]],
            velocity_mps: [v * d[0], v * d[1]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::Timed;

    #[test]
    fn the_run_up_reaches_q0_at_the_plan_speed_and_time() {
        let points = [[0.0, 0.0], [20.0, 0.0]];
        let path = PlannedPath::new(Timed {
            points_m: &points,
            slot_s: 10.0,
        });
        let follow = Follow::new(path, [-6.0, 0.0]);
        assert!((follow.run_up_s() - 6.0).abs() < 1e-12);
        let start = follow.at(-6.0);
        assert_eq!(start.position_m, [-6.0, 0.0]);
        assert_eq!(start.velocity_mps, [0.0, 0.0]);
        let end = follow.at(-1e-9);
        assert!(dist(end.position_m, [0.0, 0.0]) < 1e-6);
        assert!((end.velocity_mps[0] - 2.0).abs() < 1e-6);
        assert_eq!(follow.at(5.0).position_m, [10.0, 0.0]);
        assert_eq!(follow.at(50.0).velocity_mps, [0.0, 0.0], "held at qF");
    }
}
