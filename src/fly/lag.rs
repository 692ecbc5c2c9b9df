//! The drag ArduCopter's GUIDED learns late, and the stream that makes up for it.
//!
//! GUIDED takes a target's acceleration as kinematic (AC_PosControl shapes its internal
//! target with it, so drag added there runs that target away) and holds the airframe's
//! drag only in its velocity loop's integral. The integral learns a drag that turns with
//! the track only through an error: on a turn of centripetal acceleration `a` at speed
//! `v`, drag `c·v`, the vehicle flies about `c·a / (Ki·Kp)` outward (0.84 m on
//! field-rotary's 2.1 m/s² turns at 8.5 m/s for ArduPilot SITL's quad, c = 0.445 /s, and
//! the default gains). [`Lag::predict`] flies the
//! stream once through that controller (position P, velocity PI, the acceleration fed
//! forward) over a vehicle with linear drag; [`Lag::corrected`] sends the target less the
//! predicted error, so that the vehicle, erring as predicted, is on the plan.
//!
//! Owns the prediction. Must not: read parameters or know the link (the flight reads the
//! gains and hands them in).

use super::follow::{Follow, Target};
use crate::plane::{add, along, lerp, norm, scale, sub};

/// ArduCopter's horizontal position controller (AC_PosControl), as its parameters set it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Position error to velocity, 1/s (PSC_POSXY_P).
    pub position: f64,
    /// Velocity error to acceleration, 1/s (PSC_VELXY_P).
    pub velocity: f64,
    /// Velocity error's integral to acceleration, 1/s² (PSC_VELXY_I).
    pub integral: f64,
}

/// The parameters [`Gains`] are read from, in its fields' order.
pub const GAIN_PARAMS: [&str; 3] = ["PSC_POSXY_P", "PSC_VELXY_P", "PSC_VELXY_I"];

/// The controller's step (ArduCopter's 400 Hz loop), seconds.
const STEP_S: f64 = 0.0025;
/// The prediction is kept every this many steps (0.02 s).
const KEEP_EVERY: usize = 8;
/// How long after the stream's end the prediction runs on: the vehicle settling on the
/// held end, the correction fading with the error it makes up for.
const SETTLE_S: f64 = 30.0;

/// The controller and the vehicle under it, one [`STEP_S`] at a time: velocity target
/// the target's plus Kp × the position error, the acceleration the target's plus Kv and
/// Ki on the velocity error, less the drag.
#[derive(Debug, Clone)]
struct Loop {
    gains: Gains,
    drag_per_s: f64,
    p: [f64; 2],
    v: [f64; 2],
    integral: [f64; 2],
}

impl Loop {
    /// Hovering at `start`'s position (moving at its velocity), the integral empty.
    fn hovering(start: Target, gains: Gains, drag_per_s: f64) -> Self {
        Self {
            gains,
            drag_per_s,
            p: start.position_m,
            v: start.velocity_mps,
            integral: [0.0; 2],
        }
    }

    /// One step toward target `r`.
    fn step(&mut self, r: &Target) {
        let g = self.gains;
        let wanted = along(r.velocity_mps, sub(r.position_m, self.p), g.position);
        let v_error = sub(wanted, self.v);
        self.integral = along(self.integral, v_error, g.integral * STEP_S);
        let command = along(add(r.acceleration_mps2, self.integral), v_error, g.velocity);
        let a = along(command, self.v, -self.drag_per_s);
        self.v = along(self.v, a, STEP_S);
        self.p = along(self.p, self.v, STEP_S);
    }
}

/// The correction's smoothing time constant, seconds: where the turns reverse, the error
/// swings from one side to the other in about 2 s, and the correction's own acceleration
/// there would take lean the turn needs; a steady turn (0.25 rad/s) keeps 94% of it.
const SMOOTH_S: f64 = 1.0;

/// Position errors (kept every `KEEP_EVERY` steps) smoothed forward and back (zero phase:
/// a first-order filter of [`SMOOTH_S`] each way), with the velocity and acceleration the
/// smoothed positions have.
fn smoothed(errors: &[[f64; 2]]) -> Vec<Target> {
    if errors.is_empty() {
        return Vec::new();
    }
    let dt = STEP_S * KEEP_EVERY as f64;
    let k = dt / (SMOOTH_S + dt);
    let mut p = errors.to_vec();
    for pass in 0..2 {
        let mut last = if pass == 0 { p[0] } else { p[p.len() - 1] };
        let mut at = |x: &mut [f64; 2]| {
            last = along(last, sub(*x, last), k);
            *x = last;
        };
        if pass == 0 {
            p.iter_mut().for_each(&mut at);
        } else {
            p.iter_mut().rev().for_each(&mut at);
        }
    }
    let n = p.len();
    let rate = |i: usize, q: &[[f64; 2]]| {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let span = (b - a) as f64 * dt;
        if span > 0.0 {
            scale(sub(q[b], q[a]), 1.0 / span)
        } else {
            [0.0; 2]
        }
    };
    let v: Vec<[f64; 2]> = (0..n).map(|i| rate(i, &p)).collect();
    (0..n)
        .map(|i| Target {
            position_m: p[i],
            velocity_mps: v[i],
            acceleration_mps2: rate(i, &v),
        })
        .collect()
}

/// The vehicle's position less the target's as `follow` is flown through the loop from its
/// start, kept every `KEEP_EVERY` steps, before smoothing.
fn flown(follow: &Follow, gains: Gains, drag_per_s: f64) -> Vec<[f64; 2]> {
    let from_s = follow.starts_at_s();
    let steps = ((follow.ends_at_s() + SETTLE_S - from_s) / STEP_S).ceil() as usize;
    let mut vehicle = Loop::hovering(follow.at(from_s), gains, drag_per_s);
    let mut errors = Vec::with_capacity(steps / KEEP_EVERY + 1);
    for k in 0..=steps {
        let r = follow.at(from_s + k as f64 * STEP_S);
        if k % KEEP_EVERY == 0 {
            errors.push(sub(vehicle.p, r.position_m));
        }
        vehicle.step(&r);
    }
    errors
}

/// The error the vehicle is predicted to fly with at each plan time: position, velocity
/// and acceleration less the target's.
#[derive(Debug, Clone, PartialEq)]
pub struct Lag {
    from_s: f64,
    errors: Vec<Target>,
    /// How many of `errors` precede the stream's end.
    moving: usize,
}

impl Lag {
    /// Flies `follow` from its start through `gains` over an airframe of linear drag
    /// `drag_per_s` (1/s), from a hover at the stream's first target.
    pub fn predict(follow: &Follow, gains: Gains, drag_per_s: f64) -> Self {
        // Smoothed on either side of the stream's end, where the stream itself jumps to a
        // hold: a settle after it must not leak back into the flight before it.
        let raw = flown(follow, gains, drag_per_s);
        let from_s = follow.starts_at_s();
        let kept = ((follow.ends_at_s() - from_s) / (STEP_S * KEEP_EVERY as f64)) as usize;
        let moving = kept.min(raw.len());
        let (before, after) = raw.split_at(moving);
        let mut errors = smoothed(before);
        errors.extend(smoothed(after));
        Self {
            from_s,
            errors,
            moving,
        }
    }

    /// The predicted error at plan time `t_s` (linear between kept points, the last held).
    pub fn error(&self, t_s: f64) -> Target {
        let x = ((t_s - self.from_s) / (STEP_S * KEEP_EVERY as f64)).max(0.0);
        let i = (x.floor() as usize).min(self.errors.len() - 1);
        let j = (i + 1).min(self.errors.len() - 1);
        let w = (x - i as f64).clamp(0.0, 1.0);
        let (e0, e1) = (self.errors[i], self.errors[j]);
        Target {
            position_m: lerp(e0.position_m, e1.position_m, w),
            velocity_mps: lerp(e0.velocity_mps, e1.velocity_mps, w),
            acceleration_mps2: lerp(e0.acceleration_mps2, e1.acceleration_mps2, w),
        }
    }

    /// The largest predicted position error while the stream moves, metres.
    pub fn largest_m(&self) -> f64 {
        self.errors[..self.moving]
            .iter()
            .map(|e| norm(e.position_m))
            .fold(0.0, f64::max)
    }

    /// `target` (the stream's at plan time `t_s`) less the error predicted there.
    pub fn corrected(&self, t_s: f64, target: Target) -> Target {
        let e = self.error(t_s);
        Target {
            position_m: sub(target.position_m, e.position_m),
            velocity_mps: sub(target.velocity_mps, e.velocity_mps),
            acceleration_mps2: sub(target.acceleration_mps2, e.acceleration_mps2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane::{dot, norm};
    use crate::reference::Reference;
    use crate::system::Timed;

    const GAINS: Gains = Gains {
        position: 1.0,
        velocity: 2.0,
        integral: 1.0,
    };

    /// Eight laps of a circle of 34 m at 8.5 m/s (0.25 rad/s, 2.1 m/s² inward), entered
    /// from its first point at speed.
    fn circle() -> Follow {
        let (r, w, slot) = (34.0, 0.25, 0.5);
        let points: Vec<[f64; 2]> = (0..=1600)
            .map(|k| {
                let a = w * slot * f64::from(k);
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let plan = Timed {
            points_m: &points,
            slot_s: slot,
        };
        let reference = Reference::new(plan, false, false);
        let start = reference.at(reference.domain_s().0).unwrap().position_m;
        Follow::new(reference, start)
    }

    #[test]
    fn on_a_steady_turn_the_predicted_lag_is_the_loops_steady_state() {
        let (follow, c) = (circle(), 0.445);
        let raw = flown(&follow, GAINS, c);
        // e = x − r on r = R·e^{jωt}: E = −c·jω·R / (Kv·Kp + Ki − ω² + jω(Kv + c) + Ki·Kp/jω).
        let t = 300.0;
        let r = follow.at(t);
        let radius = norm(r.position_m);
        let w = norm(r.velocity_mps) / radius;
        let (kp, kv, ki) = (GAINS.position, GAINS.velocity, GAINS.integral);
        let (re, im) = (kv * kp + ki - w * w, w * (kv + c) - ki * kp / w);
        let expected = c * w * radius / (re * re + im * im).sqrt();
        let e = raw[((t - follow.starts_at_s()) / (STEP_S * KEEP_EVERY as f64)).round() as usize];
        let got = norm(e);
        assert!(
            (got / expected - 1.0).abs() < 0.02,
            "{got} against {expected}"
        );
        // Mostly outward (about 40° behind the radius at these gains).
        let outward = dot(e, r.position_m) / (got * radius);
        assert!(outward > 0.7, "{outward}");
        assert!((0.75..0.95).contains(&got), "{got} m");
    }

    #[test]
    fn smoothing_keeps_a_steady_turns_lag_and_damps_a_fast_swing() {
        // An error turning at ω is kept as about 1/(1 + (ω·SMOOTH_S)²) (one first-order
        // pass each way), its acceleration the position's, ω² times it.
        let dt = STEP_S * KEEP_EVERY as f64;
        for w in [0.25_f64, 1.5] {
            let errors: Vec<[f64; 2]> = (0..20_000)
                .map(|k| {
                    let a = w * dt * f64::from(k);
                    [a.cos(), a.sin()]
                })
                .collect();
            let kept = smoothed(&errors)[10_000];
            // The discrete filter's gain k / (1 − (1 − k)·e^{−jω·dt}), squared for two passes.
            let k = dt / (SMOOTH_S + dt);
            let (re, im) = (1.0 - (1.0 - k) * (w * dt).cos(), (1.0 - k) * (w * dt).sin());
            let expected = k * k / (re * re + im * im);
            assert!((expected * (1.0 + (w * SMOOTH_S).powi(2)) - 1.0).abs() < 0.02);
            let got = norm(kept.position_m);
            assert!(
                (got / expected - 1.0).abs() < 0.01,
                "ω {w}: {got} against {expected}"
            );
            let accel = norm(kept.acceleration_mps2);
            assert!((accel / (w * w * got) - 1.0).abs() < 0.01, "ω {w}: {accel}");
        }
    }

    #[test]
    fn the_corrected_stream_flown_through_the_same_loop_stays_on_the_reference() {
        let (follow, c) = (circle(), 0.445);
        let lag = Lag::predict(&follow, GAINS, c);
        // Fly the corrected stream through the loop of `predict` once more.
        let from = follow.starts_at_s();
        let mut vehicle = Loop::hovering(follow.at(from), GAINS, c);
        let (mut worst, mut worst_uncorrected) = (0.0_f64, 0.0_f64);
        for k in 0..(400.0 / STEP_S) as usize {
            let t = from + k as f64 * STEP_S;
            let plan = follow.at(t);
            if t > 20.0 && t < follow.ends_at_s() {
                worst = worst.max(norm(sub(vehicle.p, plan.position_m)));
                worst_uncorrected = worst_uncorrected.max(norm(lag.error(t).position_m));
            }
            vehicle.step(&lag.corrected(t, plan));
        }
        assert!(worst_uncorrected > 0.6, "{worst_uncorrected}");
        assert!(
            worst < 0.05 * worst_uncorrected,
            "{worst} m against {worst_uncorrected} m"
        );
    }

    #[test]
    fn without_drag_there_is_no_lag() {
        // Within a centimetre: the loop's 400 Hz steps on the spline's linear acceleration.
        let lag = Lag::predict(&circle(), GAINS, 0.0);
        assert!(lag.largest_m() < 0.01, "{}", lag.largest_m());
        assert!(Lag::predict(&circle(), GAINS, 0.445).largest_m() > 0.8);
    }
}
