//! How each persona flies a position target (GUIDED, OFFBOARD): the firmware's position
//! controller between the target it is sent and the vehicle, from its parameters.
//!
//! ArduCopter (AC_PosControl::input_pos_vel_accel_xy, AP_Math/control.cpp): the target it
//! is sent is not flown as it is. An internal target (position, velocity, acceleration)
//! is moved on by its own velocity and acceleration each step and shaped toward the one
//! sent: the square-root controller's correction toward it is bounded by WPNAV_SPEED
//! (velocity) and WPNAV_ACCEL (acceleration, 1/√2 of it kept for the cross-track part),
//! the target's own velocity and acceleration are added on top unbounded (GUIDED's
//! `limit_output` is false), and the sum's acceleration changes at PSC_JERK_XY at most.
//! The vehicle then tracks the internal target (PSC_POSXY_P 1/s, PSC_VELXY_P 2/s, its
//! acceleration as feed-forward) within the lean ANGLE_MAX allows.
//!
//! PX4 (mc_pos_control, OFFBOARD): no shaping; the target as sent is tracked (MPC_XY_P
//! 0.95/s, MPC_XY_VEL_P_ACC 1.8/s, its velocity and acceleration as feed-forward), the
//! velocity bounded by MPC_XY_VEL_MAX and the acceleration by the tilt MPC_TILTMAX_AIR.
//!
//! The airframe under the controller is the simulator's the records were flown on, its
//! drag slowing it: ArduPilot SITL's default multicopter (SIM_Frame: 3 kg, level at
//! 15.08 m/s at 45° of lean, momentum drag coefficient 0.2 over 0.385 m² of discs, the
//! rest quadratic) and PX4 SIH's (SIH_KDV 1 N/(m/s) on SIH_MASS 1 kg). The velocity loop's
//! integral (PSC_VELXY_I 1/s² within PSC_VELXY_IMAX 10 m/s²; MPC_XY_VEL_I_ACC 0.4/s²)
//! learns the drag, as the firmware's does; the loops' derivative terms are left out.
//! The lean, and with it the thrust's horizontal acceleration, follows the one asked
//! through the attitude loop, a first-order lag of ArduCopter's ATC_INPUT_TC (0.15 s) or
//! 1/MC_ROLL_P (PX4, 0.25 s): what makes SITL's vehicle 0.4 m late a second into a
//! departure at PSC_JERK_XY's pace (our 2026-12-25 record; the mock without it, 0.28 m).
//!
//! Owns the internal target, the tracking law and the airframe's drag. Must not: know messages, modes or
//! timeouts (`targets.rs` says what target is in force).

use super::motion::Kinematics;
use super::params::{value, Param};
use crate::mission::Autopilot;
use crate::plane::{add, dot, limit_length, norm, scale, sub};

/// Standard gravity, m/s².
const G_MPS2: f64 = 9.80665;

/// The position controller's limits and gains for position targets, from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Shaping (ArduCopter): correction speed, m/s (WPNAV_SPEED), correction
    /// acceleration, m/s² (WPNAV_ACCEL), and jerk, m/s³ (PSC_JERK_XY). `None`: unshaped.
    pub shaping: Option<(f64, f64, f64)>,
    /// Position error to velocity, 1/s.
    pub position_gain: f64,
    /// Velocity error to acceleration, 1/s.
    pub velocity_gain: f64,
    /// The fastest the controller asks for, m/s (PX4's MPC_XY_VEL_MAX; ArduCopter: none).
    pub max_speed_mps: f64,
    /// The largest horizontal acceleration the lean allows, m/s².
    pub max_accel_mps2: f64,
    /// Velocity error's integral to acceleration, 1/s², and the integral's bound, m/s².
    pub integral_gain: f64,
    pub integral_max_mps2: f64,
    /// The airframe's drag: deceleration per m/s of ground speed (1/s) and per (m/s)²
    /// (1/m), in still air.
    pub drag: (f64, f64),
    /// The attitude loop's time constant, seconds: the lean, and with it the thrust's
    /// horizontal acceleration, follows the one asked as a first-order lag.
    pub lean_lag_s: f64,
}

/// ArduPilot SITL's default multicopter's drag (SIM_Frame's `default_model`): the force
/// that holds it level at `refSpd` 15.08 m/s at `refAngle` 45° (m·g·tan 45°), of which the
/// momentum drag `mdrag_coef · v · √(T·ρ·A)` at that speed (0.2, the reference thrust
/// m·g/cos 45°, ρ 1.156 kg/m³ at `refAlt` 593 m, A 0.385 m²) is linear in speed and the
/// rest quadratic; per unit of its 3 kg.
/// At `alt_amsl_m` the air's density scales the momentum drag by its square root and the
/// quadratic drag by itself (SIM_Frame's `get_air_density`).
fn sitl_drag(alt_amsl_m: f64) -> (f64, f64) {
    let (mass, ref_mps, ref_angle) = (3.0, 15.08, 45f64.to_radians());
    let total = mass * G_MPS2 * ref_angle.tan();
    let cos = ref_angle.cos();
    let ref_density = air_density(593.0);
    let momentum = cos * 0.2 * ref_mps * cos * (mass * G_MPS2 / cos * ref_density * 0.385).sqrt();
    let here = air_density(alt_amsl_m) / ref_density;
    (
        here.sqrt() * momentum / (mass * ref_mps),
        here * (total - momentum) / (mass * ref_mps * ref_mps),
    )
}

/// The standard atmosphere's density at `alt_amsl_m`, kg/m³ (troposphere).
fn air_density(alt_amsl_m: f64) -> f64 {
    1.225 * (1.0 - 2.255_77e-5 * alt_amsl_m.clamp(-500.0, 11_000.0)).powf(4.255_88)
}

/// The limits `autopilot`'s parameters set: ArduCopter WPNAV_SPEED (cm/s), WPNAV_ACCEL
/// (cm/s²), PSC_JERK_XY (m/s³), ANGLE_MAX (cdeg; PSC_ANGLE_MAX in degrees when set), the
/// gains PSC_POSXY_P, PSC_VELXY_P and PSC_VELXY_I, the attitude's ATC_INPUT_TC (s);
/// PX4 MPC_XY_VEL_MAX (m/s), MPC_TILTMAX_AIR (degrees), the attitude's MC_ROLL_P (1/s). A parameter missing from the table
/// takes the firmware's default. The vehicle flies at `alt_amsl_m` (the air's density).
pub fn limits(params: &[Param], autopilot: Autopilot, alt_amsl_m: f64) -> Limits {
    let get = |name: &str, or: f64| value(params, name).unwrap_or(or);
    let lean = |deg: f64| G_MPS2 * deg.clamp(1.0, 80.0).to_radians().tan();
    match autopilot {
        Autopilot::ArduPilot => {
            let psc_angle = get("PSC_ANGLE_MAX", 0.0);
            let angle_deg = if psc_angle > 0.0 {
                psc_angle
            } else {
                get("ANGLE_MAX", 3000.0) / 100.0
            };
            Limits {
                shaping: Some((
                    get("WPNAV_SPEED", 1000.0) / 100.0,
                    get("WPNAV_ACCEL", 250.0) / 100.0,
                    get("PSC_JERK_XY", 5.0),
                )),
                position_gain: get("PSC_POSXY_P", 1.0),
                velocity_gain: get("PSC_VELXY_P", 2.0),
                max_speed_mps: f64::INFINITY,
                max_accel_mps2: lean(angle_deg),
                integral_gain: get("PSC_VELXY_I", 1.0),
                integral_max_mps2: 10.0,
                drag: sitl_drag(alt_amsl_m),
                lean_lag_s: get("ATC_INPUT_TC", 0.15),
            }
        }
        Autopilot::Px4 => Limits {
            shaping: None,
            position_gain: 0.95,
            velocity_gain: 1.8,
            max_speed_mps: get("MPC_XY_VEL_MAX", 12.0),
            max_accel_mps2: lean(get("MPC_TILTMAX_AIR", 45.0)),
            integral_gain: 0.4,
            integral_max_mps2: G_MPS2,
            drag: (1.0, 0.0),
            lean_lag_s: 1.0 / get("MC_ROLL_P", 4.0).max(0.1),
        },
    }
}

/// A horizontal state: position (m), velocity (m/s), acceleration (m/s²), east and north.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    pub p: [f64; 2],
    pub v: [f64; 2],
    pub a: [f64; 2],
}

/// ArduPilot's `sqrt_controller` on a vector: `p·e` within `lim / p²` of the target,
/// `√(2·lim·(|e| − lim/2p²))` beyond, and never more than closes the error in one step.
fn sqrt_controller(error: [f64; 2], p: f64, lim: f64, dt: f64) -> [f64; 2] {
    let e = norm(error);
    if e <= 0.0 {
        return [0.0; 2];
    }
    let linear = lim / (p * p);
    let c = if e > linear {
        (2.0 * lim * (e - linear / 2.0)).sqrt()
    } else {
        p * e
    };
    scale(error, c.min(e / dt) / e)
}

/// ArduPilot's `shape_pos_vel_accel_xy` with `limit_total` false: moves `state.a` one step
/// of `dt` toward the jerk-limited path onto `input` (the correction's velocity within
/// `vel_max`, its acceleration within `accel_max`, the input's own velocity and
/// acceleration added unbounded, the change of acceleration within `jerk_max`).
fn shape(
    input: &State,
    state: &mut State,
    (vel_max, accel_max, jerk_max): (f64, f64, f64),
    dt: f64,
) {
    let kpv = 0.5 * jerk_max / accel_max;
    let correction = sqrt_controller(sub(input.p, state.p), kpv, 0.5 * accel_max, dt);
    let vel_target = add(limit_length(correction, vel_max), input.v);
    // shape_vel_accel_xy
    let kpa = jerk_max / accel_max;
    let mut accel = sqrt_controller(sub(vel_target, state.v), kpa, jerk_max, dt);
    let n = norm(vel_target);
    if n <= 0.0 {
        accel = limit_length(accel, accel_max);
    } else {
        let u = scale(vel_target, 1.0 / n);
        let along = dot(u, accel);
        let cross = sub(accel, scale(u, along));
        if along * along <= dot(cross, cross) {
            accel = limit_length(accel, accel_max);
        } else {
            let cross = limit_length(cross, std::f64::consts::FRAC_1_SQRT_2 * accel_max);
            let room = (accel_max * accel_max - dot(cross, cross)).max(0.0).sqrt();
            accel = add(cross, scale(u, along.clamp(-room, room)));
        }
    }
    let wanted = add(accel, input.a);
    state.a = add(state.a, limit_length(sub(wanted, state.a), jerk_max * dt));
}

/// Moves `state` on by `dt` at its velocity and acceleration (ArduPilot's
/// `update_pos_vel_accel_xy`): not in the direction of `limit` (the acceleration the lean
/// could not give, zero when none) where the position or velocity error is in it already.
fn advance(state: &mut State, dt: f64, limit: [f64; 2], pos_error: [f64; 2], vel_error: [f64; 2]) {
    let dp = add(scale(state.v, dt), scale(state.a, 0.5 * dt * dt));
    if !(dot(dp, limit) > 0.0 && dot(pos_error, limit) > 0.0) {
        state.p = add(state.p, dp);
    }
    let dv = scale(state.a, dt);
    if !(dot(dv, limit) > 0.0 && dot(vel_error, limit) > 0.0 && dot(state.v, limit) >= 0.0) {
        state.v = add(state.v, dv);
    }
}

/// ArduPilot's `limit_accel_xy`: `accel` within `max`, the part across `vel` kept first.
/// True when it was limited.
fn limit_accel(vel: [f64; 2], accel: &mut [f64; 2], max: f64) -> bool {
    if norm(*accel) <= max {
        return false;
    }
    let n = norm(vel);
    if n <= 0.0 {
        *accel = limit_length(*accel, max);
        return true;
    }
    let u = scale(vel, 1.0 / n);
    let along = dot(u, *accel);
    let cross = sub(*accel, scale(u, along));
    let along = if norm(cross) > max {
        *accel = limit_length(cross, max);
        return true;
    } else {
        let room = (max * max - dot(cross, cross)).max(0.0).sqrt();
        along.clamp(-room, room)
    };
    *accel = add(cross, scale(u, along));
    true
}

/// The position controller flying position targets: the internal (shaped) target, when
/// the firmware shapes one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guided {
    shaped: State,
    /// The velocity loop's integral, m/s².
    integral: [f64; 2],
    /// The last step's acceleration the lean could not give (zero when it could), and its
    /// position and velocity errors.
    limit: [f64; 2],
    pos_error: [f64; 2],
    vel_error: [f64; 2],
    /// The thrust's horizontal acceleration the lean gives now, m/s².
    thrust: [f64; 2],
}

impl Guided {
    /// Starts from where the vehicle is and how it moves (AC_PosControl's
    /// `init_xy_controller`).
    pub fn new(kin: &Kinematics) -> Self {
        Self {
            shaped: State {
                p: kin.xy(),
                v: [kin.v[0], kin.v[1]],
                a: [0.0; 2],
            },
            integral: [0.0; 2],
            limit: [0.0; 2],
            pos_error: [0.0; 2],
            vel_error: [0.0; 2],
            thrust: [0.0; 2],
        }
    }

    /// One step of `dt` toward `input` (the target in force, already moved on as the
    /// firmware moves it), moving `kin` horizontally.
    pub fn step(&mut self, input: &State, limits: &Limits, kin: &mut Kinematics, dt: f64) {
        let target = match limits.shaping {
            Some(shaping) => {
                advance(
                    &mut self.shaped,
                    dt,
                    self.limit,
                    self.pos_error,
                    self.vel_error,
                );
                shape(input, &mut self.shaped, shaping, dt);
                self.shaped
            }
            None => *input,
        };
        let (p, v) = (kin.xy(), [kin.v[0], kin.v[1]]);
        self.pos_error = sub(target.p, p);
        let wanted_v = limit_length(
            add(scale(self.pos_error, limits.position_gain), target.v),
            limits.max_speed_mps,
        );
        let error = sub(wanted_v, v);
        self.vel_error = error;
        // The integral does not grow in the direction the lean ran out in (AC_PID_2D).
        let length = norm(self.integral);
        let grown = add(self.integral, scale(error, limits.integral_gain * dt));
        self.integral = if dot(scale(error, limits.integral_gain), self.limit) > 0.0 {
            limit_length(grown, length)
        } else {
            grown
        };
        self.integral = limit_length(self.integral, limits.integral_max_mps2);
        let unbounded = add(
            add(scale(error, limits.velocity_gain), target.a),
            self.integral,
        );
        let mut thrust = unbounded;
        self.limit = if limit_accel(target.v, &mut thrust, limits.max_accel_mps2) {
            unbounded
        } else {
            [0.0; 2]
        };
        let k = if limits.lean_lag_s > 0.0 {
            (dt / limits.lean_lag_s).min(1.0)
        } else {
            1.0
        };
        self.thrust = add(self.thrust, scale(sub(thrust, self.thrust), k));
        let speed = norm(v);
        let a = sub(self.thrust, scale(v, limits.drag.0 + limits.drag.1 * speed));
        let v_next = add(v, scale(a, dt));
        kin.p[0] += 0.5 * (v[0] + v_next[0]) * dt;
        kin.p[1] += 0.5 * (v[1] + v_next[1]) * dt;
        (kin.v[0], kin.v[1]) = (v_next[0], v_next[1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A target moving at 2 m/s from 20 m away: the shaped target closes on it no faster
    /// than WPNAV_SPEED beyond its own velocity, within WPNAV_ACCEL plus the target's
    /// acceleration and PSC_JERK_XY, and the vehicle ends on it (the velocity loop's
    /// integral learns the drag of 2 m/s: within 5 cm after a minute).
    #[test]
    fn arducopter_shapes_the_correction_within_its_limits_and_converges() {
        let limits = Limits {
            shaping: Some((3.0, 1.0, 2.0)),
            ..limits(&[], Autopilot::ArduPilot, 100.0)
        };
        let mut kin = Kinematics::at_rest([0.0, 0.0, 10.0]);
        let mut g = Guided::new(&kin);
        let dt = 0.01;
        let mut input = State {
            p: [20.0, 0.0],
            v: [2.0, 0.0],
            a: [0.0; 2],
        };
        let mut last_a = g.shaped.a;
        for _ in 0..6000 {
            advance(&mut input, dt, [0.0; 2], [0.0; 2], [0.0; 2]);
            g.step(&input, &limits, &mut kin, dt);
            assert!(norm(sub(g.shaped.v, input.v)) <= 3.0 + 0.05, "{g:?}");
            assert!(norm(g.shaped.a) <= 1.0 + 1e-9, "{g:?}");
            assert!(norm(sub(g.shaped.a, last_a)) <= 2.0 * dt + 1e-9);
            last_a = g.shaped.a;
        }
        assert!(
            norm(sub(kin.xy(), input.p)) < 0.05,
            "{kin:?} against {input:?}"
        );
    }

    /// PX4 tracks the target as sent, bounded by MPC_XY_VEL_MAX (5 m/s here); at its
    /// default of 12 m/s, by SIH's drag at the 45° tilt (9.8 m/s).
    #[test]
    fn px4_is_unshaped_and_bounded_by_its_speed_limit() {
        let five = [Param {
            name: "MPC_XY_VEL_MAX".into(),
            kind: mavlink::dialects::common::MavParamType::MAV_PARAM_TYPE_REAL32,
            value: 5.0,
        }];
        for (params, bound) in [(&five[..], 5.0), (&[][..], G_MPS2)] {
            let limits = limits(params, Autopilot::Px4, 100.0);
            let mut kin = Kinematics::at_rest([0.0, 0.0, 10.0]);
            let mut g = Guided::new(&kin);
            let input = State {
                p: [300.0, 0.0],
                ..State::default()
            };
            let mut fastest: f64 = 0.0;
            for _ in 0..3000 {
                g.step(&input, &limits, &mut kin, 0.01);
                fastest = fastest.max(kin.ground_speed());
            }
            assert!(
                fastest <= bound + 1e-6 && fastest > bound - 0.2,
                "{fastest}"
            );
        }
    }
}
