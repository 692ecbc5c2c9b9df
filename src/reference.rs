//! A smooth reference for streaming a plan: the uniform cubic B-spline with knots at the
//! slot times and the plan's points as control points.
//!
//! Owns: the spline, its end padding, and its position, velocity and acceleration at any
//! time in `[−δ, T + δ]`. Must not: plan, check constraints or fly.
//!
//! # What it is and what bounds it (`docs/model.md`, "The smooth reference")
//! On span `[t_i, t_{i+1}]` (`t_i = i δ`, i = −1..=N) the curve blends `q[i−1] … q[i+2]`.
//! Its velocity is the quadratic B-spline of `v[i−1], v[i], v[i+1]` (so it lies in their
//! convex hull: C6 bounds it), its acceleration the linear blend of `Δv[i−1]/δ, Δv[i]/δ`
//! (C9 bounds it), its jerk the constant `(v[i+1] − 2v[i] + v[i−1])/δ²` (C11 bounds it).
//! At a knot it is `(q[n−1] + 4q[n] + q[n+1])/6`, which misses `q[n]` by
//! `δ (v[n] − v[n−1])/6`, at most `a δ²/6` under C9 (`a` the plan's acceleration limit,
//! m·a_max).
//!
//! Padding: an end at rest repeats its point twice (`q[−2] = q[−1] = q[0]`, i.e.
//! `v[−2] = v[−1] = 0`, as C11's `v[−1] = 0`; likewise after qF), so the reference is at
//! rest at q0 at t = −δ and at qF at t = T + δ. An end not at rest is extended at its end
//! velocity (`q[−1] = q[0] − δ v[0]`, `q[−2] = q[0] − 2δ v[0]`; likewise after qF), so the
//! reference passes q0 at t = 0 (qF at T) exactly, at that velocity.
use crate::plane::{along, sub};
use crate::system::Timed;

/// Where the reference is at a time, and how it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Position, metres (east, north).
    pub position_m: [f64; 2],
    /// Velocity, m/s.
    pub velocity_mps: [f64; 2],
    /// Acceleration, m/s².
    pub acceleration_mps2: [f64; 2],
}

/// The uniform cubic B-spline of a plan (see the module's notes).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Control points q[−2..=N+2] (index i + 2 is q[i]).
    control_m: Vec<[f64; 2]>,
    slot_s: f64,
}

impl Reference {
    /// The reference of `plan` (at least 2 points), padded at rest at the ends that are.
    pub fn new(plan: Timed<'_>, start_at_rest: bool, end_at_rest: bool) -> Self {
        let q = plan.points_m;
        let n = q.len() - 1;
        // The points before q0 (after qF): q0 itself at rest, else q0 − k δ v[0].
        let pad = |end: [f64; 2], next: [f64; 2], at_rest: bool, k: f64| {
            if at_rest {
                end
            } else {
                along(end, sub(end, next), k)
            }
        };
        let mut control_m = Vec::with_capacity(n + 5);
        control_m.push(pad(q[0], q[1], start_at_rest, 2.0));
        control_m.push(pad(q[0], q[1], start_at_rest, 1.0));
        control_m.extend_from_slice(q);
        control_m.push(pad(q[n], q[n - 1], end_at_rest, 1.0));
        control_m.push(pad(q[n], q[n - 1], end_at_rest, 2.0));
        Reference {
            control_m,
            slot_s: plan.slot_s,
        }
    }

    /// The times it is defined on, `(−δ, T + δ)`, seconds.
    pub fn domain_s(&self) -> (f64, f64) {
        let slots = self.control_m.len() - 5;
        (-self.slot_s, (slots + 1) as f64 * self.slot_s)
    }

    /// The state at `t_s`, or `None` outside [`Self::domain_s`] (or for a NaN).
    pub fn at(&self, t_s: f64) -> Option<State> {
        let (lo, hi) = self.domain_s();
        if !(lo..=hi).contains(&t_s) {
            return None;
        }
        let slots = self.control_m.len() - 5;
        // Span i = −1..=N holds t ∈ [t_i, t_{i+1}]; its points are q[i−1..=i+2].
        let x = t_s / self.slot_s;
        let span = (x.floor() as i64).clamp(-1, slots as i64);
        let u = x - span as f64;
        let first = (span + 1) as usize; // index of q[i−1]
        let p = &self.control_m[first..first + 4];
        let w = 1.0 - u;
        let blend = |c: [f64; 4]| [0, 1].map(|k| (0..4).map(|i| c[i] * p[i][k]).sum::<f64>());
        let position_m = blend([
            w * w * w / 6.0,
            (3.0 * u * u * u - 6.0 * u * u + 4.0) / 6.0,
            (-3.0 * u * u * u + 3.0 * u * u + 3.0 * u + 1.0) / 6.0,
            u * u * u / 6.0,
        ]);
        let d = self.slot_s;
        let velocity = blend([
            -w * w / 2.0,
            (3.0 * u * u - 4.0 * u) / 2.0,
            (-3.0 * u * u + 2.0 * u + 1.0) / 2.0,
            u * u / 2.0,
        ]);
        let acceleration = blend([w, 3.0 * u - 2.0, 1.0 - 3.0 * u, u]);
        Some(State {
            position_m,
            velocity_mps: velocity.map(|c| c / d),
            acceleration_mps2: acceleration.map(|c| c / (d * d)),
        })
    }
}

/// The most the reference misses a plan's point by under an acceleration limit
/// `acceleration_mps2` (the plan's, m·a_max) at slot length `slot_s`: `a δ²/6`, metres.
pub fn knot_offset_bound_m(acceleration_mps2: f64, slot_s: f64) -> f64 {
    acceleration_mps2 * slot_s * slot_s / 6.0
}

#[cfg(test)]
mod tests;
