//! The multirotor the converter shapes missions for: waypoint radius, corner speeds,
//! acceleration, braking and jerk, as an autopilot flies them.
//!
//! Owns the vehicle's constants and the closed-form ramps and corner speeds derived from
//! them; [`super::fidelity`] flies routes with it. Must not: replay, read files or print.

/// The replayed multirotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Waypoint radius: fly-through corners are cut by an arc tangent to both legs at most
    /// this far from the corner (ArduCopter WPNAV_RADIUS, 2 m).
    pub wp_radius_m: f64,
    /// Lateral acceleration in a corner: the corner speed is √(a·r) on an arc of radius r
    /// tangent to both legs at most `wp_radius_m` from the corner.
    pub corner_accel_mps2: f64,
    /// Largest acceleration along the path.
    pub accel_mps2: f64,
    /// Largest braking deceleration along the path.
    pub brake_mps2: f64,
    /// Largest rate of change of the acceleration.
    pub jerk_mps3: f64,
    /// Fastest commanded speed the autopilot accepts.
    pub max_speed_mps: f64,
    /// Speed flown before the first speed command.
    pub default_speed_mps: f64,
    /// The part of [`Vehicle::speed_item_delay_s`] beyond half the acceleration ramp.
    pub speed_item_lag_s: f64,
    /// Whether the replay flies a leg too short for its S-curve to start and stop at the
    /// speed in force at the fastest it can ([`Vehicle::leg_peak_mps`]), as ArduCopter
    /// does ([`Vehicle::ARDUCOPTER_SCURVE_LEGS`]).
    pub short_legs_slow: bool,
}

impl Vehicle {
    /// ArduCopter as a real SITL flew it. From earlier SITL runs: fly-through corners
    /// slowing to about 2.1 m/s at 90° and passing about 1 m inside with a 2 m waypoint
    /// radius (an arc tangent 2 m from the corner has radius 2 m, passes 0.83 m inside,
    /// and √(2.2 · 2) = 2.10 m/s); about 2 m/s² acceleration and 2.6 m/s² braking,
    /// jerk-limited at WPNAV_JERK's default 1 m/s³; WPNAV_SPEED's range tops out at
    /// 20 m/s and defaults to 10 m/s. Fitted to the recorded field flight
    /// (tests/data/flights/field-arducopter, ArduCopter 4.7 SITL, default parameters) by
    /// `cargo run --example fit_flight` (docs/converter.md): a leg's DO_CHANGE_SPEED takes
    /// effect half an acceleration ramp and `speed_item_lag_s` = 0.52 s after the vehicle
    /// passes the waypoint before it, which puts the replay within 0.057 m rms of the
    /// recorded positions from time zero (0.29 m with no lag, 1.80 m when the speed
    /// applied 2 m before the waypoint).
    pub const ARDUCOPTER: Vehicle = Vehicle {
        wp_radius_m: 2.0,
        corner_accel_mps2: 2.2,
        accel_mps2: 2.0,
        brake_mps2: 2.6,
        jerk_mps3: 1.0,
        max_speed_mps: 20.0,
        default_speed_mps: 10.0,
        speed_item_lag_s: 0.52,
        short_legs_slow: false,
    };

    /// [`Vehicle::ARDUCOPTER`] with its S-curves' short legs: a leg shorter than its
    /// S-curve's start and stop at the speed in force is flown at the fastest it can
    /// start and stop at. Fitted to both open-loop ArduCopter 4.7 records by
    /// tests/convert/open_loop.rs (docs/converter.md): it predicts each within 0.5 m
    /// (max) and 0.5 s (arrival). The converter does not shape against it yet (its
    /// lead-in waypoints make such short legs).
    pub const ARDUCOPTER_SCURVE_LEGS: Vehicle = Vehicle {
        short_legs_slow: true,
        ..Vehicle::ARDUCOPTER
    };

    /// Duration of a jerk-limited speed change by `dv_mps` at most `accel_mps2`, from and
    /// to zero acceleration (a symmetric profile, so distance = mean speed × duration).
    pub fn ramp_s(&self, dv_mps: f64, accel_mps2: f64) -> f64 {
        let dv = dv_mps.abs();
        let j = self.jerk_mps3;
        if dv >= accel_mps2 * accel_mps2 / j {
            dv / accel_mps2 + accel_mps2 / j
        } else {
            2.0 * (dv / j).sqrt()
        }
    }

    /// How long after passing a fly-through waypoint at `speed_mps` the next leg's speed
    /// item takes effect. ArduCopter (AC_WPNav's S-curves) starts the next leg from rest
    /// before the corner and blends it with the current leg's stop, so at the apex the next
    /// leg is half way through its acceleration to the old speed; a new speed is applied
    /// only once that acceleration phase ends (SCurve::set_speed_max), half a ramp plus
    /// `speed_item_lag_s` (its raised-cosine jerk is slower than this model's constant jerk)
    /// after the apex.
    pub fn speed_item_delay_s(&self, speed_mps: f64) -> f64 {
        0.5 * self.ramp_s(speed_mps, self.accel_mps2) + self.speed_item_lag_s
    }

    /// The distance a leg's S-curve takes to stop from (or start to) `speed_mps`: its
    /// jerk-limited ramp, and the lag of its raised-cosine jerk beyond this model's
    /// constant jerk ([`Vehicle::speed_item_lag_s`]).
    pub fn scurve_stop_m(&self, speed_mps: f64) -> f64 {
        0.5 * speed_mps * (self.ramp_s(speed_mps, self.accel_mps2) + self.speed_item_lag_s)
    }

    /// The fastest a leg `length_m` long is flown when planned at `speed_mps`: the speed,
    /// or less on a leg too short for its S-curve to start and stop at it (ArduCopter plans
    /// each leg as a start and a stop; found by bisection).
    pub fn leg_peak_mps(&self, length_m: f64, speed_mps: f64) -> f64 {
        if 2.0 * self.scurve_stop_m(speed_mps) <= length_m {
            return speed_mps;
        }
        let (mut lo, mut hi) = (0.0, speed_mps);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if 2.0 * self.scurve_stop_m(mid) <= length_m {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Distance needed to brake from `from_mps` to `to_mps`.
    pub fn braking_m(&self, from_mps: f64, to_mps: f64) -> f64 {
        if from_mps <= to_mps {
            0.0
        } else {
            0.5 * (from_mps + to_mps) * self.ramp_s(from_mps - to_mps, self.brake_mps2)
        }
    }

    /// Distance needed to accelerate from rest to `speed_mps`.
    pub fn accelerating_m(&self, speed_mps: f64) -> f64 {
        0.5 * speed_mps * self.ramp_s(speed_mps, self.accel_mps2)
    }

    /// The fastest a fly-through corner turning by `turn_rad` can be flown when its arc
    /// starts `tangent_m` before the corner.
    pub fn corner_speed_mps(&self, turn_rad: f64, tangent_m: f64) -> f64 {
        if turn_rad < 1e-9 {
            f64::INFINITY
        } else {
            (self.corner_accel_mps2 * tangent_m / (turn_rad / 2.0).tan()).sqrt()
        }
    }

    /// The largest turn a fly-through corner may make and still be flown at `speed_mps`
    /// with a full-radius arc (the inverse of [`Vehicle::corner_speed_mps`]).
    pub fn max_turn_rad(&self, speed_mps: f64) -> f64 {
        let tangent = self.wp_radius_m * self.corner_accel_mps2 / (speed_mps * speed_mps);
        2.0 * tangent.atan()
    }
}
