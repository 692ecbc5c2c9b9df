//! The simulated vehicle's motion outside the mission legs: where it is, how fast, and the
//! position controller that holds a point, follows targets, climbs and lands.
//!
//! Owns the state (east/north/up metres from home and its velocity) and the controller:
//! ArduPilot's square-root position controller (gain [`POSITION_GAIN`], linear near the
//! target, constant deceleration far from it) plus the target's velocity as feed-forward,
//! its change of velocity limited to the converter's vehicle model. Must not: know modes,
//! messages or the mission.

use crate::convert::vehicle::Vehicle;
use crate::plane::{norm, sub};

/// Position error to velocity, 1/s (ArduCopter PSC_POSXY_P's default).
pub const POSITION_GAIN: f64 = 1.0;

/// Where the vehicle is and how it moves, in the home frame (east, north, up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// East, north, up in metres from home (up is the altitude above home).
    pub p: [f64; 3],
    /// Velocity east, north, up in m/s.
    pub v: [f64; 3],
}

/// How fast the vehicle climbs and descends, m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertical {
    /// Climb rate (ArduCopter WPNAV_SPEED_UP 2.5 m/s, PX4 MPC_TKO_SPEED 1.5 m/s).
    pub up_mps: f64,
    /// Descent rate in flight (ArduCopter WPNAV_SPEED_DN 1.5 m/s).
    pub down_mps: f64,
    /// Descent rate when landing (ArduCopter LAND_SPEED 0.5 m/s, here 1 m/s throughout).
    pub land_mps: f64,
    /// Vertical acceleration limit, m/s².
    pub accel_mps2: f64,
}

impl Vertical {
    /// ArduCopter's defaults.
    pub const ARDUCOPTER: Vertical = Vertical {
        up_mps: 2.5,
        down_mps: 1.5,
        land_mps: 1.0,
        accel_mps2: 2.5,
    };
    /// PX4's defaults where they differ (a slower take-off climb).
    pub const PX4: Vertical = Vertical {
        up_mps: 1.5,
        ..Vertical::ARDUCOPTER
    };
}

/// The speed toward a target `error` metres away that lets the vehicle stop on it
/// decelerating at `accel` at most: `k·e` near the target, `√(2a(e − a/2k²))` beyond
/// (ArduPilot's `sqrt_controller`).
pub fn stopping_speed(error: f64, accel: f64) -> f64 {
    let k = POSITION_GAIN;
    let linear = accel / (k * k);
    if error <= linear {
        k * error
    } else {
        (2.0 * accel * (error - linear / 2.0)).sqrt()
    }
}

/// Steps `velocity` toward `wanted` by at most `accel · dt`.
fn approach(velocity: [f64; 2], wanted: [f64; 2], accel: f64, dt: f64) -> [f64; 2] {
    let dv = sub(wanted, velocity);
    let n = norm(dv);
    let max = accel * dt;
    if n <= max {
        wanted
    } else {
        [velocity[0] + dv[0] * max / n, velocity[1] + dv[1] * max / n]
    }
}

impl Kinematics {
    /// At rest at `p`.
    pub fn at_rest(p: [f64; 3]) -> Self {
        Self { p, v: [0.0; 3] }
    }

    /// The horizontal position.
    pub fn xy(&self) -> [f64; 2] {
        [self.p[0], self.p[1]]
    }

    /// One step of `dt` toward the horizontal `target` moving at `target_v` (feed-forward),
    /// no faster than `max_speed_mps` and with the vehicle model's acceleration.
    pub fn pursue_xy(
        &mut self,
        target: [f64; 2],
        target_v: [f64; 2],
        max_speed_mps: f64,
        vehicle: &Vehicle,
        dt: f64,
    ) {
        let error = sub(target, self.xy());
        let e = norm(error);
        let accel = vehicle.accel_mps2.max(vehicle.brake_mps2);
        let correction = if e > 1e-9 {
            let s = stopping_speed(e, vehicle.brake_mps2);
            [error[0] / e * s, error[1] / e * s]
        } else {
            [0.0, 0.0]
        };
        let mut wanted = [target_v[0] + correction[0], target_v[1] + correction[1]];
        let speed = norm(wanted);
        if speed > max_speed_mps {
            wanted = [
                wanted[0] * max_speed_mps / speed,
                wanted[1] * max_speed_mps / speed,
            ];
        }
        let v = approach([self.v[0], self.v[1]], wanted, accel, dt);
        self.p[0] += 0.5 * (self.v[0] + v[0]) * dt;
        self.p[1] += 0.5 * (self.v[1] + v[1]) * dt;
        self.v[0] = v[0];
        self.v[1] = v[1];
    }

    /// One step of `dt` toward the altitude `target_m` at the rates of `vertical`.
    pub fn pursue_z(&mut self, target_m: f64, vertical: &Vertical, dt: f64) {
        let error = target_m - self.p[2];
        let cap = if error > 0.0 {
            vertical.up_mps
        } else {
            vertical.down_mps
        };
        let wanted = error.signum() * stopping_speed(error.abs(), vertical.accel_mps2).min(cap);
        self.climb_at(wanted, vertical, dt);
    }

    /// One step of `dt` descending at the landing rate until on the ground.
    pub fn descend(&mut self, vertical: &Vertical, dt: f64) {
        self.climb_at(-vertical.land_mps, vertical, dt);
    }

    /// Steps the vertical speed toward `wanted` within the acceleration limit, never below
    /// the ground.
    fn climb_at(&mut self, wanted: f64, vertical: &Vertical, dt: f64) {
        let max = vertical.accel_mps2 * dt;
        let v = self.v[2] + (wanted - self.v[2]).clamp(-max, max);
        self.p[2] = (self.p[2] + 0.5 * (self.v[2] + v) * dt).max(0.0);
        self.v[2] = if self.p[2] <= 0.0 { v.max(0.0) } else { v };
    }

    /// Horizontal speed, m/s.
    pub fn ground_speed(&self) -> f64 {
        norm([self.v[0], self.v[1]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const V: Vehicle = Vehicle::ARDUCOPTER;

    #[test]
    fn holding_a_point_stops_on_it_without_overshoot() {
        let mut k = Kinematics {
            p: [0.0, 0.0, 10.0],
            v: [8.0, 0.0, 0.0],
        };
        let mut furthest: f64 = 0.0;
        for _ in 0..3000 {
            k.pursue_xy([30.0, 0.0], [0.0, 0.0], 20.0, &V, 0.01);
            furthest = furthest.max(k.p[0]);
        }
        assert!(
            (k.p[0] - 30.0).abs() < 0.01 && k.ground_speed() < 0.01,
            "{k:?}"
        );
        assert!(furthest < 30.3, "overshot to {furthest}");
    }

    #[test]
    fn climbing_reaches_the_altitude_at_the_climb_rate() {
        let mut k = Kinematics::at_rest([0.0; 3]);
        let mut t = 0.0;
        while (k.p[2] - 20.0).abs() > 0.05 {
            k.pursue_z(20.0, &Vertical::ARDUCOPTER, 0.01);
            assert!(k.v[2] <= 2.5 + 1e-9);
            t += 0.01;
            assert!(t < 60.0, "never reached");
        }
        // 20 m at 2.5 m/s, a second to speed up, and the last 2.5 m at the linear
        // controller's pace (its gain is 1/s: ln(2.5 / 0.05) ≈ 3.9 s).
        assert!((11.0..12.5).contains(&t), "{t}");
    }
}
